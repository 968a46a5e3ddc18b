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

use super::{Destination, Heading, LanePose, Leg, Plan, Query};
use crate::field::Field;
use crate::robot::Robot;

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

/// Replays `plan` for `query` on `field` for `robot`. Returns the replayed length in metres.
pub fn validate(
    field: &Field,
    robot: &Robot,
    query: &Query,
    plan: &Plan,
) -> Result<f64, Violation> {
    validate_to(field, robot, query.start, query.destination(), plan)
}

/// The headland obstacle a row switch at `y_m` between lanes `a` and `b` would run into.
fn obstructed_by<'f>(field: &'f Field, robot: &Robot, y_m: f64, a: u32, b: u32) -> Option<&'f str> {
    let radius_m = robot.turn_radius_m();
    let depth_m = robot.switch_depth_m();
    let (xa_m, xb_m) = (field.lane_x_m(a), field.lane_x_m(b));
    let (y0, y1) = if y_m <= EPS_M { (-depth_m, 0.0) } else { (y_m, y_m + depth_m) };
    obstacle_in(field, Rect::new((xa_m.min(xb_m) - radius_m, y0), (xa_m.max(xb_m) + radius_m, y1)))
}

/// The headland obstacle the robot's footprint would overlap driving lane `lane` between
/// `lo_m` and `hi_m` (it reaches half its length beyond its centre).
fn drive_hits<'f>(
    field: &'f Field,
    robot: &Robot,
    lane: u32,
    lo_m: f64,
    hi_m: f64,
) -> Option<&'f str> {
    let (half_len_m, half_w_m) =
        (robot.length_m / 2.0, (robot.track_m + robot.wheel_width_m) / 2.0);
    let x_m = field.lane_x_m(lane);
    obstacle_in(
        field,
        Rect::new((x_m - half_w_m, lo_m - half_len_m), (x_m + half_w_m, hi_m + half_len_m)),
    )
}

/// The first headland obstacle that overlaps `area` (touching is not overlapping).
fn obstacle_in(field: &Field, area: Rect<f64>) -> Option<&str> {
    let area = area.to_polygon();
    field
        .obstacles()
        .iter()
        .find(|o| o.polygon.intersection(&area).unsigned_area() > 1e-12)
        .map(|o| o.name.as_str())
}

/// A row switch with its own corners, replayed pose by pose.
struct Switch {
    y_m: f64,
    from_lane: u32,
    to_lane: u32,
    from: Heading,
    to: Heading,
}

/// Sampling steps of a switch's replay: along a straight move, and of a turn in place.
const SAMPLE_M: f64 = 0.01;
const SAMPLE_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

impl Switch {
    /// Drives the switch by its corners, checking every sampled pose: the footprint on the
    /// field's free area, clear of every obstacle, and off the rows unless facing along
    /// them. The metres driven, or what is wrong.
    fn drive(&self, field: &Field, robot: &Robot, via: &[super::Corner]) -> Result<f64, String> {
        use std::f64::consts::FRAC_PI_2;
        let facing = |h: Heading| if h == Heading::Up { FRAC_PI_2 } else { -FRAC_PI_2 };
        let (xa_m, xb_m) = (field.lane_x_m(self.from_lane), field.lane_x_m(self.to_lane));
        let (first, last) = (via[0], via[via.len() - 1]);
        if (first.x_m - xa_m).abs() > 1e-6 {
            return Err(format!("its first corner is not in lane {}", self.from_lane));
        }
        if (last.x_m - xb_m).abs() > 1e-6 {
            return Err(format!("its last corner is not in lane {}", self.to_lane));
        }
        let out = facing(self.to);
        if wrap(last.yaw_deg.to_radians() - out).abs() > 1e-6 {
            return Err(format!(
                "its last corner does not face {:?}, the heading it ends with",
                self.to
            ));
        }
        let mut yaw = facing(self.from);
        let mut at = (xa_m, self.y_m);
        let mut driven_m = 0.0;
        let targets = via.iter().map(|c| ((c.x_m, c.y_m), Some(c.yaw_deg.to_radians())));
        for (i, (to, turn)) in targets.chain(std::iter::once(((xb_m, self.y_m), None))).enumerate()
        {
            let (dx, dy) = (to.0 - at.0, to.1 - at.1);
            let d = dx.hypot(dy);
            if (dx * yaw.sin() - dy * yaw.cos()).abs() > 1e-6 * d.max(1.0) {
                return Err(format!("it drives sideways to corner {i}"));
            }
            let n = (d / SAMPLE_M).ceil() as usize;
            for k in 1..=n {
                let t = k as f64 / n as f64;
                pose_ok(field, robot, (at.0 + t * dx, at.1 + t * dy), yaw)
                    .map_err(|e| format!("on the way to corner {i}: {e}"))?;
            }
            driven_m += d;
            at = to;
            if let Some(to_yaw) = turn {
                let turn = wrap(to_yaw - yaw);
                let n = (turn.abs() / SAMPLE_RAD).ceil() as usize;
                for k in 1..=n {
                    pose_ok(field, robot, at, yaw + turn * k as f64 / n as f64)
                        .map_err(|e| format!("turning at corner {i}: {e}"))?;
                }
                yaw = to_yaw;
            }
        }
        Ok(driven_m)
    }
}

/// An angle in `[-pi, pi)`.
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a + PI).rem_euclid(TAU) - PI
}

/// Whether the robot at `(x, y)` facing `yaw` is on the free area, clear of the obstacles,
/// and off the rows unless it faces along them.
fn pose_ok(field: &Field, robot: &Robot, (x, y): (f64, f64), yaw: f64) -> Result<(), String> {
    let (c, s) = (yaw.cos(), yaw.sin());
    let (half_len_m, half_w_m) =
        (robot.length_m / 2.0, (robot.track_m + robot.wheel_width_m) / 2.0);
    let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)].map(|(a, b)| {
        (x + a * half_len_m * c - b * half_w_m * s, y + a * half_len_m * s + b * half_w_m * c)
    });
    let lanes = field.lanes();
    let spacing_m = field.row_spacing_m();
    let x_lo_m = field.lane_x_m(*lanes.start()) - spacing_m / 2.0 - robot.track_m;
    let x_hi_m = field.lane_x_m(*lanes.end()) + spacing_m / 2.0 + robot.track_m;
    let (y_lo_m, y_hi_m) = (-field.headland_m(), field.row_length_m() + field.headland_m());
    if corners.iter().any(|&(px, py)| px < x_lo_m || px > x_hi_m || py < y_lo_m || py > y_hi_m) {
        return Err("the robot leaves the field's free area".into());
    }
    let length_m = field.row_length_m();
    let among = corners.iter().any(|&(_, py)| {
        py > EPS_M
            && py < length_m - EPS_M
            && !field.alleys().iter().any(|a| (py - a.y_m).abs() < a.width_m / 2.0)
    });
    if among && c.abs() > 1e-6 {
        return Err("the robot turns or drives across the rows".into());
    }
    let quad = ::geo::Polygon::new(
        ::geo::LineString::from(corners.iter().map(|&(a, b)| (a, b)).collect::<Vec<_>>()),
        Vec::new(),
    );
    if let Some(o) =
        field.obstacles().iter().find(|o| ::geo::Intersects::intersects(&o.polygon, &quad))
    {
        return Err(format!("the robot runs into the headland obstacle `{}`", o.name));
    }
    Ok(())
}

/// Replays `plan` from `start` to `dest` on `field` for `robot`, whose size decides which row
/// switches the headland obstacles obstruct: the start on the field, each leg from where the
/// last one left the robot, the end at the destination, and the reported length. Returns the
/// replayed length in metres.
pub fn validate_to(
    field: &Field,
    robot: &Robot,
    start: LanePose,
    dest: Destination,
    plan: &Plan,
) -> Result<f64, Violation> {
    let fail = |leg: Option<usize>| move |what: String| Violation { leg, what };
    let mut replay = Replay::start(field, robot, start).map_err(fail(None))?;
    for (i, leg) in plan.legs.iter().enumerate() {
        replay.leg(leg).map_err(fail(Some(i)))?;
    }
    replay.arrives(dest).map_err(fail(None))?;
    let driven_m = replay.driven_m;
    if !near(plan.length_m, driven_m, LENGTH_EPS_M) {
        let what = format!("reports length {} m but drives {driven_m} m", plan.length_m);
        return Err(fail(None)(what));
    }
    Ok(driven_m)
}

/// The robot as a plan's replay leaves it after each leg, and the metres it drove.
struct Replay<'f> {
    field: &'f Field,
    robot: &'f Robot,
    lane: u32,
    y_m: f64,
    heading: Heading,
    driven_m: f64,
}

impl<'f> Replay<'f> {
    /// The robot at `start`, which must be on the field.
    fn start(field: &'f Field, robot: &'f Robot, start: LanePose) -> Result<Self, String> {
        let (lane, y_m) = (start.lane, start.y_m);
        if !field.has_lane(lane) || !(0.0..=field.row_length_m()).contains(&y_m) {
            return Err(format!("the start (lane {lane}, y {y_m}) is not on the field"));
        }
        Ok(Replay { field, robot, lane, y_m, heading: start.heading, driven_m: 0.0 })
    }

    /// Replays one leg, or says what is wrong with it.
    fn leg(&mut self, leg: &Leg) -> Result<(), String> {
        match *leg {
            Leg::Drive { lane, from_y_m, to_y_m, heading } => {
                self.drive(lane, from_y_m, to_y_m, heading)
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, ref via } => {
                self.cross(y_m, from_lane, to_lane, heading, via)
            }
        }
    }

    /// A drive along lane `l`: from where the robot is, keeping its heading, inside the rows,
    /// through no blocked segment and into no headland obstacle.
    fn drive(&mut self, l: u32, from_y_m: f64, to_y_m: f64, h: Heading) -> Result<(), String> {
        let (field, lane, y_m, heading) = (self.field, self.lane, self.y_m, self.heading);
        let length_m = field.row_length_m();
        if l != lane {
            return Err(format!("drives lane {l} but the robot is in lane {lane}"));
        }
        if !near(from_y_m, y_m, EPS_M) {
            return Err(format!("starts at y {from_y_m} but the robot is at y {y_m}"));
        }
        if h != heading {
            return Err(format!("turns inside lane {l} (from {heading:?} to {h:?})"));
        }
        if !(to_y_m.is_finite() && (-EPS_M..=length_m + EPS_M).contains(&to_y_m)) {
            return Err(format!("drives to y {to_y_m}, outside the rows [0, {length_m}]"));
        }
        let (lo_m, hi_m) = (from_y_m.min(to_y_m), from_y_m.max(to_y_m));
        if let Some(b) = field
            .blocked()
            .iter()
            .find(|b| b.lane == l && lo_m < b.to_y_m - EPS_M && hi_m > b.from_y_m + EPS_M)
        {
            return Err(format!(
                "drives through the blocked segment {}..{} of lane {l}",
                b.from_y_m, b.to_y_m
            ));
        }
        if let Some(name) = drive_hits(field, self.robot, l, lo_m, hi_m) {
            return Err(format!(
                "drives lane {l} from {from_y_m} to {to_y_m} into the headland obstacle `{name}`"
            ));
        }
        self.driven_m += (to_y_m - from_y_m).abs();
        self.y_m = to_y_m;
        Ok(())
    }

    /// A lane change or turn-around at crossing `cy_m`: from the robot's lane and y, at a row
    /// end or alley centre, to a lane that exists; with corners only at a row end, replayed
    /// pose by pose; without, clear of the headland obstacles.
    fn cross(
        &mut self,
        cy_m: f64,
        from_lane: u32,
        to_lane: u32,
        h: Heading,
        via: &[super::Corner],
    ) -> Result<(), String> {
        let (field, lane, y_m) = (self.field, self.lane, self.y_m);
        let length_m = field.row_length_m();
        if from_lane != lane {
            return Err(format!("crosses from lane {from_lane} but the robot is in lane {lane}"));
        }
        if !near(cy_m, y_m, EPS_M) {
            return Err(format!("crosses at y {cy_m} but the robot is at y {y_m}"));
        }
        let at_crossing = cy_m.abs() <= EPS_M
            || (cy_m - length_m).abs() <= EPS_M
            || field.alleys().iter().any(|a| (cy_m - a.y_m).abs() <= EPS_M);
        if !at_crossing {
            return Err(format!(
                "changes lane or heading at y {cy_m}, which is neither a row end nor an alley centre"
            ));
        }
        if !field.has_lane(to_lane) {
            return Err(format!("crosses to lane {to_lane}, which does not exist"));
        }
        let at_row_end = cy_m.abs() <= EPS_M || (cy_m - length_m).abs() <= EPS_M;
        if !via.is_empty() {
            if !at_row_end {
                return Err(format!("has corners at y {cy_m}, which is not a row end"));
            }
            let way = Switch { y_m: cy_m, from_lane, to_lane, from: self.heading, to: h };
            self.driven_m += way.drive(field, self.robot, via)?;
        } else {
            if at_row_end
                && !field.obstacles().is_empty()
                && let Some(name) = obstructed_by(field, self.robot, cy_m, from_lane, to_lane)
            {
                return Err(format!(
                    "the row switch at y {cy_m} from lane {from_lane} to lane {to_lane} runs into the headland obstacle `{name}`"
                ));
            }
            self.driven_m += f64::from(from_lane.abs_diff(to_lane)) * field.row_spacing_m();
        }
        self.lane = to_lane;
        self.heading = h;
        Ok(())
    }

    /// Whether the robot stands where `dest` asks: at its y, and in a lane facing so the arm
    /// reaches the goal row (a sample) or in the pose's lane and heading (a pose).
    fn arrives(&self, dest: Destination) -> Result<(), String> {
        let (lane, y_m, heading) = (self.lane, self.y_m, self.heading);
        let goal_y_m = match dest {
            Destination::Sample(goal) => goal.y_m,
            Destination::Pose(pose) => pose.y_m,
        };
        if !near(y_m, goal_y_m, EPS_M) {
            return Err(format!("ends at y {y_m}, not at the destination's y {goal_y_m}"));
        }
        match dest {
            Destination::Sample(goal) => {
                let arm_row = match heading {
                    Heading::Up => lane,
                    Heading::Down => lane + 1,
                };
                if arm_row != goal.row {
                    return Err(format!(
                        "ends in lane {lane} facing {heading:?}: the arm reaches row {arm_row}, not row {}",
                        goal.row
                    ));
                }
            }
            Destination::Pose(pose) => {
                if (lane, heading) != (pose.lane, pose.heading) {
                    return Err(format!(
                        "ends in lane {lane} facing {heading:?}, not in lane {} facing {:?}",
                        pose.lane, pose.heading
                    ));
                }
            }
        }
        Ok(())
    }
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

    fn query(lane: u32, y_m: f64, heading: Heading, row: u32, goal_y_m: f64) -> Query {
        Query { start: LanePose { lane, y_m, heading }, goal: Goal { row, y_m: goal_y_m } }
    }

    fn drive(lane: u32, from_y_m: f64, to_y_m: f64, heading: Heading) -> Leg {
        Leg::Drive { lane, from_y_m, to_y_m, heading }
    }

    fn cross(y_m: f64, from_lane: u32, to_lane: u32, heading: Heading) -> Leg {
        Leg::cross(y_m, from_lane, to_lane, heading)
    }

    /// The replayed length, or the violation's message.
    fn check(q: Query, legs: Vec<Leg>, length_m: f64) -> Result<f64, String> {
        validate(&field(), &Robot::AMIGA, &q, &Plan { length_m, legs }).map_err(|v| v.to_string())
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
