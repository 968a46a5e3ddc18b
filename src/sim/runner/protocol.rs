//! The runner's protocol with whoever watches it: the [`Event`]s it reports, the
//! [`Directive`]s a [`Supervisor`] may give at each control period (tick), the [`Status`] it
//! sees, and the directives taken and not yet carried out ([`Pending`]).

use serde::{Deserialize, Serialize};

use crate::mission::Mission;
use crate::planner::{LanePose, PlannerKind};
use crate::program::{self, Outcome, Program, Replan, Trip};
use crate::robot::FieldPose;

use super::super::report::{PhaseReport, SampleReport};
use super::super::vehicle::LinkState;

/// What the runner reports as it goes (for progress lines, the journal and the UI).
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    PhaseDone {
        time_s: f64,
        phase: PhaseReport,
    },
    SampleDone {
        time_s: f64,
        /// The order it was taken in, from 1: the bag's number (the mission's index is in
        /// `sample`).
        visit: usize,
        sample: SampleReport,
        /// Where it was planned and taken, and how often tried (for the sample log).
        taking: Taking,
    },
    /// An attempt at a sample failed and the sample is tried again (the mission's
    /// `on_sample_failure`); the last attempt's failure is the sample's own.
    SampleAttempt {
        time_s: f64,
        /// The visit number the sample will have.
        visit: usize,
        /// The mission's index (1-based) and label.
        sample: usize,
        label: Option<String>,
        /// This attempt (from 1) and how many there may be.
        attempt: u32,
        of: u32,
        why: String,
    },
    /// A directive the runner took, at the tick it took it; `held`: while paused (from
    /// [`Supervisor::wait`], not [`Supervisor::poll`]).
    Operator {
        tick: u64,
        time_s: f64,
        held: bool,
        directive: Directive,
    },
    /// The remaining samples were planned again.
    Replanned {
        time_s: f64,
        replan: ReplanReport,
    },
    /// The vehicle reported a fault (see [`crate::sim::Vehicle::fault`]) at this tick: the
    /// robot brakes to rest and the run pauses until the operator resumes it.
    Fault {
        tick: u64,
        time_s: f64,
        why: String,
        /// The robot's link and localisation then (a real robot's).
        link: Option<LinkState>,
    },
}

/// How a sample was taken: the stop its trip planned, where the robot stood at its last
/// attempt, and how many attempts there were (0: never reached).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Taking {
    pub planned: Option<LanePose>,
    pub stop_in_field: Option<FieldPose>,
    pub attempts: u32,
}

/// What a supervisor may ask of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "lowercase")]
pub enum Directive {
    /// Brake to rest and wait for `Resume` (or `Skip`, `Replan`, `Detach`).
    Pause,
    Resume,
    /// The pace of the run changed; recorded only (pacing is the supervisor's business).
    Speed {
        speed: f64,
    },
    /// Give up the current sample and plan the rest from where the robot stops.
    Skip,
    /// Plan the remaining samples again with the next planner, from where the robot stops.
    Replan,
    /// Keep the mission's budget: leave out the remaining samples it cannot hold (as
    /// `furrow check` picks them, [`crate::program::over_budget_from`]) and plan the rest
    /// from where the robot stops.
    Fit,
    /// Brake to rest and end the run here; its journal can resume it.
    Detach {
        why: Detach,
    },
}

/// Why a run was left before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Detach {
    /// The operator quit.
    Quit,
    /// The terminal went away (SIGHUP: a dropped SSH connection).
    Hangup,
    /// The process was asked to terminate (SIGTERM).
    Terminate,
    /// A record of the run (the journal, the sample log, the trace, the MCAP file) could not
    /// be written: a full disk, a file gone. Resumed once it can be.
    Unwritable,
}

impl Detach {
    pub fn name(self) -> &'static str {
        match self {
            Detach::Quit => "the operator quit",
            Detach::Hangup => "the terminal hung up",
            Detach::Terminate => "furrow was terminated",
            Detach::Unwritable => "a record of the run could not be written",
        }
    }
}

/// The outcome of a replan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanReport {
    /// Why: the operator skipped a sample (same planner) or asked for the next planner.
    pub reason: &'static str,
    /// The planner asked for.
    pub asked: PlannerKind,
    /// The planner now in use: `asked`, unless it reached fewer samples than the one before.
    pub planner: PlannerKind,
    pub samples: usize,
    pub planned: usize,
    pub length_m: f64,
    /// Why `asked` was not taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

/// Where a run is, for a supervisor.
#[derive(Debug, Clone, Copy)]
pub struct Status<'a> {
    /// Ticks so far: one per control period, and one at each sample's dwell.
    pub tick: u64,
    pub time_s: f64,
    /// The run's time at this tick's end: `time_s`, or at a sample's dwell the dwell's end
    /// (a supervisor that paces the run paces the dwell at its tick, so an operator who
    /// leaves meanwhile leaves at once).
    pub tick_end_s: f64,
    pub pose: FieldPose,
    pub paused: bool,
    /// The program being driven; `program.steps[next..]` are still to do.
    pub program: &'a Program,
    pub next: usize,
    /// Driving the finish trip (after the last sample).
    pub on_finish: bool,
    /// The phase being driven, within the current trip.
    pub phase: Option<usize>,
    pub phase_driven_m: f64,
    /// The samples finished so far, in the order they finished.
    pub samples: &'a [SampleReport],
    pub planned_m: f64,
    pub driven_m: f64,
    pub cross_track_m: f64,
    /// The heading's error from the way the robot faces along the rows, now.
    pub heading_error_rad: f64,
    /// The last command sent.
    pub command: crate::control::Command,
    pub max_cross_track_m: f64,
    pub min_clearance_m: Option<f64>,
    /// The vehicle fault the run is paused for, until the operator resumes.
    pub fault: Option<&'a str>,
    /// A real robot's link and localisation, as of this tick (`None`: the simulator).
    pub link: Option<&'a LinkState>,
}

impl Status<'_> {
    /// The trip being driven (or about to be).
    pub fn trip(&self) -> Option<&Trip> {
        if self.on_finish {
            return self.program.finish.as_ref();
        }
        match &self.program.steps.get(self.next)?.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        }
    }
}

/// Watches a run and directs it.
pub trait Supervisor {
    /// Every event, as it happens.
    fn event(&mut self, event: &Event, status: &Status<'_>);
    /// At every tick: the directives to take now, one per call, until `None`.
    fn poll(&mut self, status: &Status<'_>) -> Option<Directive>;
    /// While paused, with the robot at rest: blocks until the next directive, or returns
    /// `None` after a while with none, so that the runner reads the vehicle's link again
    /// (and a supervisor shows the operator a link that changes during the pause).
    fn wait(&mut self, status: &Status<'_>) -> Option<Directive>;
    /// Compiles a replan (a supervisor may wrap the planners, to time them).
    fn replan(&mut self, mission: &Mission, what: &Replan) -> Program {
        program::compile_part(mission, what)
    }
}

/// A supervisor that only listens.
pub(super) struct Listener<F>(pub F);

impl<F: FnMut(&Event)> Supervisor for Listener<F> {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        (self.0)(event);
    }
    fn poll(&mut self, _: &Status<'_>) -> Option<Directive> {
        None
    }
    fn wait(&mut self, _: &Status<'_>) -> Option<Directive> {
        // Never paused: `poll` gives no directives.
        Some(Directive::Resume)
    }
}

/// Directives taken and not yet carried out.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Pending {
    pub pause: bool,
    pub skip: bool,
    pub replan: bool,
    pub fit: bool,
    pub detach: Option<Detach>,
}

impl Pending {
    /// The current trip must end where the robot stops.
    pub fn leaves_trip(&self) -> bool {
        self.skip || self.replan || self.fit || self.detach.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directive_is_journaled_as_tagged_json_and_read_back() {
        let all = [
            (Directive::Pause, r#"{"command":"pause"}"#),
            (Directive::Resume, r#"{"command":"resume"}"#),
            (Directive::Speed { speed: 4.0 }, r#"{"command":"speed","speed":4.0}"#),
            (Directive::Skip, r#"{"command":"skip"}"#),
            (Directive::Replan, r#"{"command":"replan"}"#),
            (Directive::Fit, r#"{"command":"fit"}"#),
            (Directive::Detach { why: Detach::Hangup }, r#"{"command":"detach","why":"hangup"}"#),
        ];
        for (directive, json) in all {
            assert_eq!(serde_json::to_string(&directive).expect("serializes"), json);
            assert_eq!(serde_json::from_str::<Directive>(json).expect("parses"), directive);
        }
        assert!(serde_json::from_str::<Directive>(r#"{"command":"jump"}"#).is_err());
    }

    #[test]
    fn a_skip_a_replan_or_a_detach_leaves_the_trip_a_pause_does_not() {
        let none = Pending::default();
        assert!(!none.leaves_trip());
        assert!(!Pending { pause: true, ..none }.leaves_trip());
        assert!(Pending { skip: true, ..none }.leaves_trip());
        assert!(Pending { replan: true, ..none }.leaves_trip());
        assert!(Pending { fit: true, ..none }.leaves_trip());
        assert!(Pending { detach: Some(Detach::Quit), ..none }.leaves_trip());
    }

    #[test]
    fn every_detach_says_why_in_words() {
        assert_eq!(Detach::Quit.name(), "the operator quit");
        assert_eq!(Detach::Hangup.name(), "the terminal hung up");
        assert_eq!(Detach::Terminate.name(), "furrow was terminated");
    }

    #[test]
    fn a_listener_hears_every_event_and_never_directs() {
        let mut heard = Vec::new();
        let program = Program {
            mission: "m".into(),
            field: "f".into(),
            planner: PlannerKind::Astar,
            cost: crate::planner::Cost::Time,
            steps: Vec::new(),
            finish: None,
            tour: None,
            aborted_at: None,
            totals: program::Totals::default(),
        };
        let status = Status {
            tick: 1,
            time_s: 0.1,
            tick_end_s: 0.1,
            pose: FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad: 0.0 },
            paused: false,
            program: &program,
            next: 0,
            on_finish: false,
            phase: None,
            phase_driven_m: 0.0,
            samples: &[],
            planned_m: 0.0,
            driven_m: 0.0,
            cross_track_m: 0.0,
            heading_error_rad: 0.0,
            command: Default::default(),
            max_cross_track_m: 0.0,
            min_clearance_m: None,
            fault: None,
            link: None,
        };
        let event =
            Event::Operator { tick: 1, time_s: 0.1, held: false, directive: Directive::Pause };
        let mut listener = Listener(|e: &Event| heard.push(e.clone()));
        listener.event(&event, &status);
        assert_eq!(listener.poll(&status), None);
        assert_eq!(listener.wait(&status), Some(Directive::Resume));
        assert_eq!(heard, vec![event]);
        assert_eq!(status.trip(), None);
    }
}
