//! Drawing: `impl Widget for &App`. Monochrome by design (bold and reverse only, and map
//! symbols that differ in shape), so it reads the same with NO_COLOR, on a monochrome
//! terminal and in the sun; no mouse needed. The map panel is `map.rs`.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::app::{
    App, Candidate, KEYS, Overlay, REPLAN_LONGER_LIMIT, ReplanStep, RunState, clock, signed_change,
};
use super::panel::{centered, panel};
use super::text::{target_words, wrap};
use crate::program::text::{phase_brief, phase_now};
use crate::units::metres;

pub use super::map::LEGEND;

/// The smallest terminal the UI draws in.
pub const MIN_SIZE: (u16, u16) = (60, 16);

/// Planning times in microseconds, or in milliseconds once they are large.
fn plan_times(t: &super::app::PlanTally) -> String {
    if t.max_us >= 10_000.0 {
        let ms = |us: f64| us / 1000.0;
        format!(
            "plan time {:.1} last, {:.1} mean, {:.1} max ms",
            ms(t.last_us),
            ms(t.mean_us),
            ms(t.max_us)
        )
    } else {
        format!("plan time {:.1} last, {:.1} mean, {:.1} max us", t.last_us, t.mean_us, t.max_us)
    }
}

impl App {
    /// The header, fitted to `width`: the parts least needed go first (the field, the
    /// program's name, then the mission's name is shortened), and the speed and the help
    /// hint always stay.
    fn header(&self, width: u16) -> Line<'_> {
        let s = &self.snapshot;
        let eta = s.eta_s.map_or("-".to_string(), clock);
        let speed = if self.speed > 0.0 { format!("{}x", self.speed) } else { "max".into() };
        let state = match (&s.fault, self.state) {
            (Some(_), RunState::Paused) => "[FAULT]".to_string(),
            _ => format!("[{}]", self.state.name()),
        };
        let tail = format!(" {} ETA {eta} {speed}  ? help", clock(s.time_s));
        let width = usize::from(width);
        // A real robot's marking is never left out, whatever the width.
        let real = self.real_robot.is_some();
        let marking = if real { " REAL ROBOT " } else { " furrow " };
        let fixed = |brand: bool, names: &str| {
            (if brand || real { marking.len() } else { 0 })
                + names.chars().count()
                + state.len()
                + tail.len()
        };
        let full = format!(" {} | {} | {} ", self.mission, self.field, s.planner);
        let no_field = format!(" {} | {} ", self.mission, s.planner);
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
            let name: String = self.mission.chars().take(room.saturating_sub(1)).collect();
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
        spans.push(Span::raw(tail));
        Line::from(spans)
    }

    fn row_position(&self, width: usize, wide: bool) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let Some(mut pose) = s.pose else {
            return vec![Line::raw("waiting for the robot's position")];
        };
        // A robot a few millimetres beyond the bottom row end is at it, not at -0.0 m.
        if pose.y_m.abs() < 0.05 {
            pose.y_m = 0.0;
        }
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
        let lane = format!("lane {} of {} ({between})", s.lane, s.lanes);
        if wide {
            vec![
                Line::raw(lane),
                Line::raw(format!(
                    "y {:.1} of {:.0} m, heading {heading}",
                    pose.y_m, s.row_length_m
                )),
                Line::raw(format!("{:.1} m to the row end ahead; {arm}", to_end.max(0.0))),
            ]
        } else {
            let first = format!("{lane}, heading {heading}");
            let second = format!(
                "y {:.1} of {:.0} m, row end in {:.1} m, {arm}",
                pose.y_m,
                s.row_length_m,
                to_end.max(0.0)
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

    /// The rows of the current action and of a real robot's link panel in the right column
    /// `right` (`width` columns inside the panels). The link panel is as tall as its lines
    /// need (a fault and what clears it are never cut), leaving the statistics three rows;
    /// a fault takes rows from the current action (the robot is at rest meanwhile), and
    /// without one the panel keeps to two lines (three when the screen is `tall`).
    fn robot_rows(&self, right: Rect, width: usize, wide: bool, tall: bool) -> (u16, u16) {
        let faulted = self.real_robot.is_some() && self.snapshot.fault.is_some();
        let action_rows: u16 = match (faulted, wide) {
            (true, _) => 4,
            (false, true) => 8,
            (false, false) => 7,
        };
        if self.real_robot.is_none() {
            return (action_rows, 0);
        }
        let fixed: u16 = if wide { 5 } else { 4 } + action_rows;
        let room = right.height.saturating_sub(fixed + 3).max(3);
        let most = match (faulted, tall) {
            (true, _) => room,
            (false, true) => 5,
            (false, false) => 4,
        };
        let wanted = super::robot_panel::link_rows_wanted(&self.snapshot, width);
        let wanted = u16::try_from(wanted).unwrap_or(u16::MAX).saturating_add(2);
        (action_rows, wanted.min(most).min(room))
    }

    fn current_action(&self, width: usize, wide: bool) -> Vec<Line<'_>> {
        let s = &self.snapshot;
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
            if wide {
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

    fn statistics(&self, width: usize) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let rate = |ok: usize, n: usize| if n == 0 { 0.0 } else { 100.0 * ok as f64 / n as f64 };
        let mut lines = Vec::new();
        let current = s.current_plans().cloned().unwrap_or_default();
        let mut head = format!(
            "{}: {} plans, {:.0}% ok",
            s.planner,
            current.calls,
            rate(current.ok, current.calls)
        );
        // Other planners planned too (a replan, a mission's per-sample planners): their sum
        // apart, never mixed into the planner in use.
        if s.plans.iter().any(|t| t.planner != s.planner) {
            let (calls, ok) = s.plans.iter().fold((0, 0), |(c, o), t| (c + t.calls, o + t.ok));
            let all = format!("; all planners: {calls} plans, {:.0}% ok", rate(ok, calls));
            let short = format!("; all: {calls} plans, {:.0}% ok", rate(ok, calls));
            if head.chars().count() + all.len() <= width {
                head.push_str(&all);
            } else {
                head.push_str(&short);
            }
        }
        lines.push(Line::raw(head));
        lines.push(Line::raw(plan_times(&current)));
        let counts = format!(
            "{} sampled, {} skipped, {} failed",
            s.samples_ok, s.samples_skipped, s.samples_failed
        );
        let samples = format!("samples {} of {}", s.samples_finished(), s.samples_total);
        let full = format!("{samples} finished: {counts}");
        lines.push(Line::raw(if full.len() <= width {
            full
        } else {
            format!("{samples}: {counts}")
        }));
        lines.push(Line::raw(format!(
            "planned {:.0} m, driven {:.0} m, {:.0} m to go",
            s.planned_m, s.driven_m, s.remaining_m
        )));
        let now = match s.cross_track_m {
            Some(now) => format!("{now:.3} m now"),
            None => "- now (not in a lane)".to_string(),
        };
        lines.push(Line::raw(format!("cross-track {now}, {:.3} m max", s.cross_track_max_m)));
        let clearance = s.min_clearance_m.map_or("-".to_string(), |c| format!("{c:.2} m"));
        lines.push(Line::raw(format!("crop clearance {clearance} min")));
        lines
    }

    /// The event log's last `rows` screen lines at `width`, long entries wrapped (scrolled
    /// back by `log_back` entries).
    fn log_lines(&self, rows: usize, width: usize) -> Vec<Line<'_>> {
        let end = self.log.len().saturating_sub(self.log_back);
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

    fn events(&self, area: Rect, buf: &mut Buffer) {
        let rows = usize::from(area.height.saturating_sub(2));
        let width = usize::from(area.width.saturating_sub(2));
        let toggle = if self.log_full { "e: back" } else { "e: full height" };
        let title = if self.log_back > 0 {
            format!("events ({} back, PgDn; {toggle})", self.log_back)
        } else {
            format!("events ({toggle})")
        };
        Paragraph::new(self.log_lines(rows, width)).block(panel(&title)).render(area, buf);
    }

    fn replan_box(&self, area: Rect, buf: &mut Buffer) {
        let (title, lines): (&str, Vec<Line<'_>>) = match &self.replan {
            ReplanStep::Shown(c) => ("replan? (+ on the map)", candidate_lines(c)),
            _ => (
                "replan?",
                vec![
                    Line::raw("planning the remaining samples with the next planner,"),
                    Line::raw("from where the robot is; the run goes on meanwhile."),
                    Line::raw(""),
                    Line::raw(format!("Esc: never mind (keep {})", self.snapshot.planner)),
                ],
            ),
        };
        let width = 58.min(area.width);
        let height = (lines.len() as u16 + 2).min(area.height);
        // Over the panels, beside the map, so the candidate's path (+) shows on the map.
        let x = area.x + area.width.saturating_sub(width);
        let y = area.y + area.height.saturating_sub(height) / 2;
        let box_area = Rect { x, y, width, height };
        Clear.render(box_area, buf);
        Paragraph::new(lines).block(panel(title)).wrap(Wrap { trim: false }).render(box_area, buf);
    }
}

/// A candidate against the plan in use, and the keys that answer it.
fn candidate_lines(c: &Candidate) -> Vec<Line<'static>> {
    let row = |name: &str, m: f64, eta: f64, planned: usize| {
        format!("{name:<19} {:>9}  {}  {planned} of {}", metres(m), clock(eta), c.samples)
    };
    let mut lines = vec![
        Line::raw(format!("{:<19} {:>9}  {:<8}  samples", "from here", "length", "ETA")),
        Line::raw(row(
            &format!("{} (now)", c.current),
            c.current_m,
            c.current_eta_s,
            c.current_planned,
        )),
    ];
    match &c.refused {
        Some(why) if c.planned == 0 && c.length_m == 0.0 => {
            lines.push(Line::raw(why.clone()));
            lines.push(Line::raw(""));
            lines.push(Line::raw("Esc: close"));
        }
        Some(why) => {
            lines.push(Line::raw(row(&c.planner, c.length_m, c.eta_s, c.planned)));
            lines.push(Line::raw(why.clone()));
            lines.push(Line::raw(""));
            lines.push(Line::raw("nothing to apply; Esc: close"));
        }
        None => {
            lines.push(Line::raw(row(&c.planner, c.length_m, c.eta_s, c.planned)));
            lines.push(Line::raw(format!(
                "{}; planned in {:.0} ms",
                signed_change(c),
                c.compute_ms.ceil()
            )));
            if c.much_longer() {
                lines.push(Line::styled(
                    format!(
                        "much longer (over {:.0}%): y applies it anyway",
                        100.0 * REPLAN_LONGER_LIMIT
                    ),
                    Style::default().add_modifier(Modifier::BOLD),
                ));
                lines.push(Line::raw(format!("Esc or n: keep {}", c.current)));
            } else {
                lines.push(Line::raw(format!(
                    "p or Enter: apply it   Esc or n: keep {}",
                    c.current
                )));
            }
        }
    }
    lines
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
        let [header, rest] = Layout::default()
            .direction(Direction::Vertical)
            .constraints([Constraint::Length(1), Constraint::Min(8)])
            .areas(area);
        Paragraph::new(self.header(area.width)).render(header, buf);
        if self.log_full {
            self.events(rest, buf);
        } else {
            let [body, log] = Layout::default()
                .direction(Direction::Vertical)
                .constraints([
                    Constraint::Min(8),
                    Constraint::Length(if area.height >= 30 { 8 } else { 4 }),
                ])
                .areas(rest);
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
            let width = usize::from(right.width.saturating_sub(2));
            let (action_rows, link_rows) = self.robot_rows(right, width, wide, area.height >= 30);
            let [position, action, link, stats] = Layout::default()
                .direction(Direction::Vertical)
                .constraints([
                    Constraint::Length(if wide { 5 } else { 4 }),
                    Constraint::Length(action_rows),
                    Constraint::Length(link_rows),
                    Constraint::Min(3),
                ])
                .areas(right);
            if link_rows > 0 {
                let rows = usize::from(link_rows - 2);
                Paragraph::new(super::robot_panel::link_lines(&self.snapshot, rows, width))
                    .block(panel(&super::robot_panel::link_title(&self.snapshot)))
                    .wrap(Wrap { trim: true })
                    .render(link, buf);
            }
            Paragraph::new(self.row_position(width, wide))
                .block(panel("row position"))
                .render(position, buf);
            Paragraph::new(self.current_action(width, wide))
                .block(panel("current action"))
                .render(action, buf);
            Paragraph::new(self.statistics(width))
                .block(panel("plan statistics"))
                .wrap(Wrap { trim: true })
                .render(stats, buf);
            self.events(log, buf);
        }
        // Overlays keep the header in sight.
        let area = rest;
        match self.overlay {
            Overlay::None => {}
            Overlay::Help => {
                let width = 78.min(area.width);
                let inner = usize::from(width.saturating_sub(2));
                let mut lines: Vec<Line<'_>> = Vec::new();
                let legend = ("map", LEGEND.trim());
                for (k, what) in KEYS.iter().chain(std::iter::once(&legend)) {
                    lines.extend(
                        wrap(&format!("{k:<14} {what}"), inner, 15).into_iter().map(Line::raw),
                    );
                }
                let height = (lines.len() as u16 + 2).min(area.height);
                let box_area = centered(area, width, height);
                Clear.render(box_area, buf);
                Paragraph::new(lines).block(panel("keys (Esc closes)")).render(box_area, buf);
            }
            Overlay::Replan => self.replan_box(area, buf),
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
            Overlay::ConfirmDrive => self.confirm_drive_box(area, buf),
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
