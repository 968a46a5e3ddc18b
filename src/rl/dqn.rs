//! Deep Q-learning with candle (CPU): an MLP Q-network, a replay buffer, a target network,
//! epsilon-greedy exploration, the Huber loss and Adam.
//!
//! What the network sees and what its outputs mean is the config's [`Formulation`] (the
//! paper's, or furrow's goal-relative one); either way one network, sized for the largest
//! field of a curriculum, serves every stage. With `mask` the agent chooses, and bootstraps,
//! only among the actions legal in a state; without it, it must learn to avoid illegal ones
//! from their penalty (the paper's way).
//!
//! Weights are initialised from the config's seed (candle cannot seed its CPU generator), so a
//! run is reproducible.

mod replay;
mod trainer;

use std::path::Path;

use candle_core::{D, DType, Device, Tensor};
use candle_nn::{AdamW, Linear, Module, Optimizer, ParamsAdamW, VarBuilder, VarMap, linear};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::env::CropRowEnv;
use super::formulation::Formulation;
use replay::Batch;
pub use replay::{Replay, Transition};
pub use trainer::{EpisodeLog, Trainer, evaluate};

/// A failure of the network library.
#[derive(Debug, thiserror::Error)]
#[error("the Q-network: {0}")]
pub struct DqnError(#[from] candle_core::Error);

type Result<T> = std::result::Result<T, DqnError>;

/// How to learn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DqnConfig {
    /// Hidden layer widths (ReLU between them). The paper: three of 1,024.
    pub hidden: Vec<usize>,
    /// The network's input and output.
    #[serde(default)]
    pub formulation: Formulation,
    /// The largest field the network is for (the paper's formulation sizes its input and
    /// output by it; both formulations plan on no larger field).
    pub max_rows: u32,
    /// Positions per corridor in the environment (for scaling the input).
    pub sections: u32,
    pub learning_rate: f64,
    pub gamma: f64,
    pub batch: usize,
    pub buffer: usize,
    /// Steps of random play before learning starts.
    pub warmup: usize,
    /// One gradient step every this many environment steps.
    pub train_every: usize,
    /// Copy the online network into the target network every this many steps.
    pub target_every: usize,
    pub epsilon_start: f64,
    pub epsilon_end: f64,
    /// Steps over which epsilon falls linearly from start to end.
    pub epsilon_steps: usize,
    /// Choose and bootstrap only among legal actions.
    pub mask: bool,
    /// Rewards are multiplied by this before learning, so Q-values stay near 1 where Adam's
    /// steps are the right size (the goal's +20 would take thousands of steps to reach).
    pub reward_scale: f32,
    pub seed: u64,
}

impl DqnConfig {
    /// A small network that learns small fields in seconds. Tuned on 5 rows (greedy success
    /// after 70,000 steps, seeds 1-3: 94.8%, 93.8%, 98.6%; with gamma 0.99 or plain DQN it
    /// stayed below 20%).
    pub fn compact(max_rows: u32) -> DqnConfig {
        DqnConfig {
            hidden: vec![64, 64],
            formulation: Formulation::Paper,
            max_rows,
            sections: 10,
            learning_rate: 5e-4,
            gamma: 0.95,
            batch: 64,
            buffer: 50_000,
            warmup: 500,
            train_every: 1,
            target_every: 250,
            epsilon_start: 1.0,
            epsilon_end: 0.05,
            epsilon_steps: 20_000,
            mask: true,
            reward_scale: 0.05,
            seed: 1,
        }
    }

    /// The paper's network: an MLP with three hidden layers of 1,024 units.
    pub fn paper(max_rows: u32) -> DqnConfig {
        DqnConfig { hidden: vec![1024, 1024, 1024], ..DqnConfig::compact(max_rows) }
    }

    pub fn epsilon(&self, step: usize) -> f64 {
        let t = (step as f64 / self.epsilon_steps.max(1) as f64).min(1.0);
        self.epsilon_start + t * (self.epsilon_end - self.epsilon_start)
    }

    /// Outputs of the network.
    pub fn actions(&self) -> usize {
        self.formulation.outputs(self.max_rows)
    }

    /// Inputs of the network.
    pub fn inputs(&self) -> usize {
        self.formulation.inputs(self.max_rows, self.sections)
    }

    /// The network's input for the environment's state, appended to `out`.
    pub fn encode(&self, env: &CropRowEnv, out: &mut Vec<f32>) {
        self.formulation.encode(env, self.max_rows, out);
    }

    /// The legal outputs in the environment's state.
    pub fn mask(&self, env: &CropRowEnv) -> Vec<bool> {
        self.formulation.mask(env, self.max_rows)
    }

    /// One step of the environment with the action at output `index`.
    pub fn step(&self, env: &mut CropRowEnv, index: usize) -> super::Step {
        let action = self.formulation.action(index, env, self.max_rows);
        env.step_or_refuse(action)
    }
}

/// The output with the largest Q-value, among the `legal` ones when given (`None` when none
/// is legal).
pub fn best_output(q: &[f32], legal: Option<&[bool]>) -> Option<usize> {
    q.iter()
        .enumerate()
        .filter(|(i, _)| legal.is_none_or(|m| m.get(*i).copied().unwrap_or(false)))
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
}

/// An MLP with ReLU between layers.
struct QNet {
    layers: Vec<Linear>,
}

impl QNet {
    fn new(vb: VarBuilder<'_>, config: &DqnConfig) -> Result<QNet> {
        let mut widths = vec![config.inputs()];
        widths.extend(&config.hidden);
        widths.push(config.actions());
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| linear(w[0], w[1], vb.pp(format!("l{i}"))))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(QNet { layers })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut x = x.clone();
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(&x)?;
            if i + 1 < self.layers.len() {
                x = x.relu()?;
            }
        }
        Ok(x)
    }
}

/// Sets every variable of `varmap` from a seeded generator: weights and biases uniform in
/// +-1/sqrt(fan-in), as PyTorch's `nn.Linear` does.
fn seeded_init(varmap: &VarMap, seed: u64) -> Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let vars = varmap.data().lock().map_err(|_| candle_core::Error::Msg("poisoned".into()))?;
    let mut names: Vec<&String> = vars.keys().collect();
    names.sort();
    for name in names {
        let var = &vars[name];
        let dims = var.dims().to_vec();
        // Weights are (out, in); a bias (out) takes the fan-in of its layer's weight.
        let fan_in = if dims.len() == 2 {
            dims[1]
        } else {
            let weight = name.replace("bias", "weight");
            vars.get(&weight).map_or(1, |w| w.dims()[1])
        };
        let bound = 1.0 / (fan_in as f32).sqrt();
        let values: Vec<f32> =
            (0..var.elem_count()).map(|_| rng.random_range(-bound..bound)).collect();
        var.set(&Tensor::from_vec(values, dims, var.device())?)?;
    }
    Ok(())
}

/// A Q-network with its target network and optimiser.
pub struct Agent {
    config: DqnConfig,
    device: Device,
    varmap: VarMap,
    net: QNet,
    target_varmap: VarMap,
    target: QNet,
    optimizer: AdamW,
}

impl std::fmt::Debug for Agent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Agent").field("config", &self.config).finish_non_exhaustive()
    }
}

impl Agent {
    pub fn new(config: DqnConfig) -> Result<Agent> {
        let device = Device::Cpu;
        let varmap = VarMap::new();
        let net = QNet::new(VarBuilder::from_varmap(&varmap, DType::F32, &device), &config)?;
        seeded_init(&varmap, config.seed)?;
        let target_varmap = VarMap::new();
        let target =
            QNet::new(VarBuilder::from_varmap(&target_varmap, DType::F32, &device), &config)?;
        // Plain Adam: AdamW without weight decay.
        let params =
            ParamsAdamW { lr: config.learning_rate, weight_decay: 0.0, ..Default::default() };
        let optimizer = AdamW::new(varmap.all_vars(), params)?;
        let mut agent = Agent { config, device, varmap, net, target_varmap, target, optimizer };
        agent.sync_target()?;
        Ok(agent)
    }

    pub fn config(&self) -> &DqnConfig {
        &self.config
    }

    /// Copies the online network's weights into the target network.
    pub fn sync_target(&mut self) -> Result<()> {
        let online =
            self.varmap.data().lock().map_err(|_| candle_core::Error::Msg("poisoned".into()))?;
        let target = self
            .target_varmap
            .data()
            .lock()
            .map_err(|_| candle_core::Error::Msg("poisoned".into()))?;
        for (name, var) in online.iter() {
            if let Some(t) = target.get(name) {
                t.set(&var.as_tensor().copy()?)?;
            }
        }
        Ok(())
    }

    /// `features` holds whole inputs, one after another.
    fn input(&self, features: &[f32]) -> Result<Tensor> {
        let n = self.config.inputs();
        Ok(Tensor::from_vec(features.to_vec(), (features.len() / n, n), &self.device)?)
    }

    /// The Q-values of one input.
    pub fn q_values(&self, features: &[f32]) -> Result<Vec<f32>> {
        let q = self.net.forward(&self.input(features)?)?;
        Ok(q.squeeze(0)?.to_vec1::<f32>()?)
    }

    /// The greedy output for one input, among `legal` ones when given.
    pub fn greedy(&self, features: &[f32], legal: Option<&[bool]>) -> Result<usize> {
        Ok(best_output(&self.q_values(features)?, legal).unwrap_or(0))
    }

    /// The greedy output in the environment's state (among the legal ones when masking).
    pub fn act(&self, env: &CropRowEnv) -> Result<usize> {
        let mut x = Vec::with_capacity(self.config.inputs());
        self.config.encode(env, &mut x);
        let legal = self.config.mask.then(|| self.config.mask(env));
        self.greedy(&x, legal.as_deref())
    }

    /// One gradient step on a batch; returns the loss.
    fn learn(&mut self, batch: &Batch) -> Result<f32> {
        let n = batch.actions.len();
        let a = self.config.actions();
        let obs = self.input(&batch.obs)?;
        let next = self.input(&batch.next)?;
        let q = self.net.forward(&obs)?;
        let actions = Tensor::from_vec(batch.actions.clone(), (n, 1), &self.device)?;
        let taken = q.gather(&actions, 1)?.squeeze(1)?;
        // Double DQN: the online network picks the next action, the target network values it
        // (plain DQN's max over the target network overestimates).
        let offset: Vec<f32> = batch
            .next_legal
            .iter()
            .map(|&l| if l || !self.config.mask { 0.0 } else { -1e6 })
            .collect();
        let offset = Tensor::from_vec(offset, (n, a), &self.device)?;
        let online_next = self.net.forward(&next)?.detach().broadcast_add(&offset)?;
        let pick = online_next.argmax_keepdim(D::Minus1)?;
        let best_next = self.target.forward(&next)?.detach().gather(&pick, 1)?.squeeze(1)?;
        let not_done: Vec<f32> = batch.done.iter().map(|&d| if d { 0.0 } else { 1.0 }).collect();
        let not_done = Tensor::from_vec(not_done, n, &self.device)?;
        let scale = self.config.reward_scale;
        let rewards: Vec<f32> = batch.rewards.iter().map(|r| r * scale).collect();
        let rewards = Tensor::from_vec(rewards, n, &self.device)?;
        let target = (rewards + (best_next * not_done)?.affine(self.config.gamma, 0.0)?)?.detach();
        let loss = candle_nn::loss::huber(&taken, &target, 1.0)?;
        self.optimizer.backward_step(&loss)?;
        Ok(loss.to_scalar::<f32>()?)
    }

    /// Saves the online network as safetensors.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(self.varmap.save(path)?)
    }

    /// Loads weights saved by [`Agent::save`] into this agent (and its target network).
    pub fn load(&mut self, path: &Path) -> Result<()> {
        self.varmap.load(path)?;
        self.sync_target()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::env::EnvConfig;

    /// The network's input for some state of a 5-row field.
    pub(super) fn some_input(config: &DqnConfig) -> Vec<f32> {
        let mut e = CropRowEnv::new(EnvConfig::new(5));
        e.reset(3);
        let mut x = Vec::new();
        config.encode(&e, &mut x);
        x
    }

    #[test]
    fn the_same_seed_gives_the_same_network() {
        let config = DqnConfig::compact(5);
        let x = some_input(&config);
        let a = Agent::new(config.clone()).expect("agent");
        let b = Agent::new(config.clone()).expect("agent");
        assert_eq!(a.q_values(&x).expect("q"), b.q_values(&x).expect("q"));
        let c = Agent::new(DqnConfig { seed: 2, ..config }).expect("agent");
        assert_ne!(a.q_values(&x).expect("q"), c.q_values(&x).expect("q"));
    }

    #[test]
    fn epsilon_falls_linearly() {
        let c = DqnConfig::compact(5);
        assert_eq!(c.epsilon(0), 1.0);
        assert!((c.epsilon(10_000) - 0.525).abs() < 1e-9);
        assert!((c.epsilon(50_000) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_config_without_a_formulation_reads_as_the_papers() {
        let mut json = serde_json::to_value(DqnConfig::compact(5)).expect("json");
        json.as_object_mut().expect("object").remove("formulation");
        let config: DqnConfig = serde_json::from_value(json).expect("reads");
        assert_eq!(config.formulation, Formulation::Paper);
    }
}

#[cfg(test)]
mod learn_tests {
    use super::*;

    #[test]
    fn a_repeated_terminal_reward_is_learned() {
        let config = DqnConfig { hidden: vec![32], learning_rate: 1e-3, ..DqnConfig::compact(5) };
        let mut agent = Agent::new(config).expect("agent");
        let x = tests::some_input(agent.config());
        let (n, a) = (agent.config().inputs(), agent.config().actions());
        let mut replay = Replay::new(10, n, a);
        for (action, reward) in [(3, 20.0), (5, -20.0)] {
            let t = Transition { obs: &x, action, reward, next: &x, done: true, next_legal: &[] };
            replay.push(t);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..500 {
            let b = replay.sample(8, &mut rng);
            agent.learn(&b).expect("learns");
        }
        let q = agent.q_values(&x).expect("q");
        // The reward scaled by 0.05.
        assert!((q[3] - 1.0).abs() < 0.05, "{q:?}");
        assert!((q[5] + 1.0).abs() < 0.05, "{q:?}");
    }
}
