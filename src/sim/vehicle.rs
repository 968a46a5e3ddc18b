//! The vehicle: what the runner drives. [`SimVehicle`] is a skid-steer (unicycle) model with
//! actuator limits, wheel slip and a noisy pose estimate, all seeded; a bridge to a real
//! robot (`crate::amiga::AmigaVehicle`) implements [`Vehicle`] too, and the runner does not
//! know which it drives: a real robot differs only in what the trait's provided methods say
//! ([`Vehicle::fault`], [`Vehicle::link`], [`Vehicle::sample`]).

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
    /// Commands the robot to rest (zero speed and yaw rate).
    fn rest(&mut self) {
        self.send(Command::default());
    }
    /// Lets `dt_s` seconds pass.
    fn advance(&mut self, dt_s: f64);
    fn time_s(&self) -> f64;
    /// Why the robot must not move on now, if it must not: a real robot's estimate is stale,
    /// its filter has not converged or is too uncertain, its link is down. The runner checks
    /// it before every command, brakes to rest and pauses the run. The simulator has none.
    fn fault(&mut self) -> Option<String> {
        None
    }
    /// The state of a real robot's link and localisation, for the operator; `None` for the
    /// simulator. A vehicle that has a link is a real robot: a breach of the rows or the
    /// headland (which the simulator only records) stops it, as a fault.
    fn link(&self) -> Option<LinkState> {
        None
    }
    /// The velocity a real robot's filter reports with its estimate, if it reports one (the
    /// runner checks it against the pose's motion); `None` for the simulator.
    fn velocity(&self) -> Option<BodyVelocity> {
        None
    }
    /// What takes the samples, for the recap: the simulator's dwell, a robot's arm program.
    fn sampled_by(&self) -> &'static str {
        "the simulator's dwell"
    }
    /// Takes the sample at `site`, the robot at rest there: the simulator stands still for
    /// the dwell; a real robot runs its arm's action and waits for its result. `Err` says
    /// why the sample failed (the mission's `on_sample_failure` policy then applies).
    fn sample(&mut self, site: &SampleSite<'_>, dwell_s: f64) -> Result<(), String> {
        let _ = site;
        self.send(Command::default());
        self.advance(dwell_s);
        Ok(())
    }
}

/// A velocity in the robot's own axes: forward speed (negative: backwards) and yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BodyVelocity {
    pub forward_mps: f64,
    pub yaw_rate_rps: f64,
}

/// Where a sample is taken: the mission's sample and the robot's pose there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSite<'a> {
    /// The mission's sample number (1-based).
    pub index: usize,
    pub label: Option<&'a str>,
    pub row: u32,
    pub y_m: f64,
    pub pose_in_field: FieldPose,
}

/// What the operator sees of a real robot's link and localisation.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct LinkState {
    /// The robot, as its configuration names it (`amiga at 10.95.76.1`).
    pub robot: String,
    /// Both the command and the estimate connections are up.
    pub connected: bool,
    /// Commands sent per second, over the last second or so.
    pub command_rate_hz: f64,
    /// The last command's round trip.
    pub latency_ms: Option<f64>,
    /// How old the newest estimate is.
    pub estimate_age_s: Option<f64>,
    pub converged: bool,
    /// The larger standard deviation of the position estimate (x or y).
    pub sigma_m: Option<f64>,
    pub reconnects: u64,
    /// The field's alignment from GPS; `None`: the start-pose calibration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gps: Option<GpsState>,
}

/// What the operator sees of a geo-referenced field's alignment from GPS.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct GpsState {
    /// GPS fixes in the alignment so far.
    pub fixes: u64,
    /// How far apart they lie: the baseline the field's rotation rests on.
    pub baseline_m: f64,
    /// The last fix's distance from the alignment.
    pub residual_m: Option<f64>,
    /// How far the alignment has turned from the placement, degrees.
    pub turned_deg: f64,
}

/// The mission's start in the field frame: its lane's centre line, its y, facing its way.
pub fn start_pose(mission: &crate::mission::Mission) -> FieldPose {
    let start = mission.start;
    FieldPose {
        x_m: mission.field.lane_x_m(start.lane),
        y_m: start.y_m,
        yaw_rad: crate::control::pid::facing_yaw(start.heading == crate::planner::Heading::Up),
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

    /// Shoves the robot `left_m` sideways (to its left; negative: right), as a wheel sliding
    /// into a furrow would: its true pose moves, what it was told does not.
    pub fn shove(&mut self, left_m: f64) {
        self.pose.x_m -= left_m * self.pose.yaw_rad.sin();
        self.pose.y_m += left_m * self.pose.yaw_rad.cos();
    }

    /// The wheels' slip from now on: the relative spread of the speed and yaw rate achieved.
    pub fn set_slip(&mut self, slip: f64) {
        self.noise.slip = slip;
    }

    /// The robot standing at the mission's start pose, at rest, at time 0.
    pub fn at_start(mission: &crate::mission::Mission, noise: Noise, seed: u64) -> SimVehicle {
        SimVehicle::new(start_pose(mission), Limits::of(&mission.robot), noise, seed)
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
