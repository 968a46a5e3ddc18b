//! The independent plan validator.
//!
//! Replays a plan's legs from the query's start against the field's rules, recomputes its
//! length and checks the goal condition. It shares no code with the planners (not even the
//! field's block helpers), so a planner bug cannot hide behind a validator bug of the same
//! origin.
//!
//! A row switch at a row end is the runner's manoeuvre (exit until the footprint is past the
//! row end by the headland margin, turn in place, drive along the headland, turn, enter): it
//! must not overlap a headland obstacle anywhere in the rectangle it sweeps, from the row end
//! to twice the turn radius plus the margin beyond it, over the lanes it joins widened by the
//! turn radius.

use ::geo::{Area, BooleanOps, Rect};

use super::{Destination, Heading, Leg, Plan, Pose, Query};
use crate::control::ControlConfig;
use crate::field::Field;
use crate::mission::Robot;

/// Positions closer than this are the same position.
const EPS_M: f64 = 1e-9;
/// A reported length may differ from the replayed one by this much.
const LENGTH_EPS_M: f64 = 1e-6;

/// Whether `a` and `b` are within `eps`; false when either is NaN.
fn near(a: f64, b: f64, eps: f64) -> bool {
    (a - b).abs() <= eps
}

/// What is wrong with a plan, and at which leg (`None`: the plan as a whole).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{what}", leg.map(|i| format!("leg {i}: ")).unwrap_or_default())]
pub struct Violation {
    pub leg: Option<usize>,
    pub what: String,
}

/// Replays `plan` for `query` on `field`. Returns the replayed length in metres.
pub fn validate(field: &Field, query: &Query, plan: &Plan) -> Result<f64, Violation> {
    validate_to(field, query.start, query.destination(), plan)
}

/// Replays `plan` from `start` to `dest` on `field` for the default robot. Returns the
/// replayed length in metres.
pub fn validate_to(
    field: &Field,
    start: Pose,
    dest: Destination,
    plan: &Plan,
) -> Result<f64, Violation> {
    validate_for(field, &Robot::default(), start, dest, plan)
}

/// The headland obstacle a row switch at `y` between lanes `a` and `b` would run into.
fn obstructed_by<'f>(field: &'f Field, robot: &Robot, y: f64, a: u32, b: u32) -> Option<&'f str> {
    let r = robot.turn_radius_m();
    let depth = 2.0 * r + ControlConfig::default().headland_margin_m;
    let (xa, xb) = (field.lane_x_m(a), field.lane_x_m(b));
    let (y0, y1) = if y <= EPS_M { (-depth, 0.0) } else { (y, y + depth) };
    let swept = Rect::new((xa.min(xb) - r, y0), (xa.max(xb) + r, y1)).to_polygon();
    field
        .obstacles()
        .iter()
        .find(|o| o.polygon.intersection(&swept).unsigned_area() > 1e-12)
        .map(|o| o.name.as_str())
}

/// Replays `plan` from `start` to `dest` on `field` for `robot`, whose size decides which row
/// switches the headland obstacles obstruct. Returns the replayed length in metres.
pub fn validate_for(
    field: &Field,
    robot: &Robot,
    start: Pose,
    dest: Destination,
    plan: &Plan,
) -> Result<f64, Violation> {
    let fail = |leg: Option<usize>, what: String| Err(Violation { leg, what });
    let length = field.row_length_m();
    let spacing = field.row_spacing_m();
    let (mut lane, mut y, mut heading) = (start.lane, start.y, start.heading);
    if !field.has_lane(lane) || !(0.0..=length).contains(&y) {
        return fail(None, format!("the start (lane {lane}, y {y}) is not on the field"));
    }
    let mut driven = 0.0;
    for (i, leg) in plan.legs.iter().enumerate() {
        let at = Some(i);
        match *leg {
            Leg::Drive { lane: l, from_y, to_y, heading: h } => {
                if l != lane {
                    return fail(at, format!("drives lane {l} but the robot is in lane {lane}"));
                }
                if !near(from_y, y, EPS_M) {
                    return fail(at, format!("starts at y {from_y} but the robot is at y {y}"));
                }
                if h != heading {
                    return fail(at, format!("turns inside lane {l} (from {heading:?} to {h:?})"));
                }
                if !(to_y.is_finite() && (-EPS_M..=length + EPS_M).contains(&to_y)) {
                    return fail(at, format!("drives to y {to_y}, outside the rows [0, {length}]"));
                }
                let (lo, hi) = (from_y.min(to_y), from_y.max(to_y));
                if let Some(b) = field
                    .blocked()
                    .iter()
                    .find(|b| b.lane == l && lo < b.to_y_m - EPS_M && hi > b.from_y_m + EPS_M)
                {
                    return fail(
                        at,
                        format!(
                            "drives through the blocked segment {}..{} of lane {l}",
                            b.from_y_m, b.to_y_m
                        ),
                    );
                }
                driven += (to_y - from_y).abs();
                y = to_y;
            }
            Leg::Cross { y: cy, from_lane, to_lane, heading: h } => {
                if from_lane != lane {
                    return fail(
                        at,
                        format!("crosses from lane {from_lane} but the robot is in lane {lane}"),
                    );
                }
                if !near(cy, y, EPS_M) {
                    return fail(at, format!("crosses at y {cy} but the robot is at y {y}"));
                }
                let at_crossing = cy.abs() <= EPS_M
                    || (cy - length).abs() <= EPS_M
                    || field.alleys().iter().any(|a| (cy - a.y_m).abs() <= EPS_M);
                if !at_crossing {
                    return fail(
                        at,
                        format!(
                            "changes lane or heading at y {cy}, which is neither a row end nor an alley centre"
                        ),
                    );
                }
                if !field.has_lane(to_lane) {
                    return fail(at, format!("crosses to lane {to_lane}, which does not exist"));
                }
                let at_row_end = cy.abs() <= EPS_M || (cy - length).abs() <= EPS_M;
                if at_row_end
                    && !field.obstacles().is_empty()
                    && let Some(name) = obstructed_by(field, robot, cy, from_lane, to_lane)
                {
                    return fail(
                        at,
                        format!(
                            "the row switch at y {cy} from lane {from_lane} to lane {to_lane} runs into the headland obstacle `{name}`"
                        ),
                    );
                }
                driven += f64::from(from_lane.abs_diff(to_lane)) * spacing;
                lane = to_lane;
                heading = h;
            }
        }
    }
    let goal_y = match dest {
        Destination::Sample(goal) => goal.y,
        Destination::Pose(pose) => pose.y,
    };
    if !near(y, goal_y, EPS_M) {
        return fail(None, format!("ends at y {y}, not at the destination's y {goal_y}"));
    }
    match dest {
        Destination::Sample(goal) => {
            let arm_row = match heading {
                Heading::Up => lane,
                Heading::Down => lane + 1,
            };
            if arm_row != goal.row {
                return fail(
                    None,
                    format!(
                        "ends in lane {lane} facing {heading:?}: the arm reaches row {arm_row}, not row {}",
                        goal.row
                    ),
                );
            }
        }
        Destination::Pose(pose) => {
            if (lane, heading) != (pose.lane, pose.heading) {
                return fail(
                    None,
                    format!(
                        "ends in lane {lane} facing {heading:?}, not in lane {} facing {:?}",
                        pose.lane, pose.heading
                    ),
                );
            }
        }
    }
    if !near(plan.length_m, driven, LENGTH_EPS_M) {
        return fail(None, format!("reports length {} m but drives {driven} m", plan.length_m));
    }
    Ok(driven)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::Goal;
    use crate::planner::Heading::{Down, Up};

    fn field() -> Field {
        Field::from_yaml_str(
            "name: t\nrows: 4\nrow_spacing_m: 2\nrow_length_m: 10\nalleys: [{y_m: 5, width_m: 1}]\nblocked: [{lane: 2, from_y_m: 6, to_y_m: 8}]\n",
            "t",
        )
        .unwrap()
    }

    fn query(lane: u32, y: f64, heading: Heading, row: u32, gy: f64) -> Query {
        Query { start: Pose { lane, y, heading }, goal: Goal { row, y: gy } }
    }

    fn drive(lane: u32, from_y: f64, to_y: f64, heading: Heading) -> Leg {
        Leg::Drive { lane, from_y, to_y, heading }
    }

    fn cross(y: f64, from_lane: u32, to_lane: u32, heading: Heading) -> Leg {
        Leg::Cross { y, from_lane, to_lane, heading }
    }

    /// The replayed length, or the violation's message.
    fn check(q: Query, legs: Vec<Leg>, length_m: f64) -> Result<f64, String> {
        validate(&field(), &q, &Plan { length_m, legs }).map_err(|v| v.to_string())
    }

    #[test]
    fn accepts_a_legal_plan() {
        let q = query(1, 3.0, Up, 3, 2.0);
        let legs = vec![drive(1, 3.0, 5.0, Up), cross(5.0, 1, 3, Up), drive(3, 5.0, 2.0, Up)];
        assert_eq!(check(q, legs, 9.0), Ok(9.0));
    }

    #[test]
    fn rejects_each_broken_rule() {
        let q = query(2, 1.0, Up, 2, 9.0);
        let cases = [
            (vec![drive(2, 1.0, 9.0, Up)], 8.0, "blocked segment 6..8"),
            (vec![drive(2, 1.0, 5.0, Down)], 4.0, "turns inside"),
            (vec![drive(2, 1.0, 3.0, Up), cross(3.0, 2, 3, Up)], 4.0, "neither a row end"),
            (
                vec![drive(2, 1.0, 0.0, Up), cross(0.0, 2, 1, Up), drive(1, 0.0, 9.0, Up)],
                12.0,
                "arm reaches row 1",
            ),
            (
                vec![drive(2, 1.0, 0.0, Up), cross(0.0, 2, 1, Down), drive(1, 0.0, 9.0, Down)],
                11.0,
                "reports length",
            ),
            (vec![drive(2, 1.0, 5.0, Up)], 4.0, "not at the destination"),
            (vec![drive(3, 1.0, 9.0, Up)], 8.0, "robot is in lane 2"),
            (vec![drive(2, 2.0, 9.0, Up)], 7.0, "starts at y 2"),
            (vec![drive(2, 1.0, 11.0, Up)], 10.0, "outside the rows"),
            (vec![drive(2, 1.0, 0.0, Up), cross(0.0, 2, 9, Up)], 1.0, "does not exist"),
            (vec![drive(2, 1.0, 0.0, Up), cross(0.5, 2, 1, Up)], 1.0, "crosses at y 0.5"),
            (vec![drive(2, 1.0, f64::NAN, Up)], 1.0, "outside the rows"),
        ];
        for (legs, length, expected) in cases {
            let e = check(q, legs.clone(), length).expect_err("the plan is broken");
            assert!(e.contains(expected), "{legs:?}: `{e}` should say `{expected}`");
        }
        // The same route facing the right way, with its true length, passes.
        let legs = vec![drive(2, 1.0, 0.0, Up), cross(0.0, 2, 1, Down), drive(1, 0.0, 9.0, Down)];
        assert_eq!(check(q, legs, 12.0), Ok(12.0));
    }
}
