//! The tour's local search, for more samples than the exact solver takes: a greedy start,
//! then local search to a local optimum (Or-opt moves of one to three samples, 2-opt
//! reversals, and side flips, each evaluated in O(1) from the matrix and prefix sums; then
//! the sides set optimally for the order by a layered shortest path), then rounds of a
//! double-bridge perturbation and local search again, keeping the best. Every choice is a
//! deterministic function of the matrix and the seed. Every move keeps the order's
//! constraints ([`super::precedence`]); a perturbation is repaired into them.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Matrix, TourOptions};

/// A move must gain more than this to count (float noise is no gain).
const EPS: f64 = 1e-9;
/// The node after the last: the finish.
const END: usize = usize::MAX;

pub(super) struct Found {
    pub nodes: Vec<usize>,
    pub stopped: bool,
    pub rounds: u64,
}

/// The search: greedy, local search, then perturbation rounds.
pub(super) fn search(m: &Matrix, options: &TourOptions, stop: &dyn Fn() -> bool) -> Found {
    let mut best = greedy(m);
    local_search(m, &mut best);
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
        local_search(m, &mut candidate);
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

/// The cost from `a` to `b`, where `b` may be [`END`] (the finish).
fn e(m: &Matrix, a: usize, b: usize) -> f64 {
    if b == END { m.to_finish[a] } else { m.c(a, b) }
}

/// The node before position `i` (the start before the first).
fn before(tour: &[usize], i: usize) -> usize {
    if i == 0 { 0 } else { tour[i - 1] }
}

/// The node after position `i` ([`END`] after the last).
fn after(tour: &[usize], i: usize) -> usize {
    tour.get(i + 1).copied().unwrap_or(END)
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

/// Moves until none gains.
fn local_search(m: &Matrix, tour: &mut Vec<usize>) {
    loop {
        let mut gained = or_opt(m, tour);
        gained |= two_opt(m, tour);
        gained |= flip_sides(m, tour);
        gained |= set_sides(m, tour);
        if !gained {
            return;
        }
    }
}

/// Or-opt: a run of one to three visits moved elsewhere, its order kept; a single visit may
/// change its side as it moves.
fn or_opt(m: &Matrix, tour: &mut Vec<usize>) -> bool {
    let mut gained = false;
    let groups = |tour: &[usize]| m.order.positions(tour.iter().map(|&n| m.group_of[n]));
    let mut pos = groups(tour);
    for k in 1..=3 {
        let mut i = 0;
        while i + k <= tour.len() {
            let run: Vec<usize> = tour[i..i + k].iter().map(|&n| m.group_of[n]).collect();
            let (first, last) = (tour[i], tour[i + k - 1]);
            let (p, q) = (before(tour, i), after(tour, i + k - 1));
            let removed = e(m, p, first) + e(m, last, q) - e(m, p, q);
            let rest: Vec<usize> = tour[..i].iter().chain(&tour[i + k..]).copied().collect();
            let sides: &[usize] =
                if k == 1 { &m.nodes_of[m.group_of[first]] } else { std::slice::from_ref(&first) };
            // The gap before position j of `rest` (after its last for j = rest.len()).
            let mut best: Option<(usize, usize, f64)> = None;
            for j in 0..=rest.len() {
                let x = if j == 0 { 0 } else { rest[j - 1] };
                let y = rest.get(j).copied().unwrap_or(END);
                if !m.order.can_move(&run, &pos, i, j) {
                    continue;
                }
                for &side in sides {
                    let end = if k == 1 { side } else { last };
                    let added = e(m, x, side) + e(m, end, y) - e(m, x, y);
                    if added < removed - EPS && best.is_none_or(|(_, _, b)| added < b) {
                        best = Some((j, side, added));
                    }
                }
            }
            if let Some((j, side, _)) = best {
                let mut segment: Vec<usize> = tour[i..i + k].to_vec();
                segment[0] = if k == 1 { side } else { segment[0] };
                let mut moved = rest;
                moved.splice(j..j, segment);
                *tour = moved;
                pos = groups(tour);
                gained = true;
            }
            i += 1;
        }
    }
    gained
}

/// 2-opt: a run of visits reversed, priced in O(1) by prefix sums of the tour's edges each
/// way.
fn two_opt(m: &Matrix, tour: &mut [usize]) -> bool {
    let mut gained = false;
    let n = tour.len();
    let mut pos = m.order.positions(tour.iter().map(|&t| m.group_of[t]));
    let mut i = 0;
    while i + 1 < n {
        // forward[k]: the edges t0 -> t1 ... t(k-1) -> tk; backward[k] the same, reversed.
        let mut forward = vec![0.0; n];
        let mut backward = vec![0.0; n];
        for k in 1..n {
            forward[k] = forward[k - 1] + m.c(tour[k - 1], tour[k]);
            backward[k] = backward[k - 1] + m.c(tour[k], tour[k - 1]);
        }
        let mut best: Option<(usize, f64)> = None;
        for j in i + 1..n {
            // A reversal that breaks the order breaks it for every longer one too.
            if !m.order.can_extend_reversal(m.group_of[tour[i]], m.group_of[tour[j]], &pos, i) {
                break;
            }
            let (p, q) = (before(tour, i), after(tour, j));
            let old = e(m, p, tour[i]) + (forward[j] - forward[i]) + e(m, tour[j], q);
            let new = e(m, p, tour[j]) + (backward[j] - backward[i]) + e(m, tour[i], q);
            let gain = old - new;
            if gain > EPS && best.is_none_or(|(_, g)| gain > g) {
                best = Some((j, gain));
            }
        }
        if let Some((j, _)) = best {
            tour[i..=j].reverse();
            pos = m.order.positions(tour.iter().map(|&t| m.group_of[t]));
            gained = true;
        }
        i += 1;
    }
    gained
}

/// Each visit from its group's other state, where that gains.
fn flip_sides(m: &Matrix, tour: &mut [usize]) -> bool {
    let mut gained = false;
    for i in 0..tour.len() {
        let (p, q) = (before(tour, i), after(tour, i));
        let now = e(m, p, tour[i]) + e(m, tour[i], q);
        for &other in &m.nodes_of[m.group_of[tour[i]]] {
            if other != tour[i] && e(m, p, other) + e(m, other, q) < now - EPS {
                tour[i] = other;
                gained = true;
                break;
            }
        }
    }
    gained
}

/// The best sides for the order: a shortest path through one layer per visit (its group's
/// states).
fn set_sides(m: &Matrix, tour: &mut [usize]) -> bool {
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
