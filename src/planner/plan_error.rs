//! Why a query could not be planned.

/// A planning failure. Bad queries and unreachable goals are errors, never panics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("{what} is {value}; it must be a finite number")]
    NotFinite { what: &'static str, value: f64 },
    #[error("start lane {lane} does not exist; this field's lanes are {first}..={last}")]
    NoSuchLane { lane: u32, first: u32, last: u32 },
    #[error("{what} {y} m is outside the rows [0, {length_m}] m")]
    OutsideRows { what: &'static str, y: f64, length_m: f64 },
    #[error(
        "the start (lane {lane}, y {y} m) is inside the blocked segment {from_y_m}..{to_y_m} m"
    )]
    StartInBlock { lane: u32, y: f64, from_y_m: f64, to_y_m: f64 },
    #[error("goal row {row} does not exist; this field has rows 1..={rows}")]
    NoSuchRow { row: u32, rows: u32 },
    #[error("goal row {row} at y {y} m cannot be reached: {why}")]
    Unreachable { row: u32, y: f64, why: String },
    #[error("the heuristic cannot plan this query ({why}); use the `astar` planner")]
    NeedsAstar { why: String },
}

impl PlanError {
    /// The error for a goal that the field alone makes unreachable: no lane beside its row
    /// exists, or its y lies inside a block in every lane beside it. `None` otherwise.
    pub(crate) fn goal_unreachable(
        field: &crate::field::Field,
        goal: super::Goal,
    ) -> Option<PlanError> {
        let why = if goal.arm_lanes(field).next().is_none() {
            "no lane beside this row exists"
        } else if goal.arm_lanes(field).all(|(lane, _)| field.block_at(lane, goal.y).is_some()) {
            "it lies inside blocked segments of every lane beside it"
        } else {
            return None;
        };
        Some(PlanError::Unreachable { row: goal.row, y: goal.y, why: why.into() })
    }
}
