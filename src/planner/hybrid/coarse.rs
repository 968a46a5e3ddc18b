//! The obstacle-aware heuristic: shortest distances to the goal poses over a coarse grid of
//! the robot's centre, by Dijkstra from the goals, computed once per goal.
//!
//! The lane-graph heuristic knows nothing of the obstacles, so around one it guides the
//! search straight into it. This one knows them, and knows that among the planted rows the
//! centre moves only along them; it ignores headings, turning, plants and blocks. It stays a
//! lower bound on the metres still to drive, up to how finely a cell is sampled:
//! - a coarse cell is closed if the robot centred at any of 5 x 5 points in it would overlap
//!   an obstacle (the point within the footprint's inscribed radius of it, whatever the
//!   heading);
//! - only moves along the rows are allowed in a cell where no such point is also the
//!   inscribed radius away from the planted rows: a robot that moves across the rows faces
//!   off them, and then its footprint reaches at least that radius to either side of its
//!   centre (so among the rows, and in a gap between the rows and an obstacle narrower than
//!   the robot, it can only go along);
//! - among the planted rows, a cell is open only if a lane's centreline runs through it (and
//!   is clear there): the robot drives the lanes on their centres;
//! - distances are 16-connected steps between cell centres (the eight neighbours and the
//!   eight knight's moves), which overestimate a straight line by up to 2.7%, so they are
//!   divided by 1.0274, and a cell's diagonal is taken off for the start and goal positions
//!   inside their cells.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ::geo::{Distance, Euclidean, Point};
use ordered_float::OrderedFloat;

use super::grid::Grid;
use crate::field::Field;
use crate::robot::Robot;

/// The coarse cell: fine enough to see a gap the robot fits through, coarse enough that a
/// Dijkstra over the headlands and rows of a field takes milliseconds.
pub const CELL_M: f64 = 0.25;

/// Sample points per side of a cell where its rules are decided.
const SAMPLES: usize = 5;

/// The largest ratio of a 16-connected grid path to the straight line (halfway between the
/// directions of a diagonal and a knight's move, at about 36.9 degrees), rounded up.
const GRID_RATIO: f64 = 1.0274;

/// Distances to one goal's poses over the coarse grid.
#[derive(Debug, Clone)]
pub struct Coarse {
    x0_m: f64,
    y0_m: f64,
    cols: usize,
    rows: usize,
    /// Metres to the nearest goal along the grid, per cell (infinite: unreachable).
    dist: Vec<f32>,
}

/// The coarse grid's cells: which are closed and which lie among the planted rows.
#[derive(Debug, Clone)]
pub struct Cells {
    x0_m: f64,
    y0_m: f64,
    cols: usize,
    rows: usize,
    closed: Vec<bool>,
    among_rows: Vec<bool>,
}

impl Cells {
    /// The coarse cells of `field` for `robot`, over the extent of its fine `grid`.
    pub fn new(field: &Field, robot: &Robot, grid: &Grid) -> Cells {
        let spacing_m = field.row_spacing_m();
        let lanes = field.lanes();
        let (x_lo_m, y_lo_m) = grid.origin_m();
        let (fine_cols, fine_rows) = grid.size();
        let cells_of = |fine: usize| (fine as f64 * grid.resolution_m() / CELL_M).ceil() as usize;
        let (cols, rows) = (cells_of(fine_cols), cells_of(fine_rows));
        let mut cells = Cells {
            x0_m: x_lo_m,
            y0_m: y_lo_m,
            cols,
            rows,
            closed: vec![false; cols * rows],
            among_rows: vec![false; cols * rows],
        };
        let planted = field.planted_stretches();
        let inscribed_m = robot.length_m.min(robot.track_m + robot.wheel_width_m) / 2.0;
        let half_m = CELL_M / 2.0;
        // How far a point is from the planted rows, along y.
        let from_rows = |y: f64| {
            planted.iter().map(|&(a, b)| (a - y).max(y - b).max(0.0)).fold(f64::INFINITY, f64::min)
        };
        let offsets: Vec<f64> = (0..SAMPLES)
            .map(|k| -half_m + 2.0 * half_m * k as f64 / (SAMPLES - 1) as f64)
            .collect();
        for r in 0..rows {
            for c in 0..cols {
                let (x, y) = cells.centre(c, r);
                let i = r * cols + c;
                let near: Vec<&crate::field::Obstacle> = field
                    .obstacles()
                    .iter()
                    .filter(|o| {
                        let ((ox0, oy0), (ox1, oy1)) = o.bounds();
                        let reach_m = inscribed_m + half_m;
                        x > ox0 - reach_m
                            && x < ox1 + reach_m
                            && y > oy0 - reach_m
                            && y < oy1 + reach_m
                    })
                    .collect();
                let clear = |px: f64, py: f64| {
                    let p = Point::new(px, py);
                    near.iter().all(|o| Euclidean.distance(&p, &o.polygon) >= inscribed_m)
                };
                let off_rows = |dy: &f64| from_rows(y + dy) >= inscribed_m;
                let (mut free, mut lateral) = (near.is_empty(), false);
                if free {
                    // Nowhere near an obstacle: only the rows decide.
                    lateral = offsets.iter().any(off_rows);
                } else {
                    for &dx in &offsets {
                        for dy in &offsets {
                            let ok = clear(x + dx, y + dy);
                            free |= ok;
                            lateral |= ok && off_rows(dy);
                        }
                    }
                }
                // Among the planted rows the centre is on a lane's centreline.
                if from_rows(y) == 0.0 {
                    let lane = (x / spacing_m + 0.5).round();
                    let on_field =
                        lane >= f64::from(*lanes.start()) && lane <= f64::from(*lanes.end());
                    let lane_x_m = field.lane_x_m(lane.max(0.0) as u32);
                    free = on_field
                        && (lane_x_m - x).abs() <= half_m
                        && offsets.iter().any(|&dy| clear(lane_x_m, y + dy));
                }
                cells.closed[i] = !free;
                cells.among_rows[i] = !lateral;
            }
        }
        cells
    }

    fn centre(&self, c: usize, r: usize) -> (f64, f64) {
        (self.x0_m + (c as f64 + 0.5) * CELL_M, self.y0_m + (r as f64 + 0.5) * CELL_M)
    }

    fn cell(&self, x: f64, y: f64) -> Option<usize> {
        let c = ((x - self.x0_m) / CELL_M).floor();
        let r = ((y - self.y0_m) / CELL_M).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows)
            .then(|| r as usize * self.cols + c as usize)
    }

    /// Dijkstra from the goal positions `goals` (field frame).
    pub fn distances(&self, goals: &[(f64, f64)]) -> Coarse {
        let n = self.cols * self.rows;
        let mut dist = vec![f32::INFINITY; n];
        let mut heap = BinaryHeap::new();
        for &(x, y) in goals {
            if let Some(i) = self.cell(x, y) {
                dist[i] = 0.0;
                heap.push(Reverse((OrderedFloat(0.0f32), i)));
            }
        }
        let mut steps: Vec<(isize, isize, f32)> = Vec::with_capacity(16);
        for (dc, dr) in [(1, 0), (0, 1), (1, 1), (2, 1), (1, 2)] {
            let len = f32::hypot(dc as f32, dr as f32);
            for (sc, sr) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let step = (dc * sc, dr * sr, len);
                if !steps.contains(&step) {
                    steps.push(step);
                }
            }
        }
        let cell = CELL_M as f32;
        while let Some(Reverse((OrderedFloat(d), i))) = heap.pop() {
            if d > dist[i] {
                continue;
            }
            let (c, r) = ((i % self.cols) as isize, (i / self.cols) as isize);
            for &(dc, dr, len) in &steps {
                let (c2, r2) = (c + dc, r + dr);
                if c2 < 0 || r2 < 0 || c2 as usize >= self.cols || r2 as usize >= self.rows {
                    continue;
                }
                let j = r2 as usize * self.cols + c2 as usize;
                // Among the rows only along them (the search runs backwards from the goal,
                // and the rule is symmetric). A knight's move must not jump a closed cell:
                // the cells it passes are the two it straddles.
                if self.closed[j] || (dc != 0 && (self.among_rows[i] || self.among_rows[j])) {
                    continue;
                }
                if (dc.abs() == 2 || dr.abs() == 2)
                    && self.closed[(r + dr / 2) as usize * self.cols + (c + dc / 2) as usize]
                {
                    continue;
                }
                let d2 = d + len * cell;
                if d2 < dist[j] {
                    dist[j] = d2;
                    heap.push(Reverse((OrderedFloat(d2), j)));
                }
            }
        }
        Coarse { x0_m: self.x0_m, y0_m: self.y0_m, cols: self.cols, rows: self.rows, dist }
    }
}

impl Coarse {
    /// A lower bound on the metres from `(x, y)` to the nearest goal (0 off the grid, where
    /// the fine grid's checks decide).
    pub fn h(&self, x: f64, y: f64) -> f64 {
        let c = ((x - self.x0_m) / CELL_M).floor();
        let r = ((y - self.y0_m) / CELL_M).floor();
        if c < 0.0 || r < 0.0 || c as usize >= self.cols || r as usize >= self.rows {
            return 0.0;
        }
        let d = f64::from(self.dist[r as usize * self.cols + c as usize]);
        (d / GRID_RATIO - 2.0 * CELL_M * std::f64::consts::SQRT_2).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_go_around_an_obstacle_and_along_the_rows() {
        let field = crate::field::resolve("yard-12").expect("shipped");
        let robot = Robot::AMIGA;
        let grid = Grid::of(&field, &robot, 0.05).expect("grid");
        let cells = Cells::new(&field, &robot, &grid);
        // From lane 3's bottom end to lane 11's: the trailer is in the way on the headland,
        // and the rows cannot be crossed sideways, so the way is longer than the 6.08 m
        // between them.
        let (x3, x11) = (field.lane_x_m(3), field.lane_x_m(11));
        let coarse = cells.distances(&[(x11, -1.0)]);
        let around = coarse.h(x3, -1.0);
        assert!(around > 8.0, "{around}");
        // Up a lane, the distance is the drive along it.
        let up = coarse.h(x11, 20.0);
        assert!(up > 19.0 && up <= 21.0, "{up}");
        // Without obstacles the straight way is open.
        let open = Cells::new(&field.without_obstacles(), &robot, &grid).distances(&[(x11, -1.0)]);
        assert!(open.h(x3, -1.0) <= 6.08);
    }
}
