//! The events panel: the run's log (plans, phases, samples, warnings, the operator's keys),
//! its last lines with long entries wrapped, scrolled back on PgUp; in its panel or over
//! the whole screen (`e`).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};

use super::app::App;
use super::panel::panel;
use super::text::{clock, wrap};

/// The events panel's widget.
pub(super) struct Events<'a> {
    /// Timestamped lines, oldest first.
    log: &'a [(f64, String)],
    /// How many entries the log is scrolled back from its end.
    back: usize,
    /// Shown over the whole screen.
    full: bool,
}

impl<'a> Events<'a> {
    pub(super) fn new(app: &'a App) -> Events<'a> {
        Events { log: &app.log, back: app.log_back, full: app.log_full }
    }

    /// The log's last `rows` screen lines at `width`, long entries wrapped (scrolled back by
    /// `back` entries).
    fn lines(&self, rows: usize, width: usize) -> Vec<Line<'static>> {
        let end = self.log.len().saturating_sub(self.back);
        let mut lines: Vec<String> = Vec::new();
        for (t, text) in self.log[..end].iter().rev() {
            if lines.len() >= rows {
                break;
            }
            let wrapped = wrap(&format!("{} {text}", clock(*t)), width, 9);
            lines.splice(0..0, wrapped);
        }
        let skip = lines.len().saturating_sub(rows);
        lines.into_iter().skip(skip).map(Line::raw).collect()
    }
}

impl Widget for Events<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let rows = usize::from(area.height.saturating_sub(2));
        let width = usize::from(area.width.saturating_sub(2));
        let toggle = if self.full { "e: back" } else { "e: full height" };
        let title = if self.back > 0 {
            format!("events ({} back, PgDn; {toggle})", self.back)
        } else {
            format!("events ({toggle})")
        };
        Paragraph::new(self.lines(rows, width)).block(panel(&title)).render(area, buf);
    }
}
