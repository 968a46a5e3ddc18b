//! Planning: from a start pose to a pose that puts the sampled plant on the arm's side.
//!
//! One [`Planner`] trait, one file per planner, selected by [`PlannerKind`]. Every planner
//! answers a [`Query`] with a [`Plan`] of [`Leg`]s (the plan contract, see `plan.rs`) or a
//! typed [`PlanError`]. [`validate`] replays any plan against the field's rules without
//! sharing code with the planners; tests and `furrow bench` check every plan with it.
//!
//! Architecture invariant: planners do no I/O and read no clock. Callers time them.

mod astar;
pub mod dqn;
mod heuristic;
mod plan;
mod plan_error;
mod query;
mod validate;

use std::fmt;
use std::str::FromStr;

use crate::field::Field;

pub use astar::Astar;
pub use heuristic::Heuristic;
pub use plan::{Action, Leg, Plan};
pub use plan_error::PlanError;
pub use query::{Destination, Goal, Heading, ParseQueryError, Pose, Query};
pub use validate::{Violation, validate, validate_to};

/// A path planner bound to one field.
pub trait Planner: Send + Sync {
    fn kind(&self) -> PlannerKind;

    /// Plans a path from `start` to `dest`. Never panics, whatever the input.
    fn plan_to(&self, start: Pose, dest: Destination) -> Result<Plan, PlanError>;

    /// Plans a path for `query`: to a pose beside the goal plant with the arm facing it.
    fn plan(&self, query: &Query) -> Result<Plan, PlanError> {
        self.plan_to(query.start, query.destination())
    }
}

/// The planners furrow has, by the name users write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlannerKind {
    /// The paper's Algorithm 1: a closed-form rule over the two row ends.
    Heuristic,
    /// A* over the implicit lane/row-end/alley graph; optimal on every field.
    Astar,
}

impl PlannerKind {
    pub const ALL: [PlannerKind; 2] = [PlannerKind::Heuristic, PlannerKind::Astar];

    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Heuristic => "heuristic",
            PlannerKind::Astar => "astar",
        }
    }

    /// Builds this planner for `field`. Any per-field precomputation happens here.
    pub fn build(self, field: &Field) -> Box<dyn Planner> {
        match self {
            PlannerKind::Heuristic => Box::new(Heuristic::new(field)),
            PlannerKind::Astar => Box::new(Astar::new(field)),
        }
    }
}

impl serde::Serialize for PlannerKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown planner name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown planner `{name}`; furrow has: heuristic, astar")]
pub struct UnknownPlanner {
    pub name: String,
}

impl FromStr for PlannerKind {
    type Err = UnknownPlanner;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PlannerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownPlanner { name: s.to_string() })
    }
}
