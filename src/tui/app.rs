//! The UI's state, its one closed event type, and the key map.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

pub use crate::live::{Mark, RunCommand, Snapshot, Update};
use crate::mission::Mission;
use crate::sim::{Detach, Report, render_recap};

/// The field as the map draws it: across the rows in lane units (lane j at x = j, row k at
/// x = k - 1/2), along them in metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FieldMap {
    pub rows: u32,
    pub first_lane: u32,
    pub last_lane: u32,
    pub row_length_m: f64,
    pub headland_m: f64,
    /// Alleys: (y of the centre, width).
    pub alleys: Vec<(f64, f64)>,
    /// Blocked stretches: (lane, from y, to y).
    pub blocks: Vec<(u32, f64, f64)>,
    /// Headland obstacles: each outline's corners, in map units (lanes across, metres along).
    pub obstacles: Vec<Vec<(f64, f64)>>,
    /// The mission's samples: (row, y), in the mission's order.
    pub samples: Vec<(u32, f64)>,
}

impl FieldMap {
    pub fn of(mission: &Mission) -> FieldMap {
        let field = &mission.field;
        FieldMap {
            rows: field.rows(),
            first_lane: *field.lanes().start(),
            last_lane: *field.lanes().end(),
            row_length_m: field.row_length_m(),
            headland_m: field.headland_m(),
            alleys: field.alleys().iter().map(|a| (a.y_m, a.width_m)).collect(),
            blocks: field.blocked().iter().map(|b| (b.lane, b.from_y_m, b.to_y_m)).collect(),
            obstacles: field
                .obstacles()
                .iter()
                .map(|o| {
                    let s = field.row_spacing_m();
                    o.polygon.exterior().coords().map(|c| (c.x / s + 0.5, c.y)).collect()
                })
                .collect(),
            samples: mission.samples.iter().map(|s| (s.row, s.y_m)).collect(),
        }
    }
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    Running,
    Paused,
    Done,
    Failed,
    Aborted,
}

impl RunState {
    pub fn name(self) -> &'static str {
        match self {
            RunState::Running => "RUNNING",
            RunState::Paused => "PAUSED",
            RunState::Done => "DONE",
            RunState::Failed => "FAILED",
            RunState::Aborted => "ABORTED",
        }
    }
}

/// What is drawn over the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    None,
    Help,
    ConfirmQuit,
    /// The run's recap, once it has ended.
    Recap,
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

/// Every thing an operator can ask for; keys map to these.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    TogglePause,
    Faster,
    Slower,
    SkipSample,
    ReplanNextPlanner,
    ToggleFollow,
    Pan {
        dx: i8,
        dy: i8,
    },
    ZoomIn,
    ZoomOut,
    /// Scroll the event log back (older) or forward.
    ScrollLog {
        back: bool,
    },
    Help,
    Quit,
    Confirm,
    Cancel,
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

/// The key map: every key the help overlay lists.
pub fn action_for(key: KeyEvent, overlay: Overlay) -> Option<Action> {
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(Action::Quit);
    }
    if overlay == Overlay::ConfirmQuit {
        return match key.code {
            KeyCode::Char('y') | KeyCode::Enter => Some(Action::Confirm),
            KeyCode::Char('n') | KeyCode::Esc | KeyCode::Char('q') => Some(Action::Cancel),
            _ => None,
        };
    }
    Some(match key.code {
        KeyCode::Char(' ') => Action::TogglePause,
        KeyCode::Char('+') | KeyCode::Char('=') => Action::Faster,
        KeyCode::Char('-') => Action::Slower,
        KeyCode::Char('n') => Action::SkipSample,
        KeyCode::Char('p') => Action::ReplanNextPlanner,
        KeyCode::Char('f') => Action::ToggleFollow,
        KeyCode::Left | KeyCode::Char('h') => Action::Pan { dx: -1, dy: 0 },
        KeyCode::Right | KeyCode::Char('l') => Action::Pan { dx: 1, dy: 0 },
        KeyCode::Up | KeyCode::Char('k') => Action::Pan { dx: 0, dy: 1 },
        KeyCode::Down | KeyCode::Char('j') => Action::Pan { dx: 0, dy: -1 },
        KeyCode::Char('z') => Action::ZoomIn,
        KeyCode::Char('Z') => Action::ZoomOut,
        KeyCode::PageUp => Action::ScrollLog { back: true },
        KeyCode::PageDown => Action::ScrollLog { back: false },
        KeyCode::Char('?') => Action::Help,
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Esc => Action::Cancel,
        _ => return None,
    })
}

/// The keys, for the help overlay.
pub const KEYS: &[(&str, &str)] = &[
    ("space", "pause / resume (the robot stops safely first)"),
    ("+ / -", "simulation speed up / down"),
    ("n", "skip the current sample"),
    ("p", "replan the remaining samples with the next planner"),
    ("f", "follow the robot / show the whole field"),
    ("arrows, hjkl", "pan the map"),
    ("z / Z", "zoom in / out"),
    ("PgUp / PgDn", "scroll the event log"),
    ("?", "this help"),
    ("q, Ctrl-C", "quit (asks while a mission runs)"),
    ("Esc", "close this overlay"),
];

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
    /// The recap, once the run has ended.
    pub recap: Option<String>,
    pub quit: bool,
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
            recap: None,
            quit: false,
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
        self.log.push((time_s, text));
        // A scrolled-back log stays where the operator put it.
        if self.log_back > 0 {
            self.log_back += 1;
        }
    }

    fn running(&self) -> bool {
        matches!(self.state, RunState::Running | RunState::Paused)
    }

    /// Applies one event; returns what to ask of the run.
    pub fn update(&mut self, event: UiEvent) -> Vec<RunCommand> {
        match event {
            UiEvent::Tick => Vec::new(),
            UiEvent::Run(Update::Snapshot(snapshot)) => {
                self.snapshot = *snapshot;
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
            UiEvent::Key(key) => match action_for(key, self.overlay) {
                Some(action) => self.act(action),
                None => Vec::new(),
            },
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
        self.snapshot.samples_done = report.samples.len();
        self.snapshot.time_s = report.totals.sim_time_s;
        self.snapshot.phase = None;
        self.snapshot.controller = None;
        self.snapshot.action = None;
        self.snapshot.next_phases.clear();
        self.snapshot.path.clear();
        self.snapshot.eta_s = None;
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

    /// The map's current centre: (lane units, metres).
    pub fn centre(&self) -> (f64, f64) {
        let m = &self.map;
        let whole = (f64::from(m.rows) / 2.0, m.row_length_m / 2.0);
        match (self.view, self.snapshot.pose) {
            (View::Follow, Some(pose)) => (f64::from(self.snapshot.lane), pose.y_m),
            (View::Free { x, y }, _) => (x, y),
            _ => whole,
        }
    }

    /// Carries out an operator's action. Commands to the run are logged by the run itself
    /// (from its journal), so the log shows what the run did, not only what was asked.
    pub fn act(&mut self, action: Action) -> Vec<RunCommand> {
        let mut commands = Vec::new();
        match action {
            Action::TogglePause if self.running() => {
                let (state, command) = match self.state {
                    RunState::Paused => (RunState::Running, RunCommand::Resume),
                    _ => (RunState::Paused, RunCommand::Pause),
                };
                self.pause_sent = Some(state == RunState::Paused);
                self.state = state;
                commands.push(command);
            }
            Action::Faster | Action::Slower if self.running() => {
                let factor = if action == Action::Faster { 2.0 } else { 0.5 };
                // From "as fast as it goes" (0), slower and faster both start at 1x.
                self.speed =
                    if self.speed > 0.0 { (self.speed * factor).clamp(0.25, 1024.0) } else { 1.0 };
                commands.push(RunCommand::SetSpeed(self.speed));
            }
            Action::SkipSample if self.running() => commands.push(RunCommand::SkipSample),
            Action::ReplanNextPlanner if self.running() => {
                commands.push(RunCommand::ReplanNextPlanner)
            }
            Action::ToggleFollow => {
                self.view = if self.view == View::Follow { View::Whole } else { View::Follow };
            }
            Action::Pan { dx, dy } => {
                let (x, y) = self.centre();
                let zoom = if self.view == View::Whole { 1.0 } else { self.zoom };
                if self.view == View::Whole {
                    self.zoom = 1.0;
                }
                let (step_x, step_y) =
                    (f64::from(self.map.rows) / 8.0 / zoom, self.map.row_length_m / 8.0 / zoom);
                self.view =
                    View::Free { x: x + f64::from(dx) * step_x, y: y + f64::from(dy) * step_y };
            }
            Action::ZoomIn | Action::ZoomOut => {
                if self.view == View::Whole {
                    let (x, y) = self.centre();
                    self.view = View::Free { x, y };
                    self.zoom = 1.0;
                }
                self.zoom = if action == Action::ZoomIn {
                    (self.zoom * 2.0).min(64.0)
                } else {
                    (self.zoom / 2.0).max(1.0)
                };
            }
            Action::ScrollLog { back } => {
                let most = self.log.len().saturating_sub(1);
                self.log_back = if back {
                    (self.log_back + 5).min(most)
                } else {
                    self.log_back.saturating_sub(5)
                };
            }
            Action::Help => self.overlay = Overlay::Help,
            Action::Quit if self.running() => self.overlay = Overlay::ConfirmQuit,
            Action::Quit | Action::Confirm => {
                commands = self.leave(Detach::Quit);
                self.quit = true;
                // The run brakes to rest before the UI goes: show the map, not the question.
                self.overlay = Overlay::None;
            }
            Action::Cancel => self.overlay = Overlay::None,
            Action::TogglePause
            | Action::Faster
            | Action::Slower
            | Action::SkipSample
            | Action::ReplanNextPlanner => {}
        }
        commands
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> UiEvent {
        UiEvent::Key(KeyEvent::from(code))
    }

    fn snapshot(paused: bool) -> UiEvent {
        UiEvent::Run(Update::Snapshot(Box::new(Snapshot { paused, ..Snapshot::default() })))
    }

    #[test]
    fn pause_resume_and_quit_with_confirmation() {
        let mut app = App::new("m", "f", "astar");
        assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Pause]);
        assert_eq!(app.state, RunState::Paused);
        // A snapshot from before the run took the pause does not undo it on the screen.
        app.update(snapshot(false));
        assert_eq!(app.state, RunState::Paused);
        app.update(snapshot(true));
        assert_eq!(app.pause_sent, None);
        assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Resume]);
        assert!(app.update(key(KeyCode::Char('q'))).is_empty());
        assert_eq!(app.overlay, Overlay::ConfirmQuit);
        assert!(!app.quit);
        app.update(key(KeyCode::Esc));
        assert_eq!(app.overlay, Overlay::None);
        app.update(key(KeyCode::Char('q')));
        let quit = vec![RunCommand::Pause, RunCommand::Detach(Detach::Quit)];
        assert_eq!(app.update(key(KeyCode::Char('y'))), quit);
        assert_eq!(app.overlay, Overlay::None, "no question while the robot brakes");
        assert!(app.quit);
    }

    #[test]
    fn a_run_that_starts_paused_shows_paused() {
        let mut app = App::new("m", "f", "astar");
        app.update(snapshot(true));
        assert_eq!(app.state, RunState::Paused);
        assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Resume]);
    }

    #[test]
    fn signals_detach_the_run() {
        let mut app = App::new("m", "f", "astar");
        let commands = app.update(UiEvent::Signal(Detach::Hangup));
        assert_eq!(commands, vec![RunCommand::Pause, RunCommand::Detach(Detach::Hangup)]);
        assert!(app.quit);
    }

    #[test]
    fn speed_zoom_pan_and_views() {
        let mut app = App::new("m", "f", "astar");
        app.map.rows = 16;
        app.map.row_length_m = 80.0;
        assert_eq!(app.update(key(KeyCode::Char('+'))), vec![RunCommand::SetSpeed(2.0)]);
        assert_eq!(app.update(key(KeyCode::Char('-'))), vec![RunCommand::SetSpeed(1.0)]);
        assert_eq!(app.view, View::Follow);
        app.update(key(KeyCode::Char('f')));
        assert_eq!(app.view, View::Whole);
        assert_eq!(app.centre(), (8.0, 40.0));
        app.update(key(KeyCode::Left));
        assert_eq!(app.view, View::Free { x: 6.0, y: 40.0 });
        app.update(key(KeyCode::Char('z')));
        assert_eq!(app.zoom, 2.0);
        app.update(key(KeyCode::Char('k')));
        assert_eq!(app.view, View::Free { x: 6.0, y: 45.0 });
        app.update(key(KeyCode::Char('f')));
        assert_eq!(app.view, View::Follow);
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action_for(ctrl_c, Overlay::None), Some(Action::Quit));
    }

    #[test]
    fn the_log_scrolls_and_stays_put_while_scrolled() {
        let mut app = App::new("m", "f", "astar");
        for i in 0..20 {
            app.update(UiEvent::Run(Update::Log(f64::from(i), format!("line {i}"))));
        }
        app.update(key(KeyCode::PageUp));
        assert_eq!(app.log_back, 5);
        app.update(UiEvent::Run(Update::Log(20.0, "new".into())));
        assert_eq!(app.log_back, 6);
        app.update(key(KeyCode::PageDown));
        app.update(key(KeyCode::PageDown));
        assert_eq!(app.log_back, 0);
    }
}
