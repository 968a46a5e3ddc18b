//! Executing a program's phases: following a lane by MPC ([`LaneFollower`]), switching rows
//! by PID ([`Switch`]), and standing at a sample, each one control period at a time through
//! the runner's [`Runner::step`], stopping where a directive asks.

use crate::control::mpc::LaneFollower;
use crate::control::pid::facing_yaw;
use crate::control::{Command, wrap};
use crate::planner::{Corner, Heading};
use crate::program::{Phase, Trip};
use crate::robot::FieldPose;

use super::measure::{PhaseStats, Problem};
use super::watch::Following;
use super::{Event, Runner, Supervisor, Vehicle};
use crate::sim::SampleSite;
use crate::timing::{row_switch, switch_pieces};

impl<V: Vehicle + ?Sized, S: Supervisor> Runner<'_, V, S> {
    /// Lateral distance from the lane a phase ends in.
    pub(super) fn lateral_error(&self, phase: &Phase, end: FieldPose) -> f64 {
        let lane = match phase {
            Phase::FollowLane { lane, .. } => *lane,
            Phase::SwitchLane { to_lane, .. } => *to_lane,
            Phase::Sample { .. } => return 0.0,
        };
        (end.x_m - self.mission.field.lane_x_m(lane)).abs()
    }

    pub(super) fn heading_error(&self, pose: FieldPose) -> f64 {
        wrap(pose.yaw_rad - facing_yaw(self.s.drive.facing_up)).abs()
    }

    /// Steps a phase may take before it is called stuck.
    pub(super) fn step_budget(&self, length_m: f64) -> usize {
        let slowest =
            self.mission.robot.reverse_speed_mps.min(self.mission.robot.speed_mps).max(0.01);
        ((5.0 * length_m / slowest + 120.0) / self.config.control.dt_s) as usize
    }

    /// Follows the lane to `to_y_m` by MPC, braking into the stop; a pause brakes to rest in
    /// the lane and waits, a skip, replan or detach leaves the phase there.
    pub(super) fn follow_lane(
        &mut self,
        lane: u32,
        to_y_m: f64,
        up: bool,
        forward: bool,
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let lane_x_m = self.mission.field.lane_x_m(lane);
        let follower = LaneFollower::new(lane_x_m, to_y_m, up, forward);
        let facing_yaw_rad = follower.facing_yaw();
        self.s.drive.facing_up = up;
        self.s.drive.following = Some(Following { lane_x_m, facing_yaw_rad });
        let start = self.vehicle.true_pose();
        let mut budget = self.step_budget((to_y_m - start.y_m).abs());
        loop {
            let mut arrived = true;
            while budget > 0 {
                budget -= 1;
                let est = self.estimate();
                let command =
                    match follower.command(est, self.s.drive.previous, &self.s.drive.limits, &c) {
                        None => break,
                        Some(Ok(command)) => command,
                        Some(Err(e)) => {
                            let (time_s, pose) = (self.vehicle.time_s(), self.vehicle.true_pose());
                            stats.flag(Problem { row: None, why: e.to_string(), time_s, pose });
                            break;
                        }
                    };
                self.step(command, stats, false);
                let truth = self.vehicle.true_pose();
                let xte = (truth.x_m - lane_x_m).abs();
                self.s.measure.xte_now_m = xte;
                stats.lane_step(xte, wrap(truth.yaw_rad - facing_yaw_rad).abs());
                let p = self.s.op.pending;
                if p.pause || p.leaves_trip() {
                    arrived = false;
                    break;
                }
            }
            self.stop(stats, false);
            let p = self.s.op.pending;
            if arrived || p.leaves_trip() {
                break;
            }
            // Paused in the lane: wait, then drive on (or leave the trip).
            self.hold();
            if self.s.op.pending.leaves_trip() {
                break;
            }
        }
        self.s.drive.following = None;
        self.s.measure.lane_phase(stats);
    }

    /// Switches rows by PID: the plain manoeuvre, or the corners of a switch around an
    /// obstacle. Finished before a skip or replan; a pause or detach stops it where it is.
    /// The switch is [`row_switch`]'s, the stages the time model times.
    pub(super) fn switch_lane(
        &mut self,
        crossing_y_m: f64,
        lanes: (u32, u32),
        up: bool,
        via: &[Corner],
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let corners: Vec<(f64, f64, f64)> =
            via.iter().map(|k| (k.x_m, k.y_m, k.yaw_deg.to_radians())).collect();
        let (field, robot) = (&self.mission.field, &self.mission.robot);
        let ways = (self.s.drive.facing_up, up);
        let mut switch = row_switch(&c, field, robot, crossing_y_m, lanes, ways, &corners);
        stats.pieces = switch_pieces(&switch, facing_yaw(self.s.drive.facing_up));
        let budget = self.step_budget(switch.lines_m() + 10.0);
        for _ in 0..budget {
            let est = self.estimate();
            let Some(command) =
                switch.command(est, self.s.drive.previous, &self.s.drive.limits, &c)
            else {
                break;
            };
            self.step(command, stats, true);
            // A row switch is finished before a skip or replan (the planners start in a
            // lane); a pause or a detach stops it where it is.
            if self.s.op.pending.pause || self.s.op.pending.detach.is_some() {
                self.stop(stats, true);
                if self.s.op.pending.detach.is_some() {
                    return;
                }
                // A skip or replan waits for the switch's end: until then only a resume
                // drives on.
                self.hold_until_resumed();
                if self.s.op.pending.detach.is_some() {
                    return;
                }
            }
        }
        if switch.stage().is_some() {
            let why = "the row switch did not finish in time".to_string();
            let (time_s, pose) = (self.vehicle.time_s(), self.vehicle.true_pose());
            stats.flag(Problem { row: None, why, time_s, pose });
        }
        self.stop(stats, true);
        self.s.drive.facing_up = up;
    }

    /// Takes the sample at the trip's end, trying again as the mission's `on_sample_failure`
    /// allows: an attempt whose stop was out of tolerance drives back to the sample first.
    /// Returns the last attempt's result and the number of attempts.
    pub(super) fn sample(
        &mut self,
        trip: &Trip,
        site: SampleAt<'_>,
        stats: &mut PhaseStats,
    ) -> (Result<(), String>, u32) {
        let of = 1 + u32::from(self.mission.on_sample_failure.retries);
        let mut attempt = 1;
        loop {
            let (result, stood_wrong) = self.attempt(trip, &site);
            let Err(why) = result else { return (Ok(()), attempt) };
            if attempt == of || self.s.op.pending.detach.is_some() {
                return (Err(why), attempt);
            }
            let time_s = self.vehicle.time_s();
            let visit = self.s.cursor.samples.len() + 1;
            let (sample, label) = (site.index, site.label.map(str::to_string));
            self.emit(Event::SampleAttempt { time_s, visit, sample, label, attempt, of, why });
            attempt += 1;
            if stood_wrong {
                let up = trip.end.heading == Heading::Up;
                let ahead = (site.y_m - self.vehicle.true_pose().y_m) * if up { 1.0 } else { -1.0 };
                self.follow_lane(trip.end.lane, site.y_m, up, ahead >= 0.0, stats);
                if self.s.op.pending.detach.is_some() {
                    let why = "not taken: the run was left at the sample".to_string();
                    return (Err(why), attempt);
                }
            }
        }
    }

    /// One attempt: checks that the robot stands at the sample with the row on the arm
    /// side, then takes the sample (the vehicle's [`Vehicle::sample`]: the simulator's dwell,
    /// a real robot's arm); a robot that does not stand right dwells without sampling.
    /// Returns the result and whether it failed because of where the robot stood.
    fn attempt(&mut self, trip: &Trip, site: &SampleAt<'_>) -> (Result<(), String>, bool) {
        let SampleAt { index, label, row, y_m, dwell_s } = *site;
        let pose = self.vehicle.true_pose();
        let field = &self.mission.field;
        let lane_x_m = field.lane_x_m(trip.end.lane);
        let tol_m = self.config.sample_tol_m;
        let heading = wrap(pose.yaw_rad - facing_yaw(trip.end.heading == Heading::Up)).abs();
        let reach_m = self.mission.robot.arm_reach_m;
        let stop = if (pose.y_m - y_m).abs() > tol_m {
            Err(format!(
                "stopped {:.3} m from the sample's y (tolerance {tol_m} m)",
                (pose.y_m - y_m).abs()
            ))
        } else if (pose.x_m - lane_x_m).abs() > tol_m {
            Err(format!(
                "stopped {:.3} m off lane {}'s centre (tolerance {tol_m} m)",
                (pose.x_m - lane_x_m).abs(),
                trip.end.lane
            ))
        } else if (pose.x_m - field.row_x_m(row)).abs() > reach_m {
            let d = (pose.x_m - field.row_x_m(row)).abs();
            Err(format!("row {row} is {d:.2} m away, beyond the arm's reach of {reach_m} m"))
        } else if heading > 10.0_f64.to_radians() {
            Err(format!(
                "stopped {:.1} deg askew; the row is not on the arm's side",
                heading.to_degrees()
            ))
        } else {
            Ok(())
        };
        // A tick at the dwell, so a supervisor sees and paces the sampling, to the dwell's end:
        // an operator who leaves meanwhile leaves at once, the sample not taken.
        self.s.cursor.dwell_ahead_s = dwell_s;
        self.poll();
        self.s.cursor.dwell_ahead_s = 0.0;
        // A real robot's arm waits out a fault (a stale or uncertain estimate, a lost link):
        // the run holds until the operator resumes. The simulator has none.
        while self.s.op.pending.detach.is_none() && self.faulted(false) {
            self.hold_until_resumed();
        }
        if stop.is_ok() && self.s.op.pending.detach.is_some() {
            return (Err("not taken: the run was left at the sample".to_string()), false);
        }
        match stop {
            Ok(()) => {
                let pose_in_field = self.vehicle.true_pose();
                let site = SampleSite { index, label, row, y_m, pose_in_field };
                (self.vehicle.sample(&site, dwell_s), false)
            }
            Err(why) => {
                self.vehicle.send(Command::default());
                self.vehicle.advance(dwell_s);
                (Err(why), true)
            }
        }
    }
}

/// A sample phase's sample: the mission's number (1-based; 0 for none), label, row and y.
#[derive(Clone, Copy)]
pub(super) struct SampleAt<'a> {
    pub index: usize,
    pub label: Option<&'a str>,
    pub row: u32,
    pub y_m: f64,
    pub dwell_s: f64,
}
