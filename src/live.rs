//! A live run: the runner on its own thread, paced to real time (or a multiple of it),
//! commanded by whoever holds its [`RunCommand`] sender (the terminal UI, a signal handler)
//! and publishing [`Snapshot`]s of where it is and log lines of what happened.
//!
//! Architecture invariant: this module knows the runner and the journal, not the terminal.
//! It turns operator commands into the runner's directives at the next tick, journals every
//! event, and while a journal is being replayed it takes the journal's directives at their
//! ticks instead, unpaced, so a resumed run is exactly the run that was left.
//!
//! This file is the API (commands, updates, snapshots, [`LiveRun`]); `supervisor` is the
//! paced supervisor that owns the journal, `snapshot` what a snapshot shows (the phase in
//! words, the path ahead and the trail on the map), `preview` a replan candidate computed to
//! be shown, and `timing` the planners timed per call.

mod preview;
mod snapshot;
mod supervisor;
mod timing;

use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crate::mission::Mission;
use crate::program::{self, BudgetLeft, Phase, Replan};
use crate::robot::FieldPose;
use crate::sim::journal::Journal;
use crate::sim::{
    After, Detach, LinkState, Report, SampleReport, SampleStatus, SimConfig, SimVehicle, Vehicle,
    supervise_after,
};
use crate::units::{duration, metres};

pub use preview::{Candidate, Fit};
use supervisor::Live;
pub use timing::PlanTally;
use timing::{PlanStats, timed};

/// What an operator asks of a live run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunCommand {
    Pause,
    Resume,
    /// Times real time; 0 runs as fast as the machine can.
    SetSpeed(f64),
    SkipSample,
    /// Compute what a replan with the next planner would give, from where the robot is, and
    /// show it (in the next snapshot's [`Snapshot::candidate`]); changes nothing in the run.
    PreviewReplan,
    ReplanNextPlanner,
    /// Leave out the remaining samples the mission's budget cannot hold (what a preview's
    /// [`Candidate::fit`] shows) and plan the rest from where the robot stops.
    FitBudget,
    /// Brake to rest and end the run (quit, hangup, terminate); the journal resumes it.
    Detach(Detach),
}

/// A sample's state on the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mark {
    #[default]
    Pending,
    /// The sample the robot is driving to.
    Current,
    Done,
    Skipped,
    Failed,
}

impl Mark {
    /// The mark of a finished sample.
    pub fn of(status: &SampleStatus) -> Mark {
        match status {
            SampleStatus::Ok { .. } => Mark::Done,
            SampleStatus::Skipped { .. } => Mark::Skipped,
            SampleStatus::Failed { .. } => Mark::Failed,
        }
    }
}

/// Where the run is, as often as the UI redraws.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    pub time_s: f64,
    pub eta_s: Option<f64>,
    pub paused: bool,
    pub planner: String,
    pub pose: Option<FieldPose>,
    /// The lane the robot is in, and the field's lane count.
    pub lane: u32,
    pub lanes: u32,
    pub row_length_m: f64,
    pub heading_up: bool,
    /// The phase being executed, and whether the robot already faces the way it ends (a row
    /// switch that ends facing the other way is, once in its lane, a turn-around there).
    pub phase: Option<Phase>,
    pub facing_phase_end: bool,
    /// What the robot is driving to, and the paper's action of the leg being driven.
    pub target: Option<Target>,
    pub action: Option<[u32; 2]>,
    /// The next phases (at most three), across trips.
    pub next_phases: Vec<Phase>,
    /// Finished samples, apart: sampled, skipped, failed; of the mission's.
    pub samples_ok: usize,
    pub samples_skipped: usize,
    pub samples_failed: usize,
    pub samples_total: usize,
    /// Planning calls per planner, in the order the planners were first used.
    pub plans: Vec<PlanTally>,
    /// Replans carried out so far (skips and planner changes).
    pub replans: usize,
    pub planned_m: f64,
    pub driven_m: f64,
    pub remaining_m: f64,
    /// The mission's budget against the finish the plan in use projects.
    pub budget: Option<BudgetLeft>,
    /// The cross-track error while a lane is followed (none in a row switch or at a sample),
    /// and the largest so far: the largest "now" ever shown, and the report's figure.
    pub cross_track_m: Option<f64>,
    pub cross_track_max_m: f64,
    pub min_clearance_m: Option<f64>,
    /// One per mission sample, in the mission's order.
    pub marks: Vec<Mark>,
    /// The path ahead on the map: (lane, y in metres) corners, from the robot on.
    pub path: Vec<(f64, f64)>,
    /// Where the robot has driven, on the map: corners, oldest first, ending at the robot.
    pub trail: Vec<(f64, f64)>,
    /// The answer to a [`RunCommand::PreviewReplan`], in the one snapshot sent after it.
    pub candidate: Option<Box<Candidate>>,
    /// The vehicle fault the run is paused for, until the operator resumes.
    pub fault: Option<String>,
    /// A real robot's link and localisation (`None`: the simulated robot).
    pub link: Option<LinkState>,
}

impl Snapshot {
    /// The samples finished so far, whatever became of them.
    pub fn samples_finished(&self) -> usize {
        self.samples_ok + self.samples_skipped + self.samples_failed
    }

    /// The calls of the planner in use, if it planned.
    pub fn current_plans(&self) -> Option<&PlanTally> {
        self.plans.iter().find(|t| t.planner == self.planner)
    }
}

/// What the robot is driving to.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// The mission's sample `index` (1-based).
    Sample { index: usize, row: u32, y_m: f64, label: Option<String> },
    /// The finish, after the last sample.
    Finish,
}

/// What a live run tells its watcher.
#[derive(Debug, Clone, PartialEq)]
pub enum Update {
    Snapshot(Box<Snapshot>),
    /// A line for the event log: the run's time and the text.
    Log(f64, String),
    /// A routine line (a phase done): the log keeps it, progress output thins it out.
    Progress(f64, String),
    Finished(Box<Finished>),
}

/// How a live run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    pub report: Report,
    /// The journal could not be written, or does not match the replayed run.
    pub journal_error: Option<String>,
}

/// What to do once a resumed journal has been replayed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AfterReplay {
    /// Stay paused where the run was left: the operator resumes it.
    Pause,
    /// Go on at once (no operator to ask).
    Go,
}

/// How to run live.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveOptions {
    /// Times real time; 0 runs as fast as the machine can.
    pub speed: f64,
    /// Snapshots per second of wall time, at most.
    pub fps: f64,
    pub after_replay: AfterReplay,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions { speed: 1.0, fps: 10.0, after_replay: AfterReplay::Pause }
    }
}

/// Where a live run begins.
#[derive(Debug, Clone, PartialEq)]
pub enum Begin {
    /// At the mission's start, every sample to do.
    Start,
    /// After the samples `done` (a real robot's run continued from its journal): `plan`'s
    /// samples from `plan.start`, where the robot stands (the mission's start stays its
    /// finish).
    After { plan: Replan, done: Vec<SampleReport> },
}

/// What a live run drives.
pub enum Drive {
    /// The simulated robot, at the mission's start.
    Simulator,
    /// A real robot (or any other [`Vehicle`]), named for the operator, from where `begin`
    /// says: the UI asks before its first motion, and a headless run needs the caller's
    /// explicit go.
    Robot { name: String, vehicle: Box<dyn Vehicle + Send>, begin: Begin },
}

impl Drive {
    /// The real robot's name (`None`: the simulator).
    pub fn robot_name(&self) -> Option<&str> {
        match self {
            Drive::Simulator => None,
            Drive::Robot { name, .. } => Some(name),
        }
    }

    /// Whether the run goes on from samples done before (a real robot's continued run).
    pub fn continues(&self) -> bool {
        matches!(self, Drive::Robot { begin: Begin::After { .. }, .. })
    }

    /// The real robot's vehicle (`None`: the simulator, made when the run starts).
    pub fn vehicle_mut(&mut self) -> Option<&mut (dyn Vehicle + Send)> {
        match self {
            Drive::Simulator => None,
            Drive::Robot { vehicle, .. } => Some(vehicle.as_mut()),
        }
    }
}

impl std::fmt::Debug for Drive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Drive::Simulator => write!(f, "Simulator"),
            Drive::Robot { name, begin, .. } => write!(f, "Robot({name}, {begin:?})"),
        }
    }
}

/// A run on its own thread. Dropped before it was joined (its owner panicked, say), it
/// brakes the robot to rest and leaves the run, waiting a few seconds for that: the
/// vehicle, dropped with the run, sends its last command (a real robot's is a stop).
#[derive(Debug)]
pub struct LiveRun {
    commands: Sender<RunCommand>,
    thread: Option<JoinHandle<Report>>,
}

/// How long a dropped run is given to brake and leave.
const DROP_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

impl LiveRun {
    /// Compiles `mission` (with timed planners) and runs it on what `drive` drives (the
    /// [`SimVehicle`] at the mission's start, or a given vehicle from where it begins),
    /// recording into `journal`; `watch` receives every [`Update`]. The run takes its
    /// commands from `channel`, so a watcher can hold a sender too (and answer an update
    /// with a command the run takes at its very next tick).
    pub fn start(
        (commands, inbox): (Sender<RunCommand>, Receiver<RunCommand>),
        mission: Mission,
        config: SimConfig,
        journal: Journal,
        options: LiveOptions,
        drive: Drive,
        watch: impl FnMut(Update) + Send + 'static,
    ) -> LiveRun {
        let (mut vehicle, begin): (Box<dyn Vehicle + Send>, Begin) = match drive {
            Drive::Simulator => {
                (Box::new(SimVehicle::at_start(&mission, config.noise, config.seed)), Begin::Start)
            }
            Drive::Robot { vehicle, begin, .. } => (vehicle, begin),
        };
        let thread = std::thread::spawn(move || {
            let stats = Arc::new(Mutex::new(PlanStats::default()));
            let (plan, after) = match begin {
                Begin::Start => (Replan::all(&mission), After::nothing(&mission)),
                Begin::After { plan, done } => {
                    let start = plan.start;
                    (plan, After { done, start })
                }
            };
            let program = program::compile_with(&mission, &plan, &timed(stats.clone()));
            let mut watch = watch;
            let t = &program.totals;
            watch(Update::Log(
                0.0,
                format!(
                    "planned {} of {} samples with {}: {}, est. {}",
                    t.planned,
                    t.samples,
                    program.planner,
                    metres(t.length_m),
                    duration(t.duration_s)
                ),
            ));
            let mut live = Live::new(&mission, journal, options, inbox, watch, stats);
            let report =
                supervise_after(&mission, &program, &config, vehicle.as_mut(), &mut live, after);
            live.finish(&report);
            report
        });
        LiveRun { commands, thread: Some(thread) }
    }

    /// A sender of commands to the run (cloneable, for signal handlers).
    pub fn commands(&self) -> Sender<RunCommand> {
        self.commands.clone()
    }

    /// Sends a command; a run that has ended ignores it.
    pub fn send(&self, command: RunCommand) {
        let _ = self.commands.send(command);
    }

    /// Whether the run's thread has ended (its report is ready, or it panicked).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Waits for the run's end.
    pub fn join(mut self) -> Option<Report> {
        // This sender gone, a run paused with no other sender left (no UI, no input) leaves
        // at its pause rather than wait for ever.
        let (unused, _) = std::sync::mpsc::channel();
        drop(std::mem::replace(&mut self.commands, unused));
        self.thread.take()?.join().ok()
    }
}

impl Drop for LiveRun {
    fn drop(&mut self) {
        let Some(thread) = self.thread.take() else { return };
        let _ = self.commands.send(RunCommand::Pause);
        let _ = self.commands.send(RunCommand::Detach(Detach::Quit));
        let started = std::time::Instant::now();
        while !thread.is_finished() && started.elapsed() < DROP_WAIT {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        if thread.is_finished() {
            let _ = thread.join();
        }
    }
}
