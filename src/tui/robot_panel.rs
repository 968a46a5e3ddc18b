//! What the UI shows of a real robot: its link and localisation panel ([`RobotLink`]), and
//! the question asked before its first motion ([`DriveQuestion`]). The simulator has
//! neither.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::app::{App, Snapshot};
use super::panel::panel;

/// The robot link panel's widget: the link, the localisation, the fault the run is paused
/// for and what clears it, the GPS alignment, as many as fit its area.
pub(super) struct RobotLink<'a> {
    snapshot: &'a Snapshot,
}

impl<'a> RobotLink<'a> {
    pub(super) fn new(snapshot: &'a Snapshot) -> RobotLink<'a> {
        RobotLink { snapshot }
    }

    /// The rows all the panel's lines take at `width` columns (without its borders).
    pub(super) fn rows_wanted(&self, width: usize) -> usize {
        link_parts(self.snapshot).iter().map(|(_, line)| wrapped_rows(line, width)).sum()
    }

    /// The panel's title: the robot's name.
    fn title(&self) -> String {
        let link = self.snapshot.link.as_ref();
        link.map_or("robot link".to_string(), |l| format!("robot link: {}", l.robot))
    }
}

impl Widget for RobotLink<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let rows = usize::from(area.height.saturating_sub(2));
        let width = usize::from(area.width.saturating_sub(2));
        Paragraph::new(link_lines(self.snapshot, rows, width))
            .block(panel(&self.title()))
            .wrap(Wrap { trim: true })
            .render(area, buf);
    }
}

/// The question before a real robot's first motion: what it drives, where it must stand,
/// its link now, and the keys.
pub(super) struct DriveQuestion<'a> {
    app: &'a App,
}

impl<'a> DriveQuestion<'a> {
    pub(super) fn new(app: &'a App) -> DriveQuestion<'a> {
        DriveQuestion { app }
    }

    /// The rows the box wants: its lines and its borders.
    pub(super) fn rows(&self) -> u16 {
        self.lines().len() as u16 + 2
    }

    fn lines(&self) -> Vec<Line<'static>> {
        let app = self.app;
        let robot = app.real_robot.as_deref().unwrap_or("the robot");
        let bold = Style::default().add_modifier(Modifier::BOLD);
        let placement = if app.continuing {
            [
                "It continues the run from where it stands, with",
                "the field frame of the run's start.",
            ]
        } else {
            [
                "It must stand at the mission's start, facing straight",
                "along the lane: the field is taken from how it stands.",
            ]
        };
        vec![
            Line::styled(format!("REAL ROBOT: {robot}"), bold),
            Line::raw(format!("drives mission {} now.", app.mission)),
            Line::raw(placement[0]),
            Line::raw(placement[1]),
            Line::raw("Stand clear; keep the robot's e-stop at hand."),
            Line::raw(link_now(&app.snapshot)),
            Line::raw(""),
            Line::styled("g: start driving   q: quit, nothing moves", bold),
        ]
    }
}

impl Widget for DriveQuestion<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        Clear.render(area, buf);
        Paragraph::new(self.lines())
            .block(panel("drive the real robot?"))
            .wrap(Wrap { trim: false })
            .render(area, buf);
    }
}

/// The link panel's lines, each with its priority (lower: kept first), in the order shown:
/// the link, the localisation, the fault the run is paused for and what clears it, the GPS
/// alignment.
fn link_parts(s: &Snapshot) -> Vec<(u8, Line<'static>)> {
    let Some(link) = &s.link else {
        return vec![(0, Line::raw("waiting for the robot's link"))];
    };
    let latency = link.latency_ms.map_or("-".to_string(), |ms| format!("{ms:.1} ms"));
    let first = if link.connected {
        format!(
            "link up: {:.0} cmd/s, {latency} round trip, {} reconnects",
            link.command_rate_hz, link.reconnects
        )
    } else {
        format!("LINK DOWN: reconnecting ({} reconnects so far)", link.reconnects)
    };
    let age = link.estimate_age_s.map_or("none".to_string(), |a| format!("{a:.2} s old"));
    let sigma = link.sigma_m.map_or("-".to_string(), |m| format!("{:.1} cm", m * 100.0));
    let filter = if link.converged { "converged" } else { "NOT CONVERGED" };
    let bold = Style::default().add_modifier(Modifier::BOLD);
    let mut parts = vec![
        (0, Line::raw(first)),
        (2, Line::raw(format!("filter {filter}, sigma {sigma}, estimate {age}"))),
    ];
    if let Some(fault) = &s.fault {
        let clear = if fault.starts_with("geofence") || fault.starts_with("implausible") {
            "drive the robot back into its lane with the pendant, then space resumes"
        } else {
            "space resumes once it is cleared"
        };
        parts.push((1, Line::styled(format!("FAULT: {fault}"), bold)));
        parts.push((1, Line::styled(clear.to_string(), bold)));
    }
    if let Some(gps) = link.gps {
        // The turn is the correction of the placement's heading; the last fix's distance
        // from the alignment, how well GPS and filter agree.
        let last = gps.residual_m.map_or(String::new(), |m| format!(", {:.1} cm off", m * 100.0));
        let text = format!(
            "gps: {} fixes over {:.1} m, turned {:+.2} deg{last}",
            gps.fixes, gps.baseline_m, gps.turned_deg
        );
        parts.push((3, Line::raw(text)));
    }
    parts
}

/// The rows `line` takes, word-wrapped at `width` columns (as the panel's paragraph wraps).
fn wrapped_rows(line: &Line<'_>, width: usize) -> usize {
    let width = width.max(1);
    let text: String = line.spans.iter().map(|span| span.content.as_ref()).collect();
    let mut rows = 1;
    let mut used = 0;
    for word in text.split_whitespace() {
        let n = word.chars().count();
        let need = if used == 0 { n } else { used + 1 + n };
        if need <= width {
            used = need;
        } else if n > width {
            // A word longer than the width is cut across rows.
            rows += usize::from(used > 0) + (n - 1) / width;
            used = (n - 1) % width + 1;
        } else {
            rows += 1;
            used = n;
        }
    }
    rows
}

/// The link panel's lines that fit `rows` rows of `width` columns: when not all fit, the GPS
/// and the localisation give way first; the fault and what clears it are kept whole.
fn link_lines(s: &Snapshot, rows: usize, width: usize) -> Vec<Line<'static>> {
    let mut parts = link_parts(s);
    for priority in [3, 2] {
        let used: usize = parts.iter().map(|(_, line)| wrapped_rows(line, width)).sum();
        if used <= rows {
            break;
        }
        parts.retain(|(p, _)| *p != priority);
    }
    parts.into_iter().map(|(_, line)| line).collect()
}

/// The robot's link and localisation in one line, for the question before the first motion.
fn link_now(s: &Snapshot) -> String {
    match &s.link {
        None => "connecting...".to_string(),
        Some(l) => {
            let sigma = l.sigma_m.map_or("-".to_string(), |m| format!("{:.1} cm", m * 100.0));
            let link = if l.connected { "link up" } else { "LINK DOWN" };
            let filter = if l.converged { "converged" } else { "NOT CONVERGED" };
            format!("{link}; filter {filter}, sigma {sigma}")
        }
    }
}
