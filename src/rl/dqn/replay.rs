//! The replay buffer: a ring of past transitions, sampled at random into batches for the
//! gradient steps.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Transitions for one gradient step.
#[derive(Debug, Default)]
pub(super) struct Batch {
    /// Row-major `batch x inputs`.
    pub(super) obs: Vec<f32>,
    pub(super) actions: Vec<u32>,
    pub(super) rewards: Vec<f32>,
    /// Row-major `batch x inputs`.
    pub(super) next: Vec<f32>,
    pub(super) done: Vec<bool>,
    /// Row-major `batch x actions`.
    pub(super) next_legal: Vec<bool>,
}

/// A ring buffer of transitions (stored as one big [`Batch`]).
#[derive(Debug)]
pub struct Replay {
    capacity: usize,
    inputs: usize,
    actions_per: usize,
    data: Batch,
    at: usize,
}

/// One transition: the network's inputs before and after, the output taken, the reward,
/// whether the episode ended at the goal, and the legal outputs after.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'t> {
    pub obs: &'t [f32],
    pub action: u32,
    pub reward: f32,
    pub next: &'t [f32],
    pub done: bool,
    pub next_legal: &'t [bool],
}

impl Replay {
    pub fn new(capacity: usize, inputs: usize, actions_per: usize) -> Replay {
        let capacity = capacity.max(1);
        Replay { capacity, inputs, actions_per, data: Batch::default(), at: 0 }
    }

    pub fn len(&self) -> usize {
        self.data.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.data.actions.is_empty()
    }

    /// Adds a transition; `next_legal` is padded with `false` (or cut) to the outputs.
    pub fn push(&mut self, t: Transition<'_>) {
        let mut legal = vec![false; self.actions_per];
        for (slot, &l) in legal.iter_mut().zip(t.next_legal) {
            *slot = l;
        }
        let (n, per) = (self.inputs, self.actions_per);
        let full = self.len() >= self.capacity;
        let d = &mut self.data;
        if !full {
            d.obs.extend_from_slice(&t.obs[..n]);
            d.actions.push(t.action);
            d.rewards.push(t.reward);
            d.next.extend_from_slice(&t.next[..n]);
            d.done.push(t.done);
            d.next_legal.extend(legal);
        } else {
            let i = self.at;
            d.obs[i * n..(i + 1) * n].copy_from_slice(&t.obs[..n]);
            d.next[i * n..(i + 1) * n].copy_from_slice(&t.next[..n]);
            (d.actions[i], d.rewards[i], d.done[i]) = (t.action, t.reward, t.done);
            d.next_legal[i * per..(i + 1) * per].copy_from_slice(&legal);
        }
        self.at = (self.at + 1) % self.capacity;
    }

    pub(super) fn sample(&self, count: usize, rng: &mut ChaCha8Rng) -> Batch {
        let (d, n, per) = (&self.data, self.inputs, self.actions_per);
        let mut b = Batch::default();
        for _ in 0..count {
            let i = rng.random_range(0..self.len());
            b.obs.extend_from_slice(&d.obs[i * n..(i + 1) * n]);
            b.actions.push(d.actions[i]);
            b.rewards.push(d.rewards[i]);
            b.next.extend_from_slice(&d.next[i * n..(i + 1) * n]);
            b.done.push(d.done[i]);
            b.next_legal.extend_from_slice(&d.next_legal[i * per..(i + 1) * per]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_replay_buffer_wraps_round() {
        let mut r = Replay::new(3, 2, 4);
        for i in 0..5 {
            let obs = [i as f32; 2];
            let t = Transition {
                obs: &obs,
                action: i,
                reward: 0.0,
                next: &[0.0; 2],
                done: false,
                next_legal: &[true],
            };
            r.push(t);
        }
        assert_eq!(r.len(), 3);
        let mut kept: Vec<u32> = r.data.actions.clone();
        kept.sort();
        assert_eq!(kept, vec![2, 3, 4]);
        // Slot 0 was overwritten by transition 3, its input with it.
        assert_eq!((r.data.actions[0], &r.data.obs[..2]), (3, &[3.0, 3.0][..]));
        assert_eq!(&r.data.next_legal[..4], &[true, false, false, false]);
    }
}
