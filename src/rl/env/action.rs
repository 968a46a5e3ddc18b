//! The actions of [`CropRowEnv`](super::CropRowEnv): an [`Orientation`] and a [`Move`], and
//! their encoding as the paper's `[orientation, move]` pair and as a network's output index.

use serde::{Deserialize, Serialize};

/// Heading along the lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Orientation {
    Up,
    Down,
}

impl Orientation {
    pub fn index(self) -> u32 {
        match self {
            Orientation::Up => 0,
            Orientation::Down => 1,
        }
    }

    pub fn from_index(i: u32) -> Option<Orientation> {
        match i {
            0 => Some(Orientation::Up),
            1 => Some(Orientation::Down),
            _ => None,
        }
    }
}

/// What the robot does in one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Move {
    Forward,
    Backward,
    /// Cross to this lane at the row end the robot stands at.
    Switch {
        lane: u32,
    },
}

/// The paper's `[orientation, move]` action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Action {
    pub orientation: Orientation,
    pub motion: Move,
}

impl Action {
    /// The paper's pair: `[orientation, move]`, move 0 forward, 1 backward, `lane + 1` switch.
    pub fn pair(self) -> [u32; 2] {
        let m = match self.motion {
            Move::Forward => 0,
            Move::Backward => 1,
            Move::Switch { lane } => lane + 1,
        };
        [self.orientation.index(), m]
    }

    pub fn from_pair([o, m]: [u32; 2]) -> Option<Action> {
        let orientation = Orientation::from_index(o)?;
        let motion = match m {
            0 => Move::Forward,
            1 => Move::Backward,
            m => Move::Switch { lane: m - 1 },
        };
        Some(Action { orientation, motion })
    }

    /// The index of this action among `count(rows)` (a network's output): orientation-major,
    /// `orientation * (rows + 1) + move`.
    pub fn index(self, rows: u32) -> Option<usize> {
        let [o, m] = self.pair();
        (m <= rows).then(|| (o * (rows + 1) + m) as usize)
    }

    pub fn from_index(index: usize, rows: u32) -> Option<Action> {
        let per = rows as usize + 1;
        if index >= 2 * per {
            return None;
        }
        Action::from_pair([(index / per) as u32, (index % per) as u32])
    }

    /// Actions on a field of `rows` rows: two orientations times forward, backward and a
    /// switch to each of the `rows - 1` lanes.
    pub fn count(rows: u32) -> usize {
        2 * (rows as usize + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::env::tests::act;

    use Move::{Backward, Switch};
    use Orientation::{Down, Up};

    #[test]
    fn the_encoding_round_trips() {
        for rows in [2, 5, 65] {
            assert_eq!(Action::count(rows), 2 * (rows as usize + 1));
            for i in 0..Action::count(rows) {
                let a = Action::from_index(i, rows).expect("an action");
                assert_eq!(a.index(rows), Some(i));
                assert_eq!(Action::from_pair(a.pair()), Some(a));
            }
            assert_eq!(Action::from_index(Action::count(rows), rows), None);
        }
        assert_eq!(act(Down, Switch { lane: 11 }).pair(), [1, 12]);
        assert_eq!(act(Up, Backward).pair(), [0, 1]);
        assert_eq!(Action::from_pair([2, 0]), None);
    }
}
