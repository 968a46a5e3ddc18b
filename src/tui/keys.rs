//! The key map: the operator's named [`Action`]s, the keys that ask for them (in each
//! overlay), the keys the help lists, and a key's name for the log.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::overlay::Overlay;

/// Every thing an operator can ask for; keys map to these.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    TogglePause,
    Faster,
    Slower,
    SkipSample,
    ReplanNextPlanner,
    /// Leave out the samples the budget cannot hold, as the replan box shows.
    FitBudget,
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
    /// The event log over the whole screen, or back to its panel.
    ToggleLog,
    Help,
    Quit,
    Confirm,
    Cancel,
    /// Start a real robot (its first motion).
    Go,
}

/// The key map: every key the help overlay lists.
pub fn action_for(key: KeyEvent, overlay: Overlay) -> Option<Action> {
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(Action::Quit);
    }
    if overlay == Overlay::ConfirmDrive {
        return match key.code {
            KeyCode::Char('g') => Some(Action::Go),
            KeyCode::Char('q') | KeyCode::Esc => Some(Action::Quit),
            KeyCode::Char('?') => Some(Action::Help),
            _ => None,
        };
    }
    if overlay == Overlay::ConfirmQuit {
        return match key.code {
            KeyCode::Char('y') | KeyCode::Enter => Some(Action::Confirm),
            KeyCode::Char('n') | KeyCode::Esc | KeyCode::Char('q') => Some(Action::Cancel),
            _ => None,
        };
    }
    // The replan question leaves the run going: its own keys, then every other one.
    if overlay == Overlay::Replan {
        match key.code {
            KeyCode::Char('p') | KeyCode::Enter => return Some(Action::ReplanNextPlanner),
            KeyCode::Char('y') => return Some(Action::Confirm),
            KeyCode::Char('b') => return Some(Action::FitBudget),
            KeyCode::Char('n') | KeyCode::Esc => return Some(Action::Cancel),
            _ => {}
        }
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
        KeyCode::Char('e') => Action::ToggleLog,
        KeyCode::Char('?') => Action::Help,
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Esc => Action::Cancel,
        _ => return None,
    })
}

/// The keys, for the help overlay.
pub const KEYS: &[(&str, &str)] = &[
    ("g", "a real robot: start it (asked once, before its first motion)"),
    ("space", "pause / resume (the robot stops safely first)"),
    ("+ / -", "simulation speed up / down (a real robot runs in real time)"),
    ("n", "skip the current sample"),
    ("p", "replan with the next planner: shows it; p or Enter applies it"),
    ("y", "apply a shown replan that is much longer"),
    ("b", "keep the budget (in the replan box): leave samples out"),
    ("f", "follow the robot / show the whole field"),
    ("arrows, hjkl", "pan the map"),
    ("z / Z", "zoom in / out"),
    ("e", "the event log full height / back"),
    ("PgUp / PgDn", "scroll the event log"),
    ("?", "this help"),
    ("q, Ctrl-C", "quit (asks while a mission runs)"),
    ("Esc", "close this overlay; with a replan shown (or n), keep the plan in use"),
];

/// A key as the log names it.
pub fn key_name(key: KeyEvent) -> String {
    let name = match key.code {
        KeyCode::Char(' ') => "space".to_string(),
        KeyCode::Char(c) => c.to_string(),
        KeyCode::Left => "Left".into(),
        KeyCode::Right => "Right".into(),
        KeyCode::Up => "Up".into(),
        KeyCode::Down => "Down".into(),
        KeyCode::PageUp => "PgUp".into(),
        KeyCode::PageDown => "PgDn".into(),
        KeyCode::Enter => "Enter".into(),
        KeyCode::Esc => "Esc".into(),
        KeyCode::F(n) => format!("F{n}"),
        other => format!("{other:?}"),
    };
    if key.modifiers.contains(KeyModifiers::CONTROL) { format!("Ctrl-{name}") } else { name }
}

impl Action {
    /// The key the help lists first for this action (for log lines of actions not from a
    /// key press).
    pub(super) fn key(self) -> &'static str {
        match self {
            Action::Go => "g",
            Action::TogglePause => "space",
            Action::Faster => "+",
            Action::Slower => "-",
            Action::SkipSample => "n",
            Action::ReplanNextPlanner => "p",
            Action::FitBudget => "b",
            Action::ToggleFollow => "f",
            Action::Pan { .. } => "arrow",
            Action::ZoomIn => "z",
            Action::ZoomOut => "Z",
            Action::ScrollLog { back: true } => "PgUp",
            Action::ScrollLog { back: false } => "PgDn",
            Action::ToggleLog => "e",
            Action::Help => "?",
            Action::Quit => "q",
            Action::Confirm => "y",
            Action::Cancel => "Esc",
        }
    }
}
