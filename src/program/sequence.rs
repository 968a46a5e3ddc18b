//! A mission's sequences as the nearest-next order sees them: which of the samples still to
//! plan may come next. The rule is the tour's own ([`Precedence`], over sample indices), so
//! both orders keep sequences alike.

use crate::mission::Mission;
use crate::planner::tour::{Precedence, TourSequence};

/// The samples still to plan, and the order they must keep.
pub(super) struct Waiting {
    order: Precedence,
    done: Vec<bool>,
    firsts_done: usize,
}

impl Waiting {
    /// `mission`'s sequences over `pending` (indices into its samples); the others count as
    /// done.
    pub(super) fn new(mission: &Mission, pending: &[usize]) -> Waiting {
        let mut done = vec![true; mission.samples.len()];
        for &i in pending {
            done[i] = false;
        }
        let sequences: Vec<TourSequence> = mission
            .sequences
            .iter()
            .map(|q| TourSequence { groups: q.samples.clone(), first: q.first })
            .collect();
        let order = Precedence::new(done.len(), &sequences, &|i| !done[i]);
        Waiting { order, done, firsts_done: 0 }
    }

    /// Whether sample `i` may be planned next.
    pub(super) fn ready(&self, i: usize) -> bool {
        self.order.ready(i, &|p| self.done[p], self.firsts_done)
    }

    /// Sample `i` is planned (or skipped).
    pub(super) fn done(&mut self, i: usize) {
        if !std::mem::replace(&mut self.done[i], true) && self.order.is_first(i) {
            self.firsts_done += 1;
        }
    }
}
