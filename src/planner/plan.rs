//! The plan contract: what every planner returns and `furrow plan` prints.
//!
//! A plan is a sequence of legs; its length is the metres driven, vertical plus lateral.
//! - `drive`: along one lane from `from_y` to `to_y`, heading unchanged. Forward or reverse
//!   follows from heading and direction.
//! - `cross`: a lateral move at a row end or alley centre from `from_lane` to `to_lane`;
//!   `heading` is the heading the robot continues with. `from_lane == to_lane` is a
//!   turn-around in place. Its length is the lateral distance; how far the row switch goes
//!   out onto the headland to turn is the controller's business, as in the paper.
//! - a `cross` at a row end may instead say exactly how it goes, by `via` corners (only
//!   `hybrid-astar` writes them, where a headland obstacle is in the way of the plain row
//!   switch): the robot drives straight out of `from_lane` to the first corner, at each
//!   corner turns in place (the shorter way) to the corner's `yaw_deg` and drives straight,
//!   forward or in reverse as that yaw faces, to the next; after the last corner (in
//!   `to_lane`, facing `heading`) it drives straight in to the crossing's y. Such a cross's
//!   length is the whole way it drives.
//!
//! The paper's compact encoding ([`Plan::actions`]) turns each leg into one `[orientation,
//! move]` pair: orientation 0 = up, 1 = down (the heading during, or after, the leg); move 0 =
//! forward, 1 = backward, `m >= 2` = switch to lane `m - 1` (the paper's corridor `m - 1.5`).
//! Move 1 would be ambiguous with a switch to lane 0, so plans that use lane 0 have no
//! encoding (`null` in JSON).

use serde::{Deserialize, Serialize};

use super::{Heading, LanePose};
use crate::field::Field;
use crate::timing::TimeModel;

/// One leg of a plan. JSON: `{"kind":"drive",...}` or `{"kind":"cross",...}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Leg {
    Drive {
        lane: u32,
        #[serde(rename = "from_y")]
        from_y_m: f64,
        #[serde(rename = "to_y")]
        to_y_m: f64,
        heading: Heading,
    },
    Cross {
        /// The crossing's y (a row end or an alley centre); `y` in the JSON.
        #[serde(rename = "y")]
        y_m: f64,
        from_lane: u32,
        to_lane: u32,
        heading: Heading,
        /// The corners of a row switch that goes its own way around a headland obstacle;
        /// empty (and left out of the JSON) for the plain row switch.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        via: Vec<Corner>,
    },
}

/// A corner of a row switch's own way over the headland: where the robot turns in place,
/// and the yaw it turns to (degrees counter-clockwise from +x: 90 faces up the rows).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corner {
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_deg: f64,
}

impl Leg {
    /// A plain cross (the lane graph's row switch).
    pub fn cross(y_m: f64, from_lane: u32, to_lane: u32, heading: Heading) -> Leg {
        Leg::Cross { y_m, from_lane, to_lane, heading, via: Vec::new() }
    }

    /// Metres this leg drives on a field with rows `spacing_m` apart.
    pub fn length_m(&self, spacing_m: f64) -> f64 {
        match self {
            Leg::Drive { from_y_m, to_y_m, .. } => (to_y_m - from_y_m).abs(),
            Leg::Cross { from_lane, to_lane, via, .. } if via.is_empty() => {
                f64::from(from_lane.abs_diff(*to_lane)) * spacing_m
            }
            Leg::Cross { y_m, from_lane, to_lane, via, .. } => {
                // Lane j's centre, as `Field::lane_x_m` has it (a plan knows only the spacing).
                let lane_x_m = |lane: u32| (f64::from(lane) - 0.5) * spacing_m;
                corners_length_m((lane_x_m(*from_lane), *y_m), via, (lane_x_m(*to_lane), *y_m))
            }
        }
    }
}

impl Leg {
    /// Seconds the robot takes on this leg of a plan on `field`, facing `from_heading` as it
    /// starts it, by the time model: a drive from rest to rest, forward or reversing as
    /// heading and direction have it; a row switch as the PID manoeuvre drives it (exit,
    /// turns, the headland, entry; or its corners).
    pub fn time_s(&self, model: &TimeModel, field: &Field, from_heading: Heading) -> f64 {
        match self {
            Leg::Drive { from_y_m, to_y_m, heading, .. } => {
                let forward = (to_y_m > from_y_m) == (*heading == Heading::Up);
                model.lane_s(to_y_m - from_y_m, forward)
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, via } => {
                let corners: Vec<(f64, f64, f64)> =
                    via.iter().map(|k| (k.x_m, k.y_m, k.yaw_deg.to_radians())).collect();
                let ways = (from_heading == Heading::Up, *heading == Heading::Up);
                model.cross_s(field, *y_m, (*from_lane, *to_lane), ways, &corners)
            }
        }
    }

    /// The heading the robot has after this leg.
    pub fn heading(&self) -> Heading {
        match *self {
            Leg::Drive { heading, .. } | Leg::Cross { heading, .. } => heading,
        }
    }
}

/// Metres a row switch by corners drives: from `from` straight out to the first corner,
/// corner to corner, and from the last straight in to `to`.
pub fn corners_length_m(from: (f64, f64), via: &[Corner], to: (f64, f64)) -> f64 {
    let mut at = from;
    let mut metres = 0.0;
    for p in via.iter().map(|c| (c.x_m, c.y_m)).chain(std::iter::once(to)) {
        metres += (p.0 - at.0).hypot(p.1 - at.1);
        at = p;
    }
    metres
}

/// The paper's `[orientation, move]` action.
pub type Action = [u32; 2];

/// A planned path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Metres driven: the sum of `|to_y - from_y|` over drives and `|to_lane - from_lane|·s`
    /// over crosses.
    pub length_m: f64,
    pub legs: Vec<Leg>,
}

impl Plan {
    /// Seconds the robot takes on the whole plan from a start facing `start_heading`
    /// ([`Leg::time_s`]).
    pub fn time_s(&self, model: &TimeModel, field: &Field, start_heading: Heading) -> f64 {
        let mut heading = start_heading;
        let mut seconds = 0.0;
        for leg in &self.legs {
            seconds += leg.time_s(model, field, heading);
            heading = leg.heading();
        }
        seconds
    }
}

impl Leg {
    /// Whether this leg drives or crosses to lane 0 (which the paper's encoding cannot name).
    fn uses_lane_zero(&self) -> bool {
        match *self {
            Leg::Drive { lane, .. } => lane == 0,
            Leg::Cross { from_lane, to_lane, .. } => from_lane == 0 || to_lane == 0,
        }
    }

    /// This leg's `[orientation, move]`.
    pub fn action(&self) -> Action {
        match *self {
            Leg::Drive { from_y_m, to_y_m, heading, .. } => {
                let forward = match heading {
                    Heading::Up => to_y_m >= from_y_m,
                    Heading::Down => to_y_m <= from_y_m,
                };
                [heading.code(), u32::from(!forward)]
            }
            Leg::Cross { to_lane, heading, .. } => [heading.code(), to_lane + 1],
        }
    }
}

impl Plan {
    /// The paper's compact encoding of this plan, or `None` where a leg uses lane 0.
    pub fn actions(&self) -> Option<Vec<Action>> {
        if self.legs.iter().any(Leg::uses_lane_zero) {
            return None;
        }
        Some(self.legs.iter().map(Leg::action).collect())
    }
}

/// Builds a plan leg by leg from a start pose, dropping empty legs and merging drives that
/// continue one another, so every planner emits plans in the same canonical shape.
#[derive(Debug)]
pub(crate) struct PlanBuilder {
    lane: u32,
    y_m: f64,
    heading: Heading,
    spacing_m: f64,
    legs: Vec<Leg>,
}

impl PlanBuilder {
    pub(crate) fn new(start: LanePose, spacing_m: f64) -> Self {
        PlanBuilder {
            lane: start.lane,
            y_m: start.y_m,
            heading: start.heading,
            spacing_m,
            legs: Vec::with_capacity(4),
        }
    }

    pub(crate) fn heading(&self) -> Heading {
        self.heading
    }

    pub(crate) fn lane(&self) -> u32 {
        self.lane
    }

    pub(crate) fn y(&self) -> f64 {
        self.y_m
    }

    /// Drives the current lane to `to_y_m`, keeping the heading.
    pub(crate) fn drive(&mut self, to_y_m: f64) {
        if to_y_m == self.y_m {
            return;
        }
        let (lane, heading, from_y_m) = (self.lane, self.heading, self.y_m);
        if let Some(Leg::Drive {
            lane: l,
            from_y_m: last_from_y_m,
            to_y_m: last_to_y_m,
            heading: h,
        }) = self.legs.last_mut()
        {
            let same_way = (*last_to_y_m - *last_from_y_m).signum() == (to_y_m - from_y_m).signum();
            if *l == lane && *h == heading && same_way {
                *last_to_y_m = to_y_m;
                self.y_m = to_y_m;
                return;
            }
        }
        self.legs.push(Leg::Drive { lane, from_y_m, to_y_m, heading });
        self.y_m = to_y_m;
    }

    /// Moves laterally at the current y to `to_lane` and continues with `heading`.
    pub(crate) fn cross(&mut self, to_lane: u32, heading: Heading) {
        self.cross_via(to_lane, heading, Vec::new());
    }

    /// As [`PlanBuilder::cross`], by the row switch's own corners (none: the plain one).
    pub(crate) fn cross_via(&mut self, to_lane: u32, heading: Heading, via: Vec<Corner>) {
        if to_lane == self.lane && heading == self.heading && via.is_empty() {
            return;
        }
        self.legs.push(Leg::Cross { y_m: self.y_m, from_lane: self.lane, to_lane, heading, via });
        self.lane = to_lane;
        self.heading = heading;
    }

    pub(crate) fn finish(self) -> Plan {
        let length_m = self.legs.iter().map(|leg| leg.length_m(self.spacing_m)).sum();
        Plan { length_m, legs: self.legs }
    }
}

impl std::fmt::Display for Leg {
    /// A leg in words, for `furrow plan --from/--to`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Leg::Drive { lane, from_y_m, to_y_m, heading } => {
                let way = if self.action()[1] == 0 { "forward" } else { "reverse" };
                write!(
                    f,
                    "drive lane {lane} from {from_y_m} m to {to_y_m} m facing {} ({way})",
                    heading.name()
                )
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, ref via } if !via.is_empty() => {
                write!(
                    f,
                    "switch at {y_m} m from lane {from_lane} to lane {to_lane} around a headland obstacle ({} corners), facing {}",
                    via.len(),
                    heading.name()
                )
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, .. } if from_lane == to_lane => {
                write!(f, "turn around at {y_m} m in lane {to_lane}, now facing {}", heading.name())
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, .. } => write!(
                f,
                "switch at {y_m} m from lane {from_lane} to lane {to_lane}, facing {}",
                heading.name()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_the_issue_example() {
        let plan = Plan {
            length_m: 0.0,
            legs: vec![
                Leg::Drive { lane: 3, from_y_m: 10.5, to_y_m: 207.0, heading: Heading::Up },
                Leg::cross(207.0, 3, 11, Heading::Down),
                Leg::Drive { lane: 11, from_y_m: 207.0, to_y_m: 45.0, heading: Heading::Down },
            ],
        };
        assert_eq!(plan.actions(), Some(vec![[0, 0], [1, 12], [1, 0]]));
    }

    #[test]
    fn reverse_and_lane_zero() {
        let reverse = Leg::Drive { lane: 2, from_y_m: 5.0, to_y_m: 0.0, heading: Heading::Up };
        assert_eq!(reverse.action(), [0, 1]);
        let plan = Plan { length_m: 0.0, legs: vec![Leg::cross(0.0, 1, 0, Heading::Down)] };
        assert_eq!(plan.actions(), None);
    }

    #[test]
    fn builder_merges_and_drops_empty_legs() {
        let start = LanePose { lane: 2, y_m: 5.0, heading: Heading::Down };
        let mut b = PlanBuilder::new(start, 2.0);
        b.drive(5.0);
        b.drive(10.0);
        b.drive(20.0);
        b.cross(2, Heading::Down);
        b.cross(4, Heading::Up);
        b.drive(3.0);
        let plan = b.finish();
        assert_eq!(plan.legs.len(), 3);
        assert_eq!(plan.length_m, 15.0 + 4.0 + 17.0);
        assert_eq!(
            plan.legs[0],
            Leg::Drive { lane: 2, from_y_m: 5.0, to_y_m: 20.0, heading: Heading::Down }
        );
    }
}
