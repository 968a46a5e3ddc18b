//! The local search's moves that change the order: Or-opt (a run of one to three visits
//! moved elsewhere) and 2-opt (a run reversed), each tried only next to the visit's nearest
//! groups (neighbour lists, as LKH and HGS do: a good tour joins near samples), so a pass
//! costs O(N K) instead of O(N^2); and only from groups whose neighbourhood changed since
//! they were last tried (don't-look bits, woken by every move and perturbation). Measured
//! (opt-level 1, 100 random samples of paper-65, `benches/tour_peer.py --rounds 1000`, one
//! run): full scans 3.2 s, neighbour lists 1.8 s, both 0.25 s; so the default affords 15
//! times the rounds it had (3000, not 200) in less time.

use super::Matrix;
use super::edges::{END, EPS, after, before, e};

/// How many of a group's nearest groups a visit is tried next to.
pub(super) const NEAR: usize = 10;

/// Each group's nearest other groups (by the cheaper way between any of their states,
/// either way), nearest first, ties to the lower group; empty for a group left out.
pub(super) fn near_groups(m: &Matrix) -> Vec<Vec<usize>> {
    let g = m.groups();
    let mut d = vec![f64::INFINITY; g * g];
    for a in 1..m.nodes() {
        for b in 1..m.nodes() {
            let (ga, gb) = (m.group_of[a], m.group_of[b]);
            if ga != gb {
                let c = m.c(a, b).min(m.c(b, a));
                d[ga * g + gb] = d[ga * g + gb].min(c);
            }
        }
    }
    (0..g)
        .map(|a| {
            if m.nodes_of[a].is_empty() {
                return Vec::new();
            }
            let mut near: Vec<usize> =
                (0..g).filter(|&b| b != a && !m.nodes_of[b].is_empty()).collect();
            let by = |x: &usize, y: &usize| d[a * g + x].total_cmp(&d[a * g + y]).then(x.cmp(y));
            if near.len() > NEAR {
                near.select_nth_unstable_by(NEAR, by);
                near.truncate(NEAR);
            }
            near.sort_by(by);
            near
        })
        .collect()
}

/// Each group's position in `tour` (`usize::MAX` where it is not visited).
fn positions(m: &Matrix, tour: &[usize]) -> Vec<usize> {
    let mut pos = vec![usize::MAX; m.groups()];
    for (i, &n) in tour.iter().enumerate() {
        pos[m.group_of[n]] = i;
    }
    pos
}

/// Marks the groups at positions `from..=to` of `tour` (clamped) as worth trying again.
pub(super) fn wake(m: &Matrix, tour: &[usize], active: &mut [bool], from: usize, to: usize) {
    for &n in tour.iter().take(to.saturating_add(1)).skip(from) {
        active[m.group_of[n]] = true;
    }
}

/// Or-opt: a run of one to three visits moved into a gap next to one of its ends' nearest
/// groups (or to either end of the tour), its order kept; a single visit may change its side
/// as it moves. The best gap of each run is taken when it gains. Only runs starting at an
/// `active` group are tried (don't-look bits): a group none of whose runs gains is set
/// inactive, and every move wakes the groups around where it took the run from and put it.
pub(super) fn or_opt(
    m: &Matrix,
    near: &[Vec<usize>],
    tour: &mut Vec<usize>,
    active: &mut [bool],
) -> bool {
    let mut gained = false;
    let mut pos = positions(m, tour);
    let mut gaps: Vec<usize> = Vec::with_capacity(4 * NEAR + 2);
    let mut i = 0;
    while i < tour.len() {
        if !active[m.group_of[tour[i]]] {
            i += 1;
            continue;
        }
        let mut moved_here = false;
        for k in 1..=3.min(tour.len() - i) {
            let run: Vec<usize> = tour[i..i + k].iter().map(|&n| m.group_of[n]).collect();
            let (first, last) = (tour[i], tour[i + k - 1]);
            let (p, q) = (before(tour, i), after(tour, i + k - 1));
            let removed = e(m, p, first) + e(m, last, q) - e(m, p, q);
            // The tour without the run: its node at `r`, and a group's place in it.
            let rest_len = tour.len() - k;
            let rest = |r: usize| if r < i { tour[r] } else { tour[r + k] };
            let rest_at = |g: usize| if pos[g] < i { pos[g] } else { pos[g] - k };
            gaps.clear();
            gaps.extend([0, rest_len]);
            for &h in near[run[0]].iter().chain(&near[run[k - 1]]) {
                if !(i..i + k).contains(&pos[h]) && pos[h] != usize::MAX {
                    let r = rest_at(h);
                    gaps.extend([r, r + 1]);
                }
            }
            let sides: &[usize] =
                if k == 1 { &m.nodes_of[run[0]] } else { std::slice::from_ref(&first) };
            let mut best: Option<(usize, usize, f64)> = None;
            for &j in &gaps {
                // The original gap puts the run back where it was.
                if j == i || !m.order.can_move(&run, &pos, i, j) {
                    continue;
                }
                let x = if j == 0 { 0 } else { rest(j - 1) };
                let y = if j < rest_len { rest(j) } else { END };
                for &side in sides {
                    let end = if k == 1 { side } else { last };
                    let added = e(m, x, side) + e(m, end, y) - e(m, x, y);
                    if added < removed - EPS && best.is_none_or(|(_, _, b)| added < b) {
                        best = Some((j, side, added));
                    }
                }
            }
            if let Some((j, side, _)) = best {
                let x = if j == 0 { 0 } else { rest(j - 1) };
                let y = if j < rest_len { rest(j) } else { END };
                let mut segment: Vec<usize> = tour[i..i + k].to_vec();
                segment[0] = if k == 1 { side } else { segment[0] };
                let mut moved: Vec<usize> =
                    tour[..i].iter().chain(&tour[i + k..]).copied().collect();
                moved.splice(j..j, segment);
                *tour = moved;
                // The run and the visits on either side of where it was and where it is.
                for node in [p, q, x, y] {
                    if node != 0 && node != END {
                        active[m.group_of[node]] = true;
                    }
                }
                for g in run {
                    active[g] = true;
                }
                pos = positions(m, tour);
                gained = true;
                moved_here = true;
                break;
            }
        }
        if !moved_here {
            active[m.group_of[tour[i]]] = false;
            i += 1;
        }
    }
    gained
}

/// 2-opt: a run of visits reversed, from position `i` to a position `j` whose group is one
/// of the nearest of the group before `i` (the new edge into the run) or after the run's
/// new end; priced in O(1) by prefix sums of the tour's edges each way, which are made again
/// only after a reversal.
pub(super) fn two_opt(
    m: &Matrix,
    near: &[Vec<usize>],
    tour: &mut [usize],
    active: &mut [bool],
) -> bool {
    let mut gained = false;
    let n = tour.len();
    let mut pos = positions(m, tour);
    // forward[k]: the edges t0 -> t1 ... t(k-1) -> tk; backward[k] the same, reversed.
    let (mut forward, mut backward) = (vec![0.0; n], vec![0.0; n]);
    let sums = |tour: &[usize], forward: &mut [f64], backward: &mut [f64]| {
        for k in 1..n {
            forward[k] = forward[k - 1] + m.c(tour[k - 1], tour[k]);
            backward[k] = backward[k - 1] + m.c(tour[k], tour[k - 1]);
        }
    };
    sums(tour, &mut forward, &mut backward);
    let mut ends: Vec<usize> = Vec::with_capacity(2 * NEAR);
    for i in 0..n.saturating_sub(1) {
        let p = before(tour, i);
        if !active[m.group_of[tour[i]]] && (i == 0 || !active[m.group_of[p]]) {
            continue;
        }
        ends.clear();
        // From the start every end is tried (it has no group, so no neighbours).
        if i == 0 {
            ends.extend(1..n);
        } else {
            // p -> tour[j] joins near groups, or tour[i] -> the visit after j does.
            let into = near[m.group_of[p]].iter().map(|&h| pos[h]);
            let out = near[m.group_of[tour[i]]].iter().map(|&h| pos[h].wrapping_sub(1));
            ends.extend(into.chain(out).filter(|&j| j > i && j < n));
        }
        let mut best: Option<(usize, f64)> = None;
        for &j in &ends {
            // The new ends: p -> tour[j], and tour[i] -> the visit after j.
            let q = after(tour, j);
            let old = e(m, p, tour[i]) + (forward[j] - forward[i]) + e(m, tour[j], q);
            let new = e(m, p, tour[j]) + (backward[j] - backward[i]) + e(m, tour[i], q);
            let gain = old - new;
            let better = gain > EPS && best.is_none_or(|(_, g)| gain > g);
            if better && m.order.can_reverse(tour, &pos, i, j, &|n| m.group_of[n]) {
                best = Some((j, gain));
            }
        }
        if let Some((j, _)) = best {
            tour[i..=j].reverse();
            wake(m, tour, active, i.saturating_sub(1), i);
            wake(m, tour, active, j, j + 1);
            pos = positions(m, tour);
            sums(tour, &mut forward, &mut backward);
            gained = true;
        }
    }
    gained
}
