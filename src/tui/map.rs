//! The map panel: the field in character cells, not braille dots. Every lane gets the same
//! number of columns, so evenly spaced rows look evenly spaced; where the zoom leaves less
//! than a column per lane, it draws every k-th row and says so, instead of a solid block.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Widget};

use super::app::{App, Mark, Overlay, ReplanStep, View};
use super::panel::panel;
use super::text::ordinal;

/// The map's symbols (also in the help overlay).
pub const LEGEND: &str = " ^v robot <> arm : path ahead . driven + replan o to do @ next * done x skipped ! failed # blocked % obstacle ";

/// The map panel's widget: the field, where the robot has been and goes (and where a
/// replan candidate would), the samples and the robot, at the app's view and zoom.
pub(super) struct Map<'a> {
    app: &'a App,
}

impl<'a> Map<'a> {
    pub(super) fn new(app: &'a App) -> Map<'a> {
        Map { app }
    }

    /// The map's scale for an inner area of `width` x `height` cells.
    fn scale(&self, width: u16, height: u16) -> MapScale {
        let app = self.app;
        let m = &app.map;
        let zoom = if app.view == View::Whole { 1.0 } else { app.zoom };
        // The field: its lanes and headlands, and any obstacle beyond them.
        let (mut x0, mut x1) = (-0.5_f64, f64::from(m.rows) + 0.5);
        let (mut y0, mut y1) = (-m.headland_m, m.row_length_m + m.headland_m);
        for &(x, y) in m.obstacles.iter().flatten() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let (cx, cy) = match app.view {
            View::Whole => ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            _ => app.centre(),
        };
        let total_lanes = x1 - x0;
        let cols_per_lane = f64::from(width.max(1)) / (total_lanes / zoom);
        // Whole columns per lane, and an even number, so a row sits between every two lanes'
        // columns: the nearest, or for the whole field the most that fit. Below that, lanes
        // in groups, every k-th row drawn.
        let whole = app.view == View::Whole;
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

    /// The panel's block: the view in its title, and below the map the legend, or the
    /// scale when not every row is drawn.
    fn block(&self, scale: &MapScale, width: u16) -> Block<'static> {
        let app = self.app;
        let view = match app.view {
            View::Follow => format!("follow {}x", app.zoom),
            View::Whole => "whole field".to_string(),
            View::Free { .. } => format!("panned {}x", app.zoom),
        };
        let block = panel("map").title(Line::raw(format!(" {view} ")).right_aligned());
        let width = usize::from(width);
        if scale.lanes > 1 {
            let rows = format!(" | every {} row ", ordinal(scale.lanes as u32));
            let short = format!(" every {} row ", ordinal(scale.lanes as u32));
            if rows.len() + 2 <= width {
                block.title_bottom(Line::raw(rows))
            } else if short.len() + 2 <= width {
                block.title_bottom(Line::raw(short))
            } else {
                block
            }
        } else if width >= LEGEND.chars().count() + 2 {
            block.title_bottom(Line::raw(LEGEND))
        } else {
            block
        }
    }

    /// The field: its rows, broken at the alleys; its edge beyond the headlands; the
    /// headland obstacles (the cells their outlines cross and their insides).
    fn draw_field(&self, grid: &mut Grid, scale: &MapScale) {
        let m = &self.app.map;
        for line in 0..scale.height {
            let (lo_m, hi_m) = scale.line_span(line);
            let y_m = (lo_m + hi_m) / 2.0;
            // An alley is a gap however narrow: the line its centre is on is one.
            let in_alley = m.alleys.iter().any(|&(alley_y_m, width_m)| {
                (y_m - alley_y_m).abs() < width_m / 2.0 || scale.line(alley_y_m) == Some(line)
            });
            if !(0.0..=m.row_length_m).contains(&y_m) || in_alley {
                continue;
            }
            for row in 1..=m.rows {
                if let Some(col) = scale.row_col(row) {
                    grid.set(col, line, '│');
                }
            }
        }
        let (left, right) = (scale.x_col(-0.5), scale.x_col(f64::from(m.rows) + 0.5));
        for y_m in [-m.headland_m, m.row_length_m + m.headland_m] {
            if let Some(line) = scale.line(y_m) {
                for col in left..=right {
                    grid.set(col, line, '─');
                }
            }
        }
        for outline in &m.obstacles {
            for pair in outline.windows(2) {
                grid.segment(scale, pair[0], pair[1], '%');
            }
            grid.fill(scale, outline, '%');
        }
    }

    /// Where the robot has been, where it goes, and where a replan candidate would; then
    /// the blocked stretches over them.
    fn draw_paths(&self, grid: &mut Grid, scale: &MapScale) {
        let app = self.app;
        let s = &app.snapshot;
        grid.polyline(scale, &s.trail, '.');
        grid.polyline(scale, &s.path, ':');
        if app.overlay == Overlay::Replan
            && let ReplanStep::Shown(c) = &app.replan
        {
            grid.polyline(scale, &c.path, '+');
        }
        for &(lane, from_y_m, to_y_m) in &app.map.blocks {
            let col = scale.lane_col(lane);
            for line in 0..scale.height {
                let (lo_m, hi_m) = scale.line_span(line);
                if hi_m > from_y_m && lo_m < to_y_m {
                    grid.set(col, line, '#');
                }
            }
        }
    }

    /// The samples, each with its mark, and the robot with its arm.
    fn draw_samples_and_robot(&self, grid: &mut Grid, scale: &MapScale) {
        let s = &self.app.snapshot;
        for (i, &(row, y_m)) in self.app.map.samples.iter().enumerate() {
            let symbol = match s.marks.get(i).copied().unwrap_or_default() {
                Mark::Pending => 'o',
                Mark::Current => '@',
                Mark::Done => '*',
                Mark::Skipped => 'x',
                Mark::Failed => '!',
            };
            let col = scale.row_col(row).unwrap_or_else(|| scale.lane_col(row));
            if let Some(line) = scale.line(y_m) {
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
    }
}

impl Widget for Map<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let scale = self.scale(area.width.saturating_sub(2), area.height.saturating_sub(2));
        let block = self.block(&scale, area.width);
        let inner = block.inner(area);
        block.render(area, buf);
        let mut grid = Grid::new(&scale);
        self.draw_field(&mut grid, &scale);
        self.draw_paths(&mut grid, &scale);
        self.draw_samples_and_robot(&mut grid, &scale);
        grid.render(inner, buf);
    }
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
