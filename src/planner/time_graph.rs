//! The lane graph in time: what `astar` searches when a mission asks for the fastest plan,
//! and what the tour's cost matrix reads (one search from a state gives its cost to every
//! other state). The same graph in metres gives the tour its matrix in length.
//!
//! Its costs are the time model's ([`crate::timing`]), exactly: every drive of the runner is
//! from rest to rest, and a row switch is exit, turn, the headland line, turn, entry, so the
//! graph's nodes are where the robot stands still, and the pieces between them are costed
//! whole:
//! - standing in a lane at a crossing (a row end or an alley centre), facing up or down:
//!   drive to any other crossing of the lane the blocks leave open, one drive however many
//!   crossings it passes (`lane_s` of its length, forward or reversing as the heading has it);
//!   or turn around in place (exit, 180 degrees, entry); or exit and turn 90 degrees onto the
//!   crossing, towards either side;
//! - turned onto the crossing beside a lane: drive the headland line to a lane of its class,
//!   `switch_line_s` of its length. Lines of at least the cruise length cost a metre at top speed
//!   for each metre more, so only the nearer lanes get an edge each, and from the cruise
//!   length on the line runs on through a chain of nodes beside each lane;
//! - stopped on the crossing beside a lane: turn 90 degrees into it, facing either way, and
//!   enter.
//!
//! A plan's time by the model ([`super::Plan::time_s`]) is then the graph's: the tour's
//! matrix and `astar`'s fastest plans minimise what the program estimates. The graph is small
//! (seven nodes per lane and crossing), and its edges are worked out once, when it is built:
//! a search ([`reach`]) only adds up costs.

mod reach;

use super::Heading;
use super::headland::Headlands;
use crate::field::Field;
use crate::timing::TimeModel;

/// What an edge costs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Metric {
    /// Metres, as a plan's length counts them: drives and the headland's lateral metres.
    Length,
    /// Seconds, by the time model.
    Time(Box<TimeModel>),
}

/// A node: where the robot stands still, or runs on along a crossing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    /// In a lane at a crossing, facing up or down, at rest.
    Rest { lane: u32, level: usize, heading: Heading },
    /// Out of the lane and turned onto the crossing, facing east (+x) or west, at rest.
    Out { lane: u32, level: usize, east: bool },
    /// On a headland line past the lane, already at its cruise.
    Along { lane: u32, level: usize, east: bool },
    /// Stopped on the crossing beside the lane, about to turn in.
    In { lane: u32, level: usize },
}

/// Nodes per lane and crossing.
const KINDS: usize = 7;

/// The graph of one field for one robot.
#[derive(Debug, Clone)]
pub(crate) struct TimeGraph {
    /// The field as the lane graph sees it (obstacles' reach as blocked lane ends).
    field: Field,
    headlands: Headlands,
    costs: Costs,
    first_lane: u32,
    lanes: usize,
    levels: usize,
    /// Every node's edges: node `i`'s are `edges[starts[i]..starts[i + 1]]`. Built once: a
    /// search then reads two arrays, where working each edge out again took three times as
    /// long (the `astar-fastest` and `tour` benches).
    starts: Vec<u32>,
    edges: Vec<Edge>,
}

/// An edge of the search: the node it leads to, and its pieces' costs to add in turn (at
/// most three: out of the lane and turned, the headland line, turned and in; 0 for none).
type Edge = (u32, [f64; 3]);

/// The costs of the graph's pieces, worked out once.
#[derive(Debug, Clone, PartialEq)]
struct Costs {
    metric: Metric,
    /// A turn of 90 and of 180 degrees in place.
    turn_90: f64,
    turn_180: f64,
    /// A straight out of a row end to where the switch turns, or back in: forward and
    /// reversing (0 at an alley, where the robot turns at the crossing).
    exit_forward: f64,
    exit_reverse: f64,
    /// Headland lines of this many lanes or more are at their cruise.
    cruise_lanes: u32,
    /// A headland line from rest to rest of k lanes, for k from 1 to `cruise_lanes` (at
    /// `[k - 1]`): worked out once, since a short line's time is simulated tick by tick and
    /// a search asks for them at every node it leaves the rows from.
    headland: Vec<f64>,
    /// A lane's width more of a cruising headland line.
    lane_on: f64,
    /// No edge costs less than this for each metre it covers (along a lane or across
    /// lanes): the A* search's bound. In time, 90 % of a metre at the top speed, forward or
    /// reversing, since a straight that stops a hair short of its end is a hair quicker.
    bound_per_m: f64,
}

impl Costs {
    fn new(metric: Metric, spacing_m: f64) -> Costs {
        match &metric {
            Metric::Length => Costs {
                metric,
                turn_90: 0.0,
                turn_180: 0.0,
                exit_forward: 0.0,
                exit_reverse: 0.0,
                cruise_lanes: 1,
                headland: vec![spacing_m],
                lane_on: spacing_m,
                bound_per_m: 1.0,
            },
            Metric::Time(model) => {
                let exit_m = model.robot().switch_exit_m();
                // From this many lanes on, a lane more of headland line is a lane at top
                // speed ([`TimeModel::cruise_m`]).
                let cruise_lanes = (model.cruise_m(true) / spacing_m).ceil().clamp(1.0, 1e4) as u32;
                let lane_on = spacing_m / model.robot().speed_mps;
                let headland = (1..=cruise_lanes)
                    .map(|k| model.switch_line_s(f64::from(k) * spacing_m, true))
                    .collect();
                Costs {
                    turn_90: model.turn_90_s(),
                    turn_180: model.turn_180_s(),
                    exit_forward: model.switch_line_s(exit_m, true),
                    exit_reverse: model.switch_line_s(exit_m, false),
                    cruise_lanes,
                    headland,
                    lane_on,
                    bound_per_m: 0.9 / model.robot().speed_mps.max(model.robot().reverse_speed_mps),
                    metric,
                }
            }
        }
    }

    /// A lane driven from rest to rest for `length_m`, forward or reversing.
    fn lane(&self, length_m: f64, forward: bool) -> f64 {
        match &self.metric {
            Metric::Length => length_m.abs(),
            Metric::Time(model) => model.lane_s(length_m, forward),
        }
    }

    /// A row switch's line along the crossing, `lanes` lanes forward (1 to `cruise_lanes`).
    fn headland(&self, lanes: u32) -> f64 {
        self.headland[lanes as usize - 1]
    }
}

impl TimeGraph {
    /// `field` as the lane graph sees it ([`super::headland::lane_graph_field`]) with its
    /// row ends' classes, costed in `metric`.
    pub(crate) fn new(field: &Field, headlands: Headlands, metric: Metric) -> TimeGraph {
        let lanes = field.lanes();
        let mut graph = TimeGraph {
            costs: Costs::new(metric, field.row_spacing_m()),
            field: field.clone(),
            headlands,
            first_lane: *lanes.start(),
            lanes: lanes.count(),
            levels: field.crossings_y_m().len(),
            starts: Vec::new(),
            edges: Vec::new(),
        };
        let nodes = graph.nodes();
        let mut starts = Vec::with_capacity(nodes + 1);
        let mut edges = Vec::with_capacity(nodes * 4);
        let (mut walks, mut out) = (Vec::new(), Vec::new());
        for id in 0..nodes {
            starts.push(edges.len() as u32);
            let node = graph.node(id);
            if !matches!(node, Node::Rest { .. } | Node::Along { .. }) {
                continue;
            }
            // From `node` on to where the robot stands still in a lane or runs on along a
            // crossing, through the nodes it only passes (out onto the crossing, stopped
            // beside a lane), with each piece's cost: a search adds them one after another,
            // as it would walking through those nodes, so the costs come out to the bit and
            // the search takes half the nodes off its heap.
            walks.push((node, [0.0; 3], 0));
            while let Some((at, parts, used)) = walks.pop() {
                out.clear();
                graph.edges_of(at, &mut out);
                for &(next, cost) in out.iter().rev() {
                    let mut parts: [f64; 3] = parts;
                    parts[used] = cost;
                    match next {
                        Node::Out { .. } | Node::In { .. } => walks.push((next, parts, used + 1)),
                        Node::Rest { .. } | Node::Along { .. } => {
                            edges.push((graph.id(next) as u32, parts));
                        }
                    }
                }
            }
        }
        starts.push(edges.len() as u32);
        (graph.starts, graph.edges) = (starts, edges);
        graph
    }

    /// How many nodes the graph has.
    fn nodes(&self) -> usize {
        self.lanes * self.levels * KINDS
    }

    /// The edges out of node `id`.
    fn edges(&self, id: usize) -> &[Edge] {
        &self.edges[self.starts[id] as usize..self.starts[id + 1] as usize]
    }

    fn id(&self, node: Node) -> usize {
        let (lane, level, kind) = match node {
            Node::Rest { lane, level, heading } => {
                (lane, level, usize::from(heading == Heading::Down))
            }
            Node::Out { lane, level, east } => (lane, level, 2 + usize::from(east)),
            Node::Along { lane, level, east } => (lane, level, 4 + usize::from(east)),
            Node::In { lane, level } => (lane, level, 6),
        };
        (((lane - self.first_lane) as usize * self.levels) + level) * KINDS + kind
    }

    fn node(&self, id: usize) -> Node {
        let (place, kind) = (id / KINDS, id % KINDS);
        let lane = self.first_lane + (place / self.levels) as u32;
        let level = place % self.levels;
        match kind {
            0 | 1 => Node::Rest { lane, level, heading: [Heading::Up, Heading::Down][kind] },
            2 | 3 => Node::Out { lane, level, east: kind == 3 },
            4 | 5 => Node::Along { lane, level, east: kind == 5 },
            _ => Node::In { lane, level },
        }
    }

    /// The cost of a lane drive from rest at `from_y_m` to rest at `to_y_m`, facing `heading`.
    pub(crate) fn drive(&self, heading: Heading, from_y_m: f64, to_y_m: f64) -> f64 {
        let forward = (to_y_m > from_y_m) == (heading == Heading::Up);
        self.costs.lane(to_y_m - from_y_m, forward)
    }

    /// The straight out of the rows at crossing `level` (or back in), facing `heading`;
    /// `out` for the way out, else the way in.
    fn straight(&self, level: usize, heading: Heading, out: bool) -> f64 {
        let crossings_y_m = self.field.crossings_y_m();
        let y_m = crossings_y_m[level];
        let out_up = if y_m == 0.0 {
            false
        } else if y_m == self.field.row_length_m() {
            true
        } else {
            return 0.0;
        };
        let forward = ((heading == Heading::Up) == out_up) == out;
        if forward { self.costs.exit_forward } else { self.costs.exit_reverse }
    }

    /// The drives from rest at `from_y_m` in `lane`, facing `heading`, to rest at each other
    /// crossing of the lane up and down, until a block stops them.
    fn drives_from(&self, lane: u32, from_y_m: f64, heading: Heading, out: &mut Vec<(Node, f64)>) {
        let f = &self.field;
        let crossings_y_m = f.crossings_y_m();
        let above = crossings_y_m.partition_point(|&c| c <= from_y_m);
        let below = crossings_y_m.partition_point(|&c| c < from_y_m);
        let mut way = |level: usize| {
            let y_m = crossings_y_m[level];
            let open = !f.drive_blocked(lane, from_y_m, y_m);
            if open {
                out.push((Node::Rest { lane, level, heading }, self.drive(heading, from_y_m, y_m)));
            }
            open
        };
        let _ = (above..self.levels).all(&mut way);
        let _ = (0..below).rev().all(&mut way);
    }

    /// Every way on from `node`, with its cost.
    fn edges_of(&self, node: Node, out: &mut Vec<(Node, f64)>) {
        let f = &self.field;
        let crossings_y_m = f.crossings_y_m();
        let lanes = f.lanes();
        let c = &self.costs;
        let neighbour = |lane: u32, east: bool, k: u32| {
            if east { lane.checked_add(k) } else { lane.checked_sub(k) }
                .filter(|l| lanes.contains(l))
        };
        match node {
            Node::Rest { lane, level, heading } => {
                let y_m = crossings_y_m[level];
                self.drives_from(lane, y_m, heading, out);
                let exit = self.straight(level, heading, true);
                if self.headlands.can_switch(f, y_m, lane, lane) {
                    let back = heading.flip();
                    let cost = exit + c.turn_180 + self.straight(level, back, false);
                    out.push((Node::Rest { lane, level, heading: back }, cost));
                }
                for east in [true, false] {
                    let next = neighbour(lane, east, 1);
                    if next.is_some_and(|b| self.headlands.can_switch(f, y_m, lane, b)) {
                        out.push((Node::Out { lane, level, east }, exit + c.turn_90));
                    }
                }
            }
            Node::Out { lane, level, east } => {
                let y_m = crossings_y_m[level];
                for k in 1..=c.cruise_lanes {
                    let Some(b) = neighbour(lane, east, k) else { break };
                    if !self.headlands.can_switch(f, y_m, lane, b) {
                        break;
                    }
                    let cost = c.headland(k);
                    let to = if k < c.cruise_lanes {
                        Node::In { lane: b, level }
                    } else {
                        Node::Along { lane: b, level, east }
                    };
                    out.push((to, cost));
                }
            }
            Node::Along { lane, level, east } => {
                let y_m = crossings_y_m[level];
                out.push((Node::In { lane, level }, 0.0));
                if let Some(b) = neighbour(lane, east, 1)
                    && self.headlands.can_switch(f, y_m, lane, b)
                {
                    out.push((Node::Along { lane: b, level, east }, c.lane_on));
                }
            }
            Node::In { lane, level } => {
                for heading in [Heading::Up, Heading::Down] {
                    let cost = c.turn_90 + self.straight(level, heading, false);
                    out.push((Node::Rest { lane, level, heading }, cost));
                }
            }
        }
    }
}
