//! A trained Q-network for planning: the safetensors and the sidecar that `furrow train`
//! writes, evaluated with nalgebra.
//!
//! Why not candle, which trained it: a plan is a dozen or so forward passes of a 64-64
//! network, and at that size candle's per-operation overhead (tensor allocation, dispatch)
//! is most of the cost: `cargo bench --bench planners -- dqn-forward` measured 1.0 us here
//! against candle's 3.1 us for the same input, in one run. The test
//! `the_planning_network_computes_what_candle_computes` holds the two to the same Q-values.

use std::sync::{Arc, OnceLock};

use nalgebra::{DMatrix, DVector};
use safetensors::{Dtype, SafeTensors};

use super::Policy;
use crate::rl::dqn::DqnConfig;
use crate::rl::train::Checkpoint;
use crate::rl::{Action, CropRowEnv, Formulation};

/// Why a model could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A file the caller could not read (the planner reads none; `furrow bench --model`
    /// reads the weights and the sidecar).
    #[error("{file}: {why}")]
    Read { file: String, why: String },
    #[error("{file}: not a safetensors file: {why}")]
    Format { file: String, why: String },
    #[error("{file}: the network has no tensor `{name}`; the sidecar describes another network")]
    Missing { file: String, name: String },
    #[error("{file}: tensor `{name}` is {found}; the sidecar's network needs {expected:?} of F32")]
    Shape { file: String, name: String, found: String, expected: Vec<usize> },
    #[error("{file}: not a furrow training sidecar: {why}")]
    Sidecar { file: String, why: String },
}

/// One layer: `y = W x + b`.
#[derive(Debug, Clone)]
struct Layer {
    weight: DMatrix<f32>,
    bias: DVector<f32>,
}

/// A Q-network ready to plan with.
#[derive(Debug, Clone)]
pub struct Model {
    config: DqnConfig,
    /// The largest field it was trained on (the last curriculum stage it finished).
    trained_rows: u32,
    layers: Vec<Layer>,
}

impl Model {
    /// A model from the bytes of a weights file and the text of its sidecar; `file` names
    /// them in errors.
    pub fn from_bytes(weights: &[u8], sidecar: &str, file: &str) -> Result<Model, ModelError> {
        let checkpoint: Checkpoint = serde_json::from_str(sidecar)
            .map_err(|e| ModelError::Sidecar { file: file.into(), why: e.to_string() })?;
        let stages = checkpoint.curriculum.stages();
        let done = checkpoint.stage.min(stages.len());
        let Some(&trained_rows) = done.checked_sub(1).and_then(|i| stages.get(i)) else {
            let why = "it has not finished a curriculum stage".to_string();
            return Err(ModelError::Sidecar { file: file.into(), why });
        };
        let config = checkpoint.config;
        let tensors = SafeTensors::deserialize(weights)
            .map_err(|e| ModelError::Format { file: file.into(), why: e.to_string() })?;
        let mut widths = vec![config.inputs()];
        widths.extend(&config.hidden);
        widths.push(config.actions());
        let mut layers = Vec::new();
        for (i, w) in widths.windows(2).enumerate() {
            let (inputs, outputs) = (w[0], w[1]);
            let weight = read(&tensors, &format!("l{i}.weight"), &[outputs, inputs], file)?;
            let bias = read(&tensors, &format!("l{i}.bias"), &[outputs], file)?;
            layers.push(Layer {
                // Stored row-major (out, in), as PyTorch and candle keep a linear layer.
                weight: DMatrix::from_row_slice(outputs, inputs, &weight),
                bias: DVector::from_vec(bias),
            });
        }
        Ok(Model { config, trained_rows, layers })
    }

    pub fn config(&self) -> &DqnConfig {
        &self.config
    }

    pub fn formulation(&self) -> Formulation {
        self.config.formulation
    }

    /// The largest field (in rows) this model plans on.
    pub fn trained_rows(&self) -> u32 {
        self.trained_rows
    }

    /// The Q-values of one input (as [`DqnConfig::encode`] writes it).
    pub fn q_values(&self, input: &[f32]) -> Vec<f32> {
        let mut x = DVector::from_column_slice(input);
        let last = self.layers.len().saturating_sub(1);
        for (i, layer) in self.layers.iter().enumerate() {
            let mut y = layer.bias.clone();
            y.gemv(1.0, &layer.weight, &x, 1.0);
            if i < last {
                y.apply(|v| *v = v.max(0.0));
            }
            x = y;
        }
        x.as_slice().to_vec()
    }
}

impl Policy for Model {
    fn act(&self, env: &CropRowEnv) -> Option<Action> {
        let c = &self.config;
        let mut input = Vec::with_capacity(c.inputs());
        c.encode(env, &mut input);
        let legal = c.mask.then(|| c.mask(env));
        let best = crate::rl::dqn::best_output(&self.q_values(&input), legal.as_deref())?;
        c.formulation.action(best, env, c.max_rows)
    }
}

fn read(
    tensors: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
    file: &str,
) -> Result<Vec<f32>, ModelError> {
    let view = tensors
        .tensor(name)
        .map_err(|_| ModelError::Missing { file: file.into(), name: name.into() })?;
    if view.dtype() != Dtype::F32 || view.shape() != shape {
        return Err(ModelError::Shape {
            file: file.into(),
            name: name.into(),
            found: format!("{:?} of {:?}", view.shape(), view.dtype()),
            expected: shape.to_vec(),
        });
    }
    Ok(view.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

/// The models shipped in `models/`, built into the binary so a planner never reads a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shipped {
    /// furrow's goal-relative formulation (`models/dqn.safetensors`).
    Relative,
    /// The paper's formulation (`models/dqn-paper.safetensors`).
    Paper,
}

impl Shipped {
    fn files(self) -> (&'static [u8], &'static str, &'static str) {
        match self {
            Shipped::Relative => (
                include_bytes!("../../../models/dqn.safetensors"),
                include_str!("../../../models/dqn.json"),
                "models/dqn.safetensors",
            ),
            Shipped::Paper => (
                include_bytes!("../../../models/dqn-paper.safetensors"),
                include_str!("../../../models/dqn-paper.json"),
                "models/dqn-paper.safetensors",
            ),
        }
    }

    /// The model, parsed once per process.
    pub fn model(self) -> Result<Arc<Model>, ModelError> {
        static RELATIVE: OnceLock<Result<Arc<Model>, ModelError>> = OnceLock::new();
        static PAPER: OnceLock<Result<Arc<Model>, ModelError>> = OnceLock::new();
        let cell = match self {
            Shipped::Relative => &RELATIVE,
            Shipped::Paper => &PAPER,
        };
        cell.get_or_init(|| {
            let (weights, side, file) = self.files();
            Model::from_bytes(weights, side, file).map(Arc::new)
        })
        .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::EnvConfig;
    use crate::rl::dqn::{Agent, Trainer};
    use crate::rl::train::{Curriculum, save, sidecar};

    /// The model a checkpoint saved at `weights` holds, read as `furrow bench --model` reads it.
    fn load(weights: &std::path::Path) -> Model {
        let bytes = std::fs::read(weights).expect("reads the weights");
        let text = std::fs::read_to_string(sidecar(weights)).expect("reads the sidecar");
        Model::from_bytes(&bytes, &text, &weights.display().to_string()).expect("loads")
    }

    fn checkpoint(config: DqnConfig, stage: usize) -> Checkpoint {
        let curriculum = Curriculum { from: 5, to: 10, step: 5, stage_steps: 1 };
        Checkpoint { config, curriculum, stage, steps: 0, episodes: 0 }
    }

    #[test]
    fn the_planning_network_computes_what_candle_computes() {
        let dir = tempfile::tempdir().expect("tempdir");
        for formulation in [Formulation::Relative, Formulation::Paper] {
            let config = DqnConfig { formulation, seed: 4, ..DqnConfig::compact(10) };
            let trainer = Trainer::new(config.clone(), EnvConfig::new(10)).expect("trainer");
            let weights = dir.path().join(format!("{}.safetensors", formulation.name()));
            save(&trainer, &checkpoint(config.clone(), 2), &weights).expect("saves");
            let model = load(&weights);
            assert_eq!(model.trained_rows(), 10);
            let agent: &Agent = &trainer.agent;
            let mut env = CropRowEnv::new(EnvConfig::new(10));
            for seed in 0..50 {
                env.reset(seed);
                let mut x = Vec::new();
                config.encode(&env, &mut x);
                let (mine, theirs) = (model.q_values(&x), agent.q_values(&x).expect("q"));
                assert_eq!(mine.len(), theirs.len());
                for (a, b) in mine.iter().zip(&theirs) {
                    assert!((a - b).abs() < 1e-5, "{formulation:?}: {a} against {b}");
                }
                let chosen = model.act(&env);
                let index = agent.act(&env).expect("acts");
                assert_eq!(chosen, formulation.action(index, &env, 10));
            }
        }
    }

    #[test]
    fn a_model_that_does_not_fit_its_sidecar_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = DqnConfig::compact(10);
        let trainer = Trainer::new(config.clone(), EnvConfig::new(10)).expect("trainer");
        let weights = dir.path().join("m.safetensors");
        save(&trainer, &checkpoint(config.clone(), 2), &weights).expect("saves");
        let bytes = std::fs::read(&weights).expect("reads");
        // Another network size in the sidecar.
        let other = DqnConfig { hidden: vec![32, 64], ..config.clone() };
        let side = serde_json::to_string(&checkpoint(other, 2)).expect("json");
        assert!(matches!(
            Model::from_bytes(&bytes, &side, "m"),
            Err(ModelError::Shape { name, .. }) if name == "l0.weight"
        ));
        let deeper = DqnConfig { hidden: vec![64, 64, 64], ..config.clone() };
        let side = serde_json::to_string(&checkpoint(deeper, 2)).expect("json");
        assert!(matches!(
            Model::from_bytes(&bytes, &side, "m"),
            Err(ModelError::Missing { .. } | ModelError::Shape { .. })
        ));
        // A run that finished no stage is no model.
        let side = serde_json::to_string(&checkpoint(config.clone(), 0)).expect("json");
        assert!(matches!(Model::from_bytes(&bytes, &side, "m"), Err(ModelError::Sidecar { .. })));
        let side = serde_json::to_string(&checkpoint(config, 2)).expect("json");
        assert!(matches!(
            Model::from_bytes(b"not a model", &side, "m"),
            Err(ModelError::Format { .. })
        ));
        assert!(matches!(Model::from_bytes(&bytes, "{", "m"), Err(ModelError::Sidecar { .. })));
    }

    #[test]
    fn the_shipped_models_load() {
        for shipped in [Shipped::Relative, Shipped::Paper] {
            let model = shipped.model().expect("the shipped model loads");
            assert_eq!(model.trained_rows(), 65, "{shipped:?}");
        }
        assert_eq!(Shipped::Relative.model().expect("loads").formulation(), Formulation::Relative);
        assert_eq!(Shipped::Paper.model().expect("loads").formulation(), Formulation::Paper);
    }
}
