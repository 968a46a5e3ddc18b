//! The `furrow` command line: the clap arguments ([`Cli`], one [`Command`] per subcommand),
//! one file per command (its arguments and what it does), the helpers several commands share
//! (`common.rs`), and the one error type, [`CliError`], with the exit code of each failure.
//!
//! This is the library's edge: the only module that prints (diagnostics to stderr, results
//! and progress to stdout). `src/main.rs` parses, dispatches here and exits with
//! [`CliError::exit_code`].

/// `eprintln!` that never panics: with stderr closed (`furrow check m 2>&1 | head -1`) a
/// diagnostic is lost, not the process.
macro_rules! err_line {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// `eprint!` that never panics (see `err_line!`).
macro_rules! err_text {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), $($arg)*);
    }};
}

pub mod amiga_sim;
pub mod bench;
pub mod calibrate;
pub mod check;
mod common;
pub mod convert;
pub mod export;
pub mod field;
pub mod fmt;
pub mod plan;
mod robot_timing;
pub mod run;
pub mod train;

use clap::{Parser, Subcommand};

use crate::batch::BatchFileError;
use crate::field::FieldError;

const EXIT_CODES: &str = "Exit codes:
  0  done: the mission is clean, the batch has every answer (ok or not)
  1  errors: the mission has errors, or the query could not be planned
  2  the mission compiled with warnings (skipped samples)
  3  bad input: a field file, a query or a batch file
  4  output could not be written
  64 bad command line";

const RUN_HELP: &str =
    "Keys: space pause/resume, +/- speed, n skip sample, p show a replan with the next planner
(p or Enter again applies it, y applies a much longer one, Esc keeps the plan), f follow/whole
field, arrows or hjkl pan, z/Z zoom, e full-height log, PgUp/PgDn log, ? help, q quit.
Quitting, SIGHUP (a dropped SSH connection) and SIGTERM stop the robot and keep the journal;
`furrow run MISSION --resume JOURNAL` goes on from there. To keep a mission running across
disconnects, start it inside tmux (`tmux new -s field`, reattach with `tmux attach -t field`).

A real robot: `furrow run MISSION --vehicle robots/NAME.yaml` (the UI asks before the first
motion: g drives, q quits; headless needs --go). Headless, the lines pause, resume, skip,
replan and quit on standard input command the run; a fault (link, localisation, geofence)
stops the robot and pauses the run until the operator resumes.

Exit codes:
  0  every sample was reached and sampled, or the operator quit (resume it from the journal)
  1  an error before or while running (mission errors, a bad robot file or journal, a
     robot not ready or its ports not its services, an abort)
  2  the mission ran, but samples failed or were skipped
  64 bad command line
  129, 130, 131, 143  left on SIGHUP, SIGINT, SIGQUIT, SIGTERM: the robot was paused and the
                      journal resumes it";

/// The `furrow` command line.
#[derive(Parser, Debug)]
#[command(name = "furrow", version, about = "Mission-scripting engine for crop-row field robots", after_help = EXIT_CODES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands; each one's arguments live in its own file.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check missions: report every problem, compile nothing to the screen.
    #[command(after_help = EXIT_CODES)]
    Check(check::CheckArgs),
    /// Compile a mission and print its program; or plan one query, or a batch of JSON-lines
    /// queries, on a field.
    #[command(after_help = EXIT_CODES)]
    Plan(plan::PlanArgs),
    /// Dry-run a mission on the simulated robot, with the paper's controllers.
    #[command(
        after_help = "Exit codes:\n  0  every sample was reached and sampled\n  1  an error before or while running (mission errors, an abort)\n  2  the mission ran, but samples failed or were skipped\n  64 bad command line"
    )]
    Sim(run::SimArgs),
    /// Run a mission live in the terminal UI (on the simulated robot, at real time, or on a
    /// real robot with --vehicle), or headless with progress lines when there is no
    /// terminal.
    #[command(after_help = RUN_HELP)]
    Run(run::RunArgs),
    /// Train the DQN planner's network on the paper's environment with its curriculum (5
    /// rows, +5 per stage, to 65); the shipped models/dqn.safetensors came from it, and
    /// `furrow bench --model` measures a trained one.
    #[command(
        after_help = "Exit codes:\n  0  trained\n  1  a bad network or curriculum, or a checkpoint or log could not be read or written\n  64 bad command line\n  130 interrupted (Ctrl-C or SIGTERM): the log and --plot are written, the checkpoint is the last finished stage's"
    )]
    Train(train::TrainArgs),
    /// Rewrite missions in the canonical layout, keeping comments. Each file is replaced
    /// atomically with its mode and owner kept; a symlink's target is formatted (the link
    /// stays); read-only, hard-linked and non-regular files are refused.
    #[command(
        after_help = "Exit codes:\n  0  every file is canonical (or was rewritten)\n  1  --check found a file to reformat, or a file has syntax errors (it is left untouched)\n  64 bad command line"
    )]
    Fmt(fmt::FmtArgs),
    /// Make a field file from GIS data (GeoJSON, Shapefile, KML), or show a field and
    /// write it as GeoJSON for QGIS.
    #[command(
        after_help = "Exit codes:\n  0  done\n  3  bad input: a GIS file furrow cannot read, or data it will not fit (curved or unevenly spaced rows, ...), with the place and the fix\n  4  the output could not be written (it exists: --force replaces it)\n  64 bad command line"
    )]
    Field(field::FieldArgs),
    /// Make a run's records afterwards from its journal and telemetry: an MCAP file for
    /// Foxglove, of a finished or an interrupted run.
    #[command(
        after_help = "Exit codes:\n  0  written\n  1  the journal, its telemetry or its mission cannot be read\n  4  the output could not be written (it exists: --force replaces it)\n  64 bad command line"
    )]
    Export(export::ExportArgs),
    /// Fit the robot's timing settings (speed, reverse speed, acceleration, yaw rate,
    /// dwell) to what its journaled runs took; print them before and after with their
    /// spreads, the estimate's error before and after, and a `robot:` block for a mission;
    /// --write puts them in a robot file's `timing:` section.
    #[command(
        after_help = "Exit codes:\n  0  fitted\n  1  a journal cannot be read or used (another furrow's, another robot's, too few clean phases), or the mission has errors\n  4  the robot file could not be written\n  64 bad command line"
    )]
    Calibrate(calibrate::CalibrateArgs),
    /// Print a mission in the other syntax.
    #[command(after_help = EXIT_CODES)]
    Convert(convert::ConvertArgs),
    /// Serve farm-ng's canbus and filter services over a simulated Amiga standing at a
    /// mission's start, to rehearse `furrow run --vehicle` without a robot; faults as lines
    /// on standard input.
    #[command(
        name = "amiga-sim",
        after_help = "Exit codes:\n  0  the input ended\n  1  a mission with errors, or a port in use or refused\n  3  a bad field or start\n  64 bad command line"
    )]
    AmigaSim(amiga_sim::AmigaSimArgs),
    /// Run every planner on the same queries and print a table like the paper's Table 1
    /// (for the Amiga profile a mission starts from).
    #[command(after_help = EXIT_CODES)]
    Bench(bench::BenchArgs),
}

/// A failure at the CLI edge. Each has its exit code ([`CliError::exit_code`]); those that
/// carry a message are printed by [`CliError::print`] as the process ends, the others have
/// said what went wrong already (a file's diagnostics, one line per file).
#[derive(Debug)]
pub enum CliError {
    /// A mission with errors (or an abort, or a run that aborted); its diagnostics are
    /// already printed. Exit 1.
    MissionErrors,
    /// A mission that compiled with warnings (skipped samples), or a run with samples failed
    /// or skipped; already printed. Exit 2.
    MissionWarnings,
    /// `fmt`: a file to reformat (`--check`), with syntax errors, or that could not be
    /// rewritten; each file's line is already printed. Exit 1.
    NotFormatted,
    /// A query that could not be planned, or a mission path that cannot be exported. Exit 1.
    Unplanned(String),
    /// `train`: a bad network or curriculum, a checkpoint, log or plot that could not be
    /// read or written. Exit 1.
    Train(String),
    /// A journal that could not be created, resumed or written. Exit 1.
    Journal(String),
    /// A run that could not start (a bad robot file, a robot not ready) or ended without a
    /// report. Exit 1.
    Run(String),
    /// Bad input: a field file, a query, a batch or model file. Exit 3.
    Input(miette::Report),
    /// A field file's errors, each drawn on its own (miette heads the `related` errors of
    /// one report with a bare `Error:` line). Exit 3.
    Inputs(Vec<miette::Report>),
    /// An output that could not be written. Exit 4.
    Output(String),
    /// A bad command line that clap cannot see (values out of range). Exit 64.
    Usage(String),
    /// Left on a signal: exit with this code (128 + the signal's number, as shells say).
    Signal(u8),
}

impl CliError {
    /// The process's exit code, as each command's `--help` documents it.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::MissionErrors
            | CliError::NotFormatted
            | CliError::Unplanned(_)
            | CliError::Train(_)
            | CliError::Journal(_)
            | CliError::Run(_) => 1,
            CliError::MissionWarnings => 2,
            CliError::Input(_) | CliError::Inputs(_) => 3,
            CliError::Output(_) => 4,
            CliError::Usage(_) => 64,
            CliError::Signal(code) => *code,
        }
    }

    /// Prints the failure's message to stderr, if it has one not printed yet.
    pub fn print(&self) {
        match self {
            CliError::MissionErrors
            | CliError::MissionWarnings
            | CliError::NotFormatted
            | CliError::Signal(_) => {}
            CliError::Unplanned(message)
            | CliError::Train(message)
            | CliError::Journal(message)
            | CliError::Run(message)
            | CliError::Usage(message) => err_line!("error: {message}"),
            CliError::Input(report) => err_line!("{report:?}"),
            CliError::Inputs(reports) => {
                for report in reports {
                    err_line!("{report:?}");
                }
            }
            CliError::Output(message) => err_line!("error: cannot write output: {message}"),
        }
    }
}

impl From<FieldError> for CliError {
    fn from(e: FieldError) -> Self {
        CliError::Inputs(e.into_each().into_iter().map(miette::Report::new).collect())
    }
}

impl From<BatchFileError> for CliError {
    fn from(e: BatchFileError) -> Self {
        CliError::Input(miette::miette!("{e}"))
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every `conflicts_with`, `requires` and `required_unless_present` names an argument of
    /// its own command, now that each command's arguments live in their own file.
    #[test]
    fn the_command_line_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
