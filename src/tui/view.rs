//! Drawing: `impl Widget for &App`. Monochrome by design (bold and reverse only, and map
//! symbols that differ in shape), so it reads the same with NO_COLOR, on a monochrome
//! terminal and in the sun; no mouse needed.
//!
//! The map is drawn in character cells, not braille dots: every lane gets the same number of
//! columns, so evenly spaced rows look evenly spaced; where the zoom leaves less than a
//! column per lane, it draws every k-th row and says so, instead of a solid block.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use super::app::{
    App, Candidate, KEYS, Mark, Overlay, REPLAN_LONGER_LIMIT, ReplanStep, View, clock,
    signed_change,
};
use crate::program::text::metres;

/// The map's symbols (also in the help overlay).
pub const LEGEND: &str = " ^v robot <> arm : path ahead . driven + replan o to do @ next * done x skipped ! failed # blocked % obstacle ";

/// The smallest terminal the UI draws in.
pub const MIN_SIZE: (u16, u16) = (60, 16);

fn panel(title: &str) -> Block<'_> {
    Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(format!(" {title} "), Style::default().add_modifier(Modifier::BOLD)))
}

/// `1st`, `2nd`, `3rd`, `4th`, ..., `11th`, `21st`.
fn ordinal(n: u32) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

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

/// Word-wraps `text` to `width` columns; continuation lines start with `indent` spaces.
fn wrap(text: &str, width: usize, indent: usize) -> Vec<String> {
    let width = width.max(indent + 8);
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let room = width - if lines.is_empty() { 0 } else { indent };
        let len = line.chars().count();
        let word_len = word.chars().count();
        if len > 0 && len + 1 + word_len > room {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
        // A word longer than a line is cut across lines.
        loop {
            let room = width - if lines.is_empty() { 0 } else { indent };
            if line.chars().count() <= room {
                break;
            }
            let head: String = line.chars().take(room).collect();
            line = line.chars().skip(room).collect();
            lines.push(head);
        }
    }
    lines.push(line);
    let pad = " ".repeat(indent);
    lines
        .into_iter()
        .enumerate()
        .map(|(i, l)| if i == 0 { l } else { format!("{pad}{l}") })
        .collect()
}

impl App {
    /// The header, fitted to `width`: the parts least needed go first (the field, the
    /// program's name, then the mission's name is shortened), and the speed and the help
    /// hint always stay.
    fn header(&self, width: u16) -> Line<'_> {
        let s = &self.snapshot;
        let eta = s.eta_s.map_or("-".to_string(), clock);
        let speed = if self.speed > 0.0 { format!("{}x", self.speed) } else { "max".into() };
        let state = format!("[{}]", self.state.name());
        let tail = format!(" {} ETA {eta} {speed}  ? help", clock(s.time_s));
        let width = usize::from(width);
        let fixed = |brand: bool, names: &str| {
            (if brand { 8 } else { 0 }) + names.chars().count() + state.len() + tail.len()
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
        if brand {
            spans.push(Span::styled(" furrow ", Style::default().add_modifier(Modifier::REVERSED)));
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

    fn current_action(&self, width: usize, wide: bool) -> Vec<Line<'_>> {
        let s = &self.snapshot;
        let mut first = match (&s.phase, s.controller) {
            (Some(phase), Some(controller)) => format!("{phase} [{controller}]"),
            (Some(phase), None) => phase.clone(),
            _ => "no phase running".to_string(),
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
            lines.push(Line::raw(format!("target {target}")));
        }
        if let Some(action) = own_line {
            lines.push(Line::raw(action));
        }
        for next in s.next_phases.iter().take(3) {
            lines.push(Line::raw(format!("then {next}")));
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

    /// The map's scale for an inner area of `width` x `height` cells.
    fn scale(&self, width: u16, height: u16) -> MapScale {
        let m = &self.map;
        let zoom = if self.view == View::Whole { 1.0 } else { self.zoom };
        // The field: its lanes and headlands, and any obstacle beyond them.
        let (mut x0, mut x1) = (-0.5_f64, f64::from(m.rows) + 0.5);
        let (mut y0, mut y1) = (-m.headland_m, m.row_length_m + m.headland_m);
        for &(x, y) in m.obstacles.iter().flatten() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let (cx, cy) = match self.view {
            View::Whole => ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            _ => self.centre(),
        };
        let total_lanes = x1 - x0;
        let cols_per_lane = f64::from(width.max(1)) / (total_lanes / zoom);
        // Whole columns per lane, and an even number, so a row sits between every two lanes'
        // columns: the nearest, or for the whole field the most that fit. Below that, lanes
        // in groups, every k-th row drawn.
        let whole = self.view == View::Whole;
        let even = |c: f64| if whole { (c / 2.0).floor() * 2.0 } else { (c / 2.0).round() * 2.0 };
        let (lanes, cols) = if even(cols_per_lane) >= 2.0 {
            (1, (even(cols_per_lane) as i64).min(8))
        } else {
            ((2.0 / cols_per_lane).ceil().max(2.0) as i64, 2)
        };
        // The whole field's edges fit, with half a line to spare at each.
        let field_m = y1 - y0;
        let m_per_line = (field_m / zoom / f64::from(height.saturating_sub(1).max(1))).max(1e-6);
        // The columns used: a lane's (or group's) at either end, so no row runs along the
        // panel's border; the rest split either side.
        let width = i64::from(width);
        let used = ((width - 1).max(0) / cols) * cols + 1;
        let left = (width - used) / 2;
        let shift = cols / 2 - left;
        // The group at column 0, putting the centre mid-map.
        let centre = (cx + 0.5) / lanes as f64 * cols as f64;
        let first =
            ((centre - (shift + left) as f64 - (used - 1) as f64 / 2.0) / cols as f64).round();
        MapScale {
            lanes,
            cols,
            first: first as i64,
            shift,
            left,
            right: left + used - 1,
            m_per_line,
            top_m: cy + m_per_line * f64::from(height) / 2.0,
            width,
            height: i64::from(height),
        }
    }

    fn map(&self, area: Rect, buf: &mut Buffer) {
        let s = &self.snapshot;
        let m = &self.map;
        let view = match self.view {
            View::Follow => format!("follow {}x", self.zoom),
            View::Whole => "whole field".to_string(),
            View::Free { .. } => format!("panned {}x", self.zoom),
        };
        let inner_width = area.width.saturating_sub(2);
        let inner_height = area.height.saturating_sub(2);
        let scale = self.scale(inner_width, inner_height);
        let mut block = panel("map").title(Line::raw(format!(" {view} ")).right_aligned());
        if scale.lanes > 1 {
            let rows = format!(" | every {} row ", ordinal(scale.lanes as u32));
            let short = format!(" every {} row ", ordinal(scale.lanes as u32));
            if rows.len() + 2 <= usize::from(area.width) {
                block = block.title_bottom(Line::raw(rows));
            } else if short.len() + 2 <= usize::from(area.width) {
                block = block.title_bottom(Line::raw(short));
            }
        } else if usize::from(area.width) >= LEGEND.chars().count() + 2 {
            block = block.title_bottom(Line::raw(LEGEND));
        }
        let inner = block.inner(area);
        block.render(area, buf);
        let mut grid = Grid::new(&scale);
        // Rows, broken at the alleys; the field's edge beyond the headlands.
        for line in 0..scale.height {
            let (lo, hi) = scale.line_span(line);
            let y = (lo + hi) / 2.0;
            // An alley is a gap however narrow: the line its centre is on is one.
            let in_alley = m
                .alleys
                .iter()
                .any(|&(ay, aw)| (y - ay).abs() < aw / 2.0 || scale.line(ay) == Some(line));
            if !(0.0..=m.row_length_m).contains(&y) || in_alley {
                continue;
            }
            for row in 1..=m.rows {
                if let Some(col) = scale.row_col(row) {
                    grid.set(col, line, '│');
                }
            }
        }
        let (left, right) = (scale.x_col(-0.5), scale.x_col(f64::from(m.rows) + 0.5));
        for y in [-m.headland_m, m.row_length_m + m.headland_m] {
            if let Some(line) = scale.line(y) {
                for col in left..=right {
                    grid.set(col, line, '─');
                }
            }
        }
        // Headland obstacles: the cells their outlines cross and their insides.
        for outline in &m.obstacles {
            for pair in outline.windows(2) {
                grid.segment(&scale, pair[0], pair[1], '%');
            }
            grid.fill(&scale, outline, '%');
        }
        // Where the robot has been, where it goes, and where a replan candidate would.
        grid.polyline(&scale, &s.trail, '.');
        grid.polyline(&scale, &s.path, ':');
        if self.overlay == Overlay::Replan
            && let ReplanStep::Shown(c) = &self.replan
        {
            grid.polyline(&scale, &c.path, '+');
        }
        for &(lane, from, to) in &m.blocks {
            let col = scale.lane_col(lane);
            for line in 0..scale.height {
                let (lo, hi) = scale.line_span(line);
                if hi > from && lo < to {
                    grid.set(col, line, '#');
                }
            }
        }
        for (i, &(row, y)) in m.samples.iter().enumerate() {
            let symbol = match s.marks.get(i).copied().unwrap_or_default() {
                Mark::Pending => 'o',
                Mark::Current => '@',
                Mark::Done => '*',
                Mark::Skipped => 'x',
                Mark::Failed => '!',
            };
            let col = scale.row_col(row).unwrap_or_else(|| scale.lane_col(row));
            if let Some(line) = scale.line(y) {
                grid.set(col, line, symbol);
            }
        }
        if let Some(pose) = s.pose
            && let Some(line) = scale.line(pose.y_m)
        {
            let col = scale.lane_col(s.lane);
            // The arm is on the robot's left: towards row `lane` facing up. Drawn where a
            // column is one lane's, not a group's.
            if scale.lanes == 1 {
                let (arm, arm_col) = if s.heading_up { ('<', col - 1) } else { ('>', col + 1) };
                grid.set(arm_col, line, arm);
            }
            grid.set(col, line, if s.heading_up { '^' } else { 'v' });
        }
        grid.render(inner, buf);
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

/// The map's scale: `lanes` lanes per group of `cols` columns (one lane per group when
/// zoomed in, a row between every two groups), and metres per line.
#[derive(Debug, Clone, Copy)]
struct MapScale {
    lanes: i64,
    cols: i64,
    /// The group at column 0 (before `shift`).
    first: i64,
    /// Columns the groups are moved left by, and the first and last columns drawn in.
    shift: i64,
    left: i64,
    right: i64,
    m_per_line: f64,
    /// The y at the top edge of line 0.
    top_m: f64,
    width: i64,
    height: i64,
}

impl MapScale {
    /// The column of lane `lane` (its group's middle).
    fn lane_col(&self, lane: u32) -> i64 {
        (i64::from(lane).div_euclid(self.lanes) - self.first) * self.cols + self.cols / 2
            - self.shift
    }

    /// The column of row `row`, if rows like it are drawn (every `lanes`-th).
    fn row_col(&self, row: u32) -> Option<i64> {
        let row = i64::from(row);
        (row % self.lanes == 0).then(|| (row / self.lanes - self.first) * self.cols - self.shift)
    }

    /// The column of a point across the field (lane units: lane j at j): the nearest column
    /// when zoomed in, else its group's.
    fn x_col(&self, x: f64) -> i64 {
        let group = (x + 0.5) / self.lanes as f64 - self.first as f64;
        let raw = if self.lanes == 1 {
            (group * self.cols as f64).round() as i64
        } else {
            group.floor() as i64 * self.cols + self.cols / 2
        };
        raw - self.shift
    }

    /// The point across the field a column shows (the inverse of `x_col`).
    fn col_x(&self, col: i64) -> f64 {
        ((col + self.shift) as f64 / self.cols as f64 + self.first as f64) * self.lanes as f64 - 0.5
    }

    /// The line of a point along the rows, if it is on the map.
    fn line(&self, y: f64) -> Option<i64> {
        let line = ((self.top_m - y) / self.m_per_line).floor();
        (line >= 0.0 && line < self.height as f64).then_some(line as i64)
    }

    /// What a line covers along the rows: (low, high).
    fn line_span(&self, line: i64) -> (f64, f64) {
        let hi = self.top_m - line as f64 * self.m_per_line;
        (hi - self.m_per_line, hi)
    }
}

/// The map's cells before they go to the buffer.
struct Grid {
    width: i64,
    height: i64,
    /// The columns drawn in.
    cols: std::ops::RangeInclusive<i64>,
    cells: Vec<char>,
}

impl Grid {
    fn new(scale: &MapScale) -> Grid {
        let (width, height) = (scale.width.max(0), scale.height.max(0));
        let cols = scale.left..=scale.right;
        Grid { width, height, cols, cells: vec![' '; (width * height) as usize] }
    }

    fn set(&mut self, col: i64, line: i64, c: char) {
        if self.cols.contains(&col) && (0..self.height).contains(&line) {
            self.cells[(line * self.width + col) as usize] = c;
        }
    }

    /// A segment between two map points, cell by cell (points on a lane in its column).
    fn segment(&mut self, scale: &MapScale, a: (f64, f64), b: (f64, f64), c: char) {
        let line = |y: f64| (scale.top_m - y) / scale.m_per_line;
        let (ca, la) = (scale.x_col(a.0), line(a.1));
        let (cb, lb) = (scale.x_col(b.0), line(b.1));
        let steps = ((cb - ca).abs() as f64).max((lb - la).abs()).ceil().max(1.0) as i64 * 2;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let col = if ca == cb {
                ca
            } else {
                // Across: the column of the point between, so lanes keep their columns.
                scale.x_col(a.0 + (b.0 - a.0) * t)
            };
            self.set(col, (la + (lb - la) * t).floor() as i64, c);
        }
    }

    fn polyline(&mut self, scale: &MapScale, points: &[(f64, f64)], c: char) {
        for pair in points.windows(2) {
            self.segment(scale, pair[0], pair[1], c);
        }
    }

    /// The cells whose centre is inside `outline` (map units).
    fn fill(&mut self, scale: &MapScale, outline: &[(f64, f64)], c: char) {
        if outline.len() < 3 {
            return;
        }
        for line in 0..self.height {
            let y = scale.top_m - (line as f64 + 0.5) * scale.m_per_line;
            for col in 0..self.width {
                if inside(outline, (scale.col_x(col), y)) {
                    self.set(col, line, c);
                }
            }
        }
    }

    fn render(&self, area: Rect, buf: &mut Buffer) {
        for line in 0..self.height.min(i64::from(area.height)) {
            for col in 0..self.width.min(i64::from(area.width)) {
                let c = self.cells[(line * self.width + col) as usize];
                if c != ' ' {
                    let (x, y) = (area.x + col as u16, area.y + line as u16);
                    if let Some(cell) = buf.cell_mut((x, y)) {
                        cell.set_char(c);
                    }
                }
            }
        }
    }
}

/// Whether `p` is inside the polygon `outline` (even-odd rule).
fn inside(outline: &[(f64, f64)], p: (f64, f64)) -> bool {
    let mut inside = false;
    for pair in outline.windows(2) {
        let ((ax, ay), (bx, by)) = (pair[0], pair[1]);
        if (ay > p.1) != (by > p.1) && p.0 < ax + (p.1 - ay) / (by - ay) * (bx - ax) {
            inside = !inside;
        }
    }
    inside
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
            let [position, action, stats] = Layout::default()
                .direction(Direction::Vertical)
                .constraints([
                    Constraint::Length(if wide { 5 } else { 4 }),
                    Constraint::Length(if wide { 8 } else { 7 }),
                    Constraint::Min(4),
                ])
                .areas(right);
            let width = usize::from(right.width.saturating_sub(2));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_words_and_indents() {
        assert_eq!(wrap("00:00:01 a b c", 40, 9), vec!["00:00:01 a b c"]);
        let lines = wrap("00:00:01 replanned (the operator skipped a sample): astar", 30, 9);
        assert_eq!(
            lines,
            vec![
                "00:00:01 replanned (the",
                "         operator skipped a",
                "         sample): astar"
            ]
        );
        assert!(wrap(&"x".repeat(100), 30, 9).iter().all(|l| l.chars().count() <= 30));
    }

    #[test]
    fn ordinals() {
        assert_eq!(
            [1, 2, 3, 4, 11, 12, 13, 21, 22].map(ordinal),
            ["1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd"]
        );
    }
}
