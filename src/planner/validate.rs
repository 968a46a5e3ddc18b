//! The independent plan validator.
//!
//! Replays a plan's legs from the query's start against the field's rules, recomputes its
//! length and checks the goal condition. It shares no code with the planners (not even the
//! field's block helpers), so a planner bug cannot hide behind a validator bug of the same
//! origin.

use super::{Heading, Leg, Plan, Query};
use crate::field::Field;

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
    let fail = |leg: Option<usize>, what: String| Err(Violation { leg, what });
    let length = field.row_length_m();
    let spacing = field.row_spacing_m();
    let (mut lane, mut y, mut heading) = (query.start.lane, query.start.y, query.start.heading);
    if !field.has_lane(lane) || !(0.0..=length).contains(&y) {
        return fail(
            None,
            format!("the start (lane {lane}, y {y}) is not on the field"),
        );
    }
    let mut driven = 0.0;
    for (i, leg) in plan.legs.iter().enumerate() {
        let at = Some(i);
        match *leg {
            Leg::Drive {
                lane: l,
                from_y,
                to_y,
                heading: h,
            } => {
                if l != lane {
                    return fail(
                        at,
                        format!("drives lane {l} but the robot is in lane {lane}"),
                    );
                }
                if !near(from_y, y, EPS_M) {
                    return fail(
                        at,
                        format!("starts at y {from_y} but the robot is at y {y}"),
                    );
                }
                if h != heading {
                    return fail(
                        at,
                        format!("turns inside lane {l} (from {heading:?} to {h:?})"),
                    );
                }
                if !(to_y.is_finite() && (-EPS_M..=length + EPS_M).contains(&to_y)) {
                    return fail(
                        at,
                        format!("drives to y {to_y}, outside the rows [0, {length}]"),
                    );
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
            Leg::Cross {
                y: cy,
                from_lane,
                to_lane,
                heading: h,
            } => {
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
                    return fail(
                        at,
                        format!("crosses to lane {to_lane}, which does not exist"),
                    );
                }
                driven += f64::from(from_lane.abs_diff(to_lane)) * spacing;
                lane = to_lane;
                heading = h;
            }
        }
    }
    let goal = query.goal;
    if !near(y, goal.y, EPS_M) {
        return fail(
            None,
            format!("ends at y {y}, not at the goal's y {}", goal.y),
        );
    }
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
    if !near(plan.length_m, driven, LENGTH_EPS_M) {
        return fail(
            None,
            format!("reports length {} m but drives {driven} m", plan.length_m),
        );
    }
    Ok(driven)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{Goal, Pose};

    fn field() -> Field {
        Field::from_yaml_str(
            "name: t\nrows: 4\nrow_spacing_m: 2\nrow_length_m: 10\nalleys: [{y_m: 5, width_m: 1}]\nblocked: [{lane: 2, from_y_m: 6, to_y_m: 8}]\n",
            "t",
        )
        .unwrap()
    }

    fn query(lane: u32, y: f64, heading: Heading, row: u32, gy: f64) -> Query {
        Query {
            start: Pose { lane, y, heading },
            goal: Goal { row, y: gy },
        }
    }

    fn check(q: Query, legs: Vec<Leg>, length_m: f64) -> Result<f64, String> {
        validate(&field(), &q, &Plan { length_m, legs }).map_err(|v| v.to_string())
    }

    #[test]
    fn accepts_a_legal_plan() {
        let q = query(1, 3.0, Heading::Up, 3, 2.0);
        let legs = vec![
            Leg::Drive {
                lane: 1,
                from_y: 3.0,
                to_y: 5.0,
                heading: Heading::Up,
            },
            Leg::Cross {
                y: 5.0,
                from_lane: 1,
                to_lane: 3,
                heading: Heading::Up,
            },
            Leg::Drive {
                lane: 3,
                from_y: 5.0,
                to_y: 2.0,
                heading: Heading::Up,
            },
        ];
        assert_eq!(check(q, legs, 9.0), Ok(9.0));
    }

    #[test]
    fn rejects_each_broken_rule() {
        let q = query(2, 1.0, Heading::Up, 2, 9.0);
        let through_block = vec![Leg::Drive {
            lane: 2,
            from_y: 1.0,
            to_y: 9.0,
            heading: Heading::Up,
        }];
        assert!(
            check(q, through_block, 8.0)
                .unwrap_err()
                .contains("blocked")
        );
        let turn_in_lane = vec![Leg::Drive {
            lane: 2,
            from_y: 1.0,
            to_y: 5.0,
            heading: Heading::Down,
        }];
        assert!(
            check(q, turn_in_lane, 4.0)
                .unwrap_err()
                .contains("turns inside")
        );
        let cross_mid_lane = vec![
            Leg::Drive {
                lane: 2,
                from_y: 1.0,
                to_y: 3.0,
                heading: Heading::Up,
            },
            Leg::Cross {
                y: 3.0,
                from_lane: 2,
                to_lane: 3,
                heading: Heading::Up,
            },
        ];
        assert!(
            check(q, cross_mid_lane, 4.0)
                .unwrap_err()
                .contains("neither a row end")
        );
        let wrong_side = vec![
            Leg::Drive {
                lane: 2,
                from_y: 1.0,
                to_y: 0.0,
                heading: Heading::Up,
            },
            Leg::Cross {
                y: 0.0,
                from_lane: 2,
                to_lane: 1,
                heading: Heading::Up,
            },
            Leg::Drive {
                lane: 1,
                from_y: 0.0,
                to_y: 9.0,
                heading: Heading::Up,
            },
        ];
        assert!(
            check(q, wrong_side, 12.0)
                .unwrap_err()
                .contains("arm reaches row 1")
        );
        let right_side = vec![
            Leg::Drive {
                lane: 2,
                from_y: 1.0,
                to_y: 0.0,
                heading: Heading::Up,
            },
            Leg::Cross {
                y: 0.0,
                from_lane: 2,
                to_lane: 1,
                heading: Heading::Down,
            },
            Leg::Drive {
                lane: 1,
                from_y: 0.0,
                to_y: 9.0,
                heading: Heading::Down,
            },
        ];
        assert_eq!(check(q, right_side.clone(), 12.0), Ok(12.0));
        assert!(
            check(q, right_side, 11.0)
                .unwrap_err()
                .contains("reports length")
        );
        let short = vec![Leg::Drive {
            lane: 2,
            from_y: 1.0,
            to_y: 5.0,
            heading: Heading::Up,
        }];
        assert!(
            check(q, short, 4.0)
                .unwrap_err()
                .contains("not at the goal")
        );
        let teleport = vec![Leg::Drive {
            lane: 3,
            from_y: 1.0,
            to_y: 9.0,
            heading: Heading::Up,
        }];
        assert!(
            check(q, teleport, 8.0)
                .unwrap_err()
                .contains("robot is in lane 2")
        );
        let off_field = vec![Leg::Cross {
            y: 1.0,
            from_lane: 2,
            to_lane: 9,
            heading: Heading::Up,
        }];
        assert!(check(query(2, 0.0, Heading::Up, 2, 0.0), off_field, 0.0).is_err());
    }
}
