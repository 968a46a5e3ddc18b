//! The current action panel: the phase the robot is in and its controller, its target, the
//! paper's action, and the next three phases.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};

use super::app::Snapshot;
use super::panel::panel;
use super::text::target_words;
use crate::program::text::{phase_brief, phase_now};

/// The current action panel's widget: the paper's action on its own line when `wide`.
pub(super) struct CurrentAction<'a> {
    snapshot: &'a Snapshot,
    wide: bool,
}

impl<'a> CurrentAction<'a> {
    pub(super) fn new(snapshot: &'a Snapshot, wide: bool) -> CurrentAction<'a> {
        CurrentAction { snapshot, wide }
    }

    /// The panel's lines at `width` columns.
    fn lines(&self, width: usize) -> Vec<Line<'static>> {
        let s = self.snapshot;
        let mut first = match &s.phase {
            Some(phase) => {
                let words = phase_now(phase, s.lane, s.facing_phase_end);
                format!("{words} [{}]", phase.controller())
            }
            None => "no phase running".to_string(),
        };
        let action = s.action.map(|[o, m]| format!("action [{o}, {m}]"));
        // Narrow, the paper's action shares the phase's line when it fits (the lines after
        // it matter more).
        let mut own_line = None;
        if let Some(action) = action {
            if self.wide {
                own_line = Some(action);
            } else if first.chars().count() + action.len() + 2 <= width {
                first = format!("{first}, {action}");
            }
        }
        let mut lines = vec![Line::raw(first)];
        if let Some(target) = &s.target {
            lines.push(Line::raw(format!("target {}", target_words(target))));
        }
        if let Some(action) = own_line {
            lines.push(Line::raw(action));
        }
        for next in s.next_phases.iter().take(3) {
            lines.push(Line::raw(format!("then {}", phase_brief(next))));
        }
        lines
    }
}

impl Widget for CurrentAction<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let width = usize::from(area.width.saturating_sub(2));
        Paragraph::new(self.lines(width)).block(panel("current action")).render(area, buf);
    }
}
