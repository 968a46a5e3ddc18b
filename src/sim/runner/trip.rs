//! One trip of a program: its phases driven in order, each reported as it ends (what it
//! measured, its first problem), a pause held between them, and the trip left where the
//! robot stands when a directive cuts it short.

use super::measure::{PhaseHead, PhaseStats, Problem};
use super::phases::SampleAt;
use super::{Runner, Supervisor, Taking, Vehicle, phase_name};
use crate::planner::{Heading, LanePose};
use crate::program::{self, Direction, Phase, Trip};
use crate::robot::FieldPose;
use crate::sim::report::{Failure, SampleStatus};
use crate::timing::Piece;

pub(super) enum TripEnd {
    Done(Done),
    /// Left for a pending skip, replan or detach; the robot is at rest at `Cursor::at`.
    Interrupted,
}

/// A trip driven to its end: the sample's status, how it was taken, and whether its
/// attempts at the stop were all used up (the mission's `on_sample_failure` follows).
pub(super) struct Done {
    pub status: SampleStatus,
    pub taking: Taking,
    pub gave_up: bool,
}

/// What a trip's phases have shown so far: its first problem (later ones follow from it),
/// how its sample was taken, and whether the sample's attempts were used up.
struct Progress {
    first_problem: Option<String>,
    taking: Taking,
    gave_up: bool,
}

impl<V: Vehicle + ?Sized, S: Supervisor> Runner<'_, V, S> {
    /// Drives one trip; returns the sample's status (for the finish trip, the status is
    /// ignored), or that a directive cut it short.
    pub(super) fn trip(&mut self, sample: Option<usize>, trip: &Trip) -> TripEnd {
        self.s.measure.planned_m += trip.length_m;
        let taking = Taking { planned: Some(trip.end), ..Taking::default() };
        let mut progress = Progress { first_problem: None, taking, gave_up: false };
        for (n, phase) in trip.phases.iter().enumerate() {
            self.s.cursor.phase = Some(n);
            self.s.cursor.phase_driven_m = 0.0;
            let started_s = self.vehicle.time_s();
            let disturbances = self.s.op.disturbances;
            let mut stats = PhaseStats::default();
            let status = self.drive_phase(sample, trip, phase, &mut stats, &mut progress);
            stats.interrupted |= self.s.op.disturbances != disturbances;
            let name = format!("phase {} ({})", n + 1, phase_name(phase));
            if let Some(problem) = stats.take_problem()
                && progress.first_problem.is_none()
            {
                let Problem { row, why, time_s, pose } = problem;
                self.fail(Failure::at(time_s, sample, name.clone(), pose, row, why.clone()));
                progress.first_problem = Some(why);
            }
            let end = self.vehicle.true_pose();
            let driven_m = self.report_phase(sample, phase, stats, started_s, end);
            if let Some(Err(why)) = status
                && progress.first_problem.is_none()
            {
                let (time_s, pose) = (self.vehicle.time_s(), self.vehicle.true_pose());
                self.fail(Failure::at(time_s, sample, name, pose, None, why.clone()));
                progress.first_problem = Some(why);
            }
            if self.s.op.pending.pause && self.s.op.pending.detach.is_none() {
                self.hold();
            }
            // A directive ends the trip where the robot stands, unless the trip is done; what
            // it gives up of the plan is counted apart.
            if self.s.op.pending.leaves_trip() && n + 1 < trip.phases.len() {
                self.leave_trip(trip, n, end, driven_m);
                return TripEnd::Interrupted;
            }
        }
        self.s.cursor.phase = None;
        self.s.cursor.at = trip.end;
        let Progress { first_problem, taking, gave_up } = progress;
        TripEnd::Done(Done { status: self.trip_status(trip, first_problem), taking, gave_up })
    }

    /// Drives `phase` of `trip` with its controller; a sample phase's result (the others'
    /// problems are in `stats`).
    fn drive_phase(
        &mut self,
        sample: Option<usize>,
        trip: &Trip,
        phase: &Phase,
        stats: &mut PhaseStats,
        progress: &mut Progress,
    ) -> Option<Result<(), String>> {
        match phase {
            Phase::FollowLane { lane, to_y_m, heading, direction, .. } => {
                let (up, forward) = (*heading == Heading::Up, *direction == Direction::Forward);
                stats.pieces = vec![Piece::Lane { lane_m: phase.length_m(), forward }];
                self.follow_lane(*lane, *to_y_m, up, forward, stats);
                None
            }
            Phase::SwitchLane { y_m, from_lane, to_lane, heading, via, .. } => {
                let lanes = (*from_lane, *to_lane);
                self.switch_lane(*y_m, lanes, *heading == Heading::Up, via, stats);
                None
            }
            Phase::Sample { row, y_m, dwell_s, label, .. } => {
                let index = sample.unwrap_or(0);
                let (row, y_m, dwell_s, label) = (*row, *y_m, *dwell_s, label.as_deref());
                let at = SampleAt { index, label, row, y_m, dwell_s };
                stats.pieces = vec![Piece::Dwell { dwell_s }];
                let (result, attempts) = self.sample(trip, at, stats);
                // Tried again: the drives back and the dwells before are in its time.
                stats.interrupted |= attempts > 1;
                progress.taking.attempts = attempts;
                progress.taking.stop_in_field = Some(self.vehicle.true_pose());
                // A detach at the sample is no failure of the sample's.
                progress.gave_up = result.is_err() && self.s.op.pending.detach.is_none();
                Some(result)
            }
        }
    }

    /// Reports `phase` as it ended at `end`: kept in the measures and told the supervisor.
    /// What it drove, in metres.
    fn report_phase(
        &mut self,
        sample: Option<usize>,
        phase: &Phase,
        stats: PhaseStats,
        started_s: f64,
        end: FieldPose,
    ) -> f64 {
        let head = PhaseHead {
            sample,
            name: phase_name(phase),
            controller: phase.controller(),
            words: program::text::phase_done(phase),
            planned_m: phase.length_m(),
            planned_s: phase.duration_s(),
        };
        let time_s = self.vehicle.time_s() - started_s;
        let (lateral_m, heading_rad) = (self.lateral_error(phase, end), self.heading_error(end));
        let report = stats.report(head, time_s, lateral_m, heading_rad);
        let driven_m = report.driven_m;
        self.s.measure.phases.push(report.clone());
        let time_s = self.vehicle.time_s();
        self.emit(super::Event::PhaseDone { time_s, phase: report });
        driven_m
    }

    fn fail(&mut self, failure: Failure) {
        self.s.measure.failures.push(failure);
    }

    /// Leaves `trip` in its phase `n`, which ended at `end` having driven `driven_m`: what
    /// the rest of the plan would have driven is given up, and the robot stands where a
    /// planner can start from.
    fn leave_trip(&mut self, trip: &Trip, n: usize, end: FieldPose, driven_m: f64) {
        self.s.measure.give_up(trip, n, driven_m);
        self.s.cursor.at = match trip.phases[n] {
            Phase::FollowLane { lane, heading, .. } => {
                let y_m = end.y_m.clamp(0.0, self.mission.field.row_length_m());
                LanePose { lane, y_m, heading }
            }
            Phase::SwitchLane { to_lane, y_m, heading, .. } => {
                LanePose { lane: to_lane, y_m, heading }
            }
            Phase::Sample { .. } => trip.end,
        };
        self.s.cursor.phase = None;
    }

    /// The sample's status once its trip is driven: its first problem, or how far from the
    /// stop the robot ended.
    fn trip_status(&self, trip: &Trip, first_problem: Option<String>) -> SampleStatus {
        match first_problem {
            None => {
                let end = self.vehicle.true_pose();
                let lane_x_m = self.mission.field.lane_x_m(trip.end.lane);
                SampleStatus::Ok {
                    y_error_m: (end.y_m - trip.end.y_m).abs(),
                    lateral_error_m: (end.x_m - lane_x_m).abs(),
                }
            }
            Some(why) => SampleStatus::Failed { why },
        }
    }
}

impl Failure {
    /// A failure of `sample`'s `phase` at `time_s`, with the robot at `pose`.
    fn at(
        time_s: f64,
        sample: Option<usize>,
        phase: String,
        pose: FieldPose,
        row: Option<u32>,
        why: String,
    ) -> Failure {
        Failure { time_s, sample, phase, x_m: pose.x_m, y_m: pose.y_m, row, why }
    }
}
