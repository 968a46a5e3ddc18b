//! Searches of the time graph: Dijkstra from a start over all of it (the tour's matrix asks
//! the cost to every state), or A* to a few poses (`astar`'s fastest plan), which stops once
//! no node left can lead to them for less.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{KINDS, Node, TimeGraph};
use crate::planner::plan::PlanBuilder;
use crate::planner::{LanePose, Plan};

/// One search's result: the cost to every node from a start, and how it was reached.
#[derive(Debug, Clone)]
pub(crate) struct Reach<'g> {
    graph: &'g TimeGraph,
    start: LanePose,
    /// The least cost found to each node; after a search towards poses, only those that
    /// can lead to them for less than the best way there are sure to be least.
    time_s: Vec<f64>,
    /// The node each was reached from (`usize::MAX`: from the start).
    from: Vec<usize>,
}

const FROM_START: usize = usize::MAX;

/// A heap entry: a cost's bits and a node. A non-negative float's bits order as it does,
/// and comparing integers kept the heap at half the time `OrderedFloat` took.
type Entry = Reverse<(u64, u32)>;

fn entry(cost: f64, id: usize) -> Entry {
    debug_assert!(cost >= 0.0, "the graph's costs are not negative: {cost}");
    // +0.0, not -0.0, whose sign bit would sort it last.
    Reverse(((cost + 0.0).to_bits(), id as u32))
}

/// The ways to stand at a pose from the graph: the crossings of its lane it can be driven to
/// from, and what each drive costs. Worked out once for a pose many searches ask about (the
/// tour's matrix asks each state's from every other).
#[derive(Debug, Clone)]
pub(crate) struct Arrival {
    pose: LanePose,
    /// `(node, cost)`: at rest at a crossing of the pose's lane facing its way, and the
    /// drive on to it.
    from: Vec<(u32, f64)>,
}

impl TimeGraph {
    /// The ways to stand at `pose` (none outside the field's lanes).
    pub(crate) fn arrival(&self, pose: LanePose) -> Arrival {
        let f = &self.field;
        let mut from = Vec::new();
        if f.lanes().contains(&pose.lane) {
            for (level, &y_m) in f.crossings_y_m().iter().enumerate() {
                if !f.drive_blocked(pose.lane, y_m, pose.y_m) {
                    let id = self.id(Node::Rest { lane: pose.lane, level, heading: pose.heading });
                    from.push((id as u32, self.drive(pose.heading, y_m, pose.y_m)));
                }
            }
        }
        Arrival { pose, from }
    }

    /// Dijkstra from `start` over the whole graph.
    pub(crate) fn reach(&self, start: LanePose) -> Reach<'_> {
        self.search(start, &[])
    }

    /// The search from `start` as far as it takes to find the least cost to each of
    /// `targets` (at least one): A*, under the cost of their distance at top speed.
    pub(crate) fn reach_to(&self, start: LanePose, targets: &[LanePose]) -> Reach<'_> {
        debug_assert!(!targets.is_empty());
        self.search(start, targets)
    }

    /// A lower bound on the cost from node `id` to the nearest of `targets` (0 without
    /// any): the lanes across and the metres along at the top speed. Every edge costs at
    /// least the distance it covers at that speed, so the bound is consistent and the first
    /// time A* takes a node from its heap is its least cost.
    fn bound(&self, id: usize, targets: &[LanePose]) -> f64 {
        if targets.is_empty() {
            return 0.0;
        }
        let place = id / KINDS;
        let lane = self.first_lane + (place / self.levels) as u32;
        let y_m = self.field.crossings_y_m()[place % self.levels];
        let spacing_m = self.field.row_spacing_m();
        targets
            .iter()
            .map(|t| f64::from(t.lane.abs_diff(lane)) * spacing_m + (t.y_m - y_m).abs())
            .min_by(f64::total_cmp)
            .map_or(0.0, |m| m * self.costs.bound_per_m)
    }

    fn search(&self, start: LanePose, targets: &[LanePose]) -> Reach<'_> {
        let n = self.nodes();
        let mut reach =
            Reach { graph: self, start, time_s: vec![f64::INFINITY; n], from: vec![FROM_START; n] };
        let mut heap: BinaryHeap<Entry> = BinaryHeap::with_capacity(n);
        if !self.field.lanes().contains(&start.lane) {
            return reach;
        }
        // The least cost to a target found so far: the search ends once no node on the
        // heap can beat it.
        let mut found_s =
            targets.iter().filter_map(|&t| reach.direct(t)).fold(f64::INFINITY, f64::min);
        let mut seeds = Vec::with_capacity(8);
        let crossings_y_m = self.field.crossings_y_m();
        if let Some(level) = crossings_y_m.iter().position(|&y_m| y_m == start.y_m) {
            seeds.push((Node::Rest { lane: start.lane, level, heading: start.heading }, 0.0));
        }
        self.drives_from(start.lane, start.y_m, start.heading, &mut seeds);
        for &(node, t_s) in &seeds {
            let id = self.id(node);
            if t_s < reach.time_s[id] {
                reach.time_s[id] = t_s;
                heap.push(entry(t_s + self.bound(id, targets), id));
            }
        }
        while let Some(Reverse((key, id))) = heap.pop() {
            let id = id as usize;
            let t_s = reach.time_s[id];
            let f_s = f64::from_bits(key);
            if f_s > t_s + self.bound(id, targets) {
                continue;
            }
            // Past, not at: a target as cheap as the best is searched out too, so that of
            // poses as cheap the first asked is the one taken, as from a whole search.
            if f_s > found_s {
                break;
            }
            if !targets.is_empty()
                && let Node::Rest { lane, level, heading } = self.node(id)
            {
                let y_m = crossings_y_m[level];
                for t in targets.iter().filter(|t| t.lane == lane && t.heading == heading) {
                    if !self.field.drive_blocked(lane, y_m, t.y_m) {
                        found_s = found_s.min(t_s + self.drive(heading, y_m, t.y_m));
                    }
                }
            }
            for &(next, [a, b, c]) in self.edges(id) {
                let next = next as usize;
                let next_s = t_s + a + b + c;
                if next_s < reach.time_s[next] {
                    reach.time_s[next] = next_s;
                    reach.from[next] = id;
                    heap.push(entry(next_s + self.bound(next, targets), next));
                }
            }
        }
        reach
    }
}

impl Reach<'_> {
    /// The cost of driving straight from the start to `to` along its lane, if that is a way.
    fn direct(&self, to: LanePose) -> Option<f64> {
        let (g, s) = (self.graph, self.start);
        (s.lane == to.lane
            && s.heading == to.heading
            && !g.field.drive_blocked(s.lane, s.y_m, to.y_m))
        .then(|| g.drive(s.heading, s.y_m, to.y_m))
    }

    /// The least cost to stand at `to` (in its lane at its y, facing its way), and the
    /// crossing it drives from (`None`: straight along the start's lane).
    fn best(&self, to: &Arrival) -> Option<(f64, Option<usize>)> {
        if !self.graph.field.lanes().contains(&to.pose.lane) {
            return None;
        }
        let mut best = self.direct(to.pose).map(|t_s| (t_s, None));
        for &(id, drive_s) in &to.from {
            let t_s = self.time_s[id as usize] + drive_s;
            if t_s.is_finite() && best.is_none_or(|(b, _)| t_s < b) {
                best = Some((t_s, Some(id as usize)));
            }
        }
        best
    }

    /// The least cost to `to`, if it can be reached.
    pub(crate) fn time_s(&self, to: &Arrival) -> Option<f64> {
        self.best(to).map(|(t_s, _)| t_s)
    }

    /// The cheapest plan to `to`, if it can be reached, and its cost.
    pub(crate) fn plan(&self, to: LanePose) -> Option<(Plan, f64)> {
        let (time_s, last) = self.best(&self.graph.arrival(to))?;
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
            if let Node::Rest { lane, level, heading } = node {
                plan.cross(lane, heading);
                plan.drive(crossings_y_m[level]);
            }
        }
        plan.cross(to.lane, to.heading);
        plan.drive(to.y_m);
        Some((plan.finish(), time_s))
    }
}
