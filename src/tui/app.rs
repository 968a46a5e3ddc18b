//! The UI's state and its one closed event type (the key map is in `keys.rs`). What the
//! keys do is here and in the files below: the map's view (`app/map_view.rs`), the replan
//! with the next planner (`app/replan.rs`), a real robot before its first motion
//! (`app/robot.rs`).

use crossterm::event::KeyEvent;

pub use super::field_map::FieldMap;
pub use super::keys::{Action, KEYS, action_for, key_name};
pub use super::overlay::Overlay;
pub use super::text::{clock, signed_change};
pub use crate::live::{Candidate, Fit, Mark, PlanTally, RunCommand, Snapshot, Target, Update};
use crate::mission::Mission;
use crate::sim::{Detach, Report, render_recap};

/// A replan candidate longer than what is left of the plan in use by more than this
/// fraction (and [`REPLAN_SLACK_M`]) is applied only with `y`, not with a second `p`.
pub const REPLAN_LONGER_LIMIT: f64 = 0.25;

/// Metres a candidate may be longer whatever the fraction (near the end, a few metres are
/// a large fraction of what is left).
pub const REPLAN_SLACK_M: f64 = 10.0;

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// A real robot, not yet started: the operator confirms the first motion.
    Ready,
    Running,
    Paused,
    Done,
    Failed,
    Aborted,
}

impl RunState {
    pub fn name(self) -> &'static str {
        match self {
            RunState::Ready => "READY",
            RunState::Running => "RUNNING",
            RunState::Paused => "PAUSED",
            RunState::Done => "DONE",
            RunState::Failed => "FAILED",
            RunState::Aborted => "ABORTED",
        }
    }
}

/// Where a replan asked for with `p` is. The first `p` asks the run for a candidate (which
/// changes nothing); with it shown, a second `p` (or Enter) applies it, unless it is much
/// longer ([`REPLAN_LONGER_LIMIT`]): then only `y` does.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplanStep {
    Idle,
    /// Asked for, not yet come.
    Asked,
    Shown(Box<Candidate>),
    /// Sent to the run, which replans at its next safe point: after `replans` replans.
    Applying {
        planner: String,
        replans: usize,
    },
}

impl Candidate {
    /// Longer than the plan in use by more than [`REPLAN_LONGER_LIMIT`] and
    /// [`REPLAN_SLACK_M`]: a second `p` does not apply it, `y` does.
    pub fn much_longer(&self) -> bool {
        self.length_m - self.current_m > (REPLAN_LONGER_LIMIT * self.current_m).max(REPLAN_SLACK_M)
    }
}

/// What the map shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// Centred on the robot, at the app's zoom.
    Follow,
    /// The whole field.
    Whole,
    /// Centred where the operator panned to (lane units, metres), at the app's zoom.
    Free { x: f64, y: f64 },
}

/// The one event type that drives the UI loop.
#[derive(Debug, Clone, PartialEq)]
pub enum UiEvent {
    Key(KeyEvent),
    /// Time passed (or the terminal was resized): redraw if anything changed.
    Tick,
    /// What the run reported.
    Run(Update),
    /// A signal asked the UI to leave (SIGHUP, SIGTERM).
    Signal(Detach),
}

/// The UI's whole state.
#[derive(Debug, Clone, PartialEq)]
pub struct App {
    pub mission: String,
    pub field: String,
    pub state: RunState,
    pub overlay: Overlay,
    pub snapshot: Snapshot,
    pub map: FieldMap,
    pub speed: f64,
    pub view: View,
    pub zoom: f64,
    /// Timestamped lines: plans, phases, samples, warnings, operator commands.
    pub log: Vec<(f64, String)>,
    /// How many lines the log is scrolled back from its end.
    pub log_back: usize,
    /// A pause or resume sent and not yet seen in a snapshot.
    pub pause_sent: Option<bool>,
    /// The `p` key's replan.
    pub replan: ReplanStep,
    /// The event log over the whole screen.
    pub log_full: bool,
    /// The last log line is a view change (the next one replaces it).
    view_noted: bool,
    /// The recap, once the run has ended.
    pub recap: Option<String>,
    pub quit: bool,
    /// The real robot this run drives (its name), `None` on the simulator.
    pub real_robot: Option<String>,
    /// The operator confirmed the first motion of a real robot: start the run.
    pub go: bool,
    /// The real robot continues a run from where it stands (not from the mission's start).
    pub continuing: bool,
}

impl App {
    pub fn new(mission: &str, field: &str, planner: &str) -> App {
        App {
            mission: mission.to_string(),
            field: field.to_string(),
            state: RunState::Running,
            overlay: Overlay::None,
            snapshot: Snapshot { planner: planner.to_string(), ..Snapshot::default() },
            map: FieldMap::default(),
            speed: 1.0,
            view: View::Follow,
            zoom: 4.0,
            log: Vec::new(),
            log_back: 0,
            pause_sent: None,
            replan: ReplanStep::Idle,
            log_full: false,
            view_noted: false,
            recap: None,
            quit: false,
            real_robot: None,
            go: false,
            continuing: false,
        }
    }

    /// The app for `mission`, with its field's map.
    pub fn for_mission(mission: &Mission) -> App {
        let mut app = App::new(&mission.name, mission.field.name(), mission.planner.name());
        app.map = FieldMap::of(mission);
        app.snapshot.samples_total = mission.samples.len();
        app.snapshot.marks = vec![Mark::Pending; mission.samples.len()];
        app
    }

    fn note(&mut self, time_s: f64, text: String) {
        self.view_noted = false;
        self.log.push((time_s, text));
        // A scrolled-back log stays where the operator put it.
        if self.log_back > 0 {
            self.log_back += 1;
        }
    }

    /// A line about a key the operator pressed, at the run's time.
    fn note_key(&mut self, key: &str, text: impl std::fmt::Display) {
        self.note(self.snapshot.time_s, format!("key {key}: {text}"));
    }

    /// A key that did nothing, and why.
    fn ignored(&mut self, key: &str, why: impl std::fmt::Display) {
        self.note(self.snapshot.time_s, format!("key {key} ignored: {why}"));
    }

    fn running(&self) -> bool {
        matches!(self.state, RunState::Running | RunState::Paused)
    }

    /// Applies one event; returns what to ask of the run.
    pub fn update(&mut self, event: UiEvent) -> Vec<RunCommand> {
        match event {
            UiEvent::Tick => Vec::new(),
            UiEvent::Run(Update::Snapshot(mut snapshot)) => {
                let candidate = snapshot.candidate.take();
                self.snapshot = *snapshot;
                if let Some(candidate) = candidate {
                    self.candidate_came(candidate);
                }
                self.replan_still_holds();
                if self.running() {
                    match self.pause_sent {
                        Some(paused) if paused != self.snapshot.paused => {}
                        _ => {
                            self.pause_sent = None;
                            self.state = if self.snapshot.paused {
                                RunState::Paused
                            } else {
                                RunState::Running
                            };
                        }
                    }
                }
                Vec::new()
            }
            UiEvent::Run(Update::Log(time_s, text) | Update::Progress(time_s, text)) => {
                self.note(time_s, text);
                Vec::new()
            }
            UiEvent::Run(Update::Finished(finished)) => {
                self.finish(&finished.report, finished.journal_error.as_deref());
                Vec::new()
            }
            UiEvent::Signal(why) => {
                self.quit = true;
                self.leave(why)
            }
            UiEvent::Key(key) => {
                let name = key_name(key);
                match action_for(key, self.overlay) {
                    Some(action) => self.act_on(action, &name),
                    None => {
                        let why = match self.overlay {
                            Overlay::ConfirmQuit => {
                                "the quit question is open (y quits, n goes on)"
                            }
                            Overlay::ConfirmDrive => {
                                "the robot has not started (g drives it, q quits)"
                            }
                            _ => "no such key (? lists them)",
                        };
                        self.ignored(&name, why);
                        Vec::new()
                    }
                }
            }
        }
    }

    /// Leaving a run: pause it first, so its journal records exactly where the robot
    /// stopped and `--resume` goes on from there; then detach.
    fn leave(&mut self, why: Detach) -> Vec<RunCommand> {
        match self.state {
            RunState::Running => vec![RunCommand::Pause, RunCommand::Detach(why)],
            RunState::Paused => vec![RunCommand::Detach(why)],
            _ => Vec::new(),
        }
    }

    /// The run ended: show its recap.
    fn finish(&mut self, report: &Report, journal_error: Option<&str>) {
        let state = if report.detached.is_some() {
            RunState::Paused
        } else if report.aborted {
            RunState::Aborted
        } else if report.totals.failed > 0 || journal_error.is_some() {
            RunState::Failed
        } else {
            RunState::Done
        };
        self.state = if report.detached.is_some() { self.state } else { state };
        for s in &report.samples {
            if let Some(mark) = self.snapshot.marks.get_mut(s.index - 1) {
                *mark = Mark::of(&s.status);
            }
        }
        let t = &report.totals;
        self.snapshot.samples_ok = t.ok;
        self.snapshot.samples_skipped = t.skipped;
        self.snapshot.samples_failed = t.failed;
        self.snapshot.time_s = t.sim_time_s;
        self.snapshot.cross_track_m = None;
        self.snapshot.cross_track_max_m = self.snapshot.cross_track_max_m.max(t.max_cross_track_m);
        self.snapshot.phase = None;
        self.snapshot.action = None;
        self.snapshot.next_phases.clear();
        self.snapshot.path.clear();
        self.snapshot.eta_s = None;
        self.replan = ReplanStep::Idle;
        if self.overlay == Overlay::Replan {
            self.overlay = Overlay::None;
        }
        let mut recap = render_recap(report, None).trim_start().to_string();
        if let Some(e) = journal_error {
            recap.push_str(&format!("journal   {e}\n"));
        }
        self.note(report.totals.sim_time_s, format!("mission {}", state.name().to_lowercase()));
        self.recap = Some(recap);
        if report.detached.is_none() {
            self.state = state;
            self.overlay = Overlay::Recap;
        }
    }

    /// Carries out an operator's action. Commands to the run are logged by the run itself
    /// (from its journal), so the log shows what the run did, not only what was asked; what
    /// only the UI does (a replan shown, the map moved) and keys that did nothing are logged
    /// here.
    pub fn act(&mut self, action: Action) -> Vec<RunCommand> {
        self.act_on(action, action.key())
    }

    /// [`App::act`] for a key named `key`: a real robot not yet started answers only its
    /// question; else each action does its one thing, or is logged as ignored and why.
    fn act_on(&mut self, action: Action, key: &str) -> Vec<RunCommand> {
        let mut commands = Vec::new();
        if self.state == RunState::Ready {
            self.before_start(action, key);
            return commands;
        }
        match action {
            Action::TogglePause if self.running() => commands.push(self.toggle_pause()),
            Action::Faster | Action::Slower if self.real_robot.is_some() => {
                self.ignored(key, "a real robot runs in real time");
            }
            Action::Faster | Action::Slower if self.running() => {
                commands.extend(self.change_speed(action == Action::Faster, key));
            }
            Action::SkipSample if self.running() => commands.push(RunCommand::SkipSample),
            Action::ReplanNextPlanner if self.running() => {
                commands = self.replan_key(key, false);
            }
            Action::Confirm if self.overlay == Overlay::Replan && self.running() => {
                commands = self.replan_key(key, true);
            }
            Action::Cancel if self.overlay == Overlay::Replan => self.keep_plan(key),
            Action::FitBudget if self.running() => commands = self.fit_key(key),
            Action::ToggleFollow => self.toggle_follow(key),
            Action::Pan { dx, dy } => self.pan(dx, dy, key),
            Action::ZoomIn | Action::ZoomOut => self.zoom_by(action == Action::ZoomIn, key),
            Action::ScrollLog { back } => self.scroll_log(back),
            Action::ToggleLog => self.log_full = !self.log_full,
            Action::Help => self.overlay = Overlay::Help,
            Action::Quit if self.running() => self.overlay = Overlay::ConfirmQuit,
            Action::Quit | Action::Confirm => commands = self.quit_now(),
            Action::Cancel => self.overlay = Overlay::None,
            Action::Go => self.ignored(key, "the run has started"),
            Action::TogglePause
            | Action::Faster
            | Action::Slower
            | Action::SkipSample
            | Action::ReplanNextPlanner
            | Action::FitBudget => {
                let why = format!("the run has ended ({})", self.state.name().to_lowercase());
                self.ignored(key, why);
            }
        }
        commands
    }

    /// Space: pause a running run, resume a paused one (shown at once, the snapshot that
    /// agrees awaited).
    fn toggle_pause(&mut self) -> RunCommand {
        let (state, command) = match self.state {
            RunState::Paused => (RunState::Running, RunCommand::Resume),
            _ => (RunState::Paused, RunCommand::Pause),
        };
        self.pause_sent = Some(state == RunState::Paused);
        self.state = state;
        command
    }

    /// `+` / `-`: twice or half the simulation's speed, within its limits.
    fn change_speed(&mut self, faster: bool, key: &str) -> Option<RunCommand> {
        let factor = if faster { 2.0 } else { 0.5 };
        // From "as fast as it goes" (0), slower and faster both start at 1x.
        let speed = if self.speed > 0.0 { (self.speed * factor).clamp(0.25, 1024.0) } else { 1.0 };
        if speed == self.speed {
            self.ignored(key, format!("the speed is at its limit, {speed}x"));
            return None;
        }
        self.speed = speed;
        Some(RunCommand::SetSpeed(self.speed))
    }

    /// PgUp / PgDn: the log five entries back or forward.
    fn scroll_log(&mut self, back: bool) {
        let most = self.log.len().saturating_sub(1);
        self.log_back =
            if back { (self.log_back + 5).min(most) } else { self.log_back.saturating_sub(5) };
    }

    /// Quit (confirmed, or nothing runs): leave the run and the UI.
    fn quit_now(&mut self) -> Vec<RunCommand> {
        let commands = self.leave(Detach::Quit);
        self.quit = true;
        // The run brakes to rest before the UI goes: show the map, not the question.
        self.overlay = Overlay::None;
        commands
    }
}

mod map_view;
mod replan;
mod robot;
#[cfg(test)]
mod tests;
