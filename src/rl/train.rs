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
        let stages = curriculum.stages();
        let config = DqnConfig { max_rows: *stages.last().unwrap_or(&5), ..config };
        let trainer = Trainer::new(config.clone(), EnvConfig::new(stages[0]))?;
        let checkpoint = Checkpoint { config, curriculum, stage: 0, steps: 0, episodes: 0 };
        Ok(Run { trainer, checkpoint })
    }

    /// A run that goes on from the checkpoint at `weights`.
    pub fn resume(weights: &Path) -> Result<Run, TrainError> {
        let checkpoint = read_sidecar(weights)?;
        let stages = checkpoint.curriculum.stages();
        let rows = stages[checkpoint.stage.min(stages.len() - 1)];
        let mut trainer = Trainer::new(checkpoint.config.clone(), EnvConfig::new(rows))?;
        trainer.agent.load(weights)?;
        trainer.skip_to(checkpoint.steps, checkpoint.episodes);
        Ok(Run { trainer, checkpoint })
    }

    /// Trains every remaining stage. `on_episode` sees each finished episode; `on_stage` is
    /// called after each stage with the run (to checkpoint it).
    pub fn train(
        &mut self,
        mut on_episode: impl FnMut(&EpisodeLog),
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
                if let Some(log) = self.trainer.step()? {
                    on_episode(&log);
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
    fn a_checkpoint_resumes_with_the_same_network_at_the_next_stage() {
        let dir = tempfile::tempdir().expect("tempdir");
        let weights = dir.path().join("tiny.safetensors");
        let config = DqnConfig { hidden: vec![16], warmup: 50, ..DqnConfig::compact(5) };
        let curriculum = Curriculum { from: 3, to: 5, step: 2, stage_steps: 300 };
        let mut run = Run::new(config, curriculum).expect("run");
        let mut stops = 0;
        // Stop after the first stage, as a killed run would.
        let _ = run.train(
            |_| {},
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
