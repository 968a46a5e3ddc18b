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

use super::headland::Headlands;
use super::plan::PlanBuilder;
use super::time_graph::TimeGraph;
use super::{Cost, Destination, Heading, LanePose, Plan, PlanError, Planner, PlannerKind};
use crate::field::Field;
use crate::robot::Robot;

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
        let crossings = field.crossings_y_m();
        let closed_runs = crossings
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

    /// The planner for `field` and `robot` that minimises time: forward and reverse at the
    /// robot's speeds, `turn_s` for every row switch and turn-around.
    pub fn fastest(field: &Field, robot: &Robot) -> Self {
        let mut astar = Astar::new(field, robot);
        astar.time = Some(TimeGraph::new(&astar.field, astar.headlands.clone(), robot));
        astar
    }

    /// The fastest plan from `start` to `dest` and its seconds, over the time graph; the
    /// checks are [`Planner::plan_to`]'s.
    fn plan_fastest(&self, graph: &TimeGraph, start: LanePose, dest: Destination) -> Option<Plan> {
        let reach = graph.reach(start);
        let y_m = dest.y();
        dest.end_states(&self.field)
            .into_iter()
            .flatten()
            .filter_map(|(lane, heading)| reach.plan(LanePose { lane, y_m, heading }))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(plan, _)| plan)
    }

    /// The error for a destination no route reaches.
    fn unreachable(&self, dest: Destination) -> PlanError {
        let f = &self.field;
        let obstacles = [0.0, f.row_length_m()].map(|y| self.headlands.names_at(f, y));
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

/// Index of the last crossing `<= y` and of the first crossing `>= y`.
pub(super) fn bracket(crossings: &[f64], y: f64) -> (usize, usize) {
    let above = crossings.partition_point(|&c| c < y);
    if crossings.get(above) == Some(&y) { (above, above) } else { (above - 1, above) }
}

impl Planner for Astar {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Astar
    }

    fn cost(&self) -> Cost {
        if self.time.is_some() { Cost::Time } else { Cost::Length }
    }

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
        let s = f.row_spacing_m();
        let crossings = f.crossings_y_m();
        let goal_y = dest.y();
        let states = dest.end_states(f);
        let goal_lanes: Vec<(u32, Heading)> = states.iter().flatten().copied().collect();
        let (start_below, start_above) = bracket(crossings, start.y_m);
        let (goal_below, goal_above) = bracket(crossings, goal_y);
        let lateral = |a: u32, b: u32| f64::from(a.abs_diff(b)) * s;

        let headlands = &self.headlands;
        let open = headlands.is_open();
        let successors = |node: &Node| {
            let mut out: Vec<(Node, Metres)> = Vec::with_capacity(6);
            let mut push = |node: Node, cost: f64| out.push((node, OrderedFloat(cost)));
            match *node {
                Node::Start => {
                    for &(lane, heading) in &goal_lanes {
                        if lane == start.lane
                            && heading == start.heading
                            && !f.drive_blocked(lane, start.y_m, goal_y)
                        {
                            push(Node::Goal { lane }, (start.y_m - goal_y).abs());
                        }
                    }
                    let levels =
                        [Some(start_below), (start_above != start_below).then_some(start_above)];
                    for level in levels.into_iter().flatten() {
                        let y = crossings[level];
                        if !f.drive_blocked(start.lane, start.y_m, y) {
                            let at = Node::At {
                                lane: start.lane,
                                level: level as u32,
                                heading: start.heading,
                            };
                            push(at, (start.y_m - y).abs());
                        }
                    }
                }
                Node::At { lane, level, heading } => {
                    let level = level as usize;
                    let y = crossings[level];
                    if level == goal_below || level == goal_above {
                        for &(g, gh) in &goal_lanes {
                            let stays = g == lane && gh == heading;
                            if !f.drive_blocked(g, y, goal_y)
                                && (stays || headlands.can_switch(f, y, lane, g))
                            {
                                push(Node::Goal { lane: g }, lateral(lane, g) + (y - goal_y).abs());
                            }
                        }
                    }
                    // The segment below this crossing, then the one above.
                    let neighbours = [
                        level.checked_sub(1).map(|to| (to, to)),
                        (level + 1 < crossings.len()).then_some((level, level + 1)),
                    ];
                    let here = headlands.class_of(f, y, lane);
                    for (segment, to) in neighbours.into_iter().flatten() {
                        let rise = (crossings[to] - y).abs();
                        let way = if to > level { Heading::Up } else { Heading::Down };
                        let mut go = |m: u32| {
                            if m == NONE {
                                return;
                            }
                            let at = |heading| Node::At { lane: m, level: to as u32, heading };
                            // The heading after a switch is free; facing the way of travel
                            // serves unless the next crossing forbids turning in lane `m`,
                            // when arriving the other way round may be the only way.
                            let pinned = !open && headlands.class_of(f, crossings[to], m).sealed;
                            if m != lane {
                                push(at(way), lateral(lane, m) + rise);
                                if pinned {
                                    push(at(way.flip()), lateral(lane, m) + rise);
                                }
                                return;
                            }
                            push(at(heading), rise);
                            if pinned && !here.sealed {
                                push(at(heading.flip()), rise);
                            }
                        };
                        if open {
                            // One class everywhere: the nearest open lane on each side.
                            let [below, above] = self.open_lanes(segment, lane);
                            go(below);
                            if above != below {
                                go(above);
                            }
                            continue;
                        }
                        // Lanes this crossing can switch to, by the class each belongs to at
                        // the next crossing: the nearest open one per class on each side.
                        let (first, last) =
                            if here.sealed { (lane, lane) } else { (here.first, here.last) };
                        for next in headlands.classes(f, crossings[to]) {
                            let (lo, hi) = (next.first.max(first), next.last.min(last));
                            if lo > hi {
                                continue;
                            }
                            let [below, above] = self.open_within(segment, lane, lo, hi);
                            go(below);
                            if above != below {
                                go(above);
                            }
                        }
                    }
                }
                Node::Goal { .. } => {}
            }
            out
        };

        let heuristic = |node: &Node| {
            OrderedFloat(match *node {
                Node::At { lane, level, .. } => {
                    let dy = (crossings[level as usize] - goal_y).abs();
                    goal_lanes
                        .iter()
                        .map(|&(g, _)| lateral(lane, g) + dy)
                        .fold(f64::INFINITY, f64::min)
                }
                Node::Start | Node::Goal { .. } => 0.0,
            })
        };

        let Some((path, _cost)) =
            astar(&Node::Start, successors, heuristic, |n| matches!(n, Node::Goal { .. }))
        else {
            return Err(self.unreachable(dest));
        };

        let mut plan = PlanBuilder::new(start, s);
        for node in path.into_iter().skip(1) {
            match node {
                Node::At { lane, level, heading } => {
                    plan.cross(lane, heading);
                    plan.drive(crossings[level as usize]);
                }
                Node::Goal { lane } => {
                    let heading = goal_lanes
                        .iter()
                        .find(|(g, _)| *g == lane)
                        .map_or(plan.heading(), |(_, h)| *h);
                    plan.cross(lane, heading);
                    plan.drive(goal_y);
                }
                Node::Start => {}
            }
        }
        Ok(plan.finish())
    }
}
