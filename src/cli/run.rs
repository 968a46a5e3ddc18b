//! `furrow sim` and `furrow run`: a mission live on the simulated robot, journaled (a new
//! journal, or one resumed), in the terminal UI or headless with progress lines; then the
//! recap, the `--json` report and the exit code of how the run went.

use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};

use super::CliError;
use super::common::{
    Force, inputs_of, output_failure, print_diagnostics, program_diagnostics, say,
};
use super::robot_timing::{RobotArg, compile_for};
use crate::mission::Severity;
use crate::session::{RecordPaths, Records, RunRequest, Session, SessionError};
use crate::sim::Detach;
use crate::tui::headless;
use crate::tui::term::{UiOptions, UiOutcome};

/// The records of a run, as `furrow sim` and `furrow run` ask for them.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// Journal file (default: runs/NAME.journal.jsonl beside the mission, never
    /// overwriting one).
    #[arg(long, conflicts_with = "resume")]
    journal: Option<PathBuf>,
    /// Continue the run this journal recorded, from where it was left (paused, in the UI).
    #[arg(long)]
    resume: Option<PathBuf>,
    /// The sample log, a CSV (default: beside the journal, runs/NAME.samples.csv); for a
    /// geo-referenced field its GeoJSON points go beside it (lab.csv: lab.geojson; another
    /// name gets .geojson added).
    #[arg(long, value_name = "FILE")]
    samples: Option<PathBuf>,
    /// Also write the run as an MCAP file for Foxglove (its telemetry trace is always
    /// written beside the journal; `furrow export` makes an MCAP of it afterwards).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
}

impl RecordArgs {
    fn with_json(self, json: Option<PathBuf>) -> Records {
        let RecordArgs { journal, resume, samples, mcap } = self;
        Records { json, journal, resume, samples, mcap }
    }
}

/// The arguments of `furrow sim`.
#[derive(clap::Args, Debug)]
#[command(mut_arg("resume", |a| {
    a.help("Continue the run this journal recorded, from its last completed sample")
}))]
pub struct SimArgs {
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
    #[command(flatten)]
    force: Force,
    #[command(flatten)]
    records: RecordArgs,
    #[command(flatten)]
    robot: RobotArg,
}

/// The arguments of `furrow run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// A mission file (.mission or .yaml).
    mission: PathBuf,
    /// Run at this many times real time.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Seed of the simulated noise; the same seed gives the same run, bit for bit.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    records: RecordArgs,
    /// No terminal UI: print progress lines and the recap (also without a terminal).
    #[arg(long)]
    headless: bool,
    /// Redraws per second, at most (a slow link stays responsive with fewer).
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// Write the full report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
    /// Drive the real robot this robot file names (robots/NAME.yaml) instead of the
    /// simulated one; the UI asks before the first motion.
    #[arg(long, value_name = "ROBOT_FILE", conflicts_with = "robot")]
    vehicle: Option<PathBuf>,
    /// With --vehicle and --headless: start moving without asking (there is no UI to ask).
    #[arg(long, requires = "vehicle")]
    go: bool,
    #[command(flatten)]
    robot: RobotArg,
}

/// `furrow sim`: headless, as fast as possible unless `--speed` says otherwise.
pub fn sim(args: SimArgs) -> Result<(), CliError> {
    let SimArgs { mission, speed, seed, json, force: Force { force }, records, robot } = args;
    let how = RunHow { speed: speed.unwrap_or(0.0), seed, fps: 10.0, ui: false, force };
    start(&mission, how, records.with_json(json), Robot::Simulated(robot.robot.as_deref()))
}

/// `furrow run`: the terminal UI when both stdin and stdout are a terminal (the keys come
/// in, the screen goes out), else headless.
pub fn run(args: RunArgs) -> Result<(), CliError> {
    let RunArgs { mission, speed, seed, records, headless, fps, json, force, vehicle, go, robot } =
        args;
    let ui = !headless && io::stdout().is_terminal() && io::stdin().is_terminal();
    if vehicle.is_some() {
        if speed != 1.0 {
            return Err(CliError::Usage(
                "a real robot runs in real time: leave out --speed".into(),
            ));
        }
        if !ui && !go {
            return Err(CliError::Usage(
                "a headless run on a real robot starts only with --go (there is no UI to ask \
                 before the first motion)"
                    .into(),
            ));
        }
    }
    let how = RunHow { speed, seed, fps, ui, force: force.force };
    let robot = match &vehicle {
        Some(file) => Robot::Real(file),
        None => Robot::Simulated(robot.robot.as_deref()),
    };
    start(&mission, how, records.with_json(json), robot)
}

/// What a run drives: the simulator, with a robot file's timing or the mission's, or the
/// real robot of a robot file (with its timing).
#[derive(Debug, Clone, Copy)]
enum Robot<'a> {
    Simulated(Option<&'a Path>),
    Real(&'a Path),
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

/// The run of the mission at `path` with `records`, on the simulator or the real robot:
/// checked, made into a [`Session`], driven by the UI or headless, and its outcome reported.
fn start(path: &Path, how: RunHow, records: Records, robot: Robot<'_>) -> Result<(), CliError> {
    let (timing_file, robot_file) = match robot {
        Robot::Simulated(timing) => (timing, None),
        Robot::Real(file) => (Some(file), Some(file)),
    };
    let valid = how.speed >= 0.0 && how.speed.is_finite() && how.fps > 0.0 && how.fps.is_finite();
    if !valid {
        return Err(CliError::Usage("--speed must be 0 or more and --fps more than 0".into()));
    }
    let (checked, mission, program) = compile_for(path, timing_file, &mut say)?;
    // The field file is an input too; known once the mission is checked, before the run.
    let inputs = inputs_of(path, &checked);
    let extra = program_diagnostics(&mission, &program, &checked.map);
    let request = RunRequest {
        mission_file: path,
        mission_text: &checked.source.text,
        seed: how.seed,
        records,
        inputs: &inputs,
        force: how.force,
        robot_file,
    };
    let prepared = Session::prepare(&request, &mission).map_err(session_failure)?;
    // Printed before the UI takes the screen, so they are there again when it gives it back.
    print_diagnostics(&checked, &extra);
    if extra.iter().any(|d| d.severity() == Severity::Error) {
        return Err(CliError::MissionErrors);
    }
    let session = prepared.open(mission, &mut say).map_err(session_failure)?;
    let paths = session.paths().clone();
    let started = std::time::Instant::now();
    let options = UiOptions { speed: how.speed, fps: how.fps };
    let outcome = if how.ui {
        crate::tui::term::run(session, options)
            .map_err(|e| CliError::Output(format!("the terminal: {e}")))?
    } else {
        let (run, watching) = headless::start(session, options);
        if let Err(e) = watching {
            err_line!("warning: signals cannot be caught ({e}); SIGTERM ends furrow at once");
        }
        run.finish(say)
    };
    let ended = Ended { paths, elapsed_s: started.elapsed().as_secs_f64() };
    conclude(outcome, &ended, path, &inputs, how.force, robot_file)
}

/// A run that could not be made, as the CLI reports it (the exit code of its kind).
fn session_failure(e: SessionError) -> CliError {
    match e {
        SessionError::Output(e) => output_failure(e),
        SessionError::Robot(why) => CliError::Run(why),
        e @ (SessionError::Journal(_) | SessionError::SampleLog(_) | SessionError::Records(_)) => {
            CliError::Journal(e.to_string())
        }
    }
}

/// Where a run's records are, once it ended, and how long it took.
struct Ended {
    paths: RecordPaths,
    elapsed_s: f64,
}
/// After the run: the recap, where its records are, how to resume a run that was left, the
/// `--json` report, and the exit code of how it went. A run stopped because a record could
/// not be written says so, and how to resume it once the record can be written.
fn conclude(
    outcome: UiOutcome,
    ended: &Ended,
    mission_file: &Path,
    inputs: &[&Path],
    force: bool,
    vehicle: Option<&Path>,
) -> Result<(), CliError> {
    let UiOutcome { report, started: run_started, journal_error: journal_problem, signal } =
        outcome;
    if !run_started {
        say("the operator did not start the robot; it did not move");
        return Ok(());
    }
    let Some(report) = report else {
        return Err(CliError::Run(
            "the run ended without a report (it panicked); the journal keeps what it did".into(),
        ));
    };
    let on_robot = vehicle.map_or(String::new(), |file| format!(" --vehicle {}", file.display()));
    let resume_with = format!(
        "furrow run {}{on_robot} --resume {}",
        mission_file.display(),
        ended.paths.journal.display()
    );
    if let Some(e) = journal_problem {
        if report.detached == Some(Detach::Unwritable) {
            say(&format!(
                "the run stopped: a record could not be written ({e}); the journal keeps what \
                 it did. Once it can be written (free space, or fix the file), resume with: \
                 {resume_with}"
            ));
        }
        return Err(CliError::Journal(e));
    }
    let _ = write!(io::stdout(), "{}", crate::sim::render_recap(&report, Some(ended.elapsed_s)));
    say(&format!("journal: {}", ended.paths.journal.display()));
    say(&format!("sample log: {}", ended.paths.sample_log.display()));
    if let Some(out) = &ended.paths.mcap {
        say(&format!("mcap: {}", out.display()));
    }
    if report.detached.is_some() {
        say(&format!("resume with: {resume_with}"));
    }
    if let Some(out) = &ended.paths.json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Output(e.to_string()))?;
        crate::files::write_output(out, (text + "\n").as_bytes(), inputs, force)
            .map_err(output_failure)?;
    }
    match (signal, report.detached) {
        // 128 + the signal's number, as shells report it.
        (Some(signal), _) => Err(CliError::Signal(128 + signal as u8)),
        (_, Some(_)) => Ok(()),
        _ if report.aborted => Err(CliError::MissionErrors),
        _ if report.totals.failed + report.totals.skipped > 0 => Err(CliError::MissionWarnings),
        _ => Ok(()),
    }
}
