//! A mission's sequences as the nearest-next order sees them: which of the samples still to
//! plan may come next (the one before it in its sequence is planned, and no `first` sample
//! is waiting unless it is one).

use crate::mission::Mission;

/// The samples still to plan, and the order they must keep.
pub(super) struct Waiting {
    /// The sample before each sample in its sequence.
    pred: Vec<Option<usize>>,
    first: Vec<bool>,
    pending: Vec<bool>,
    firsts_pending: usize,
}

impl Waiting {
    /// `mission`'s sequences over `pending` (indices into its samples).
    pub(super) fn new(mission: &Mission, pending: &[usize]) -> Waiting {
        let n = mission.samples.len();
        let mut w = Waiting {
            pred: vec![None; n],
            first: vec![false; n],
            pending: vec![false; n],
            firsts_pending: 0,
        };
        for &i in pending {
            w.pending[i] = true;
        }
        for q in &mission.sequences {
            for pair in q.samples.windows(2) {
                w.pred[pair[1]] = Some(pair[0]);
            }
            for &i in &q.samples {
                w.first[i] = q.first;
                w.firsts_pending += usize::from(q.first && w.pending[i]);
            }
        }
        w
    }

    /// Whether sample `i` may be planned next.
    pub(super) fn ready(&self, i: usize) -> bool {
        self.pred[i].is_none_or(|p| !self.pending[p]) && (self.first[i] || self.firsts_pending == 0)
    }

    /// Sample `i` is planned (or skipped).
    pub(super) fn done(&mut self, i: usize) {
        if std::mem::take(&mut self.pending[i]) && self.first[i] {
            self.firsts_pending -= 1;
        }
    }
}
