//! What a Q-network sees of the environment and what its outputs mean: the paper's
//! formulation, and furrow's goal-relative one.
//!
//! Both act in the same [`CropRowEnv`], with the same dynamics and rewards; they differ only
//! in the network's input and output.
//!
//! - [`Formulation::Paper`]: the observation `[x_r, y_r, theta_r, g_x, g_y]` (each entry
//!   one-hot) and the paper's actions `[orientation, move]` with one switch per lane, so the
//!   network's size grows with the largest field it is built for. Absolute lanes make "this
//!   lane is the goal's" something the network must learn for each lane separately; on 10 rows
//!   the compact network reached 13% after 150,000 steps.
//! - [`Formulation::Relative`]: the robot's position, the goal's position and orientation as
//!   before, but the lanes only relative to the robot's: of the goal's two lanes, the nearer
//!   and the farther (from the episode's start), each as an offset from the robot's lane (two or more lower, one lower,
//!   this lane, one higher, two or more higher), which way the nearer one must be faced, and
//!   how many lanes away it is (scaled by 64, so that a switch's cost can be predicted); the
//!   actions are the two drives and the switches to the nearer and to the farther goal lane,
//!   in either orientation (8 outputs). A switch to any other lane is never on a shortest
//!   path (the robot would have to switch again), so nothing a shortest plan needs is lost.
//!   The input and output do not depend on the field's size: what the network learns on 5
//!   rows holds on 65.
//!
//!   Nearer to where the episode started, as the near-side reward counts it, not nearer to
//!   where the robot is: after a switch the robot stands in a goal lane either way, and only
//!   the start says whether the reward will be paid. An input that could not tell (the lanes
//!   named by their heading, or nearer to the robot) made the two switches look alike, and a
//!   64-64 network trained through the curriculum took the farther lane on a fifth to a
//!   quarter of the paper-65 queries.
//!
//!   An edge row has one goal lane only (row 1 no lane 0, row N no lane N); the missing lane
//!   is always the farther one (the robot stands in lanes 1..N-1), so the mask says so and
//!   the input is that of any row with the goal on the same side. (An input that marked the
//!   missing lane made edge rows a state of their own, 2 in 65 episodes on the last stage; a
//!   model trained so looped at the row end on 27 of 10,000 queries.)

use serde::{Deserialize, Serialize};

use super::env::{Action, CropRowEnv, Move, Orientation};

/// The network's view of the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Formulation {
    /// The paper's observation and actions.
    #[default]
    Paper,
    /// Goal-relative lanes and switches (furrow's).
    Relative,
}

/// Buckets of a goal lane's offset from the robot's lane: <= -2, -1, 0, +1, >= +2.
const OFFSETS: usize = 5;
/// Lanes at which the relative formulation's distance input reaches 1.
const DISTANCE_SCALE: i64 = 64;
/// Outputs of the relative formulation: 2 orientations x (forward, backward, switch to the
/// nearer goal lane, switch to the farther one).
const RELATIVE_ACTIONS: usize = 8;

impl Formulation {
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Relative => "relative",
        }
    }

    /// Inputs of the network, for fields of up to `max_rows` rows with `sections` sections.
    pub fn inputs(self, max_rows: u32, sections: u32) -> usize {
        let (rows, sections) = (max_rows as usize, sections as usize);
        match self {
            Formulation::Paper => (rows - 1) + (sections + 3) + 2 + rows + (sections + 1),
            Formulation::Relative => (sections + 3) + 2 + (sections + 1) + 2 + 2 * OFFSETS + 1,
        }
    }

    /// Outputs of the network (one Q-value per action).
    pub fn outputs(self, max_rows: u32) -> usize {
        match self {
            Formulation::Paper => Action::count(max_rows),
            Formulation::Relative => RELATIVE_ACTIONS,
        }
    }

    /// Appends the network's input for the environment's current state.
    ///
    /// Every entry is one-hot, so that "this lane is the goal's" is a sum of weights rather
    /// than an equality the network must carve out of scaled numbers (scaled numbers were
    /// tried first: a 64-64 network stayed near random on 5 rows after 40,000 steps).
    pub fn encode(self, env: &CropRowEnv, max_rows: u32, out: &mut Vec<f32>) {
        let sections = env.config().sections;
        let start = out.len();
        out.resize(start + self.inputs(max_rows, sections), 0.0);
        let mut hot = OneHot { x: &mut out[start..], at: 0 };
        let (s, g) = (env.state(), env.goal());
        let sections = sections as usize;
        match self {
            Formulation::Paper => {
                let rows = max_rows as usize;
                hot.set((s.lane as usize).wrapping_sub(1), rows - 1);
                hot.set((s.y + 1) as usize, sections + 3);
                hot.set(s.orientation.index() as usize, 2);
                hot.set((g.row as usize).wrapping_sub(1), rows);
                hot.set(g.y as usize, sections + 1);
            }
            Formulation::Relative => {
                hot.set((s.y + 1) as usize, sections + 3);
                hot.set(s.orientation.index() as usize, 2);
                hot.set(g.y as usize, sections + 1);
                let lanes = GoalLanes::of(env);
                hot.set(lanes.near_heading.index() as usize, 2);
                let lane = i64::from(s.lane);
                for goal_lane in [lanes.near, lanes.far] {
                    let bucket = (goal_lane - lane).clamp(-2, 2) + 2;
                    hot.set(bucket as usize, OFFSETS);
                }
                // How far the nearer lane is, which a switch pays for: the one number that
                // grows with the field (clamped at 64 lanes, the paper's field).
                let near = (lanes.near - lane).abs().min(DISTANCE_SCALE);
                let at = out.len() - 1;
                out[at] = near as f32 / DISTANCE_SCALE as f32;
            }
        }
    }

    /// The action an output index stands for in the environment's current state, or `None`
    /// when it names nothing on this field (a lane it does not have).
    pub fn action(self, index: usize, env: &CropRowEnv, max_rows: u32) -> Option<Action> {
        let rows = env.config().rows;
        match self {
            Formulation::Paper => {
                Action::from_index(index, max_rows).filter(|a| a.index(rows).is_some())
            }
            Formulation::Relative => {
                if index >= RELATIVE_ACTIONS {
                    return None;
                }
                let orientation = Orientation::from_index((index / 4) as u32)?;
                let motion = match index % 4 {
                    0 => Move::Forward,
                    1 => Move::Backward,
                    k => {
                        let lanes = GoalLanes::of(env);
                        let lane = if k == 2 { lanes.near } else { lanes.far };
                        if !(1..i64::from(rows)).contains(&lane) {
                            return None;
                        }
                        Move::Switch { lane: lane as u32 }
                    }
                };
                Some(Action { orientation, motion })
            }
        }
    }

    /// For each output, whether its action is legal now.
    pub fn mask(self, env: &CropRowEnv, max_rows: u32) -> Vec<bool> {
        (0..self.outputs(max_rows))
            .map(|i| self.action(i, env, max_rows).is_some_and(|a| env.legal(a)))
            .collect()
    }
}

/// The goal's two lanes (lane `row` facing up, lane `row - 1` facing down; either may lie
/// outside the field): the one nearer to where the episode started, whose arrival earns the
/// near-side reward, and the other.
struct GoalLanes {
    near: i64,
    far: i64,
    /// The heading that puts the goal on the arm's side in the nearer lane.
    near_heading: Orientation,
}

impl GoalLanes {
    fn of(env: &CropRowEnv) -> GoalLanes {
        let (up, down) = (i64::from(env.goal().row), i64::from(env.goal().row) - 1);
        if i64::from(env.near_goal_lane()) == up {
            GoalLanes { near: up, far: down, near_heading: Orientation::Up }
        } else {
            GoalLanes { near: down, far: up, near_heading: Orientation::Down }
        }
    }
}

struct OneHot<'x> {
    x: &'x mut [f32],
    at: usize,
}

impl OneHot<'_> {
    /// Sets entry `index` of the next group of `size` (nothing when out of range).
    fn set(&mut self, index: usize, size: usize) {
        if index < size {
            self.x[self.at + index] = 1.0;
        }
        self.at += size;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::env::{State, Target};
    use crate::rl::{EnvConfig, Step};

    fn env(rows: u32, state: State, goal: Target) -> CropRowEnv {
        let mut e = CropRowEnv::new(EnvConfig::new(rows));
        e.reset_to(state, goal);
        e
    }

    fn features(f: Formulation, e: &CropRowEnv, max_rows: u32) -> Vec<f32> {
        let mut out = Vec::new();
        f.encode(e, max_rows, &mut out);
        out
    }

    #[test]
    fn every_input_is_one_hot_per_group() {
        let mut e = CropRowEnv::new(EnvConfig::new(9));
        for seed in 0..300 {
            e.reset(seed);
            let paper = features(Formulation::Paper, &e, 65);
            assert_eq!(paper.len(), Formulation::Paper.inputs(65, 10));
            assert_eq!(paper.iter().sum::<f32>(), 5.0);
            let relative = features(Formulation::Relative, &e, 65);
            assert_eq!(relative.len(), Formulation::Relative.inputs(65, 10));
            let hot: f32 = relative[..relative.len() - 1].iter().sum();
            assert_eq!(hot, 6.0);
        }
    }

    #[test]
    fn the_relative_view_does_not_depend_on_the_field_size() {
        // The same situation near the goal on 6 rows and on 65: the same input, the same
        // actions.
        let state = State { lane: 2, y: 11, orientation: Orientation::Up };
        let goal = Target { row: 4, y: 3 };
        let small = env(6, state, goal);
        let large = env(65, State { lane: 32, ..state }, Target { row: 34, ..goal });
        let f = Formulation::Relative;
        assert_eq!(features(f, &small, 6), features(f, &large, 65));
        assert_eq!(f.mask(&small, 6), f.mask(&large, 65));
        // Row 34's lanes are 34 (facing up) and 33 (facing down); from lane 32, 33 is the
        // nearer. Output 6: facing down, to the nearer; output 3: facing up, to the farther.
        assert_eq!(
            f.action(6, &large, 65),
            Some(Action { orientation: Orientation::Down, motion: Move::Switch { lane: 33 } })
        );
        assert_eq!(
            f.action(3, &small, 6),
            Some(Action { orientation: Orientation::Up, motion: Move::Switch { lane: 4 } })
        );
        // From the other side the nearer lane is the one facing up, and the input says so.
        let above = env(65, State { lane: 40, ..state }, Target { row: 34, ..goal });
        assert_eq!(f.action(2, &above, 65).map(|a| a.motion), Some(Move::Switch { lane: 34 }));
        assert_ne!(features(f, &above, 65), features(f, &large, 65));
    }

    #[test]
    fn the_edge_rows_have_one_goal_lane() {
        let f = Formulation::Relative;
        let at_end = State { lane: 3, y: -1, orientation: Orientation::Down };
        // Row 1: lane 0 does not exist; it is the farther lane, so switching to it is no
        // action, and switching to the nearer (lane 1) is one.
        let e = env(5, at_end, Target { row: 1, y: 2 });
        assert_eq!(f.action(3, &e, 5), None);
        assert_eq!(f.action(7, &e, 5), None);
        assert_eq!(f.action(2, &e, 5).map(|a| a.motion), Some(Move::Switch { lane: 1 }));
        // Row 5 of 5: lane 5 does not exist, lane 4 is the nearer.
        let e = env(5, at_end, Target { row: 5, y: 2 });
        assert_eq!(f.action(3, &e, 5), None);
        assert_eq!(f.action(6, &e, 5).map(|a| a.motion), Some(Move::Switch { lane: 4 }));
        // The input does not say so: it is the input of an inner row with the goal on the
        // same side (row 4 of 6 from lane 2), where the farther lane exists.
        let inner = env(6, State { lane: 2, ..at_end }, Target { row: 4, y: 2 });
        assert_eq!(features(f, &e, 5), features(f, &inner, 6));
        assert_eq!(f.action(3, &inner, 6).map(|a| a.motion), Some(Move::Switch { lane: 4 }));
    }

    #[test]
    fn masks_say_what_the_environment_allows() {
        for f in [Formulation::Paper, Formulation::Relative] {
            let mut e = CropRowEnv::new(EnvConfig::new(7));
            for seed in 0..300 {
                e.reset(seed);
                let mask = f.mask(&e, 12);
                assert_eq!(mask.len(), f.outputs(12));
                assert!(mask.iter().any(|&l| l), "some action is legal");
                for (i, &legal) in mask.iter().enumerate() {
                    let mut probe = e.clone();
                    let step: Step = probe.step_or_refuse(f.action(i, &e, 12));
                    assert_eq!(!step.illegal, legal, "{f:?} output {i} in {:?}", e.state());
                }
            }
        }
    }

    #[test]
    fn the_paper_outputs_are_the_papers_action_indices() {
        let e =
            env(5, State { lane: 1, y: -1, orientation: Orientation::Up }, Target { row: 3, y: 2 });
        for i in 0..Action::count(12) {
            let a = Formulation::Paper.action(i, &e, 12);
            let expected = Action::from_index(i, 12).filter(|a| a.index(5).is_some());
            assert_eq!(a, expected);
        }
    }
}
