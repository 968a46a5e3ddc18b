//! A live run: the runner on its own thread, paced to real time (or a multiple of it),
//! commanded by whoever holds its [`RunCommand`] sender (the terminal UI, a signal handler)
//! and publishing [`Snapshot`]s of where it is and log lines of what happened.
//!
//! Architecture invariant: this module knows the runner and the journal, not the terminal.
//! It turns operator commands into the runner's directives at the next tick, journals every
//! event, and while a journal is being replayed it takes the journal's directives at their
//! ticks instead, unpaced, so a resumed run is exactly the run that was left.

use std::collections::VecDeque;
use std::f64::consts::FRAC_PI_2;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::control::wrap;
use crate::field::Field;
use crate::mission::Mission;
use crate::planner::{Destination, Heading, Leg, Plan, PlanError, Planner, PlannerKind, Pose};
use crate::program::text::{self, duration, metres, phase_brief};
use crate::program::{self, Outcome, Phase, Program, Replan, Trip};
use crate::robot::FieldPose;
use crate::robot::Robot;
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
    /// Compute what a replan with the next planner would give, from where the robot is, and
    /// show it (in the next snapshot's [`Snapshot::candidate`]); changes nothing in the run.
    PreviewReplan,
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

/// One planner's calls in a run: how many, how many planned, and their times.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanTally {
    pub planner: String,
    pub calls: usize,
    pub ok: usize,
    pub last_us: f64,
    pub mean_us: f64,
    pub max_us: f64,
}

/// A replan computed to be shown, not applied (the `p` key's first press): what the next
/// planner would plan from where the robot is, against what is left of the plan in use.
/// Computing it changes nothing in the run, its journal or its replay.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Candidate {
    /// The planner in use, and the one a replan asks for.
    pub current: String,
    pub planner: String,
    /// When it was computed; the replans by then and the samples finished before it starts
    /// (a replan since, or another sample finished, makes it stale).
    pub time_s: f64,
    pub replans: usize,
    pub finished: usize,
    /// The samples a replan plans again, and how many of them each plan reaches.
    pub samples: usize,
    pub current_planned: usize,
    pub planned: usize,
    /// Metres and ETA: what is left of the plan in use, and the candidate's from here.
    pub current_m: f64,
    pub current_eta_s: f64,
    pub length_m: f64,
    pub eta_s: f64,
    /// Why a replan would not take it (it reaches fewer samples; nothing is left to plan).
    pub refused: Option<String>,
    /// Wall time the candidate took to plan.
    pub compute_ms: f64,
    /// Its path on the map, as [`Snapshot::path`].
    pub path: Vec<(f64, f64)>,
}

impl Candidate {
    /// How much longer than what is left of the plan in use, as a fraction (0.25: 25%).
    pub fn longer_by(&self) -> f64 {
        (self.length_m - self.current_m) / self.current_m.max(1.0)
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
    /// The phase being executed: what, its controller, its target, the paper's action.
    pub phase: Option<String>,
    pub controller: Option<&'static str>,
    pub target: Option<String>,
    pub action: Option<[u32; 2]>,
    pub next_phases: Vec<String>,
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

/// Planning calls and their times, per planner, shared by the timed planners of a run.
#[derive(Debug, Clone, Default)]
struct PlanStats {
    /// In the order the planners were first called.
    planners: Vec<(PlannerKind, Tally)>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    calls: usize,
    ok: usize,
    last_us: f64,
    total_us: f64,
    max_us: f64,
}

impl PlanStats {
    fn add(&mut self, kind: PlannerKind, ok: bool, us: f64) {
        let at = match self.planners.iter().position(|(k, _)| *k == kind) {
            Some(at) => at,
            None => {
                self.planners.push((kind, Tally::default()));
                self.planners.len() - 1
            }
        };
        let t = &mut self.planners[at].1;
        t.calls += 1;
        t.ok += usize::from(ok);
        t.last_us = us;
        t.total_us += us;
        t.max_us = t.max_us.max(us);
    }

    fn tallies(&self) -> Vec<PlanTally> {
        self.planners
            .iter()
            .map(|(kind, t)| PlanTally {
                planner: kind.name().to_string(),
                calls: t.calls,
                ok: t.ok,
                last_us: t.last_us,
                mean_us: if t.calls == 0 { 0.0 } else { t.total_us / t.calls as f64 },
                max_us: t.max_us,
            })
            .collect()
    }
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
            s.add(self.inner.kind(), result.is_ok(), us);
        }
        result
    }
}

fn timed(stats: Arc<Mutex<PlanStats>>) -> impl Fn(PlannerKind, &Field, &Robot) -> Box<dyn Planner> {
    move |kind, field, robot| {
        Box::new(Timed { inner: kind.build(field, robot), stats: stats.clone() })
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
    seen: Seen,
    /// A replan candidate computed, for the next snapshot.
    candidate: Option<Box<Candidate>>,
}

/// What the supervisor has seen of the run, tick by tick, beyond what a [`Status`] holds.
#[derive(Debug, Default)]
struct Seen {
    /// The largest cross-track error at any tick (every "now" a snapshot can show).
    cross_track_max_m: f64,
    /// The robot's track so far, in the field frame (see [`extend_trail`]).
    trail: Vec<(f64, f64)>,
    replans: usize,
}

impl Seen {
    fn observe(&mut self, status: &Status<'_>) {
        self.cross_track_max_m =
            self.cross_track_max_m.max(status.cross_track_m).max(status.max_cross_track_m);
        extend_trail(&mut self.trail, (status.pose.x_m, status.pose.y_m));
    }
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
            seen: Seen::default(),
            candidate: None,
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
            // `command`, `pace` and `wait` answer previews; no directive is taken for one.
            RunCommand::PreviewReplan => unreachable!("a preview is answered, not directed"),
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
                Ok(RunCommand::PreviewReplan) => self.preview(status),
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
        let mut snapshot = snapshot(self.mission, status, &stats, &self.seen);
        snapshot.candidate = self.candidate.take();
        (self.watch)(Update::Snapshot(Box::new(snapshot)));
    }

    /// Answers a [`RunCommand::PreviewReplan`]: plans the candidate and sends it in a
    /// snapshot. The run, its journal and its replay know nothing of it.
    fn preview(&mut self, status: &Status<'_>) {
        let started = Instant::now();
        let mut candidate = candidate(self.mission, status, self.seen.replans);
        candidate.compute_ms = started.elapsed().as_secs_f64() * 1e3;
        self.candidate = Some(Box::new(candidate));
        self.publish(status, true);
    }

    /// The next operator command that is a directive, answering previews on the way.
    fn command(&mut self, status: &Status<'_>) -> Option<RunCommand> {
        loop {
            match self.queued.pop_front().or_else(|| self.inbox.try_recv().ok())? {
                RunCommand::PreviewReplan => self.preview(status),
                command => return Some(command),
            }
        }
    }
}

impl<W: FnMut(Update)> Supervisor for Live<'_, W> {
    fn event(&mut self, event: &Event, status: &Status<'_>) {
        self.seen.observe(status);
        if matches!(event, Event::Replanned { .. }) {
            self.seen.replans += 1;
        }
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
        self.seen.observe(status);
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
        if let Some(command) = self.command(status) {
            return Some(self.directive(command));
        }
        self.pace(status);
        self.publish(status, false);
        None
    }

    fn wait(&mut self, status: &Status<'_>) -> Directive {
        self.seen.observe(status);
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
        let command = loop {
            let command = match self.queued.pop_front() {
                Some(command) => command,
                // Blocks: a paused run uses no processor time.
                None => self.inbox.recv().unwrap_or(RunCommand::Detach(Detach::Quit)),
            };
            match command {
                RunCommand::PreviewReplan => self.preview(status),
                command => break command,
            }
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

/// The map's x of a point `x_m` across the field (lane j's centre at j).
fn map_x_of(field: &Field, x_m: f64) -> f64 {
    x_m / field.row_spacing_m() + 0.5
}

/// Corners of a trip's path on the map, from leg `from` on, on a field of rows `spacing_m`
/// apart (a switch around an obstacle by its corners). With `under_way`, leg `from` is
/// being driven: its start is behind the robot and left out.
fn path_of(trip: &Trip, from: usize, under_way: bool, spacing_m: f64, out: &mut Vec<(f64, f64)>) {
    for (n, leg) in trip.plan.legs.iter().enumerate().skip(from) {
        let current = under_way && n == from;
        match leg {
            Leg::Drive { lane, from_y, to_y, .. } => {
                if !current {
                    out.push((map_x(*lane), *from_y));
                }
                out.push((map_x(*lane), *to_y));
            }
            Leg::Cross { y, from_lane, to_lane, via, .. } => {
                if !current {
                    out.push((map_x(*from_lane), *y));
                }
                out.extend(via.iter().map(|c| (c.x_m / spacing_m + 0.5, c.y_m)));
                out.push((map_x(*to_lane), *y));
            }
        }
    }
}

/// The trips after the current one: the remaining steps' and the finish.
fn later_trips<'s>(status: &'s Status<'_>) -> impl Iterator<Item = &'s Trip> + Clone {
    let program = status.program;
    let upcoming = program.steps.get(status.next + 1..).unwrap_or_default();
    upcoming
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        })
        .chain(if status.on_finish { None } else { program.finish.as_ref() })
}

/// What is left of the current phase, as a fraction (1 before it starts).
fn phase_left(status: &Status<'_>, phase: &Phase) -> f64 {
    if status.phase.is_some() {
        1.0 - (status.phase_driven_m / phase.length_m().max(1e-9)).min(1.0)
    } else {
        1.0
    }
}

/// Metres and seconds left of the program in use: the rest of this phase, the rest of this
/// trip, the trips after it.
fn remaining(status: &Status<'_>) -> (f64, f64) {
    let phase_at = status.phase.unwrap_or(0);
    let (mut metres, mut seconds) = (0.0, 0.0);
    if let Some(trip) = status.trip() {
        for (n, phase) in trip.phases.iter().enumerate().skip(phase_at) {
            let left = if n == phase_at { phase_left(status, phase) } else { 1.0 };
            metres += phase.length_m() * left;
            seconds += phase.duration_s() * left;
        }
    }
    for t in later_trips(status) {
        metres += t.length_m;
        seconds += t.duration_s;
    }
    (metres, seconds)
}

/// The robot's track so far: corners in the field frame, kept few. A move goes on the
/// last segment when it stays within a few centimetres of its line and keeps its way;
/// moves of less than that (a turn in place) wait until they add up.
fn extend_trail(trail: &mut Vec<(f64, f64)>, p: (f64, f64)) {
    const TOLERANCE_M: f64 = 0.05;
    const MOST: usize = 4096;
    let Some(&b) = trail.last() else {
        trail.push(p);
        return;
    };
    let (bp, bp_m) = ((p.0 - b.0, p.1 - b.1), (p.0 - b.0).hypot(p.1 - b.1));
    if bp_m < TOLERANCE_M {
        return;
    }
    if let Some(&a) = trail.len().checked_sub(2).and_then(|i| trail.get(i)) {
        let ab = (b.0 - a.0, b.1 - a.1);
        let ab_m = ab.0.hypot(ab.1).max(1e-9);
        // p's distance from the line a-b, and the cosine between a-b and b-p.
        let off = (ab.0 * (p.1 - a.1) - ab.1 * (p.0 - a.0)).abs() / ab_m;
        let along = (ab.0 * bp.0 + ab.1 * bp.1) / (ab_m * bp_m);
        if off < TOLERANCE_M && along > 0.99 {
            if let Some(last) = trail.last_mut() {
                *last = p;
            }
            return;
        }
    }
    if trail.len() >= MOST {
        trail.drain(..MOST / 4);
    }
    trail.push(p);
}

/// What a status looks like to the UI.
fn snapshot(mission: &Mission, status: &Status<'_>, plans: &PlanStats, seen: &Seen) -> Snapshot {
    let field = &mission.field;
    let pose = status.pose;
    let trip = status.trip();
    let program = status.program;
    let phase_at = status.phase.unwrap_or(0);
    let current: Option<&Phase> = trip.and_then(|t| t.phases.get(phase_at));
    let (remaining_m, remaining_s) = remaining(status);
    let mut next_phases: Vec<String> = trip
        .map(|t| t.phases.iter().skip(phase_at + 1).map(phase_brief).collect())
        .unwrap_or_default();
    for t in later_trips(status) {
        if next_phases.len() >= 3 {
            break;
        }
        next_phases.extend(t.phases.iter().map(phase_brief));
    }
    next_phases.truncate(3);
    let mut path = vec![(map_x(lane_at(field, pose.x_m)), pose.y_m)];
    if let Some(trip) = trip {
        path_of(trip, phase_at, status.phase.is_some(), field.row_spacing_m(), &mut path);
    }
    for t in later_trips(status).take(2) {
        path_of(t, 0, false, field.row_spacing_m(), &mut path);
    }
    let mut trail: Vec<(f64, f64)> =
        seen.trail.iter().map(|&(x, y)| (map_x_of(field, x), y)).collect();
    trail.push((map_x_of(field, pose.x_m), pose.y_m));
    let mut marks = vec![Mark::Pending; mission.samples.len()];
    let (mut ok, mut skipped, mut failed) = (0, 0, 0);
    for s in status.samples {
        let mark = Mark::of(&s.status);
        match mark {
            Mark::Done => ok += 1,
            Mark::Skipped => skipped += 1,
            _ => failed += 1,
        }
        if let Some(m) = marks.get_mut(s.index - 1) {
            *m = mark;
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
    let lane = lane_at(field, pose.x_m);
    let following = matches!(current, Some(Phase::FollowLane { .. })) && status.phase.is_some();
    Snapshot {
        time_s: status.time_s,
        eta_s: trip.map(|_| status.time_s + remaining_s),
        paused: status.paused,
        planner: program.planner.to_string(),
        pose: Some(pose),
        lane,
        lanes: *field.lanes().end(),
        row_length_m: field.row_length_m(),
        heading_up: pose.yaw_rad.sin() >= 0.0,
        phase: current.map(|p| phase_in(p, lane, pose)),
        controller: current.map(Phase::controller),
        target,
        action: trip.zip(status.phase).and_then(|(t, n)| t.plan.legs.get(n)).map(Leg::action),
        next_phases,
        samples_ok: ok,
        samples_skipped: skipped,
        samples_failed: failed,
        samples_total: mission.samples.len(),
        plans: plans.tallies(),
        replans: seen.replans,
        planned_m: status.planned_m,
        driven_m: status.driven_m,
        remaining_m,
        cross_track_m: following.then_some(status.cross_track_m),
        cross_track_max_m: seen.cross_track_max_m.max(status.max_cross_track_m),
        min_clearance_m: status.min_clearance_m,
        marks,
        path,
        trail,
        candidate: None,
    }
}

/// The phase being driven, as the robot at `pose` in `lane` drives it (see
/// [`text::phase_now`]): facing means within 10 degrees of the way the phase ends.
fn phase_in(phase: &Phase, lane: u32, pose: FieldPose) -> String {
    let facing = match phase {
        Phase::SwitchLane { heading, .. } => {
            let yaw = if *heading == Heading::Up { FRAC_PI_2 } else { -FRAC_PI_2 };
            wrap(pose.yaw_rad - yaw).abs() < 10f64.to_radians()
        }
        _ => true,
    };
    text::phase_now(phase, lane, facing)
}

/// What a replan with the next planner would give now (see [`Candidate`]): from where the
/// runner would start it (the robot's place in a lane; the end of a row switch, which is
/// finished first; the end of the trip at its sample) over the samples it would plan.
fn candidate(mission: &Mission, status: &Status<'_>, replans: usize) -> Candidate {
    let program = status.program;
    let field = &mission.field;
    let current = program.planner;
    let asked = program::next_planner(current, field, &mission.robot);
    let (current_m, current_s) = remaining(status);
    let mut c = Candidate {
        current: current.to_string(),
        planner: asked.to_string(),
        time_s: status.time_s,
        replans,
        finished: status.samples.len(),
        current_m,
        current_eta_s: status.time_s + current_s,
        ..Candidate::default()
    };
    let trip = status.trip();
    let phase = trip.zip(status.phase).and_then(|(t, n)| Some((t, n, t.phases.get(n)?)));
    let pose = status.pose;
    let here = Pose {
        lane: lane_at(field, pose.x_m),
        y: pose.y_m.clamp(0.0, field.row_length_m()),
        heading: if pose.yaw_rad.sin() >= 0.0 { Heading::Up } else { Heading::Down },
    };
    // Where the replan starts, the first step it plans again, and what is driven before it.
    let (start, first, lead_m, lead_s, mut path) = match phase {
        Some((_, _, Phase::FollowLane { lane, heading, .. })) => {
            let start = Pose { lane: *lane, y: here.y, heading: *heading };
            (start, status.next, 0.0, 0.0, vec![(map_x(*lane), pose.y_m)])
        }
        Some((trip, n, p @ Phase::SwitchLane { to_lane, y, heading, .. })) => {
            let left = phase_left(status, p);
            let mut path = vec![(map_x(here.lane), pose.y_m)];
            path_of(trip, n, true, field.row_spacing_m(), &mut path);
            path.truncate(path.len().min(2 + trip.plan.legs.get(n).map_or(0, via_len)));
            let start = Pose { lane: *to_lane, y: *y, heading: *heading };
            (start, status.next, p.length_m() * left, p.duration_s() * left, path)
        }
        Some((trip, n, p @ Phase::Sample { .. })) if n + 1 == trip.phases.len() => {
            // The sample being taken is finished before the replan.
            c.finished += 1;
            let left = phase_left(status, p);
            let path = vec![(map_x(trip.end.lane), trip.end.y)];
            (trip.end, status.next + 1, 0.0, p.duration_s() * left, path)
        }
        _ => (here, status.next, 0.0, 0.0, vec![(map_x(here.lane), pose.y_m)]),
    };
    let rest =
        if status.on_finish { &[][..] } else { program.steps.get(first..).unwrap_or_default() };
    let mut samples: Vec<usize> = rest.iter().map(|s| s.sample).collect();
    samples.sort_unstable();
    c.samples = samples.len();
    c.current_planned = rest.iter().filter(|s| matches!(s.outcome, Outcome::Planned(_))).count();
    if samples.is_empty() {
        c.refused = Some("no sample is left to replan".to_string());
        return c;
    }
    if asked == current {
        c.refused = Some(format!("no other planner can plan on field {}", field.name()));
        return c;
    }
    let what = Replan { start, samples, planner: Some(asked) };
    let planned =
        program::compile_with(mission, &what, &|kind, field, robot| kind.build(field, robot));
    let t = &planned.totals;
    c.planned = t.planned;
    c.length_m = lead_m + t.length_m;
    c.eta_s = status.time_s + lead_s + t.duration_s;
    for step in &planned.steps {
        if let Outcome::Planned(trip) = &step.outcome {
            path_of(trip, 0, false, field.row_spacing_m(), &mut path);
        }
    }
    if let Some(finish) = &planned.finish {
        path_of(finish, 0, false, field.row_spacing_m(), &mut path);
    }
    c.path = path;
    // The runner's policy: a replan that plans fewer samples is refused.
    if let Some(fewer) = program::fewer_samples(&planned, asked, current, c.current_planned) {
        c.refused = Some(format!("{fewer}; a replan keeps {current}"));
    }
    c
}

fn via_len(leg: &Leg) -> usize {
    match leg {
        Leg::Cross { via, .. } => via.len(),
        Leg::Drive { .. } => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> (Mission, Program) {
        let checked = crate::mission::check_file(std::path::Path::new("missions/demo.mission"));
        let mission = checked.mission.expect("the demo mission checks");
        let program = program::compile(&mission);
        (mission, program)
    }

    /// A status at `pose` in phase `phase` of step `next`.
    fn status<'p>(program: &'p Program, next: usize, phase: usize, pose: FieldPose) -> Status<'p> {
        Status {
            tick: 1,
            time_s: 100.0,
            pose,
            paused: false,
            program,
            next,
            on_finish: false,
            phase: Some(phase),
            phase_driven_m: 0.4,
            samples: &[],
            planned_m: 0.0,
            driven_m: 0.0,
            cross_track_m: 0.0,
            max_cross_track_m: 0.0,
            min_clearance_m: None,
        }
    }

    #[test]
    fn the_turn_around_in_the_lane_switched_to_reads_turn_around() {
        // demo-8 with astar: the switch in the alley at 15 m from lane 5 to lane 4 that ends
        // facing up (the robot came down lane 5): in lane 4, the robot turns around there.
        let (mission, program) = demo();
        let at = program.steps.iter().enumerate().find_map(|(i, step)| match &step.outcome {
            Outcome::Planned(trip) => trip
                .phases
                .iter()
                .position(|p| {
                    matches!(
                        p,
                        Phase::SwitchLane { from_lane: 5, to_lane: 4, heading: Heading::Up, .. }
                    )
                })
                .map(|n| (i, n)),
            _ => None,
        });
        let (next, phase) = at.expect("the demo's switch from lane 5 to lane 4");
        let field = &mission.field;
        let pose =
            |lane: u32, yaw_rad: f64| FieldPose { x_m: field.lane_x_m(lane), y_m: 15.0, yaw_rad };
        let shown = |pose: FieldPose| {
            let s = snapshot(
                &mission,
                &status(&program, next, phase, pose),
                &PlanStats::default(),
                &Seen::default(),
            );
            s.phase.expect("a phase")
        };
        // Leaving lane 5, facing across: a switch; in lane 4, still turning: a turn-around;
        // facing up in lane 4: the switch's end.
        assert_eq!(shown(pose(5, std::f64::consts::PI)), "switch in the alley at 15 m to lane 4");
        assert_eq!(
            shown(pose(4, std::f64::consts::PI)),
            "turn around in the alley at 15 m in lane 4, to face up"
        );
        assert_eq!(shown(pose(4, FRAC_PI_2)), "switch in the alley at 15 m to lane 4");
    }

    #[test]
    fn the_trail_keeps_corners_only() {
        let mut trail = Vec::new();
        for i in 0..=100 {
            extend_trail(&mut trail, (1.0, f64::from(i) * 0.1));
        }
        for i in 1..=50 {
            extend_trail(&mut trail, (1.0 + f64::from(i) * 0.02, 10.0));
        }
        for i in 1..=100 {
            extend_trail(&mut trail, (2.0, 10.0 - f64::from(i) * 0.1));
        }
        // Up, across (a small step at a time), down: four corners, give or take one at the
        // turn, each within the tolerance.
        assert!(trail.len() <= 5, "{trail:?}");
        let near = |q: (f64, f64)| trail.iter().any(|t| (t.0 - q.0).hypot(t.1 - q.1) <= 0.05);
        assert!(
            [(1.0, 0.0), (1.0, 10.0), (2.0, 10.0), (2.0, 0.0)].into_iter().all(near),
            "{trail:?}"
        );
        assert_eq!((trail[0], trail[trail.len() - 1]), ((1.0, 0.0), (2.0, 0.0)));
        // A sideways creep off a long segment is a corner, not a turn of the segment.
        let mut trail = vec![(0.0, 0.0), (0.0, 60.0)];
        for i in 1..=100 {
            extend_trail(&mut trail, (f64::from(i) * 0.01, 60.0 + f64::from(i) * 1e-4));
        }
        assert_eq!(trail[1], (0.0, 60.0), "{trail:?}");
    }

    #[test]
    fn the_path_ahead_starts_at_the_robot_not_behind_it() {
        // Part way along a lane, the path is the robot, then the rest of that lane: not the
        // lane's start, which is behind.
        let (mission, program) = demo();
        let (next, phase, lane, from_y, to_y) = program
            .steps
            .iter()
            .enumerate()
            .find_map(|(i, step)| match &step.outcome {
                Outcome::Planned(trip) => {
                    trip.phases.iter().enumerate().find_map(|(n, p)| match p {
                        Phase::FollowLane { lane, from_y, to_y, .. }
                            if (to_y - from_y).abs() > 5.0 =>
                        {
                            Some((i, n, *lane, *from_y, *to_y))
                        }
                        _ => None,
                    })
                }
                _ => None,
            })
            .expect("a lane phase");
        let y = (from_y + to_y) / 2.0;
        let pose = FieldPose { x_m: mission.field.lane_x_m(lane), y_m: y, yaw_rad: FRAC_PI_2 };
        let s = snapshot(
            &mission,
            &status(&program, next, phase, pose),
            &PlanStats::default(),
            &Seen::default(),
        );
        assert_eq!(&s.path[..2], &[(f64::from(lane), y), (f64::from(lane), to_y)]);
        assert_eq!(s.cross_track_m, Some(0.0), "a lane is followed");
    }
}
