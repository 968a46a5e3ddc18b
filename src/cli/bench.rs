//! `furrow bench`: every planner on the same queries (random or a batch file), compared
//! with `astar`'s optimum and reference lengths, as a table like the paper's Table 1 or as
//! JSON, with box plots of time and length.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::CliError;
use super::common::{Force, ROBOT_WITHOUT_MISSION, open, output_error, output_failure};
use crate::batch;
use crate::bench::{self, BenchConfig};
use crate::field;
use crate::planner::{Model, ModelError};

/// The arguments of `furrow bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Field (default: the paper's, paper-65).
    #[arg(long, default_value = "paper-65")]
    field: String,
    /// Number of random queries.
    #[arg(long, default_value_t = 10_000)]
    queries: usize,
    /// Seed for the random queries and synthetic fields.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use the queries of this JSON-lines file instead of random ones.
    #[arg(long)]
    batch: Option<String>,
    /// Reference lengths (one per line, aligned with --batch) to compare every planner with.
    #[arg(long, requires = "batch")]
    reference: Option<String>,
    /// Queries per synthetic field in the astar scaling table (0 skips it).
    #[arg(long, default_value_t = 1_000)]
    scale_queries: usize,
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
    /// Draw box plots of planning time and length to this SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    /// Queries (the first ones) for hybrid-astar, which takes milliseconds each, and its
    /// table by resolution; 0 skips both.
    #[arg(long, default_value_t = 1_000)]
    hybrid_queries: usize,
    /// Also run the DQN planner with this model (a `furrow train` checkpoint, with its
    /// .json sidecar beside it); repeatable.
    #[arg(long = "model")]
    models: Vec<PathBuf>,
}

/// Every planner on the same queries, the scaling tables, and the box plots if asked.
pub fn bench(args: BenchArgs) -> Result<(), CliError> {
    let BenchArgs {
        field,
        queries,
        seed,
        batch: batch_path,
        reference,
        scale_queries,
        json,
        plot,
        force: Force { force },
        hybrid_queries,
        models,
    } = args;
    let plot = plot.map(|p| (p, force));
    let inputs: Vec<&Path> = batch_path
        .iter()
        .chain(&reference)
        .map(Path::new)
        .chain(models.iter().map(PathBuf::as_path))
        .collect();
    if let Some((path, force)) = &plot {
        crate::files::check_output(path, &inputs, *force).map_err(output_failure)?;
    }
    let field = field::resolve(&field)?;
    let models = models
        .iter()
        .map(|path| {
            let model = load_model(path).map_err(|e| CliError::Input(miette::miette!("{e}")))?;
            let name = path.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default();
            Ok((format!("dqn:{name}"), std::sync::Arc::new(model)))
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    let (queries, source) = match &batch_path {
        Some(path) => (batch::read_queries(path, open(path)?)?, path.clone()),
        None => (bench::random_queries(&field, queries, seed), format!("random, seed {seed}")),
    };
    if let Some(bad) = queries.iter().position(|q| q.check(&field).is_err()) {
        // Invalid queries would count as planner failures; say so instead.
        let e = queries[bad].check(&field).err().map(|e| e.to_string()).unwrap_or_default();
        return Err(CliError::Input(miette::miette!(
            "query {} is not valid on {}: {e}",
            bad + 1,
            field.name()
        )));
    }
    let reference = match &reference {
        Some(path) => {
            let lengths = batch::read_lengths(path, open(path)?)?;
            if lengths.len() != queries.len() {
                return Err(CliError::Input(miette::miette!(
                    "{path} has {} lengths but the batch has {} queries",
                    lengths.len(),
                    queries.len()
                )));
            }
            Some(lengths)
        }
        None => None,
    };
    let config = BenchConfig {
        queries,
        source,
        reference,
        scale_queries,
        seed,
        robot: ROBOT_WITHOUT_MISSION,
        models,
        hybrid_queries,
    };
    // Progress on a terminal (stderr); indicatif draws nothing into a pipe or a log.
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} {msg}: {pos}/{len} queries")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let report = bench::run_with_progress(&field, &config, &mut |p| {
        bar.set_message(p.what.to_string());
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
    });
    bar.finish_and_clear();
    let mut out = io::stdout().lock();
    if json {
        serde_json::to_writer_pretty(&mut out, &report)
            .map_err(|e| CliError::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    } else {
        out.write_all(bench::render_text(&report).as_bytes()).map_err(output_error)?;
    }
    if let Some((path, force)) = plot {
        let svg = bench::plot_svg(&report).map_err(CliError::Output)?;
        crate::files::write_output(&path, svg.as_bytes(), &inputs, force)
            .map_err(output_failure)?;
        if !json {
            writeln!(out, "\nbox plots written to {}", path.display()).map_err(output_error)?;
        }
    }
    Ok(())
}

/// A DQN model from a weights file and its sidecar (`NAME.json` beside `NAME.safetensors`):
/// both read here, at the edge, and parsed by the planner, which reads no file.
fn load_model(weights: &Path) -> Result<Model, ModelError> {
    let file = weights.display().to_string();
    let bytes = std::fs::read(weights)
        .map_err(|e| ModelError::Read { file: file.clone(), why: e.to_string() })?;
    let side = crate::rl::train::sidecar(weights);
    let text = std::fs::read_to_string(&side)
        .map_err(|e| ModelError::Read { file: side.display().to_string(), why: e.to_string() })?;
    Model::from_bytes(&bytes, &text, &file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_file_that_cannot_be_read_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let weights = dir.path().join("none.safetensors");
        let file = weights.display().to_string();
        assert!(matches!(load_model(&weights), Err(ModelError::Read { file: f, .. }) if f == file));
        // The weights there, the sidecar not: the sidecar is named.
        std::fs::write(&weights, b"").expect("writes");
        let side = dir.path().join("none.json").display().to_string();
        assert!(matches!(load_model(&weights), Err(ModelError::Read { file: f, .. }) if f == side));
    }
}
