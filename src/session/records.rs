//! The files a run writes: named and checked together before any is made, then made, and
//! removed again if the run cannot start. They are the journal (new, or the one resumed),
//! the sample log and its GeoJSON, the telemetry trace beside the journal, the MCAP file and
//! the `--json` report (written at the end).
//!
//! The checks, in order (a journal to resume was read before): the journal is a regular
//! file, and a new one is not one that exists (it is resumed instead); no two of the outputs are one file and none is an input (the mission, its field file),
//! `--force` or not; each record is a regular file (it is appended to, cut back on resume,
//! or seeked in); an existing output is replaced only with `--force` (a resume continues its
//! own log and trace); and each can be written where it goes, its folder there.

use std::path::{Path, PathBuf};

use super::SessionError;
use crate::files::{self, Named, Provisional};
use crate::mission::Mission;
use crate::records::RunRecorder;
use crate::records::mcap_file::{self, McapOut};
use crate::records::telemetry::{self, Telemetry};
use crate::sim::clock::{self, Clock, ClockKind};
use crate::sim::journal::{self, Journal, JournalError};
use crate::sim::run_paths::{self, LogPaths};
use crate::sim::sample_log::SampleLog;

/// The records a run leaves, as asked: the `--json` report, the journal (new or resumed),
/// the sample log and the MCAP file (`None`: where the rules put it, or not at all).
#[derive(Debug, Clone, Default)]
pub struct Records {
    pub json: Option<PathBuf>,
    pub journal: Option<PathBuf>,
    pub resume: Option<PathBuf>,
    pub samples: Option<PathBuf>,
    pub mcap: Option<PathBuf>,
}

/// Every file a run writes, named before any is made.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// The journal: new, or the one resumed.
    pub journal: PathBuf,
    /// The folder of the default journal (`runs/`), when it is still to be made.
    runs_folder: Option<PathBuf>,
    pub log: LogPaths,
    pub trace: PathBuf,
    pub mcap: Option<PathBuf>,
    pub json: Option<PathBuf>,
    /// How each is named, for errors: the flag that gave it, or what it is beside.
    names: [&'static str; 3],
    resume: bool,
}

const JOURNAL_WHY: &str = "a journal is appended to, synced, and read back to resume the run";
const LOG_WHY: &str = "a sample log is appended to, and cut back when its run is resumed";
const POINTS_WHY: &str = "the sample log's GeoJSON is replaced as each sample finishes";
const TRACE_WHY: &str = "a telemetry trace is appended to, and read back by furrow export";

/// The journal a run goes on from, read before anything is checked or made (reading it
/// changes nothing), so a damaged one is refused as that.
#[derive(Debug)]
pub enum Earlier {
    /// A new run.
    Nothing,
    /// A simulated run, replayed from its journal; a note on what was recovered.
    Replayed(Journal, Option<String>),
    /// A real robot's run, continued, never replayed: its journal read for the samples done
    /// and the calibration.
    Continued(Journal, journal::Continued),
}

impl Earlier {
    /// The journal `resume` names (none: a new run) for the run `header` describes.
    pub fn read(
        resume: Option<&Path>,
        on_robot: bool,
        header: &journal::Header,
    ) -> Result<Earlier, SessionError> {
        Ok(match (resume, on_robot) {
            (None, _) => Earlier::Nothing,
            (Some(resume), true) => {
                let (journal, continued) = Journal::continue_on_robot(resume, header)?;
                Earlier::Continued(journal, continued)
            }
            (Some(resume), false) => {
                let (journal, note) = Journal::resume(resume, header)?;
                Earlier::Replayed(journal, note)
            }
        })
    }

    /// What a real robot's journal says of the run it continues.
    pub fn continued(&self) -> Option<&journal::Continued> {
        match self {
            Earlier::Continued(_, continued) => Some(continued),
            _ => None,
        }
    }
}

impl RunFiles {
    /// Names the files of a run of `mission_file` from what was asked: a new journal where
    /// `--journal` says, else a free one in `runs/` beside the mission; the sample log where
    /// `--samples` says, else beside the journal; the trace beside the journal.
    pub fn name(mission_file: &Path, records: &Records) -> RunFiles {
        let (journal, journal_name, runs_folder) = match (&records.resume, &records.journal) {
            (Some(resume), _) => (resume.clone(), "--resume", None),
            (None, Some(journal)) => (journal.clone(), "--journal", None),
            (None, None) => {
                let journal = run_paths::default_path(mission_file);
                let folder = journal.parent().map(Path::to_path_buf);
                let missing = folder.filter(|f| std::fs::symlink_metadata(f).is_err());
                (journal, "the journal", missing)
            }
        };
        let (log, log_name) = match &records.samples {
            Some(csv) => (LogPaths::at(csv), "--samples"),
            None => (LogPaths::beside(&journal), "the sample log"),
        };
        RunFiles {
            trace: telemetry::beside(&journal),
            journal,
            runs_folder,
            log,
            mcap: records.mcap.clone(),
            json: records.json.clone(),
            names: [journal_name, log_name, "the sample log's GeoJSON"],
            resume: records.resume.is_some(),
        }
    }

    /// The outputs, each with its name, whether it is a record (and why it needs a regular
    /// file) and whether one there now is replaced (`--force`, or a resume's own).
    fn outputs(&self, geo: bool, force: bool) -> Vec<(Named, Option<&'static str>, bool)> {
        let [journal, log, points] = self.names;
        let resume = self.resume;
        let mut out = vec![
            // A new journal must not exist at all (checked before).
            (Named::new(journal, &self.journal), Some(JOURNAL_WHY), resume),
            (Named::new(log, &self.log.csv), Some(LOG_WHY), force || resume),
        ];
        if geo {
            out.push((Named::new(points, &self.log.geojson), Some(POINTS_WHY), force || resume));
        }
        out.push((
            Named::new("the telemetry trace", &self.trace),
            Some(TRACE_WHY),
            force || resume,
        ));
        if let Some(mcap) = &self.mcap {
            out.push((Named::new("--mcap", mcap), Some(mcap_file::SEEKS), force));
        }
        if let Some(json) = &self.json {
            out.push((Named::new("--json", json), None, force));
        }
        out
    }

    /// Checks every file of the run, by the rules in the module doc, before any is made.
    /// `inputs` are the mission and its field file; `geo` whether the field has a
    /// geo-reference (the sample log's GeoJSON).
    pub fn check(&self, inputs: &[&Path], geo: bool, force: bool) -> Result<(), SessionError> {
        let [journal_name, ..] = self.names;
        files::check_regular(journal_name, &self.journal, JOURNAL_WHY)?;
        if !self.resume && std::fs::symlink_metadata(&self.journal).is_ok() {
            let path = self.journal.display().to_string();
            return Err(JournalError::Exists { path }.into());
        }
        let outputs = self.outputs(geo, force);
        let named: Vec<Named> = outputs.iter().map(|(n, ..)| n.clone()).collect();
        let inputs: Vec<Named> = inputs
            .iter()
            .enumerate()
            .map(|(i, p)| Named::new(if i == 0 { "the mission" } else { "its field file" }, p))
            .collect();
        files::check_distinct(&named, &inputs)?;
        for (output, why, _) in &outputs {
            if let Some(why) = why {
                files::check_regular(&output.what, &output.path, why)?;
            }
        }
        for (output, _, replaced) in &outputs {
            // The default journal's folder is made with it, for the files beside it too.
            let folder = output.path.parent();
            let folder_made = self.runs_folder.is_some() && folder == self.runs_folder.as_deref();
            files::check_output_to(&output.path, &[], *replaced, folder_made)?;
        }
        Ok(())
    }

    /// The run's journal: the earlier one it goes on from, or a new one made (and its
    /// folder, for the default one).
    pub fn journal(
        &self,
        earlier: Earlier,
        header: &journal::Header,
        made: &mut Provisional,
        say: &mut dyn FnMut(&str),
    ) -> Result<Journal, SessionError> {
        let (journal, verb, note) = match earlier {
            Earlier::Nothing => return self.new_journal(header, made, say),
            Earlier::Replayed(journal, note) => (journal, "resuming", note),
            Earlier::Continued(journal, continued) => (journal, "continuing", continued.note),
        };
        say(&format!("{verb} {}", journal.path().display()));
        if let Some(note) = note {
            say(&format!("recovered: {note}"));
        }
        Ok(journal)
    }

    fn new_journal(
        &self,
        header: &journal::Header,
        made: &mut Provisional,
        say: &mut dyn FnMut(&str),
    ) -> Result<Journal, SessionError> {
        if let Some(folder) = &self.runs_folder {
            made.make_folder(folder).map_err(|source| JournalError::Io {
                path: folder.display().to_string(),
                source,
            })?;
        }
        made.making(&self.journal);
        let journal = Journal::create(&self.journal, header)?;
        say(&format!("journal: {}", self.journal.display()));
        Ok(journal)
    }

    /// The run's sample log: a new one, or for a resumed run the one it wrote, kept to the
    /// samples its journal finished. A real robot's times are UTC; a simulated run's count
    /// the simulated time from the run's start.
    pub fn sample_log(
        &self,
        journal: &Journal,
        mission: &Mission,
        force: bool,
        on_robot: bool,
        made: &mut Provisional,
        say: &mut dyn FnMut(&str),
    ) -> Result<SampleLog, SessionError> {
        let paths = self.log.clone();
        let clock = if on_robot { Clock::Utc } else { Clock::simulated(journal.started_utc()) };
        let log_files = [paths.csv.clone(), paths.geojson.clone()];
        making(made, &log_files, !self.resume, || {
            if !self.resume {
                return Ok(SampleLog::create(paths, mission, clock, force)?);
            }
            let finished = journal.samples_finished();
            let (log, note) = SampleLog::resume(paths, mission, clock, finished)?;
            if let Some(note) = note {
                say(&format!("recovered: {note}"));
            }
            Ok(log)
        })
    }

    /// The run's MCAP file if asked for, and its telemetry trace beside its journal (made
    /// last: a simulated run that is resumed replays from the start, so its trace is
    /// written again; a real robot's continued run appends to it).
    pub fn recorder(
        &self,
        journal: &Journal,
        mission: &Mission,
        force: bool,
        on_robot: bool,
        made: &mut Provisional,
    ) -> Result<RunRecorder, SessionError> {
        let failed = |e: String| SessionError::Records(e);
        let mcap = match &self.mcap {
            Some(out) => Some(making(made, std::slice::from_ref(out), true, || {
                McapOut::create(out, &mission.field).map_err(|e| failed(e.to_string()))
            })?),
            None => None,
        };
        let trace = &self.trace;
        let telemetry = making(made, std::slice::from_ref(trace), !self.resume, || {
            match (self.resume, on_robot) {
                (true, true) => Telemetry::append(trace),
                (true, false) => Telemetry::create(trace, true),
                (false, _) => Telemetry::create(trace, force),
            }
            .map_err(|e| failed(e.to_string()))
        })?;
        let (started, clock) = match (on_robot, journal.started_utc()) {
            (false, Some(started)) => (started.to_string(), ClockKind::Simulated),
            (false, None) => (clock::now_utc(), ClockKind::Simulated),
            (true, _) => (clock::now_utc(), ClockKind::Utc),
        };
        Ok(RunRecorder::new(mission, &started, clock, telemetry, mcap))
    }
}

/// Makes `paths` with `make`, as the run's: those not there before even if `make` fails
/// half-way (an empty file left by a full disk), and with `replaces` those it replaced once
/// it succeeds (a resume's own files are kept: they hold the earlier run).
fn making<T>(
    made: &mut Provisional,
    paths: &[PathBuf],
    replaces: bool,
    make: impl FnOnce() -> Result<T, SessionError>,
) -> Result<T, SessionError> {
    for path in paths {
        made.making(path);
    }
    let value = make()?;
    if replaces {
        for path in paths.iter().filter(|p| std::fs::symlink_metadata(p).is_ok()) {
            made.made(path);
        }
    }
    Ok(value)
}
