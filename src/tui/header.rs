//! The header line: the run's marking (REAL ROBOT on a real one), the mission, field and
//! planner, the run's state, its clock, ETA (against a time budget) and speed, and the help
//! hint.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::app::{App, RunState};
use super::text::clock;
use crate::mission::Budget;

/// The header line's widget, one row.
pub(super) struct Header<'a> {
    app: &'a App,
}

impl<'a> Header<'a> {
    pub(super) fn new(app: &'a App) -> Header<'a> {
        Header { app }
    }

    /// The header, fitted to `width`: the parts least needed go first (the field, the
    /// program's name, then the mission's name is shortened), and the speed and the help
    /// hint always stay.
    fn line(&self, width: u16) -> Line<'static> {
        let app = self.app;
        let s = &app.snapshot;
        let eta = s.eta_s.map_or("-".to_string(), clock);
        let speed = if app.speed > 0.0 { format!("{}x", app.speed) } else { "max".into() };
        let state = match (&s.fault, app.state) {
            (Some(_), RunState::Paused) => "[FAULT]".to_string(),
            _ => format!("[{}]", app.state.name()),
        };
        // A time budget: the ETA against it, `OVER` once the ETA passes it.
        let budget = match &s.budget {
            Some(b) if matches!(b.budget, Budget::DurationS(_)) && s.eta_s.is_some() => {
                let word = if b.over() { "OVER" } else { "of" };
                format!(" {word} {}", clock(b.limit()))
            }
            _ => String::new(),
        };
        let (eta, help) = (format!(" {} ETA {eta}", clock(s.time_s)), format!(" {speed}  ? help"));
        let tail = format!("{eta}{budget}{help}");
        let width = usize::from(width);
        // A real robot's marking is never left out, whatever the width.
        let real = app.real_robot.is_some();
        let marking = if real { " REAL ROBOT " } else { " furrow " };
        let fixed = |brand: bool, names: &str| {
            (if brand || real { marking.len() } else { 0 })
                + names.chars().count()
                + state.len()
                + tail.len()
        };
        let full = format!(" {} | {} | {} ", app.mission, app.field, s.planner);
        let no_field = format!(" {} | {} ", app.mission, s.planner);
        let (brand, names) = if fixed(true, &full) <= width {
            (true, full)
        } else if fixed(true, &no_field) <= width {
            (true, no_field)
        } else if fixed(false, &no_field) <= width {
            (false, no_field)
        } else {
            // The mission's name, shortened to what is left (or left out).
            let planner = format!(" {} ", s.planner);
            let room = width.saturating_sub(fixed(false, &planner) + 3);
            let name: String = app.mission.chars().take(room.saturating_sub(1)).collect();
            if room >= 4 {
                (false, format!(" {name}~ |{planner}"))
            } else if fixed(false, &planner) <= width {
                (false, planner)
            } else {
                (false, " ".to_string())
            }
        };
        let mut spans = Vec::new();
        if real {
            let style = Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD);
            spans.push(Span::styled(marking, style));
        } else if brand {
            spans.push(Span::styled(marking, Style::default().add_modifier(Modifier::REVERSED)));
        }
        spans.push(Span::raw(names));
        spans.push(Span::styled(state, Style::default().add_modifier(Modifier::BOLD)));
        spans.push(Span::raw(eta));
        if s.budget.as_ref().is_some_and(|b| b.over()) {
            let loud = Style::default().add_modifier(Modifier::BOLD | Modifier::REVERSED);
            spans.push(Span::styled(budget, loud));
        } else {
            spans.push(Span::raw(budget));
        }
        spans.push(Span::raw(help));
        Line::from(spans)
    }
}

impl Widget for Header<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        Paragraph::new(self.line(area.width)).render(area, buf);
    }
}
