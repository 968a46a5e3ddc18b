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

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::{FRAC_PI_2, TAU};

use super::coarse::Coarse;
use super::footprint::{Footprint, LaneTable};
use super::grid::Grid;
use crate::field::Field;
use crate::planner::{Astar, Destination, Heading, Planner, Pose};
use crate::robot::FieldPose;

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
    pub fn run(&self, start: Pose, dest: Destination) -> Result<Found, SearchError> {
        let start = FieldPose {
            x_m: self.field.lane_x_m(start.lane),
            y_m: start.y,
            yaw_rad: yaw_of(start.heading),
        };
        if !self.clear(start) {
            return Err(SearchError::StartNotClear);
        }
        let targets: Vec<Target> = dest
            .end_states(self.field)
            .into_iter()
            .flatten()
            .map(|(lane, h)| Target {
                lane,
                x_m: self.field.lane_x_m(lane),
                y_m: dest.y(),
                yaw_rad: yaw_of(h),
            })
            .filter(|t| self.clear(FieldPose { x_m: t.x_m, y_m: t.y_m, yaw_rad: t.yaw_rad }))
            .collect();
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
        let mut completion: Option<(f64, usize, Vec<FieldPose>, f64)> = None;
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
                let bound = completion.as_ref().map_or(f64::INFINITY, |c| c.0 - g);
                if let Some((rest, metres, cost)) = self.shot(pose, &targets, bound) {
                    completion = Some((g + cost, node, rest, metres));
                }
                let bound = completion.as_ref().map_or(f64::INFINITY, |c| c.0 - g);
                if let Some((rest, metres, cost)) = self.route_shot(pose, dest, bound) {
                    completion = Some((g + cost, node, rest, metres));
                }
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

    fn key(&self, p: FieldPose) -> (i64, i64, usize) {
        let s = self.options.state_m;
        ((p.x_m / s).round() as i64, (p.y_m / s).round() as i64, self.footprint.bin(p.yaw_rad))
    }

    /// The rotation cost of one full turn in place, which the heuristics leave out.
    fn turn_allowance_m(&self) -> f64 {
        self.footprint.bins() as f64 * self.options.rotation_cost_m
    }

    /// Whether `p` is clear on the grid and, with its centre among the rows, on a lane's
    /// centreline (the plan contract's drives follow it).
    fn clear(&self, p: FieldPose) -> bool {
        let on_lane = || (p.x_m - self.field.lane_x_m(self.lane_at(p.x_m))).abs() < 1e-6;
        if self.inside_rows(p.y_m) && !on_lane() {
            return false;
        }
        let Some((col, row)) = self.grid.cell_at(p.x_m, p.y_m) else { return false };
        let key = (col, row, self.footprint.bin(p.yaw_rad));
        if let Some(&known) = self.memo.borrow().get(&key) {
            return known;
        }
        let clear = self.footprint.clear(self.grid, p.x_m, p.y_m, p.yaw_rad);
        self.memo.borrow_mut().insert(key, clear);
        clear
    }

    /// Whether `p` is at target `t`: at its lane centre and y within the goal tolerance, in
    /// the same heading bin.
    fn at(&self, p: FieldPose, t: &Target) -> bool {
        let tol = self.options.goal_tolerance_m + 1e-9;
        (p.x_m - t.x_m).abs() <= tol
            && (p.y_m - t.y_m).abs() <= tol
            && self.footprint.bin(p.yaw_rad) == self.footprint.bin(t.yaw_rad)
    }

    /// Whether the robot at `p` stands among the rows (so faces along them).
    fn among_rows(&self, p: FieldPose) -> bool {
        self.footprint.faces_along(self.footprint.bin(p.yaw_rad)) && self.inside_rows(p.y_m)
    }

    /// Whether y lies among the planted stretches (between the row ends, outside alleys).
    fn inside_rows(&self, y: f64) -> bool {
        y > 0.0
            && y < self.field.row_length_m()
            && !self.field.alleys().iter().any(|a| (y - a.y_m).abs() < a.width_m / 2.0)
    }

    /// The lane whose centre is nearest to x.
    fn lane_at(&self, x: f64) -> u32 {
        let lanes = self.field.lanes();
        let j = (x / self.field.row_spacing_m() + 0.5).round();
        (j.max(f64::from(*lanes.start())) as u32).min(*lanes.end())
    }

    /// The heuristic: a lower bound on the metres still to drive; the larger of the lane
    /// graph's and (where the field has obstacles) the coarse grid's.
    fn h(&self, p: FieldPose, dest: Destination, targets: &[Target]) -> f64 {
        let lanes = self.h_lanes(p, dest, targets);
        match (self.coarse, self.options.guided) {
            (Some(c), true) => lanes.max(c.h(p.x_m, p.y_m)),
            _ => lanes,
        }
    }

    /// The lane graph's heuristic (or, unguided, the straight line).
    fn h_lanes(&self, p: FieldPose, dest: Destination, targets: &[Target]) -> f64 {
        let straight = targets
            .iter()
            .map(|t| (p.x_m - t.x_m).hypot(p.y_m - t.y_m))
            .fold(f64::INFINITY, f64::min);
        if !self.options.guided {
            return straight;
        }
        // To turn at all the robot's centre must be this far beyond a row end; alleys are
        // wide open, so a crossing there needs no margin.
        let margin = self.footprint.turn_margin_m();
        let bin = self.footprint.bin(p.yaw_rad);
        if self.among_rows(p) {
            let heading = if p.yaw_rad.sin() > 0.0 { Heading::Up } else { Heading::Down };
            let pose = Pose { lane: self.lane_at(p.x_m), y: p.y_m, heading };
            let Ok(plan) = self.astar.plan_to(pose, dest) else {
                return straight;
            };
            let straight_in = targets.iter().any(|t| {
                t.lane == pose.lane
                    && self.footprint.bin(t.yaw_rad) == bin
                    && (plan.length_m - (t.y_m - p.y_m).abs()).abs() < 1e-9
            });
            // Without alleys, any other way out of the lane is over a row end: out beyond
            // the margin, and back in.
            let out_and_in =
                if straight_in || !self.field.alleys().is_empty() { 0.0 } else { 2.0 * margin };
            return (plan.length_m + out_and_in).max(straight);
        }
        // Open ground: into a goal lane at a crossing and along it. Over a row end, the last
        // turn is at least the margin beyond it; the lane's centre may be entered up to half a
        // spacing to its side (as far as the lane goes).
        let half = self.field.row_spacing_m() / 2.0;
        let length = self.field.row_length_m();
        let planted = &self.planted;
        let mut best = f64::INFINITY;
        for t in targets {
            let lateral = ((p.x_m - t.x_m).abs() - half).max(0.0);
            // In the goal lane's corridor facing the arm's way: maybe straight in.
            if self.lane_at(p.x_m) == t.lane && self.footprint.bin(t.yaw_rad) == bin {
                best = best.min((p.y_m - t.y_m).abs());
            }
            for &yc in self.field.crossings_y_m() {
                let beyond = if yc <= 0.0 {
                    -margin
                } else if yc >= length {
                    length + margin
                } else {
                    yc
                };
                // Through planted rows the robot only goes along them: lateral and along
                // add up; on one headland or in one alley, the straight line.
                let (lo, hi) = (p.y_m.min(beyond), p.y_m.max(beyond));
                let through_rows = planted.iter().any(|&(a, b)| a < hi && b > lo);
                let to_crossing =
                    if through_rows { lateral + (hi - lo) } else { lateral.hypot(p.y_m - beyond) };
                best = best.min(to_crossing + (beyond - t.y_m).abs());
            }
        }
        // Both are lower bounds, so the larger is.
        best.max(straight)
    }

    /// The moves from `p`, with the metres each drives and the bins it turns in place,
    /// every pose along them clear.
    fn successors(&self, p: FieldPose, targets: &[Target]) -> Vec<(FieldPose, f64, f64)> {
        let o = self.options;
        let mut out = Vec::new();
        if self.among_rows(p) || (self.options.guided && self.along_a_lane(p)) {
            self.lane_moves(p, targets, &mut out);
            if self.among_rows(p) {
                return out;
            }
        }
        let bin = TAU / self.footprint.bins() as f64;
        for dir in [1.0, -1.0] {
            // Straight.
            if let Some(q) = self.sweep(p, dir * o.step_m, 0.0) {
                out.push((q, o.step_m, 0.0));
            }
            // Arcs to either side.
            for side in [1.0, -1.0].into_iter().filter(|_| o.arcs) {
                let turn = side * o.arc_bins as f64 * bin;
                if let Some(q) = self.sweep(p, dir * o.step_m, turn) {
                    out.push((q, o.step_m, 0.0));
                }
            }
        }
        for side in [1.0, -1.0] {
            let q = FieldPose { yaw_rad: (p.yaw_rad + side * bin).rem_euclid(TAU), ..p };
            if self.clear(q) {
                out.push((q, 0.0, 1.0));
            }
        }
        // Lining up with a lane is a move of both searches: the rows are entered on a lane's
        // centreline only.
        self.line_up(p, &mut out);
        if o.guided {
            self.turn_to_cardinals(p, &mut out);
        }
        out
    }

    /// The analytic expansion: from `p`, the lane graph's kind of row change done directly,
    /// if every pose on it is clear: (from among the rows, straight out past the turning
    /// margin at either end or alley), turn to face across the rows, straight to a goal
    /// lane's centre, turn to face the arm's way, straight in to the goal. The shortest clear
    /// one, as the poses after `p` and the metres they drive.
    fn shot(
        &self,
        p: FieldPose,
        targets: &[Target],
        below: f64,
    ) -> Option<(Vec<FieldPose>, f64, f64)> {
        let margin = self.exit_margin_m();
        let length = self.field.row_length_m();
        // Where the turns may happen: here, if the robot may turn here; else out of the rows.
        let mut turn_at: Vec<f64> = Vec::new();
        if self.among_rows(p) || self.along_a_lane(p) {
            turn_at.push(-margin);
            turn_at.push(length + margin);
            turn_at.extend(self.field.alleys().iter().map(|a| a.y_m));
            if self.grid.has_obstacles() {
                // Deeper into the headland, behind an obstacle, half a metre at a time.
                let deepest = self.field.headland_m() - self.footprint.reach_m();
                let mut depth = margin + 0.5;
                while depth <= deepest {
                    turn_at.push(-depth);
                    turn_at.push(length + depth);
                    depth += 0.5;
                }
            }
        }
        // Here: where it may turn, or (among the rows) straight in when no turn is needed.
        turn_at.push(p.y_m);
        // Each candidate's length is known before any check, and the checks are most of a
        // plan's time: check the shortest first and stop at the first clear one (the sort is
        // stable, so ties keep this order).
        let along = p.yaw_rad.cos().abs() <= 1e-6;
        let mut candidates: Vec<(f64, f64, &Target)> = turn_at
            .iter()
            .flat_map(|&y| targets.iter().map(move |t| (y, t)))
            // Getting to another y is a straight drive, so only when facing along the rows.
            .filter(|&(y, _)| along || (y - p.y_m).abs() <= 1e-9)
            .map(|(y, t)| ((y - p.y_m).abs() + (t.x_m - p.x_m).abs() + (t.y_m - y).abs(), y, t))
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        candidates.into_iter().take_while(|c| c.0 < below).find_map(|(metres, y, t)| {
            let poses = self.shot_poses(p, y, t)?;
            let cost = metres + self.rotation_cost(p, &poses);
            (cost < below).then_some((poses, metres, cost))
        })
    }

    /// The rotation cost of the turns in place along `poses` after `p`, as the search
    /// counts it (per bin turned).
    fn rotation_cost(&self, p: FieldPose, poses: &[FieldPose]) -> f64 {
        let bin = TAU / self.footprint.bins() as f64;
        let mut turned = 0.0;
        let mut at = p;
        for q in poses {
            if (q.x_m - at.x_m).hypot(q.y_m - at.y_m) < 1e-12 {
                turned += ((q.yaw_rad - at.yaw_rad).rem_euclid(TAU))
                    .min((at.yaw_rad - q.yaw_rad).rem_euclid(TAU))
                    / bin;
            }
            at = *q;
        }
        turned.round() * self.options.rotation_cost_m
    }

    /// The lane graph's own plan from `p` (in a lane), with its row switches as the robot
    /// drives them, if every pose is clear: a completion that may switch rows more than
    /// once, where an obstacle leaves no single switch to the goal. `routes` plans around
    /// the row switches the obstacles obstruct.
    fn route_shot(
        &self,
        p: FieldPose,
        dest: Destination,
        below: f64,
    ) -> Option<(Vec<FieldPose>, f64, f64)> {
        let routes = self.routes?;
        if !(self.among_rows(p) || self.along_a_lane(p)) {
            return None;
        }
        let length = self.field.row_length_m();
        let heading = if p.yaw_rad.sin() > 0.0 { Heading::Up } else { Heading::Down };
        // From the headland, back to the nearer row end first.
        let y0 = p.y_m.clamp(0.0, length);
        let plan = routes.plan_to(Pose { lane: self.lane_at(p.x_m), y: y0, heading }, dest).ok()?;
        if plan.length_m + (p.y_m - y0).abs() >= below {
            return None;
        }
        let margin = self.exit_margin_m();
        let mut poses = Vec::new();
        let mut at = p;
        let mut metres = 0.0;
        // Straight along the lane to `y`, if clear.
        let drive = |at: FieldPose, y: f64| {
            let q = FieldPose { y_m: y, ..at };
            self.straight_clear(at, q).then_some(q)
        };
        let mut legs =
            vec![crate::planner::Leg::Drive { lane: 0, from_y: p.y_m, to_y: y0, heading }];
        legs.extend(plan.legs.iter().cloned());
        for leg in &legs {
            match *leg {
                crate::planner::Leg::Drive { to_y, .. } => {
                    if (to_y - at.y_m).abs() > 1e-9 {
                        let q = drive(at, to_y)?;
                        metres += (to_y - at.y_m).abs();
                        poses.push(q);
                        at = q;
                    }
                }
                crate::planner::Leg::Cross { y, to_lane, heading, .. } => {
                    let turn_y = if y <= 0.0 {
                        -margin
                    } else if y >= length {
                        length + margin
                    } else {
                        y
                    };
                    let t = Target {
                        lane: to_lane,
                        x_m: self.field.lane_x_m(to_lane),
                        y_m: y,
                        yaw_rad: yaw_of(heading),
                    };
                    let way = self.shot_poses(at, turn_y, &t)?;
                    metres += 2.0 * (turn_y - y).abs() + (t.x_m - at.x_m).abs();
                    at = *way.last()?;
                    poses.extend(way);
                }
            }
        }
        let cost = metres + self.rotation_cost(p, &poses);
        (cost < below).then_some((poses, metres, cost))
    }

    /// One row change of [`Search::shot`]: the poses after `p`, if every one is clear.
    fn shot_poses(&self, p: FieldPose, y_turn: f64, t: &Target) -> Option<Vec<FieldPose>> {
        let mut poses = Vec::new();
        let mut at = p;
        // Straight along the current heading (or its reverse) to the turning y.
        if (y_turn - at.y_m).abs() > 1e-9 {
            let q = FieldPose { y_m: y_turn, ..at };
            self.straight_clear(at, q).then_some(())?;
            poses.push(q);
            at = q;
        }
        if (t.x_m - at.x_m).abs() > 1e-9 {
            let across = if t.x_m > at.x_m { 0.0 } else { std::f64::consts::PI };
            self.rotate_clear(at, across, &mut poses).then_some(())?;
            at = FieldPose { yaw_rad: across, ..at };
            let q = FieldPose { x_m: t.x_m, ..at };
            self.straight_clear(at, q).then_some(())?;
            poses.push(q);
            at = q;
        }
        self.rotate_clear(at, t.yaw_rad, &mut poses).then_some(())?;
        at = FieldPose { yaw_rad: t.yaw_rad.rem_euclid(TAU), ..at };
        let q = FieldPose { y_m: t.y_m, ..at };
        self.straight_clear(at, q).then_some(())?;
        poses.push(q);
        Some(poses)
    }

    /// Turns in place from `p` to `yaw` the shorter way, pushing the pose at each bin, if
    /// every one is clear.
    fn rotate_clear(&self, p: FieldPose, yaw: f64, poses: &mut Vec<FieldPose>) -> bool {
        let bins = self.footprint.bins();
        let step = TAU / bins as f64;
        let (from, to) = (self.footprint.bin(p.yaw_rad), self.footprint.bin(yaw));
        let ccw = (to + bins - from) % bins;
        let (side, turns) = if ccw <= bins / 2 { (1.0, ccw) } else { (-1.0, bins - ccw) };
        for k in 1..=turns {
            let q =
                FieldPose { yaw_rad: (p.yaw_rad + side * k as f64 * step).rem_euclid(TAU), ..p };
            if !self.clear(q) {
                return false;
            }
            poses.push(q);
        }
        true
    }

    /// In place to each of the four headings along and across the rows, every bin on the
    /// way clear (the turns a row change is made of, in one move instead of one bin each).
    fn turn_to_cardinals(&self, p: FieldPose, out: &mut Vec<(FieldPose, f64, f64)>) {
        let quarter = self.footprint.bins() / 4;
        let step = TAU / self.footprint.bins() as f64;
        for k in 0..4 {
            let mut on_the_way = Vec::new();
            let clear = self.rotate_clear(p, (k * quarter) as f64 * step, &mut on_the_way);
            // Itself, or the one-bin rotations the caller already made, are not new moves.
            if clear && let Some(&q) = on_the_way.last().filter(|_| on_the_way.len() > 1) {
                let yaw = (k * quarter) as f64 * step;
                out.push((FieldPose { yaw_rad: yaw, ..q }, 0.0, on_the_way.len() as f64));
            }
        }
    }

    /// Whether p faces along the rows at a lane centre (on open ground, about to enter).
    fn along_a_lane(&self, p: FieldPose) -> bool {
        let x = self.field.lane_x_m(self.lane_at(p.x_m));
        self.footprint.faces_along(self.footprint.bin(p.yaw_rad)) && (p.x_m - x).abs() < 1e-6
    }

    /// Along the lane: straight steps, and (guided) straight to the goal or out of the rows.
    fn lane_moves(&self, p: FieldPose, targets: &[Target], out: &mut Vec<(FieldPose, f64, f64)>) {
        let o = self.options;
        let up = p.yaw_rad.sin() > 0.0;
        let yaw = yaw_of(if up { Heading::Up } else { Heading::Down });
        let mut ends: Vec<f64> = vec![p.y_m + o.step_m, p.y_m - o.step_m];
        if o.guided {
            // Out of the rows far enough to turn: the footprint's reach beyond the row end
            // or alley edge.
            let reach = self.exit_margin_m();
            let length = self.field.row_length_m();
            ends.push(-reach);
            ends.push(length + reach);
            for a in self.field.alleys() {
                ends.push(a.y_m);
            }
            for t in targets {
                if (t.x_m - p.x_m).abs() < 1e-6
                    && self.footprint.bin(t.yaw_rad) == self.footprint.bin(yaw)
                {
                    ends.push(t.y_m);
                }
            }
        }
        for y in ends {
            let dy = y - p.y_m;
            if dy.abs() < 1e-9 {
                continue;
            }
            let q = FieldPose { x_m: p.x_m, y_m: y, yaw_rad: yaw };
            if self.straight_clear(p, q) {
                out.push((q, dy.abs(), 0.0));
            }
        }
    }

    /// How far beyond a row end the robot's centre goes before it turns, so that it may
    /// face any way there: the masks' reach, rounded up to a state cell.
    fn exit_margin_m(&self) -> f64 {
        let s = self.options.state_m;
        (self.footprint.clear_of_rows_m() / s).ceil() * s
    }

    /// On open ground facing across the rows: straight to the nearest lane centre on either
    /// side.
    fn line_up(&self, p: FieldPose, out: &mut Vec<(FieldPose, f64, f64)>) {
        let bin = self.footprint.bin(p.yaw_rad);
        let across = [self.footprint.bin(0.0), self.footprint.bin(std::f64::consts::PI)];
        if !across.contains(&bin) {
            return;
        }
        let s = self.field.row_spacing_m();
        let lanes = self.field.lanes();
        let j = p.x_m / s + 0.5;
        for lane in [j.floor(), j.ceil(), j.floor() - 1.0, j.ceil() + 1.0] {
            if lane < f64::from(*lanes.start()) || lane > f64::from(*lanes.end()) {
                continue;
            }
            let x = self.field.lane_x_m(lane as u32);
            let dx = x - p.x_m;
            if dx.abs() < 1e-9 {
                continue;
            }
            let q = FieldPose { x_m: x, ..p };
            if self.straight_clear(p, q) {
                out.push((q, dx.abs(), 0.0));
            }
        }
    }

    /// Whether every pose on the straight line from p to q (same yaw) is clear, checked
    /// every grid cell.
    fn straight_clear(&self, p: FieldPose, q: FieldPose) -> bool {
        if let Some(table) = self.lanes
            && p.x_m == q.x_m
            && self.footprint.faces_along(self.footprint.bin(q.yaw_rad))
        {
            let lane = self.lane_at(p.x_m);
            let on_lane = (p.x_m - self.field.lane_x_m(lane)).abs() < 1e-6;
            let rows = (self.grid.cell_at(p.x_m, p.y_m), self.grid.cell_at(q.x_m, q.y_m));
            if on_lane
                && let (Some((_, r0)), Some((_, r1))) = rows
                && let Some(clear) = table.clear(lane, q.yaw_rad.sin() > 0.0, r0, r1)
            {
                return clear;
            }
        }
        let d = (q.x_m - p.x_m).hypot(q.y_m - p.y_m);
        let n = (d / self.grid.resolution_m()).ceil().max(1.0) as usize;
        (1..=n).all(|i| {
            let t = i as f64 / n as f64;
            self.clear(FieldPose {
                x_m: p.x_m + t * (q.x_m - p.x_m),
                y_m: p.y_m + t * (q.y_m - p.y_m),
                yaw_rad: q.yaw_rad,
            })
        })
    }

    /// The pose after driving `distance` (negative: reverse) while turning by `turn` (0:
    /// straight), if every pose on the way is clear.
    fn sweep(&self, p: FieldPose, distance: f64, turn: f64) -> Option<FieldPose> {
        let n = (distance.abs() / self.grid.resolution_m()).ceil().max(1.0) as usize;
        let mut q = p;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            q = advance(p, distance * t, turn * t);
            if !self.clear(q) {
                return None;
            }
        }
        Some(FieldPose { yaw_rad: q.yaw_rad.rem_euclid(TAU), ..q })
    }
}

/// The pose after driving `distance` along an arc that turns by `turn` (a straight line when
/// `turn` is 0).
fn advance(p: FieldPose, distance: f64, turn: f64) -> FieldPose {
    if turn.abs() < 1e-12 {
        return FieldPose {
            x_m: p.x_m + distance * p.yaw_rad.cos(),
            y_m: p.y_m + distance * p.yaw_rad.sin(),
            ..p
        };
    }
    // Radius distance / turn; the chord from the arc's geometry.
    let r = distance / turn;
    let yaw = p.yaw_rad + turn;
    FieldPose {
        x_m: p.x_m + r * (yaw.sin() - p.yaw_rad.sin()),
        y_m: p.y_m - r * (yaw.cos() - p.yaw_rad.cos()),
        yaw_rad: yaw,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::Goal;
    use crate::robot::Robot;

    fn sample(row: u32, y: f64) -> Destination {
        Destination::Sample(Goal { row, y })
    }

    fn setup(yaml: &str, res: f64) -> (Field, Grid, Footprint) {
        let field = Field::from_yaml_str(yaml, "t").expect("valid");
        let robot = Robot::AMIGA;
        let grid = Grid::of(&field, &robot, res).expect("grid");
        let footprint = Footprint::new(&robot, res, super::super::footprint::HEADING_BINS);
        (field, grid, footprint)
    }

    /// 8 rows 2.38 m apart (the paper's spacing), 30 m long, no outer lanes.
    const SMALL: &str =
        "name: s\nrows: 8\nrow_spacing_m: 2.38\nrow_length_m: 30.0\nouter_lanes: false\n";

    #[test]
    fn arcs_turn_by_their_angle_and_keep_their_length() {
        let p = FieldPose { x_m: 1.0, y_m: 2.0, yaw_rad: 0.0 };
        let q = advance(p, 1.0, FRAC_PI_2);
        // A quarter circle of radius 2/pi.
        let r = 2.0 / std::f64::consts::PI;
        assert!((q.x_m - (1.0 + r)).abs() < 1e-12 && (q.y_m - (2.0 + r)).abs() < 1e-12);
        assert!((q.yaw_rad - FRAC_PI_2).abs() < 1e-12);
        let back = advance(p, -0.5, 0.0);
        assert!((back.x_m - 0.5).abs() < 1e-12 && back.y_m == 2.0);
    }

    #[test]
    fn straight_along_a_lane_is_the_lane_graphs_length() {
        let (field, grid, footprint) = setup(SMALL, 0.05);
        let astar = Astar::new(&field, &Robot::AMIGA);
        let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
        // Lane 3 facing up, goal row 3 at 20 m: drive straight up 15 m.
        let found = search
            .run(Pose { lane: 3, y: 5.0, heading: Heading::Up }, sample(3, 20.0))
            .expect("found");
        assert!((found.driven_m - 15.0).abs() < 1e-9, "{}", found.driven_m);
        assert!(found.expanded < 10, "{}", found.expanded);
    }

    #[test]
    fn a_lane_change_goes_over_the_headland_and_every_pose_is_clear() {
        let (field, grid, footprint) = setup(SMALL, 0.05);
        let robot = Robot::AMIGA;
        let astar = Astar::new(&field, &Robot::AMIGA);
        let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
        let start = Pose { lane: 2, y: 4.0, heading: Heading::Up };
        let goal = Goal { row: 6, y: 6.0 };
        let found = search.run(start, Destination::Sample(goal)).expect("found");
        let optimum = crate::planner::PlannerKind::Astar
            .build(&field, &Robot::AMIGA)
            .plan_to(start, Destination::Sample(goal))
            .expect("astar")
            .length_m;
        // Out of the rows at the bottom (4 m plus the turning margin, twice), across, in.
        assert!(found.driven_m >= optimum - 1e-9, "{} < {optimum}", found.driven_m);
        assert!(found.driven_m <= optimum + 4.0 * 2.0 + 2.0, "{} vs {optimum}", found.driven_m);
        for p in &found.poses {
            let exact = crate::robot::clearance::check(&field, &robot, *p);
            assert_eq!(exact.violated_row, None, "{p:?}");
        }
        let last = found.poses.last().expect("poses");
        assert!((last.y_m - 6.0).abs() < 0.06);
    }

    #[test]
    fn the_naive_search_finds_the_same_kind_of_path_with_far_more_nodes() {
        // Lanes 2.5 m apart, so that the naive search's half-metre steps reach their centres.
        let yaml = "name: s\nrows: 4\nrow_spacing_m: 2.5\nrow_length_m: 8.0\nouter_lanes: false\nheadland_m: 4.0\n";
        let (field, grid, footprint) = setup(yaml, 0.1);
        let start = Pose { lane: 1, y: 3.0, heading: Heading::Up };
        let goal = Goal { row: 3, y: 4.0 };
        let astar = Astar::new(&field, &Robot::AMIGA);
        let guided = Search::new(&field, &grid, &footprint, &astar, Options::default());
        let naive = Options { guided: false, max_nodes: 400_000, ..Options::default() };
        let naive = Search::new(&field, &grid, &footprint, &astar, naive);
        let a = guided.run(start, Destination::Sample(goal)).expect("guided");
        let b = naive.run(start, Destination::Sample(goal)).expect("naive");
        assert!(b.expanded > a.expanded, "{} vs {}", b.expanded, a.expanded);
    }

    #[test]
    fn plans_on_a_small_field_are_astars_and_every_pose_passes_the_exact_check() {
        use rand::{Rng, SeedableRng};
        let (field, grid, footprint) = setup(SMALL, 0.05);
        let robot = Robot::AMIGA;
        let astar = Astar::new(&field, &Robot::AMIGA);
        let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
        let astar = crate::planner::PlannerKind::Astar.build(&field, &Robot::AMIGA);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..40 {
            let heading = if rng.random_bool(0.5) { Heading::Up } else { Heading::Down };
            let start =
                Pose { lane: rng.random_range(1..=7), y: rng.random_range(0.0..30.0), heading };
            let goal = Goal { row: rng.random_range(1..=8), y: rng.random_range(0.0..30.0) };
            let found = search.run(start, Destination::Sample(goal)).expect("found");
            let poses = super::super::poses::densify(&found.poses, 0.05, TAU / 72.0);
            super::super::poses::check(&field, &robot, &poses, 1e-6)
                .unwrap_or_else(|e| panic!("{start:?} -> {goal:?}: {e}"));
            let plan =
                super::super::poses::project(&field, start, &found.poses, goal.y, |_, _, _| false);
            let dest = Destination::Sample(goal);
            let length = crate::planner::validate_to(&field, &Robot::AMIGA, start, dest, &plan)
                .unwrap_or_else(|v| panic!("{start:?} -> {goal:?}: {v}\n{plan:?}"));
            let best = astar.plan_to(start, dest).expect("astar").length_m;
            assert!((length - best).abs() < 1e-6, "{start:?} -> {goal:?}: {length} vs {best}");
        }
    }

    #[test]
    fn an_unclear_start_and_a_tiny_budget_are_errors() {
        let (field, grid, footprint) = setup(SMALL, 0.05);
        let tiny = Options { max_nodes: 3, guided: false, ..Options::default() };
        let astar = Astar::new(&field, &Robot::AMIGA);
        let search = Search::new(&field, &grid, &footprint, &astar, tiny);
        let start = Pose { lane: 2, y: 4.0, heading: Heading::Up };
        let goal = sample(6, 6.0);
        assert_eq!(search.run(start, goal), Err(SearchError::Budget { nodes: 3 }));
        // A goal inside a blocked stretch of both its lanes.
        let yaml = format!(
            "{SMALL}blocked:\n  - {{ lane: 5, from_y_m: 2.0, to_y_m: 9.0 }}\n  - {{ lane: 6, from_y_m: 2.0, to_y_m: 9.0 }}\n"
        );
        let (field, grid, footprint) = setup(&yaml, 0.05);
        let astar = Astar::new(&field, &Robot::AMIGA);
        let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
        assert_eq!(search.run(start, goal), Err(SearchError::GoalNotClear));
        let inside = Pose { lane: 5, y: 5.0, heading: Heading::Up };
        assert_eq!(search.run(inside, goal), Err(SearchError::StartNotClear));
    }
}
