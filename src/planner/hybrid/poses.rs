//! A hybrid A* path as poses: densified, checked against the field with the simulator's
//! exact geometry (independent of the grid and its masks), and projected onto the plan
//! contract's legs.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::field::Field;
use crate::planner::plan::{Corner, Plan, PlanBuilder};
use crate::planner::{Heading, LanePose};
use crate::robot::FieldPose;
use crate::robot::Robot;
use crate::robot::clearance;

/// The poses between consecutive waypoints, at most `step_m` apart along a move and one
/// `bin_rad` apart in a turn in place. Each pair of waypoints is a straight move (same yaw),
/// a turn in place (same position) or a constant-curvature arc.
pub fn densify(waypoints: &[FieldPose], step_m: f64, bin_rad: f64) -> Vec<FieldPose> {
    let mut out: Vec<FieldPose> = waypoints.first().copied().into_iter().collect();
    for w in waypoints.windows(2) {
        let (a, b) = (w[0], w[1]);
        let turn_rad = angle(b.yaw_rad - a.yaw_rad);
        let chord_m = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        let n = if chord_m < 1e-9 {
            (turn_rad.abs() / bin_rad).ceil().max(1.0) as usize
        } else {
            (chord_m / step_m).ceil().max(1.0) as usize
        };
        for i in 1..=n {
            let t = i as f64 / n as f64;
            let p = if chord_m < 1e-9 || turn_rad.abs() < 1e-12 {
                FieldPose {
                    x_m: a.x_m + t * (b.x_m - a.x_m),
                    y_m: a.y_m + t * (b.y_m - a.y_m),
                    yaw_rad: a.yaw_rad + t * turn_rad,
                }
            } else {
                // Along the arc: the chord subtends `turn_rad`; the arc's centre lies on the
                // chord's perpendicular bisector.
                let radius_m = chord_m / (2.0 * (turn_rad / 2.0).sin());
                let heading_rad = (b.y_m - a.y_m).atan2(b.x_m - a.x_m) - turn_rad / 2.0;
                let (cx_m, cy_m) =
                    (a.x_m - radius_m * heading_rad.sin(), a.y_m + radius_m * heading_rad.cos());
                let phi_rad = heading_rad - FRAC_PI_2 + t * turn_rad;
                FieldPose {
                    x_m: cx_m + radius_m * phi_rad.cos(),
                    y_m: cy_m + radius_m * phi_rad.sin(),
                    yaw_rad: a.yaw_rad + t * turn_rad,
                }
            };
            out.push(p);
        }
    }
    out
}

/// An angle in (-pi, pi].
fn angle(a: f64) -> f64 {
    let a = a.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// Checks every pose: no wheel on the plants, the whole robot on the field's free area and
/// off the obstacles, and among the rows facing along them (within `heading_tol_rad`). The first bad pose, with why.
pub fn check(
    field: &Field,
    robot: &Robot,
    poses: &[FieldPose],
    heading_tol_rad: f64,
) -> Result<(), String> {
    let length_m = field.row_length_m();
    for (i, &p) in poses.iter().enumerate() {
        let exact = clearance::check(field, robot, p);
        if let Some(row) = exact.violated_row {
            return Err(format!("pose {i} {p:?}: a wheel on row {row}"));
        }
        if !clearance::inside_headland(field, robot, p) {
            return Err(format!("pose {i} {p:?}: off the field's free area"));
        }
        if let Some(o) = clearance::obstacle_hit(field, robot, p) {
            return Err(format!("pose {i} {p:?}: on the headland obstacle `{}`", o.name));
        }
        let among = clearance::footprint(robot, p).iter().any(|c| {
            c.1 > 0.0
                && c.1 < length_m
                && !field.alleys().iter().any(|a| (c.1 - a.y_m).abs() < a.width_m / 2.0)
        });
        let off_rows = angle(p.yaw_rad - FRAC_PI_2).abs().min(angle(p.yaw_rad + FRAC_PI_2).abs());
        if among && off_rows > heading_tol_rad {
            return Err(format!("pose {i} {p:?}: turned between the rows"));
        }
    }
    Ok(())
}

/// The plan contract's legs for a path from `start`: where the path faces along the rows at
/// a lane's centre, it is in that lane; everything between two
/// such stretches is one cross at the row end or alley where the first left off (in an
/// alley, at its centre, where the lane graph changes lanes: the path may have turned
/// anywhere in it). The path ends at the goal's y, `goal_y_m`.
///
/// Where `obstructed(y_m, from, to)` says a headland obstacle is in the way of the plain row
/// switch at row end `y_m`, the cross carries the path's own way instead, as corners: the
/// places where it turned in place, and the yaw it turned to. (A path that arcs there has no
/// such form; its cross stays plain, and the validator refuses it.)
pub fn project(
    field: &Field,
    start: LanePose,
    poses: &[FieldPose],
    goal_y_m: f64,
    obstructed: impl Fn(f64, u32, u32) -> bool,
) -> Plan {
    let spacing_m = field.row_spacing_m();
    let length_m = field.row_length_m();
    let lanes = field.lanes();
    let mut plan = PlanBuilder::new(start, spacing_m);
    // The last pose in the current lane.
    let mut left_at = 0;
    for (i, p) in poses.iter().enumerate() {
        let along =
            angle(p.yaw_rad - FRAC_PI_2).abs() < 1e-6 || angle(p.yaw_rad + FRAC_PI_2).abs() < 1e-6;
        let j = (p.x_m / spacing_m + 0.5).round();
        if !along || j < f64::from(*lanes.start()) || j > f64::from(*lanes.end()) {
            continue;
        }
        let lane = j as u32;
        // The search enters and leaves the rows on lane centres only; an off-centre pose
        // facing along them on the headland is part of a row switch.
        if (p.x_m - field.lane_x_m(lane)).abs() > 1e-6 {
            continue;
        }
        let heading = if p.yaw_rad.sin() > 0.0 { Heading::Up } else { Heading::Down };
        if (lane, heading) != (plan.lane(), plan.heading()) {
            let y_m = plan.y();
            if let Some(a) = field.alleys().iter().find(|a| (y_m - a.y_m).abs() < a.width_m / 2.0) {
                plan.drive(a.y_m);
            }
            let y_m = plan.y();
            let at_end = y_m == 0.0 || y_m == length_m;
            let via = if at_end && obstructed(y_m, plan.lane(), lane) {
                corners(&poses[left_at..=i]).unwrap_or_default()
            } else {
                Vec::new()
            };
            plan.cross_via(lane, heading, via);
        }
        left_at = i;
        plan.drive(p.y_m.clamp(0.0, length_m));
    }
    plan.drive(goal_y_m);
    plan.finish()
}

/// The corners of a path made of straight moves and turns in place: each place it turns,
/// with the yaw it turns to. `None` if it moves other than straight along its yaw.
fn corners(poses: &[FieldPose]) -> Option<Vec<Corner>> {
    let mut out: Vec<Corner> = Vec::new();
    for w in poses.windows(2) {
        let (a, b) = (w[0], w[1]);
        let moved_m = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
        let turned_rad = angle(b.yaw_rad - a.yaw_rad).abs();
        if moved_m < 1e-9 {
            if turned_rad < 1e-9 {
                continue;
            }
            // Along the rows exactly, as the lanes need.
            let mut yaw_deg = angle(b.yaw_rad).to_degrees();
            for along in [90.0, -90.0] {
                if (yaw_deg - along).abs() < 1e-6 {
                    yaw_deg = along;
                }
            }
            let corner = Corner { x_m: a.x_m, y_m: a.y_m, yaw_deg };
            match out.last_mut() {
                Some(c) if c.x_m == a.x_m && c.y_m == a.y_m => c.yaw_deg = yaw_deg,
                _ => out.push(corner),
            }
        } else if turned_rad > 1e-9 {
            return None;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn densified_arcs_stay_on_their_circle() {
        let a = FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad: 0.0 };
        // A quarter circle of radius 1 to the left.
        let b = FieldPose { x_m: 1.0, y_m: 1.0, yaw_rad: FRAC_PI_2 };
        let poses = densify(&[a, b], 0.1, 0.1);
        assert!(poses.len() > 10);
        for p in &poses {
            assert!(((p.x_m).hypot(p.y_m - 1.0) - 1.0).abs() < 1e-9, "{p:?}");
        }
        let last = poses.last().expect("poses");
        assert!((last.x_m - 1.0).abs() < 1e-9 && (last.yaw_rad - FRAC_PI_2).abs() < 1e-9);
        // A turn in place: one pose a bin.
        let spin = densify(&[a, FieldPose { yaw_rad: 0.5, ..a }], 0.1, 0.1);
        assert_eq!(spin.len(), 1 + 5);
    }

    #[test]
    fn the_check_finds_wheels_on_plants_and_turns_between_rows() {
        let field = crate::field::resolve("paper-65").expect("shipped");
        let robot = Robot::AMIGA;
        let x_m = field.lane_x_m(10);
        let up = FieldPose { x_m, y_m: 50.0, yaw_rad: FRAC_PI_2 };
        assert_eq!(check(&field, &robot, &[up], 0.01), Ok(()));
        let on_row = FieldPose { x_m: field.row_x_m(10) + 0.75, ..up };
        assert!(check(&field, &robot, &[up, on_row], 0.01).unwrap_err().contains("pose 1"));
        let turned = FieldPose { yaw_rad: 0.3, ..up };
        assert!(check(&field, &robot, &[turned], 0.01).unwrap_err().contains("between the rows"));
        let headland = FieldPose { y_m: -3.0, yaw_rad: 0.3, ..up };
        assert_eq!(check(&field, &robot, &[headland], 0.01), Ok(()));
    }
}
