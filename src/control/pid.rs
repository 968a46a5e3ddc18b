//! The row switch of the paper, executed by PID: exit the row until the whole robot is on the
//! headland (or in the alley), turn 90 deg in place, drive straight along the headland to the
//! target lane, turn 90 deg, enter the lane forward or reversing as the next heading requires.
//! A turn-around (same lane) is exit, turn 180 deg, enter.
//!
//! Each stage is a small primitive: follow a straight line to a point (heading PID with a
//! lateral correction) or turn in place to a yaw (heading PID).

use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, PI};

use serde::Serialize;

use super::{Command, ControlConfig, FieldPose, Limits, approach_speed, time_to_brake, wrap};

/// PID gains of the row switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PidConfig {
    pub heading_kp: f64,
    pub heading_ki: f64,
    pub heading_kd: f64,
    /// Heading correction per metre of lateral error while driving a line (rad/m).
    pub lateral_gain: f64,
    /// A turn in place ends within this of its yaw.
    pub turn_tol_rad: f64,
}

impl Default for PidConfig {
    fn default() -> Self {
        PidConfig {
            heading_kp: 2.5,
            heading_ki: 0.05,
            heading_kd: 0.05,
            lateral_gain: 1.0,
            turn_tol_rad: 1.0_f64.to_radians(),
        }
    }
}

/// A turn in place is done once within its tolerance and its yaw rate below this.
pub const TURN_DONE_RPS: f64 = 0.05;

/// A textbook PID on one error signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    kp: f64,
    ki: f64,
    kd: f64,
    integral: f64,
    previous: Option<f64>,
}

impl Pid {
    pub fn new(kp: f64, ki: f64, kd: f64) -> Pid {
        Pid { kp, ki, kd, integral: 0.0, previous: None }
    }

    pub fn step(&mut self, error: f64, dt_s: f64) -> f64 {
        self.integral = (self.integral + error * dt_s).clamp(-1.0, 1.0);
        let derivative = self.previous.map_or(0.0, |p| (error - p) / dt_s);
        self.previous = Some(error);
        self.kp * error + self.ki * self.integral + self.kd * derivative
    }
}

/// One stage of a row switch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Stage {
    /// Drive the straight line through `from` towards `to`, facing along it (`forward`) or
    /// away from it (reversing), and stop at `to`.
    Line { from: (f64, f64), to: (f64, f64), forward: bool },
    /// Turn in place to `yaw_rad`.
    Turn { yaw_rad: f64 },
}

/// A row switch in progress.
#[derive(Debug, Clone)]
pub struct Switch {
    stages: VecDeque<Stage>,
    heading: Pid,
}

/// The yaw of facing up (+y) or down the rows.
pub fn facing_yaw(up: bool) -> f64 {
    if up { FRAC_PI_2 } else { -FRAC_PI_2 }
}

impl Switch {
    /// The stages of a switch at `crossing_y_m` from the lane at `from_x_m` (where the robot now
    /// stands, facing `from_up`) to the lane at `to_x_m`, ending there facing `to_up` at
    /// `crossing_y_m`. `exit_y_m` is where the whole robot is clear of the rows.
    pub fn plan(
        config: &ControlConfig,
        from_x_m: f64,
        to_x_m: f64,
        crossing_y_m: f64,
        exit_y_m: f64,
        from_up: bool,
        to_up: bool,
    ) -> Switch {
        let mut stages = VecDeque::new();
        let out_up = exit_y_m > crossing_y_m;
        if (exit_y_m - crossing_y_m).abs() > 1e-9 {
            // Leaving the rows: forward when facing the way out.
            stages.push_back(Stage::Line {
                from: (from_x_m, crossing_y_m),
                to: (from_x_m, exit_y_m),
                forward: from_up == out_up,
            });
        }
        if (to_x_m - from_x_m).abs() > 1e-9 {
            let east = to_x_m > from_x_m;
            stages.push_back(Stage::Turn { yaw_rad: if east { 0.0 } else { PI } });
            stages.push_back(Stage::Line {
                from: (from_x_m, exit_y_m),
                to: (to_x_m, exit_y_m),
                forward: true,
            });
        }
        stages.push_back(Stage::Turn { yaw_rad: facing_yaw(to_up) });
        if (exit_y_m - crossing_y_m).abs() > 1e-9 {
            // Back in: forward when facing into the rows.
            stages.push_back(Stage::Line {
                from: (to_x_m, exit_y_m),
                to: (to_x_m, crossing_y_m),
                forward: to_up != out_up,
            });
        }
        let p = config.pid;
        Switch { stages, heading: Pid::new(p.heading_kp, p.heading_ki, p.heading_kd) }
    }

    /// The stages of a switch by corners, around a headland obstacle: from the lane at
    /// `from_x_m` (at `crossing_y_m`, facing `from_up`) straight out to the first corner, at each
    /// corner a turn in place to its yaw and a straight line (forward or reversing, as that
    /// yaw faces) to the next, and from the last straight in to `(to_x_m, crossing_y_m)`.
    /// `corners` are `(x, y, yaw)`.
    pub fn by_corners(
        config: &ControlConfig,
        from_x_m: f64,
        to_x_m: f64,
        crossing_y_m: f64,
        from_up: bool,
        corners: &[(f64, f64, f64)],
    ) -> Switch {
        let mut stages = VecDeque::new();
        let mut at = (from_x_m, crossing_y_m);
        let mut yaw_rad = facing_yaw(from_up);
        let ends = corners.iter().map(|&(x_m, y_m, yaw_rad)| ((x_m, y_m), Some(yaw_rad)));
        for (to, turn) in ends.chain(std::iter::once(((to_x_m, crossing_y_m), None))) {
            let (dx, dy) = (to.0 - at.0, to.1 - at.1);
            if dx.hypot(dy) > 1e-9 {
                let forward = dx * yaw_rad.cos() + dy * yaw_rad.sin() > 0.0;
                stages.push_back(Stage::Line { from: at, to, forward });
            }
            at = to;
            if let Some(next_rad) = turn {
                stages.push_back(Stage::Turn { yaw_rad: next_rad });
                yaw_rad = next_rad;
            }
        }
        let p = config.pid;
        Switch { stages, heading: Pid::new(p.heading_kp, p.heading_ki, p.heading_kd) }
    }

    /// The stage being executed, if any is left.
    pub fn stage(&self) -> Option<&Stage> {
        self.stages.front()
    }

    /// The stages left, the one being executed first.
    pub fn stages(&self) -> impl Iterator<Item = &Stage> {
        self.stages.iter()
    }

    /// Metres of the lines left.
    pub fn lines_m(&self) -> f64 {
        self.stages()
            .map(|stage| match *stage {
                Stage::Line { from, to, .. } => (to.0 - from.0).hypot(to.1 - from.1),
                Stage::Turn { .. } => 0.0,
            })
            .sum()
    }

    /// The next command, or `None` once every stage is done (and the robot has stopped).
    pub fn command(
        &mut self,
        est: FieldPose,
        previous: Command,
        limits: &Limits,
        config: &ControlConfig,
    ) -> Option<Command> {
        let dt_s = config.dt_s;
        loop {
            let stage = *self.stages.front()?;
            let wanted = match stage {
                Stage::Turn { yaw_rad } => {
                    let error = wrap(yaw_rad - est.yaw_rad);
                    if error.abs() <= config.pid.turn_tol_rad
                        && previous.yaw_rate_rps.abs() < TURN_DONE_RPS
                    {
                        None
                    } else {
                        Some(Command {
                            speed_mps: 0.0,
                            yaw_rate_rps: self.heading.step(error, dt_s),
                        })
                    }
                }
                Stage::Line { from, to, forward } => {
                    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
                    let length_m = dx.hypot(dy).max(1e-9);
                    let (tx, ty) = (dx / length_m, dy / length_m);
                    let remaining_m = (to.0 - est.x_m) * tx + (to.1 - est.y_m) * ty;
                    if time_to_brake(remaining_m, previous.speed_mps, limits.accel_mps2, dt_s) {
                        None
                    } else {
                        let face = if forward { ty.atan2(tx) } else { (-ty).atan2(-tx) };
                        // Lateral offset to the left of the facing direction.
                        let (fx, fy) = (face.cos(), face.sin());
                        let lateral_m = fx * (est.y_m - to.1) - fy * (est.x_m - to.0);
                        let sign = if forward { 1.0 } else { -1.0 };
                        let wanted_heading = -sign * (config.pid.lateral_gain * lateral_m).atan();
                        let error = wrap(wanted_heading - wrap(est.yaw_rad - face));
                        let top_mps =
                            if forward { limits.speed_mps } else { limits.reverse_speed_mps };
                        let speed_mps = approach_speed(
                            remaining_m,
                            top_mps,
                            limits.accel_mps2,
                            config.creep_mps,
                        );
                        Some(Command {
                            speed_mps: sign * speed_mps,
                            yaw_rate_rps: self.heading.step(error, dt_s),
                        })
                    }
                }
            };
            match wanted {
                Some(command) => return Some(limits.clamp(previous, command, dt_s)),
                None => {
                    // Stage done: stop before the next one, which may go the other way.
                    if previous.speed_mps.abs() > 1e-9 || previous.yaw_rate_rps.abs() > 1e-9 {
                        return Some(limits.clamp(previous, Command::default(), dt_s));
                    }
                    self.stages.pop_front();
                    let p = config.pid;
                    self.heading = Pid::new(p.heading_kp, p.heading_ki, p.heading_kd);
                }
            }
        }
    }
}
