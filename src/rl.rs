//! Reinforcement learning for the DQN planner (the paper's third planner).
//!
//! [`env`] is the paper's `CropRowEnv`, in Rust with the Gym shape: `reset(seed) -> obs`,
//! `step(action) -> (obs, reward, terminated, truncated)`.
//!
//! Architecture invariant: nothing here knows metres, fields or the plan contract; mapping a
//! real field onto the environment and the policy's actions back into legs is the `dqn`
//! planner's job.

pub mod curves;
pub mod dqn;
pub mod env;
pub mod formulation;
pub mod train;

pub use env::{Action, CropRowEnv, EnvConfig, Move, Observation, Orientation, Step};
pub use formulation::Formulation;
