//! A tour as the local search walks it: visits (matrix nodes) between the start, node 0,
//! and the finish, [`END`]; the cost of an edge, the nodes either side of a position, and
//! the least gain that counts. The search (`search.rs`) and its moves (`moves.rs`) both
//! price tours with these.

use super::Matrix;

/// A move must gain more than this to count (float noise is no gain).
pub(super) const EPS: f64 = 1e-9;
/// The node after the last: the finish.
pub(super) const END: usize = usize::MAX;

/// The cost from `a` to `b`, where `b` may be [`END`] (the finish).
pub(super) fn e(m: &Matrix, a: usize, b: usize) -> f64 {
    if b == END { m.to_finish[a] } else { m.c(a, b) }
}

/// The node before position `i` (the start before the first).
pub(super) fn before(tour: &[usize], i: usize) -> usize {
    if i == 0 { 0 } else { tour[i - 1] }
}

/// The node after position `i` ([`END`] after the last).
pub(super) fn after(tour: &[usize], i: usize) -> usize {
    tour.get(i + 1).copied().unwrap_or(END)
}
