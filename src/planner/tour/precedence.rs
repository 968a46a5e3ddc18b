//! The order a tour must keep: sequences (each sample after the one before it in its
//! sequence, others may come between) and the samples that come first (a `first` sequence:
//! before every other sample). The solvers ask it which group may come next (the exact
//! solver, the greedy start), whether a move keeps the order (Or-opt and 2-opt, in O(1)
//! from the visits' positions), and to repair a perturbed tour.

use super::TourSequence;

/// The constraints over the groups the tour visits (a group left out is passed over: its
/// sequence's next group comes after the one before it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Precedence {
    /// The group that must come before each group, and the one that must come after.
    pred: Vec<Option<usize>>,
    succ: Vec<Option<usize>>,
    /// Groups of a `first` sequence.
    first: Vec<bool>,
    /// How many visited groups are first.
    firsts: usize,
    /// The sequences over visited groups, in order (for [`Precedence::repair`]), and the
    /// one each group is in.
    chains: Vec<Vec<usize>>,
    chain_of: Vec<Option<usize>>,
}

impl Precedence {
    /// The constraints of `sequences` over `groups` groups, of which `visited` are toured. A
    /// group named a second time (in any sequence) is taken where it was named first.
    pub fn new(
        groups: usize,
        sequences: &[TourSequence],
        visited: &dyn Fn(usize) -> bool,
    ) -> Precedence {
        let mut p = Precedence {
            pred: vec![None; groups],
            succ: vec![None; groups],
            first: vec![false; groups],
            firsts: 0,
            chains: Vec::new(),
            chain_of: vec![None; groups],
        };
        let mut named = vec![false; groups];
        for sequence in sequences {
            let mut chain = Vec::new();
            for &g in &sequence.groups {
                if g >= groups || named[g] {
                    continue;
                }
                named[g] = true;
                if !visited(g) {
                    continue;
                }
                if let Some(&before) = chain.last() {
                    p.pred[g] = Some(before);
                    p.succ[before] = Some(g);
                }
                if sequence.first {
                    p.first[g] = true;
                    p.firsts += 1;
                }
                p.chain_of[g] = Some(p.chains.len());
                chain.push(g);
            }
            if !chain.is_empty() {
                p.chains.push(chain);
            }
        }
        p
    }

    /// Whether there is any constraint at all.
    pub(super) fn is_empty(&self) -> bool {
        self.chains.is_empty()
    }

    /// Each sequence over the visited groups, and whether it comes first.
    pub(super) fn chains(&self) -> impl Iterator<Item = (&[usize], bool)> {
        self.chains.iter().map(|c| (c.as_slice(), self.first[c[0]]))
    }

    pub fn is_first(&self, g: usize) -> bool {
        self.first.get(g).copied().unwrap_or(false)
    }

    /// The group that must come before `g`.
    pub(super) fn pred(&self, g: usize) -> Option<usize> {
        self.pred.get(g).copied().flatten()
    }

    /// Whether `g` may come next after the groups `done` says are visited, `firsts_done` of
    /// them first.
    pub fn ready(&self, g: usize, done: &dyn Fn(usize) -> bool, firsts_done: usize) -> bool {
        self.pred(g).is_none_or(done) && (self.is_first(g) || firsts_done == self.firsts)
    }

    /// Whether moving the run of groups `run` (at positions `i..i + run.len()` of a tour that
    /// keeps the order, with positions `pos`) into the gap before position `j` of the tour
    /// without it keeps the order.
    pub(super) fn can_move(&self, run: &[usize], pos: &[usize], i: usize, j: usize) -> bool {
        if self.is_empty() {
            return true;
        }
        let k = run.len();
        let inside = |g: usize| (i..i + k).contains(&pos[g]);
        // The position in the tour without the run.
        let rest_at = |g: usize| if pos[g] < i { pos[g] } else { pos[g] - k };
        // The first groups are the rest's first ones, as the order is kept.
        let firsts_in_rest = self.firsts - run.iter().filter(|&&g| self.first[g]).count();
        run.iter().all(|&g| {
            let pred_ok = self.pred[g].is_none_or(|p| inside(p) || rest_at(p) < j);
            let succ_ok = self.succ[g].is_none_or(|s| inside(s) || rest_at(s) >= j);
            let first_ok = if self.first[g] { j <= firsts_in_rest } else { j >= firsts_in_rest };
            pred_ok && succ_ok && first_ok
        })
    }

    /// Whether reversing positions `i..=j` of `tour` (whose groups `group_of` gives, at
    /// positions `pos`), which keeps the order, keeps it: no group of the run may have to
    /// come after another of it, and the run must not mix first groups with others. O(j - i):
    /// asked only of a reversal that gains.
    pub(super) fn can_reverse(
        &self,
        tour: &[usize],
        pos: &[usize],
        i: usize,
        j: usize,
        group_of: &dyn Fn(usize) -> usize,
    ) -> bool {
        if self.is_empty() {
            return true;
        }
        let first = self.first[group_of(tour[i])];
        tour[i + 1..=j].iter().all(|&n| {
            let g = group_of(n);
            self.first[g] == first && self.pred[g].is_none_or(|p| pos[p] < i)
        })
    }

    /// Puts a tour (of `nodes`, whose groups `group_of` gives) back in order: the first
    /// groups to the front (the others' order kept), then each sequence's visits into the
    /// places its visits hold, in the sequence's order.
    pub(super) fn repair(&self, tour: &mut Vec<usize>, group_of: &dyn Fn(usize) -> usize) {
        if self.is_empty() {
            return;
        }
        let (mut front, back): (Vec<usize>, Vec<usize>) =
            tour.iter().partition(|&&n| self.first[group_of(n)]);
        front.extend(back);
        *tour = front;
        let mut node_of = vec![usize::MAX; self.pred.len()];
        for &n in tour.iter() {
            node_of[group_of(n)] = n;
        }
        // Each chain's places, in the tour's order.
        let mut places: Vec<Vec<usize>> = vec![Vec::new(); self.chains.len()];
        for (i, &n) in tour.iter().enumerate() {
            if let Some(c) = self.chain_of[group_of(n)] {
                places[c].push(i);
            }
        }
        for (chain, places) in self.chains.iter().zip(places) {
            let present = chain.iter().filter(|&&g| node_of[g] != usize::MAX);
            for (place, &g) in places.into_iter().zip(present) {
                tour[place] = node_of[g];
            }
        }
    }

    /// Whether a tour of groups (all visited groups, or some of them) keeps the order.
    #[cfg(test)]
    pub(super) fn kept_by(&self, groups: &[usize]) -> bool {
        if self.is_empty() {
            return true;
        }
        let mut pos = vec![usize::MAX; self.pred.len()];
        for (i, &g) in groups.iter().enumerate() {
            pos[g] = i;
        }
        let others_from = groups.iter().position(|&g| !self.first[g]).unwrap_or(groups.len());
        groups[others_from..].iter().all(|&g| !self.first[g])
            && groups
                .iter()
                .all(|&g| self.pred[g].is_none_or(|p| pos[p] == usize::MAX || pos[p] < pos[g]))
    }
}
