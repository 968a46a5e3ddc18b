//! Crop safety: the robot's wheel footprints against the rows' plant bands, and its whole
//! footprint against the headland obstacles.
//!
//! Each side's wheels are one strip `wheel_width_m` wide and `length_m` long, centred
//! `track_m / 2` to the left and right of the robot's centreline. A row's plant band is
//! `row_width_m` wide, centred on the row, from y = 0 to y = L except in the alleys. While any
//! corner of the robot lies between the row ends, no wheel strip may overlap a band.

use crate::field::{Field, Obstacle};
use crate::robot::FieldPose;
use crate::robot::Robot;

/// Corners of a rectangle in the field frame.
type Quad = [(f64, f64); 4];

/// The two wheel strips of the robot at `pose`.
pub fn wheel_strips(robot: &Robot, pose: FieldPose) -> [Quad; 2] {
    let (c, s) = (pose.yaw_rad.cos(), pose.yaw_rad.sin());
    let half_len = robot.length_m / 2.0;
    let half_w = robot.wheel_width_m / 2.0;
    let strip = |side: f64| {
        let offset = side * robot.track_m / 2.0;
        let corner = |along: f64, across: f64| {
            let lateral = offset + across;
            (pose.x_m + along * c - lateral * s, pose.y_m + along * s + lateral * c)
        };
        [
            corner(half_len, -half_w),
            corner(half_len, half_w),
            corner(-half_len, half_w),
            corner(-half_len, -half_w),
        ]
    };
    [strip(1.0), strip(-1.0)]
}

/// The corners of the whole footprint (track plus a wheel width, by the length).
pub fn footprint(robot: &Robot, pose: FieldPose) -> Quad {
    let [left, right] = wheel_strips(robot, pose);
    [left[1], left[2], right[3], right[0]]
}

/// Whether a convex quad overlaps the axis-aligned box `[x0, x1] x [y0, y1]` (separating
/// axis test over the box's two axes and the quad's two edge normals).
fn overlaps(quad: &Quad, x0: f64, x1: f64, y0: f64, y1: f64) -> bool {
    let (qx0, qx1) = extent(quad.iter().map(|p| p.0));
    let (qy0, qy1) = extent(quad.iter().map(|p| p.1));
    if qx1 <= x0 || qx0 >= x1 || qy1 <= y0 || qy0 >= y1 {
        return false;
    }
    let boxc = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    for e in 0..2 {
        let (a, b) = (quad[e], quad[e + 1]);
        let normal = (-(b.1 - a.1), b.0 - a.0);
        let project = |p: &(f64, f64)| p.0 * normal.0 + p.1 * normal.1;
        let (q0, q1) = extent(quad.iter().map(project));
        let (r0, r1) = extent(boxc.iter().map(project));
        if q1 <= r0 || r1 <= q0 {
            return false;
        }
    }
    true
}

fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// The result of checking one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// The first row whose plants a wheel touches, if any.
    pub violated_row: Option<u32>,
    /// The smallest gap between a wheel strip and a plant band beside it, while among the
    /// rows; `None` on the headland.
    pub clearance_m: Option<f64>,
}

/// Checks the robot at `pose` against the field's plant bands.
pub fn check(field: &Field, robot: &Robot, pose: FieldPose) -> Check {
    let length = field.row_length_m();
    let among_rows = footprint(robot, pose).iter().any(|p| p.1 > 0.0 && p.1 < length);
    if !among_rows {
        return Check { violated_row: None, clearance_m: None };
    }
    let s = field.row_spacing_m();
    let half_band = field.row_width_m() / 2.0;
    let stretches = field.planted_stretches();
    let mut violated_row = None;
    let mut clearance = f64::INFINITY;
    for strip in wheel_strips(robot, pose) {
        let (x0, x1) = extent(strip.iter().map(|p| p.0));
        let (y0, y1) = extent(strip.iter().map(|p| p.1));
        // Rows near the strip: its x extent widened by a spacing on each side.
        let first = ((x0 - s) / s).floor().max(0.0) as u32 + 1;
        let last = (((x1 + s) / s).ceil().max(0.0) as u32 + 1).min(field.rows());
        for row in first..=last {
            let rx = field.row_x_m(row);
            for &(a, b) in &stretches {
                if y1 <= a || y0 >= b {
                    continue;
                }
                let gap = (rx - half_band - x1).max(x0 - (rx + half_band));
                clearance = clearance.min(gap.max(0.0));
                if violated_row.is_none() && overlaps(&strip, rx - half_band, rx + half_band, a, b)
                {
                    violated_row = Some(row);
                }
            }
        }
    }
    Check { violated_row, clearance_m: clearance.is_finite().then_some(clearance) }
}

/// The first headland obstacle the robot's footprint at `pose` overlaps (touching counts).
pub fn obstacle_hit<'f>(field: &'f Field, robot: &Robot, pose: FieldPose) -> Option<&'f Obstacle> {
    use ::geo::Intersects;
    if field.obstacles().is_empty() {
        return None;
    }
    let quad = footprint(robot, pose);
    let (x0, x1) = extent(quad.iter().map(|p| p.0));
    let (y0, y1) = extent(quad.iter().map(|p| p.1));
    let polygon = ::geo::Polygon::new(::geo::LineString::from(quad.to_vec()), Vec::new());
    field.obstacles().iter().find(|o| {
        let ((ox0, oy0), (ox1, oy1)) = o.bounds();
        ox0 <= x1 && ox1 >= x0 && oy0 <= y1 && oy1 >= y0 && o.polygon.intersects(&polygon)
    })
}

/// Whether the whole footprint stays on the field's free area: between the outer edges of
/// the outermost lanes and within the headlands.
pub fn inside_headland(field: &Field, robot: &Robot, pose: FieldPose) -> bool {
    let lanes = field.lanes();
    let s = field.row_spacing_m();
    let (xmin, xmax) =
        (field.lane_x_m(*lanes.start()) - s / 2.0, field.lane_x_m(*lanes.end()) + s / 2.0);
    let (ymin, ymax) = (-field.headland_m(), field.row_length_m() + field.headland_m());
    footprint(robot, pose).iter().all(|&(x, y)| {
        x >= xmin - robot.track_m && x <= xmax + robot.track_m && y >= ymin && y <= ymax
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn paper() -> Field {
        Field::from_yaml_str(crate::field::builtin::yaml("paper-65").expect("shipped"), "paper-65")
            .expect("valid")
    }

    #[test]
    fn the_default_robot_fits_a_paper_lane() {
        let field = paper();
        let robot = Robot::AMIGA;
        let pose = FieldPose { x_m: field.lane_x_m(10), y_m: 100.0, yaw_rad: FRAC_PI_2 };
        let c = check(&field, &robot, pose);
        assert_eq!(c.violated_row, None);
        // Wheels at lane centre +-0.75 m, rows at +-1.19 m: 0.44 - 0.075 - 0.075 = 0.29 m.
        assert!((c.clearance_m.expect("among rows") - 0.29).abs() < 1e-9);
    }

    #[test]
    fn a_too_wide_robot_runs_over_the_row_beside_it() {
        let field = paper();
        let robot = Robot { track_m: 2.38, ..Robot::AMIGA };
        let pose = FieldPose { x_m: field.lane_x_m(10), y_m: 100.0, yaw_rad: FRAC_PI_2 };
        let c = check(&field, &robot, pose);
        // Facing up, the left wheels run on row 10, the right on row 11; left is found first.
        assert_eq!(c.violated_row, Some(10));
        assert_eq!(c.clearance_m, Some(0.0));
    }

    #[test]
    fn the_headland_is_free() {
        let field = paper();
        let robot = Robot { track_m: 2.38, ..Robot::AMIGA };
        let pose = FieldPose { x_m: 13.0, y_m: -2.0, yaw_rad: 0.0 };
        assert_eq!(check(&field, &robot, pose), Check { violated_row: None, clearance_m: None });
        assert!(inside_headland(&field, &robot, pose));
        assert!(!inside_headland(&field, &robot, FieldPose { y_m: -7.0, ..pose }));
    }
}
