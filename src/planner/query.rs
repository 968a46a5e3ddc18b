//! Plan queries: a start pose and a sampling point, and the checks every planner runs first.

use serde::{Deserialize, Serialize};

use super::PlanError;
use crate::field::Field;

/// Which way the robot faces along the lane: `Up` is +y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Heading {
    Up,
    Down,
}

impl Heading {
    /// The paper's orientation code: 0 up, 1 down.
    pub fn code(self) -> u32 {
        match self {
            Heading::Up => 0,
            Heading::Down => 1,
        }
    }

    /// The other way.
    pub fn flip(self) -> Heading {
        match self {
            Heading::Up => Heading::Down,
            Heading::Down => Heading::Up,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Heading::Up => "up",
            Heading::Down => "down",
        }
    }
}

/// A robot pose on the lane graph: in lane `lane`, `y_m` metres along it from the bottom row
/// end, facing `heading`. (A pose in the field frame is a `robot::FieldPose`.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LanePose {
    pub lane: u32,
    /// `y` in the plan contract's JSON.
    #[serde(rename = "y")]
    pub y_m: f64,
    pub heading: Heading,
}

/// A sampling point: the plant in row `row`, `y_m` metres along it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    pub row: u32,
    /// `y` in the plan contract's JSON.
    #[serde(rename = "y")]
    pub y_m: f64,
}

/// One planning query, as one line of a batch file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Query {
    pub start: LanePose,
    pub goal: Goal,
}

/// Where a plan ends: beside a plant to sample, or at an exact pose (a mission's finish).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Destination {
    Sample(Goal),
    Pose(LanePose),
}

impl Goal {
    /// The lanes from which the arm (on the robot's left) reaches this goal, with the heading
    /// needed there: lane `row` facing up, lane `row - 1` facing down, where they exist.
    pub fn arm_lanes(&self, field: &Field) -> impl Iterator<Item = (u32, Heading)> + use<> {
        Destination::Sample(*self).end_states(field).into_iter().flatten()
    }
}

impl Destination {
    /// The y the plan ends at.
    pub fn y(&self) -> f64 {
        match self {
            Destination::Sample(goal) => goal.y_m,
            Destination::Pose(pose) => pose.y_m,
        }
    }

    /// The (lane, heading) states that reach this destination at [`Destination::y`], where
    /// those lanes exist: for a sample the arm lanes, for a pose the pose itself.
    pub fn end_states(&self, field: &Field) -> [Option<(u32, Heading)>; 2] {
        let exists = |s: (u32, Heading)| Some(s).filter(|(l, _)| field.has_lane(*l));
        match *self {
            Destination::Sample(goal) => [
                exists((goal.row, Heading::Up)),
                goal.row.checked_sub(1).and_then(|l| exists((l, Heading::Down))),
            ],
            Destination::Pose(pose) => [exists((pose.lane, pose.heading)), None],
        }
    }

    /// Checks that the destination makes sense on `field`.
    pub fn check(&self, field: &Field) -> Result<(), PlanError> {
        let length_m = field.row_length_m();
        let y_m = self.y();
        if !y_m.is_finite() {
            return Err(PlanError::NotFinite { what: "goal y", value: y_m });
        }
        match *self {
            Destination::Sample(goal) if !field.has_row(goal.row) => {
                return Err(PlanError::NoSuchRow { row: goal.row, rows: field.rows() });
            }
            Destination::Pose(pose) => check_pose(field, pose, "end")?,
            Destination::Sample(_) => {}
        }
        if !(0.0..=length_m).contains(&y_m) {
            return Err(PlanError::OutsideRows { what: "goal y", y_m, length_m });
        }
        Ok(())
    }
}

impl std::fmt::Display for Destination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Destination::Sample(goal) => write!(f, "goal row {} at y {} m", goal.row, goal.y_m),
            Destination::Pose(p) => {
                write!(f, "lane {} at y {} m facing {}", p.lane, p.y_m, p.heading.name())
            }
        }
    }
}

/// Checks that `pose` is on the field: its lane exists, its y is finite and inside `[0, L]`,
/// and it is not inside a blocked segment. `what` names it in errors ("start", "end").
pub(crate) fn check_pose(
    field: &Field,
    pose: LanePose,
    what: &'static str,
) -> Result<(), PlanError> {
    let length_m = field.row_length_m();
    let LanePose { lane, y_m, .. } = pose;
    if !y_m.is_finite() {
        let what = if what == "start" { "start y" } else { "end y" };
        return Err(PlanError::NotFinite { what, value: y_m });
    }
    if !field.has_lane(lane) {
        let lanes = field.lanes();
        return Err(PlanError::NoSuchLane {
            what,
            lane,
            first: *lanes.start(),
            last: *lanes.end(),
        });
    }
    if !(0.0..=length_m).contains(&y_m) {
        let what = if what == "start" { "start y" } else { "end y" };
        return Err(PlanError::OutsideRows { what, y_m, length_m });
    }
    if let Some(b) = field.block_at(lane, y_m) {
        return Err(PlanError::InBlock { what, lane, y_m, from_y_m: b.from_y_m, to_y_m: b.to_y_m });
    }
    Ok(())
}

impl Query {
    /// Checks that the query makes sense on `field`: the start lane exists, both y are finite
    /// and inside `[0, L]`, the start is not inside a blocked segment, and the row exists.
    pub fn check(&self, field: &Field) -> Result<(), PlanError> {
        check_pose(field, self.start, "start")?;
        Destination::Sample(self.goal).check(field)
    }

    pub fn destination(&self) -> Destination {
        Destination::Sample(self.goal)
    }
}

/// A pose or goal written as `key=value` pairs failed to parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}`: {problem}")]
pub struct ParseQueryError {
    pub text: String,
    pub problem: String,
}

/// Splits `a=1,b=2` into pairs, requiring exactly the keys `keys` once each.
fn pairs<'t, const N: usize>(
    text: &'t str,
    keys: [&str; N],
) -> Result<[&'t str; N], ParseQueryError> {
    let err = |problem: String| ParseQueryError { text: text.to_string(), problem };
    let mut values: [Option<&str>; N] = [None; N];
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, value) =
            part.split_once('=').ok_or_else(|| err(format!("`{part}` is not key=value")))?;
        let slot = keys.iter().position(|k| *k == key.trim()).ok_or_else(|| {
            err(format!("unknown key `{}`; expected {}", key.trim(), keys.join(", ")))
        })?;
        if values[slot].replace(value.trim()).is_some() {
            return Err(err(format!("`{}` is given twice", keys[slot])));
        }
    }
    let mut out = [""; N];
    for (i, v) in values.iter().enumerate() {
        out[i] = v.ok_or_else(|| err(format!("missing `{}`", keys[i])))?;
    }
    Ok(out)
}

fn number<T: std::str::FromStr>(text: &str, key: &str, value: &str) -> Result<T, ParseQueryError> {
    value.parse().map_err(|_| ParseQueryError {
        text: text.to_string(),
        problem: format!("`{key}={value}` is not a valid number"),
    })
}

impl std::str::FromStr for LanePose {
    type Err = ParseQueryError;
    /// Parses `lane=3,y=10.5,heading=up`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let [lane, y, heading] = pairs(text, ["lane", "y", "heading"])?;
        let heading = match heading {
            "up" => Heading::Up,
            "down" => Heading::Down,
            other => {
                return Err(ParseQueryError {
                    text: text.to_string(),
                    problem: format!("heading `{other}` must be `up` or `down`"),
                });
            }
        };
        Ok(LanePose { lane: number(text, "lane", lane)?, y_m: number(text, "y", y)?, heading })
    }
}

impl std::str::FromStr for Goal {
    type Err = ParseQueryError;
    /// Parses `row=12,y=45`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let [row, y] = pairs(text, ["row", "y"])?;
        Ok(Goal { row: number(text, "row", row)?, y_m: number(text, "y", y)? })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_poses_and_goals() {
        let pose: LanePose = "lane=3, y=10.5,heading=up".parse().unwrap();
        assert_eq!(pose, LanePose { lane: 3, y_m: 10.5, heading: Heading::Up });
        let goal: Goal = "y=45,row=12".parse().unwrap();
        assert_eq!(goal, Goal { row: 12, y_m: 45.0 });
        for bad in [
            "lane=3,y=1",
            "lane=3,y=1,heading=left",
            "lane=-1,y=1,heading=up",
            "lane=1,y=1,heading=up,x=2",
            "lane=1,lane=2,y=1,heading=up",
            "lane 3",
        ] {
            assert!(bad.parse::<LanePose>().is_err(), "{bad}");
        }
    }
}
