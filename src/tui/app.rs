//! The UI's state, its one closed event type, and the key map.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use crate::control::Pose2;

/// What the run reports to the UI, as often as the UI redraws.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    pub time_s: f64,
    pub eta_s: Option<f64>,
    pub pose: Option<Pose2>,
    /// The lane the robot is in, and the field's lane count.
    pub lane: u32,
    pub lanes: u32,
    pub row_length_m: f64,
    pub heading_up: bool,
    /// The phase being executed: kind, controller, target, paper action.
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
    Pan { dx: i8, dy: i8 },
    ZoomIn,
    ZoomOut,
    Help,
    Quit,
    Confirm,
    Cancel,
}

/// What the UI asks of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunCommand {
    Pause,
    Resume,
    SetSpeed(f64),
    SkipSample,
    ReplanNextPlanner,
    Stop,
}

/// The one event type that drives the UI loop.
#[derive(Debug, Clone, PartialEq)]
pub enum UiEvent {
    Key(KeyEvent),
    Tick,
    Update(Box<Snapshot>),
    Finished(RunState),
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
    ("?", "this help"),
    ("q, Ctrl-C", "quit (asks while a mission runs)"),
    ("Esc", "close this overlay"),
];

/// The UI's whole state.
#[derive(Debug, Clone, PartialEq)]
pub struct App {
    pub mission: String,
    pub field: String,
    pub planner: String,
    pub state: RunState,
    pub overlay: Overlay,
    pub snapshot: Snapshot,
    pub speed: f64,
    pub follow: bool,
    pub zoom: f64,
    pub pan_m: (f64, f64),
    /// Timestamped lines: plans, phases, samples, warnings, operator commands.
    pub log: Vec<(f64, String)>,
    pub quit: bool,
}

impl App {
    pub fn new(mission: &str, field: &str, planner: &str) -> App {
        App {
            mission: mission.to_string(),
            field: field.to_string(),
            planner: planner.to_string(),
            state: RunState::Running,
            overlay: Overlay::None,
            snapshot: Snapshot::default(),
            speed: 1.0,
            follow: true,
            zoom: 1.0,
            pan_m: (0.0, 0.0),
            log: Vec::new(),
            quit: false,
        }
    }

    fn note(&mut self, text: String) {
        self.log.push((self.snapshot.time_s, text));
    }

    fn running(&self) -> bool {
        matches!(self.state, RunState::Running | RunState::Paused)
    }

    /// Applies one event; returns what to ask of the run.
    pub fn update(&mut self, event: UiEvent) -> Vec<RunCommand> {
        match event {
            UiEvent::Tick => Vec::new(),
            UiEvent::Update(snapshot) => {
                self.snapshot = *snapshot;
                Vec::new()
            }
            UiEvent::Finished(state) => {
                self.state = state;
                self.note(format!("mission {}", state.name().to_lowercase()));
                Vec::new()
            }
            UiEvent::Key(key) => match action_for(key, self.overlay) {
                Some(action) => self.act(action),
                None => Vec::new(),
            },
        }
    }

    /// Carries out an operator's action; every one is logged.
    pub fn act(&mut self, action: Action) -> Vec<RunCommand> {
        let mut commands = Vec::new();
        match action {
            Action::TogglePause if self.running() => {
                let (state, command, word) = match self.state {
                    RunState::Paused => (RunState::Running, RunCommand::Resume, "resumed"),
                    _ => (RunState::Paused, RunCommand::Pause, "paused"),
                };
                self.state = state;
                commands.push(command);
                self.note(format!("operator {word}"));
            }
            Action::Faster | Action::Slower => {
                let factor = if action == Action::Faster { 2.0 } else { 0.5 };
                self.speed = (self.speed * factor).clamp(0.25, 1024.0);
                commands.push(RunCommand::SetSpeed(self.speed));
                self.note(format!("operator set speed {}x", self.speed));
            }
            Action::SkipSample if self.running() => {
                commands.push(RunCommand::SkipSample);
                self.note("operator skipped the current sample".into());
            }
            Action::ReplanNextPlanner if self.running() => {
                commands.push(RunCommand::ReplanNextPlanner);
                self.note("operator asked to replan with the next planner".into());
            }
            Action::ToggleFollow => self.follow = !self.follow,
            Action::Pan { dx, dy } => {
                self.follow = false;
                let step = 5.0 / self.zoom;
                self.pan_m =
                    (self.pan_m.0 + f64::from(dx) * step, self.pan_m.1 + f64::from(dy) * step);
            }
            Action::ZoomIn => self.zoom = (self.zoom * 2.0).min(64.0),
            Action::ZoomOut => self.zoom = (self.zoom / 2.0).max(0.125),
            Action::Help => self.overlay = Overlay::Help,
            Action::Quit if self.running() => self.overlay = Overlay::ConfirmQuit,
            Action::Quit | Action::Confirm => {
                if self.running() {
                    commands.push(RunCommand::Stop);
                    self.note("operator quit".into());
                }
                self.quit = true;
            }
            Action::Cancel => self.overlay = Overlay::None,
            Action::TogglePause | Action::SkipSample | Action::ReplanNextPlanner => {}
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

    #[test]
    fn pause_resume_and_quit_with_confirmation() {
        let mut app = App::new("m", "f", "astar");
        assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Pause]);
        assert_eq!(app.state, RunState::Paused);
        assert_eq!(app.update(key(KeyCode::Char(' '))), vec![RunCommand::Resume]);
        assert!(app.update(key(KeyCode::Char('q'))).is_empty());
        assert_eq!(app.overlay, Overlay::ConfirmQuit);
        assert!(!app.quit);
        app.update(key(KeyCode::Esc));
        assert_eq!(app.overlay, Overlay::None);
        app.update(key(KeyCode::Char('q')));
        assert_eq!(app.update(key(KeyCode::Char('y'))), vec![RunCommand::Stop]);
        assert!(app.quit);
        assert_eq!(app.log.len(), 3, "pause, resume and quit are logged: {:?}", app.log);
    }

    #[test]
    fn a_finished_mission_quits_at_once_and_ignores_run_commands() {
        let mut app = App::new("m", "f", "astar");
        app.update(UiEvent::Finished(RunState::Done));
        assert!(app.update(key(KeyCode::Char(' '))).is_empty());
        assert!(app.update(key(KeyCode::Char('n'))).is_empty());
        app.update(key(KeyCode::Char('q')));
        assert!(app.quit);
    }

    #[test]
    fn speed_zoom_and_pan() {
        let mut app = App::new("m", "f", "astar");
        assert_eq!(app.update(key(KeyCode::Char('+'))), vec![RunCommand::SetSpeed(2.0)]);
        assert_eq!(app.update(key(KeyCode::Char('-'))), vec![RunCommand::SetSpeed(1.0)]);
        app.update(key(KeyCode::Char('z')));
        assert_eq!(app.zoom, 2.0);
        app.update(key(KeyCode::Left));
        assert!(!app.follow);
        assert_eq!(app.pan_m, (-2.5, 0.0));
        app.update(key(KeyCode::Char('f')));
        assert!(app.follow);
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action_for(ctrl_c, Overlay::None), Some(Action::Quit));
    }
}
