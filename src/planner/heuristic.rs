//! The paper's Algorithm 1: a closed-form rule over the two row ends.
//!
//! If the robot already stands in a lane beside the goal row, facing so that the arm is on
//! the goal's side, it drives straight to the goal. Otherwise it leaves its lane by a row end,
//! switches (or turns around) on the headland to the lane beside the goal row, enters and
//! drives to the goal; of the (two row ends) x (two goal lanes) choices it takes the shortest.
//!
//! The choices separate, which is how the paper states the rule: the row end by vertical
//! distance (`y + goal y` against `2L - y - goal y`), the goal lane by the side of the goal row
//! the robot is on. Taking the shortest of the four is the same rule, and also covers the edge
//! rows, which have a lane on one side only.
//!
//! On a field without alleys and blocks this is optimal: the robot may change lane or heading
//! only at a row end, and every plan that uses one row end is no shorter than one of these
//! four. Alleys are ignored (the plan stays valid but may be longer than `astar`'s); where a
//! block stops every headland-only plan, the planner says that `astar` is needed.

use super::headland::Headlands;
use super::plan::PlanBuilder;
use super::{Destination, LanePose, Plan, PlanError, Planner, PlannerKind};
use crate::field::Field;
use crate::robot::Robot;

/// The paper's heuristic planner.
#[derive(Debug, Clone)]
pub struct Heuristic {
    field: Field,
    /// Which row switches the headland obstacles leave possible.
    headlands: Headlands,
}

/// One headland-only route: an optional row end to cross at, and the goal lane and heading.
#[derive(Clone, Copy, Debug)]
struct Route {
    end_y_m: Option<f64>,
    goal_lane: u32,
    goal_heading: super::Heading,
    length_m: f64,
}

impl Heuristic {
    /// The planner for `field` and `robot`, whose size decides which row switches the
    /// headland obstacles obstruct.
    pub fn new(field: &Field, robot: &Robot) -> Self {
        let headlands = Headlands::new(field, robot);
        Heuristic { field: super::headland::lane_graph_field(field, robot), headlands }
    }

    /// The shortest headland-only route that no block stops (and, with `obstacles`, whose
    /// row switch no headland obstacle obstructs), if any.
    fn best_route(&self, start: LanePose, dest: Destination, obstacles: bool) -> Option<Route> {
        let f = &self.field;
        let spacing_m = f.row_spacing_m();
        let goal_y_m = dest.y();
        let ends = dest.end_states(f);
        let ends = ends.iter().flatten().copied();
        let mut best: Option<Route> = None;
        let mut consider = |route: Route| {
            if best.is_none_or(|b| route.length_m < b.length_m) {
                best = Some(route);
            }
        };
        for (lane, heading) in ends.clone() {
            // Straight there: already in a goal lane with the arm on the goal's side.
            if lane == start.lane
                && heading == start.heading
                && !f.drive_blocked(lane, start.y_m, goal_y_m)
            {
                let length_m = (start.y_m - goal_y_m).abs();
                consider(Route { end_y_m: None, goal_lane: lane, goal_heading: heading, length_m });
            }
        }
        for end_y_m in [0.0, f.row_length_m()] {
            if f.drive_blocked(start.lane, start.y_m, end_y_m) {
                continue;
            }
            for (lane, heading) in ends.clone() {
                let stays = lane == start.lane && heading == start.heading;
                if f.drive_blocked(lane, end_y_m, goal_y_m)
                    || (obstacles
                        && !stays
                        && !self.headlands.can_switch(f, end_y_m, start.lane, lane))
                {
                    continue;
                }
                let length_m = (start.y_m - end_y_m).abs()
                    + f64::from(start.lane.abs_diff(lane)) * spacing_m
                    + (end_y_m - goal_y_m).abs();
                consider(Route {
                    end_y_m: Some(end_y_m),
                    goal_lane: lane,
                    goal_heading: heading,
                    length_m,
                });
            }
        }
        best
    }
}

impl Planner for Heuristic {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Heuristic
    }

    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        super::query::check_pose(&self.field, start, "start")?;
        dest.check(&self.field)?;
        let Some(route) = self.best_route(start, dest, true) else {
            if let Some(e) = PlanError::unreachable_on_field(&self.field, dest) {
                return Err(e);
            }
            if self.best_route(start, dest, false).is_some() {
                let f = &self.field;
                let names = [0.0, f.row_length_m()].map(|y_m| self.headlands.names_at(f, y_m));
                let names: Vec<&str> =
                    names.iter().map(String::as_str).filter(|n| !n.is_empty()).collect();
                return Err(PlanError::NeedsAstar {
                    why: format!(
                        "the headland obstacles ({}) obstruct the row switch of every route over the row ends",
                        names.join(", ")
                    ),
                });
            }
            return Err(PlanError::NeedsAstar {
                why: "blocked segments stop every route over the row ends".into(),
            });
        };
        let mut plan = PlanBuilder::new(start, self.field.row_spacing_m());
        if let Some(end_y_m) = route.end_y_m {
            plan.drive(end_y_m);
            plan.cross(route.goal_lane, route.goal_heading);
        }
        plan.drive(dest.y());
        Ok(plan.finish())
    }
}
