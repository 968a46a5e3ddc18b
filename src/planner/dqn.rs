//! The DQN planner's bridge between a field in metres and the paper's environment: a query
//! mapped onto [`CropRowEnv`] as the paper did (each lane split into `sections` equal
//! sections; start and goal snapped to the nearest section point, a start on a row end to
//! the environment's row-end position), a policy rolled out greedily for at most a step
//! limit, and its actions turned back into the plan contract's legs in metres, leaving from
//! the exact start and ending exactly at the goal's y.
//!
//! The policy is any [`Policy`] (the trained network, or a scripted one in tests). A rollout
//! that does not reach the goal, or an action the environment refuses, is a typed
//! [`RolloutError`], never a plan.
//!
//! [`Dqn`] is the planner: a shipped [`Model`] rolled out for at most [`MAX_STEPS`] steps,
//! its plan returned only when the validator accepts it. The network was trained to reach
//! plants; a trip to a pose (a mission's finish) is planned by `astar`.

mod model;

use std::sync::Arc;

use crate::field::Field;
use crate::rl::env::{State, Target};
use crate::rl::{Action, CropRowEnv, EnvConfig, Move, Orientation};
use crate::robot::Robot;

use super::plan::{Plan, PlanBuilder};
use super::query::{Goal, Heading, LanePose, check_pose};
use super::{Astar, Destination, PlanError, Planner, PlannerKind, validate_to};

pub use model::{Model, ModelError, Shipped};

/// Steps a rollout may take (the training environment's episode limit).
pub const MAX_STEPS: u32 = 100;

/// Chooses the next action in the environment's current state.
pub trait Policy {
    /// The action to take, or `None` when the policy has none (an output outside this field).
    fn act(&self, env: &CropRowEnv) -> Option<Action>;
}

/// Why a rollout gave no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RolloutError {
    #[error(
        "the field has alleys, blocked segments or headland obstacles, which the DQN's environment cannot express"
    )]
    FieldNotPlain,
    #[error("the field has {rows} rows; this policy was trained for at most {limit}")]
    TooManyRows { rows: u32, limit: u32 },
    #[error("start lane {lane} is outside the environment's lanes 1..={last} (no outer lanes)")]
    OuterLane { lane: u32, last: u32 },
    #[error("the policy did not reach the goal within {steps} steps")]
    StepLimit { steps: u32 },
    #[error("the policy chose an action the environment refuses ({action}) at step {step}")]
    Illegal { action: String, step: u32 },
    #[error("the policy chose no action at step {step}")]
    NoAction { step: u32 },
}

/// A field mapped onto the environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    pub rows: u32,
    pub sections: u32,
    pub length_m: f64,
}

impl Mapping {
    /// The mapping of `field` for a policy trained on at most `limit` rows.
    pub fn of(field: &Field, sections: u32, limit: u32) -> Result<Mapping, RolloutError> {
        if !field.alleys().is_empty()
            || !field.blocked().is_empty()
            || !field.obstacles().is_empty()
        {
            return Err(RolloutError::FieldNotPlain);
        }
        if field.rows() > limit {
            return Err(RolloutError::TooManyRows { rows: field.rows(), limit });
        }
        Ok(Mapping { rows: field.rows(), sections, length_m: field.row_length_m() })
    }

    /// The environment position of a y in metres: a row end to the row-end position, else
    /// the nearest section point.
    pub fn position(&self, y_m: f64) -> i32 {
        if y_m <= 0.0 {
            -1
        } else if y_m >= self.length_m {
            self.sections as i32 + 1
        } else {
            self.section(y_m)
        }
    }

    /// The nearest section point `0..=sections` of a y in metres (for goals).
    pub fn section(&self, y_m: f64) -> i32 {
        let k = (y_m / self.length_m * f64::from(self.sections)).round();
        k.clamp(0.0, f64::from(self.sections)) as i32
    }

    /// The y in metres of an environment position.
    pub fn metres(&self, position: i32) -> f64 {
        if position <= 0 {
            0.0
        } else if position >= self.sections as i32 {
            self.length_m
        } else {
            f64::from(position) * self.length_m / f64::from(self.sections)
        }
    }

    pub fn env_config(&self, max_steps: u32) -> EnvConfig {
        EnvConfig { rows: self.rows, sections: self.sections, max_steps }
    }
}

fn orientation(h: Heading) -> Orientation {
    match h {
        Heading::Up => Orientation::Up,
        Heading::Down => Orientation::Down,
    }
}

fn heading(o: Orientation) -> Heading {
    match o {
        Orientation::Up => Heading::Up,
        Orientation::Down => Heading::Down,
    }
}

/// Rolls `policy` out from `start` to `goal` on `field` and returns the plan in metres.
pub fn rollout(
    field: &Field,
    mapping: Mapping,
    policy: &impl Policy,
    start: LanePose,
    goal: Goal,
    max_steps: u32,
) -> Result<Plan, RolloutError> {
    let last = mapping.rows - 1;
    if !(1..=last).contains(&start.lane) {
        return Err(RolloutError::OuterLane { lane: start.lane, last });
    }
    let mut env = CropRowEnv::new(mapping.env_config(max_steps));
    let state = State {
        lane: start.lane,
        y: mapping.position(start.y_m),
        orientation: orientation(start.heading),
    };
    env.reset_to(state, Target { row: goal.row, y: mapping.section(goal.y_m) });
    let mut plan = PlanBuilder::new(start, field.row_spacing_m());
    let mut steps = 0;
    while !env.at_goal() {
        if steps >= max_steps {
            return Err(RolloutError::StepLimit { steps });
        }
        let action = policy.act(&env).ok_or(RolloutError::NoAction { step: steps })?;
        let step = env.step(action);
        steps += 1;
        if step.illegal {
            let [o, m] = action.pair();
            return Err(RolloutError::Illegal { action: format!("[{o}, {m}]"), step: steps });
        }
        let now = env.state();
        if let Move::Forward | Move::Backward = action.motion {
            // Every switch and turn at this row end since the last drive is one cross, to
            // the lane and heading the robot drives on with: a switch facing one way and a
            // turn to the other is a switch facing the other (the environment charges the
            // same; the robot saves a turn-around), and two switches are the direct one.
            plan.cross(now.lane, heading(now.orientation));
            // The drive that reaches the goal's section point goes to the goal itself,
            // so snapping never adds a step past the goal and back.
            let to_y_m = if env.at_goal() { goal.y_m } else { mapping.metres(now.y) };
            plan.drive(to_y_m);
        }
    }
    // The environment stops at the goal's section point; the robot stops at the goal.
    let now = env.state();
    plan.cross(now.lane, heading(now.orientation));
    plan.drive(goal.y_m);
    Ok(plan.finish())
}

/// Why the DQN planner gave no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolicyFailure {
    #[error(transparent)]
    Rollout(#[from] RolloutError),
    #[error("its model cannot be used: {0}")]
    Model(#[from] ModelError),
    #[error("its plan breaks the field's rules ({0}), so it is not returned")]
    Rejected(String),
}

/// Why `model` cannot plan on `field` at all (its shape and size), as an error for the
/// user; `Ok` says nothing about single queries.
pub fn fits(model: &Result<Arc<Model>, ModelError>, field: &Field) -> Result<(), PolicyFailure> {
    let model = model.as_ref().map_err(|e| e.clone())?;
    Mapping::of(field, model.config().sections, model.trained_rows())?;
    Ok(())
}

/// The DQN planner on one field.
#[derive(Debug, Clone)]
pub struct Dqn {
    kind: PlannerKind,
    field: Field,
    robot: Robot,
    model: Result<Arc<Model>, ModelError>,
    astar: Astar,
}

impl Dqn {
    /// The planner `kind` with `model` (a shipped one, or one just trained), for `robot`
    /// (its plans are validated for it; trips to a pose go to `astar` for it).
    pub fn new(
        kind: PlannerKind,
        field: &Field,
        robot: &Robot,
        model: Result<Arc<Model>, ModelError>,
    ) -> Dqn {
        Dqn { kind, field: field.clone(), robot: *robot, model, astar: Astar::new(field, robot) }
    }

    fn fail(&self, why: impl Into<PolicyFailure>) -> PlanError {
        PlanError::Policy { planner: self.kind.name(), why: why.into() }
    }
}

impl Planner for Dqn {
    fn kind(&self) -> PlannerKind {
        self.kind
    }

    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        check_pose(&self.field, start, "start")?;
        dest.check(&self.field)?;
        let Destination::Sample(goal) = dest else {
            return self.astar.plan_to(start, dest);
        };
        if let Some(e) = PlanError::unreachable_on_field(&self.field, dest) {
            return Err(e);
        }
        let model = self.model.as_ref().map_err(|e| self.fail(e.clone()))?;
        let mapping = Mapping::of(&self.field, model.config().sections, model.trained_rows())
            .map_err(|e| self.fail(e))?;
        let plan = rollout(&self.field, mapping, model.as_ref(), start, goal, MAX_STEPS)
            .map_err(|e| self.fail(e))?;
        // Never an invalid plan marked ok.
        validate_to(&self.field, &self.robot, start, dest, &plan)
            .map_err(|v| self.fail(PolicyFailure::Rejected(v.to_string())))?;
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::builtin;
    use crate::planner::{Destination, PlannerKind, validate_to};

    /// The scripted stand-in for a trained network.
    struct Scripted;

    impl Policy for Scripted {
        fn act(&self, env: &CropRowEnv) -> Option<Action> {
            Some(crate::rl::env::scripted_action(env))
        }
    }

    fn paper() -> crate::field::Field {
        crate::field::Field::from_yaml_str(builtin::yaml("paper-65").expect("field"), "t")
            .expect("valid")
    }

    #[test]
    fn positions_map_to_sections_and_back() {
        let field = paper();
        let m = Mapping::of(&field, 10, 65).expect("plain");
        assert_eq!((m.position(0.0), m.position(207.0)), (-1, 11));
        assert_eq!((m.position(10.0), m.position(11.0), m.position(196.0)), (0, 1, 9));
        assert_eq!(m.section(0.0), 0);
        assert_eq!(m.section(207.0), 10);
        assert_eq!(
            (m.metres(-1), m.metres(0), m.metres(5), m.metres(11)),
            (0.0, 0.0, 103.5, 207.0)
        );
        assert_eq!(
            Mapping::of(&field, 10, 40),
            Err(RolloutError::TooManyRows { rows: 65, limit: 40 })
        );
        let iowa = crate::field::resolve("iowa-corn").expect("shipped");
        assert_eq!(Mapping::of(&iowa, 10, 65), Err(RolloutError::FieldNotPlain));
    }

    #[test]
    fn a_rollout_becomes_a_valid_plan_ending_at_the_goal() {
        let field = paper();
        let m = Mapping::of(&field, 10, 65).expect("plain");
        let astar = PlannerKind::Astar.build(&field, &Robot::AMIGA);
        let mut worst: f64 = 1.0;
        for (lane, y_m, h, row, goal_y_m) in [
            (3, 10.5, Heading::Up, 12, 45.0),
            (40, 0.0, Heading::Down, 2, 200.0),
            (1, 207.0, Heading::Up, 65, 3.3),
            (64, 100.0, Heading::Down, 1, 100.0),
            (20, 150.0, Heading::Up, 20, 160.0),
        ] {
            let start = LanePose { lane, y_m, heading: h };
            let goal = Goal { row, y_m: goal_y_m };
            let plan = rollout(&field, m, &Scripted, start, goal, 100).expect("reaches");
            let dest = Destination::Sample(goal);
            let length_m = validate_to(&field, &Robot::AMIGA, start, dest, &plan).expect("valid");
            let best_m = astar.plan_to(start, dest).expect("astar").length_m;
            worst = worst.max(length_m / best_m);
            assert!(length_m >= best_m - 1e-9);
        }
        assert!(worst < 1.5, "{worst}");
    }

    #[test]
    fn a_policy_that_fails_is_an_error_not_a_plan() {
        struct Stuck;
        impl Policy for Stuck {
            fn act(&self, env: &CropRowEnv) -> Option<Action> {
                // Back and forth between two positions inside the lane.
                let o = env.state().orientation;
                let motion =
                    if env.steps().is_multiple_of(2) { Move::Forward } else { Move::Backward };
                Some(Action { orientation: o, motion })
            }
        }
        struct Turner;
        impl Policy for Turner {
            fn act(&self, _: &CropRowEnv) -> Option<Action> {
                Some(Action { orientation: Orientation::Down, motion: Move::Forward })
            }
        }
        let field = paper();
        let m = Mapping::of(&field, 10, 65).expect("plain");
        let start = LanePose { lane: 3, y_m: 50.0, heading: Heading::Up };
        let goal = Goal { row: 30, y_m: 100.0 };
        assert_eq!(
            rollout(&field, m, &Stuck, start, goal, 40),
            Err(RolloutError::StepLimit { steps: 40 })
        );
        assert!(matches!(
            rollout(&field, m, &Turner, start, goal, 40),
            Err(RolloutError::Illegal { step: 1, .. })
        ));
        let outer = LanePose { lane: 0, y_m: 50.0, heading: Heading::Up };
        assert!(matches!(
            rollout(&field, m, &Turner, outer, goal, 40),
            Err(RolloutError::OuterLane { .. })
        ));
    }
}
