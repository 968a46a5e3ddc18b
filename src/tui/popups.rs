//! The boxes drawn over the panels while they are open: the help (the keys and the map's
//! symbols), the quit question and the run's recap. Each clears its own area first; where
//! the area is, the layout (`view.rs`) decides. A real robot's question before its first
//! motion is in `robot_panel.rs`.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::keys::KEYS;
use super::map::LEGEND;
use super::panel::panel;
use super::text::wrap;

/// The help box: every key and what it does, then the map's symbols.
pub(super) struct Help;

impl Help {
    /// The help's lines at `width` columns inside the box, long ones wrapped under their
    /// text.
    pub(super) fn lines(width: usize) -> Vec<Line<'static>> {
        let legend = ("map", LEGEND.trim());
        KEYS.iter()
            .chain(std::iter::once(&legend))
            .flat_map(|(k, what)| wrap(&format!("{k:<14} {what}"), width, 15))
            .map(Line::raw)
            .collect()
    }
}

impl Widget for Help {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let lines = Help::lines(usize::from(area.width.saturating_sub(2)));
        Clear.render(area, buf);
        Paragraph::new(lines).block(panel("keys (Esc closes)")).render(area, buf);
    }
}

/// The question before quitting a running mission.
pub(super) struct QuitQuestion;

impl Widget for QuitQuestion {
    fn render(self, area: Rect, buf: &mut Buffer) {
        Clear.render(area, buf);
        let text = vec![
            Line::raw("The mission is running. Quit?"),
            Line::raw("The robot stops; --resume goes on."),
            Line::raw("y: quit   n: go on"),
        ];
        Paragraph::new(text).block(panel("quit")).render(area, buf);
    }
}

/// The run's recap, once it has ended.
pub(super) struct Recap<'a> {
    text: &'a str,
}

impl<'a> Recap<'a> {
    pub(super) fn new(text: &'a str) -> Recap<'a> {
        Recap { text }
    }

    /// The rows the box wants: the recap's lines and the box's borders.
    pub(super) fn rows(&self) -> u16 {
        self.text.lines().count() as u16 + 2
    }
}

impl Widget for Recap<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let lines: Vec<Line<'_>> = self.text.lines().map(Line::raw).collect();
        Clear.render(area, buf);
        Paragraph::new(lines)
            .block(panel("recap (q quits, Esc closes)"))
            .wrap(Wrap { trim: false })
            .render(area, buf);
    }
}
