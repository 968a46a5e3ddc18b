//! What the runner measures: of each phase while it runs ([`PhaseStats`]: distance, the
//! cross-track and heading errors in a lane, the least clearance from the plants, the phase's
//! first problem) and of the whole run ([`Measure`]), and the reports made of them.

use super::super::report::{Failure, PhaseReport, SampleReport, SampleStatus, Totals};
use crate::robot::FieldPose;
use crate::timing::Piece;

/// The first problem of a phase: the row whose plants were touched (if that was it), why,
/// and when and where it happened.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Problem {
    pub row: Option<u32>,
    pub why: String,
    pub time_s: f64,
    pub pose: FieldPose,
}

/// Measurements of one phase while it runs.
#[derive(Debug, Default)]
pub(super) struct PhaseStats {
    pub driven_m: f64,
    xte_sq: f64,
    steps: usize,
    max_xte_m: f64,
    max_heading_rad: f64,
    min_clearance_m: Option<f64>,
    problem: Option<Problem>,
    /// The phase as the time model times it, as driven.
    pub pieces: Vec<Piece>,
    /// Its time holds more than the drive (see [`PhaseReport::interrupted`]).
    pub interrupted: bool,
}

impl PhaseStats {
    /// Whether the phase has had its (first) problem.
    pub fn has_problem(&self) -> bool {
        self.problem.is_some()
    }

    /// Records a problem, unless the phase has one already: only the first is reported.
    pub fn flag(&mut self, problem: Problem) {
        if self.problem.is_none() {
            self.problem = Some(problem);
        }
    }

    /// The phase's problem, taken out.
    pub fn take_problem(&mut self) -> Option<Problem> {
        self.problem.take()
    }

    /// One control period's clearance from the plants (`None` on the headland).
    pub fn clearance(&mut self, clearance_m: Option<f64>) {
        self.min_clearance_m = least(self.min_clearance_m, clearance_m);
    }

    /// One control period in a lane: the true cross-track and heading errors.
    pub fn lane_step(&mut self, xte_m: f64, heading_rad: f64) {
        self.xte_sq += xte_m * xte_m;
        self.steps += 1;
        self.max_xte_m = self.max_xte_m.max(xte_m);
        self.max_heading_rad = self.max_heading_rad.max(heading_rad);
    }

    /// The phase's report; `end_lateral_m` and `end_heading_rad` are the errors it ended with.
    pub fn report(
        &self,
        phase: PhaseHead,
        time_s: f64,
        end_lateral_m: f64,
        end_heading_rad: f64,
    ) -> PhaseReport {
        PhaseReport {
            sample: phase.sample,
            phase: phase.name,
            controller: phase.controller,
            words: phase.words,
            planned_m: phase.planned_m,
            driven_m: self.driven_m,
            time_s,
            max_cross_track_m: self.max_xte_m,
            rms_cross_track_m: rms(self.xte_sq, self.steps),
            max_heading_error_deg: self.max_heading_rad.to_degrees(),
            min_clearance_m: self.min_clearance_m,
            end_lateral_m,
            end_heading_deg: end_heading_rad.to_degrees(),
            planned_s: phase.planned_s,
            pieces: self.pieces.clone(),
            interrupted: self.interrupted,
        }
    }
}

/// What a phase report says of the phase itself.
#[derive(Debug, Clone)]
pub(super) struct PhaseHead {
    pub sample: Option<usize>,
    pub name: &'static str,
    pub controller: &'static str,
    pub words: String,
    pub planned_m: f64,
    pub planned_s: f64,
}

/// Measurements of the whole run, and what it reports phase by phase.
#[derive(Debug, Default)]
pub(super) struct Measure {
    lane_xte_sq: f64,
    lane_steps: usize,
    /// The cross-track error at the last control period in a lane.
    pub xte_now_m: f64,
    max_xte_m: f64,
    max_heading_rad: f64,
    pub min_clearance_m: Option<f64>,
    pub driven_m: f64,
    /// The planned lengths of the trips driven: an interrupted trip counts as far as it was
    /// driven (what a skip or replan gave up is in `abandoned_m`).
    pub planned_m: f64,
    pub abandoned_m: f64,
    /// Replans (an operator's skip or planner change), each giving up the rest of a trip.
    pub replans: usize,
    pub phases: Vec<PhaseReport>,
    pub failures: Vec<Failure>,
}

impl Measure {
    /// One control period: how far the robot moved, and its clearance from the plants.
    pub fn step(&mut self, moved_m: f64, clearance_m: Option<f64>) {
        self.driven_m += moved_m;
        self.min_clearance_m = least(self.min_clearance_m, clearance_m);
    }

    /// A lane-following phase's errors, into the run's.
    pub fn lane_phase(&mut self, stats: &PhaseStats) {
        self.lane_xte_sq += stats.xte_sq;
        self.lane_steps += stats.steps;
        self.max_xte_m = self.max_xte_m.max(stats.max_xte_m);
        self.max_heading_rad = self.max_heading_rad.max(stats.max_heading_rad);
    }

    /// A trip left in its phase `n`, `driven_m` into it: what is left of its plan is given
    /// up, counted apart from the plan driven.
    pub fn give_up(&mut self, trip: &crate::program::Trip, n: usize, driven_m: f64) {
        let before: f64 = trip.phases[..n].iter().map(crate::program::Phase::length_m).sum();
        let done_m = before + trip.phases.get(n).map_or(0.0, |p| p.length_m().min(driven_m));
        let given_up_m = (trip.length_m - done_m).max(0.0);
        self.planned_m -= given_up_m;
        self.abandoned_m += given_up_m;
    }

    pub fn max_xte_m(&self) -> f64 {
        self.max_xte_m
    }

    /// The run's totals over the `samples` finished, after `sim_time_s`.
    pub fn totals(&self, samples: &[SampleReport], sim_time_s: f64) -> Totals {
        let count = |f: fn(&SampleStatus) -> bool| samples.iter().filter(|x| f(&x.status)).count();
        Totals {
            ok: count(|s| matches!(s, SampleStatus::Ok { .. })),
            skipped: count(|s| matches!(s, SampleStatus::Skipped { .. })),
            failed: count(|s| matches!(s, SampleStatus::Failed { .. })),
            planned_m: self.planned_m,
            abandoned_m: self.abandoned_m,
            replans: self.replans,
            driven_m: self.driven_m,
            sim_time_s,
            max_cross_track_m: self.max_xte_m,
            rms_cross_track_m: rms(self.lane_xte_sq, self.lane_steps),
            max_heading_error_deg: self.max_heading_rad.to_degrees(),
            min_clearance_m: self.min_clearance_m,
        }
    }
}

/// The lesser of a running minimum and a new value, either of which may be missing.
fn least(so_far: Option<f64>, new: Option<f64>) -> Option<f64> {
    match new {
        Some(c) => Some(so_far.map_or(c, |m| m.min(c))),
        None => so_far,
    }
}

/// The root mean square of `steps` values whose squares sum to `sum_sq` (0 for none).
fn rms(sum_sq: f64, steps: usize) -> f64 {
    (sum_sq / steps.max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(why: &str) -> Problem {
        let pose = FieldPose { x_m: 1.0, y_m: 2.0, yaw_rad: 0.0 };
        Problem { row: None, why: why.to_string(), time_s: 3.0, pose }
    }

    #[test]
    fn a_phase_keeps_its_first_problem() {
        let mut stats = PhaseStats::default();
        assert!(!stats.has_problem());
        stats.flag(problem("a wheel runs over the plants of row 4"));
        stats.flag(problem("the robot leaves the headland"));
        assert!(stats.has_problem());
        assert_eq!(
            stats.take_problem().map(|p| p.why),
            Some("a wheel runs over the plants of row 4".into())
        );
        assert_eq!(stats.take_problem(), None);
    }

    #[test]
    fn a_phase_report_has_its_errors_and_least_clearance() {
        let mut stats = PhaseStats::default();
        for (xte, heading, clearance) in
            [(0.03, 0.01, Some(0.2)), (0.04, 0.02, None), (0.0, 0.0, Some(0.25))]
        {
            stats.lane_step(xte, heading);
            stats.clearance(clearance);
        }
        stats.driven_m = 12.5;
        let head = PhaseHead {
            sample: Some(2),
            name: "FollowLane",
            controller: "MPC",
            words: "drove lane 3 to 12.0 m".into(),
            planned_m: 12.0,
            planned_s: 16.2,
        };
        let r = stats.report(head.clone(), 14.0, 0.004, 0.0);
        assert_eq!(
            (r.sample, r.phase, r.controller, r.planned_m),
            (Some(2), "FollowLane", "MPC", 12.0)
        );
        assert_eq!((r.driven_m, r.time_s, r.max_cross_track_m), (12.5, 14.0, 0.04));
        // sqrt((0.03^2 + 0.04^2 + 0) / 3)
        assert!((r.rms_cross_track_m - (0.0025f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((r.max_heading_error_deg - 0.02f64.to_degrees()).abs() < 1e-12);
        assert_eq!(r.min_clearance_m, Some(0.2));
        assert_eq!(r.end_lateral_m, 0.004);
        // A phase with no lane steps (a sample's dwell) has no error, not NaN.
        let r = PhaseStats::default().report(head, 0.0, 0.0, 0.0);
        assert_eq!((r.rms_cross_track_m, r.min_clearance_m), (0.0, None));
    }

    #[test]
    fn the_run_totals_fold_every_lane_phase_and_count_the_samples() {
        let mut run = Measure::default();
        let mut lane = PhaseStats::default();
        lane.lane_step(0.02, 0.1);
        lane.lane_step(0.0, 0.0);
        run.lane_phase(&lane);
        let mut other = PhaseStats::default();
        other.lane_step(0.05, 0.0);
        run.lane_phase(&other);
        run.step(1.5, Some(0.3));
        run.step(0.5, None);
        run.step(0.25, Some(0.1));
        run.planned_m = 2.0;
        let sample = |index, status| SampleReport { index, row: 3, y_m: 1.0, label: None, status };
        let samples = [
            sample(1, SampleStatus::Ok { y_error_m: 0.0, lateral_error_m: 0.0 }),
            sample(2, SampleStatus::Skipped { why: "skipped by the operator".into() }),
            sample(3, SampleStatus::Ok { y_error_m: 0.0, lateral_error_m: 0.0 }),
        ];
        let t = run.totals(&samples, 99.0);
        assert_eq!((t.ok, t.skipped, t.failed), (2, 1, 0));
        assert_eq!((t.planned_m, t.driven_m, t.sim_time_s), (2.0, 2.25, 99.0));
        assert_eq!((t.max_cross_track_m, t.min_clearance_m), (0.05, Some(0.1)));
        assert!((t.rms_cross_track_m - (0.0029f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((t.max_heading_error_deg - 0.1f64.to_degrees()).abs() < 1e-12);
        assert_eq!(run.max_xte_m(), 0.05);
    }
}
