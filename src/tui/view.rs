//! Drawing: `impl Widget for &App`. Monochrome by design (bold and reverse only), so it reads
//! the same with NO_COLOR, on a monochrome terminal and in the sun; no mouse needed.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine, Points};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use super::app::{App, KEYS, Overlay};

/// The smallest terminal the UI draws in.
pub const MIN_SIZE: (u16, u16) = (60, 16);

fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    format!("{:02}:{:02}:{:02}", s / 3600, (s % 3600) / 60, s % 60)
}

fn panel(title: &str) -> Block<'_> {
    Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(format!(" {title} "), Style::default().add_modifier(Modifier::BOLD)))
}

impl App {
    fn header(&self) -> Line<'_> {
        let s = &self.snapshot;
        let eta = s.eta_s.map_or("-".to_string(), clock);
        Line::from(vec![
            Span::styled(" furrow ", Style::default().add_modifier(Modifier::REVERSED)),
            Span::raw(format!(
                " {}  field {}  planner {}  ",
                self.mission, self.field, self.planner
            )),
            Span::styled(
                format!("[{}]", self.state.name()),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw(format!("  {}  ETA {eta}  {}x  ? help", clock(s.time_s), self.speed)),
        ])
    }

    fn row_position(&self) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let Some(pose) = s.pose else { return vec![Line::raw("waiting for the robot's position")] };
        let heading = if s.heading_up { "up" } else { "down" };
        let arm_row = if s.heading_up { s.lane } else { s.lane + 1 };
        let to_end = if s.heading_up { s.row_length_m - pose.y_m } else { pose.y_m };
        vec![
            Line::raw(format!(
                "lane {} of {} (between rows {} and {})",
                s.lane,
                s.lanes,
                s.lane,
                s.lane + 1
            )),
            Line::raw(format!("y {:.1} of {:.0} m, heading {heading}", pose.y_m, s.row_length_m)),
            Line::raw(format!(
                "{:.1} m to the row end ahead; arm faces row {arm_row}",
                to_end.max(0.0)
            )),
        ]
    }

    fn current_action(&self) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let mut lines = vec![match (&s.phase, s.controller) {
            (Some(phase), Some(controller)) => Line::raw(format!("{phase} [{controller}]")),
            (Some(phase), None) => Line::raw(phase.clone()),
            _ => Line::raw("no phase running"),
        }];
        if let Some(target) = &s.target {
            lines.push(Line::raw(format!("target {target}")));
        }
        if let Some([o, m]) = s.action {
            lines.push(Line::raw(format!("action [{o}, {m}]")));
        }
        for next in s.next_phases.iter().take(3) {
            lines.push(Line::raw(format!("then {next}")));
        }
        lines
    }

    fn statistics(&self) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let rate = if s.plans == 0 { 0.0 } else { 100.0 * s.plans_ok as f64 / s.plans as f64 };
        let clearance = s.min_clearance_m.map_or("-".to_string(), |c| format!("{c:.2} m"));
        vec![
            Line::raw(format!(
                "plans {} ({rate:.0}% ok), time last {:.1} / mean {:.1} / max {:.1} us",
                s.plans, s.plan_us_last, s.plan_us_mean, s.plan_us_max
            )),
            Line::raw(format!("samples {} of {}", s.samples_done, s.samples_total)),
            Line::raw(format!(
                "planned {:.0} m, driven {:.0} m, remaining {:.0} m",
                s.planned_m, s.driven_m, s.remaining_m
            )),
            Line::raw(format!(
                "cross-track {:.3} m now, {:.3} m max; clearance min {clearance}",
                s.cross_track_m, s.cross_track_max_m
            )),
        ]
    }

    fn log_lines(&self, rows: usize) -> Vec<Line<'_>> {
        let start = self.log.len().saturating_sub(rows);
        self.log[start..]
            .iter()
            .map(|(t, text)| Line::raw(format!("{} {text}", clock(*t))))
            .collect()
    }

    fn map(&self, area: Rect, buf: &mut Buffer) {
        let s = &self.snapshot;
        // Across the rows the map counts lanes (lane j at x = j), along them metres.
        let width_m = f64::from(s.lanes) + 1.0;
        let length = s.row_length_m.max(1.0);
        let (cx, cy) = match (self.follow, s.pose) {
            (true, Some(p)) => (f64::from(s.lane), p.y_m),
            _ => (width_m / 2.0 + self.pan_m.0, length / 2.0 + self.pan_m.1),
        };
        let half_w = (width_m / 2.0 + 1.0) / self.zoom;
        let half_h = (length / 2.0 + 5.0) / self.zoom;
        let robot: Vec<(f64, f64)> = s.pose.iter().map(|p| (f64::from(s.lane), p.y_m)).collect();
        let lanes = s.lanes;
        let (x0, x1, y0, y1) = (cx - half_w, cx + half_w, cy - half_h, cy + half_h);
        Canvas::default()
            .block(panel("map"))
            .x_bounds([x0, x1])
            .y_bounds([y0, y1])
            .paint(move |ctx| {
                // Rows are drawn between the lanes, which sit at whole numbers here. The canvas
                // drops a line with an end outside its bounds, so each is clipped first.
                let (from, to) = (y0.max(0.0), y1.min(length));
                for k in 0..=lanes {
                    let x = f64::from(k) + 0.5;
                    if (x0..=x1).contains(&x) && from < to {
                        ctx.draw(&CanvasLine {
                            x1: x,
                            y1: from,
                            x2: x,
                            y2: to,
                            color: ratatui::style::Color::Gray,
                        });
                    }
                }
                ctx.draw(&Points { coords: &robot, color: ratatui::style::Color::Gray });
                for &(x, y) in &robot {
                    ctx.print(x, y, "R");
                }
            })
            .render(area, buf);
    }
}

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
            let text = format!(
                "terminal too small: furrow needs {}x{}, this one is {}x{}",
                MIN_SIZE.0, MIN_SIZE.1, area.width, area.height
            );
            Paragraph::new(text).wrap(Wrap { trim: true }).render(area, buf);
            return;
        }
        let [header, body, log] = Layout::default()
            .direction(Direction::Vertical)
            .constraints([
                Constraint::Length(1),
                Constraint::Min(8),
                Constraint::Length(if area.height >= 30 { 8 } else { 4 }),
            ])
            .areas(area);
        Paragraph::new(self.header()).render(header, buf);
        let wide = area.width >= 100;
        let [left, right] = Layout::default()
            .direction(Direction::Horizontal)
            .constraints(if wide {
                [Constraint::Percentage(45), Constraint::Percentage(55)]
            } else {
                [Constraint::Length(22), Constraint::Min(30)]
            })
            .areas(body);
        self.map(left, buf);
        let [position, action, stats] = Layout::default()
            .direction(Direction::Vertical)
            .constraints([
                Constraint::Length(5),
                Constraint::Length(if wide { 7 } else { 5 }),
                Constraint::Min(4),
            ])
            .areas(right);
        Paragraph::new(self.row_position()).block(panel("row position")).render(position, buf);
        Paragraph::new(self.current_action()).block(panel("current action")).render(action, buf);
        Paragraph::new(self.statistics())
            .block(panel("plan statistics"))
            .wrap(Wrap { trim: true })
            .render(stats, buf);
        let rows = usize::from(log.height.saturating_sub(2));
        Paragraph::new(self.log_lines(rows)).block(panel("events")).render(log, buf);
        match self.overlay {
            Overlay::None => {}
            Overlay::Help => {
                let lines: Vec<Line<'_>> =
                    KEYS.iter().map(|(k, what)| Line::raw(format!("{k:<14} {what}"))).collect();
                let box_area =
                    centered(area, 70.min(area.width), (KEYS.len() as u16 + 2).min(area.height));
                Clear.render(box_area, buf);
                Paragraph::new(lines).block(panel("keys (Esc closes)")).render(box_area, buf);
            }
            Overlay::ConfirmQuit => {
                let box_area = centered(area, 50.min(area.width), 5);
                Clear.render(box_area, buf);
                let text = vec![
                    Line::raw("The mission is running. Quit?"),
                    Line::raw("The robot stops first.   y: quit   n: go on"),
                ];
                Paragraph::new(text).block(panel("quit")).render(box_area, buf);
            }
        }
    }
}

fn centered(area: Rect, width: u16, height: u16) -> Rect {
    Rect {
        x: area.x + area.width.saturating_sub(width) / 2,
        y: area.y + area.height.saturating_sub(height) / 2,
        width,
        height,
    }
}
