//! The vehicle: what the runner drives. [`SimVehicle`] is a skid-steer (unicycle) model with
//! actuator limits, wheel slip and a noisy pose estimate, all seeded; a bridge to the real
//! robot would implement [`Vehicle`] too, and the runner would not change.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::control::{Command, Limits};
use crate::robot::FieldPose;

/// A robot the runner can drive.
pub trait Vehicle {
    /// The pose estimate the controllers use (RTK-GPS and IMU on the robot).
    fn estimate(&mut self) -> FieldPose;
    /// The pose the checks use. The simulator knows the truth; a real robot would report its
    /// best estimate here.
    fn true_pose(&self) -> FieldPose;
    /// Sends a speed and yaw-rate command, held until the next one.
    fn send(&mut self, command: Command);
    /// Lets `dt_s` seconds pass.
    fn advance(&mut self, dt_s: f64);
    fn time_s(&self) -> f64;
    /// Why the robot must not move on now, if it must not: a real robot's estimate is stale,
    /// its filter has not converged or is too uncertain, its link is down. The runner checks
    /// it before every command, brakes to rest and pauses the run. The simulator has none.
    fn fault(&mut self) -> Option<String> {
        None
    }
}

/// Noise of the simulated robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Noise {
    /// Standard deviation of the position estimate (RTK-like).
    pub position_m: f64,
    pub yaw_rad: f64,
    /// Relative standard deviation of the achieved speed and yaw rate (wheel slip).
    pub slip: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Noise { position_m: 0.02, yaw_rad: 0.5_f64.to_radians(), slip: 0.02 }
    }
}

impl Noise {
    pub const NONE: Noise = Noise { position_m: 0.0, yaw_rad: 0.0, slip: 0.0 };
}

/// The simulated skid-steer robot.
#[derive(Debug, Clone)]
pub struct SimVehicle {
    pose: FieldPose,
    applied: Command,
    commanded: Command,
    limits: Limits,
    noise: Noise,
    rng: ChaCha8Rng,
    time_s: f64,
}

impl SimVehicle {
    pub fn new(pose: FieldPose, limits: Limits, noise: Noise, seed: u64) -> SimVehicle {
        SimVehicle {
            pose,
            applied: Command::default(),
            commanded: Command::default(),
            limits,
            noise,
            rng: ChaCha8Rng::seed_from_u64(seed),
            time_s: 0.0,
        }
    }

    /// The robot standing at the mission's start pose, at rest, at time 0.
    pub fn at_start(mission: &crate::mission::Mission, noise: Noise, seed: u64) -> SimVehicle {
        let start = mission.start;
        let pose = FieldPose {
            x_m: mission.field.lane_x_m(start.lane),
            y_m: start.y_m,
            yaw_rad: crate::control::pid::facing_yaw(start.heading == crate::planner::Heading::Up),
        };
        SimVehicle::new(pose, Limits::of(&mission.robot), noise, seed)
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        // A zero or negative sigma means no noise; Normal::new only fails on a NaN sigma.
        Normal::new(0.0, sigma.max(0.0)).map_or(0.0, |n| n.sample(&mut self.rng))
    }

    /// The command actually applied at the last step (after the actuators' limits).
    pub fn applied(&self) -> Command {
        self.applied
    }
}

impl Vehicle for SimVehicle {
    fn estimate(&mut self) -> FieldPose {
        let (p, y) = (self.noise.position_m, self.noise.yaw_rad);
        FieldPose {
            x_m: self.pose.x_m + self.gauss(p),
            y_m: self.pose.y_m + self.gauss(p),
            yaw_rad: self.pose.yaw_rad + self.gauss(y),
        }
    }

    fn true_pose(&self) -> FieldPose {
        self.pose
    }

    fn send(&mut self, command: Command) {
        self.commanded = command;
    }

    fn advance(&mut self, dt_s: f64) {
        if self.commanded == Command::default() && self.applied == Command::default() {
            // Standing still (dwelling): no motion, no slip, one step whatever its length.
            self.time_s += dt_s;
            return;
        }
        let applied = self.limits.clamp(self.applied, self.commanded, dt_s);
        let slip = self.noise.slip;
        let v = applied.speed_mps * (1.0 + self.gauss(slip));
        let w = applied.yaw_rate_rps * (1.0 + self.gauss(slip));
        // Midpoint integration of the unicycle.
        let mid = self.pose.yaw_rad + 0.5 * w * dt_s;
        self.pose.x_m += v * mid.cos() * dt_s;
        self.pose.y_m += v * mid.sin() * dt_s;
        self.pose.yaw_rad = crate::control::wrap(self.pose.yaw_rad + w * dt_s);
        self.applied = applied;
        self.time_s += dt_s;
    }

    fn time_s(&self) -> f64 {
        self.time_s
    }
}
