//! Training: the [`Trainer`] that steps an environment epsilon-greedily, fills the replay
//! buffer and takes the gradient steps, its [`EpisodeLog`]s, and [`evaluate`] for the greedy
//! policy.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{Agent, DqnConfig, Replay, Result, Transition};
use crate::rl::env::{CropRowEnv, EnvConfig};

/// One finished episode, for logs and curves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpisodeLog {
    pub episode: usize,
    /// Rows of the environment (the curriculum stage).
    pub rows: u32,
    pub reward: f32,
    pub success: bool,
    pub steps: u32,
    /// Mean loss of the gradient steps during the episode (0 before learning starts).
    pub loss: f32,
    pub epsilon: f64,
    /// Environment steps so far.
    pub total_steps: usize,
}

/// A training run: the agent, its replay buffer and its generator, stepped one environment
/// step at a time so a caller can report progress, checkpoint or change the stage.
#[derive(Debug)]
pub struct Trainer {
    pub agent: Agent,
    replay: Replay,
    rng: ChaCha8Rng,
    env: CropRowEnv,
    /// The network's input in the current state.
    obs: Vec<f32>,
    steps: usize,
    episodes: usize,
    episode_reward: f32,
    episode_loss: (f32, usize),
}

impl Trainer {
    pub fn new(config: DqnConfig, env: EnvConfig) -> Result<Trainer> {
        let replay = Replay::new(config.buffer, config.inputs(), config.actions());
        let rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x9e37_79b9_7f4a_7c15);
        let agent = Agent::new(config)?;
        let mut env = CropRowEnv::new(env);
        env.reset(agent.config.seed);
        let mut trainer = Trainer {
            agent,
            replay,
            rng,
            env,
            obs: Vec::new(),
            steps: 0,
            episodes: 0,
            episode_reward: 0.0,
            episode_loss: (0.0, 0),
        };
        trainer.observe();
        Ok(trainer)
    }

    fn observe(&mut self) {
        self.obs.clear();
        self.agent.config.encode(&self.env, &mut self.obs);
    }

    /// Moves to another environment (a curriculum stage); the current episode is dropped.
    pub fn set_env(&mut self, env: EnvConfig) {
        self.env = CropRowEnv::new(env);
        let seed = self.next_seed();
        self.env.reset(seed);
        self.observe();
        self.episode_reward = 0.0;
        self.episode_loss = (0.0, 0);
    }

    pub fn env(&self) -> &CropRowEnv {
        &self.env
    }

    pub fn steps(&self) -> usize {
        self.steps
    }

    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Sets the step and episode counts of a resumed run (epsilon follows the step count).
    pub fn skip_to(&mut self, steps: usize, episodes: usize) {
        self.steps = steps;
        self.episodes = episodes;
    }

    fn next_seed(&mut self) -> u64 {
        self.rng.random()
    }

    /// Epsilon-greedy: a random output (a random legal one when masking) or the greedy one.
    fn choose(&mut self, epsilon: f64) -> Result<usize> {
        let config = &self.agent.config;
        let legal = config.mask(&self.env);
        if !self.rng.random_bool(epsilon.clamp(0.0, 1.0)) {
            return self.agent.greedy(&self.obs, config.mask.then_some(legal.as_slice()));
        }
        Ok(if config.mask {
            let choices: Vec<usize> = (0..legal.len()).filter(|&i| legal[i]).collect();
            choices[self.rng.random_range(0..choices.len())]
        } else {
            self.rng.random_range(0..config.actions())
        })
    }

    /// One environment step (and, when due, a gradient step and a target sync); returns the
    /// episode that ended, if one did.
    pub fn step(&mut self) -> Result<Option<EpisodeLog>> {
        let rows = self.env.config().rows;
        let epsilon = self.agent.config.epsilon(self.steps);
        let index = self.choose(epsilon)?;
        let step = self.agent.config.step(&mut self.env, index);
        let next_legal = self.agent.config.mask(&self.env);
        let before = std::mem::take(&mut self.obs);
        self.observe();
        self.replay.push(Transition {
            obs: &before,
            action: index as u32,
            reward: step.reward,
            next: &self.obs,
            done: step.terminated,
            next_legal: &next_legal,
        });
        self.episode_reward += step.reward;
        self.steps += 1;
        let c = &self.agent.config;
        let (warmup, every, batch, target_every) =
            (c.warmup, c.train_every, c.batch, c.target_every);
        if self.steps >= warmup && self.steps.is_multiple_of(every.max(1)) {
            let batch = self.replay.sample(batch, &mut self.rng);
            let loss = self.agent.learn(&batch)?;
            self.episode_loss.0 += loss;
            self.episode_loss.1 += 1;
        }
        if self.steps.is_multiple_of(target_every.max(1)) {
            self.agent.sync_target()?;
        }
        if !(step.terminated || step.truncated) {
            return Ok(None);
        }
        let log = EpisodeLog {
            episode: self.episodes,
            rows,
            reward: self.episode_reward,
            success: step.terminated,
            steps: self.env.steps(),
            loss: if self.episode_loss.1 == 0 {
                0.0
            } else {
                self.episode_loss.0 / self.episode_loss.1 as f32
            },
            epsilon,
            total_steps: self.steps,
        };
        self.episodes += 1;
        self.episode_reward = 0.0;
        self.episode_loss = (0.0, 0);
        let seed = self.next_seed();
        self.env.reset(seed);
        self.observe();
        Ok(Some(log))
    }
}

/// The greedy policy's success rate on `episodes` seeded episodes of `env`.
pub fn evaluate(agent: &Agent, env: EnvConfig, episodes: u64, seed: u64) -> Result<f64> {
    let mut e = CropRowEnv::new(env);
    let mut ok = 0;
    for k in 0..episodes {
        e.reset(seed.wrapping_add(k));
        loop {
            let index = agent.act(&e)?;
            let step = agent.config().step(&mut e, index);
            if step.terminated {
                ok += 1;
            }
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    Ok(ok as f64 / episodes.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::formulation::Formulation;

    #[test]
    fn a_network_for_a_larger_field_chooses_only_legal_actions_on_a_smaller_one() {
        // A curriculum stage: a 7-row network on a 3-row field, masking.
        for formulation in [Formulation::Paper, Formulation::Relative] {
            let config = DqnConfig { formulation, ..DqnConfig::compact(7) };
            let mut t = Trainer::new(config, EnvConfig::new(3)).expect("trainer");
            for k in 0..400 {
                let epsilon = if k % 2 == 0 { 1.0 } else { 0.0 };
                let index = t.choose(epsilon).expect("chooses");
                let step = t.agent.config().step(&mut t.env.clone(), index);
                assert!(!step.illegal, "{formulation:?} {index} in {:?}", t.env.state());
                t.step().expect("steps");
            }
        }
    }
}
