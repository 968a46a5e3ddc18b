//! The controllers the paper used: MPC to follow a lane, PID to switch rows.
//!
//! Both see only a pose estimate and produce speed and yaw-rate commands within the robot's
//! limits; neither knows missions, plans or the simulator. All gains, the horizon and the
//! tolerances live in [`ControlConfig`], whose defaults work on the shipped fields.
//!
//! Frames: poses are in the field frame (x across the rows, y along them), yaw measured
//! counter-clockwise from +x, so facing up the rows is yaw = +90 deg.

pub mod mpc;
pub mod pid;

use serde::Serialize;

use crate::robot::{FieldPose, Robot};

/// A command to the drive: forward speed (negative: reverse) and yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Command {
    pub speed_mps: f64,
    pub yaw_rate_rps: f64,
}

/// The drive's limits, from the robot profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Limits {
    pub speed_mps: f64,
    pub reverse_speed_mps: f64,
    pub accel_mps2: f64,
    pub yaw_rate_rps: f64,
    /// Largest change of yaw rate per second.
    pub yaw_accel_rps2: f64,
}

impl Limits {
    pub fn of(robot: &Robot) -> Limits {
        let yaw_rate_rps = robot.yaw_rate_dps.to_radians();
        Limits {
            speed_mps: robot.speed_mps,
            reverse_speed_mps: robot.reverse_speed_mps,
            accel_mps2: robot.accel_mps2,
            yaw_rate_rps,
            // Full yaw rate within half a second.
            yaw_accel_rps2: 2.0 * yaw_rate_rps,
        }
    }

    /// Whether `command` stays within the limits, starting from `previous`, over `dt_s`.
    pub fn admits(&self, previous: Command, command: Command, dt_s: f64) -> bool {
        const SLACK: f64 = 1e-6;
        command.speed_mps <= self.speed_mps + SLACK
            && command.speed_mps >= -self.reverse_speed_mps - SLACK
            && command.yaw_rate_rps.abs() <= self.yaw_rate_rps + SLACK
            && (command.speed_mps - previous.speed_mps).abs() <= self.accel_mps2 * dt_s + SLACK
            && (command.yaw_rate_rps - previous.yaw_rate_rps).abs()
                <= self.yaw_accel_rps2 * dt_s + SLACK
    }

    /// `command` moved the least way into the limits from `previous`.
    pub fn clamp(&self, previous: Command, command: Command, dt_s: f64) -> Command {
        let dv_mps = self.accel_mps2 * dt_s;
        let dw_rps = self.yaw_accel_rps2 * dt_s;
        let speed_mps = command
            .speed_mps
            .clamp(previous.speed_mps - dv_mps, previous.speed_mps + dv_mps)
            .clamp(-self.reverse_speed_mps, self.speed_mps);
        let yaw_rate_rps = command
            .yaw_rate_rps
            .clamp(previous.yaw_rate_rps - dw_rps, previous.yaw_rate_rps + dw_rps)
            .clamp(-self.yaw_rate_rps, self.yaw_rate_rps);
        Command { speed_mps, yaw_rate_rps }
    }
}

/// Gains, horizon and tolerances of both controllers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlConfig {
    /// Control period.
    pub dt_s: f64,
    pub mpc: mpc::MpcConfig,
    pub pid: pid::PidConfig,
    /// Slowest approach speed, so that the last centimetres do not take forever. A drive
    /// brakes when braking from its speed ends nearest its target.
    pub creep_mps: f64,
    /// Share of each new measurement the pose filter takes ([`Estimator`]).
    pub estimator_gain: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            dt_s: 0.1,
            mpc: mpc::MpcConfig::default(),
            pid: pid::PidConfig::default(),
            creep_mps: 0.05,
            estimator_gain: 0.15,
        }
    }
}

/// A small pose filter between the noisy estimate and the controllers: predicts with the
/// last command, then moves a share `gain` of the way towards each new measurement. With
/// white RTK-like noise of 2 cm it roughly halves the noise the controllers see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    pose: Option<FieldPose>,
    gain: f64,
}

impl Estimator {
    pub fn new(gain: f64) -> Estimator {
        Estimator { pose: None, gain }
    }

    /// Folds in a measurement taken after `command` was applied for `dt_s`.
    pub fn update(&mut self, measured: FieldPose, command: Command, dt_s: f64) -> FieldPose {
        let next = match self.pose {
            None => measured,
            Some(p) => {
                let yaw_rad = p.yaw_rad + command.yaw_rate_rps * dt_s;
                let mid_rad = p.yaw_rad + 0.5 * command.yaw_rate_rps * dt_s;
                let predicted = FieldPose {
                    x_m: p.x_m + command.speed_mps * mid_rad.cos() * dt_s,
                    y_m: p.y_m + command.speed_mps * mid_rad.sin() * dt_s,
                    yaw_rad,
                };
                FieldPose {
                    x_m: predicted.x_m + self.gain * (measured.x_m - predicted.x_m),
                    y_m: predicted.y_m + self.gain * (measured.y_m - predicted.y_m),
                    yaw_rad: wrap(
                        predicted.yaw_rad + self.gain * wrap(measured.yaw_rad - predicted.yaw_rad),
                    ),
                }
            }
        };
        self.pose = Some(next);
        next
    }
}

/// `angle` wrapped into (-pi, pi].
pub fn wrap(angle: f64) -> f64 {
    let a = (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if a <= -std::f64::consts::PI { a + std::f64::consts::TAU } else { a }
}

/// How far the robot still travels while braking from `speed_mps` at `accel_mps2`, one
/// command every `dt_s`: the speeds `v - a dt, v - 2a dt, ...` each held for a period.
pub fn braking_distance(speed_mps: f64, accel_mps2: f64, dt_s: f64) -> f64 {
    let (v, dv) = (speed_mps.abs(), accel_mps2 * dt_s);
    if dv <= 0.0 {
        return 0.0;
    }
    let n = (v / dv).floor();
    dt_s * (n * v - dv * n * (n + 1.0) / 2.0)
}

/// The speed to approach a point `remaining_m` ahead: as fast as allowed, slowing with half
/// the robot's deceleration (so the controllers' lag never needs more), and in the last
/// metre to `remaining` per second, never below `creep` while not yet there. Arriving slowly
/// is what makes stops accurate at a 10 Hz control rate.
pub fn approach_speed(remaining_m: f64, top_mps: f64, accel_mps2: f64, creep_mps: f64) -> f64 {
    if remaining_m <= 0.0 {
        return 0.0;
    }
    (accel_mps2 * remaining_m).sqrt().min(remaining_m).min(top_mps).max(creep_mps.min(top_mps))
}

/// Whether to start braking now: when braking from `speed_mps` ends nearest `remaining_m`.
pub fn time_to_brake(remaining_m: f64, speed_mps: f64, accel_mps2: f64, dt_s: f64) -> bool {
    remaining_m <= braking_distance(speed_mps, accel_mps2, dt_s) + 0.5 * speed_mps.abs() * dt_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_and_approach() {
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-12);
        assert_eq!(approach_speed(0.0, 1.0, 0.5, 0.05), 0.0);
        assert_eq!(approach_speed(100.0, 1.0, 0.5, 0.05), 1.0);
        assert!((approach_speed(2.0, 1.0, 0.5, 0.05) - 1.0).abs() < 1e-12);
        assert!((approach_speed(0.5, 1.0, 0.5, 0.05) - 0.5).abs() < 1e-12);
        assert_eq!(approach_speed(1e-6, 1.0, 0.5, 0.05), 0.05);
        // From 0.2 m/s at 0.5 m/s2 every 0.1 s: 0.15, 0.1, 0.05 m/s for 0.1 s each.
        assert!((braking_distance(0.2, 0.5, 0.1) - 0.03).abs() < 1e-12);
        assert_eq!(braking_distance(0.0, 0.5, 0.1), 0.0);
    }

    #[test]
    fn clamp_respects_every_limit() {
        let limits = Limits::of(&Robot::AMIGA);
        let prev = Command { speed_mps: 0.2, yaw_rate_rps: 0.0 };
        let c = limits.clamp(prev, Command { speed_mps: 5.0, yaw_rate_rps: -9.0 }, 0.1);
        assert!(limits.admits(prev, c, 0.1));
        assert!((c.speed_mps - 0.25).abs() < 1e-12);
    }
}
