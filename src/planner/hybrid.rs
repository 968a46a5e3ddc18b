//! `hybrid-astar`: hybrid A* over the field's occupancy grid, for the mission's robot.
//! (Headland obstacles, which only a grid can see, are not yet in field files.)
//!
//! The paper tried a naive hybrid A* over the whole field at 5 cm a cell and found it too
//! slow to use. [`grid`] rasterizes a field into layers of plant bands and blocked lane
//! segments; [`footprint`] precomputes the cells the robot's wheels cover at each heading
//! bin, so a collision check is a walk over a short list of cell offsets; [`search`] is the
//! A* over poses with the lane graph's heuristic and analytic moves (or without them, the
//! naive search); [`poses`] densifies a found path, checks every pose with the simulator's
//! exact geometry and projects it onto the plan contract's legs.

pub mod footprint;
pub mod grid;
pub mod poses;
pub mod search;

use std::sync::Arc;

use crate::field::Field;
use crate::mission::Robot;

use super::query::check_pose;
use super::{Astar, Destination, Plan, PlanError, Planner, PlannerKind, Pose, validate_to};
use footprint::{Footprint, HEADING_BINS};
use grid::{DEFAULT_RESOLUTION_M, Grid, GridError};
use search::{Options, Search, SearchError};

/// Why the hybrid A* planner gave no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HybridFailure {
    #[error(transparent)]
    Grid(#[from] GridError),
    #[error(transparent)]
    Search(#[from] SearchError),
    #[error("its plan breaks the field's rules ({0}), so it is not returned")]
    Rejected(String),
}

/// The hybrid A* planner on one field, for one robot: the grid and the masks are built once.
#[derive(Debug, Clone)]
pub struct Hybrid {
    field: Field,
    built: Result<Arc<(Grid, Footprint)>, GridError>,
    /// For the search's heuristic, built once rather than per query.
    astar: Astar,
    options: Options,
}

impl Hybrid {
    /// The planner at the default resolution (5 cm) with the default search options.
    pub fn new(field: &Field, robot: &Robot) -> Hybrid {
        Hybrid::with(field, robot, DEFAULT_RESOLUTION_M, Options::default())
    }

    pub fn with(field: &Field, robot: &Robot, resolution_m: f64, options: Options) -> Hybrid {
        let built = Grid::of(field, robot, resolution_m)
            .map(|grid| Arc::new((grid, Footprint::new(robot, resolution_m, HEADING_BINS))));
        Hybrid { field: field.clone(), built, astar: Astar::new(field), options }
    }

    /// The grid, if it could be built.
    pub fn grid(&self) -> Result<&Grid, GridError> {
        self.built.as_ref().map(|b| &b.0).map_err(Clone::clone)
    }

    /// The search's path (waypoints and figures) and the plan projected from it.
    pub fn plan_found(
        &self,
        start: Pose,
        dest: Destination,
    ) -> Result<(search::Found, Plan), PlanError> {
        check_pose(&self.field, start, "start")?;
        dest.check(&self.field)?;
        if let Some(e) = PlanError::unreachable_on_field(&self.field, dest) {
            return Err(e);
        }
        let fail = |why: HybridFailure| PlanError::Hybrid { why };
        let built = self.built.as_ref().map_err(|e| fail(e.clone().into()))?;
        let (grid, footprint) = (&built.0, &built.1);
        let search = Search::new(&self.field, grid, footprint, &self.astar, self.options);
        let found = search.run(start, dest).map_err(|e| fail(e.into()))?;
        let plan = poses::project(&self.field, start, &found.poses, dest.y());
        // Never an invalid plan marked ok.
        validate_to(&self.field, start, dest, &plan)
            .map_err(|v| fail(HybridFailure::Rejected(v.to_string())))?;
        Ok((found, plan))
    }
}

impl Planner for Hybrid {
    fn kind(&self) -> PlannerKind {
        PlannerKind::HybridAstar
    }

    fn plan_to(&self, start: Pose, dest: Destination) -> Result<Plan, PlanError> {
        self.plan_found(start, dest).map(|(_, plan)| plan)
    }
}
