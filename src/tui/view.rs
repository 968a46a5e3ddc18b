//! Drawing: `impl Widget for &App`. Monochrome by design (bold and reverse only), so it reads
//! the same with NO_COLOR, on a monochrome terminal and in the sun; no mouse needed.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use ratatui::style::Color;

use super::app::{App, KEYS, Mark, Overlay, View};

/// The map's symbols (also in the help overlay).
pub const LEGEND: &str = " ^v robot <> arm o to do @ next * done x skipped ! failed ";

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
        let speed = if self.speed > 0.0 { format!("{}x", self.speed) } else { "max".into() };
        Line::from(vec![
            Span::styled(" furrow ", Style::default().add_modifier(Modifier::REVERSED)),
            Span::raw(format!(" {} | {} | {} ", self.mission, self.field, self.snapshot.planner)),
            Span::styled(
                format!("[{}]", self.state.name()),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw(format!(" {} ETA {eta} {speed}  ? help", clock(s.time_s))),
        ])
    }

    fn row_position(&self) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let Some(pose) = s.pose else { return vec![Line::raw("waiting for the robot's position")] };
        let heading = if s.heading_up { "up" } else { "down" };
        let arm_row = if s.heading_up { s.lane } else { s.lane + 1 };
        let to_end = if s.heading_up { s.row_length_m - pose.y_m } else { pose.y_m };
        let rows = self.map.rows;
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
        vec![
            Line::raw(format!("lane {} of {} ({between})", s.lane, s.lanes)),
            Line::raw(format!("y {:.1} of {:.0} m, heading {heading}", pose.y_m, s.row_length_m)),
            Line::raw(format!("{:.1} m to the row end ahead; {arm}", to_end.max(0.0))),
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
            Line::raw(format!("{}: {} plans, {rate:.0}% ok", s.planner, s.plans)),
            Line::raw(format!(
                "plan time {:.1} last, {:.1} mean, {:.1} max us",
                s.plan_us_last, s.plan_us_mean, s.plan_us_max
            )),
            Line::raw(format!("samples {} of {} done", s.samples_done, s.samples_total)),
            Line::raw(format!(
                "planned {:.0} m, driven {:.0} m, {:.0} m to go",
                s.planned_m, s.driven_m, s.remaining_m
            )),
            Line::raw(format!(
                "cross-track {:.3} m now, {:.3} m max",
                s.cross_track_m, s.cross_track_max_m
            )),
            Line::raw(format!("crop clearance {clearance} min")),
        ]
    }

    fn log_lines(&self, rows: usize) -> Vec<Line<'_>> {
        let end = self.log.len().saturating_sub(self.log_back);
        let start = end.saturating_sub(rows);
        self.log[start..end]
            .iter()
            .map(|(t, text)| Line::raw(format!("{} {text}", clock(*t))))
            .collect()
    }

    /// The map's bounds: (x0, x1, y0, y1) in lane units and metres.
    fn map_bounds(&self) -> (f64, f64, f64, f64) {
        let m = &self.map;
        let width = f64::from(m.rows) + 1.0;
        let height = m.row_length_m + 2.0 * m.headland_m;
        let zoom = if self.view == View::Whole { 1.0 } else { self.zoom };
        let (cx, cy) = self.centre();
        let (hw, hh) = (width / 2.0 / zoom, height / 2.0 / zoom);
        (cx - hw, cx + hw, cy - hh, cy + hh)
    }

    fn map(&self, area: Rect, buf: &mut Buffer) {
        let s = &self.snapshot;
        let m = &self.map;
        let (x0, x1, y0, y1) = self.map_bounds();
        let view = match self.view {
            View::Follow => format!("follow {}x", self.zoom),
            View::Whole => "whole field".to_string(),
            View::Free { .. } => format!("panned {}x", self.zoom),
        };
        let mut block = panel("map").title(Line::raw(format!(" {view} ")).right_aligned());
        if usize::from(area.width) >= LEGEND.len() + 2 {
            block = block.title_bottom(Line::raw(LEGEND));
        }
        let marks = &s.marks;
        Canvas::default()
            .block(block)
            .x_bounds([x0, x1])
            .y_bounds([y0, y1])
            .paint(move |ctx| {
                let mut line = |(ax, ay): (f64, f64), (bx, by): (f64, f64)| {
                    if let Some(((ax, ay), (bx, by))) = clip((ax, ay), (bx, by), (x0, x1, y0, y1)) {
                        ctx.draw(&CanvasLine {
                            x1: ax,
                            y1: ay,
                            x2: bx,
                            y2: by,
                            color: Color::Reset,
                        });
                    }
                };
                // Rows, broken at the alleys.
                let mut cuts = vec![0.0];
                for &(y, w) in &m.alleys {
                    cuts.push(y - w / 2.0);
                    cuts.push(y + w / 2.0);
                }
                cuts.push(m.row_length_m);
                for row in 1..=m.rows {
                    let x = f64::from(row) - 0.5;
                    if x < x0 || x > x1 {
                        continue;
                    }
                    for pair in cuts.chunks(2) {
                        line((x, pair[0]), (x, pair[1]));
                    }
                }
                // The field's edge beyond the headlands.
                let (left, right) = (-0.5, f64::from(m.rows) + 0.5);
                for y in [-m.headland_m, m.row_length_m + m.headland_m] {
                    line((left, y), (right, y));
                }
                // Headland obstacles, outlined (the ring closes on itself).
                for outline in &m.obstacles {
                    for pair in outline.windows(2) {
                        line(pair[0], pair[1]);
                    }
                }
                // The planned path ahead.
                for pair in s.path.windows(2) {
                    line(pair[0], pair[1]);
                }
                ctx.layer();
                let inside = |x: f64, y: f64| x >= x0 && x <= x1 && y >= y0 && y <= y1;
                for &(lane, from, to) in &m.blocks {
                    let (x, y) = (f64::from(lane), (from + to) / 2.0);
                    if inside(x, y) {
                        ctx.print(x, y, "#");
                    }
                }
                for (i, &(row, y)) in m.samples.iter().enumerate() {
                    let x = f64::from(row) - 0.5;
                    let symbol = match marks.get(i).copied().unwrap_or_default() {
                        Mark::Pending => "o",
                        Mark::Current => "@",
                        Mark::Done => "*",
                        Mark::Skipped => "x",
                        Mark::Failed => "!",
                    };
                    if inside(x, y) {
                        ctx.print(x, y, symbol);
                    }
                }
                if let Some(pose) = s.pose {
                    let x = f64::from(s.lane);
                    // The arm is on the robot's left: towards row `lane` facing up.
                    let (robot, arm, arm_x) =
                        if s.heading_up { ("^", "<", x - 0.5) } else { ("v", ">", x + 0.5) };
                    if inside(arm_x, pose.y_m) {
                        ctx.print(arm_x, pose.y_m, arm);
                    }
                    if inside(x, pose.y_m) {
                        ctx.print(x, pose.y_m, robot);
                    }
                }
            })
            .render(area, buf);
    }
}

/// The part of the segment a-b inside `(x0, x1, y0, y1)` (Liang-Barsky): the canvas drops
/// a line with an end outside its bounds rather than clipping it.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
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
        let title = if self.log_back > 0 {
            format!("events ({} back, PgDn)", self.log_back)
        } else {
            "events".to_string()
        };
        Paragraph::new(self.log_lines(rows)).block(panel(&title)).render(log, buf);
        match self.overlay {
            Overlay::None => {}
            Overlay::Help => {
                let mut lines: Vec<Line<'_>> =
                    KEYS.iter().map(|(k, what)| Line::raw(format!("{k:<14} {what}"))).collect();
                lines.push(Line::raw(format!("{:<14}{LEGEND}", "map")));
                let height = (lines.len() as u16 + 2).min(area.height);
                let box_area = centered(area, 76.min(area.width), height);
                Clear.render(box_area, buf);
                Paragraph::new(lines).block(panel("keys (Esc closes)")).render(box_area, buf);
            }
            Overlay::Recap => {
                let recap = self.recap.as_deref().unwrap_or_default();
                let lines: Vec<Line<'_>> = recap.lines().map(Line::raw).collect();
                let height = (lines.len() as u16 + 2).min(area.height);
                let box_area = centered(area, area.width.saturating_sub(4).min(100), height);
                Clear.render(box_area, buf);
                Paragraph::new(lines)
                    .block(panel("recap (q quits, Esc closes)"))
                    .wrap(Wrap { trim: false })
                    .render(box_area, buf);
            }
            Overlay::ConfirmQuit => {
                let box_area = centered(area, 50.min(area.width), 6);
                Clear.render(box_area, buf);
                let text = vec![
                    Line::raw("The mission is running. Quit?"),
                    Line::raw("The robot stops; --resume goes on."),
                    Line::raw("y: quit   n: go on"),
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
