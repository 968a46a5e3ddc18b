//! The `furrow` command: parses arguments, calls the library, maps errors to exit codes.

use std::fs::File;
use std::io::{self, BufReader, IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use furrow::batch::{self, Answer, BatchFileError};
use furrow::bench::{self, BenchConfig};
use furrow::field::{self, Field};
use furrow::mission::{
    self, Checked, Mission, MissionError, MissionErrorKind, Severity, Source, SourceMap, Syntax,
};
use furrow::planner::{Goal, PlanError, PlannerKind, Pose, Query};
use furrow::program::{self, Outcome, Program};
use furrow::rl::Formulation;
use furrow::rl::dqn::DqnConfig;
use furrow::rl::train::Curriculum;
use furrow::sim::{SimConfig, journal};

/// `eprintln!` that never panics: with stderr closed (`furrow check m 2>&1 | head -1`) a
/// diagnostic is lost, not the process.
macro_rules! err_line {
    ($($arg:tt)*) => {{
        let _ = writeln!(io::stderr(), $($arg)*);
    }};
}

/// `eprint!` that never panics (see `err_line!`).
macro_rules! err_text {
    ($($arg:tt)*) => {{
        let _ = write!(io::stderr(), $($arg)*);
    }};
}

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

Exit codes:
  0  every sample was reached and sampled, or the operator quit (resume it from the journal)
  1  an error before or while running (mission errors, an abort, a bad journal)
  2  the mission ran, but samples failed or were skipped
  64 bad command line
  129, 130, 131, 143  left on SIGHUP, SIGINT, SIGQUIT, SIGTERM: the robot was paused and the
                      journal resumes it";

#[derive(Parser, Debug)]
#[command(name = "furrow", version, about = "Mission-scripting engine for crop-row field robots", after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check missions: report every problem, compile nothing to the screen.
    #[command(after_help = EXIT_CODES)]
    Check {
        /// Mission files (.mission or .yaml).
        #[arg(required = true)]
        missions: Vec<PathBuf>,
    },
    /// Compile a mission and print its program; or plan one query, or a batch of JSON-lines
    /// queries, on a field.
    #[command(after_help = EXIT_CODES)]
    Plan {
        /// A mission file (.mission or .yaml): print the program it compiles to.
        #[arg(conflicts_with_all = ["field", "batch", "from", "to"], required_unless_present = "field")]
        mission: Option<PathBuf>,
        /// Field: a YAML file, a name in ./fields/, or a built-in field (paper-65, iowa-corn,
        /// demo-8, yard-12).
        #[arg(long)]
        field: Option<String>,
        /// Planner: heuristic, astar, dqn, dqn-paper or hybrid-astar.
        #[arg(long, default_value = "astar")]
        planner: PlannerKind,
        /// JSON-lines query file, or - for standard input; writes one JSON answer per line.
        #[arg(long, conflicts_with_all = ["from", "to"], required_unless_present_any = ["mission", "from"])]
        batch: Option<String>,
        /// Start pose, e.g. "lane=3,y=10.5,heading=up".
        #[arg(long, requires = "to")]
        from: Option<Pose>,
        /// Sampling point, e.g. "row=12,y=45".
        #[arg(long, requires = "from")]
        to: Option<Goal>,
        /// Print JSON: the whole program, or the single query's answer.
        #[arg(long)]
        json: bool,
        /// With `--planner hybrid-astar` and one query: also print the search's pose path
        /// (x, y, yaw in the field frame), checked pose by pose with the exact footprint.
        #[arg(long, requires = "from")]
        poses: bool,
        /// Write the mission's start and samples as GeoJSON points (WGS84) to this file, and
        /// its path as lines, one per trip, to NAME.path.geojson beside it (one geometry type a
        /// file, as a shapefile needs); the field needs a geo-reference.
        #[arg(long, requires = "mission")]
        geojson: Option<PathBuf>,
        /// Replace an existing output file (--json, --geojson, --plot); an input is never
        /// replaced.
        #[arg(long)]
        force: bool,
    },
    /// Dry-run a mission on the simulated robot, with the paper's controllers.
    #[command(
        after_help = "Exit codes:\n  0  every sample was reached and sampled\n  1  an error before or while running (mission errors, an abort)\n  2  the mission ran, but samples failed or were skipped\n  64 bad command line"
    )]
    Sim {
        /// A mission file (.mission or .yaml).
        mission: PathBuf,
        /// Run at this many times real time (default: as fast as possible).
        #[arg(long)]
        speed: Option<f64>,
        /// Seed of the simulated noise; the same seed gives the same run, bit for bit.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write the full report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Replace an existing output file (--json, --geojson, --plot); an input is never
        /// replaced.
        #[arg(long)]
        force: bool,
        /// Journal file (default: runs/NAME.journal.jsonl beside the mission, never
        /// overwriting one).
        #[arg(long, conflicts_with = "resume")]
        journal: Option<PathBuf>,
        /// Continue the run this journal recorded, from its last completed sample.
        #[arg(long)]
        resume: Option<PathBuf>,
    },
    /// Run a mission live in the terminal UI (on the simulated robot, at real time), or
    /// headless with progress lines when there is no terminal.
    #[command(after_help = RUN_HELP)]
    Run {
        /// A mission file (.mission or .yaml).
        mission: PathBuf,
        /// Run at this many times real time.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Seed of the simulated noise; the same seed gives the same run, bit for bit.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Journal file (default: runs/NAME.journal.jsonl beside the mission, never
        /// overwriting one).
        #[arg(long, conflicts_with = "resume")]
        journal: Option<PathBuf>,
        /// Continue the run this journal recorded, from where it was left (paused, in the UI).
        #[arg(long)]
        resume: Option<PathBuf>,
        /// No terminal UI: print progress lines and the recap (also without a terminal).
        #[arg(long)]
        headless: bool,
        /// Redraws per second, at most (a slow link stays responsive with fewer).
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// Write the full report as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Replace an existing output file (--json, --geojson, --plot); an input is never
        /// replaced.
        #[arg(long)]
        force: bool,
    },
    /// Train the DQN planner's network on the paper's environment with its curriculum (5
    /// rows, +5 per stage, to 65); the shipped models/dqn.safetensors came from it, and
    /// `furrow bench --model` measures a trained one.
    #[command(
        after_help = "Exit codes:\n  0  trained\n  1  a bad network or curriculum, or a checkpoint or log could not be read or written\n  64 bad command line\n  130 interrupted (Ctrl-C or SIGTERM): the log and --plot are written, the checkpoint is the last finished stage's"
    )]
    Train {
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
        /// Replace an existing output file (--json, --geojson, --plot); an input is never
        /// replaced.
        #[arg(long)]
        force: bool,
        /// Go on from this checkpoint (its sidecar holds the run's settings) into --out.
        #[arg(long)]
        resume: Option<PathBuf>,
    },
    /// Rewrite missions in the canonical layout, keeping comments. Each file is replaced
    /// atomically with its mode and owner kept; a symlink's target is formatted (the link
    /// stays); read-only, hard-linked and non-regular files are refused.
    #[command(
        after_help = "Exit codes:\n  0  every file is canonical (or was rewritten)\n  1  --check found a file to reformat, or a file has syntax errors (it is left untouched)\n  64 bad command line"
    )]
    Fmt {
        /// Mission files in the mission language (.mission).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Change nothing: print a diff of what would change and exit 1 if anything would.
        #[arg(long)]
        check: bool,
    },
    /// Print a mission in the other syntax.
    #[command(after_help = EXIT_CODES)]
    Convert {
        /// A mission file (.mission or .yaml).
        file: PathBuf,
        /// The syntax to print.
        #[arg(long, value_parser = ["dsl", "yaml"])]
        to: String,
    },
    /// Run every planner on the same queries and print a table like the paper's Table 1.
    #[command(after_help = EXIT_CODES)]
    Bench {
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
        /// Replace an existing output file (--json, --geojson, --plot); an input is never
        /// replaced.
        #[arg(long)]
        force: bool,
        /// Queries (the first ones) for hybrid-astar, which takes milliseconds each, and its
        /// table by resolution; 0 skips both.
        #[arg(long, default_value_t = 1_000)]
        hybrid_queries: usize,
        /// Also run the DQN planner with this model (a `furrow train` checkpoint, with its
        /// .json sidecar beside it); repeatable.
        #[arg(long = "model")]
        models: Vec<PathBuf>,
    },
}

/// A failure at the CLI edge, with its exit code.
enum Failure {
    /// A mission with errors; its diagnostics are already printed.
    MissionErrors,
    /// A mission that compiled with warnings; already printed.
    MissionWarnings,
    Unplanned(String),
    Input(miette::Report),
    Output(String),
    /// A bad command line, already explained.
    Usage,
    /// Left on a signal: exit with this code.
    Signal(u8),
}

impl From<furrow::field::FieldError> for Failure {
    fn from(e: furrow::field::FieldError) -> Self {
        Failure::Input(miette::Report::new(e))
    }
}

impl From<BatchFileError> for Failure {
    fn from(e: BatchFileError) -> Self {
        Failure::Input(miette::miette!("{e}"))
    }
}

/// The robot of the commands that plan without a mission (`plan --field`, `plan --batch`,
/// `bench`): the Amiga profile a mission starts from, as their help says.
const ROBOT_WITHOUT_MISSION: furrow::robot::Robot = furrow::robot::Robot::AMIGA;

fn output_error(e: io::Error) -> Failure {
    Failure::Output(e.to_string())
}

fn output_failure(e: furrow::files::OutputError) -> Failure {
    Failure::Output(e.to_string())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(64) } else { ExitCode::SUCCESS };
        }
    };
    // Wrap diagnostics to the terminal; unwrapped into pipes and logs, so they stay greppable.
    let on_terminal = io::stderr().is_terminal();
    let _ = miette::set_hook(Box::new(move |_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(on_terminal).build())
    }));
    let result = match cli.command {
        Command::Check { missions } => check(&missions),
        Command::Fmt { files, check } => fmt(&files, check),
        Command::Sim { mission, speed, seed, json, journal, resume, force } => {
            let how = RunHow { speed: speed.unwrap_or(0.0), seed, fps: 10.0, ui: false, force };
            run(&mission, how, json.as_deref(), journal.as_deref(), resume.as_deref())
        }
        Command::Run { mission, speed, seed, journal, resume, headless, fps, json, force } => {
            let ui = !headless && io::stdout().is_terminal() && io::stdin().is_terminal();
            let how = RunHow { speed, seed, fps, ui, force };
            run(&mission, how, json.as_deref(), journal.as_deref(), resume.as_deref())
        }
        Command::Convert { file, to } => convert(&file, &to),
        Command::Train {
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
            resume,
            force,
        } => {
            let base = if net == "paper" { DqnConfig::paper(to) } else { DqnConfig::compact(to) };
            let formulation = match formulation.as_str() {
                "paper" => Formulation::Paper,
                _ => Formulation::Relative,
            };
            let hidden = hidden.unwrap_or(base.hidden.clone());
            let config = DqnConfig { seed, mask: !no_mask, formulation, hidden, ..base };
            let curriculum = Curriculum { from, to, step, stage_steps };
            train(
                config,
                curriculum,
                &out,
                log,
                plot.as_deref().map(|p| (p, force)),
                resume.as_deref(),
            )
        }
        Command::Plan { mission: Some(mission), json, geojson, force, .. } => {
            plan_mission(&mission, json, geojson.as_deref().map(|g| (g, force)))
        }
        Command::Plan { field, planner, from, to, json, poses: true, .. } => {
            plan_poses(field.as_deref().unwrap_or_default(), planner, from.zip(to), json)
        }
        Command::Plan { field, planner, batch, from, to, json, .. } => {
            plan(field.as_deref().unwrap_or_default(), planner, batch, from.zip(to), json)
        }
        Command::Bench {
            field,
            queries,
            seed,
            batch,
            reference,
            scale_queries,
            json,
            plot,
            models,
            hybrid_queries,
            force,
        } => {
            let what = BenchArgs {
                queries,
                seed,
                batch,
                reference,
                scale_queries,
                models,
                hybrid_queries,
            };
            bench(&field, what, json, plot.map(|p| (p, force)))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::MissionErrors) => ExitCode::from(1),
        Err(Failure::MissionWarnings) => ExitCode::from(2),
        Err(Failure::Unplanned(message)) => {
            err_line!("error: {message}");
            ExitCode::from(1)
        }
        Err(Failure::Input(report)) => {
            err_line!("{report:?}");
            ExitCode::from(3)
        }
        Err(Failure::Output(message)) => {
            err_line!("error: cannot write output: {message}");
            ExitCode::from(4)
        }
        Err(Failure::Usage) => ExitCode::from(64),
        Err(Failure::Signal(code)) => ExitCode::from(code),
    }
}

/// Prints a file's diagnostics to stderr: coloured and wrapped on a terminal (unless
/// NO_COLOR is set), plain and unwrapped into pipes.
fn print_diagnostics(checked: &Checked, extra: &[MissionError]) {
    let all: Vec<MissionError> = checked.diagnostics.iter().chain(extra).cloned().collect();
    if all.is_empty() {
        return;
    }
    let terminal = io::stderr().is_terminal();
    let color = terminal && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let width = terminal.then(|| terminal_width().unwrap_or(100));
    err_text!("{}", mission::render(&checked.source, &all, color, width));
    let errors = all.iter().filter(|d| d.severity() == Severity::Error).count();
    let warnings = all.len() - errors;
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let name = checked.source.name();
    match (errors, warnings) {
        (0, w) => err_line!("warning: {name}: {}", count(w, "warning")),
        (e, 0) => err_line!("error: {name}: {}", count(e, "error")),
        (e, w) => err_line!("error: {name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}

/// The terminal's width from $COLUMNS, where the shell exports it.
fn terminal_width() -> Option<usize> {
    std::env::var("COLUMNS").ok()?.parse().ok()
}

/// The diagnostics a compiled program adds: skipped samples (warnings) and an abort (error).
fn program_diagnostics(program: &Program, map: &SourceMap) -> Vec<MissionError> {
    program
        .steps
        .iter()
        .filter_map(|step| {
            let span = map.samples.get(step.sample).copied().unwrap_or_default();
            let (row, y, index) = (step.row, step.y_m, step.sample + 1);
            let kind = match &step.outcome {
                Outcome::Skipped { why } => {
                    MissionErrorKind::Skipped { index, row, y, why: why.clone() }
                }
                Outcome::Failed { why } => {
                    MissionErrorKind::Aborts { index, row, y, why: why.clone() }
                }
                Outcome::Planned(_) => return None,
            };
            Some(MissionError::new(span, kind))
        })
        .collect()
}

/// Checks and compiles one mission file; prints its diagnostics. `Err` carries the exit.
fn compile_file(path: &std::path::Path) -> Result<(Checked, Mission, Program), Failure> {
    let checked = mission::check_file(path);
    let Some(m) = checked.mission.clone() else {
        print_diagnostics(&checked, &[]);
        return Err(Failure::MissionErrors);
    };
    let program = program::compile(&m);
    Ok((checked, m, program))
}

/// Exit status of a compiled mission: errors (abort) first, then warnings.
fn verdict(checked: &Checked, extra: &[MissionError]) -> Result<(), Failure> {
    let all = checked.diagnostics.iter().chain(extra);
    let (mut errors, mut warnings) = (0, 0);
    for d in all {
        match d.severity() {
            Severity::Error => errors += 1,
            Severity::Warning => warnings += 1,
        }
    }
    if errors > 0 {
        Err(Failure::MissionErrors)
    } else if warnings > 0 {
        Err(Failure::MissionWarnings)
    } else {
        Ok(())
    }
}

fn check(paths: &[PathBuf]) -> Result<(), Failure> {
    let mut worst = Ok(());
    for path in paths {
        let result = compile_file(path).and_then(|(checked, _, program)| {
            let extra = program_diagnostics(&program, &checked.map);
            print_diagnostics(&checked, &extra);
            verdict(&checked, &extra)
        });
        worst = match (worst, result) {
            (Err(Failure::MissionErrors), _) | (_, Err(Failure::MissionErrors)) => {
                Err(Failure::MissionErrors)
            }
            (Err(e), _) | (_, Err(e)) => Err(e),
            (Ok(()), Ok(())) => Ok(()),
        };
    }
    worst
}

/// How `furrow sim` and `furrow run` run a mission.
#[derive(Debug, Clone, Copy)]
struct RunHow {
    /// Times real time; 0 as fast as possible.
    speed: f64,
    seed: u64,
    fps: f64,
    /// The terminal UI (else progress lines).
    ui: bool,
    /// Replace an existing --json file.
    force: bool,
}

/// Progress goes to stdout; a closed pipe (`| head`) must not stop the run.
fn say(text: &str) {
    let _ = writeln!(io::stdout(), "{text}");
}

/// `furrow sim` and `furrow run`: the mission live on the simulated robot, journaled.
fn run(
    path: &std::path::Path,
    how: RunHow,
    json: Option<&std::path::Path>,
    journal_path: Option<&std::path::Path>,
    resume: Option<&std::path::Path>,
) -> Result<(), Failure> {
    let valid = how.speed >= 0.0 && how.speed.is_finite() && how.fps > 0.0 && how.fps.is_finite();
    if !valid {
        err_line!("error: --speed must be 0 or more and --fps more than 0");
        return Err(Failure::Usage);
    }
    if let Some(out) = json {
        furrow::files::check_output(out, &[path], how.force).map_err(output_failure)?;
    }
    let (checked, mission, program) = compile_file(path)?;
    // The field file is an input too; known once the mission is checked, before the run.
    let inputs = inputs_of(path, &checked);
    if let Some(out) = json {
        furrow::files::check_output(out, &inputs, how.force).map_err(output_failure)?;
    }
    let extra = program_diagnostics(&program, &checked.map);
    // Printed before the UI takes the screen, so they are there again when it gives it back.
    print_diagnostics(&checked, &extra);
    if extra.iter().any(|d| d.severity() == Severity::Error) {
        return Err(Failure::MissionErrors);
    }
    let config = SimConfig { seed: how.seed, ..SimConfig::default() };
    let header = journal::Header::new(&mission.name, path, &checked.source.text, how.seed);
    let journal_error = |e: journal::JournalError| {
        err_line!("error: {e}");
        Failure::MissionErrors
    };
    let journal = match resume {
        Some(resume) => {
            let (journal, note) =
                journal::Journal::resume(resume, &header).map_err(journal_error)?;
            say(&format!("resuming {}", resume.display()));
            if let Some(note) = note {
                say(&format!("recovered: {note}"));
            }
            journal
        }
        None => {
            let file = match journal_path {
                Some(file) => file.to_path_buf(),
                None => journal::default_path(path).map_err(journal_error)?,
            };
            let journal = journal::Journal::create(&file, &header).map_err(journal_error)?;
            say(&format!("journal: {}", file.display()));
            journal
        }
    };
    let journal_file = journal.path().to_path_buf();
    let started = std::time::Instant::now();
    let options = furrow::tui::term::UiOptions { speed: how.speed, fps: how.fps };
    let outcome = if how.ui {
        furrow::tui::term::run(mission.clone(), config, journal, options)
            .map_err(|e| Failure::Output(format!("the terminal: {e}")))?
    } else {
        let (run, watching) =
            furrow::tui::headless::start(mission.clone(), config, journal, options);
        if let Err(e) = watching {
            err_line!("warning: signals cannot be caught ({e}); SIGTERM ends furrow at once");
        }
        run.finish(say)
    };
    let furrow::tui::term::UiOutcome { report, journal_error: journal_problem, signal } = outcome;
    let Some(report) = report else {
        err_line!(
            "error: the run ended without a report (it panicked); the journal keeps what it did"
        );
        return Err(Failure::MissionErrors);
    };
    if let Some(e) = journal_problem {
        err_line!("error: {e}");
        return Err(Failure::MissionErrors);
    }
    let _ = write!(
        io::stdout(),
        "{}",
        furrow::sim::render_recap(&report, Some(started.elapsed().as_secs_f64()))
    );
    say(&format!("journal: {}", journal_file.display()));
    if report.detached.is_some() {
        say(&format!(
            "resume with: furrow run {} --resume {}",
            path.display(),
            journal_file.display()
        ));
    }
    if let Some(out) = json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| Failure::Output(e.to_string()))?;
        furrow::files::write_output(out, (text + "\n").as_bytes(), &inputs, how.force)
            .map_err(output_failure)?;
    }
    match (signal, report.detached) {
        // 128 + the signal's number, as shells report it.
        (Some(signal), _) => Err(Failure::Signal(128 + signal as u8)),
        (_, Some(_)) => Ok(()),
        _ if report.aborted => Err(Failure::MissionErrors),
        _ if report.totals.failed + report.totals.skipped > 0 => Err(Failure::MissionWarnings),
        _ => Ok(()),
    }
}

/// `furrow train`: the curriculum with a progress bar, a CSV log, a checkpoint per stage.
fn train(
    config: DqnConfig,
    curriculum: Curriculum,
    out: &std::path::Path,
    log: Option<PathBuf>,
    plot: Option<(&std::path::Path, bool)>,
    resume: Option<&std::path::Path>,
) -> Result<(), Failure> {
    use furrow::rl::curves;
    use furrow::rl::train::{Run, save};
    let fail = |e: &dyn std::fmt::Display| {
        err_line!("error: {e}");
        Failure::MissionErrors
    };
    if resume != Some(out) && (out.exists() || furrow::rl::train::sidecar(out).exists()) {
        return Err(fail(&format!(
            "{} exists; resume it with --resume {0} or choose another --out",
            out.display()
        )));
    }
    if let Some((plot, force)) = plot {
        furrow::files::check_output(plot, &[out], force).map_err(|e| fail(&e))?;
    }
    let mut run = match resume {
        Some(from) => Run::resume(from).map_err(|e| fail(&e))?,
        None => Run::new(config, curriculum).map_err(|e| fail(&e))?,
    };
    let log_path = log.unwrap_or_else(|| out.with_extension("csv"));
    let mut csv = curves::CsvLog::open(&log_path)
        .map_err(|e| fail(&format!("{}: {e}", log_path.display())))?;
    let stages = run.checkpoint.curriculum.stages();
    let total = (stages.len() * run.checkpoint.curriculum.stage_steps) as u64;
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
    // Ctrl-C (or SIGTERM) stops at the next episode's end, so the log is flushed and the
    // curves drawn for what was learnt; the checkpoint is the last finished stage's.
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register(signal, interrupted.clone()) {
            err_line!("warning: signals cannot be caught ({e}); Ctrl-C ends training at once");
        }
    }
    let started = std::time::Instant::now();
    let mut recent = std::collections::VecDeque::new();
    let mut episodes = Vec::new();
    let mut write_error = None;
    let result = run.train(
        |e| {
            if let Err(err) = csv.write(e) {
                write_error.get_or_insert(err);
            }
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
            episodes.push(*e);
            if interrupted.load(std::sync::atomic::Ordering::Relaxed) {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        },
        |r| {
            save(&r.trainer, &r.checkpoint, out)?;
            let rows = stages[r.checkpoint.stage - 1];
            let env = furrow::rl::EnvConfig::new(rows);
            let greedy = furrow::rl::dqn::evaluate(&r.trainer.agent, env, 500, 1 << 40)?;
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
        },
    );
    bar.finish_and_clear();
    csv.flush().map_err(|e| fail(&e))?;
    if let Some(e) = write_error {
        return Err(fail(&format!("{}: {e}", log_path.display())));
    }
    let stopped = matches!(result, Err(furrow::rl::train::TrainError::Interrupted { .. }));
    if !stopped {
        result.map_err(|e| fail(&e))?;
    }
    let draw = |episodes: Vec<furrow::rl::dqn::EpisodeLog>| -> Result<(), Failure> {
        if let Some((plot, force)) = plot {
            // The whole run's curves, earlier stages of a resumed run included.
            let all = curves::read_csv(&log_path).unwrap_or(episodes);
            let svg = curves::plot_svg(&all).map_err(|e| fail(&e))?;
            let inputs = [out, log_path.as_path()];
            furrow::files::write_output(plot, svg.as_bytes(), &inputs, force)
                .map_err(|e| fail(&e))?;
            say(&format!("curves: {}", plot.display()));
        }
        Ok(())
    };
    if stopped {
        say(&format!(
            "interrupted after {} steps; log {}; the checkpoint is the last finished stage's ({}); go on with --resume {}",
            run.trainer.steps(),
            log_path.display(),
            out.display(),
            out.display()
        ));
        draw(episodes)?;
        return Err(Failure::Signal(130));
    }
    say(&format!(
        "trained {} steps in {:.0} s; checkpoint {}, log {}",
        run.trainer.steps(),
        started.elapsed().as_secs_f64(),
        out.display(),
        log_path.display()
    ));
    draw(episodes)
}

fn fmt(paths: &[PathBuf], check_only: bool) -> Result<(), Failure> {
    let mut failed = false;
    for path in paths {
        let checked = |diagnostics: Vec<MissionError>, source: Source| Checked {
            source,
            mission: None,
            map: SourceMap::default(),
            diagnostics,
        };
        if mission::syntax_of(path) == Syntax::Yaml {
            err_line!(
                "error: {}: furrow fmt formats missions in the mission language (.mission); YAML is left as written",
                path.display()
            );
            failed = true;
            continue;
        }
        // Checked before reading: a FIFO would block, and a file fmt cannot replace
        // faithfully (read-only, hard-linked) is said at once, not after formatting.
        let target = match furrow::files::rewritable(path) {
            Ok(target) => target,
            Err(e)
                if check_only && !matches!(e, furrow::files::RewriteError::NotRegular { .. }) =>
            {
                path.to_path_buf()
            }
            Err(e) => {
                err_line!("error: {e}");
                failed = true;
                continue;
            }
        };
        // Read bounded (a mission file over the limit is refused), named as the user typed it.
        let read = furrow::input::read_text(&target, furrow::mission::source::MAX_MISSION_BYTES);
        let source = match read {
            Ok(text) => Source::new(path, text),
            Err(e) => {
                err_line!("error: {}: cannot read: {e}", path.display());
                failed = true;
                continue;
            }
        };
        let formatted = match mission::dsl::format_source(&source) {
            Ok(formatted) => formatted,
            Err(errors) => {
                print_diagnostics(&checked(errors, source), &[]);
                err_line!("error: {}: not formatted, nothing was changed", path.display());
                failed = true;
                continue;
            }
        };
        if formatted == source.text {
            continue;
        }
        if check_only {
            let diff = similar::TextDiff::from_lines(&source.text, &formatted);
            let name = path.display().to_string();
            print!("{}", diff.unified_diff().header(&name, &format!("{name} (formatted)")));
            failed = true;
        } else if let Err(e) = furrow::files::rewrite(&target, &formatted) {
            err_line!("error: cannot write {e}; the file is unchanged");
            failed = true;
        } else {
            err_line!("formatted {}", path.display());
        }
    }
    if failed { Err(Failure::MissionErrors) } else { Ok(()) }
}

fn convert(path: &std::path::Path, to: &str) -> Result<(), Failure> {
    let checked = mission::check_file(path);
    let (raw, errors) = mission::parse(&checked.source);
    let Some(raw) = raw.filter(|_| errors.is_empty()) else {
        print_diagnostics(&Checked { diagnostics: errors, ..checked }, &[]);
        return Err(Failure::MissionErrors);
    };
    let text = match to {
        "yaml" => mission::yaml::write(&raw).map_err(|e| Failure::Output(e.to_string()))?,
        _ => mission::dsl::write(&raw),
    };
    io::stdout().lock().write_all(text.as_bytes()).map_err(output_error)
}

/// The files a mission command reads: the mission and its field file (if not shipped).
fn inputs_of<'a>(path: &'a std::path::Path, checked: &'a Checked) -> Vec<&'a std::path::Path> {
    std::iter::once(path).chain(checked.map.field_file.as_deref()).collect()
}

/// The file of the path layer beside `--geojson FILE`: `NAME.path.geojson`.
fn path_layer(points: &std::path::Path) -> PathBuf {
    let stem = points.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    points.with_file_name(format!("{stem}.path.geojson"))
}

fn plan_mission(
    path: &std::path::Path,
    json: bool,
    geojson: Option<(&std::path::Path, bool)>,
) -> Result<(), Failure> {
    let geojson = geojson.map(|(out, force)| (out, path_layer(out), force));
    if let Some((out, lines, force)) = &geojson {
        furrow::files::check_output(out, &[path], *force).map_err(output_failure)?;
        furrow::files::check_output(lines, &[path], *force).map_err(output_failure)?;
    }
    let (checked, mission, program) = compile_file(path)?;
    let inputs = inputs_of(path, &checked);
    if let Some((out, lines, force)) = &geojson {
        let layers = program::to_geojson(&program, &mission)
            .map_err(|e| Failure::Unplanned(e.to_string()))?;
        for (file, value) in [(*out, &layers.points), (lines.as_path(), &layers.path)] {
            let text =
                serde_json::to_string_pretty(value).map_err(|e| Failure::Output(e.to_string()))?;
            furrow::files::write_output(file, (text + "\n").as_bytes(), &inputs, *force)
                .map_err(output_failure)?;
        }
    }
    let extra = program_diagnostics(&program, &checked.map);
    print_diagnostics(&checked, &extra);
    let mut out = io::stdout().lock();
    if json {
        serde_json::to_writer_pretty(&mut out, &program)
            .map_err(|e| Failure::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    } else {
        out.write_all(program::render_text(&program, &mission).as_bytes()).map_err(output_error)?;
    }
    verdict(&checked, &extra)
}

fn open(path: &str) -> Result<Box<dyn io::BufRead>, Failure> {
    if path == "-" {
        return Ok(Box::new(io::stdin().lock()));
    }
    let file =
        File::open(path).map_err(|source| BatchFileError::Io { path: path.to_string(), source })?;
    Ok(Box::new(BufReader::new(file)))
}

/// Whether a batch input (`-` for standard input) is a regular file, read at full speed; a
/// pipe, FIFO or terminal is a caller that may wait for each answer.
fn regular_file(path: &str) -> bool {
    let metadata = if path == "-" {
        use std::os::fd::AsFd;
        io::stdin().as_fd().try_clone_to_owned().map(File::from).and_then(|f| f.metadata())
    } else {
        std::fs::metadata(path)
    };
    metadata.is_ok_and(|m| m.file_type().is_file())
}

fn plan(
    field: &str,
    kind: PlannerKind,
    batch_path: Option<String>,
    single: Option<(Pose, Goal)>,
    json: bool,
) -> Result<(), Failure> {
    let field = field::resolve(field)?;
    let planner = kind.build(&field, &ROBOT_WITHOUT_MISSION);
    if let Some(path) = batch_path {
        let input = open(&path)?;
        let stdout = io::stdout().lock();
        let options = batch::BatchOptions { flush_each: !regular_file(&path) };
        batch::run(planner.as_ref(), input, io::BufWriter::new(stdout), options).map_err(|e| {
            if e.kind() == io::ErrorKind::InvalidData {
                Failure::Input(miette::miette!("cannot read {path}: {e}"))
            } else {
                output_error(e)
            }
        })?;
        return Ok(());
    }
    let Some((start, goal)) = single else {
        return Err(Failure::Input(miette::miette!(
            help = "for example: furrow plan --field paper-65 --from \"lane=3,y=10.5,heading=up\" --to \"row=12,y=45\"",
            "give either --batch FILE or both --from and --to"
        )));
    };
    let query = Query { start, goal };
    let (result, plan_us) = batch::timed_plan(planner.as_ref(), &query);
    let mut out = io::stdout().lock();
    match result {
        Ok(plan) if json => {
            let answer = Answer::planned(plan, plan_us);
            serde_json::to_writer(&mut out, &answer).map_err(|e| Failure::Output(e.to_string()))?;
            writeln!(out).map_err(output_error)
        }
        Ok(plan) => {
            let text = describe(&field, kind, &query, &plan, plan_us);
            out.write_all(text.as_bytes()).map_err(output_error)
        }
        Err(e) => unplanned(e, json),
    }
}

/// A query that could not be planned: its answer printed when `json`, and the failure.
fn unplanned(e: PlanError, json: bool) -> Result<(), Failure> {
    if json {
        let mut out = io::stdout().lock();
        serde_json::to_writer(&mut out, &Answer::failed(&e))
            .map_err(|e| Failure::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    }
    Err(Failure::Unplanned(e.to_string()))
}

/// `furrow plan --poses`: one hybrid-astar query, with its pose path.
fn plan_poses(
    field: &str,
    kind: PlannerKind,
    single: Option<(Pose, Goal)>,
    json: bool,
) -> Result<(), Failure> {
    use furrow::planner::hybrid::{Hybrid, poses};
    if kind != PlannerKind::HybridAstar {
        return Err(Failure::Input(miette::miette!(
            help = "add --planner hybrid-astar",
            "--poses needs the hybrid-astar planner: the `{kind}` planner plans on the lane graph, which has no poses"
        )));
    }
    let field = field::resolve(field)?;
    let Some((start, goal)) = single else {
        return Err(Failure::Input(miette::miette!("--poses needs --from and --to")));
    };
    let robot = ROBOT_WITHOUT_MISSION;
    let planner = Hybrid::new(&field, &robot);
    let query = Query { start, goal };
    let started = std::time::Instant::now();
    let result = planner.plan_found(start, query.destination());
    let plan_us = started.elapsed().as_secs_f64() * 1e6;
    let (found, plan) = match result {
        Ok(found) => found,
        Err(e) => return unplanned(e, json),
    };
    // Never a path printed that the exact geometry has not passed, between its waypoints too.
    let dense = poses::densify(&found.poses, 0.02, 1f64.to_radians());
    poses::check(&field, &robot, &dense, 1e-6)
        .map_err(|why| Failure::Unplanned(format!("the path fails the pose check: {why}")))?;
    let waypoints: Vec<serde_json::Value> = found
        .poses
        .iter()
        .map(|p| {
            serde_json::json!({
                "x_m": p.x_m, "y_m": p.y_m, "yaw_deg": p.yaw_rad.to_degrees().rem_euclid(360.0)
            })
        })
        .collect();
    let mut out = io::stdout().lock();
    if json {
        let mut answer = serde_json::to_value(Answer::planned(plan, plan_us))
            .map_err(|e| Failure::Output(e.to_string()))?;
        answer["poses"] = serde_json::Value::Array(waypoints);
        answer["expanded"] = found.expanded.into();
        serde_json::to_writer(&mut out, &answer).map_err(|e| Failure::Output(e.to_string()))?;
        return writeln!(out).map_err(output_error);
    }
    let mut text = describe(&field, kind, &query, &plan, plan_us);
    use std::fmt::Write as _;
    let _ = writeln!(
        text,
        "{} poses ({} nodes expanded; every pose clear by the exact footprint check), x m, y m, yaw deg:",
        found.poses.len(),
        found.expanded
    );
    for p in &found.poses {
        let _ = writeln!(
            text,
            "  {:8.3} {:8.3} {:6.1}",
            p.x_m,
            p.y_m,
            p.yaw_rad.to_degrees().rem_euclid(360.0)
        );
    }
    out.write_all(text.as_bytes()).map_err(output_error)
}

fn describe(
    field: &Field,
    kind: PlannerKind,
    q: &Query,
    plan: &furrow::planner::Plan,
    plan_us: f64,
) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{kind} on {}: lane {} at {} m facing {} -> row {} at {} m",
        field.name(),
        q.start.lane,
        q.start.y,
        q.start.heading.name(),
        q.goal.row,
        q.goal.y
    );
    let _ = writeln!(s, "length {:.2} m, planned in {plan_us:.1} us", plan.length_m);
    let actions = plan.actions();
    for (i, leg) in plan.legs.iter().enumerate() {
        let action =
            actions.as_ref().map(|a| format!("  [{}, {}]", a[i][0], a[i][1])).unwrap_or_default();
        let _ = writeln!(s, "  {}. {leg}{action}", i + 1);
    }
    if plan.legs.is_empty() {
        let _ = writeln!(s, "  already there");
    }
    if actions.is_none() {
        let _ = writeln!(s, "  (no [orientation, move] encoding: the plan uses lane 0)");
    }
    s
}

/// What `furrow bench` measures.
struct BenchArgs {
    queries: usize,
    seed: u64,
    batch: Option<String>,
    reference: Option<String>,
    scale_queries: usize,
    models: Vec<PathBuf>,
    hybrid_queries: usize,
}

fn bench(
    field: &str,
    what: BenchArgs,
    json: bool,
    plot: Option<(PathBuf, bool)>,
) -> Result<(), Failure> {
    let BenchArgs {
        queries,
        seed,
        batch: batch_path,
        reference,
        scale_queries,
        models,
        hybrid_queries,
    } = what;
    let inputs: Vec<&std::path::Path> = batch_path
        .iter()
        .chain(&reference)
        .map(std::path::Path::new)
        .chain(models.iter().map(PathBuf::as_path))
        .collect();
    if let Some((path, force)) = &plot {
        furrow::files::check_output(path, &inputs, *force).map_err(output_failure)?;
    }
    let field = field::resolve(field)?;
    let models = models
        .iter()
        .map(|path| {
            let model = furrow::planner::Model::load(path)
                .map_err(|e| Failure::Input(miette::miette!("{e}")))?;
            let name = path.file_stem().map(|s| s.to_string_lossy()).unwrap_or_default();
            Ok((format!("dqn:{name}"), std::sync::Arc::new(model)))
        })
        .collect::<Result<Vec<_>, Failure>>()?;
    let (queries, source) = match &batch_path {
        Some(path) => (batch::read_queries(path, open(path)?)?, path.clone()),
        None => (bench::random_queries(&field, queries, seed), format!("random, seed {seed}")),
    };
    if let Some(bad) = queries.iter().position(|q| q.check(&field).is_err()) {
        // Invalid queries would count as planner failures; say so instead.
        let e = queries[bad].check(&field).err().map(|e| e.to_string()).unwrap_or_default();
        return Err(Failure::Input(miette::miette!(
            "query {} is not valid on {}: {e}",
            bad + 1,
            field.name()
        )));
    }
    let reference = match &reference {
        Some(path) => {
            let lengths = batch::read_lengths(path, open(path)?)?;
            if lengths.len() != queries.len() {
                return Err(Failure::Input(miette::miette!(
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
            .map_err(|e| Failure::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    } else {
        out.write_all(bench::render_text(&report).as_bytes()).map_err(output_error)?;
    }
    if let Some((path, force)) = plot {
        let svg = bench::plot_svg(&report).map_err(Failure::Output)?;
        furrow::files::write_output(&path, svg.as_bytes(), &inputs, force)
            .map_err(output_failure)?;
        if !json {
            writeln!(out, "\nbox plots written to {}", path.display()).map_err(output_error)?;
        }
    }
    Ok(())
}
