//! `furrow sim` and `furrow run`: a mission live on the simulated robot, journaled (a new
//! journal, or one resumed), in the terminal UI or headless with progress lines; then the
//! recap, the `--json` report and the exit code of how the run went.

use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};

use super::CliError;
use super::common::{
    Force, compile_file, inputs_of, output_failure, print_diagnostics, program_diagnostics, say,
};
use crate::mission::Severity;
use crate::sim::{SimConfig, journal};
use crate::tui::headless;
use crate::tui::term::{Drive, UiOptions, UiOutcome};

/// The arguments of `furrow sim`.
#[derive(clap::Args, Debug)]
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
    /// Journal file (default: runs/NAME.journal.jsonl beside the mission, never
    /// overwriting one).
    #[arg(long, conflicts_with = "resume")]
    journal: Option<PathBuf>,
    /// Continue the run this journal recorded, from its last completed sample.
    #[arg(long)]
    resume: Option<PathBuf>,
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
    #[command(flatten)]
    force: Force,
    /// Drive the real robot this robot file names (robots/NAME.yaml) instead of the
    /// simulated one; the UI asks before the first motion.
    #[arg(long, value_name = "ROBOT_FILE")]
    vehicle: Option<PathBuf>,
    /// With --vehicle and --headless: start moving without asking (there is no UI to ask).
    #[arg(long, requires = "vehicle")]
    go: bool,
}

/// `furrow sim`: headless, as fast as possible unless `--speed` says otherwise.
pub fn sim(args: SimArgs) -> Result<(), CliError> {
    let SimArgs { mission, speed, seed, json, force: Force { force }, journal, resume } = args;
    let how = RunHow { speed: speed.unwrap_or(0.0), seed, fps: 10.0, ui: false, force };
    run_mission(&mission, how, json.as_deref(), journal.as_deref(), resume.as_deref(), None)
}

/// `furrow run`: the terminal UI when both stdin and stdout are a terminal (the keys come
/// in, the screen goes out), else headless.
pub fn run(args: RunArgs) -> Result<(), CliError> {
    let RunArgs {
        mission,
        speed,
        seed,
        journal,
        resume,
        headless,
        fps,
        json,
        force: Force { force },
        vehicle,
        go,
    } = args;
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
    let how = RunHow { speed, seed, fps, ui, force };
    let (journal, resume) = (journal.as_deref(), resume.as_deref());
    run_mission(&mission, how, json.as_deref(), journal, resume, vehicle.as_deref())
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

/// `furrow sim` and `furrow run`: the mission live on the simulated robot, journaled.
fn run_mission(
    path: &Path,
    how: RunHow,
    json: Option<&Path>,
    journal_path: Option<&Path>,
    resume: Option<&Path>,
    vehicle: Option<&Path>,
) -> Result<(), CliError> {
    let valid = how.speed >= 0.0 && how.speed.is_finite() && how.fps > 0.0 && how.fps.is_finite();
    if !valid {
        return Err(CliError::Usage("--speed must be 0 or more and --fps more than 0".into()));
    }
    if let Some(out) = json {
        crate::files::check_output(out, &[path], how.force).map_err(output_failure)?;
    }
    let (checked, mission, program) = compile_file(path)?;
    // The field file is an input too; known once the mission is checked, before the run.
    let inputs = inputs_of(path, &checked);
    if let Some(out) = json {
        crate::files::check_output(out, &inputs, how.force).map_err(output_failure)?;
    }
    let extra = program_diagnostics(&mission, &program, &checked.map);
    // Printed before the UI takes the screen, so they are there again when it gives it back.
    print_diagnostics(&checked, &extra);
    if extra.iter().any(|d| d.severity() == Severity::Error) {
        return Err(CliError::MissionErrors);
    }
    let config = SimConfig { seed: how.seed, ..SimConfig::default() };
    let header = journal::Header::new(&mission.name, path, &checked.source.text, how.seed);
    let journal_error = |e: journal::JournalError| CliError::Journal(e.to_string());
    // A real robot's run is continued, never replayed: its journal read first, for the
    // samples done and the calibration.
    let continued = match (vehicle, resume) {
        (Some(_), Some(resume)) => {
            Some(journal::Journal::continue_on_robot(resume, &header).map_err(journal_error)?)
        }
        _ => None,
    };
    // The robot, connected and localised, before a journal is made: a robot that is not
    // ready leaves nothing behind.
    let connected = match vehicle {
        Some(file) => {
            Some(super::robot::connect(file, &mission, continued.as_ref().map(|c| &c.1))?)
        }
        None => None,
    };
    let mut journal = match (continued, resume) {
        (Some((journal, continued)), Some(resume)) => {
            say(&format!("continuing {}", resume.display()));
            if let Some(note) = continued.note {
                say(&format!("recovered: {note}"));
            }
            journal
        }
        (_, Some(resume)) => {
            let (journal, note) =
                journal::Journal::resume(resume, &header).map_err(journal_error)?;
            say(&format!("resuming {}", resume.display()));
            if let Some(note) = note {
                say(&format!("recovered: {note}"));
            }
            journal
        }
        (_, None) => {
            let file = match journal_path {
                Some(file) => file.to_path_buf(),
                None => journal::default_path(path).map_err(journal_error)?,
            };
            let journal = journal::Journal::create(&file, &header).map_err(journal_error)?;
            say(&format!("journal: {}", file.display()));
            journal
        }
    };
    let (drive, mission) = match connected {
        Some(c) => {
            journal.record_vehicle(&c.vehicle_line).map_err(journal_error)?;
            (c.drive, c.mission)
        }
        None => (Drive::Simulator, mission),
    };
    let journal_file = journal.path().to_path_buf();
    let started = std::time::Instant::now();
    let options = UiOptions { speed: how.speed, fps: how.fps };
    let outcome = if how.ui {
        crate::tui::term::run(mission.clone(), config, journal, options, drive)
            .map_err(|e| CliError::Output(format!("the terminal: {e}")))?
    } else {
        let (run, watching) = headless::start(mission.clone(), config, journal, options, drive);
        if let Err(e) = watching {
            err_line!("warning: signals cannot be caught ({e}); SIGTERM ends furrow at once");
        }
        run.finish(say)
    };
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
    if let Some(e) = journal_problem {
        return Err(CliError::Journal(e));
    }
    let _ = write!(
        io::stdout(),
        "{}",
        crate::sim::render_recap(&report, Some(started.elapsed().as_secs_f64()))
    );
    say(&format!("journal: {}", journal_file.display()));
    if report.detached.is_some() {
        let on_robot =
            vehicle.map_or(String::new(), |file| format!(" --vehicle {}", file.display()));
        say(&format!(
            "resume with: furrow run {}{on_robot} --resume {}",
            path.display(),
            journal_file.display()
        ));
    }
    if let Some(out) = json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Output(e.to_string()))?;
        crate::files::write_output(out, (text + "\n").as_bytes(), &inputs, how.force)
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
