//! Graph A* over the paper's implicit lane graph ("Graph Search Formulation").
//!
//! Nodes: the start, every lane at every crossing (row end or alley centre), and the goal
//! states (the goal's y in a lane beside the goal row, facing so the arm reaches it). There is
//! no occupancy grid; edges are generated on demand:
//! - start -> the crossing below and above it in the start lane, and straight to the goal if
//!   the robot already stands in a goal lane facing the right way;
//! - crossing -> the next crossing up or down, through the nearest lane on each side of the
//!   current lane whose segment is open (a lateral move along the crossing plus a drive);
//! - crossing -> goal, from the crossings just below and above the goal's y.
//!
//! Only the nearest open lane on each side needs an edge: for any route that goes from lane
//! `a` through segment `k` to lane `b`, the lateral cost `|a - m| + |m - b|` of the lane `m`
//! it drives through is never less than that of the nearest open lane to `a` on one side.
//! So each node has at most six edges, whatever the field's width, and a binary search over
//! the runs of closed lanes finds each one.
//!
//! The heuristic, `|lane - g|·s + |y - goal y|` to the nearer goal lane `g`, is the exact
//! remaining cost when no block is in the way, and it is consistent, so A* returns optimal
//! plans and on most queries expands only the nodes of one optimal path.
//!
//! Built by [`Astar::fastest`], the planner minimises time instead, over the lane graph in
//! time ([`super::time_graph`]).

use ordered_float::OrderedFloat;
use pathfinding::directed::astar::astar;

use super::crossings::bracket;
use super::headland::Headlands;
use super::plan::PlanBuilder;
use super::time_graph::{Metric, TimeGraph};
use super::{Cost, Destination, Heading, LanePose, Plan, PlanError, Planner, PlannerKind};
use crate::field::Field;
use crate::robot::Robot;
use crate::timing::TimeModel;

type Metres = OrderedFloat<f64>;

/// No open lane on that side.
const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Node {
    Start,
    /// Lane `lane` at crossing number `level` (an index into the field's crossings), facing
    /// `heading`. The heading matters only where an obstacle forbids turning around at a row
    /// end; elsewhere a row switch sets it freely.
    At {
        lane: u32,
        level: u32,
        heading: Heading,
    },
    /// The goal's y in lane `lane` (the goal heading follows from the lane).
    Goal {
        lane: u32,
    },
}

/// The A* planner with its per-field tables.
#[derive(Debug, Clone)]
pub struct Astar {
    field: Field,
    /// For each segment `k` (between crossings `k` and `k + 1`): the runs of consecutive lanes
    /// that a block closes there, as inclusive `(first, last)` pairs, ascending. Memory grows
    /// with the number of blocks, not with the field's width.
    closed_runs: Vec<Vec<(u32, u32)>>,
    /// Which row switches the headland obstacles leave possible.
    headlands: Headlands,
    /// The lane graph in time, when this planner minimises time.
    time: Option<TimeGraph>,
}

impl Astar {
    /// The planner for `field` and `robot`, whose size decides which row switches the
    /// headland obstacles obstruct.
    pub fn new(field: &Field, robot: &Robot) -> Self {
        let headlands = Headlands::new(field, robot);
        let field = &super::headland::lane_graph_field(field, robot);
        let crossings_y_m = field.crossings_y_m();
        let closed_runs = crossings_y_m
            .windows(2)
            .map(|seg| {
                let mut closed: Vec<u32> = field
                    .blocked()
                    .iter()
                    .filter(|b| field.drive_blocked(b.lane, seg[0], seg[1]))
                    .map(|b| b.lane)
                    .collect();
                closed.sort_unstable();
                closed.dedup();
                let mut runs: Vec<(u32, u32)> = Vec::new();
                for lane in closed {
                    match runs.last_mut() {
                        Some((_, last)) if *last + 1 == lane => *last = lane,
                        _ => runs.push((lane, lane)),
                    }
                }
                runs
            })
            .collect();
        Astar { field: field.clone(), closed_runs, headlands, time: None }
    }

    /// The planner for `field` and `robot` that minimises time, the time model's
    /// ([`crate::timing`]): every drive from rest to rest, every row switch as the PID
    /// manoeuvre drives it.
    pub fn fastest(field: &Field, robot: &Robot) -> Self {
        let mut astar = Astar::new(field, robot);
        let metric = Metric::Time(Box::new(TimeModel::of(robot)));
        astar.time = Some(TimeGraph::new(&astar.field, astar.headlands.clone(), metric));
        astar
    }

    /// The fastest plan from `start` to `dest` and its seconds, over the time graph; the
    /// checks are [`Planner::plan_to`]'s.
    fn plan_fastest(&self, graph: &TimeGraph, start: LanePose, dest: Destination) -> Option<Plan> {
        let y_m = dest.y();
        let targets: Vec<LanePose> = dest
            .end_states(&self.field)
            .into_iter()
            .flatten()
            .map(|(lane, heading)| LanePose { lane, y_m, heading })
            .collect();
        if targets.is_empty() {
            return None;
        }
        let reach = graph.reach_to(start, &targets);
        targets
            .into_iter()
            .filter_map(|to| reach.plan(to))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(plan, _)| plan)
    }

    /// The error for a destination no route reaches.
    fn unreachable(&self, dest: Destination) -> PlanError {
        let f = &self.field;
        let obstacles = [0.0, f.row_length_m()].map(|y_m| self.headlands.names_at(f, y_m));
        let obstacles: Vec<&str> =
            obstacles.iter().map(String::as_str).filter(|n| !n.is_empty()).collect();
        let why = if obstacles.is_empty() {
            "blocked segments cut every route to it".to_string()
        } else {
            format!(
                "blocked segments and the headland obstacles ({}) cut every route of the lane graph's row switches; `hybrid-astar` can plan around the obstacles",
                obstacles.join(", ")
            )
        };
        PlanError::Unreachable { target: dest.to_string(), why }
    }

    /// The nearest lanes on either side of `lane` (inclusive) through which segment `k` is
    /// open, or [`NONE`] where the field has no such lane: O(log runs).
    fn open_lanes(&self, k: usize, lane: u32) -> [u32; 2] {
        let runs = &self.closed_runs[k];
        let at = runs.partition_point(|&(_, last)| last < lane);
        match runs.get(at) {
            Some(&(first, last)) if first <= lane => {
                let lanes = self.field.lanes();
                let below = if first > *lanes.start() { first - 1 } else { NONE };
                let above = if last < *lanes.end() { last + 1 } else { NONE };
                [below, above]
            }
            _ => [lane, lane],
        }
    }

    /// The lanes in `first..=last` through which segment `k` is open that are nearest to
    /// `lane` on either side (one lane when `lane` is outside the range).
    fn open_within(&self, k: usize, lane: u32, first: u32, last: u32) -> [u32; 2] {
        let inside = |l: u32| l != NONE && (first..=last).contains(&l);
        let [below, above] = if lane < first {
            [NONE, self.open_lanes(k, first)[1]]
        } else if lane > last {
            [self.open_lanes(k, last)[0], NONE]
        } else {
            self.open_lanes(k, lane)
        };
        [if inside(below) { below } else { NONE }, if inside(above) { above } else { NONE }]
    }
}

impl Planner for Astar {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Astar
    }

    fn cost(&self) -> Cost {
        if self.time.is_some() { Cost::Time } else { Cost::Length }
    }

    /// Checks the query, then searches the time graph (built by [`Astar::fastest`]) or the
    /// lane graph in metres.
    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        let f = &self.field;
        super::query::check_pose(f, start, "start")?;
        dest.check(f)?;
        if let Some(e) = PlanError::unreachable_on_field(f, dest) {
            return Err(e);
        }
        if let Some(graph) = &self.time {
            return self.plan_fastest(graph, start, dest).ok_or_else(|| self.unreachable(dest));
        }
        self.plan_shortest(start, dest)
    }
}

impl Astar {
    /// The shortest plan from `start` to `dest`: A* over the lane graph, then the path's
    /// nodes as legs.
    fn plan_shortest(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        let search = LengthSearch::new(self, start, dest);
        let Some((path, _cost)) = astar(
            &Node::Start,
            |node| search.successors(node),
            |node| search.heuristic(node),
            |node| matches!(node, Node::Goal { .. }),
        ) else {
            return Err(self.unreachable(dest));
        };
        Ok(search.plan_along(path))
    }
}

/// The edges out of a node, with their metres.
type Edges = Vec<(Node, Metres)>;

fn push(out: &mut Edges, node: Node, cost_m: f64) {
    out.push((node, OrderedFloat(cost_m)));
}

/// One search in metres: what the successors, the heuristic and the plan read of the query.
struct LengthSearch<'a> {
    astar: &'a Astar,
    start: LanePose,
    goal_y_m: f64,
    /// The lanes that reach the goal, each with the heading it is reached facing.
    goal_lanes: Vec<(u32, Heading)>,
    crossings_y_m: &'a [f64],
    /// The crossings just below and above the start's y and the goal's (one, twice, where it
    /// stands on a crossing).
    start_levels: (usize, usize),
    goal_levels: (usize, usize),
    spacing_m: f64,
    /// No headland obstacle divides a crossing: one class of lanes everywhere.
    open: bool,
}

/// A step from a crossing to the next one up or down, through segment `segment`.
#[derive(Clone, Copy)]
struct Hop {
    lane: u32,
    heading: Heading,
    segment: usize,
    to: usize,
    /// The way of travel.
    way: Heading,
    rise_m: f64,
    /// The robot cannot turn out of its lane at the crossing it leaves.
    sealed_here: bool,
}

impl<'a> LengthSearch<'a> {
    fn new(astar: &'a Astar, start: LanePose, dest: Destination) -> Self {
        let f = &astar.field;
        let crossings_y_m = f.crossings_y_m();
        let goal_y_m = dest.y();
        let goal_lanes = dest.end_states(f).iter().flatten().copied().collect();
        LengthSearch {
            astar,
            start,
            goal_y_m,
            goal_lanes,
            crossings_y_m,
            start_levels: bracket(crossings_y_m, start.y_m),
            goal_levels: bracket(crossings_y_m, goal_y_m),
            spacing_m: f.row_spacing_m(),
            open: astar.headlands.is_open(),
        }
    }

    /// Metres along a crossing from lane `a` to lane `b`.
    fn lateral_m(&self, a: u32, b: u32) -> f64 {
        f64::from(a.abs_diff(b)) * self.spacing_m
    }

    /// Every edge out of `node` (at most six a crossing, whatever the field's width).
    fn successors(&self, node: &Node) -> Edges {
        let mut out: Edges = Vec::with_capacity(6);
        match *node {
            Node::Start => self.start_edges(&mut out),
            Node::At { lane, level, heading } => {
                let level = level as usize;
                self.goal_edges(lane, level, heading, &mut out);
                self.crossing_edges(lane, level, heading, &mut out);
            }
            Node::Goal { .. } => {}
        }
        out
    }

    /// Start -> straight to the goal, if the robot stands in a goal lane facing the right
    /// way; then -> the crossing below and above it in the start lane.
    fn start_edges(&self, out: &mut Edges) {
        let (f, start, goal_y_m) = (&self.astar.field, self.start, self.goal_y_m);
        for &(lane, heading) in &self.goal_lanes {
            if lane == start.lane
                && heading == start.heading
                && !f.drive_blocked(lane, start.y_m, goal_y_m)
            {
                push(out, Node::Goal { lane }, (start.y_m - goal_y_m).abs());
            }
        }
        let (below, above) = self.start_levels;
        for level in [Some(below), (above != below).then_some(above)].into_iter().flatten() {
            let y_m = self.crossings_y_m[level];
            if !f.drive_blocked(start.lane, start.y_m, y_m) {
                let at = Node::At { lane: start.lane, level: level as u32, heading: start.heading };
                push(out, at, (start.y_m - y_m).abs());
            }
        }
    }

    /// Crossing -> goal, from the crossings just below and above the goal's y: into every goal
    /// lane the robot stays in or can switch to there.
    fn goal_edges(&self, lane: u32, level: usize, heading: Heading, out: &mut Edges) {
        let (below, above) = self.goal_levels;
        if level != below && level != above {
            return;
        }
        let (f, headlands) = (&self.astar.field, &self.astar.headlands);
        let y_m = self.crossings_y_m[level];
        for &(g, gh) in &self.goal_lanes {
            let stays = g == lane && gh == heading;
            if !f.drive_blocked(g, y_m, self.goal_y_m)
                && (stays || headlands.can_switch(f, y_m, lane, g))
            {
                let cost_m = self.lateral_m(lane, g) + (y_m - self.goal_y_m).abs();
                push(out, Node::Goal { lane: g }, cost_m);
            }
        }
    }

    /// Crossing -> the next crossing down, then up: through the nearest lane on each side
    /// whose segment is open (per class of lanes at the next crossing, where headland
    /// obstacles divide the row ends).
    fn crossing_edges(&self, lane: u32, level: usize, heading: Heading, out: &mut Edges) {
        let (f, headlands) = (&self.astar.field, &self.astar.headlands);
        let crossings_y_m = self.crossings_y_m;
        let y_m = crossings_y_m[level];
        // The segment below this crossing, then the one above.
        let neighbours = [
            level.checked_sub(1).map(|to| (to, to)),
            (level + 1 < crossings_y_m.len()).then_some((level, level + 1)),
        ];
        let here = headlands.class_of(f, y_m, lane);
        for (segment, to) in neighbours.into_iter().flatten() {
            let hop = Hop {
                lane,
                heading,
                segment,
                to,
                way: if to > level { Heading::Up } else { Heading::Down },
                rise_m: (crossings_y_m[to] - y_m).abs(),
                sealed_here: here.sealed,
            };
            if self.open {
                // One class everywhere: the nearest open lane on each side.
                let [below, above] = self.astar.open_lanes(segment, lane);
                self.hop_edges(hop, below, out);
                if above != below {
                    self.hop_edges(hop, above, out);
                }
                continue;
            }
            // Lanes this crossing can switch to, by the class each belongs to at the next
            // crossing: the nearest open one per class on each side.
            let (first, last) = if here.sealed { (lane, lane) } else { (here.first, here.last) };
            for next in headlands.classes(f, crossings_y_m[to]) {
                let (lo, hi) = (next.first.max(first), next.last.min(last));
                if lo > hi {
                    continue;
                }
                let [below, above] = self.astar.open_within(hop.segment, lane, lo, hi);
                self.hop_edges(hop, below, out);
                if above != below {
                    self.hop_edges(hop, above, out);
                }
            }
        }
    }

    /// The edges of `hop` through lane `m` (none for [`NONE`]): a drive, after a row switch
    /// when `m` is another lane.
    fn hop_edges(&self, hop: Hop, m: u32, out: &mut Edges) {
        if m == NONE {
            return;
        }
        let (f, headlands) = (&self.astar.field, &self.astar.headlands);
        let at = |heading| Node::At { lane: m, level: hop.to as u32, heading };
        // The heading after a switch is free; facing the way of travel serves unless the next
        // crossing forbids turning in lane `m`, when arriving the other way round may be the
        // only way.
        let pinned = !self.open && headlands.class_of(f, self.crossings_y_m[hop.to], m).sealed;
        if m != hop.lane {
            push(out, at(hop.way), self.lateral_m(hop.lane, m) + hop.rise_m);
            if pinned {
                push(out, at(hop.way.flip()), self.lateral_m(hop.lane, m) + hop.rise_m);
            }
            return;
        }
        push(out, at(hop.heading), hop.rise_m);
        if pinned && !hop.sealed_here {
            push(out, at(hop.heading.flip()), hop.rise_m);
        }
    }

    /// `|lane - g|·s + |y - goal y|` to the nearer goal lane `g`: exact without blocks, and
    /// consistent.
    fn heuristic(&self, node: &Node) -> Metres {
        OrderedFloat(match *node {
            Node::At { lane, level, .. } => {
                let dy_m = (self.crossings_y_m[level as usize] - self.goal_y_m).abs();
                self.goal_lanes
                    .iter()
                    .map(|&(g, _)| self.lateral_m(lane, g) + dy_m)
                    .fold(f64::INFINITY, f64::min)
            }
            Node::Start | Node::Goal { .. } => 0.0,
        })
    }

    /// The plan of a path the search found: a cross and a drive per node after the start.
    fn plan_along(&self, path: Vec<Node>) -> Plan {
        let mut plan = PlanBuilder::new(self.start, self.spacing_m);
        for node in path.into_iter().skip(1) {
            match node {
                Node::At { lane, level, heading } => {
                    plan.cross(lane, heading);
                    plan.drive(self.crossings_y_m[level as usize]);
                }
                Node::Goal { lane } => {
                    let heading = self
                        .goal_lanes
                        .iter()
                        .find(|(g, _)| *g == lane)
                        .map_or(plan.heading(), |(_, h)| *h);
                    plan.cross(lane, heading);
                    plan.drive(self.goal_y_m);
                }
                Node::Start => {}
            }
        }
        plan.finish()
    }
}
