//! The lane graph in time: what `astar` searches when a mission asks for the fastest plan,
//! and what the tour's cost matrix reads (one search from a state gives its cost to every
//! other state).
//!
//! In time the length graph's shortcut (only the nearest open lane on each side needs an
//! edge) no longer holds: every row switch costs the robot's `turn_s`, so switching once
//! across five lanes beats switching twice. So a crossing gets a layer of its own, the robot
//! on the headland (or in the alley) beside a lane:
//! - in a lane at a crossing, facing up or down: drive to the next crossing up or down
//!   (forward at `speed_mps`, or in reverse at `reverse_speed_mps`, as the heading has it);
//! - turn out of the lane onto the crossing (half of `turn_s`), where the lane is not sealed;
//! - on the crossing, move to the next lane of its class (`row_spacing / speed_mps`);
//! - turn into the lane, facing either way (the other half of `turn_s`).
//!
//! A row switch from lane a to lane b then costs `turn_s + |a - b|·s / speed_mps`, and a
//! turn-around in place `turn_s`: exactly what the program's estimate charges for the plan's
//! `cross` legs, so a plan's time and its estimated duration (less the dwell) agree. The graph
//! is small (three nodes per lane and crossing), so a search is Dijkstra over all of it.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ordered_float::OrderedFloat;

use super::crossings::bracket;
use super::headland::Headlands;
use super::plan::PlanBuilder;
use super::{Heading, LanePose, Plan};
use crate::field::Field;
use crate::robot::Robot;

/// A node: in a lane at a crossing facing a way, or on the crossing beside a lane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    Lane { lane: u32, level: usize, heading: Heading },
    Beside { lane: u32, level: usize },
}

/// The graph of one field for one robot.
#[derive(Debug, Clone)]
pub(crate) struct TimeGraph {
    /// The field as the lane graph sees it (obstacles' reach as blocked lane ends).
    field: Field,
    headlands: Headlands,
    speed_mps: f64,
    reverse_speed_mps: f64,
    turn_s: f64,
    first_lane: u32,
    lanes: usize,
    levels: usize,
}

/// One search's result: the time to every node from a start, and how it was reached.
#[derive(Debug, Clone)]
pub(crate) struct Reach<'g> {
    graph: &'g TimeGraph,
    start: LanePose,
    time_s: Vec<f64>,
    /// The node each was reached from (`usize::MAX`: from the start).
    from: Vec<usize>,
}

const FROM_START: usize = usize::MAX;

impl TimeGraph {
    /// `field` as the lane graph sees it for `robot` ([`super::headland::lane_graph_field`])
    /// with its row ends' classes.
    pub(crate) fn new(field: &Field, headlands: Headlands, robot: &Robot) -> TimeGraph {
        let lanes = field.lanes();
        TimeGraph {
            field: field.clone(),
            headlands,
            speed_mps: robot.speed_mps,
            reverse_speed_mps: robot.reverse_speed_mps,
            turn_s: robot.turn_s,
            first_lane: *lanes.start(),
            lanes: lanes.count(),
            levels: field.crossings_y_m().len(),
        }
    }

    fn id(&self, node: Node) -> usize {
        match node {
            Node::Lane { lane, level, heading } => {
                let li = (lane - self.first_lane) as usize;
                ((li * self.levels + level) * 2) + usize::from(heading == Heading::Down)
            }
            Node::Beside { lane, level } => {
                let li = (lane - self.first_lane) as usize;
                self.lanes * self.levels * 2 + li * self.levels + level
            }
        }
    }

    fn node(&self, id: usize) -> Node {
        let lane_nodes = self.lanes * self.levels * 2;
        if id < lane_nodes {
            let heading = if id % 2 == 1 { Heading::Down } else { Heading::Up };
            let rest = id / 2;
            let lane = self.first_lane + (rest / self.levels) as u32;
            Node::Lane { lane, level: rest % self.levels, heading }
        } else {
            let rest = id - lane_nodes;
            let lane = self.first_lane + (rest / self.levels) as u32;
            Node::Beside { lane, level: rest % self.levels }
        }
    }

    /// Seconds to drive along a lane from `from_y_m` to `to_y_m` facing `heading`.
    pub(crate) fn drive_s(&self, heading: Heading, from_y_m: f64, to_y_m: f64) -> f64 {
        let metres = (to_y_m - from_y_m).abs();
        let forward = (to_y_m > from_y_m) == (heading == Heading::Up);
        metres / if forward { self.speed_mps } else { self.reverse_speed_mps }
    }

    /// Every way on from `node`, with its seconds.
    fn edges(&self, node: Node, out: &mut Vec<(Node, f64)>) {
        let f = &self.field;
        let crossings_y_m = f.crossings_y_m();
        let lanes = f.lanes();
        match node {
            Node::Lane { lane, level, heading } => {
                let y_m = crossings_y_m[level];
                for to in [level.checked_sub(1), Some(level + 1).filter(|&l| l < self.levels)]
                    .into_iter()
                    .flatten()
                {
                    let y2_m = crossings_y_m[to];
                    if !f.drive_blocked(lane, y_m.min(y2_m), y_m.max(y2_m)) {
                        let next = Node::Lane { lane, level: to, heading };
                        out.push((next, self.drive_s(heading, y_m, y2_m)));
                    }
                }
                if self.headlands.can_switch(f, y_m, lane, lane) {
                    out.push((Node::Beside { lane, level }, self.turn_s / 2.0));
                }
            }
            Node::Beside { lane, level } => {
                let y_m = crossings_y_m[level];
                for heading in [Heading::Up, Heading::Down] {
                    out.push((Node::Lane { lane, level, heading }, self.turn_s / 2.0));
                }
                let step_s = f.row_spacing_m() / self.speed_mps;
                for next in [lane.checked_sub(1), lane.checked_add(1)].into_iter().flatten() {
                    if lanes.contains(&next) && self.headlands.can_switch(f, y_m, lane, next) {
                        out.push((Node::Beside { lane: next, level }, step_s));
                    }
                }
            }
        }
    }

    /// Dijkstra from `start` over the whole graph.
    pub(crate) fn reach(&self, start: LanePose) -> Reach<'_> {
        let n = self.lanes * self.levels * 3;
        let mut time_s = vec![f64::INFINITY; n];
        let mut from = vec![FROM_START; n];
        let mut heap = BinaryHeap::new();
        let crossings_y_m = self.field.crossings_y_m();
        if self.field.lanes().contains(&start.lane) {
            let (below, above) = bracket(crossings_y_m, start.y_m);
            for level in [below, above] {
                let y_m = crossings_y_m[level];
                let (lo_m, hi_m) = (y_m.min(start.y_m), y_m.max(start.y_m));
                if !self.field.drive_blocked(start.lane, lo_m, hi_m) {
                    let node = Node::Lane { lane: start.lane, level, heading: start.heading };
                    let t_s = self.drive_s(start.heading, start.y_m, y_m);
                    let id = self.id(node);
                    if t_s < time_s[id] {
                        time_s[id] = t_s;
                        heap.push(Reverse((OrderedFloat(t_s), id)));
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(4);
        while let Some(Reverse((OrderedFloat(t_s), id))) = heap.pop() {
            if t_s > time_s[id] {
                continue;
            }
            out.clear();
            self.edges(self.node(id), &mut out);
            for &(next, dt_s) in &out {
                let next = self.id(next);
                if t_s + dt_s < time_s[next] {
                    time_s[next] = t_s + dt_s;
                    from[next] = id;
                    heap.push(Reverse((OrderedFloat(t_s + dt_s), next)));
                }
            }
        }
        Reach { graph: self, start, time_s, from }
    }
}

impl Reach<'_> {
    /// The fastest time to stand at `to` (in its lane at its y, facing its way), and the
    /// crossing node it comes from (`None`: straight along the start's lane).
    fn best(&self, to: LanePose) -> Option<(f64, Option<usize>)> {
        let g = self.graph;
        let f = &g.field;
        if !f.lanes().contains(&to.lane) {
            return None;
        }
        let crossings_y_m = f.crossings_y_m();
        let mut best: Option<(f64, Option<usize>)> = None;
        let s = self.start;
        let (lo_m, hi_m) = (s.y_m.min(to.y_m), s.y_m.max(to.y_m));
        if s.lane == to.lane && s.heading == to.heading && !f.drive_blocked(s.lane, lo_m, hi_m) {
            best = Some((g.drive_s(s.heading, s.y_m, to.y_m), None));
        }
        let (below, above) = bracket(crossings_y_m, to.y_m);
        for level in [below, above] {
            let y_m = crossings_y_m[level];
            let id = g.id(Node::Lane { lane: to.lane, level, heading: to.heading });
            let (lo_m, hi_m) = (y_m.min(to.y_m), y_m.max(to.y_m));
            if !self.time_s[id].is_finite() || f.drive_blocked(to.lane, lo_m, hi_m) {
                continue;
            }
            let t_s = self.time_s[id] + g.drive_s(to.heading, y_m, to.y_m);
            if best.is_none_or(|(b, _)| t_s < b) {
                best = Some((t_s, Some(id)));
            }
        }
        best
    }

    /// The fastest time to `to`, if it can be reached.
    pub(crate) fn time_s(&self, to: LanePose) -> Option<f64> {
        self.best(to).map(|(t_s, _)| t_s)
    }

    /// The fastest plan to `to`, if it can be reached, and its time.
    pub(crate) fn plan(&self, to: LanePose) -> Option<(Plan, f64)> {
        let (time_s, last) = self.best(to)?;
        let mut nodes = Vec::new();
        let mut at = last;
        while let Some(id) = at {
            nodes.push(self.graph.node(id));
            at = Some(self.from[id]).filter(|&f| f != FROM_START);
        }
        nodes.reverse();
        let crossings_y_m = self.graph.field.crossings_y_m();
        let mut plan = PlanBuilder::new(self.start, self.graph.field.row_spacing_m());
        for node in nodes {
            if let Node::Lane { lane, level, heading } = node {
                plan.cross(lane, heading);
                plan.drive(crossings_y_m[level]);
            }
        }
        plan.cross(to.lane, to.heading);
        plan.drive(to.y_m);
        Some((plan.finish(), time_s))
    }
}
