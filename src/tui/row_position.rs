//! The row position panel: the robot's lane and the rows either side, how far along the
//! row it is, its heading, the row end ahead and the row its arm faces.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget};

use super::app::Snapshot;
use super::panel::panel;

/// The row position panel's widget: three lines when `wide`, else two.
pub(super) struct RowPosition<'a> {
    snapshot: &'a Snapshot,
    /// The field's rows.
    rows: u32,
    wide: bool,
}

impl<'a> RowPosition<'a> {
    pub(super) fn new(snapshot: &'a Snapshot, rows: u32, wide: bool) -> RowPosition<'a> {
        RowPosition { snapshot, rows, wide }
    }

    /// The panel's lines at `width` columns.
    fn lines(&self, width: usize) -> Vec<Line<'static>> {
        let s = self.snapshot;
        let Some(mut pose) = s.pose else {
            return vec![Line::raw("waiting for the robot's position")];
        };
        // A robot a few millimetres beyond the bottom row end is at it, not at -0.0 m.
        if pose.y_m.abs() < 0.05 {
            pose.y_m = 0.0;
        }
        let heading = if s.heading_up { "up" } else { "down" };
        let arm_row = if s.heading_up { s.lane } else { s.lane + 1 };
        let to_end_m = if s.heading_up { s.row_length_m - pose.y_m } else { pose.y_m };
        let rows = self.rows;
        let between = match s.lane {
            0 => "left of row 1".to_string(),
            lane if lane >= rows && rows > 0 => format!("right of row {rows}"),
            lane => format!("between rows {lane} and {}", lane + 1),
        };
        let arm = if (1..=rows).contains(&arm_row) || rows == 0 {
            format!("arm faces row {arm_row}")
        } else {
            "arm faces no row".to_string()
        };
        let lane = format!("lane {} of {} ({between})", s.lane, s.lanes);
        if self.wide {
            return vec![
                Line::raw(lane),
                Line::raw(format!(
                    "y {:.1} of {:.0} m, heading {heading}",
                    pose.y_m, s.row_length_m
                )),
                Line::raw(format!("{:.1} m to the row end ahead; {arm}", to_end_m.max(0.0))),
            ];
        }
        let first = format!("{lane}, heading {heading}");
        let second = format!(
            "y {:.1} of {:.0} m, row end in {:.1} m, {arm}",
            pose.y_m,
            s.row_length_m,
            to_end_m.max(0.0)
        );
        if first.chars().count().max(second.chars().count()) <= width {
            vec![Line::raw(first), Line::raw(second)]
        } else {
            // The smallest terminals: what the map does not show.
            vec![
                Line::raw(format!("lane {} of {}, heading {heading}", s.lane, s.lanes)),
                Line::raw(format!("y {:.1} of {:.0} m, {arm}", pose.y_m, s.row_length_m)),
            ]
        }
    }
}

impl Widget for RowPosition<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let width = usize::from(area.width.saturating_sub(2));
        Paragraph::new(self.lines(width)).block(panel("row position")).render(area, buf);
    }
}
