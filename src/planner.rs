//! Planning: from a start pose to a pose that puts the sampled plant on the arm's side.
//!
//! One [`Planner`] trait, one file per planner, selected by [`PlannerKind`]. Every planner
//! answers a [`Query`] with a [`Plan`] of [`Leg`]s (the plan contract, see `plan.rs`) or a
//! typed [`PlanError`]. [`validate`] replays any plan against the field's rules without
//! sharing code with the planners; tests and `furrow bench` check every plan with it.
//!
//! Architecture invariant: planners do no I/O and read no clock. Callers time them.

mod astar;
mod crossings;
pub mod dqn;
mod headland;
mod heuristic;
pub mod hybrid;
mod plan;
mod plan_error;
mod query;
mod time_graph;
pub mod tour;
mod validate;

use std::fmt;
use std::str::FromStr;

use crate::field::Field;
use crate::robot::Robot;

pub use astar::Astar;
pub use dqn::{Dqn, Model, ModelError, PolicyFailure, Shipped};
pub use heuristic::Heuristic;
pub use plan::{Action, Corner, Leg, Plan, corners_length_m};
pub use plan_error::PlanError;
pub(crate) use query::check_pose;
pub use query::{Destination, Goal, Heading, LanePose, ParseQueryError, Query};
pub use validate::{Violation, validate, validate_to};

/// A path planner bound to one field.
pub trait Planner: Send + Sync {
    fn kind(&self) -> PlannerKind;

    /// Plans a path from `start` to `dest`. Never panics, whatever the input.
    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError>;

    /// Plans a path for `query`: to a pose beside the goal plant with the arm facing it.
    fn plan(&self, query: &Query) -> Result<Plan, PlanError> {
        self.plan_to(query.start, query.destination())
    }

    /// What this planner's plans are best in: only `astar` built for [`Cost::Time`] plans
    /// for time; every other planner (and `astar` by default) for length.
    fn cost(&self) -> Cost {
        Cost::Length
    }
}

/// What a plan is best in: the metres driven (the paper's measure, and `furrow plan`'s
/// default) or the seconds the robot takes (a mission's default), by the time model
/// ([`crate::timing`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Cost {
    #[default]
    Length,
    Time,
}

impl Cost {
    pub const NAMES: [&'static str; 2] = ["length", "time"];

    pub fn name(self) -> &'static str {
        match self {
            Cost::Length => "length",
            Cost::Time => "time",
        }
    }
}

impl fmt::Display for Cost {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Cost {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl FromStr for Cost {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "length" => Ok(Cost::Length),
            "time" => Ok(Cost::Time),
            _ => Err(format!("unknown cost `{s}`; a plan is best in length or time")),
        }
    }
}

/// The planners furrow has, by the name users write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlannerKind {
    /// The paper's Algorithm 1: a closed-form rule over the two row ends.
    Heuristic,
    /// A* over the implicit lane/row-end/alley graph; optimal on every field.
    Astar,
    /// The shipped Q-network in furrow's goal-relative formulation (`models/dqn`).
    Dqn,
    /// The shipped Q-network in the paper's formulation (`models/dqn-paper`).
    DqnPaper,
    /// Hybrid A* over the field's 5 cm occupancy grid, for the mission's robot.
    HybridAstar,
}

impl PlannerKind {
    pub const ALL: [PlannerKind; 5] = [
        PlannerKind::Heuristic,
        PlannerKind::Astar,
        PlannerKind::Dqn,
        PlannerKind::DqnPaper,
        PlannerKind::HybridAstar,
    ];

    /// The names users write, in [`PlannerKind::ALL`]'s order.
    pub const NAMES: [&'static str; 5] = ["heuristic", "astar", "dqn", "dqn-paper", "hybrid-astar"];

    pub fn name(self) -> &'static str {
        PlannerKind::NAMES[self as usize]
    }

    /// Builds this planner for `field` and `robot` (the robot's size decides which row
    /// switches headland obstacles obstruct; `hybrid-astar` plans with its footprint). Any
    /// per-field precomputation happens here.
    pub fn build(self, field: &Field, robot: &Robot) -> Box<dyn Planner> {
        self.build_for(field, robot, Cost::Length)
    }

    /// [`PlannerKind::build`], best in `cost` where the planner can be (`astar`; the others
    /// plan as they do, for length, and say so by [`Planner::cost`]).
    pub fn build_for(self, field: &Field, robot: &Robot, cost: Cost) -> Box<dyn Planner> {
        match self {
            PlannerKind::Heuristic => Box::new(Heuristic::new(field, robot)),
            PlannerKind::Astar if cost == Cost::Time => Box::new(Astar::fastest(field, robot)),
            PlannerKind::Astar => Box::new(Astar::new(field, robot)),
            PlannerKind::Dqn => Box::new(Dqn::new(self, field, robot, Shipped::Relative.model())),
            PlannerKind::DqnPaper => Box::new(Dqn::new(self, field, robot, Shipped::Paper.model())),
            PlannerKind::HybridAstar => Box::new(hybrid::Hybrid::new(field, robot)),
        }
    }

    /// The model a DQN planner ships with.
    pub fn shipped(self) -> Option<Shipped> {
        match self {
            PlannerKind::Dqn => Some(Shipped::Relative),
            PlannerKind::DqnPaper => Some(Shipped::Paper),
            PlannerKind::Heuristic | PlannerKind::Astar | PlannerKind::HybridAstar => None,
        }
    }

    /// Why this planner cannot plan on `field` at all (the DQN planners: a field with alleys
    /// or blocks, or more rows than they were trained on; hybrid A*: a field too large for
    /// its grid for `robot`), or `None`.
    pub fn unfit(self, field: &Field, robot: &Robot) -> Option<String> {
        if self == PlannerKind::HybridAstar {
            return hybrid::grid::Grid::fits(field, robot, hybrid::grid::DEFAULT_RESOLUTION_M)
                .err()
                .map(|e| e.to_string());
        }
        let shipped = self.shipped()?;
        dqn::fits(&shipped.model(), field).err().map(|e| e.to_string())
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
#[error("unknown planner `{name}`; furrow has: {}", PlannerKind::NAMES.join(", "))]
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
