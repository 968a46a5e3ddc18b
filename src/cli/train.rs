//! `furrow train`: the DQN planner's network trained on the paper's environment with its
//! curriculum, with a progress bar, a CSV log, a checkpoint per stage, the learning curves,
//! and Ctrl-C that stops at an episode's end with everything written.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::CliError;
use super::common::Force;
use super::common::say;
use crate::rl::Formulation;
use crate::rl::curves;
use crate::rl::dqn::{DqnConfig, EpisodeLog};
use crate::rl::train::{Curriculum, Run, TrainError, save};

/// The arguments of `furrow train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// The network: compact (64-64) or paper (three layers of 1,024).
    #[arg(long, value_parser = ["compact", "paper"], default_value = "compact")]
    net: String,
    /// Hidden layer widths instead of --net's, e.g. 128,128.
    #[arg(long, value_delimiter = ',')]
    hidden: Option<Vec<usize>>,
    /// What the network sees and does: relative (furrow's goal-relative lanes and
    /// switches, independent of the field's size) or paper (the paper's observation and
    /// one switch action per lane).
    #[arg(long, value_parser = ["relative", "paper"], default_value = "relative")]
    formulation: String,
    /// Rows of the first stage.
    #[arg(long, default_value_t = 5)]
    from: u32,
    /// Rows of the last stage.
    #[arg(long, default_value_t = 65)]
    to: u32,
    /// Rows added per stage.
    #[arg(long, default_value_t = 5)]
    step: u32,
    /// Environment steps per stage.
    #[arg(long, default_value_t = 100_000)]
    stage_steps: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Learn without the legal-action mask (the paper's formulation: illegal actions are
    /// only penalised).
    #[arg(long)]
    no_mask: bool,
    /// The checkpoint to write (safetensors, with a .json sidecar); never overwritten
    /// unless it is the one resumed.
    #[arg(long, default_value = "dqn.safetensors")]
    out: PathBuf,
    /// The per-episode CSV log (default: OUT with .csv), appended to on --resume.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Draw the learning curves to this SVG file at the end.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    /// Go on from this checkpoint (its sidecar holds the run's settings) into --out.
    #[arg(long)]
    resume: Option<PathBuf>,
}

/// `furrow train`: the network and curriculum of the arguments (or of the checkpoint
/// resumed), trained.
pub fn train(args: TrainArgs) -> Result<(), CliError> {
    let TrainArgs {
        net,
        hidden,
        formulation,
        from,
        to,
        step,
        stage_steps,
        seed,
        no_mask,
        out,
        log,
        plot,
        force: Force { force },
        resume,
    } = args;
    let base = if net == "paper" { DqnConfig::paper(to) } else { DqnConfig::compact(to) };
    let formulation = match formulation.as_str() {
        "paper" => Formulation::Paper,
        _ => Formulation::Relative,
    };
    let hidden = hidden.unwrap_or(base.hidden.clone());
    let config = DqnConfig { seed, mask: !no_mask, formulation, hidden, ..base };
    let curriculum = Curriculum { from, to, step, stage_steps };
    train_curriculum(
        config,
        curriculum,
        &out,
        log,
        plot.as_deref().map(|p| (p, force)),
        resume.as_deref(),
    )
}

/// Every failure of training exits 1, as `--help` says: the plot's too (not 4, as other
/// outputs).
fn fail(e: &dyn std::fmt::Display) -> CliError {
    CliError::Train(e.to_string())
}

/// The curriculum with a progress bar, a CSV log, a checkpoint per stage: the outputs
/// checked, the run started (or resumed), trained with its progress shown, then the log
/// flushed, the outcome said and the curves drawn.
fn train_curriculum(
    config: DqnConfig,
    curriculum: Curriculum,
    out: &Path,
    log: Option<PathBuf>,
    plot: Option<(&Path, bool)>,
    resume: Option<&Path>,
) -> Result<(), CliError> {
    check_outputs(out, plot, resume)?;
    let mut run = match resume {
        Some(from) => Run::resume(from).map_err(|e| fail(&e))?,
        None => Run::new(config, curriculum).map_err(|e| fail(&e))?,
    };
    let log_path = log.unwrap_or_else(|| out.with_extension("csv"));
    let mut csv = curves::CsvLog::open(&log_path)
        .map_err(|e| fail(&format!("{}: {e}", log_path.display())))?;
    let stages = run.checkpoint.curriculum.stages();
    let bar = progress_bar(&run, stages.len());
    let interrupted = catch_signals();
    let started = std::time::Instant::now();
    let mut progress = Progress::default();
    let result = run.train(
        |e| progress.episode(e, &mut csv, &bar, &stages, &interrupted),
        |r| stage_done(r, &stages, out, &bar),
    );
    bar.finish_and_clear();
    csv.flush().map_err(|e| fail(&e))?;
    if let Some(e) = progress.write_error {
        return Err(fail(&format!("{}: {e}", log_path.display())));
    }
    let stopped = matches!(result, Err(crate::rl::train::TrainError::Interrupted { .. }));
    if !stopped {
        result.map_err(|e| fail(&e))?;
    }
    if stopped {
        say(&format!(
            "interrupted after {} steps; log {}; the checkpoint is the last finished stage's ({}); go on with --resume {}",
            run.trainer.steps(),
            log_path.display(),
            out.display(),
            out.display()
        ));
        draw_curves(plot, &log_path, out, progress.episodes)?;
        return Err(CliError::Signal(130));
    }
    say(&format!(
        "trained {} steps in {:.0} s; checkpoint {}, log {}",
        run.trainer.steps(),
        started.elapsed().as_secs_f64(),
        out.display(),
        log_path.display()
    ));
    draw_curves(plot, &log_path, out, progress.episodes)
}

/// Refuses to overwrite a checkpoint other than the one resumed, and checks the plot's file.
fn check_outputs(
    out: &Path,
    plot: Option<(&Path, bool)>,
    resume: Option<&Path>,
) -> Result<(), CliError> {
    if resume != Some(out) && (out.exists() || crate::rl::train::sidecar(out).exists()) {
        return Err(fail(&format!(
            "{} exists; resume it with --resume {0} or choose another --out",
            out.display()
        )));
    }
    if let Some((plot, force)) = plot {
        crate::files::check_output(plot, &[out], force).map_err(|e| fail(&e))?;
    }
    Ok(())
}

/// The progress bar over every stage's steps, at the run's steps so far.
fn progress_bar(run: &Run, stages: usize) -> indicatif::ProgressBar {
    let total = (stages * run.checkpoint.curriculum.stage_steps) as u64;
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} steps, {rate}, eta {eta} | {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .with_key("rate", |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.0}/s", state.per_sec());
        })
        .progress_chars("=> "),
    );
    bar.set_position(run.trainer.steps() as u64);
    bar
}

/// Ctrl-C (or SIGTERM) stops at the next episode's end, so the log is flushed and the curves
/// drawn for what was learnt; the checkpoint is the last finished stage's. The flag the
/// signals set.
fn catch_signals() -> Arc<AtomicBool> {
    let interrupted = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register(signal, interrupted.clone()) {
            err_line!("warning: signals cannot be caught ({e}); Ctrl-C ends training at once");
        }
    }
    interrupted
}

/// What training has shown so far: the last 100 episodes' outcomes for the bar, every
/// episode for the curves, and the log's first write error.
#[derive(Default)]
struct Progress {
    recent: VecDeque<(bool, f32)>,
    episodes: Vec<EpisodeLog>,
    write_error: Option<std::io::Error>,
}

impl Progress {
    /// One episode ended: logged, shown on the bar, kept; training stops if a signal came.
    fn episode(
        &mut self,
        e: &EpisodeLog,
        csv: &mut curves::CsvLog,
        bar: &indicatif::ProgressBar,
        stages: &[u32],
        interrupted: &AtomicBool,
    ) -> ControlFlow<()> {
        if let Err(err) = csv.write(e) {
            self.write_error.get_or_insert(err);
        }
        let recent = &mut self.recent;
        recent.push_back((e.success, e.reward));
        if recent.len() > 100 {
            recent.pop_front();
        }
        let n = recent.len() as f64;
        let ok = recent.iter().filter(|(s, _)| *s).count() as f64 / n;
        let reward = recent.iter().map(|(_, r)| f64::from(*r)).sum::<f64>() / n;
        bar.set_position(e.total_steps as u64);
        let stage = stages.iter().position(|&r| r == e.rows).map_or(0, |i| i + 1);
        bar.set_message(format!(
            "stage {stage}/{}: {} rows, eps {:.2}, success {:.0}%, reward {reward:.1}",
            stages.len(),
            e.rows,
            e.epsilon,
            100.0 * ok
        ));
        self.episodes.push(*e);
        if interrupted.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// One stage finished: its checkpoint saved, its greedy success measured and said.
fn stage_done(
    r: &Run,
    stages: &[u32],
    out: &Path,
    bar: &indicatif::ProgressBar,
) -> Result<(), TrainError> {
    save(&r.trainer, &r.checkpoint, out)?;
    let rows = stages[r.checkpoint.stage - 1];
    let env = crate::rl::EnvConfig::new(rows);
    let greedy = crate::rl::dqn::evaluate(&r.trainer.agent, env, 500, 1 << 40)?;
    let line = format!(
        "stage {} of {} done ({rows} rows): greedy success {:.1}% on 500 episodes; checkpoint {}",
        r.checkpoint.stage,
        stages.len(),
        100.0 * greedy,
        out.display()
    );
    // A hidden bar (no terminal) drops its println; logs keep the line.
    if bar.is_hidden() {
        err_line!("{line}");
    } else {
        bar.println(line);
    }
    Ok(())
}

/// The learning curves, if asked for: the whole run's (earlier stages of a resumed run
/// included, from the log), else the episodes of this one.
fn draw_curves(
    plot: Option<(&Path, bool)>,
    log_path: &Path,
    out: &Path,
    episodes: Vec<EpisodeLog>,
) -> Result<(), CliError> {
    if let Some((plot, force)) = plot {
        let all = curves::read_csv(log_path).unwrap_or(episodes);
        let svg = curves::plot_svg(&all).map_err(|e| fail(&e))?;
        let inputs = [out, log_path];
        crate::files::write_output(plot, svg.as_bytes(), &inputs, force).map_err(|e| fail(&e))?;
        say(&format!("curves: {}", plot.display()));
    }
    Ok(())
}
