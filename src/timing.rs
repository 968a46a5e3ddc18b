//! The time model: how long the robot takes over each piece of a program, as the runner's
//! controllers drive it. It is the one definition of a phase's time: the program's estimate
//! (each phase's `duration_s`), a plan's time ([`crate::planner::Leg::time_s`]), `astar`'s
//! fastest plans and the tour's cost matrix (the time graph), the budget check, the UI's ETA
//! and the replan preview all read it, and nothing else divides a distance by a speed.
//!
//! Every drive of the runner starts and ends at rest: a lane followed by MPC, and each line of
//! a PID row switch, speed up at `accel_mps2`, cruise, and slow into their stop along the
//! controllers' own approach law ([`approach_speed`], with [`time_to_brake`] deciding the
//! brake), one command every control period. A turn in place is the switch's heading PID
//! against the yaw-rate and yaw-acceleration limits, to its tolerance. Here those laws are
//! run in one dimension, tick by tick with the same functions and limits, so the model is
//! what the controllers do less only the noise: no constant of its own to drift from them.
//! A row switch's time is the sum over the very stages the runner executes
//! ([`row_switch`] builds them for both).
//!
//! Architecture invariant: `timing` knows only `field`, `robot` and `control`; the planners,
//! the program and the runner read it, it reads none of them.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::control::pid::{Pid, Stage, Switch, TURN_DONE_RPS, facing_yaw};
use crate::control::{Command, ControlConfig, Limits, approach_speed, time_to_brake, wrap};
use crate::field::Field;
use crate::robot::Robot;

/// How close the estimate comes to the run: a mission's estimate is within this share of
/// the simulated run's time on every bundled mission and on the random missions of
/// `tests/timing.rs`. A time budget kept by less than this is a warning.
pub const ESTIMATE_TOLERANCE: f64 = 0.03;

/// How long the robot takes, with the controllers it is driven by.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeModel {
    robot: Robot,
    control: ControlConfig,
    limits: Limits,
    /// Lanes followed by MPC, forward and reversing; a row switch's lines, the same.
    lanes: [Cruise; 2],
    switch_lines: [Cruise; 2],
    turn_90_s: f64,
    turn_180_s: f64,
}

/// Which controller drives a straight: they stop alike, but a row switch's line that stops
/// a hair short of its end creeps on to it ([`Switch::command`] asks the line again from
/// rest), where a lane followed by MPC is done once it has braked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Straight {
    Lane,
    SwitchLine,
}

/// A rest-to-rest straight long enough to cruise: from `full_m` on, each metre more is one
/// metre at `top_mps`, after `overhead_s` of speeding up and slowing into the stop (the
/// mean over where the control periods fall, which moves the stop by up to a period).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cruise {
    top_mps: f64,
    full_m: f64,
    overhead_s: f64,
}

impl TimeModel {
    /// The time model of `robot` driven by controllers set up as `control`.
    pub fn new(robot: &Robot, control: &ControlConfig) -> TimeModel {
        let limits = Limits::of(robot);
        let unset = Cruise { top_mps: 0.0, full_m: 0.0, overhead_s: 0.0 };
        let mut model = TimeModel {
            robot: *robot,
            control: *control,
            limits,
            lanes: [unset; 2],
            switch_lines: [unset; 2],
            turn_90_s: 0.0,
            turn_180_s: 0.0,
        };
        let tops = [limits.speed_mps, limits.reverse_speed_mps];
        model.lanes = tops.map(|top_mps| model.cruise(top_mps, Straight::Lane));
        model.switch_lines = tops.map(|top_mps| model.cruise(top_mps, Straight::SwitchLine));
        model.turn_90_s = model.simulate_turn(PI / 2.0);
        model.turn_180_s = model.simulate_turn(PI);
        model
    }

    /// The time model of `robot` with the controllers furrow drives every robot with
    /// ([`ControlConfig::default`], as the simulator and the live run use).
    pub fn of(robot: &Robot) -> TimeModel {
        TimeModel::new(robot, &ControlConfig::default())
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn control(&self) -> &ControlConfig {
        &self.control
    }

    /// Seconds of following a lane for `length_m` from rest to rest, forward or reversing.
    pub fn lane_s(&self, length_m: f64, forward: bool) -> f64 {
        self.straight_s(length_m, forward, Straight::Lane)
    }

    /// Seconds of one straight line of a row switch, `length_m` from rest to rest.
    pub fn switch_line_s(&self, length_m: f64, forward: bool) -> f64 {
        self.straight_s(length_m, forward, Straight::SwitchLine)
    }

    /// The length from which a straight cruises: each metre more of it is a metre at top
    /// speed. The same for lanes and a switch's lines, forward or reversing as asked.
    pub fn cruise_m(&self, forward: bool) -> f64 {
        self.lanes[usize::from(!forward)].full_m
    }

    /// Seconds of a turn in place by `angle_rad` (either way), from rest to rest.
    pub fn turn_s(&self, angle_rad: f64) -> f64 {
        let angle_rad = wrap(angle_rad).abs();
        if (angle_rad - PI / 2.0).abs() < 1e-9 {
            self.turn_90_s
        } else if (angle_rad - PI).abs() < 1e-9 {
            self.turn_180_s
        } else {
            self.simulate_turn(angle_rad)
        }
    }

    /// Seconds of a turn in place by 90 degrees: each turn of a plain row switch.
    pub fn turn_90_s(&self) -> f64 {
        self.turn_90_s
    }

    /// Seconds of a turn-around in place.
    pub fn turn_180_s(&self) -> f64 {
        self.turn_180_s
    }

    /// Seconds standing at a sample: the dwell (a real robot's arm is given this long).
    pub fn dwell_s(&self) -> f64 {
        self.robot.dwell_s
    }

    /// Seconds of the stages of a row switch, the robot starting them at rest facing
    /// `from_yaw_rad`: the time of its [`switch_pieces`].
    pub fn switch_s(&self, switch: &Switch, from_yaw_rad: f64) -> f64 {
        self.pieces_s(&switch_pieces(switch, from_yaw_rad))
    }

    /// Seconds of one piece of a phase.
    pub fn piece_s(&self, piece: &Piece) -> f64 {
        match *piece {
            Piece::Lane { lane_m, forward } => self.lane_s(lane_m, forward),
            Piece::Line { line_m, forward } => self.switch_line_s(line_m, forward),
            Piece::Turn { turn_deg } => self.turn_s(turn_deg.to_radians()),
            Piece::Dwell { .. } => self.dwell_s(),
        }
    }

    /// Seconds of a phase made of `pieces`, one after another from rest to rest: the one
    /// sum every phase's estimate is ([`Phase::duration_s`](crate::program::Phase) of a
    /// lane, a row switch and a sample alike), and what `furrow calibrate` fits the robot's
    /// settings to.
    pub fn pieces_s(&self, pieces: &[Piece]) -> f64 {
        pieces.iter().map(|p| self.piece_s(p)).sum()
    }

    fn straight_s(&self, length_m: f64, forward: bool, kind: Straight) -> f64 {
        let cruises = match kind {
            Straight::Lane => &self.lanes,
            Straight::SwitchLine => &self.switch_lines,
        };
        let cruise = cruises[usize::from(!forward)];
        let length_m = length_m.abs();
        if !length_m.is_finite() {
            f64::INFINITY
        } else if length_m >= cruise.full_m {
            cruise.overhead_s + length_m / cruise.top_mps
        } else {
            self.simulate_line(length_m, cruise.top_mps, kind)
        }
    }

    /// The cruise of a straight at `top_mps`: the length from which it is reached, and the
    /// time it adds to the cruise, the mean over one period's travel of lengths from there.
    fn cruise(&self, top_mps: f64, kind: Straight) -> Cruise {
        let a = self.limits.accel_mps2;
        let dt_s = self.control.dt_s;
        if !(top_mps > 0.0 && a > 0.0 && dt_s > 0.0) {
            return Cruise { top_mps, full_m: f64::INFINITY, overhead_s: f64::INFINITY };
        }
        // Speeding up takes top²/2a; the approach law holds the top speed while the stop is
        // beyond top²/a (and a metre, where it goes as the distance left); two periods'
        // travel more lets the tick grid fall anywhere.
        let full_m = top_mps * top_mps / (2.0 * a)
            + (top_mps * top_mps / a).max(top_mps)
            + 2.0 * top_mps * dt_s;
        const PHASES: u32 = 16;
        let overhead_s = (0..PHASES)
            .map(|i| {
                let length_m = full_m + top_mps * dt_s * f64::from(i) / f64::from(PHASES);
                self.simulate_line(length_m, top_mps, kind) - length_m / top_mps
            })
            .sum::<f64>()
            / f64::from(PHASES);
        Cruise { top_mps, full_m, overhead_s }
    }

    /// A straight of `length_m` at most `top_mps`, run as the controllers run it: each
    /// period, while braking would not yet end nearest the stop, the approach speed for what
    /// is left within the acceleration limit; then braking (a lane: to rest, and done; a
    /// switch's line: a period at a time, asking again, so a stop short of the end creeps on).
    fn simulate_line(&self, length_m: f64, top_mps: f64, kind: Straight) -> f64 {
        let (limits, c) = (&self.limits, &self.control);
        let dt_s = c.dt_s;
        let most = self.most_periods(length_m / top_mps.max(1e-3));
        let (mut at_m, mut previous, mut periods) = (0.0, Command::default(), 0usize);
        while periods < most {
            let remaining_m = length_m - at_m;
            let command = if time_to_brake(remaining_m, previous.speed_mps, limits.accel_mps2, dt_s)
            {
                if previous == Command::default() || kind == Straight::Lane {
                    break;
                }
                Command::default()
            } else {
                let wanted = approach_speed(remaining_m, top_mps, limits.accel_mps2, c.creep_mps);
                Command { speed_mps: wanted.min(top_mps), yaw_rate_rps: 0.0 }
            };
            previous = clamp_forward(limits, previous, command, dt_s);
            at_m += previous.speed_mps * dt_s;
            periods += 1;
        }
        periods += self.periods_to_rest(previous);
        periods as f64 * dt_s
    }

    /// A turn in place by `angle_rad`, run as the switch's heading PID runs it: until within
    /// its tolerance with the yaw rate nearly spent, then the yaw rate brought to rest a
    /// period at a time, asking again.
    fn simulate_turn(&self, angle_rad: f64) -> f64 {
        let (limits, c) = (&self.limits, &self.control);
        let p = c.pid;
        let dt_s = c.dt_s;
        let mut pid = Pid::new(p.heading_kp, p.heading_ki, p.heading_kd);
        let most = self.most_periods(angle_rad / limits.yaw_rate_rps.max(1e-3));
        let (mut yaw_rad, mut previous, mut periods) = (0.0, Command::default(), 0usize);
        while periods < most {
            let error = wrap(angle_rad - yaw_rad);
            let command =
                if error.abs() <= p.turn_tol_rad && previous.yaw_rate_rps.abs() < TURN_DONE_RPS {
                    if previous == Command::default() {
                        break;
                    }
                    Command::default()
                } else {
                    Command { speed_mps: 0.0, yaw_rate_rps: pid.step(error, dt_s) }
                };
            previous = limits.clamp(previous, command, dt_s);
            yaw_rad += previous.yaw_rate_rps * dt_s;
            periods += 1;
        }
        periods as f64 * dt_s
    }

    /// Periods of commands towards rest until `previous` is rest, as the runner stops.
    fn periods_to_rest(&self, mut previous: Command) -> usize {
        let mut periods = 0;
        while previous != Command::default() && periods < 10_000 {
            previous = clamp_forward(&self.limits, previous, Command::default(), self.control.dt_s);
            periods += 1;
        }
        periods
    }

    /// A bound on the periods of one simulated piece, `nominal_s` at full speed: the runner
    /// gives a phase five times its time and two minutes more before calling it stuck.
    fn most_periods(&self, nominal_s: f64) -> usize {
        ((5.0 * nominal_s + 120.0) / self.control.dt_s).min(1e7) as usize
    }
}

/// One piece of a phase as the time model times it, from rest to rest, as a run's journal
/// keeps it (`{"lane_m":12.3,"forward":true}`, `{"turn_deg":90}`): a lane followed by MPC, a
/// straight line of a row switch, a turn in place (either way), or a sample's dwell. A
/// dwell's time is the model's robot's ([`TimeModel::dwell_s`]); `dwell_s` is the dwell the
/// run planned with, kept for the reader.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Piece {
    Lane { lane_m: f64, forward: bool },
    Line { line_m: f64, forward: bool },
    Turn { turn_deg: f64 },
    Dwell { dwell_s: f64 },
}

impl Piece {
    /// Whether the piece drives in reverse.
    pub fn reversing(&self) -> bool {
        matches!(*self, Piece::Lane { forward: false, .. } | Piece::Line { forward: false, .. })
    }
}

/// The pieces of a row switch's stages, the robot starting them at rest facing
/// `from_yaw_rad`: each line's length, and each turn from the yaw before it to its own
/// (wrapped: the way the heading PID turns).
pub fn switch_pieces(switch: &Switch, from_yaw_rad: f64) -> Vec<Piece> {
    let mut yaw_rad = from_yaw_rad;
    let mut pieces = Vec::new();
    for stage in switch.stages() {
        match *stage {
            Stage::Line { from, to, forward } => {
                let line_m = (to.0 - from.0).hypot(to.1 - from.1);
                pieces.push(Piece::Line { line_m, forward });
            }
            Stage::Turn { yaw_rad: to_rad } => {
                pieces.push(Piece::Turn { turn_deg: wrap(to_rad - yaw_rad).to_degrees() });
                yaw_rad = to_rad;
            }
        }
    }
    pieces
}

/// `command` within the limits from `previous`, for a line driven facing its way (speeds of
/// one sign: the reverse limit is the forward one of a robot facing the other way).
fn clamp_forward(limits: &Limits, previous: Command, command: Command, dt_s: f64) -> Command {
    let dv_mps = limits.accel_mps2 * dt_s;
    let speed_mps =
        command.speed_mps.clamp(previous.speed_mps - dv_mps, previous.speed_mps + dv_mps);
    Command { speed_mps: speed_mps.max(0.0), yaw_rate_rps: 0.0 }
}

/// Where a row switch at `crossing_y_m` turns: beyond the row end by
/// [`Robot::switch_exit_m`] at the bottom (y = 0) and top (y = the row length) row ends, so
/// the whole turning footprint is clear of the rows; in the alley itself at a cross-alley.
pub fn exit_y_m(field: &Field, robot: &Robot, crossing_y_m: f64) -> f64 {
    if crossing_y_m == 0.0 {
        -robot.switch_exit_m()
    } else if crossing_y_m == field.row_length_m() {
        field.row_length_m() + robot.switch_exit_m()
    } else {
        crossing_y_m
    }
}

/// The stages of the row switch at `crossing_y_m` from `from_lane` (the robot facing up when
/// `from_up`) to `to_lane` facing `to_up`: the plain manoeuvre ([`Switch::plan`]) or, with
/// `corners` (`(x_m, y_m, yaw_rad)`), the one around a headland obstacle
/// ([`Switch::by_corners`]). The runner executes these and the model times them.
pub fn row_switch(
    control: &ControlConfig,
    field: &Field,
    robot: &Robot,
    crossing_y_m: f64,
    (from_lane, to_lane): (u32, u32),
    (from_up, to_up): (bool, bool),
    corners: &[(f64, f64, f64)],
) -> Switch {
    let (from_x_m, to_x_m) = (field.lane_x_m(from_lane), field.lane_x_m(to_lane));
    if corners.is_empty() {
        let exit_y_m = exit_y_m(field, robot, crossing_y_m);
        Switch::plan(control, from_x_m, to_x_m, crossing_y_m, exit_y_m, from_up, to_up)
    } else {
        Switch::by_corners(control, from_x_m, to_x_m, crossing_y_m, from_up, corners)
    }
}

impl TimeModel {
    /// Seconds of the row switch at `crossing_y_m` from `from_lane` (facing up when
    /// `from_up`) to `to_lane` facing `to_up`, by `corners` if any: [`row_switch`]'s stages.
    pub fn cross_s(
        &self,
        field: &Field,
        crossing_y_m: f64,
        lanes: (u32, u32),
        (from_up, to_up): (bool, bool),
        corners: &[(f64, f64, f64)],
    ) -> f64 {
        let switch = row_switch(
            &self.control,
            field,
            &self.robot,
            crossing_y_m,
            lanes,
            (from_up, to_up),
            corners,
        );
        self.switch_s(&switch, facing_yaw(from_up))
    }
}

#[cfg(test)]
mod tests;
