//! A run as one thing: a checked mission on a vehicle (the simulator, or the real robot a
//! robot file names), with the records asked for (the journal new or resumed, the sample
//! log, the telemetry trace, the MCAP file), started live and driven by whoever holds its
//! command channel: the terminal UI, headless mode, the tests.
//!
//! It is made in two steps, so that nothing is written for a run that cannot start:
//! [`Session::prepare`] reads a journal to resume and names and checks every file the run
//! writes, making none ([`Prepared`]); [`Prepared::open`] connects the robot, if there is
//! one, then makes the records (removed again if any cannot be made) and gives the
//! [`Session`], which [`Session::start`] puts live. What it has to tell the operator on the
//! way (the journal's path, what was recovered, the robot's state) goes to the caller's
//! `say`, in order; it prints nothing itself.
//!
//! `robot.rs` is where a vehicle backend plugs in: it reads the robot file and hands back a
//! [`Drive`] with a connected, localised `Vehicle`; nothing above it knows which robot it is.

mod records;
mod robot;
mod session_error;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender};

use crate::files::Provisional;
use crate::live::{Drive, LiveOptions, LiveRun, RunCommand, Update};
use crate::mission::Mission;
use crate::sim::SimConfig;
use crate::sim::journal::{self, Journal};

pub use records::Records;
use records::{Earlier, RunFiles};
pub use session_error::SessionError;

/// A run to make: what `furrow sim` and `furrow run` are asked.
#[derive(Debug, Clone)]
pub struct RunRequest<'a> {
    /// The mission's file, and its text as read (the journal knows the mission by both).
    pub mission_file: &'a Path,
    pub mission_text: &'a str,
    /// The seed of the simulated noise.
    pub seed: u64,
    pub records: Records,
    /// The files the run reads (the mission and its field file): no output may be one.
    pub inputs: &'a [&'a Path],
    /// Replace existing outputs.
    pub force: bool,
    /// The robot file of the real robot to drive (`None`: the simulator).
    pub robot_file: Option<&'a Path>,
}

/// A run whose files are named and checked, nothing made yet.
#[derive(Debug)]
pub struct Prepared {
    seed: u64,
    header: journal::Header,
    earlier: Earlier,
    files: RunFiles,
    force: bool,
    robot_file: Option<PathBuf>,
}

/// Where a run's records are, for the operator and for resuming it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordPaths {
    pub journal: PathBuf,
    pub sample_log: PathBuf,
    pub mcap: Option<PathBuf>,
    /// The `--json` report, written by the caller at the end.
    pub json: Option<PathBuf>,
}

/// A run ready to start: its mission, what it drives and its records, open.
#[derive(Debug)]
pub struct Session {
    mission: Mission,
    config: SimConfig,
    journal: Journal,
    drive: Drive,
    paths: RecordPaths,
}

impl Session {
    /// Reads the journal to resume, if any, and names and checks every file the run of
    /// `mission` writes (see `records.rs` for the rules); nothing is made.
    pub fn prepare(request: &RunRequest<'_>, mission: &Mission) -> Result<Prepared, SessionError> {
        let on_robot = request.robot_file.is_some();
        let header = journal::Header::new(
            &mission.name,
            request.mission_file,
            request.mission_text,
            request.seed,
        )
        .planned_with(&mission.robot, journal::SIMULATOR);
        let earlier = Earlier::read(request.records.resume.as_deref(), on_robot, &header)?;
        let files = RunFiles::name(request.mission_file, &request.records);
        files.check(request.inputs, mission.field.geo().is_some(), request.force)?;
        Ok(Prepared {
            seed: request.seed,
            header,
            earlier,
            files,
            force: request.force,
            robot_file: request.robot_file.map(Path::to_path_buf),
        })
    }

    /// The mission the run carries out.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// What the run drives.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// What the run drives, to keep a real robot at rest (and read its link) before it
    /// starts.
    pub fn drive_mut(&mut self) -> &mut Drive {
        &mut self.drive
    }

    /// Where the run's records are.
    pub fn paths(&self) -> &RecordPaths {
        &self.paths
    }

    /// Starts the run live, on its own thread, taking its commands from `channel`; `watch`
    /// receives every [`Update`].
    pub fn start(
        self,
        channel: (Sender<RunCommand>, Receiver<RunCommand>),
        options: LiveOptions,
        watch: impl FnMut(Update) + Send + 'static,
    ) -> LiveRun {
        let Session { mission, config, journal, drive, .. } = self;
        LiveRun::start(channel, mission, config, journal, options, drive, watch)
    }
}

impl Prepared {
    /// Connects the robot, if the run has one (a robot that is not ready leaves nothing
    /// behind), then makes the run's records: its journal, the sample log, the telemetry
    /// trace and the MCAP file. What is made is removed again if any of it fails.
    pub fn open(
        self,
        mission: Mission,
        say: &mut dyn FnMut(&str),
    ) -> Result<Session, SessionError> {
        let Prepared { seed, mut header, earlier, files, force, robot_file } = self;
        let connected = match &robot_file {
            Some(file) => Some(robot::connect(file, &mission, earlier.continued(), say)?),
            None => None,
        };
        if let Some(c) = &connected {
            header.vehicle = Some(c.vehicle_line.robot.clone());
        }
        let on_robot = connected.is_some();
        let mut made = Provisional::default();
        let mut journal = files.journal(earlier, &header, &mut made, say)?;
        let sample_log = files.sample_log(&journal, &mission, force, on_robot, &mut made, say)?;
        say(&format!("sample log: {}", sample_log.paths().csv.display()));
        let paths = RecordPaths {
            journal: journal.path().to_path_buf(),
            sample_log: sample_log.paths().csv.clone(),
            mcap: files.mcap.clone(),
            json: files.json.clone(),
        };
        journal.keep_samples(sample_log);
        let drive = match connected {
            Some(c) => {
                journal.record_vehicle(&c.vehicle_line)?;
                c.drive
            }
            None => Drive::Simulator,
        };
        let recorder = files.recorder(&journal, &mission, force, on_robot, &mut made)?;
        journal.attach(Box::new(recorder));
        made.keep();
        let config = SimConfig { seed, ..SimConfig::default() };
        Ok(Session { mission, config, journal, drive, paths })
    }

    /// What a real robot's journal says of the run it continues.
    pub fn continued(&self) -> Option<&journal::Continued> {
        self.earlier.continued()
    }
}
