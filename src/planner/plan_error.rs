//! Why a query could not be planned.

/// A planning failure. Bad queries and unreachable goals are errors, never panics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("{what} is {value}; it must be a finite number")]
    NotFinite { what: &'static str, value: f64 },
    #[error("{what} lane {lane} does not exist; this field's lanes are {first}..={last}")]
    NoSuchLane { what: &'static str, lane: u32, first: u32, last: u32 },
    #[error("{what} {y_m} m is outside the rows [0, {length_m}] m")]
    OutsideRows { what: &'static str, y_m: f64, length_m: f64 },
    #[error(
        "the {what} (lane {lane}, y {y_m} m) is inside the blocked segment {from_y_m}..{to_y_m} m"
    )]
    InBlock { what: &'static str, lane: u32, y_m: f64, from_y_m: f64, to_y_m: f64 },
    #[error("goal row {row} does not exist; this field has rows 1..={rows}")]
    NoSuchRow { row: u32, rows: u32 },
    #[error("{target} cannot be reached: {why}")]
    Unreachable { target: String, why: String },
    #[error("the heuristic cannot plan this query ({why}); use the `astar` planner")]
    NeedsAstar { why: String },
    #[error("the `{planner}` planner found no plan: {why}")]
    Policy { planner: &'static str, why: super::dqn::PolicyFailure },
    #[error("the `hybrid-astar` planner found no plan: {why}")]
    Hybrid { why: super::hybrid::HybridFailure },
}

impl PlanError {
    /// The error for a destination that the field alone makes unreachable: no lane to reach
    /// it from exists, or its y lies inside a block in every such lane. `None` otherwise.
    pub(crate) fn unreachable_on_field(
        field: &crate::field::Field,
        dest: super::Destination,
    ) -> Option<PlanError> {
        let states = dest.end_states(field);
        let mut lanes = states.iter().flatten().map(|&(lane, _)| lane).peekable();
        let why = if lanes.peek().is_none() {
            "no lane beside this row exists"
        } else if lanes.all(|lane| field.block_at(lane, dest.y()).is_some()) {
            "it lies inside blocked segments of every lane beside it"
        } else {
            return None;
        };
        Some(PlanError::Unreachable { target: dest.to_string(), why: why.into() })
    }
}
