//! The field: straight parallel crop rows in a local frame, the lanes between them, the
//! headlands beyond both row ends, cross-alleys and blocked lane segments.
//!
//! Frame (`field` frame): rows run along +y from `y = 0` (bottom row end) to `y = L` (top row
//! end). Row `k` (1..=N) lies at `x = (k-1)·s`; lane `j` (the corridor between rows `j` and
//! `j+1`) lies at `x = (j-0.5)·s`. Lanes 0 and N (outside the edge rows) exist only with
//! `outer_lanes: true`.
//!
//! A field file is read in two steps, as ripgrep keeps raw flags apart from validated ones:
//! [`raw::RawField`] is exactly what serde reads from YAML (unknown keys rejected), and
//! [`Field::from_raw`] checks it into a [`Field`] whose invariants every later stage relies on.

mod check;
pub mod crs;
mod field_error;
pub mod geo;
pub mod limits;
mod obstacle;
mod polygon;
pub(crate) mod proj_log;
mod raw;
mod resolve;

use std::ops::RangeInclusive;
use std::path::Path;

use crate::input::ReadError;

pub use field_error::{FieldError, FieldErrorKind, number};
pub use geo::{Geo, GeoError, GeoReference};
pub use obstacle::Obstacle;
pub use raw::{RawAlley, RawBlock, RawField, RawObstacle, RawOrigin};
pub use resolve::{builtin, resolve};

/// A cross-alley: a gap through all rows centred at `y_m`, `width_m` wide, where the robot may
/// move across lanes and turn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alley {
    pub y_m: f64,
    pub width_m: f64,
}

/// A stretch `[from_y_m, to_y_m]` of one lane that must not be driven. The robot may stand at
/// either end of it, but no drive may overlap its interior.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    pub lane: u32,
    pub from_y_m: f64,
    pub to_y_m: f64,
}

/// A validated field. Invariants (checked by [`Field::from_raw`]):
/// - `rows >= 1`, `row_spacing_m > 0`, `row_length_m > 0`, all finite;
/// - at least one lane exists;
/// - alleys lie strictly inside `(0, L)`, do not overlap, and are sorted by `y_m`;
/// - blocks name existing lanes, satisfy `0 <= from < to <= L`, and are sorted by
///   `(lane, from_y_m)`;
/// - obstacles are simple polygons of positive area, each wholly on one headland (`y <= 0` or
///   `y >= L`) and reaching into it (within `headland_m` of the row end).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    name: String,
    rows: u32,
    row_spacing_m: f64,
    row_length_m: f64,
    outer_lanes: bool,
    alleys: Vec<Alley>,
    blocked: Vec<Block>,
    /// Every y where lanes may be changed: 0, each alley centre, L; ascending.
    crossings_y_m: Vec<f64>,
    headland_m: f64,
    row_width_m: f64,
    geo: Option<GeoReference>,
    obstacles: Vec<Obstacle>,
}

/// Field files larger than this are refused, before they are parsed.
pub const MAX_FIELD_BYTES: u64 = crate::input::MAX_FILE_BYTES;

/// The free headland beyond each row end when the field file does not say.
pub const DEFAULT_HEADLAND_M: f64 = 6.0;
/// The plant band's width when the field file does not say.
pub const DEFAULT_ROW_WIDTH_M: f64 = 0.15;

impl Field {
    /// Reads and validates a field file of at most [`MAX_FIELD_BYTES`].
    pub fn load(path: &Path) -> Result<Field, FieldError> {
        let origin = path.display().to_string();
        let text = crate::input::read_text(path, MAX_FIELD_BYTES).map_err(|e| match e {
            ReadError::Io(source) => FieldError::io(&origin, source),
            ReadError::TooLarge { limit_bytes } => FieldError::too_large(&origin, limit_bytes),
        })?;
        // A file not named as YAML that does not read as a field is not quoted in the error:
        // a mission may name any file, `../../etc/passwd` too.
        let named_yaml = path.extension().is_some_and(|e| e == "yaml" || e == "yml");
        Field::parse(&text, &origin, named_yaml)
    }

    /// Parses and validates field YAML; `origin` names the file in errors. Every independent
    /// problem of the file is reported (the first error carries the others).
    pub fn from_yaml_str(text: &str, origin: &str) -> Result<Field, FieldError> {
        Field::parse(text, origin, true)
    }

    /// Parses field YAML; `quote` allows errors to show the text (YAML syntax errors).
    fn parse(text: &str, origin: &str, quote: bool) -> Result<Field, FieldError> {
        // A BOM and CR-only line endings, as in missions.
        let text = limits::normalize(text.to_string());
        let text = text.as_str();
        // Before libyaml, whose time grows with the square of the nesting.
        if let Some(at) = crate::input::yaml_too_deep(text, crate::input::MAX_YAML_DEPTH) {
            return Err(FieldError::too_deep(origin, text, at, crate::input::MAX_YAML_DEPTH));
        }
        // YAML that is not a mapping is not a field file: said without quoting it.
        let value: serde_yaml::Value = match serde_yaml::from_str(text) {
            Ok(value) => value,
            Err(e) if quote => {
                // Read as a field, serde_yaml places a syntax error where it starts (`[3` at
                // 2:7), not where the text ends.
                let e = serde_yaml::from_str::<RawField>(text).err().unwrap_or(e);
                return Err(FieldError::yaml(origin, text, &e));
            }
            Err(_) => return Err(FieldError::not_a_field_file(origin)),
        };
        let Some(map) = value.as_mapping() else {
            return Err(FieldError::not_a_field_file(origin));
        };
        let key_errors = raw::key_errors(map);
        if !key_errors.is_empty() {
            return Err(FieldError::invalid_all(origin, text, key_errors));
        }
        let raw: RawField =
            serde_yaml::from_str(text).map_err(|e| FieldError::yaml(origin, text, &e))?;
        Field::check(raw).map_err(|kinds| FieldError::invalid_all(origin, text, kinds))
    }

    /// Checks a raw field into a [`Field`]; the first problem, if any.
    pub fn from_raw(raw: RawField) -> Result<Field, FieldErrorKind> {
        Field::check(raw).map_err(|mut kinds| kinds.swap_remove(0))
    }

    /// What in this field looks like a value in the wrong unit (warnings, not errors).
    pub fn unit_warnings(&self) -> Vec<String> {
        limits::unit_warnings(self.row_spacing_m, self.row_length_m)
    }

    /// The headland obstacles, as the file lists them.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// This field with more blocked stretches (valid ones: on existing lanes, inside the
    /// rows, not empty), for planners that see an obstacle as a block.
    pub(crate) fn with_blocks(&self, extra: impl IntoIterator<Item = Block>) -> Field {
        let mut blocked = self.blocked.clone();
        blocked.extend(extra);
        blocked.sort_by(|a, b| a.lane.cmp(&b.lane).then(a.from_y_m.total_cmp(&b.from_y_m)));
        Field { blocked, ..self.clone() }
    }

    /// This field with its headlands cleared of obstacles.
    pub fn without_obstacles(&self) -> Field {
        Field { obstacles: Vec::new(), ..self.clone() }
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn rows(&self) -> u32 {
        self.rows
    }
    pub fn row_spacing_m(&self) -> f64 {
        self.row_spacing_m
    }
    pub fn row_length_m(&self) -> f64 {
        self.row_length_m
    }
    pub fn outer_lanes(&self) -> bool {
        self.outer_lanes
    }
    /// Alleys, ascending by `y_m`.
    pub fn alleys(&self) -> &[Alley] {
        &self.alleys
    }
    /// How far the free headland reaches beyond each row end.
    pub fn headland_m(&self) -> f64 {
        self.headland_m
    }

    /// Width of a row's plant band, centred on the row.
    pub fn row_width_m(&self) -> f64 {
        self.row_width_m
    }

    /// Where the field lies on the earth, if its file says.
    pub fn geo(&self) -> Option<&GeoReference> {
        self.geo.as_ref()
    }

    /// Blocked segments, ascending by `(lane, from_y_m)`.
    pub fn blocked(&self) -> &[Block] {
        &self.blocked
    }

    /// The lanes that exist: `1..=N-1`, or `0..=N` with outer lanes.
    pub fn lanes(&self) -> RangeInclusive<u32> {
        let (first, last) = lane_bounds(self.rows, self.outer_lanes);
        first..=last
    }

    pub fn lane_count(&self) -> u32 {
        let lanes = self.lanes();
        lanes.end() - lanes.start() + 1
    }

    pub fn has_lane(&self, lane: u32) -> bool {
        self.lanes().contains(&lane)
    }

    pub fn has_row(&self, row: u32) -> bool {
        (1..=self.rows).contains(&row)
    }

    /// x of lane `j`'s centreline in the field frame.
    pub fn lane_x_m(&self, lane: u32) -> f64 {
        (f64::from(lane) - 0.5) * self.row_spacing_m
    }

    /// x of row `k` in the field frame.
    pub fn row_x_m(&self, row: u32) -> f64 {
        f64::from(row - 1) * self.row_spacing_m
    }

    /// Every y at which the robot may change lane or heading (row ends and alley centres),
    /// ascending. Always starts with 0 and ends with L.
    pub fn crossings_y_m(&self) -> &[f64] {
        &self.crossings_y_m
    }

    /// The planted stretches of every row, `[from, to]` ascending: `[0, L]` without the
    /// alleys.
    pub fn planted_stretches(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.alleys.len() + 1);
        let mut from = 0.0;
        for a in &self.alleys {
            out.push((from, a.y_m - a.width_m / 2.0));
            from = a.y_m + a.width_m / 2.0;
        }
        out.push((from, self.row_length_m));
        out
    }

    /// The blocks of one lane, ascending by `from_y_m`.
    pub fn blocks_in_lane(&self, lane: u32) -> &[Block] {
        let lo = self.blocked.partition_point(|b| b.lane < lane);
        let hi = self.blocked.partition_point(|b| b.lane <= lane);
        &self.blocked[lo..hi]
    }

    /// Whether driving lane `lane` between `y0` and `y1` (either order) would overlap the
    /// interior of a blocked segment. Not moving (`y0 == y1`) drives nothing.
    pub fn drive_blocked(&self, lane: u32, y0: f64, y1: f64) -> bool {
        let (lo, hi) = if y0 <= y1 { (y0, y1) } else { (y1, y0) };
        lo < hi && self.blocks_in_lane(lane).iter().any(|b| lo < b.to_y_m && hi > b.from_y_m)
    }

    /// The block that forbids standing at `(lane, y)`: one whose interior contains `y`,
    /// unless `y` is an alley centre, where the alley crosses the block and stays passable.
    pub fn block_at(&self, lane: u32, y: f64) -> Option<&Block> {
        self.blocks_in_lane(lane)
            .iter()
            .find(|b| b.from_y_m < y && y < b.to_y_m)
            .filter(|_| !self.alleys.iter().any(|a| a.y_m == y))
    }
}

fn lane_bounds(rows: u32, outer_lanes: bool) -> (u32, u32) {
    if outer_lanes { (0, rows) } else { (1, rows - 1) }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn field(yaml: &str) -> Result<Field, FieldErrorKind> {
        Field::from_yaml_str(yaml, "test.yaml").map_err(|e| e.kind)
    }

    pub(super) const BASE: &str = "name: t\nrows: 5\nrow_spacing_m: 1.0\nrow_length_m: 10.0\n";

    #[test]
    fn lanes_follow_outer_lanes() {
        let f = field(BASE).unwrap();
        assert_eq!(f.lanes(), 0..=5);
        let f = field(&format!("{BASE}outer_lanes: false\n")).unwrap();
        assert_eq!(f.lanes(), 1..=4);
        assert_eq!(f.lane_x_m(1), 0.5);
        assert_eq!(f.row_x_m(1), 0.0);
    }

    #[test]
    fn crossings_are_row_ends_and_alley_centres() {
        let f = field(&format!(
            "{BASE}alleys: [{{y_m: 7.0, width_m: 1.0}}, {{y_m: 3.0, width_m: 1.0}}]\n"
        ))
        .unwrap();
        assert_eq!(f.crossings_y_m(), &[0.0, 3.0, 7.0, 10.0]);
    }

    #[test]
    fn blocks_forbid_their_interior_only() {
        let f =
            field(&format!("{BASE}blocked: [{{lane: 2, from_y_m: 4.0, to_y_m: 6.0}}]\n")).unwrap();
        assert!(f.drive_blocked(2, 0.0, 10.0));
        assert!(f.drive_blocked(2, 5.0, 5.5));
        assert!(!f.drive_blocked(2, 0.0, 4.0));
        assert!(!f.drive_blocked(2, 6.0, 10.0));
        assert!(!f.drive_blocked(3, 0.0, 10.0));
        assert!(f.block_at(2, 5.0).is_some());
        assert!(f.block_at(2, 4.0).is_none());
        // Where an alley crosses a block, the alley centre stays passable.
        let f = field(&format!(
            "{BASE}alleys: [{{y_m: 5.0, width_m: 1.0}}]\nblocked: [{{lane: 2, from_y_m: 4.0, to_y_m: 6.0}}]\n"
        ))
        .unwrap();
        assert!(f.block_at(2, 5.0).is_none());
        assert!(f.block_at(2, 5.2).is_some());
        assert!(f.drive_blocked(2, 5.0, 5.2));
    }

    #[test]
    fn bad_values_name_the_problem() {
        assert!(matches!(
            field("name: t\nrows: 0\nrow_spacing_m: 1\nrow_length_m: 1\n"),
            Err(FieldErrorKind::NoRows { rows: 0 })
        ));
        assert!(matches!(
            field("name: t\nrows: 2\nrow_spacing_m: -1\nrow_length_m: 1\n"),
            Err(FieldErrorKind::OutOfRange { key, .. }) if key == "row_spacing_m"
        ));
        assert!(matches!(
            field("name: t\nrows: 1\nrow_spacing_m: 1\nrow_length_m: 1\nouter_lanes: false\n"),
            Err(FieldErrorKind::NoLanes)
        ));
        assert!(matches!(
            field(&format!("{BASE}alleys: [{{y_m: 10.0, width_m: 1.0}}]\n")),
            Err(FieldErrorKind::AlleyOutside { index: 0, .. })
        ));
        assert!(matches!(
            field(&format!(
                "{BASE}alleys: [{{y_m: 5.0, width_m: 2.0}}, {{y_m: 5.5, width_m: 1.0}}]\n"
            )),
            Err(FieldErrorKind::AlleysOverlap { first: 0, second: 1 })
        ));
        assert!(matches!(
            field(&format!("{BASE}blocked: [{{lane: 6, from_y_m: 1.0, to_y_m: 2.0}}]\n")),
            Err(FieldErrorKind::BlockLane { index: 0, lane: 6, .. })
        ));
        assert!(matches!(
            field(&format!("{BASE}blocked: [{{lane: 1, from_y_m: 1.0, to_y_m: 11.0}}]\n")),
            Err(FieldErrorKind::BlockOutside { index: 0, .. })
        ));
        assert!(matches!(
            field(&format!("{BASE}blocked: [{{lane: 1, from_y_m: 3.0, to_y_m: 3.0}}]\n")),
            Err(FieldErrorKind::BlockEmpty { index: 0, .. })
        ));
        assert!(matches!(
            field(&format!("{BASE}colour: green\n")),
            Err(FieldErrorKind::UnknownKey { .. })
        ));
    }
}
