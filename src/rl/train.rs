//! Curriculum training and checkpoints.
//!
//! The paper's curriculum: 5 rows first, then 5 more per stage up to 65, the corridor kept
//! at 10 sections. One network (sized for the last stage) learns every stage. A checkpoint
//! is the network's weights as safetensors and, beside it (`NAME.json`), what the run was:
//! its config, curriculum and how far it got, so `--resume` goes on at that stage. The
//! replay buffer is not saved: a resumed run refills it, so it is not bit for bit the run
//! that was not interrupted.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::dqn::{DqnConfig, DqnError, EpisodeLog, Trainer};
use super::env::EnvConfig;

/// Stages of rows: `from`, `from + step`, ... up to `to`, each `stage_steps` steps long.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Curriculum {
    pub from: u32,
    pub to: u32,
    pub step: u32,
    pub stage_steps: usize,
}

impl Curriculum {
    /// The rows of every stage, in order.
    pub fn stages(&self) -> Vec<u32> {
        let mut rows = Vec::new();
        let mut r = self.from.max(2);
        while r < self.to {
            rows.push(r);
            r += self.step.max(1);
        }
        rows.push(self.to.max(2));
        rows
    }
}

/// What a checkpoint's sidecar says.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub config: DqnConfig,
    pub curriculum: Curriculum,
    /// The stage (index into [`Curriculum::stages`]) to go on with.
    pub stage: usize,
    pub steps: usize,
    pub episodes: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Network(#[from] DqnError),
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path} is not a furrow checkpoint sidecar: {why}")]
    Sidecar { path: String, why: String },
    #[error("{why}")]
    Config { why: String },
    #[error("interrupted after {steps} steps")]
    Interrupted { steps: usize },
}

/// The widest hidden layer: 4,096 units (the paper's network has 1,024).
pub const MAX_HIDDEN_WIDTH: usize = 4096;
/// The most hidden layers.
pub const MAX_HIDDEN_LAYERS: usize = 6;
/// The most weights between hidden layers: 20 million, about 80 MB of weights, which the
/// target network and Adam's two moments make four times that.
pub const MAX_HIDDEN_WEIGHTS: usize = 20_000_000;
/// The most rows a curriculum may reach.
pub const MAX_ROWS: u32 = 1000;

/// Checks a run's network and curriculum before anything is allocated, so a typo such as
/// `--hidden 100000,100000` (40 GB) or `--hidden 0` is an error, not an abort.
pub fn check(config: &DqnConfig, curriculum: &Curriculum) -> Result<(), TrainError> {
    let fail = |why: String| Err(TrainError::Config { why });
    let hidden = &config.hidden;
    if hidden.is_empty() || hidden.len() > MAX_HIDDEN_LAYERS {
        return fail(format!(
            "the network needs 1 to {MAX_HIDDEN_LAYERS} hidden layers, not {}; for example --hidden 64,64",
            hidden.len()
        ));
    }
    if let Some(&w) = hidden.iter().find(|&&w| w == 0 || w > MAX_HIDDEN_WIDTH) {
        return fail(format!(
            "a hidden layer of {w} units: each needs 1 to {MAX_HIDDEN_WIDTH} (the paper's network has 1,024)"
        ));
    }
    let weights: usize = hidden.windows(2).map(|p| p[0] * p[1]).sum();
    if weights > MAX_HIDDEN_WEIGHTS {
        return fail(format!(
            "hidden layers {hidden:?} have {weights} weights between them; at most {MAX_HIDDEN_WEIGHTS} fit this machine's training (narrow the layers)"
        ));
    }
    let c = curriculum;
    if c.from < 2 || c.to < c.from || c.to > MAX_ROWS || c.step == 0 || c.stage_steps == 0 {
        return fail(format!(
            "the curriculum needs 2 <= --from <= --to <= {MAX_ROWS}, --step >= 1 and --stage-steps >= 1 (got from {}, to {}, step {}, stage steps {})",
            c.from, c.to, c.step, c.stage_steps
        ));
    }
    Ok(())
}

/// The sidecar of a weights file: `NAME.safetensors` -> `NAME.json`.
pub fn sidecar(weights: &Path) -> PathBuf {
    weights.with_extension("json")
}

/// Saves the trainer's network at `weights` and the run's state beside it.
pub fn save(trainer: &Trainer, checkpoint: &Checkpoint, weights: &Path) -> Result<(), TrainError> {
    trainer.agent.save(weights)?;
    let side = sidecar(weights);
    let text = serde_json::to_string_pretty(checkpoint).unwrap_or_default();
    std::fs::write(&side, text + "\n")
        .map_err(|source| TrainError::Io { path: side.display().to_string(), source })
}

/// Reads a checkpoint's sidecar.
pub fn read_sidecar(weights: &Path) -> Result<Checkpoint, TrainError> {
    let side = sidecar(weights);
    let text = std::fs::read_to_string(&side)
        .map_err(|source| TrainError::Io { path: side.display().to_string(), source })?;
    serde_json::from_str(&text)
        .map_err(|e| TrainError::Sidecar { path: side.display().to_string(), why: e.to_string() })
}

/// A curriculum run: stage by stage, reporting every episode, checkpointing at the end of
/// each stage through `on_stage`.
#[derive(Debug)]
pub struct Run {
    pub trainer: Trainer,
    pub checkpoint: Checkpoint,
}

impl Run {
    pub fn new(config: DqnConfig, curriculum: Curriculum) -> Result<Run, TrainError> {
        check(&config, &curriculum)?;
        let stages = curriculum.stages();
        let config = DqnConfig { max_rows: *stages.last().unwrap_or(&5), ..config };
        let trainer = Trainer::new(config.clone(), EnvConfig::new(stages[0]))?;
        let checkpoint = Checkpoint { config, curriculum, stage: 0, steps: 0, episodes: 0 };
        Ok(Run { trainer, checkpoint })
    }

    /// A run that goes on from the checkpoint at `weights`.
    pub fn resume(weights: &Path) -> Result<Run, TrainError> {
        let checkpoint = read_sidecar(weights)?;
        check(&checkpoint.config, &checkpoint.curriculum)?;
        let stages = checkpoint.curriculum.stages();
        let rows = stages[checkpoint.stage.min(stages.len() - 1)];
        let mut trainer = Trainer::new(checkpoint.config.clone(), EnvConfig::new(rows))?;
        trainer.agent.load(weights)?;
        trainer.skip_to(checkpoint.steps, checkpoint.episodes);
        Ok(Run { trainer, checkpoint })
    }

    /// Trains every remaining stage. `on_episode` sees each finished episode and may stop
    /// the run (`Break`: `TrainError::Interrupted`, the checkpoint left at the last stage);
    /// `on_stage` is called after each stage with the run (to checkpoint it).
    pub fn train(
        &mut self,
        mut on_episode: impl FnMut(&EpisodeLog) -> std::ops::ControlFlow<()>,
        mut on_stage: impl FnMut(&Run) -> Result<(), TrainError>,
    ) -> Result<(), TrainError> {
        let stages = self.checkpoint.curriculum.stages();
        let per = self.checkpoint.curriculum.stage_steps;
        while self.checkpoint.stage < stages.len() {
            let rows = stages[self.checkpoint.stage];
            if self.trainer.env().config().rows != rows {
                self.trainer.set_env(EnvConfig::new(rows));
            }
            let end = (self.checkpoint.stage + 1) * per;
            while self.trainer.steps() < end {
                if let Some(log) = self.trainer.step()?
                    && on_episode(&log).is_break()
                {
                    return Err(TrainError::Interrupted { steps: self.trainer.steps() });
                }
            }
            self.checkpoint.stage += 1;
            self.checkpoint.steps = self.trainer.steps();
            self.checkpoint.episodes = self.trainer.episodes();
            on_stage(self)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_curriculum_has_thirteen_stages() {
        let c = Curriculum { from: 5, to: 65, step: 5, stage_steps: 1 };
        let stages = c.stages();
        assert_eq!(stages.len(), 13);
        assert_eq!((stages[0], stages[12]), (5, 65));
        let odd = Curriculum { from: 5, to: 12, step: 5, stage_steps: 1 };
        assert_eq!(odd.stages(), vec![5, 10, 12]);
    }

    #[test]
    fn regression_train_hidden_huge_or_zero_is_refused_before_allocating() {
        let curriculum = Curriculum { from: 5, to: 65, step: 5, stage_steps: 10 };
        let refused = |hidden: Vec<usize>| {
            let config = DqnConfig { hidden, ..DqnConfig::compact(65) };
            match Run::new(config, curriculum) {
                Err(TrainError::Config { why }) => why,
                other => panic!("expected a config error, got {other:?}"),
            }
        };
        assert!(refused(vec![100_000, 100_000]).contains("100000 units"));
        assert!(refused(vec![0]).contains("0 units"));
        assert!(refused(vec![]).contains("1 to 6 hidden layers"));
        assert!(refused(vec![4096, 4096, 4096]).contains("weights"));
        let bad = Curriculum { step: 0, ..curriculum };
        assert!(matches!(Run::new(DqnConfig::compact(65), bad), Err(TrainError::Config { .. })));
        // The paper's network is within the bounds.
        assert!(check(&DqnConfig::paper(65), &curriculum).is_ok());
    }

    #[test]
    fn a_checkpoint_resumes_with_the_same_network_at_the_next_stage() {
        let dir = tempfile::tempdir().expect("tempdir");
        let weights = dir.path().join("tiny.safetensors");
        let config = DqnConfig { hidden: vec![16], warmup: 50, ..DqnConfig::compact(5) };
        let curriculum = Curriculum { from: 3, to: 5, step: 2, stage_steps: 300 };
        let mut run = Run::new(config, curriculum).expect("run");
        let mut stops = 0;
        // Stop after the first stage, as a killed run would.
        let _ = run.train(
            |_| std::ops::ControlFlow::Continue(()),
            |r| {
                save(&r.trainer, &r.checkpoint, &weights)?;
                stops += 1;
                Err(TrainError::Sidecar { path: "stop".into(), why: "stop".into() })
            },
        );
        assert_eq!(stops, 1);
        let resumed = Run::resume(&weights).expect("resumes");
        assert_eq!(resumed.checkpoint.stage, 1);
        assert_eq!(resumed.trainer.steps(), 300);
        assert_eq!(resumed.trainer.env().config().rows, 5);
        let mut x = Vec::new();
        resumed.trainer.agent.config().encode(resumed.trainer.env(), &mut x);
        assert_eq!(
            resumed.trainer.agent.q_values(&x).expect("q"),
            run.trainer.agent.q_values(&x).expect("q")
        );
        assert!(matches!(
            Run::resume(&dir.path().join("none.safetensors")),
            Err(TrainError::Io { .. })
        ));
    }
}
