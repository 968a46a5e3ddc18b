//! The field as an occupancy grid: square cells of a chosen size (default 5 cm) in the field
//! frame, in two layers the robot meets differently.
//!
//! - **Plants**: every row's plant band (`row_width_m` wide, centred on the row) over its
//!   planted stretches (the rows without the alleys). The robot's wheels must not touch
//!   them; its chassis passes over them (as the simulator's crop-safety check has it).
//! - **Blocks**: the blocked lane segments, as the corridor between the two rows' bands over
//!   the block's stretch (where an alley crosses a block, the cell row of its centre line
//!   stays free: the lane graph crosses there, and drives no further into the block). The
//!   robot's centre must not enter them: a block says a lane may not be driven, which is
//!   about where the robot is, not what its wheels touch.
//! - **Obstacles**: the headland obstacles. No part of the robot may touch them.
//!
//! Beside the layers, the grid knows which cell rows lie among the planted rows: there the
//! robot may only face along the rows (it turns on headlands and in alleys only).
//!
//! The grid covers the rows and the headland beyond both row ends (`headland_m`), and beside
//! the edge lanes half a spacing and a track width, room for the robot to turn at the edge
//! lanes' ends (as the simulator's `inside_headland` allows); everything outside is occupied
//! for both layers. Among the rows, that room beside the edge lanes is in the blocks layer:
//! the robot's centre stays in the field's lanes. The extent is rounded up to whole cells.
//!
//! A cell is occupied when its centre lies inside an occupied shape, so a shape's edge is
//! resolved to half a cell; the footprint masks (`footprint.rs`) are inflated to make up for
//! it.

use fixedbitset::FixedBitSet;

use crate::field::Field;
use crate::robot::Robot;

/// The default cell size: the paper's.
pub const DEFAULT_RESOLUTION_M: f64 = 0.05;

/// Which kind of occupancy a cell has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    Plants,
    Blocks,
    Obstacles,
}

/// A rasterized field.
#[derive(Debug, Clone)]
pub struct Grid {
    resolution_m: f64,
    /// The field-frame position of cell (0, 0)'s lower left corner.
    x0_m: f64,
    y0_m: f64,
    cols: usize,
    rows: usize,
    plants: FixedBitSet,
    blocks: FixedBitSet,
    obstacles: FixedBitSet,
    /// The obstacles' bounding boxes in cells, `(col0, row0, col1, row1)` inclusive.
    obstacle_boxes: Vec<(isize, isize, isize, isize)>,
    /// Per cell row: whether it is among the planted rows (its centre's y in a planted
    /// stretch), where the robot may only face along the rows.
    planted_rows: Vec<bool>,
}

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    #[error("a grid resolution of {resolution_m} m; it must be a positive number of metres")]
    Resolution { resolution_m: f64 },
    #[error(
        "field {field} at {resolution_m} m is {cells} cells, more than the {limit} this planner handles; use a coarser resolution"
    )]
    TooLarge { field: String, resolution_m: f64, cells: u64, limit: u64 },
}

/// Where a grid lies in the field frame: the outer edges of the edge lanes, the x bounds,
/// the lower y bound, and its size in cells.
struct Extent {
    edges_m: (f64, f64),
    x_m: (f64, f64),
    y_lo_m: f64,
    cols: usize,
    rows: usize,
}

/// The most cells a grid may have (three bit layers of 2^31 cells are 768 MiB).
pub const MAX_CELLS: u64 = 1 << 31;

impl Grid {
    /// Whether a grid of `field` for `robot` at `resolution_m` can be built (the cell
    /// count), without building it.
    pub fn fits(field: &Field, robot: &Robot, resolution_m: f64) -> Result<(), GridError> {
        Grid::extent(field, robot, resolution_m).map(|_| ())
    }

    /// The grid's frame.
    fn extent(field: &Field, robot: &Robot, resolution_m: f64) -> Result<Extent, GridError> {
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(GridError::Resolution { resolution_m });
        }
        let spacing_m = field.row_spacing_m();
        let lanes = field.lanes();
        let edges_m = (
            field.lane_x_m(*lanes.start()) - spacing_m / 2.0,
            field.lane_x_m(*lanes.end()) + spacing_m / 2.0,
        );
        let x_m = (edges_m.0 - robot.track_m, edges_m.1 + robot.track_m);
        let (y_lo_m, y_hi_m) = (-field.headland_m(), field.row_length_m() + field.headland_m());
        let cols = ((x_m.1 - x_m.0) / resolution_m).ceil();
        let rows = ((y_hi_m - y_lo_m) / resolution_m).ceil();
        let cells = cols * rows;
        if cells > MAX_CELLS as f64 {
            return Err(GridError::TooLarge {
                field: field.name().to_string(),
                resolution_m,
                cells: cells.min(u64::MAX as f64) as u64,
                limit: MAX_CELLS,
            });
        }
        Ok(Extent { edges_m, x_m, y_lo_m, cols: cols as usize, rows: rows as usize })
    }

    /// Rasterizes `field` for `robot` at `resolution_m`.
    pub fn of(field: &Field, robot: &Robot, resolution_m: f64) -> Result<Grid, GridError> {
        let Extent { edges_m: (edge_lo_m, edge_hi_m), x_m: (x_lo_m, x_hi_m), y_lo_m, cols, rows } =
            Grid::extent(field, robot, resolution_m)?;
        let spacing_m = field.row_spacing_m();
        let n = cols * rows;
        let mut grid = Grid {
            resolution_m,
            x0_m: x_lo_m,
            y0_m: y_lo_m,
            cols,
            rows,
            plants: FixedBitSet::with_capacity(n),
            blocks: FixedBitSet::with_capacity(n),
            // Only a field with obstacles pays for their layer.
            obstacles: FixedBitSet::with_capacity(if field.obstacles().is_empty() { 0 } else { n }),
            obstacle_boxes: Vec::new(),
            planted_rows: vec![false; rows],
        };
        let half_band_m = field.row_width_m() / 2.0;
        let planted = field.planted_stretches();
        for (r, among) in grid.planted_rows.iter_mut().enumerate() {
            let y_m = y_lo_m + (r as f64 + 0.5) * resolution_m;
            *among = planted.iter().any(|&(a, b)| a <= y_m && y_m <= b);
        }
        for row in 1..=field.rows() {
            let x_m = field.row_x_m(row);
            for &(y0, y1) in &planted {
                grid.fill(Layer::Plants, (x_m - half_band_m, x_m + half_band_m), (y0, y1));
            }
        }
        for &(y0, y1) in &planted {
            // Beside the edge lanes, among the rows: no lane for the centre to be in.
            let cell_m = resolution_m / 2.0;
            grid.fill(Layer::Blocks, (x_lo_m, edge_lo_m - cell_m), (y0, y1));
            grid.fill(Layer::Blocks, (edge_hi_m + cell_m, x_hi_m), (y0, y1));
        }
        for b in field.blocked() {
            let x_m = field.lane_x_m(b.lane);
            let corridor =
                (x_m - spacing_m / 2.0 + half_band_m, x_m + spacing_m / 2.0 - half_band_m);
            grid.fill(Layer::Blocks, corridor, (b.from_y_m, b.to_y_m));
            // Where an alley crosses the block, its centre line stays passable, as on the
            // lane graph: the cell row that holds it.
            for a in field.alleys().iter().filter(|a| b.from_y_m < a.y_m && a.y_m < b.to_y_m) {
                grid.clear_row(Layer::Blocks, corridor, a.y_m);
            }
        }
        for o in field.obstacles() {
            grid.fill_polygon(&o.polygon);
        }
        Ok(grid)
    }

    /// Marks every cell whose centre lies inside (or on the edge of) `polygon` in the
    /// obstacles layer, and keeps its bounding box.
    fn fill_polygon(&mut self, polygon: &::geo::Polygon<f64>) {
        use ::geo::{BoundingRect, Intersects};
        let Some(b) = polygon.bounding_rect() else { return };
        let resolution_m = self.resolution_m;
        let col = |x: f64| ((x - self.x0_m) / resolution_m - 0.5).ceil() as isize;
        let row = |y: f64| ((y - self.y0_m) / resolution_m - 0.5).ceil() as isize;
        let (c0, r0) = (col(b.min().x).max(0), row(b.min().y).max(0));
        let (c1, r1) = (
            (col(b.max().x + resolution_m) - 1).min(self.cols as isize - 1),
            (row(b.max().y + resolution_m) - 1).min(self.rows as isize - 1),
        );
        if c0 > c1 || r0 > r1 {
            return;
        }
        for r in r0..=r1 {
            for c in c0..=c1 {
                let (x, y) = self.centre_m(c as usize, r as usize);
                if polygon.intersects(&::geo::Point::new(x, y)) {
                    self.obstacles.insert(r as usize * self.cols + c as usize);
                }
            }
        }
        self.obstacle_boxes.push((c0, r0, c1, r1));
    }

    /// Whether the field has headland obstacles.
    pub fn has_obstacles(&self) -> bool {
        !self.obstacle_boxes.is_empty()
    }

    /// The obstacles' bounding boxes in cells, `(col0, row0, col1, row1)` inclusive.
    pub fn obstacle_boxes(&self) -> &[(isize, isize, isize, isize)] {
        &self.obstacle_boxes
    }

    /// Whether any cell of cell row `row`, columns `c0..=c1`, is occupied in `layer`,
    /// counting only the cells inside the grid.
    pub fn any_in_row(&self, layer: Layer, row: isize, c0: isize, c1: isize) -> bool {
        let (c0, c1) = (c0.max(0), c1.min(self.cols as isize - 1));
        if row < 0 || row as usize >= self.rows || c0 > c1 {
            return false;
        }
        let start = row as usize * self.cols;
        let bits = self.layer(layer);
        let end = (start + c1 as usize + 1).min(bits.len());
        start + (c0 as usize) < end && bits.contains_any_in_range(start + c0 as usize..end)
    }

    /// Whether any cell of cell row `row`, columns `c0..=c1`, is occupied in `layer`, where
    /// every cell outside the grid is.
    pub fn row_occupied(&self, layer: Layer, row: isize, c0: isize, c1: isize) -> bool {
        let outside = row < 0 || row as usize >= self.rows || c0 < 0 || c1 as usize >= self.cols;
        outside || self.any_in_row(layer, row, c0, c1)
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// Columns (along x) and rows (along y).
    pub fn size(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    pub fn cells(&self) -> usize {
        self.cols * self.rows
    }

    /// Bytes the layers take.
    pub fn memory_bytes(&self) -> usize {
        (self.plants.len() + self.blocks.len() + self.obstacles.len()).div_ceil(8)
    }

    /// The field-frame position of cell (0, 0)'s lower left corner.
    pub fn origin_m(&self) -> (f64, f64) {
        (self.x0_m, self.y0_m)
    }

    /// The cell that contains the field-frame point `(x, y)`, if the grid does.
    pub fn cell_at(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let c = ((x_m - self.x0_m) / self.resolution_m).floor();
        let r = ((y_m - self.y0_m) / self.resolution_m).floor();
        let inside = c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64;
        inside.then_some((c as usize, r as usize))
    }

    /// The field-frame centre of a cell.
    pub fn centre_m(&self, col: usize, row: usize) -> (f64, f64) {
        let resolution_m = self.resolution_m;
        (
            self.x0_m + (col as f64 + 0.5) * resolution_m,
            self.y0_m + (row as f64 + 0.5) * resolution_m,
        )
    }

    /// Whether a cell is occupied in `layer`; every cell outside the grid is.
    pub fn occupied(&self, layer: Layer, col: isize, row: isize) -> bool {
        if col < 0 || row < 0 || col as usize >= self.cols || row as usize >= self.rows {
            return true;
        }
        // An empty obstacles layer holds no bits at all.
        self.layer(layer).contains(row as usize * self.cols + col as usize)
    }

    /// Whether any cell row in `from..=to` lies among the planted rows.
    pub fn planted_between(&self, from: isize, to: isize) -> bool {
        let last = self.rows as isize - 1;
        let (from, to) = (from.max(0), to.min(last));
        from <= to && self.planted_rows[from as usize..=to as usize].iter().any(|&p| p)
    }

    /// Occupied cells of a layer.
    pub fn count(&self, layer: Layer) -> usize {
        self.layer(layer).count_ones(..)
    }

    fn layer(&self, layer: Layer) -> &FixedBitSet {
        match layer {
            Layer::Plants => &self.plants,
            Layer::Blocks => &self.blocks,
            Layer::Obstacles => &self.obstacles,
        }
    }

    /// Clears, in the cell row that holds `y`, the cells whose centres lie in `[x0, x1]`.
    fn clear_row(&mut self, layer: Layer, (x0, x1): (f64, f64), y: f64) {
        let (Some((_, row)), Some((c0, c1))) =
            (self.cell_at(x0.max(self.x0_m), y), self.span(x0, x1, self.x0_m, self.cols))
        else {
            return;
        };
        let cols = self.cols;
        self.layer_mut(layer).remove_range(row * cols + c0..row * cols + c1 + 1);
    }

    /// The first and last cell along one axis (cells of `len`, from `origin`) whose centres
    /// lie in `[a, b]`: cell k's centre is at `origin + (k + 0.5) res`.
    fn span(&self, a: f64, b: f64, origin: f64, len: usize) -> Option<(usize, usize)> {
        let resolution_m = self.resolution_m;
        let first = ((a - origin) / resolution_m - 0.5).ceil().max(0.0);
        let last = ((b - origin) / resolution_m - 0.5).floor().min(len as f64 - 1.0);
        (first <= last).then_some((first as usize, last as usize))
    }

    fn layer_mut(&mut self, layer: Layer) -> &mut FixedBitSet {
        match layer {
            Layer::Plants => &mut self.plants,
            Layer::Blocks => &mut self.blocks,
            Layer::Obstacles => &mut self.obstacles,
        }
    }

    /// Marks every cell whose centre lies inside `[x0, x1] x [y0, y1]`.
    fn fill(&mut self, layer: Layer, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) {
        let (Some((c0, c1)), Some((r0, r1))) =
            (self.span(x0, x1, self.x0_m, self.cols), self.span(y0, y1, self.y0_m, self.rows))
        else {
            return;
        };
        let cols = self.cols;
        let bits = self.layer_mut(layer);
        for r in r0..=r1 {
            bits.insert_range(r * cols + c0..r * cols + c1 + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(yaml: &str) -> Field {
        Field::from_yaml_str(yaml, "t").expect("valid field")
    }

    /// 3 rows 1 m apart, 2 m long, 0.2 m bands, 1 m headlands, lanes 1 and 2 only.
    const SMALL: &str = "name: small\nrows: 3\nrow_spacing_m: 1.0\nrow_length_m: 2.0\nouter_lanes: false\nheadland_m: 1.0\nrow_width_m: 0.2\n";

    fn narrow() -> Robot {
        Robot { track_m: 0.5, wheel_width_m: 0.1, ..Robot::AMIGA }
    }

    #[test]
    fn a_small_field_rasterizes_to_the_hand_computed_cells() {
        let g = Grid::of(&field(SMALL), &narrow(), 0.1).expect("grid");
        // x: lanes 1 and 2 at 0.5 and 1.5, their outer edges at 0 and 2, and a 0.5 m track
        // beyond: [-0.5, 2.5] -> 30 columns; y: [-1, 3] -> 40 rows.
        assert_eq!(g.size(), (30, 40));
        assert_eq!(g.origin_m(), (-0.5, -1.0));
        // Row 2 at x = 1.0, band [0.9, 1.1]: the cells centred at 0.95 and 1.05 (columns 14
        // and 15); row 1 at 0: columns 4 and 5; row 3 at 2: columns 24 and 25. Along y the
        // bands run [0, 2]: cell rows 10..=29 (centres -0.95 + 0.1 k).
        for (col, row, plant) in [
            (14, 10, true),
            (15, 29, true),
            (13, 15, false),
            (16, 15, false),
            (14, 9, false),
            (14, 30, false),
            (4, 20, true),
            (6, 20, false),
            (25, 20, true),
        ] {
            assert_eq!(g.occupied(Layer::Plants, col, row), plant, "cell ({col}, {row})");
        }
        assert_eq!(g.count(Layer::Plants), 3 * 2 * 20);
        // Beside the edge lanes among the rows (x < 0 and x > 2): columns 0..=4 and 25..=29.
        assert!(g.occupied(Layer::Blocks, 4, 15) && !g.occupied(Layer::Blocks, 5, 15));
        assert!(g.occupied(Layer::Blocks, 25, 15) && !g.occupied(Layer::Blocks, 24, 15));
        assert!(!g.occupied(Layer::Blocks, 0, 9), "the headland beside them is free");
        assert_eq!(g.count(Layer::Blocks), 2 * 5 * 20);
        assert!(!g.planted_between(0, 9) && g.planted_between(9, 10) && g.planted_between(29, 35));
        assert!(!g.planted_between(30, 39));
        // Outside the grid, everything is occupied.
        assert!(g.occupied(Layer::Plants, -1, 20) && g.occupied(Layer::Blocks, 5, 40));
        assert_eq!(g.cell_at(0.95, 0.05), Some((14, 10)));
        assert_eq!(g.cell_at(2.51, 0.0), None);
        let (cx, cy) = g.centre_m(14, 10);
        assert!((cx - 0.95).abs() < 1e-12 && (cy - 0.05).abs() < 1e-12);
    }

    #[test]
    fn alleys_cut_the_bands_and_blocks_fill_their_corridor() {
        let yaml = format!(
            "{SMALL}alleys:\n  - {{ y_m: 1.0, width_m: 0.4 }}\nblocked:\n  - {{ lane: 2, from_y_m: 0.5, to_y_m: 2.0 }}\n"
        );
        let g = Grid::of(&field(&yaml), &narrow(), 0.1).expect("grid");
        // The alley [0.8, 1.2] leaves cell rows 18..=21 (centres 0.85..1.15) unplanted.
        assert!(g.occupied(Layer::Plants, 14, 17));
        assert!(!g.occupied(Layer::Plants, 14, 18) && !g.occupied(Layer::Plants, 14, 21));
        assert!(g.occupied(Layer::Plants, 14, 22));
        assert_eq!(g.count(Layer::Plants), 3 * 2 * 16);
        assert!(!g.planted_between(18, 21) && g.planted_between(17, 21));
        // Lane 2's corridor between the bands, [1.1, 1.9]: columns 16..=23. Its block
        // [0.5, 2.0]: cell rows 15..=29 but for the alley's centre line y = 1.0, which lies on
        // the edge between rows 19 and 20 and so in row 20.
        assert!(g.occupied(Layer::Blocks, 16, 15) && g.occupied(Layer::Blocks, 23, 29));
        assert!(g.occupied(Layer::Blocks, 16, 18) && g.occupied(Layer::Blocks, 16, 19));
        assert!(!g.occupied(Layer::Blocks, 16, 20) && !g.occupied(Layer::Blocks, 23, 20));
        assert!(!g.occupied(Layer::Blocks, 16, 14) && !g.occupied(Layer::Blocks, 15, 15));
        assert!(!g.occupied(Layer::Blocks, 24, 15));
        // And beside the edge lanes, 10 columns by the 16 planted cell rows.
        assert_eq!(g.count(Layer::Blocks), 8 * (15 - 1) + 10 * 16);
    }

    #[test]
    fn the_grid_reaches_a_track_beyond_the_edge_lanes() {
        // Outer lanes on a narrow spacing: lanes 0..=4 at -0.38..=2.66, their outer edges at
        // -0.76 and 3.04, and the default robot's 1.5 m track beyond: [-2.26, 4.54], 136
        // columns; y in [-6, 16].
        let yaml = "name: n\nrows: 4\nrow_spacing_m: 0.76\nrow_length_m: 10.0\n";
        let g = Grid::of(&field(yaml), &Robot::AMIGA, 0.05).expect("grid");
        assert!((g.origin_m().0 + 2.26).abs() < 1e-12);
        assert_eq!(g.size(), (136, 440));
    }

    #[test]
    fn the_papers_field_at_5_cm_has_about_the_papers_cell_count() {
        let paper = crate::field::resolve("paper-65").expect("shipped");
        let g = Grid::of(&paper, &Robot::AMIGA, DEFAULT_RESOLUTION_M).expect("grid");
        // 152.32 m and a 1.5 m track either side by 219 m: 3107 x 4380 cells, 13.6 M (the
        // paper: 13,220,388), 3.4 MB.
        assert_eq!(g.size(), (3107, 4380));
        assert!(g.memory_bytes() < 4 << 20);
        assert!(matches!(Grid::of(&paper, &Robot::AMIGA, 0.0), Err(GridError::Resolution { .. })));
        assert!(matches!(Grid::of(&paper, &Robot::AMIGA, 0.001), Err(GridError::TooLarge { .. })));
    }

    #[test]
    fn an_obstacle_fills_the_cells_whose_centres_it_covers() {
        // On SMALL at 0.1 m (origin -0.5, -1.0): a rectangle x 0.0..0.3, y -0.8..-0.58 covers
        // the centres x 0.05, 0.15, 0.25 (columns 5..=7) and y -0.75, -0.65 (rows 2 and 3).
        let yaml = format!("{SMALL}obstacles:\n  - {{ x_m: [0.0, 0.3], y_m: [-0.8, -0.58] }}\n");
        let g = Grid::of(&field(&yaml), &narrow(), 0.1).expect("grid");
        assert_eq!(g.count(Layer::Obstacles), 3 * 2);
        for (col, row) in [(5, 2), (7, 3)] {
            assert!(g.occupied(Layer::Obstacles, col, row), "({col}, {row})");
        }
        for (col, row) in [(4, 2), (8, 2), (5, 1), (5, 4)] {
            assert!(!g.occupied(Layer::Obstacles, col, row), "({col}, {row})");
        }
        assert_eq!(g.obstacle_boxes().len(), 1);
        assert!(
            g.any_in_row(Layer::Obstacles, 2, 0, 5) && !g.any_in_row(Layer::Obstacles, 2, 8, 29)
        );
        // A field without obstacles pays nothing for the layer.
        let plain = Grid::of(&field(SMALL), &narrow(), 0.1).expect("grid");
        assert!(!plain.has_obstacles() && plain.memory_bytes() < g.memory_bytes());
    }
}
