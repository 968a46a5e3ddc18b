//! The tour's local search, for more samples than the exact solver takes: a greedy start,
//! then local search to a local optimum (Or-opt moves of one to three samples, 2-opt
//! reversals, and side flips, each evaluated in O(1) from the matrix and prefix sums; then
//! the sides set optimally for the order by a layered shortest path), then rounds of a
//! double-bridge perturbation and local search again, keeping the best. Every choice is a
//! deterministic function of the matrix and the seed. Every move keeps the order's
//! constraints ([`super::precedence`]); a perturbation is repaired into them.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::edges::{END, EPS, after, before, e};
use super::{Matrix, TourOptions, moves};

pub(super) struct Found {
    pub nodes: Vec<usize>,
    pub stopped: bool,
    pub rounds: u64,
}

/// The search: greedy, local search, then perturbation rounds.
pub(super) fn search(m: &Matrix, options: &TourOptions, stop: &dyn Fn() -> bool) -> Found {
    let near = moves::near_groups(m);
    let mut best = greedy(m);
    let mut active = vec![true; m.groups()];
    local_search(m, &near, &mut best, &mut active);
    let mut best_cost = m.tour_cost(&best);
    // The search walks from `current`, which may be as good as the best but other (a
    // plateau); the best is kept apart.
    let (mut current, mut current_cost) = (best.clone(), best_cost);
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let (mut rounds, mut stopped) = (0, false);
    while rounds < options.rounds && best.len() >= 4 {
        if stop() {
            stopped = true;
            break;
        }
        rounds += 1;
        let mut candidate = current.clone();
        if rounds % 2 == 0 && candidate.len() >= 8 {
            double_bridge(&mut candidate, &mut rng);
        } else {
            shuffle_stretch(m, &mut candidate, &mut rng);
        }
        m.order.repair(&mut candidate, &|n| m.group_of[n]);
        wake_changed(m, &current, &candidate, &mut active);
        local_search(m, &near, &mut candidate, &mut active);
        let cost = m.tour_cost(&candidate);
        if cost <= current_cost + EPS {
            (current, current_cost) = (candidate, cost);
            if cost < best_cost - EPS {
                (best, best_cost) = (current.clone(), cost);
            }
        }
    }
    Found { nodes: best, stopped, rounds }
}

/// Nearest next: from the start, always the cheapest state of a group not yet visited (ties
/// to the lower node).
pub(super) fn greedy(m: &Matrix) -> Vec<usize> {
    let mut visited = vec![false; m.groups()];
    let wanted = m.nodes_of.iter().filter(|n| !n.is_empty()).count();
    let mut tour = Vec::with_capacity(wanted);
    let (mut at, mut firsts_done) = (0, 0);
    while tour.len() < wanted {
        let next = (1..m.nodes())
            .filter(|&n| {
                let g = m.group_of[n];
                !visited[g] && m.order.ready(g, &|p| visited[p], firsts_done)
            })
            .min_by(|&a, &b| m.c(at, a).total_cmp(&m.c(at, b)).then(a.cmp(&b)));
        let Some(next) = next else { break };
        visited[m.group_of[next]] = true;
        firsts_done += usize::from(m.order.is_first(m.group_of[next]));
        tour.push(next);
        at = next;
    }
    tour
}

/// Moves until none gains, starting from the `active` groups (see [`moves::or_opt`]).
fn local_search(m: &Matrix, near: &[Vec<usize>], tour: &mut Vec<usize>, active: &mut [bool]) {
    loop {
        let mut gained = moves::or_opt(m, near, tour, active);
        gained |= moves::two_opt(m, near, tour, active);
        gained |= flip_sides(m, tour, active);
        gained |= set_sides(m, tour, active);
        if !gained {
            return;
        }
    }
}

/// Wakes the groups of `candidate` whose way in or out is not one of `current`'s: where a
/// perturbation changed the tour.
fn wake_changed(m: &Matrix, current: &[usize], candidate: &[usize], active: &mut [bool]) {
    let mut next_of = vec![usize::MAX; m.nodes()];
    let mut at = 0;
    for &n in current {
        next_of[at] = n;
        at = n;
    }
    next_of[at] = END;
    let mut at = 0;
    for &n in candidate.iter().chain(std::iter::once(&END)) {
        if next_of[at] != n {
            for node in [at, n] {
                if node != 0 && node != END {
                    active[m.group_of[node]] = true;
                }
            }
        }
        at = n;
    }
}

/// Each visit from its group's other state, where that gains.
fn flip_sides(m: &Matrix, tour: &mut [usize], active: &mut [bool]) -> bool {
    let mut gained = false;
    for i in 0..tour.len() {
        let (p, q) = (before(tour, i), after(tour, i));
        let now = e(m, p, tour[i]) + e(m, tour[i], q);
        for &other in &m.nodes_of[m.group_of[tour[i]]] {
            if other != tour[i] && e(m, p, other) + e(m, other, q) < now - EPS {
                tour[i] = other;
                moves::wake(m, tour, active, i.saturating_sub(1), i + 1);
                gained = true;
                break;
            }
        }
    }
    gained
}

/// The best sides for the order: a shortest path through one layer per visit (its group's
/// states).
fn set_sides(m: &Matrix, tour: &mut [usize], active: &mut [bool]) -> bool {
    if tour.is_empty() {
        return false;
    }
    let layers: Vec<&[usize]> =
        tour.iter().map(|&t| m.nodes_of[m.group_of[t]].as_slice()).collect();
    // cost[i][s], from[i][s]: the cheapest way to layer i's state s.
    let mut cost: Vec<Vec<f64>> = Vec::with_capacity(layers.len());
    let mut from: Vec<Vec<usize>> = Vec::with_capacity(layers.len());
    cost.push(layers[0].iter().map(|&s| m.c(0, s)).collect());
    from.push(vec![0; layers[0].len()]);
    for i in 1..layers.len() {
        let (mut c, mut f) = (Vec::new(), Vec::new());
        for &s in layers[i] {
            let (k, best) = layers[i - 1]
                .iter()
                .enumerate()
                .map(|(k, &r)| (k, cost[i - 1][k] + m.c(r, s)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .unwrap_or((0, f64::INFINITY));
            c.push(best);
            f.push(k);
        }
        cost.push(c);
        from.push(f);
    }
    let last = layers.len() - 1;
    let (mut k, _) = layers[last]
        .iter()
        .enumerate()
        .map(|(k, &s)| (k, cost[last][k] + m.to_finish[s]))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        .unwrap_or((0, f64::INFINITY));
    let mut sides = vec![0; layers.len()];
    for i in (0..layers.len()).rev() {
        sides[i] = layers[i][k];
        k = from[i][k];
    }
    let better = m.tour_cost(&sides) < m.tour_cost(tour) - EPS;
    if better {
        for i in (0..tour.len()).filter(|&i| sides[i] != tour[i]) {
            moves::wake(m, &sides, active, i.saturating_sub(1), i + 1);
        }
        tour.copy_from_slice(&sides);
    }
    better
}

/// A small kick: a stretch of two to four visits put in a random order, each on a random
/// side.
fn shuffle_stretch(m: &Matrix, tour: &mut [usize], rng: &mut ChaCha8Rng) {
    let n = tour.len();
    let len = rng.random_range(2..=4.min(n));
    let at = rng.random_range(0..=n - len);
    for i in (1..len).rev() {
        let j = rng.random_range(0..=i);
        tour.swap(at + i, at + j);
    }
    for node in &mut tour[at..at + len] {
        let sides = &m.nodes_of[m.group_of[*node]];
        *node = sides[rng.random_range(0..sides.len())];
    }
}

/// The double bridge: A B C D becomes A C B D, at three cuts from `rng`.
fn double_bridge(tour: &mut Vec<usize>, rng: &mut ChaCha8Rng) {
    let n = tour.len();
    let mut cuts = [rng.random_range(1..n), rng.random_range(1..n), rng.random_range(1..n)];
    cuts.sort_unstable();
    let [a, b, c] = cuts;
    if a == b || b == c {
        return;
    }
    let mut out = Vec::with_capacity(n);
    out.extend_from_slice(&tour[..a]);
    out.extend_from_slice(&tour[b..c]);
    out.extend_from_slice(&tour[a..b]);
    out.extend_from_slice(&tour[c..]);
    *tour = out;
}
