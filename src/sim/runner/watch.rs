//! The estimate's plausibility on a real robot: what a filter can get wrong while its own
//! health flags (converged, a small sigma, fresh messages) say all is well. At every control
//! period the runner shows the [`Watch`] the pose the checks use, the time, the command just
//! sent, the lane being followed and the velocity the filter reports; the watch says why the
//! estimate cannot be trusted, if it cannot. Each rule is a fault (zero twist at once, the
//! run paused until the operator resumes):
//!
//! - **a jump**: a step between two estimates larger than the robot can move in the time
//!   between them: the fastest command of the last [`LAG_S`] (the drive lags its commands)
//!   for that time (once commanded to rest, at most through the lag and the braking), times
//!   [`SPEED_MARGIN`], plus [`JUMP_SLACK_M`] of noise; the same for the heading;
//! - **a freeze**: over the last [`FREEZE_WINDOW_S`] the commands would have moved the robot
//!   at least [`FREEZE_MIN_M`] (or turned it [`FREEZE_MIN_RAD`]) and the estimate moved less
//!   than [`FREEZE_FRACTION`] of that: a filter repeating one pose, or a robot that is stuck;
//! - **a velocity that disagrees with the motion**: over the same window, the filter's own
//!   velocity and the speed of its pose differ by more than [`VELOCITY_TOLERANCE_MPS`] plus
//!   half the larger (only where the vehicle reports a velocity);
//! - **a pose no lane following reaches**: while following a lane, a cross-track error over
//!   half the row spacing (the centre over a row) or a heading error over
//!   [`MAX_HEADING_ERROR_RAD`];
//! - **a pose off the field**: beside the outer lanes among the rows, or beyond the
//!   headlands, or not a number.
//!
//! The simulator's truth cannot jump or freeze, so the runner asks the watch only of a
//! vehicle with a link (a real robot), as it does the geofence.

use std::collections::VecDeque;

use crate::control::{Command, Limits, wrap};
use crate::field::Field;
use crate::robot::FieldPose;

use super::super::vehicle::BodyVelocity;

/// How long the drive may lag its commands: the robot can still be moving as fast as any
/// command of this long ago.
pub const LAG_S: f64 = 1.0;
/// The robot's speed over the commanded one (wheel slip, a downhill).
pub const SPEED_MARGIN: f64 = 1.5;
/// Position noise a good estimate may show between two periods (a 5 cm sigma gate: 5 sigma).
pub const JUMP_SLACK_M: f64 = 0.25;
/// Heading noise a good estimate may show between two periods.
pub const JUMP_SLACK_RAD: f64 = 0.175;
/// The window the freeze and velocity rules look over.
pub const FREEZE_WINDOW_S: f64 = 1.0;
/// Motion the commands must have asked for, over the window, before a freeze is called.
pub const FREEZE_MIN_M: f64 = 0.3;
pub const FREEZE_MIN_RAD: f64 = 0.35;
/// The share of the commanded motion an estimate must show.
pub const FREEZE_FRACTION: f64 = 0.25;
/// How far the filter's velocity and its pose's speed may differ, plus half the larger.
pub const VELOCITY_TOLERANCE_MPS: f64 = 0.25;
/// The largest heading error lane following can have (the MPC holds it to a few degrees).
pub const MAX_HEADING_ERROR_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;

/// The lane being followed: its centre line and the way the robot faces along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Following {
    pub lane_x_m: f64,
    pub facing_yaw_rad: f64,
}

/// One control period as the watch sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub time_s: f64,
    pub pose_in_field: FieldPose,
    /// The command in force since the period before (the last one sent).
    pub command: Command,
    pub following: Option<Following>,
    pub velocity: Option<BodyVelocity>,
}

/// The last periods of a run, as far back as the rules look.
#[derive(Debug, Default)]
pub struct Watch {
    recent: VecDeque<Observation>,
}

impl Watch {
    /// Forgets the past: after the operator resumed, the estimate is taken as it is (the
    /// operator saw the fault and the robot's place).
    pub fn reset(&mut self) {
        self.recent.clear();
    }

    /// Checks `now` against the periods before it, then keeps it; `Some`: why the estimate
    /// cannot be trusted.
    pub fn observe(&mut self, now: Observation, field: &Field, limits: &Limits) -> Option<String> {
        let why = off_field(field, now.pose_in_field)
            .or_else(|| unreachable_error(field, &now))
            .or_else(|| self.jump(&now, limits))
            .or_else(|| self.frozen(&now))
            .or_else(|| self.velocity_disagrees(&now));
        self.recent.push_back(now);
        let horizon = LAG_S.max(FREEZE_WINDOW_S) + 0.5;
        while self.recent.front().is_some_and(|o| now.time_s - o.time_s > horizon) {
            self.recent.pop_front();
        }
        why
    }

    /// The commands in force since `time_s` (and now's), which the drive may still follow.
    fn commands_since<'a>(
        &'a self,
        time_s: f64,
        now: &'a Observation,
    ) -> impl Iterator<Item = &'a Command> {
        self.recent.iter().filter(move |o| o.time_s >= time_s).chain([now]).map(|o| &o.command)
    }

    fn jump(&self, now: &Observation, limits: &Limits) -> Option<String> {
        let last = self.recent.back()?;
        let dt_s = (now.time_s - last.time_s).max(0.0);
        let since = last.time_s - LAG_S;
        let speed_mps =
            self.commands_since(since, now).map(|c| c.speed_mps.abs()).fold(0.0, f64::max);
        let yaw_rps =
            self.commands_since(since, now).map(|c| c.yaw_rate_rps.abs()).fold(0.0, f64::max);
        // Commanded to rest, the robot moves only through its lag and its braking.
        let reach = |rate: f64, accel: f64| {
            let going = rate * dt_s;
            let moving = now.command != Command::default();
            let braking = rate * LAG_S + rate * rate / (2.0 * accel.max(1e-3));
            SPEED_MARGIN * if moving { going } else { going.min(braking) }
        };
        let allowed_m = reach(speed_mps, limits.accel_mps2) + JUMP_SLACK_M;
        let allowed_rad = reach(yaw_rps, limits.yaw_accel_rps2) + JUMP_SLACK_RAD;
        let (a, b) = (last.pose_in_field, now.pose_in_field);
        let step_m = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        let turn_rad = wrap(b.yaw_rad - a.yaw_rad).abs();
        if step_m > allowed_m {
            Some(format!(
                "the estimate jumped {step_m:.2} m in {dt_s:.2} s (the robot can move at most \
                 {allowed_m:.2} m): check the filter and the GPS"
            ))
        } else if turn_rad > allowed_rad {
            Some(format!(
                "the estimate's heading jumped {:.0} deg in {dt_s:.2} s (the robot can turn at \
                 most {:.0} deg): check the filter",
                turn_rad.to_degrees(),
                allowed_rad.to_degrees()
            ))
        } else {
            None
        }
    }

    /// The observation that opens the window ending at `now`, once the window is full.
    fn window_start(&self, now: &Observation) -> Option<&Observation> {
        let first = self.recent.iter().find(|o| now.time_s - o.time_s <= FREEZE_WINDOW_S)?;
        let full = self.recent.front().is_some_and(|o| now.time_s - o.time_s >= FREEZE_WINDOW_S);
        full.then_some(first)
    }

    fn frozen(&self, now: &Observation) -> Option<String> {
        let start = self.window_start(now)?;
        let mut asked_m = 0.0;
        let mut asked_rad = 0.0;
        let mut previous = start;
        for o in self.recent.iter().filter(|o| o.time_s > start.time_s).chain([now]) {
            let dt_s = o.time_s - previous.time_s;
            asked_m += o.command.speed_mps.abs() * dt_s;
            asked_rad += o.command.yaw_rate_rps.abs() * dt_s;
            previous = o;
        }
        let (a, b) = (start.pose_in_field, now.pose_in_field);
        let moved_m = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        let turned_rad = wrap(b.yaw_rad - a.yaw_rad).abs();
        let window_s = now.time_s - start.time_s;
        if asked_m >= FREEZE_MIN_M && moved_m < FREEZE_FRACTION * asked_m {
            Some(format!(
                "the estimate moved {moved_m:.2} m in {window_s:.1} s while the robot was \
                 commanded {asked_m:.2} m: a frozen filter or a stuck robot"
            ))
        } else if asked_rad >= FREEZE_MIN_RAD && turned_rad < FREEZE_FRACTION * asked_rad {
            Some(format!(
                "the estimate turned {:.0} deg in {window_s:.1} s while the robot was commanded \
                 {:.0} deg: a frozen filter or a stuck robot",
                turned_rad.to_degrees(),
                asked_rad.to_degrees()
            ))
        } else {
            None
        }
    }

    fn velocity_disagrees(&self, now: &Observation) -> Option<String> {
        let start = self.window_start(now)?;
        let window: Vec<&Observation> =
            self.recent.iter().filter(|o| o.time_s >= start.time_s).chain([now]).collect();
        let reported: Vec<f64> =
            window.iter().filter_map(|o| o.velocity.map(|v| v.forward_mps.abs())).collect();
        if reported.len() < window.len() {
            return None;
        }
        let reported_mps = reported.iter().sum::<f64>() / reported.len() as f64;
        let (a, b) = (start.pose_in_field, now.pose_in_field);
        let window_s = (now.time_s - start.time_s).max(1e-3);
        let pose_mps = (b.x_m - a.x_m).hypot(b.y_m - a.y_m) / window_s;
        let tolerance = VELOCITY_TOLERANCE_MPS + 0.5 * reported_mps.max(pose_mps);
        ((reported_mps - pose_mps).abs() > tolerance).then(|| {
            format!(
                "the filter reports {reported_mps:.2} m/s but its pose moves at {pose_mps:.2} \
                 m/s: check the filter"
            )
        })
    }
}

/// A pose beside the outer lanes among the rows, beyond the headlands, or not a number.
fn off_field(field: &Field, pose: FieldPose) -> Option<String> {
    if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.yaw_rad.is_finite()) {
        return Some("the estimate is not a number: check the filter".to_string());
    }
    let (first, last) = (*field.lanes().start(), *field.lanes().end());
    let half = field.row_spacing_m() / 2.0;
    let (left_m, right_m) = (field.lane_x_m(first) - half, field.lane_x_m(last) + half);
    let (length_m, headland_m) = (field.row_length_m(), field.headland_m());
    let among_rows = (0.0..=length_m).contains(&pose.y_m);
    if pose.y_m < -headland_m || pose.y_m > length_m + headland_m {
        Some(format!(
            "the estimate is {:.1} m beyond the headland (y {:.1} m): check the filter",
            if pose.y_m < 0.0 { -headland_m - pose.y_m } else { pose.y_m - length_m - headland_m },
            pose.y_m
        ))
    } else if among_rows && (pose.x_m < left_m || pose.x_m > right_m) {
        let off = if pose.x_m < left_m { left_m - pose.x_m } else { pose.x_m - right_m };
        Some(format!(
            "the estimate is {off:.1} m outside the field among the rows (x {:.1} m): check \
             the filter",
            pose.x_m
        ))
    } else {
        None
    }
}

/// A cross-track or heading error no lane following can reach.
fn unreachable_error(field: &Field, now: &Observation) -> Option<String> {
    let lane = now.following?;
    let cross_m = (now.pose_in_field.x_m - lane.lane_x_m).abs();
    let bound_m = field.row_spacing_m() / 2.0;
    let heading_rad = wrap(now.pose_in_field.yaw_rad - lane.facing_yaw_rad).abs();
    if cross_m > bound_m {
        Some(format!(
            "the estimate is {cross_m:.2} m off the lane's centre (lane following never goes \
             beyond half the row spacing, {bound_m:.2} m): check the filter"
        ))
    } else if heading_rad > MAX_HEADING_ERROR_RAD {
        Some(format!(
            "the estimate faces {:.0} deg off the lane (lane following never goes beyond {:.0} \
             deg): check the filter",
            heading_rad.to_degrees(),
            MAX_HEADING_ERROR_RAD.to_degrees()
        ))
    } else {
        None
    }
}

#[cfg(test)]
#[path = "watch_tests.rs"]
mod tests;
