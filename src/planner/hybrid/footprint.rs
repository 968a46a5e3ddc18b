//! The robot on the grid: for each heading bin, the cells its wheel strips cover, as offsets
//! from the cell of its centre, computed once; a collision check walks that list.
//!
//! A mask is conservative: it holds every cell whose centre lies within `inflation_m` of a
//! wheel strip turned to the bin's heading, where the inflation covers the three ways the
//! mask can be off the real robot: the robot's centre anywhere in its cell (half a cell
//! diagonal), a band's edge resolved to a cell centre (half a cell diagonal more), and the
//! heading anywhere in its bin (the farthest wheel corner swings by `r * sin(half a bin)`).
//! So a pose the masks call clear is clear by the simulator's exact test
//! (`robot::clearance::check`), which the tests hold them to; the price is a few centimetres of
//! clearance given away.

use std::f64::consts::{PI, TAU};

use super::grid::{Grid, Layer};
use crate::robot::Robot;

/// Heading bins, as Nav2's Smac planner and the issue use: 5 degrees each.
pub const HEADING_BINS: usize = 72;

/// The robot's wheel masks on a grid.
#[derive(Debug, Clone)]
pub struct Footprint {
    resolution_m: f64,
    inflation_m: f64,
    /// Half the footprint's diagonal: how far from its centre any part of the robot reaches.
    reach_m: f64,
    /// Per heading bin, the cells the wheels may cover, as runs `(row, first column, last
    /// column)` of offsets from the centre's cell: a check is a few word-sized bit tests
    /// per cell row rather than one lookup per cell.
    wheels: Vec<Vec<(i32, i32, i32)>>,
    /// Per heading bin, the cells the whole footprint may cover, as runs `(row, first
    /// column, last column)` of offsets (an inflated rectangle is convex, so each cell row of
    /// it is one run).
    body: Vec<Vec<(i32, i32, i32)>>,
    /// How many cells from the centre's cell the body runs reach, at most.
    body_span: isize,
    /// Per heading bin, the lowest and highest row offset of the whole footprint (inflated).
    rows: Vec<(i32, i32)>,
    /// The bins facing along the rows (up and down), the only ones allowed among them.
    along: [usize; 2],
}

impl Footprint {
    /// The masks of `robot` on a grid of `resolution_m` cells with `bins` heading bins.
    pub fn new(robot: &Robot, resolution_m: f64, bins: usize) -> Footprint {
        let bins = bins.max(1);
        let half_len_m = robot.length_m / 2.0;
        let outer_m = robot.track_m / 2.0 + robot.wheel_width_m / 2.0;
        let swing_m = half_len_m.hypot(outer_m) * (PI / bins as f64).sin();
        let inflation_m = resolution_m * std::f64::consts::SQRT_2 + swing_m;
        let reach_m = half_len_m.hypot(outer_m) + inflation_m;
        let span = (reach_m / resolution_m).ceil() as i32 + 1;
        let footprint = |yaw_rad: f64| {
            let pose = crate::robot::FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad };
            crate::robot::clearance::footprint(robot, pose)
        };
        let rows = (0..bins)
            .map(|k| {
                let quad = footprint(k as f64 * TAU / bins as f64);
                let (lo, hi) = quad
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
                let cell = |y: f64| (y / resolution_m).round() as i32;
                (cell(lo - inflation_m), cell(hi + inflation_m))
            })
            .collect();
        let wheels = (0..bins)
            .map(|k| {
                let yaw_rad = k as f64 * TAU / bins as f64;
                let strips = strips(robot, yaw_rad);
                let mut runs: Vec<(i32, i32, i32)> = Vec::new();
                for dr in -span..=span {
                    for dc in -span..=span {
                        let p = (f64::from(dc) * resolution_m, f64::from(dr) * resolution_m);
                        if !strips.iter().any(|q| distance_to_quad(p, q) <= inflation_m) {
                            continue;
                        }
                        match runs.last_mut() {
                            Some((r, _, last)) if *r == dr && *last + 1 == dc => *last = dc,
                            _ => runs.push((dr, dc, dc)),
                        }
                    }
                }
                runs
            })
            .collect();
        let body = (0..bins)
            .map(|k| {
                let quad = footprint(k as f64 * TAU / bins as f64);
                let mut runs = Vec::new();
                for dr in -span..=span {
                    let inside: Vec<i32> = (-span..=span)
                        .filter(|&dc| {
                            let p = (f64::from(dc) * resolution_m, f64::from(dr) * resolution_m);
                            distance_to_quad(p, &quad) <= inflation_m
                        })
                        .collect();
                    if let (Some(&lo), Some(&hi)) = (inside.first(), inside.last()) {
                        runs.push((dr, lo, hi));
                    }
                }
                runs
            })
            .collect();
        let reach_m = half_len_m.hypot(outer_m);
        let mut footprint = Footprint {
            resolution_m,
            inflation_m,
            reach_m,
            wheels,
            body,
            body_span: span as isize,
            rows,
            along: [0, 0],
        };
        footprint.along = [footprint.bin(PI / 2.0), footprint.bin(-PI / 2.0)];
        footprint
    }

    pub fn bins(&self) -> usize {
        self.wheels.len()
    }

    /// How far the masks reach beyond the wheel strips.
    pub fn inflation_m(&self) -> f64 {
        self.inflation_m
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// How far from its centre any part of the robot reaches.
    pub fn reach_m(&self) -> f64 {
        self.reach_m
    }

    /// How far beyond a row end the robot's centre must be for it to face any way there:
    /// the largest reach along y of any heading's mask, and a cell for rounding.
    pub fn clear_of_rows_m(&self) -> f64 {
        let cells = self.rows.iter().map(|&(lo, hi)| hi.max(-lo)).max().unwrap_or(0);
        f64::from(cells + 2) * self.resolution_m
    }

    /// How far beyond a row end (at least) the robot's centre must be before it may face
    /// off the rows at all: the smallest reach along y of the masks of the headings that are
    /// not along the rows, less a cell for rounding.
    pub fn turn_margin_m(&self) -> f64 {
        let cells = (0..self.bins())
            .filter(|&b| !self.faces_along(b))
            .map(|b| self.rows[b].1.min(-self.rows[b].0))
            .min()
            .unwrap_or(0);
        (f64::from(cells - 1) * self.resolution_m).max(0.0)
    }

    /// The heading bin of a yaw (counter-clockwise from +x, any angle).
    pub fn bin(&self, yaw_rad: f64) -> usize {
        let n = self.wheels.len();
        let k = (yaw_rad.rem_euclid(TAU) / TAU * n as f64).round() as usize;
        k % n
    }

    /// Whether a heading bin faces along the rows (up or down).
    pub fn faces_along(&self, bin: usize) -> bool {
        self.along.contains(&bin)
    }

    /// The wheel cells of a heading bin, as runs `(row, first column, last column)` of
    /// offsets from the centre's cell.
    pub fn wheel_runs(&self, bin: usize) -> &[(i32, i32, i32)] {
        &self.wheels[bin % self.wheels.len()]
    }

    /// Whether the robot at `(x, y, yaw)` in the field frame is clear on `grid`: no wheel
    /// cell on a plant band or off the grid, its centre not in a blocked lane segment, and,
    /// where any of it is among the planted rows, facing along them (the robot turns only
    /// on headlands and in alleys, even where a turn would fit between the rows).
    pub fn clear(&self, grid: &Grid, x_m: f64, y_m: f64, yaw_rad: f64) -> bool {
        let Some((col, row)) = grid.cell_at(x_m, y_m) else { return false };
        let (col, row) = (col as isize, row as isize);
        if grid.occupied(Layer::Blocks, col, row) {
            return false;
        }
        let bin = self.bin(yaw_rad);
        let (lo, hi) = self.rows[bin];
        if !self.faces_along(bin) && grid.planted_between(row + lo as isize, row + hi as isize) {
            return false;
        }
        let wheels_clear = self.wheel_runs(bin).iter().all(|&(dr, lo, hi)| {
            !grid.row_occupied(
                Layer::Plants,
                row + dr as isize,
                col + lo as isize,
                col + hi as isize,
            )
        });
        wheels_clear && self.body_clear(grid, col, row, bin)
    }

    /// Whether the whole footprint (of heading bin `bin`, centred in cell `(col, row)`)
    /// misses the obstacles: only looked at near one.
    fn body_clear(&self, grid: &Grid, col: isize, row: isize, bin: usize) -> bool {
        let span = self.body_span;
        let near = grid.obstacle_boxes().iter().any(|&(c0, r0, c1, r1)| {
            col + span >= c0 && col - span <= c1 && row + span >= r0 && row - span <= r1
        });
        !near
            || self.body[bin % self.body.len()].iter().all(|&(dr, lo, hi)| {
                let r = row + dr as isize;
                !grid.any_in_row(Layer::Obstacles, r, col + lo as isize, col + hi as isize)
            })
    }
}

/// For each lane and facing (up, down), which cell rows the robot at the lane's centre is
/// clear in, as prefix counts of the rows it is not: a straight drive along a lane is then
/// checked in O(1) instead of cell row by cell row. Exact, since a pose's check depends only
/// on its cell and heading bin.
#[derive(Debug, Clone)]
pub struct LaneTable {
    first_lane: u32,
    /// Per lane (from `first_lane`) and facing: `blocked[k]` = rows below `k` not clear.
    blocked: Vec<[Vec<u32>; 2]>,
}

impl LaneTable {
    /// The table of `field`'s lanes on `grid`.
    pub fn new(field: &crate::field::Field, grid: &Grid, footprint: &Footprint) -> LaneTable {
        let (_, rows) = grid.size();
        let resolution_m = grid.resolution_m();
        let blocked = field
            .lanes()
            .map(|lane| {
                let x_m = field.lane_x_m(lane);
                [PI / 2.0, -PI / 2.0].map(|yaw_rad| {
                    let mut prefix = Vec::with_capacity(rows + 1);
                    prefix.push(0u32);
                    let mut n = 0;
                    for r in 0..rows {
                        let y_m = grid.origin_m().1 + (r as f64 + 0.5) * resolution_m;
                        n += u32::from(!footprint.clear(grid, x_m, y_m, yaw_rad));
                        prefix.push(n);
                    }
                    prefix
                })
            })
            .collect();
        LaneTable { first_lane: *field.lanes().start(), blocked }
    }

    /// Whether the robot at lane `lane`'s centre, facing up (or down), is clear in every cell
    /// row from `r0` to `r1` (either order, inclusive). `None` for a lane or row the table
    /// does not have.
    pub fn clear(&self, lane: u32, up: bool, r0: usize, r1: usize) -> Option<bool> {
        let table =
            &self.blocked.get(lane.checked_sub(self.first_lane)? as usize)?[usize::from(!up)];
        let (lo, hi) = (r0.min(r1), r0.max(r1));
        (hi + 1 < table.len()).then(|| table[hi + 1] == table[lo])
    }
}

type Quad = [(f64, f64); 4];

/// The two wheel strips of the robot centred at the origin, turned to `yaw`.
fn strips(robot: &Robot, yaw_rad: f64) -> [Quad; 2] {
    let pose = crate::robot::FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad };
    crate::robot::clearance::wheel_strips(robot, pose)
}

/// The distance from `p` to a convex quad (0 inside).
fn distance_to_quad(p: (f64, f64), q: &Quad) -> f64 {
    let cross =
        |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
    let sides: Vec<f64> = (0..4).map(|i| cross(q[i], q[(i + 1) % 4])).collect();
    if sides.iter().all(|&s| s >= 0.0) || sides.iter().all(|&s| s <= 0.0) {
        return 0.0;
    }
    (0..4).map(|i| distance_to_segment(p, q[i], q[(i + 1) % 4])).fold(f64::INFINITY, f64::min)
}

fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    };
    (p.0 - (a.0 + t * dx)).hypot(p.1 - (a.1 + t * dy))
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::field::Field;
    use crate::robot::FieldPose;
    use crate::robot::clearance;

    fn paper() -> Field {
        crate::field::resolve("paper-65").expect("shipped")
    }

    #[test]
    fn headings_fall_into_five_degree_bins() {
        let f = Footprint::new(&Robot::AMIGA, 0.05, HEADING_BINS);
        assert_eq!(f.bins(), 72);
        assert_eq!(f.bin(0.0), 0);
        assert_eq!(f.bin(FRAC_PI_2), 18);
        assert_eq!(f.bin(-FRAC_PI_2), 54);
        assert_eq!(f.bin(TAU - 0.01), 0);
        assert_eq!(f.bin(2.4f64.to_radians()), 0);
        assert_eq!(f.bin(2.6f64.to_radians()), 1);
        // Turned by one bin the 1.4 m robot reaches 0.7 cos 5 + 0.825 sin 5 = 0.77 m along y,
        // plus the inflation, less a cell.
        let m = f.turn_margin_m();
        assert!(m > 0.75 && m < 0.77 + f.inflation_m(), "{m}");
    }

    #[test]
    fn the_robot_fits_a_lane_and_turns_only_on_the_headland() {
        let field = paper();
        let robot = Robot::AMIGA;
        let grid = Grid::of(&field, &robot, 0.05).expect("grid");
        let f = Footprint::new(&robot, 0.05, HEADING_BINS);
        let x = field.lane_x_m(10);
        // Along the lane, either way: clear (0.29 m of clearance, less the inflation).
        assert!(f.clear(&grid, x, 100.0, FRAC_PI_2));
        assert!(f.clear(&grid, x, 100.0, -FRAC_PI_2));
        // Across the rows, or part way round: not among the rows, although on this wide
        // spacing the wheels would miss the bands.
        assert!(!f.clear(&grid, x, 100.0, 0.0));
        assert!(!f.clear(&grid, x, 100.0, 60f64.to_radians()));
        assert!(!f.clear(&grid, x, 100.0, 85f64.to_radians()), "one bin off");
        // Half out of the rows, turned: still among them.
        assert!(!f.clear(&grid, x, 0.3, 0.0));
        // Centred on a row, the chassis over its plants: the wheels, 0.75 m to either side,
        // run in the lanes beside it, which is all the plants ask.
        assert!(f.clear(&grid, field.row_x_m(10), 100.0, FRAC_PI_2));
        // 0.44 m off the lane centre puts the right wheel on row 11's band.
        assert!(!f.clear(&grid, x + 0.44, 100.0, FRAC_PI_2));
        // On the headland it may face any way; beyond it, nothing.
        for deg in [0.0, 45.0, 90.0, 135.0, 200.0] {
            assert!(f.clear(&grid, x, -3.0, f64::to_radians(deg)), "{deg}");
        }
        assert!(!f.clear(&grid, x, -5.9, 0.0), "a wheel off the grid");
        assert!(!f.clear(&grid, x, -7.0, FRAC_PI_2));
    }

    #[test]
    fn a_blocked_segment_stops_the_centre_not_the_neighbours() {
        let yaml = "name: b\nrows: 6\nrow_spacing_m: 0.76\nrow_length_m: 30.0\nblocked:\n  - { lane: 3, from_y_m: 10.0, to_y_m: 20.0 }\n";
        let field = Field::from_yaml_str(yaml, "t").expect("valid");
        let robot = Robot::AMIGA;
        let grid = Grid::of(&field, &robot, 0.05).expect("grid");
        let f = Footprint::new(&robot, 0.05, HEADING_BINS);
        let up = FRAC_PI_2;
        assert!(!f.clear(&grid, field.lane_x_m(3), 15.0, up));
        assert!(f.clear(&grid, field.lane_x_m(3), 9.0, up));
        // The default robot's wheels straddle the rows of a 0.76 m field: in lane 2 they run
        // in lanes 1 and 3, past the block, which stops only the robot driving lane 3.
        assert!(f.clear(&grid, field.lane_x_m(2), 15.0, up));
        assert!(f.clear(&grid, field.lane_x_m(4), 15.0, up));
    }

    #[test]
    fn a_pose_the_masks_call_clear_is_clear_by_the_exact_test() {
        // Random poses among and near the rows of two fields: never a miss.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (field, res) in
            [(paper(), 0.05), (crate::field::resolve("iowa-corn").expect("shipped"), 0.1)]
        {
            let robot = Robot::AMIGA;
            let grid = Grid::of(&field, &robot, res).expect("grid");
            let f = Footprint::new(&robot, res, HEADING_BINS);
            let (mut clear, mut tried) = (0, 0);
            while tried < 4_000 {
                let lane = rng.random_range(field.lanes());
                let pose = FieldPose {
                    x_m: field.lane_x_m(lane) + rng.random_range(-0.6..0.6),
                    y_m: rng.random_range(-4.0..field.row_length_m() + 4.0),
                    // Half along the rows (where clear poses are), half any way.
                    yaw_rad: if rng.random_bool(0.5) {
                        FRAC_PI_2 * if rng.random_bool(0.5) { 1.0 } else { -1.0 }
                            + rng.random_range(-0.08..0.08)
                    } else {
                        rng.random_range(0.0..TAU)
                    },
                };
                tried += 1;
                if f.clear(&grid, pose.x_m, pose.y_m, pose.yaw_rad) {
                    clear += 1;
                    let exact = clearance::check(&field, &robot, pose);
                    assert_eq!(exact.violated_row, None, "{pose:?} on {}", field.name());
                }
            }
            assert!(clear > 200, "{clear} of {tried} clear on {}", field.name());
        }
    }

    #[test]
    fn a_pose_the_masks_call_clear_misses_the_obstacles_by_the_exact_test() {
        // Random poses around the yard's trailer and pole: a pose called clear never touches
        // one, and near them some poses are clear and some are not.
        let field = crate::field::resolve("yard-12").expect("shipped");
        let robot = Robot::AMIGA;
        let grid = Grid::of(&field, &robot, 0.05).expect("grid");
        let f = Footprint::new(&robot, 0.05, HEADING_BINS);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut clear, mut hit) = (0, 0);
        for _ in 0..4_000 {
            let pose = FieldPose {
                x_m: rng.random_range(1.5..8.0),
                y_m: rng.random_range(-7.0..-0.7),
                yaw_rad: rng.random_range(0.0..TAU),
            };
            if f.clear(&grid, pose.x_m, pose.y_m, pose.yaw_rad) {
                clear += 1;
                assert_eq!(clearance::obstacle_hit(&field, &robot, pose), None, "{pose:?}");
            } else if clearance::obstacle_hit(&field, &robot, pose).is_some() {
                hit += 1;
            }
        }
        assert!(clear > 500 && hit > 500, "{clear} clear, {hit} on the trailer");
        // Beside the trailer by a hand's width more than the inflation: clear; touching it:
        // not. The trailer spans x 3.6..5.9, y -4.5..-1.2; facing up, the robot reaches 0.825
        // m to its sides.
        let up = FRAC_PI_2;
        let gap = f.inflation_m() + 0.05;
        assert!(f.clear(&grid, 3.6 - 0.825 - gap, -3.0, up));
        assert!(!f.clear(&grid, 3.6 - 0.8, -3.0, up));
    }
}
