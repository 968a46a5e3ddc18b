//! `CropRowEnv`: the paper's environment ("Reinforcement Learning Formulation").
//!
//! Rows are one unit apart; lane `j` (1..=N-1) runs between rows `j` and `j+1`, as in the
//! rest of furrow. Along a lane the robot stands at whole positions: `0..=sections` inside
//! the corridor (the paper: a corridor of 10 units) and the two row-end positions `-1` and
//! `sections + 1`, where it may change lane or orientation. An action is the paper's
//! `[orientation, move]`: orientation 0 up, 1 down; move 0 forward, 1 backward, `m >= 2`
//! switch to lane `m - 1` (the paper's corridor `m - 1.5`), allowed only at a row end.
//!
//! Rewards, as the paper gives them: -0.2 per step in a corridor; -0.2 x rows traversed for a
//! switch (at least -0.2: a turn-around in place is not free here); -1.5 for turning or oscillating inside a corridor (and for any other illegal move,
//! which leaves the robot where it was); +20 when the goal plant is on the robot's left at the
//! goal's position (the episode ends), +5 more when it got there by the nearer of the goal's
//! two lanes (nearer to the start). An episode is truncated after `max_steps` steps.
//!
//! The paper pays the +5 for *choosing* the nearer lane; paid at the switch, it is a reward a
//! learner farms by switching in and out (the observation cannot say it was paid), so here it
//! is paid at the goal, as the authors' code does with its +10.
//!
//! Where the authors' code (Kantor-Lab/Crop_rl, `main_dqn.py`) differs, this follows the
//! paper: their goal reward is +40 (+10 for the near side) against the paper's +20 (+5);
//! their switch gives the robot a random orientation and their action space is flattened
//! (no orientation), where the paper's action names the orientation; their oscillation
//! penalty is -0.3 on top of the step, the paper's -1.5; their switch to a lane that is not a
//! goal lane costs another -0.5, which the paper does not mention. Their observation has a
//! sixth entry (a copy of the corridor); the paper's has five.

mod action;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use action::{Action, Move, Orientation};

/// The observation `[x_r, y_r, theta_r, g_x, g_y]` in the paper's coordinates: the robot's
/// corridor at `lane - 0.5`, its position, its orientation (0 up, 1 down), the goal plant's
/// row at `row - 1` and its position.
pub type Observation = [f32; 5];

/// The environment's size and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnvConfig {
    /// Crop rows, at least 2 (one lane).
    pub rows: u32,
    /// Sections of a corridor: positions `0..=sections` inside, `-1` and `sections + 1` the row
    /// ends. The paper: 10, at every curriculum stage.
    pub sections: u32,
    /// Steps before an episode is truncated.
    pub max_steps: u32,
}

impl EnvConfig {
    pub fn new(rows: u32) -> EnvConfig {
        EnvConfig { rows, sections: 10, max_steps: 100 }
    }

    fn top(&self) -> i32 {
        self.sections as i32 + 1
    }
}

/// What a step returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub observation: Observation,
    pub reward: f32,
    /// The goal was reached.
    pub terminated: bool,
    /// The step limit was reached first.
    pub truncated: bool,
    /// The action was not allowed here; the robot did not move.
    pub illegal: bool,
}

/// The robot's state in the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    pub lane: u32,
    /// `-1..=sections + 1`.
    pub y: i32,
    pub orientation: Orientation,
}

/// A goal plant: its row and position (`0..=sections`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Target {
    pub row: u32,
    pub y: i32,
}

pub const STEP: f32 = -0.2;
pub const ILLEGAL: f32 = -1.5;
pub const GOAL: f32 = 20.0;
pub const NEAR_SIDE: f32 = 5.0;

/// The environment.
#[derive(Debug, Clone)]
pub struct CropRowEnv {
    config: EnvConfig,
    rng: ChaCha8Rng,
    state: State,
    goal: Target,
    steps: u32,
    /// The last drive's direction of travel along the lane (+1 or -1), for oscillation.
    last_travel: Option<i32>,
    /// The lane the episode started in (for the near-side reward).
    start_lane: u32,
}

impl CropRowEnv {
    /// An environment of `config.rows` rows (at least 2; fewer are raised to 2).
    pub fn new(config: EnvConfig) -> CropRowEnv {
        let config = EnvConfig { rows: config.rows.max(2), ..config };
        let mut env = CropRowEnv {
            config,
            rng: ChaCha8Rng::seed_from_u64(0),
            state: State { lane: 1, y: 0, orientation: Orientation::Up },
            goal: Target { row: 1, y: 0 },
            steps: 0,
            last_travel: None,
            start_lane: 1,
        };
        env.reset(0);
        env
    }

    pub fn config(&self) -> EnvConfig {
        self.config
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn goal(&self) -> Target {
        self.goal
    }

    /// A new episode from a random start (any lane, any position including the row ends,
    /// either orientation) to a random goal (any row, any inside position), drawn from
    /// `seed`; a start that already has the goal on its left is drawn again.
    pub fn reset(&mut self, seed: u64) -> Observation {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        loop {
            let (state, goal) = self.draw();
            self.reset_to(state, goal);
            if !self.at_goal() {
                return self.observation();
            }
        }
    }

    fn draw(&mut self) -> (State, Target) {
        let c = self.config;
        let state = State {
            lane: self.rng.random_range(1..c.rows),
            y: self.rng.random_range(-1..=c.top()),
            orientation: if self.rng.random_bool(0.5) {
                Orientation::Up
            } else {
                Orientation::Down
            },
        };
        let goal = Target {
            row: self.rng.random_range(1..=c.rows),
            y: self.rng.random_range(0..=c.sections as i32),
        };
        (state, goal)
    }

    /// A new episode from `state` to `goal` (clamped into the environment).
    pub fn reset_to(&mut self, state: State, goal: Target) -> Observation {
        let c = self.config;
        self.state = State {
            lane: state.lane.clamp(1, c.rows - 1),
            y: state.y.clamp(-1, c.top()),
            orientation: state.orientation,
        };
        self.goal =
            Target { row: goal.row.clamp(1, c.rows), y: goal.y.clamp(0, c.sections as i32) };
        self.steps = 0;
        self.last_travel = None;
        self.start_lane = self.state.lane;
        self.observation()
    }

    pub fn observation(&self) -> Observation {
        let s = self.state;
        [
            s.lane as f32 - 0.5,
            s.y as f32,
            s.orientation.index() as f32,
            self.goal.row as f32 - 1.0,
            self.goal.y as f32,
        ]
    }

    /// Whether the robot stands at a row end.
    pub fn at_row_end(&self) -> bool {
        self.state.y == -1 || self.state.y == self.config.top()
    }

    /// Of the goal's two lanes (lane `row` facing up, lane `row - 1` facing down), the one
    /// nearer to where the episode started (the lower on a tie).
    pub fn near_goal_lane(&self) -> u32 {
        let lanes = [self.goal.row - 1, self.goal.row];
        let from = self.start_lane;
        lanes
            .into_iter()
            .filter(|l| (1..self.config.rows).contains(l))
            .min_by_key(|l| (l.abs_diff(from), *l))
            .unwrap_or(self.goal.row.min(self.config.rows - 1))
    }

    /// Whether the goal plant is on the robot's left at the goal's position.
    pub fn at_goal(&self) -> bool {
        let (s, g) = (self.state, self.goal);
        let arm_row = match s.orientation {
            Orientation::Up => s.lane,
            Orientation::Down => s.lane + 1,
        };
        s.y == g.y && arm_row == g.row
    }

    /// Whether `action` is allowed in the current state (a mask for a policy).
    pub fn legal(&self, action: Action) -> bool {
        self.outcome(action).is_some()
    }

    /// Where `action` takes the robot, or `None` when it is not allowed.
    fn outcome(&self, action: Action) -> Option<State> {
        let s = self.state;
        let c = self.config;
        let at_end = self.at_row_end();
        match action.motion {
            Move::Forward | Move::Backward => {
                // Turning happens only at a row end.
                if action.orientation != s.orientation && !at_end {
                    return None;
                }
                let y = s.y + travel(action);
                (-1..=c.top()).contains(&y).then_some(State {
                    lane: s.lane,
                    y,
                    orientation: action.orientation,
                })
            }
            Move::Switch { lane } => (at_end && (1..c.rows).contains(&lane)).then_some(State {
                lane,
                y: s.y,
                orientation: action.orientation,
            }),
        }
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// One step.
    pub fn step(&mut self, action: Action) -> Step {
        self.step_or_refuse(Some(action))
    }

    /// One step of a network's choice: `None` (an output naming nothing on this field, such
    /// as a lane it does not have) is an illegal move.
    pub fn step_or_refuse(&mut self, action: Option<Action>) -> Step {
        self.steps += 1;
        let before = self.state;
        let mut reward;
        let illegal;
        match action.and_then(|a| self.outcome(a).map(|next| (a, next))) {
            None => {
                reward = ILLEGAL;
                illegal = true;
            }
            Some((action, next)) => {
                illegal = false;
                match action.motion {
                    Move::Forward | Move::Backward => {
                        let dir = travel(action);
                        // Driving back the way it came, inside the corridor, is oscillating.
                        let inside = (0..=self.config.sections as i32).contains(&before.y);
                        reward =
                            if inside && self.last_travel == Some(-dir) { ILLEGAL } else { STEP };
                        self.last_travel = Some(dir);
                    }
                    Move::Switch { lane } => {
                        // At least one step's cost: the paper's -0.2 x rows traversed leaves a
                        // turn-around in place free, which a learner can idle on for ever.
                        reward = STEP * lane.abs_diff(before.lane).max(1) as f32;
                        self.last_travel = None;
                    }
                }
                self.state = next;
            }
        }
        let terminated = self.at_goal();
        if terminated {
            reward += GOAL;
            if self.state.lane == self.near_goal_lane() {
                reward += NEAR_SIDE;
            }
        }
        let truncated = !terminated && self.steps >= self.config.max_steps;
        Step { observation: self.observation(), reward, terminated, truncated, illegal }
    }
}

/// The change of position a drive makes: forward facing up, or backward facing down, is +1.
fn travel(action: Action) -> i32 {
    match (action.orientation, action.motion) {
        (Orientation::Up, Move::Forward) | (Orientation::Down, Move::Backward) => 1,
        _ => -1,
    }
}

/// A scripted policy for tests: drive to the nearer row end, cross to the nearer goal lane
/// facing the arm's way, drive to the goal.
#[cfg(test)]
pub(crate) fn scripted_action(env: &CropRowEnv) -> Action {
    let (s, g) = (env.state(), env.goal());
    let top = env.config().sections as i32 + 1;
    let in_goal_lane = (s.orientation == Orientation::Up && s.lane == g.row)
        || (s.orientation == Orientation::Down && s.lane + 1 == g.row);
    let drive = |o: Orientation, towards_up: bool| {
        let forward = (o == Orientation::Up) == towards_up;
        Action { orientation: o, motion: if forward { Move::Forward } else { Move::Backward } }
    };
    if in_goal_lane {
        drive(s.orientation, g.y > s.y)
    } else if env.at_row_end() {
        let lane = env.near_goal_lane();
        let o = if lane == g.row { Orientation::Up } else { Orientation::Down };
        Action { orientation: o, motion: Move::Switch { lane } }
    } else {
        drive(s.orientation, s.y > top / 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(rows: u32) -> CropRowEnv {
        CropRowEnv::new(EnvConfig::new(rows))
    }

    pub(super) fn act(o: Orientation, m: Move) -> Action {
        Action { orientation: o, motion: m }
    }

    use Move::{Backward, Forward, Switch};
    use Orientation::{Down, Up};

    #[test]
    fn drives_inside_a_corridor() {
        let mut e = env(5);
        let goal = Target { row: 5, y: 9 };
        e.reset_to(State { lane: 2, y: 4, orientation: Up }, goal);
        let s = e.step(act(Up, Forward));
        assert_eq!((e.state().y, s.reward, s.illegal), (5, STEP, false));
        assert_eq!(s.observation, [1.5, 5.0, 0.0, 4.0, 9.0]);
        let s = e.step(act(Up, Forward));
        assert_eq!((e.state().y, s.reward), (6, STEP));
        // Backward facing up goes down the lane: the way it came, so oscillating.
        let s = e.step(act(Up, Backward));
        assert_eq!((e.state().y, s.reward), (5, ILLEGAL));
        // Facing down, forward goes down too: no change of direction, a plain step.
        e.reset_to(State { lane: 2, y: 4, orientation: Down }, goal);
        let s = e.step(act(Down, Forward));
        assert_eq!((e.state().y, s.reward), (3, STEP));
        let s = e.step(act(Down, Backward));
        assert_eq!((e.state().y, s.reward), (4, ILLEGAL), "oscillating facing down");
    }

    #[test]
    fn turning_inside_a_corridor_is_refused_and_at_a_row_end_allowed() {
        let mut e = env(5);
        let goal = Target { row: 5, y: 9 };
        e.reset_to(State { lane: 2, y: 4, orientation: Up }, goal);
        let s = e.step(act(Down, Forward));
        assert!(s.illegal);
        assert_eq!(s.reward, ILLEGAL);
        assert_eq!(e.state(), State { lane: 2, y: 4, orientation: Up });
        // At the top row end (y = 11) the robot may turn and drive back down.
        e.reset_to(State { lane: 2, y: 11, orientation: Up }, goal);
        let s = e.step(act(Down, Forward));
        assert_eq!((e.state(), s.reward), (State { lane: 2, y: 10, orientation: Down }, STEP));
        // And at the bottom one (y = -1).
        e.reset_to(State { lane: 2, y: -1, orientation: Down }, goal);
        let s = e.step(act(Up, Forward));
        assert_eq!((e.state().y, e.state().orientation, s.illegal), (0, Up, false));
    }

    #[test]
    fn nothing_drives_past_a_row_end() {
        let mut e = env(5);
        let goal = Target { row: 5, y: 9 };
        for (y, o, m) in
            [(11, Up, Forward), (11, Down, Backward), (-1, Down, Forward), (-1, Up, Backward)]
        {
            e.reset_to(State { lane: 3, y, orientation: o }, goal);
            let s = e.step(act(o, m));
            assert!(s.illegal, "{y} {o:?} {m:?}");
            assert_eq!(e.state().y, y);
        }
    }

    #[test]
    fn switches_happen_only_at_row_ends_and_cost_the_rows_crossed() {
        let mut e = env(8);
        let goal = Target { row: 2, y: 3 };
        e.reset_to(State { lane: 6, y: 5, orientation: Up }, goal);
        let s = e.step(act(Up, Switch { lane: 3 }));
        assert!(s.illegal, "inside a corridor");
        assert_eq!(e.state().lane, 6);
        e.reset_to(State { lane: 6, y: 11, orientation: Up }, goal);
        let s = e.step(act(Down, Switch { lane: 4 }));
        assert_eq!(e.state(), State { lane: 4, y: 11, orientation: Down });
        assert!((s.reward - 2.0 * STEP).abs() < 1e-6, "{}", s.reward);
        // Lanes beyond the field: lanes are 1..=7 for 8 rows.
        assert!(e.step(act(Down, Switch { lane: 8 })).illegal);
        assert!(e.step(act(Down, Switch { lane: 0 })).illegal);
        assert_eq!(e.state().lane, 4);
    }

    #[test]
    fn the_nearer_goal_lane_pays_at_the_goal() {
        let mut e = env(8);
        // Goal row 4: lane 4 facing up or lane 3 facing down. From lane 7, lane 4 is nearer.
        let goal = Target { row: 4, y: 0 };
        e.reset_to(State { lane: 7, y: -1, orientation: Up }, goal);
        assert_eq!(e.near_goal_lane(), 4);
        let s = e.step(act(Up, Switch { lane: 4 }));
        assert!((s.reward - 3.0 * STEP).abs() < 1e-6, "nothing for the switch: {}", s.reward);
        let s = e.step(act(Up, Forward));
        assert!(s.terminated);
        assert!((s.reward - (STEP + GOAL + NEAR_SIDE)).abs() < 1e-6, "{}", s.reward);
        // By the far lane: the goal alone.
        e.reset_to(State { lane: 7, y: -1, orientation: Up }, goal);
        e.step(act(Down, Switch { lane: 3 }));
        e.step(act(Down, Backward));
        assert_eq!(e.state(), State { lane: 3, y: 0, orientation: Down });
        assert!(e.at_goal());
        // The edge row 1 has one goal lane only (lane 1, facing up).
        e.reset_to(State { lane: 5, y: -1, orientation: Up }, Target { row: 1, y: 3 });
        assert_eq!(e.near_goal_lane(), 1);
    }

    #[test]
    fn the_goal_is_the_plant_on_the_left() {
        let mut e = env(5);
        // Row 3 at 4: facing up from lane 3, or facing down from lane 2.
        let goal = Target { row: 3, y: 4 };
        e.reset_to(State { lane: 3, y: 3, orientation: Up }, goal);
        let s = e.step(act(Up, Forward));
        assert!(s.terminated && !s.truncated);
        // Lane 3 is the goal lane nearer to the start (it is the start).
        assert!((s.reward - (STEP + GOAL + NEAR_SIDE)).abs() < 1e-6);
        e.reset_to(State { lane: 2, y: 5, orientation: Down }, goal);
        assert!(e.step(act(Down, Forward)).terminated);
        // The right side is not the goal: lane 2 facing up has row 2 on its left.
        e.reset_to(State { lane: 2, y: 3, orientation: Up }, goal);
        assert!(!e.step(act(Up, Forward)).terminated);
        // The edge rows: row 5 from lane 4 facing down, row 1 from lane 1 facing up.
        e.reset_to(State { lane: 4, y: 1, orientation: Down }, Target { row: 5, y: 0 });
        assert!(e.step(act(Down, Forward)).terminated);
        e.reset_to(State { lane: 1, y: 1, orientation: Up }, Target { row: 1, y: 0 });
        assert!(e.step(act(Up, Backward)).terminated);
    }

    #[test]
    fn episodes_are_truncated_at_the_step_limit() {
        let mut e = CropRowEnv::new(EnvConfig { max_steps: 3, ..EnvConfig::new(5) });
        e.reset_to(State { lane: 1, y: -1, orientation: Up }, Target { row: 5, y: 10 });
        assert!(!e.step(act(Up, Forward)).truncated);
        assert!(!e.step(act(Up, Forward)).truncated);
        let s = e.step(act(Up, Forward));
        assert!(s.truncated && !s.terminated);
    }

    #[test]
    fn resets_are_seeded_and_cover_the_environment() {
        let mut a = env(5);
        let mut b = env(5);
        assert_eq!(a.reset(7), b.reset(7));
        let (mut ends, mut lanes, mut rows) = (0, [false; 5], [false; 6]);
        for seed in 0..2_000 {
            a.reset(seed);
            let (s, g) = (a.state(), a.goal());
            assert!((1..5).contains(&s.lane) && (-1..=11).contains(&s.y));
            assert!((1..=5).contains(&g.row) && (0..=10).contains(&g.y));
            ends += usize::from(a.at_row_end());
            lanes[s.lane as usize] = true;
            rows[g.row as usize] = true;
        }
        assert!(ends > 100, "starts at row ends too: {ends}");
        assert!(lanes[1..].iter().all(|&l| l) && rows[1..].iter().all(|&r| r));
    }

    #[test]
    fn the_legal_mask_matches_the_steps() {
        let mut e = env(6);
        for seed in 0..200 {
            e.reset(seed);
            let mask = crate::rl::Formulation::Paper.mask(&e, 6);
            for (i, &legal) in mask.iter().enumerate() {
                let mut probe = e.clone();
                let action = Action::from_index(i, 6).expect("action");
                assert_eq!(!probe.step(action).illegal, legal, "{action:?} in {:?}", e.state());
            }
            // Inside a corridor only the two drives facing the current way are legal (one of
            // them may run into a row end).
            if !e.at_row_end() {
                assert!(mask.iter().filter(|&&l| l).count() <= 2);
            }
        }
    }

    #[test]
    fn a_scripted_policy_reaches_every_goal() {
        // The environment is solvable everywhere, without an illegal move.
        let mut e = env(7);
        for seed in 0..500 {
            e.reset(seed);
            let mut done = false;
            for _ in 0..60 {
                let (s, g) = (e.state(), e.goal());
                let action = scripted_action(&e);
                let step = e.step(action);
                assert!(!step.illegal, "{action:?} in {s:?} to {g:?}");
                if step.terminated {
                    done = true;
                    break;
                }
            }
            assert!(done, "seed {seed}: {:?} -> {:?}", e.state(), e.goal());
        }
    }
}
