//! A live run: the runner on its own thread, paced to real time (or a multiple of it),
//! commanded by whoever holds its [`RunCommand`] sender (the terminal UI, a signal handler)
//! and publishing [`Snapshot`]s of where it is and log lines of what happened.
//!
//! Architecture invariant: this module knows the runner and the journal, not the terminal.
//! It turns operator commands into the runner's directives at the next tick, journals every
//! event, and while a journal is being replayed it takes the journal's directives at their
//! ticks instead, unpaced, so a resumed run is exactly the run that was left.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::control::Pose2;
use crate::field::Field;
use crate::mission::{Mission, Robot};
use crate::planner::{Destination, Leg, Plan, PlanError, Planner, PlannerKind, Pose};
use crate::program::text::{duration, metres, phase_brief};
use crate::program::{self, Outcome, Phase, Program, Replan, Trip};
use crate::sim::journal::{Journal, JournalError, OperatorLine};
use crate::sim::{
    Detach, Directive, Event, Report, SampleStatus, SimConfig, SimVehicle, Status, Supervisor,
    describe, supervise,
};

/// What an operator asks of a live run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunCommand {
    Pause,
    Resume,
    /// Times real time; 0 runs as fast as the machine can.
    SetSpeed(f64),
    SkipSample,
    ReplanNextPlanner,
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
    pub pose: Option<Pose2>,
    /// The lane the robot is in, and the field's lane count.
    pub lane: u32,
    pub lanes: u32,
    pub row_length_m: f64,
    pub heading_up: bool,
    /// The phase being executed: what, its controller, its target, the paper's action.
    pub phase: Option<String>,
    pub controller: Option<&'static str>,
    pub target: Option<String>,
    pub action: Option<[u32; 2]>,
    pub next_phases: Vec<String>,
    pub samples_done: usize,
    pub samples_total: usize,
    pub plans: usize,
    pub plans_ok: usize,
    pub plan_us_last: f64,
    pub plan_us_mean: f64,
    pub plan_us_max: f64,
    pub planned_m: f64,
    pub driven_m: f64,
    pub remaining_m: f64,
    pub cross_track_m: f64,
    pub cross_track_max_m: f64,
    pub min_clearance_m: Option<f64>,
    /// One per mission sample, in the mission's order.
    pub marks: Vec<Mark>,
    /// The path ahead on the map: (lane, y in metres) corners.
    pub path: Vec<(f64, f64)>,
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

/// A run on its own thread.
#[derive(Debug)]
pub struct LiveRun {
    commands: Sender<RunCommand>,
    thread: JoinHandle<Report>,
}

impl LiveRun {
    /// Compiles `mission` (with timed planners) and runs it on a [`SimVehicle`], recording
    /// into `journal`; `watch` receives every [`Update`].
    pub fn start(
        mission: Mission,
        config: SimConfig,
        journal: Journal,
        options: LiveOptions,
        watch: impl FnMut(Update) + Send + 'static,
    ) -> LiveRun {
        let (commands, inbox) = std::sync::mpsc::channel();
        LiveRun::start_on((commands, inbox), mission, config, journal, options, watch)
    }

    /// [`LiveRun::start`] on a given command channel, so a watcher can hold a sender too
    /// (and answer an update with a command the run takes at its very next tick).
    pub fn start_on(
        (commands, inbox): (Sender<RunCommand>, Receiver<RunCommand>),
        mission: Mission,
        config: SimConfig,
        journal: Journal,
        options: LiveOptions,
        watch: impl FnMut(Update) + Send + 'static,
    ) -> LiveRun {
        let thread = std::thread::spawn(move || {
            let stats = Arc::new(Mutex::new(PlanStats::default()));
            let program =
                program::compile_with(&mission, &Replan::all(&mission), &timed(stats.clone()));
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
            let mut vehicle = SimVehicle::at_start(&mission, config.noise, config.seed);
            let report = supervise(&mission, &program, &config, &mut vehicle, &mut live);
            let journal_error = live.journal_error.take().map(|e| e.to_string());
            (live.watch)(Update::Finished(Box::new(Finished {
                report: report.clone(),
                journal_error,
            })));
            report
        });
        LiveRun { commands, thread }
    }

    /// A sender of commands to the run (cloneable, for signal handlers).
    pub fn commands(&self) -> Sender<RunCommand> {
        self.commands.clone()
    }

    /// Sends a command; a run that has ended ignores it.
    pub fn send(&self, command: RunCommand) {
        let _ = self.commands.send(command);
    }

    /// Waits for the run's end.
    pub fn join(self) -> Option<Report> {
        drop(self.commands);
        self.thread.join().ok()
    }
}

/// Planning calls and their times, shared by the timed planners of a run.
#[derive(Debug, Clone, Default)]
struct PlanStats {
    calls: usize,
    ok: usize,
    last_us: f64,
    total_us: f64,
    max_us: f64,
}

/// A planner that times every call (the program module reads no clock).
struct Timed {
    inner: Box<dyn Planner>,
    stats: Arc<Mutex<PlanStats>>,
}

impl Planner for Timed {
    fn kind(&self) -> PlannerKind {
        self.inner.kind()
    }

    fn plan_to(&self, start: Pose, dest: Destination) -> Result<Plan, PlanError> {
        let started = Instant::now();
        let result = self.inner.plan_to(start, dest);
        let us = started.elapsed().as_secs_f64() * 1e6;
        if let Ok(mut s) = self.stats.lock() {
            s.calls += 1;
            s.ok += usize::from(result.is_ok());
            s.last_us = us;
            s.total_us += us;
            s.max_us = s.max_us.max(us);
        }
        result
    }
}

fn timed(stats: Arc<Mutex<PlanStats>>) -> impl Fn(PlannerKind, &Field, &Robot) -> Box<dyn Planner> {
    move |kind, field, robot| {
        Box::new(Timed { inner: kind.build_for(field, robot), stats: stats.clone() })
    }
}

/// The supervisor of a live run.
struct Live<'m, W> {
    mission: &'m Mission,
    journal: Journal,
    journal_error: Option<JournalError>,
    /// The earlier run's directives, while its journal is replayed.
    script: VecDeque<OperatorLine>,
    /// The replay's end has been acted on (`after_replay`).
    replay_over: bool,
    /// The replay's last directive was a pause.
    paused_by_script: bool,
    /// The replay ended paused and nobody is there to resume it: resume at the next wait.
    resume_on_wait: bool,
    /// A journal error has detached the run.
    left_for_journal: bool,
    options: LiveOptions,
    inbox: Receiver<RunCommand>,
    /// Commands received while pacing, for the next tick.
    queued: VecDeque<RunCommand>,
    watch: W,
    stats: Arc<Mutex<PlanStats>>,
    /// Wall clock and run time at which the pace was last set.
    anchor: Option<(Instant, f64)>,
    published: Option<Instant>,
    /// The tick of the last stop shown paused.
    paused_shown: Option<u64>,
    frame: Duration,
}

impl<'m, W: FnMut(Update)> Live<'m, W> {
    fn new(
        mission: &'m Mission,
        journal: Journal,
        options: LiveOptions,
        inbox: Receiver<RunCommand>,
        watch: W,
        stats: Arc<Mutex<PlanStats>>,
    ) -> Self {
        let script = journal.script().into();
        let replay_over = !journal.replaying();
        Live {
            mission,
            journal,
            journal_error: None,
            script,
            replay_over,
            paused_by_script: false,
            resume_on_wait: false,
            left_for_journal: false,
            options,
            inbox,
            queued: VecDeque::new(),
            watch,
            stats,
            anchor: None,
            published: None,
            paused_shown: None,
            frame: Duration::from_secs_f64(1.0 / options.fps.clamp(0.1, 1000.0)),
        }
    }

    fn replaying(&self) -> bool {
        self.journal_error.is_none() && self.journal.replaying()
    }

    /// The directive for an operator's command, re-anchoring the pace where it changes.
    fn directive(&mut self, command: RunCommand) -> Directive {
        match command {
            RunCommand::Pause => Directive::Pause,
            RunCommand::Resume => Directive::Resume,
            RunCommand::SetSpeed(speed) => {
                self.options.speed = speed.max(0.0);
                self.anchor = None;
                Directive::Speed { speed }
            }
            RunCommand::SkipSample => Directive::Skip,
            RunCommand::ReplanNextPlanner => Directive::Replan,
            RunCommand::Detach(why) => Directive::Detach { why },
        }
    }

    /// Sleeps until the run's time is due on the wall clock, taking commands meanwhile.
    fn pace(&mut self, status: &Status<'_>) {
        if self.options.speed <= 0.0 {
            return;
        }
        let (wall, run) = *self.anchor.get_or_insert((Instant::now(), status.time_s));
        let due =
            wall + Duration::from_secs_f64((status.time_s - run).max(0.0) / self.options.speed);
        while self.queued.is_empty() {
            let now = Instant::now();
            if now >= due {
                break;
            }
            self.publish(status, false);
            match self.inbox.recv_timeout((due - now).min(self.frame)) {
                Ok(command) => self.queued.push_back(command),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
    }

    /// The replay is over: say so, and when it ended paused with no operator to ask, go on
    /// at the next wait.
    fn replay_ended(&mut self, status: &Status<'_>, paused: bool) {
        self.replay_over = true;
        let text = format!(
            "resumed: the journal was replayed ({} of {} samples finished{})",
            status.samples.len(),
            self.mission.samples.len(),
            if paused { "; it was left paused here" } else { "" }
        );
        (self.watch)(Update::Log(status.time_s, text));
        self.resume_on_wait = paused && self.options.after_replay == AfterReplay::Go;
    }

    /// Sends a snapshot, at most once a frame unless forced.
    fn publish(&mut self, status: &Status<'_>, force: bool) {
        if !force && self.published.is_some_and(|at| at.elapsed() < self.frame) {
            return;
        }
        self.published = Some(Instant::now());
        let stats = self.stats.lock().map(|s| s.clone()).unwrap_or_default();
        let snapshot = snapshot(self.mission, status, &stats);
        (self.watch)(Update::Snapshot(Box::new(snapshot)));
    }
}

impl<W: FnMut(Update)> Supervisor for Live<'_, W> {
    fn event(&mut self, event: &Event, status: &Status<'_>) {
        let new = match self.journal.record(event).and_then(|new| {
            self.journal.check()?;
            Ok(new)
        }) {
            Ok(new) => new,
            Err(e) => {
                if self.journal_error.is_none() {
                    let text = format!("journal: {e}; the run stops here");
                    (self.watch)(Update::Log(status.time_s, text));
                    self.journal_error = Some(e);
                }
                false
            }
        };
        let routine = matches!(event, Event::PhaseDone { .. });
        if new {
            let (time_s, text) = describe(event, self.mission.samples.len());
            (self.watch)(if routine {
                Update::Progress(time_s, text)
            } else {
                Update::Log(time_s, text)
            });
        }
        self.publish(status, !routine);
    }

    fn poll(&mut self, status: &Status<'_>) -> Option<Directive> {
        if self.replaying() {
            if self.script.front().is_some_and(|o| o.tick == status.tick && !o.held) {
                let directive = self.script.pop_front().map(|o| o.directive);
                self.paused_by_script = directive == Some(Directive::Pause);
                return directive;
            }
            self.publish(status, false);
            return None;
        }
        if self.journal_error.is_some() {
            // A journal that cannot be written (or belongs to another run) ends the run.
            let first = !self.left_for_journal;
            self.left_for_journal = true;
            return first.then_some(Directive::Detach { why: Detach::Quit });
        }
        if !self.replay_over {
            self.replay_ended(status, self.paused_by_script);
            // A replay that ends on a pause is paused already.
            if self.options.after_replay == AfterReplay::Pause && !self.paused_by_script {
                return Some(Directive::Pause);
            }
        }
        // A sender that is gone (no UI) leaves the run to go on by itself.
        let command = self.queued.pop_front().or_else(|| self.inbox.try_recv().ok());
        if let Some(command) = command {
            return Some(self.directive(command));
        }
        self.pace(status);
        self.publish(status, false);
        None
    }

    fn wait(&mut self, status: &Status<'_>) -> Directive {
        if self.replaying()
            && let Some(line) = self.script.pop_front()
        {
            self.paused_by_script = line.directive == Directive::Pause;
            return line.directive;
        }
        if self.journal_error.is_some() {
            return Directive::Detach { why: Detach::Quit };
        }
        if !self.replay_over {
            self.replay_ended(status, true);
        }
        if self.resume_on_wait {
            self.resume_on_wait = false;
            self.anchor = None;
            return Directive::Resume;
        }
        // One snapshot per stop, showing the run paused.
        if self.paused_shown != Some(status.tick) {
            self.paused_shown = Some(status.tick);
            self.publish(status, true);
        }
        let command = match self.queued.pop_front() {
            Some(command) => command,
            // Blocks: a paused run uses no processor time.
            None => self.inbox.recv().unwrap_or(RunCommand::Detach(Detach::Quit)),
        };
        let directive = self.directive(command);
        if !matches!(directive, Directive::Pause | Directive::Speed { .. }) {
            self.anchor = None;
        }
        directive
    }

    fn replan(&mut self, mission: &Mission, what: &Replan) -> Program {
        program::compile_with(mission, what, &timed(self.stats.clone()))
    }
}

/// The lane whose centre is nearest to `x_m`.
fn lane_at(field: &Field, x_m: f64) -> u32 {
    let lanes = field.lanes();
    let nearest = (x_m / field.row_spacing_m() + 0.5).round().max(0.0) as u32;
    nearest.clamp(*lanes.start(), *lanes.end())
}

/// The map's x of a lane (lanes at whole numbers).
fn map_x(lane: u32) -> f64 {
    f64::from(lane)
}

/// Corners of a trip's path on the map, from phase `from` on, on a field of rows
/// `spacing_m` apart (a switch around an obstacle by its corners).
fn path_of(trip: &Trip, from: usize, spacing_m: f64, out: &mut Vec<(f64, f64)>) {
    for leg in trip.plan.legs.iter().skip(from) {
        match leg {
            Leg::Drive { lane, from_y, to_y, .. } => {
                out.push((map_x(*lane), *from_y));
                out.push((map_x(*lane), *to_y));
            }
            Leg::Cross { y, from_lane, to_lane, via, .. } => {
                out.push((map_x(*from_lane), *y));
                out.extend(via.iter().map(|c| (c.x_m / spacing_m + 0.5, c.y_m)));
                out.push((map_x(*to_lane), *y));
            }
        }
    }
}

/// What a status looks like to the UI.
fn snapshot(mission: &Mission, status: &Status<'_>, plans: &PlanStats) -> Snapshot {
    let field = &mission.field;
    let pose = status.pose;
    let trip = status.trip();
    let program = status.program;
    let upcoming = program.steps.get(status.next + 1..).unwrap_or_default();
    let later_trips = upcoming
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        })
        .chain(if status.on_finish { None } else { program.finish.as_ref() });
    let phase_at = status.phase.unwrap_or(0);
    let current: Option<&Phase> = trip.and_then(|t| t.phases.get(phase_at));
    // What is left: the rest of this phase, the rest of this trip, the trips after it.
    let mut remaining_m = 0.0;
    let mut remaining_s = 0.0;
    if let Some(trip) = trip {
        for (n, phase) in trip.phases.iter().enumerate().skip(phase_at) {
            let done = if n == phase_at && status.phase.is_some() {
                (status.phase_driven_m / phase.length_m().max(1e-9)).min(1.0)
            } else {
                0.0
            };
            remaining_m += phase.length_m() * (1.0 - done);
            remaining_s += phase.duration_s() * (1.0 - done);
        }
    }
    for t in later_trips.clone() {
        remaining_m += t.length_m;
        remaining_s += t.duration_s;
    }
    let mut next_phases: Vec<String> = trip
        .map(|t| t.phases.iter().skip(phase_at + 1).map(phase_brief).collect())
        .unwrap_or_default();
    for t in later_trips.clone() {
        if next_phases.len() >= 3 {
            break;
        }
        next_phases.extend(t.phases.iter().map(phase_brief));
    }
    next_phases.truncate(3);
    let mut path = vec![(map_x(lane_at(field, pose.x_m)), pose.y_m)];
    if let Some(trip) = trip {
        path_of(trip, phase_at, field.row_spacing_m(), &mut path);
    }
    for t in later_trips.take(2) {
        path_of(t, 0, field.row_spacing_m(), &mut path);
    }
    let mut marks = vec![Mark::Pending; mission.samples.len()];
    for s in status.samples {
        if let Some(mark) = marks.get_mut(s.index - 1) {
            *mark = Mark::of(&s.status);
        }
    }
    let step = if status.on_finish { None } else { program.steps.get(status.next) };
    if let Some(mark) = step.and_then(|s| marks.get_mut(s.sample)) {
        *mark = Mark::Current;
    }
    let target = match step {
        Some(s) => {
            let label = s.label.as_ref().map(|l| format!(" \"{l}\"")).unwrap_or_default();
            Some(format!("sample {}: row {} at {:.1} m{label}", s.sample + 1, s.row, s.y_m))
        }
        None if status.on_finish => Some("the finish".to_string()),
        None => None,
    };
    Snapshot {
        time_s: status.time_s,
        eta_s: trip.map(|_| status.time_s + remaining_s),
        paused: status.paused,
        planner: program.planner.to_string(),
        pose: Some(pose),
        lane: lane_at(field, pose.x_m),
        lanes: *field.lanes().end(),
        row_length_m: field.row_length_m(),
        heading_up: pose.yaw_rad.sin() >= 0.0,
        phase: current.map(phase_brief),
        controller: current.map(Phase::controller),
        target,
        action: trip.zip(status.phase).and_then(|(t, n)| t.plan.legs.get(n)).map(Leg::action),
        next_phases,
        samples_done: status.samples.len(),
        samples_total: mission.samples.len(),
        plans: plans.calls,
        plans_ok: plans.ok,
        plan_us_last: plans.last_us,
        plan_us_mean: if plans.calls == 0 { 0.0 } else { plans.total_us / plans.calls as f64 },
        plan_us_max: plans.max_us,
        planned_m: status.planned_m,
        driven_m: status.driven_m,
        remaining_m,
        cross_track_m: status.cross_track_m,
        cross_track_max_m: status.max_cross_track_m,
        min_clearance_m: status.min_clearance_m,
        marks,
        path,
    }
}
