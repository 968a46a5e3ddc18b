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
use crate::records::RunRecorder;
use crate::records::mcap_file::McapOut;
use crate::records::telemetry::{self, Telemetry};
use crate::sim::sample_log::{Clock, LogPaths, SampleLog, SampleLogError};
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
    /// The sample log, a CSV (default: beside the journal, runs/NAME.samples.csv); for a
    /// geo-referenced field its GeoJSON points go beside it (.geojson).
    #[arg(long, value_name = "FILE")]
    samples: Option<PathBuf>,
    /// Also write the run as an MCAP file for Foxglove (its telemetry trace is always
    /// written beside the journal; `furrow export` makes an MCAP of it afterwards).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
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
    /// The sample log, a CSV (default: beside the journal, runs/NAME.samples.csv); for a
    /// geo-referenced field its GeoJSON points go beside it (.geojson).
    #[arg(long, value_name = "FILE")]
    samples: Option<PathBuf>,
    /// Also write the run as an MCAP file for Foxglove (its telemetry trace is always
    /// written beside the journal; `furrow export` makes an MCAP of it afterwards).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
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
    let SimArgs {
        mission,
        speed,
        seed,
        json,
        force: Force { force },
        journal,
        resume,
        samples,
        mcap,
    } = args;
    let how = RunHow { speed: speed.unwrap_or(0.0), seed, fps: 10.0, ui: false, force };
    let records = Records { json, journal, resume, samples, mcap };
    run_mission(&mission, how, &records, None)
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
        samples,
        mcap,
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
    let records = Records { json, journal, resume, samples, mcap };
    run_mission(&mission, how, &records, vehicle.as_deref())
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

/// The records a run leaves, as asked: the `--json` report, the journal (new or resumed)
/// and the sample log.
#[derive(Debug)]
struct Records {
    json: Option<PathBuf>,
    journal: Option<PathBuf>,
    resume: Option<PathBuf>,
    samples: Option<PathBuf>,
    mcap: Option<PathBuf>,
}

/// The run's sample log: a new one, or for a resumed run the one it wrote, kept to the
/// samples its journal finished. A real robot's times are UTC; a simulated run's count the
/// simulated time from the run's start.
fn sample_log(
    journal: &journal::Journal,
    mission: &crate::mission::Mission,
    records: &Records,
    force: bool,
    on_robot: bool,
) -> Result<SampleLog, CliError> {
    let paths = match &records.samples {
        Some(file) => LogPaths::at(file),
        None => LogPaths::beside(journal.path()),
    };
    let clock = if on_robot { Clock::Utc } else { Clock::simulated(journal.started_utc()) };
    let failed = |e: SampleLogError| CliError::Journal(e.to_string());
    if records.resume.is_none() {
        return SampleLog::create(paths, mission, clock, force).map_err(failed);
    }
    let finished = journal.samples_finished();
    let (log, note) = SampleLog::resume(paths, mission, clock, finished).map_err(failed)?;
    if let Some(note) = note {
        say(&format!("recovered: {note}"));
    }
    Ok(log)
}

/// The run's telemetry trace beside its journal and its MCAP file if asked for. A simulated
/// run that is resumed replays from the start, so its trace is written again; a real
/// robot's continued run appends to it.
fn recorder(
    journal: &journal::Journal,
    mission: &crate::mission::Mission,
    records: &Records,
    force: bool,
    on_robot: bool,
) -> Result<RunRecorder, CliError> {
    let failed = |e: String| CliError::Journal(e);
    let trace = telemetry::beside(journal.path());
    let telemetry = match (records.resume.is_some(), on_robot) {
        (true, true) => Telemetry::append(&trace),
        (true, false) => Telemetry::create(&trace, true),
        (false, _) => Telemetry::create(&trace, force),
    }
    .map_err(|e| failed(e.to_string()))?;
    let mcap = match &records.mcap {
        Some(out) => Some(McapOut::create(out, &mission.field).map_err(|e| failed(e.to_string()))?),
        None => None,
    };
    let (started, clock) = match (on_robot, journal.started_utc()) {
        (false, Some(started)) => (started.to_string(), "simulated"),
        (false, None) => (crate::sim::sample_log::now_utc(), "simulated"),
        (true, _) => (crate::sim::sample_log::now_utc(), "utc"),
    };
    Ok(RunRecorder::new(mission, &started, clock, telemetry, mcap))
}

/// `furrow sim` and `furrow run`: the mission live on the simulated robot, journaled.
fn run_mission(
    path: &Path,
    how: RunHow,
    records: &Records,
    vehicle: Option<&Path>,
) -> Result<(), CliError> {
    let json = records.json.as_deref();
    let (journal_path, resume) = (records.journal.as_deref(), records.resume.as_deref());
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
    if let Some(out) = &records.mcap {
        crate::files::check_output(out, &inputs, how.force).map_err(output_failure)?;
    }
    for out in json.iter().chain(records.samples.as_deref().iter()) {
        crate::files::check_output(out, &inputs, how.force || resume.is_some())
            .map_err(output_failure)?;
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
            // Before the journal is made, so a refused log leaves nothing behind (a journal
            // that exists is refused first, with how to resume it).
            let log =
                records.samples.as_deref().map_or_else(|| LogPaths::beside(&file), LogPaths::at);
            let trace = telemetry::beside(&file);
            if !file.exists() {
                SampleLog::check_free(&log, &mission.field, how.force)
                    .map_err(|e| CliError::Journal(e.to_string()))?;
                if trace.exists() && !how.force {
                    let e = telemetry::TelemetryError::Exists { path: trace.display().to_string() };
                    return Err(CliError::Journal(e.to_string()));
                }
            }
            let journal = journal::Journal::create(&file, &header).map_err(journal_error)?;
            say(&format!("journal: {}", file.display()));
            journal
        }
    };
    let sample_log = sample_log(&journal, &mission, records, how.force, vehicle.is_some())?;
    say(&format!("sample log: {}", sample_log.paths().csv.display()));
    let log_file = sample_log.paths().csv.clone();
    journal.keep_samples(sample_log);
    let (drive, mission) = match connected {
        Some(c) => {
            journal.record_vehicle(&c.vehicle_line).map_err(journal_error)?;
            (c.drive, c.mission)
        }
        None => (Drive::Simulator, mission),
    };
    let recorder = recorder(&journal, &mission, records, how.force, vehicle.is_some())?;
    journal.attach(Box::new(recorder));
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
    say(&format!("sample log: {}", log_file.display()));
    if let Some(out) = &records.mcap {
        say(&format!("mcap: {}", out.display()));
    }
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
