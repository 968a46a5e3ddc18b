//! The search: A* over continuous poses `(x, y, yaw)` binned into grid cells and heading
//! bins, expanded by motion primitives, every pose along a primitive checked by the
//! footprint masks.
//!
//! Primitives. Among the rows the robot only drives straight along its lane, forward or in
//! reverse (it turns only on headlands and in alleys, `Footprint::clear` says so), and it
//! enters the rows on a lane's centreline only. On open ground: straight steps forward and in
//! reverse, rotation in place by one bin, and lining up with the nearest lane centres; arcs
//! forward and in reverse to either side (each turning three bins over `step_m`) only with
//! [`Options::arcs`], since the row switch the robot drives is lines and turns in place.
//!
//! What makes it practical ([`Options::guided`]; off, it is the naive search the paper
//! measured):
//! - the heuristic is the larger of two lower bounds: the lane graph's (from a pose among the
//!   rows, `astar`'s optimum without the obstacles from that lane; from open ground, the
//!   shortest way into a goal lane through a row end or an alley and along it) and, where
//!   the field has obstacles, the coarse grid's obstacle-aware distance (`coarse.rs`);
//!   without guidance it is the straight-line distance to the nearer goal pose;
//! - analytic moves along a lane: from a pose among the rows facing along them, one
//!   primitive drives straight to the goal (in a goal lane, facing the arm's way), or out of
//!   the rows at either end or alley edge, where the next turn can start, instead of
//!   `step_m` at a time; on open ground facing across the rows, one primitive lines the
//!   robot up with the nearest lane centres to either side, and another turns it in place to
//!   face along or across the rows;
//! - analytic completions: from each expanded pose, the lane graph's kind of row change done
//!   directly (at the row ends, in the alleys, and deeper into a headland behind an
//!   obstacle), and, where the field has obstacles, the obstacle-aware lane graph's whole
//!   plan; the cheapest completion is taken once it is within [`Options::bound`] of the open
//!   list's least f, or after [`Options::improve_nodes`] more nodes;
//! - drives along a lane are checked in O(1) by the lane tables, and every grid answer is
//!   memoised for the search.
//!
//! Costs are metres driven, plus `rotation_cost_m` per bin turned in place (so the search
//! does not dither); the heuristics ignore rotation, so they stay lower bounds.
//!
//! The files: this one holds the options, the results and the search loop ([`Search::run`]);
//! `search/heuristic.rs` the lower bounds the open list is ordered by; `search/moves.rs` the
//! motion primitives; `search/completion.rs` the analytic completions; `search/clearance.rs`
//! the memoised grid queries every move and completion is checked by.

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::FRAC_PI_2;

use super::coarse::Coarse;
use super::footprint::{Footprint, LaneTable};
use super::grid::Grid;
use crate::field::Field;
use crate::planner::{Astar, Destination, Heading, LanePose};
use crate::robot::FieldPose;

mod clearance;
mod completion;
mod heuristic;
mod moves;
#[cfg(test)]
mod tests;

/// How to search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Length of one open-ground primitive.
    pub step_m: f64,
    /// Bins an arc turns over one step.
    pub arc_bins: usize,
    /// Whether open ground has arcs among its moves. Off by default: the row switch the
    /// robot drives (`control::pid`) is straight lines and turns in place, and a path of
    /// those is one the robot can follow around an obstacle as it was planned.
    pub arcs: bool,
    pub rotation_cost_m: f64,
    /// Poses are the same search state within this many metres (and the same heading bin).
    pub state_m: f64,
    /// A pose this near a goal pose (in x and in y, with the same heading bin) has arrived.
    pub goal_tolerance_m: f64,
    /// Expanded nodes before the search gives up.
    pub max_nodes: usize,
    /// An analytic completion is taken once it costs at most this many times the least
    /// cost any open node could still lead to, plus one full turn's rotation cost (1:
    /// optimal on the search's moves but for the rotations). Without
    /// obstacles the first completion is the lane graph's optimum and is taken at once;
    /// around an obstacle the lower bound is loose, and proving the optimum would mean
    /// expanding every pose and heading near it.
    pub bound: f64,
    /// Nodes expanded after the first completion in search of a cheaper one before the
    /// cheapest found is taken anyway. Around an obstacle the heuristics can be far below
    /// the optimum, and proving `bound` would take most of a field's poses; this keeps the
    /// worst case to a fraction of a second (an anytime search, cut by nodes, not by the
    /// clock, so the result does not depend on the machine).
    pub improve_nodes: usize,
    /// The lane-graph heuristic and the analytic moves (off: the naive search).
    pub guided: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            step_m: 0.5,
            arc_bins: 3,
            arcs: false,
            rotation_cost_m: 0.05,
            state_m: 0.1,
            goal_tolerance_m: 0.15,
            max_nodes: 2_000_000,
            bound: 1.1,
            improve_nodes: 20_000,
            guided: true,
        }
    }
}

/// Why the search found no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    #[error("the start pose is not clear: a wheel on the plants, or in a blocked segment")]
    StartNotClear,
    #[error("no goal pose is clear")]
    GoalNotClear,
    #[error("no path within {nodes} expanded nodes; raise the budget or coarsen the grid")]
    Budget { nodes: usize },
    #[error("no path exists on this grid")]
    NoPath,
}

/// A found path: the poses, from the start to a goal pose, and the search's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub poses: Vec<FieldPose>,
    /// Metres driven along `poses`.
    pub driven_m: f64,
    pub expanded: usize,
}

/// One goal pose: a lane's centre at the goal's y, facing the arm's way.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    lane: u32,
    x_m: f64,
    y_m: f64,
    yaw_rad: f64,
}

/// The search on one grid.
#[derive(Debug)]
pub struct Search<'a> {
    field: &'a Field,
    grid: &'a Grid,
    footprint: &'a Footprint,
    /// The lane graph's planner on the same field, for the heuristic.
    astar: &'a Astar,
    /// The obstacle-aware distances to this search's goal, where the field has obstacles.
    coarse: Option<&'a Coarse>,
    /// Which stretches of the lanes are clear, for drives along them.
    lanes: Option<&'a LaneTable>,
    /// The lane graph around the obstacles' row switches, for completions that switch rows
    /// more than once (where the field has obstacles).
    routes: Option<&'a Astar>,
    /// The grid's answers so far, by cell and heading bin: a search checks the same poses
    /// many times over (every rotation in place, every candidate completion).
    memo: RefCell<HashMap<(usize, usize, usize), bool>>,
    /// The field's planted stretches, `[from, to]` along y.
    planted: Vec<(f64, f64)>,
    options: Options,
}

/// An analytic completion as `run` keeps it: its total cost, the node it leaves from, the
/// poses after that node and the metres they drive.
type Completion = (f64, usize, Vec<FieldPose>, f64);

#[derive(Debug, Clone, Copy)]
struct Node {
    pose: FieldPose,
    g: f64,
    /// Metres driven (g without the rotation costs).
    driven_m: f64,
    parent: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    node: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // A min-heap on f; ties to the later node (deeper, nearer the goal).
        other.f.total_cmp(&self.f).then(self.node.cmp(&other.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The yaw of a heading along the lanes.
pub fn yaw_of(heading: Heading) -> f64 {
    match heading {
        Heading::Up => FRAC_PI_2,
        Heading::Down => -FRAC_PI_2,
    }
}

impl<'a> Search<'a> {
    /// A search on `grid`; `astar` must be built for `field`.
    pub fn new(
        field: &'a Field,
        grid: &'a Grid,
        footprint: &'a Footprint,
        astar: &'a Astar,
        options: Options,
    ) -> Search<'a> {
        Search {
            field,
            grid,
            footprint,
            astar,
            coarse: None,
            lanes: None,
            routes: None,
            memo: RefCell::new(HashMap::new()),
            planted: field.planted_stretches(),
            options,
        }
    }

    /// This search with completions along the lane graph's plans of `routes` (built for the
    /// same field, with its obstacles).
    pub fn with_routes(self, routes: &'a Astar) -> Search<'a> {
        Search { routes: Some(routes), ..self }
    }

    /// This search with drives along the lanes checked by `lanes` (built for the same field,
    /// grid and footprint) instead of pose by pose.
    pub fn with_lanes(self, lanes: &'a LaneTable) -> Search<'a> {
        Search { lanes: Some(lanes), ..self }
    }

    /// This search with the obstacle-aware heuristic too: `coarse` must hold the distances
    /// to the goal the search will be run for.
    pub fn with_coarse(self, coarse: &'a Coarse) -> Search<'a> {
        Search { coarse: Some(coarse), ..self }
    }

    /// A path from `start` to `dest`: a pose with a goal's plant on the arm's side, or a
    /// given pose.
    pub fn run(&self, start: LanePose, dest: Destination) -> Result<Found, SearchError> {
        let start = FieldPose {
            x_m: self.field.lane_x_m(start.lane),
            y_m: start.y_m,
            yaw_rad: yaw_of(start.heading),
        };
        if !self.clear(start) {
            return Err(SearchError::StartNotClear);
        }
        let targets = self.targets(dest);
        if targets.is_empty() {
            return Err(SearchError::GoalNotClear);
        }
        let mut nodes = vec![Node { pose: start, g: 0.0, driven_m: 0.0, parent: usize::MAX }];
        let mut open = BinaryHeap::new();
        let mut best: HashMap<(i64, i64, usize), f64> = HashMap::new();
        open.push(Open { f: self.h(start, dest, &targets), node: 0 });
        let mut expanded = 0;
        // The cheapest analytic completion so far: its total cost, the node it leaves from,
        // the poses after that node and the metres they drive. It is the answer once no open
        // node could lead to one cheaper by more than the bound allows (an obstacle can make
        // the first completion found a long way round). The open list's least f is a lower
        // bound on the optimum, so the answer costs at most `bound` times the optimum, plus
        // one full turn's rotation cost, which the heuristics do not count.
        let mut completion: Option<Completion> = None;
        // When the first completion was found, in expanded nodes.
        let mut completion_at: Option<usize> = None;
        loop {
            let next_f = open.peek().map_or(f64::INFINITY, |o: &Open| o.f);
            let done_improving =
                completion_at.is_some_and(|at| expanded - at >= self.options.improve_nodes);
            let near_enough = self.options.bound * next_f + self.turn_allowance_m() + 1e-9;
            if let Some((_, at, rest, metres)) =
                completion.take_if(|c| c.0 <= near_enough || done_improving)
            {
                let mut found = self.found(&nodes, at, expanded);
                found.poses.extend(rest);
                found.driven_m += metres;
                return Ok(found);
            }
            let Some(Open { node, .. }) = open.pop() else { break };
            let Node { pose, g, driven_m, .. } = nodes[node];
            if let Some(&b) = best.get(&self.key(pose))
                && b < g - 1e-9
            {
                continue;
            }
            if targets.iter().any(|t| self.at(pose, t)) {
                return Ok(self.found(&nodes, node, expanded));
            }
            expanded += 1;
            if expanded > self.options.max_nodes {
                return Err(SearchError::Budget { nodes: self.options.max_nodes });
            }
            if self.options.guided {
                self.complete(node, pose, g, dest, &targets, &mut completion);
                if completion.is_some() {
                    completion_at.get_or_insert(expanded);
                }
            }
            for (next, metres, turned) in self.successors(pose, &targets) {
                let g2 = g + metres + turned * self.options.rotation_cost_m;
                let key = self.key(next);
                if best.get(&key).is_some_and(|&b| b <= g2 + 1e-9) {
                    continue;
                }
                best.insert(key, g2);
                let driven_m = driven_m + metres;
                nodes.push(Node { pose: next, g: g2, driven_m, parent: node });
                open.push(Open { f: g2 + self.h(next, dest, &targets), node: nodes.len() - 1 });
            }
        }
        Err(SearchError::NoPath)
    }

    /// The goal poses of `dest` that are clear: a lane's centre at the goal's y, facing the
    /// arm's way.
    fn targets(&self, dest: Destination) -> Vec<Target> {
        dest.end_states(self.field)
            .into_iter()
            .flatten()
            .map(|(lane, h)| Target {
                lane,
                x_m: self.field.lane_x_m(lane),
                y_m: dest.y(),
                yaw_rad: yaw_of(h),
            })
            .filter(|t| self.clear(FieldPose { x_m: t.x_m, y_m: t.y_m, yaw_rad: t.yaw_rad }))
            .collect()
    }

    /// Replaces `completion` with the expanded node's analytic completions where they are
    /// cheaper: the single row change first, then the lane graph's plan around the
    /// obstacles, each looked for only below the cost to beat.
    fn complete(
        &self,
        node: usize,
        pose: FieldPose,
        g: f64,
        dest: Destination,
        targets: &[Target],
        completion: &mut Option<Completion>,
    ) {
        let bound = completion.as_ref().map_or(f64::INFINITY, |c| c.0 - g);
        if let Some((rest, metres, cost)) = self.shot(pose, targets, bound) {
            *completion = Some((g + cost, node, rest, metres));
        }
        let bound = completion.as_ref().map_or(f64::INFINITY, |c| c.0 - g);
        if let Some((rest, metres, cost)) = self.route_shot(pose, dest, bound) {
            *completion = Some((g + cost, node, rest, metres));
        }
    }

    fn found(&self, nodes: &[Node], mut at: usize, expanded: usize) -> Found {
        let mut poses = Vec::new();
        let driven_m = nodes[at].driven_m;
        while at != usize::MAX {
            poses.push(nodes[at].pose);
            at = nodes[at].parent;
        }
        poses.reverse();
        Found { poses, driven_m, expanded }
    }
}
