//! `hybrid-astar`: hybrid A* over the field's occupancy grid, for the mission's robot. It
//! sees the headland obstacles, which the lane graph sees only as row switches they
//! obstruct, and plans around them: such a cross carries the path's corners.
//!
//! The paper tried a naive hybrid A* over the whole field at 5 cm a cell and found it too
//! slow to use. [`grid`] rasterizes a field into layers of plant bands and blocked lane
//! segments; [`footprint`] precomputes the cells the robot's wheels cover at each heading
//! bin, so a collision check is a walk over a short list of cell offsets; [`search`] is the
//! A* over poses with the lane graph's heuristic and analytic moves (or without them, the
//! naive search); [`poses`] densifies a found path, checks every pose with the simulator's
//! exact geometry and projects it onto the plan contract's legs.

pub mod coarse;
pub mod footprint;
pub mod grid;
pub mod poses;
pub mod search;

use std::sync::{Arc, Mutex};

use crate::field::Field;
use crate::robot::Robot;

use super::headland::Headlands;
use super::query::check_pose;
use super::{Astar, Destination, LanePose, Plan, PlanError, Planner, PlannerKind, validate_to};
use footprint::{Footprint, HEADING_BINS, LaneTable};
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
    built: Result<Arc<(Grid, Footprint, LaneTable)>, GridError>,
    /// For the search's heuristic, built once rather than per query: the lane graph without
    /// the obstacles, which this planner goes around (so it stays a lower bound).
    astar: Astar,
    /// Which plain row switches the obstacles obstruct (those crosses carry corners).
    headlands: Headlands,
    /// The lane graph with the obstacles, for the search's multi-switch completions (where
    /// the field has obstacles).
    routes: Option<Astar>,
    /// The coarse cells of the obstacle-aware heuristic, where the field has obstacles, and
    /// the distances to the goals planned for most recently.
    coarse: Option<Arc<coarse::Cells>>,
    cache: Arc<Mutex<DistanceCache>>,
    robot: Robot,
    options: Options,
}

/// A goal's poses, by the bits of their coordinates, for the heuristic's cache.
type GoalKey = Vec<(u64, u64)>;

/// The obstacle-aware distances of the goals planned for most recently, oldest first.
type DistanceCache = Vec<(GoalKey, Arc<coarse::Coarse>)>;

/// How many goals' distances the cache keeps.
const CACHED_GOALS: usize = 16;

impl Hybrid {
    /// The planner at the default resolution (5 cm) with the default search options.
    pub fn new(field: &Field, robot: &Robot) -> Hybrid {
        Hybrid::with(field, robot, DEFAULT_RESOLUTION_M, Options::default())
    }

    pub fn with(field: &Field, robot: &Robot, resolution_m: f64, options: Options) -> Hybrid {
        let built = Grid::of(field, robot, resolution_m).map(|grid| {
            let footprint = Footprint::new(robot, resolution_m, HEADING_BINS);
            let lanes = LaneTable::new(field, &grid, &footprint);
            Arc::new((grid, footprint, lanes))
        });
        let open = field.without_obstacles();
        let obstacles = !field.obstacles().is_empty();
        let coarse = built
            .as_ref()
            .ok()
            .filter(|_| obstacles)
            .map(|b| Arc::new(coarse::Cells::new(field, robot, &b.0)));
        Hybrid {
            field: field.clone(),
            built,
            astar: Astar::new(&open, robot),
            headlands: Headlands::new(field, robot),
            routes: obstacles.then(|| Astar::new(field, robot)),
            coarse,
            cache: Arc::new(Mutex::new(Vec::new())),
            robot: *robot,
            options,
        }
    }

    /// The grid, if it could be built.
    pub fn grid(&self) -> Result<&Grid, GridError> {
        self.built.as_ref().map(|b| &b.0).map_err(Clone::clone)
    }

    /// The obstacle-aware distances to `dest`'s poses, from the cache or computed (where the
    /// field has obstacles).
    fn distances(&self, dest: Destination) -> Option<Arc<coarse::Coarse>> {
        let cells = self.coarse.as_ref()?;
        let goals: Vec<(f64, f64)> = dest
            .end_states(&self.field)
            .into_iter()
            .flatten()
            .map(|(lane, _)| (self.field.lane_x_m(lane), dest.y()))
            .collect();
        let key: GoalKey = goals.iter().map(|&(x, y)| (x.to_bits(), y.to_bits())).collect();
        // A poisoned cache only loses its entries.
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, d)) = cache.iter().find(|(k, _)| *k == key) {
            return Some(d.clone());
        }
        let d = Arc::new(cells.distances(&goals));
        if cache.len() >= CACHED_GOALS {
            cache.remove(0);
        }
        cache.push((key, d.clone()));
        Some(d)
    }

    /// The search's path (waypoints and figures) and the plan projected from it.
    pub fn plan_found(
        &self,
        start: LanePose,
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
        let search = Search::new(&self.field, grid, footprint, &self.astar, self.options)
            .with_lanes(&built.2);
        let distances = self.distances(dest);
        let search = match (&distances, &self.routes) {
            (Some(d), Some(routes)) => search.with_coarse(d).with_routes(routes),
            _ => search,
        };
        let found = search.run(start, dest).map_err(|e| fail(e.into()))?;
        let obstructed = |y, a, b| !self.headlands.can_switch(&self.field, y, a, b);
        let plan = poses::project(&self.field, start, &found.poses, dest.y(), obstructed);
        // Never an invalid plan marked ok.
        validate_to(&self.field, &self.robot, start, dest, &plan)
            .map_err(|v| fail(HybridFailure::Rejected(v.to_string())))?;
        Ok((found, plan))
    }
}

impl Planner for Hybrid {
    fn kind(&self) -> PlannerKind {
        PlannerKind::HybridAstar
    }

    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        self.plan_found(start, dest).map(|(_, plan)| plan)
    }
}
