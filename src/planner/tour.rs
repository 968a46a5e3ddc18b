//! The tour: in which order, and from which side, to visit a mission's samples. Each sample
//! can be taken from up to two arm states (lane r facing up, lane r - 1 facing down); the
//! cost between states is the lane graph's, in time or in length, from a start, through one
//! state of every sample, to an optional finish. That is a generalised asymmetric travelling
//! salesman path; no maintained crate solves it (the Rust TSP crates are symmetric, one
//! city a node), so it is written here:
//! - [`Matrix::build`]: one Dijkstra over the lane graph from the start and from every state
//!   ([`super::time_graph`], costed by the time model; length is the same graph in metres);
//! - [`solve`]: exact by dynamic programming over sample subsets up to [`EXACT_UP_TO`]
//!   samples (proven optimal), above that a deterministic iterated local search
//!   (`search.rs`, `moves.rs`): Or-opt, 2-opt and side flips, each evaluated in O(1) and
//!   tried only next to a sample's nearest samples and where the tour changed, the sides then
//!   set optimally for the order by a layered shortest path, and double-bridge perturbations
//!   from a seeded generator, bounded by a count of rounds, so the same problem and seed give
//!   the same tour on any machine.
//!
//! Planners read no clock: a caller that wants a time limit passes `stop`, which the search
//! asks between rounds (and the tour says it was stopped).

mod edges;
mod moves;
mod precedence;
mod search;

pub use precedence::Precedence;

use super::headland::{Headlands, lane_graph_field};
use super::time_graph::{Metric, TimeGraph};
use super::{Cost, LanePose};
use crate::field::Field;
use crate::robot::Robot;
use crate::timing::TimeModel;

/// Solved exactly (and proven optimal) up to this many samples.
pub const EXACT_UP_TO: usize = 12;

/// The most samples a tour takes: its matrix holds (2N + 1)^2 costs, 128 MB at 2,000.
pub const MOST_SAMPLES: usize = 2_000;

/// A cost that stands for "no way there": large and finite, so that sums stay numbers.
const NO_WAY: f64 = 1e12;

/// What to order: from `start`, one of each group's states (a sample's arm states), then
/// to `finish`, if there is one, keeping `sequences`. A group without states, or none the
/// start can reach, is left out of the tour.
#[derive(Debug, Clone, PartialEq)]
pub struct TourProblem {
    pub start: LanePose,
    pub groups: Vec<Vec<LanePose>>,
    pub finish: Option<LanePose>,
    pub sequences: Vec<TourSequence>,
}

/// Groups the tour visits in this order (others may come between); with `first`, before
/// every group of no `first` sequence. A group is in one sequence: named again, it is taken
/// where it was named first.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TourSequence {
    pub groups: Vec<usize>,
    pub first: bool,
}

/// The costs between the start, every state and the finish.
#[derive(Debug, Clone)]
pub struct Matrix {
    /// Node 0 is the start; nodes `1..` the states, group by group.
    states: Vec<LanePose>,
    group_of: Vec<usize>,
    /// Each group's nodes.
    nodes_of: Vec<Vec<usize>>,
    /// Row-major, `from * nodes + to`.
    cost: Vec<f64>,
    /// From each node to the finish (0 without one).
    to_finish: Vec<f64>,
    /// The order the tour keeps.
    order: Precedence,
}

impl Matrix {
    /// The costs of `problem` on `field` for `robot`, in `cost`.
    pub fn build(field: &Field, robot: &Robot, cost: Cost, problem: &TourProblem) -> Matrix {
        let metric = match cost {
            Cost::Time => Metric::Time(Box::new(TimeModel::of(robot))),
            Cost::Length => Metric::Length,
        };
        let lane_graph = lane_graph_field(field, robot);
        let graph = TimeGraph::new(&lane_graph, Headlands::new(field, robot), metric);
        let mut states = vec![problem.start];
        let mut group_of = vec![usize::MAX];
        let mut nodes_of = Vec::with_capacity(problem.groups.len());
        for (g, group) in problem.groups.iter().enumerate() {
            let mut nodes = Vec::with_capacity(group.len());
            for &state in group {
                nodes.push(states.len());
                states.push(state);
                group_of.push(g);
            }
            nodes_of.push(nodes);
        }
        let n = states.len();
        let mut matrix = vec![NO_WAY; n * n];
        let mut to_finish = vec![0.0; n];
        let arrivals: Vec<_> = states.iter().map(|&pose| graph.arrival(pose)).collect();
        let finish = problem.finish.map(|pose| graph.arrival(pose));
        for (from, &pose) in states.iter().enumerate() {
            let reach = graph.reach(pose);
            for (to, target) in arrivals.iter().enumerate().skip(1) {
                if to != from {
                    matrix[from * n + to] = reach.time_s(target).unwrap_or(NO_WAY);
                }
            }
            if let Some(finish) = &finish {
                to_finish[from] = reach.time_s(finish).unwrap_or(NO_WAY);
            }
        }
        // A sample the start cannot reach from either side is left out of the tour.
        for nodes in &mut nodes_of {
            if nodes.iter().all(|&node| matrix[node] >= NO_WAY) {
                nodes.clear();
            }
        }
        let visited = |g: usize| !nodes_of[g].is_empty();
        let order = Precedence::new(nodes_of.len(), &problem.sequences, &visited);
        Matrix { states, group_of, nodes_of, cost: matrix, to_finish, order }
    }

    /// The matrix as data, for a peer solver: `null` for no way.
    pub fn export(&self) -> MatrixExport {
        let n = self.nodes();
        let way = |c: f64| (c < NO_WAY).then_some(c);
        MatrixExport {
            nodes: self.states.clone(),
            groups: self.nodes_of.clone(),
            costs: (0..n).map(|a| (0..n).map(|b| way(self.c(a, b))).collect()).collect(),
            to_finish: self.to_finish.iter().map(|&c| way(c)).collect(),
            sequences: self
                .order
                .chains()
                .map(|(groups, first)| ExportSequence { groups: groups.to_vec(), first })
                .collect(),
        }
    }

    /// How many samples (groups) the tour visits.
    pub fn groups(&self) -> usize {
        self.nodes_of.len()
    }

    fn nodes(&self) -> usize {
        self.states.len()
    }

    /// The cost from node `a` to node `b`.
    fn c(&self, a: usize, b: usize) -> f64 {
        self.cost[a * self.nodes() + b]
    }

    /// The cost of visiting `nodes` in order, from the start, to the finish.
    fn tour_cost(&self, nodes: &[usize]) -> f64 {
        let mut at = 0;
        let mut total = 0.0;
        for &n in nodes {
            total += self.c(at, n);
            at = n;
        }
        total + self.to_finish[at]
    }
}

/// A matrix as data (`furrow plan --matrix`): node 0 is the start, the others the samples'
/// states; `groups[g]` the nodes of sample g (empty: left out); `costs[a][b]` from node a to
/// node b, `to_finish[a]` from a to the finish (0 without one); `None` where no way goes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MatrixExport {
    pub nodes: Vec<LanePose>,
    pub groups: Vec<Vec<usize>>,
    pub costs: Vec<Vec<Option<f64>>>,
    pub to_finish: Vec<Option<f64>>,
    /// The order the tour keeps: each sequence over the groups it visits.
    pub sequences: Vec<ExportSequence>,
}

/// A [`TourSequence`] as data.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExportSequence {
    pub groups: Vec<usize>,
    pub first: bool,
}

/// One visit of a tour: the group (sample) and the state it is taken from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visit {
    pub group: usize,
    pub state: LanePose,
}

/// A solved tour.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    pub visits: Vec<Visit>,
    /// The visits as the matrix's nodes ([`MatrixExport::nodes`]).
    pub nodes: Vec<usize>,
    /// Its cost, in the matrix's terms (seconds or metres), the finish included; at least
    /// [`NO_WAY`] when some leg has no way.
    pub cost: f64,
    /// Solved exactly: no tour is cheaper.
    pub proven_optimal: bool,
    /// The search was stopped by the caller before its rounds were done.
    pub stopped: bool,
    /// The rounds of local search run (0 when solved exactly).
    pub rounds: u64,
}

impl Tour {
    /// Whether every leg has a way.
    pub fn feasible(&self) -> bool {
        self.cost < NO_WAY
    }
}

/// How the search goes above [`EXACT_UP_TO`] samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TourOptions {
    /// Seeds the perturbations: the same seed, the same tour.
    pub seed: u64,
    /// Rounds of perturbation and local search.
    pub rounds: u64,
}

impl Default for TourOptions {
    fn default() -> Self {
        TourOptions { seed: 1, rounds: 3000 }
    }
}

/// The best tour of `matrix` the search finds: exact up to [`EXACT_UP_TO`] samples, else
/// the local search's, asking `stop` between rounds.
pub fn solve(matrix: &Matrix, options: &TourOptions, stop: &dyn Fn() -> bool) -> Tour {
    let (nodes, proven_optimal, stopped, rounds) = if matrix.groups() <= EXACT_UP_TO {
        (exact(matrix), true, false, 0)
    } else {
        let found = search::search(matrix, options, stop);
        (found.nodes, false, found.stopped, found.rounds)
    };
    let cost = matrix.tour_cost(&nodes);
    let visits = nodes
        .iter()
        .map(|&n| Visit { group: matrix.group_of[n], state: matrix.states[n] })
        .collect();
    Tour { visits, nodes, cost, proven_optimal, stopped, rounds }
}

/// The optimal tour by dynamic programming over the subsets of groups: `best[mask][node]` is
/// the least cost of visiting the groups of `mask` ending at `node` (of a group in `mask`).
fn exact(m: &Matrix) -> Vec<usize> {
    // A group without states cannot be visited: the tour leaves it out.
    let visited = m.nodes_of.iter().filter(|nodes| !nodes.is_empty()).count();
    if visited == 0 {
        return Vec::new();
    }
    let n = m.nodes();
    let full = m
        .nodes_of
        .iter()
        .enumerate()
        .filter(|(_, nodes)| !nodes.is_empty())
        .fold(0usize, |mask, (g, _)| mask | (1 << g));
    // Which group may come after the groups of `mask`: the order's constraints.
    let first_mask =
        (0..m.groups()).filter(|&g| m.order.is_first(g)).fold(0usize, |k, g| k | (1 << g));
    let ready = |g: usize, mask: usize| {
        let firsts_done = (mask & first_mask).count_ones() as usize;
        m.order.ready(g, &|p| mask & (1 << p) != 0, firsts_done)
    };
    let mut best = vec![f64::INFINITY; (full + 1) * n];
    let mut from = vec![0usize; (full + 1) * n];
    for node in 1..n {
        // The states of a group left out are no start either (their mask lies beyond `full`).
        let g = m.group_of[node];
        if !m.nodes_of[g].is_empty() && ready(g, 0) {
            let mask = 1 << g;
            best[mask * n + node] = m.c(0, node);
        }
    }
    for mask in 1..=full {
        for node in 1..n {
            let here = best[mask * n + node];
            if !here.is_finite() {
                continue;
            }
            for (g, nodes) in m.nodes_of.iter().enumerate() {
                if mask & (1 << g) != 0 || !ready(g, mask) {
                    continue;
                }
                let next_mask = mask | (1 << g);
                for &next in nodes {
                    let t = here + m.c(node, next);
                    let at = next_mask * n + next;
                    if t < best[at] {
                        best[at] = t;
                        from[at] = node;
                    }
                }
            }
        }
    }
    let cost = |x: usize| best[full * n + x] + m.to_finish[x];
    // Every cost is finite (no way is NO_WAY), so the full set is reached.
    let Some(last) = (1..n)
        .filter(|&node| cost(node).is_finite())
        .min_by(|&a, &b| cost(a).total_cmp(&cost(b)).then(a.cmp(&b)))
    else {
        return Vec::new();
    };
    let mut nodes = vec![last];
    let mut mask = full;
    let mut node = last;
    while nodes.len() < visited {
        let prev = from[mask * n + node];
        mask &= !(1 << m.group_of[node]);
        nodes.push(prev);
        node = prev;
    }
    nodes.reverse();
    nodes
}

/// What fits a budget: of the groups' first states visited in the groups' order, the visit
/// whose leaving out saves the most (ties to the earlier) is left out, again and again,
/// until the cost, plus `per_visit` for each visit, is within `budget`. Returns the groups
/// kept, in order (O(N^2): for matrices of at most [`MOST_SAMPLES`] groups).
pub fn fit(matrix: &Matrix, budget: f64, per_visit: f64) -> Vec<usize> {
    let mut tour: Vec<usize> = matrix.nodes_of.iter().filter_map(|n| n.first().copied()).collect();
    let total = |tour: &[usize]| matrix.tour_cost(tour) + per_visit * tour.len() as f64;
    while !tour.is_empty() && total(&tour) > budget {
        let saving = |i: usize| {
            let (p, n) = (if i == 0 { 0 } else { tour[i - 1] }, tour[i]);
            let leg = |a: usize, b: Option<&usize>| match b {
                Some(&b) => matrix.c(a, b),
                None => matrix.to_finish[a],
            };
            leg(p, Some(&n)) + leg(n, tour.get(i + 1)) - leg(p, tour.get(i + 1)) + per_visit
        };
        let Some(worst) =
            (0..tour.len()).max_by(|&a, &b| saving(a).total_cmp(&saving(b)).then(b.cmp(&a)))
        else {
            break;
        };
        tour.remove(worst);
    }
    tour.iter().map(|&n| matrix.group_of[n]).collect()
}

#[cfg(test)]
#[path = "tour_tests.rs"]
mod tests;
