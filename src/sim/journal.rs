//! The run journal: every completed phase and sample appended as a JSON line, flushed, and
//! synced to disk at each completed sample, so that a killed run loses at most the phase in
//! progress.
//!
//! Resuming replays the simulation from the start (it is deterministic for a seed, and runs
//! hundreds of times faster than real time) and checks every replayed line against the
//! journal before appending anything new. So a resumed run gives exactly the results of an
//! uninterrupted one, and a journal of another mission, a changed mission or another seed
//! is refused with the first line that differs, never mixed in.

use std::fs::{File, OpenOptions};
use std::io::{BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::sample_log::{SampleLog, SampleLogError};
use super::{
    Directive, Event, LinkState, PhaseReport, Recorder, ReplanReport, SampleReport, Status,
};
use crate::lines::{BoundedLines, MAX_LINE_BYTES, RawLine};

mod compat;
mod header;
mod robot;
pub use header::{Header, SIMULATOR, Timing};
pub use robot::{Alignment, Continued, VehicleLine, is_vehicle};

/// The header of the journal at `path` (for a command that reads a run's records without
/// resuming it).
pub fn read_header(path: &Path) -> Result<Header, JournalError> {
    let file = File::open(path).map_err(io(path))?;
    let not_a_journal =
        |why: &str| JournalError::NotAJournal { path: path.display().to_string(), why: why.into() };
    let first = BoundedLines::new(BufReader::new(file), MAX_LINE_BYTES).next();
    let bytes = match first {
        Some(Ok((_, RawLine::Line { bytes, .. }))) => bytes,
        Some(Err(e)) => return Err(io(path)(e)),
        _ => return Err(not_a_journal("its first line is not a journal header")),
    };
    let header: Header = serde_json::from_slice(&bytes)
        .map_err(|_| not_a_journal("its first line is not a journal header"))?;
    if header.kind != "header" || header.version != 1 {
        return Err(not_a_journal("its header is of another version"));
    }
    Ok(header)
}

/// A path as its canonical absolute form where it exists, else as given.
fn canonical(path: &Path) -> String {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string()
}

/// One journal line after the header.
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
enum Line<'a> {
    Phase(&'a PhaseReport),
    Sample(&'a SampleReport),
    Operator(OperatorLine),
    /// A failed attempt at a sample, tried again (the mission's `on_sample_failure`).
    Attempt {
        time_s: f64,
        visit: usize,
        sample: usize,
        attempt: u32,
        of: u32,
        why: &'a str,
    },
    Replan {
        time_s: f64,
        #[serde(flatten)]
        replan: &'a ReplanReport,
    },
    /// A vehicle fault (a real robot's): the robot was stopped and the run paused.
    Fault {
        tick: u64,
        time_s: f64,
        why: &'a str,
        /// The link and localisation at the fault: rate, round trip, the estimate's age.
        #[serde(skip_serializing_if = "Option::is_none")]
        link: Option<&'a LinkState>,
    },
}

/// An operator's directive as the journal holds it: the tick it was taken at, so a replay
/// takes it at the same point of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OperatorLine {
    pub tick: u64,
    pub time_s: f64,
    /// Taken while paused.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub held: bool,
    #[serde(flatten)]
    pub directive: Directive,
}

/// The JSON line of an event, as the journal holds it.
pub fn line(event: &Event) -> String {
    let line = match event {
        Event::PhaseDone { phase, .. } => Line::Phase(phase),
        Event::SampleDone { sample, .. } => Line::Sample(sample),
        Event::Operator { tick, time_s, held, directive } => Line::Operator(OperatorLine {
            tick: *tick,
            time_s: *time_s,
            held: *held,
            directive: *directive,
        }),
        Event::SampleAttempt { time_s, visit, sample, attempt, of, why, .. } => Line::Attempt {
            time_s: *time_s,
            visit: *visit,
            sample: *sample,
            attempt: *attempt,
            of: *of,
            why,
        },
        Event::Replanned { time_s, replan } => Line::Replan { time_s: *time_s, replan },
        Event::Fault { tick, time_s, why, link } => {
            Line::Fault { tick: *tick, time_s: *time_s, why, link: link.as_ref() }
        }
    };
    serde_json::to_string(&line).unwrap_or_default()
}

/// The operator line a journal line holds, if it is one.
fn operator(line: &str) -> Option<OperatorLine> {
    line.starts_with("{\"kind\":\"operator\"").then(|| serde_json::from_str(line).ok()).flatten()
}

/// A detach line records where a process left the run; it is not part of the run itself,
/// so a replay (which goes on past it) does not reproduce it.
fn is_detach(line: &str) -> bool {
    operator(line).is_some_and(|o| matches!(o.directive, Directive::Detach { .. }))
}

/// A journal's complete lines (each with its offset) once its header is checked against
/// `header`, where they end, and whether a torn last line was left out.
struct Read {
    /// The journal's header.
    found: Header,
    lines: Vec<(u64, String)>,
    offset: u64,
    torn: bool,
}

/// Reads the journal at `path` for `header`'s run; changes nothing.
fn read(path: &Path, header: &Header) -> Result<Read, JournalError> {
    let file = File::open(path).map_err(io(path))?;
    let name = || path.display().to_string();
    let mut lines: Vec<(u64, String)> = Vec::new();
    let mut offset = 0u64;
    let mut torn = false;
    for entry in BoundedLines::new(BufReader::new(file), MAX_LINE_BYTES) {
        let (line_no, raw) = entry.map_err(io(path))?;
        let corrupt =
            |why: &str| JournalError::Corrupt { path: name(), line: line_no, why: why.into() };
        let (bytes, terminated) = match raw {
            RawLine::Line { bytes, terminated } => (bytes, terminated),
            RawLine::TooLong => return Err(corrupt("it is longer than 1 MiB")),
        };
        if !terminated {
            // Cut off mid-write (even if what was written happens to parse): never
            // synced, so never promised; the replay writes it again.
            torn = true;
            break;
        }
        let text = String::from_utf8(bytes).map_err(|_| corrupt("it is not UTF-8 text"))?;
        if serde_json::from_str::<serde_json::Value>(&text).is_err() {
            return Err(corrupt("it is not a JSON line"));
        }
        offset += text.len() as u64 + 1;
        lines.push((offset - text.len() as u64 - 1, text));
    }
    let not_a_journal = |why: &str| JournalError::NotAJournal { path: name(), why: why.into() };
    let why = if torn { "its first line is not a journal header" } else { "it is empty" };
    let (_, first) = lines.first().ok_or_else(|| not_a_journal(why))?;
    let found: Header = serde_json::from_str(first)
        .map_err(|_| not_a_journal("its first line is not a journal header"))?;
    if found.kind != "header" || found.version != 1 {
        return Err(not_a_journal("its header is of another version"));
    }
    if !found.same_run(header) {
        return Err(JournalError::OtherRun {
            path: name(),
            what: found.summary(),
            expected: header.summary(),
        });
    }
    Ok(Read { found, lines, offset, torn })
}

#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path} already exists; resume it with --resume {path}, or choose another --journal")]
    Exists { path: String },
    #[error("{path} is not a furrow journal: {why}")]
    NotAJournal { path: String, why: String },
    #[error("{path} belongs to {what}, not to this run ({expected}); start a new journal")]
    OtherRun { path: String, what: String, expected: String },
    #[error(
        "{path} records a run planned with other timing settings ({differences}); resume it with the robot file it ran with (--robot ROBOT_FILE), or start a new journal"
    )]
    OtherTiming { path: String, differences: String },
    #[error(
        "{path}: line {line} is damaged ({why}); a journal is only ever cut at its last line, so this one was changed after it was written. Nothing was changed: restore the journal from a copy, or start a new run with another --journal"
    )]
    Corrupt { path: String, line: usize, why: String },
    #[error(
        "{path}: line {line} differs from the replayed run, so the journal does not belong to this mission and seed; start a new journal"
    )]
    Diverged { path: String, line: usize },
    #[error(
        "{path} records a run on the real robot {robot}, which cannot be replayed; continue it on the robot with --vehicle ROBOT_FILE"
    )]
    OnRobot { path: String, robot: String },
    #[error(
        "{path} records a run on the simulator; resume it without --vehicle (a real robot continues only its own runs)"
    )]
    NotOnRobot { path: String },
    #[error(transparent)]
    Samples(#[from] SampleLogError),
    #[error("{why}")]
    Recorder { why: String },
}

impl JournalError {
    /// Whether a record could not be written (the journal, the sample log or a recorder's
    /// file: a full disk, a file gone), so the run can go on from its journal once it can be.
    pub fn is_write(&self) -> bool {
        matches!(
            self,
            JournalError::Io { .. }
                | JournalError::Samples(SampleLogError::Io { .. })
                | JournalError::Recorder { .. }
        )
    }
}

/// An open journal, appending.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
    /// Lines recorded by an earlier run, still to be matched by the replay.
    expected: std::collections::VecDeque<String>,
    /// Line number of the next expected line (for errors).
    next_line: usize,
    diverged: Option<usize>,
    /// Where a resumed journal is cut back to before its first new line.
    truncate_at: Option<u64>,
    /// The header, as the journal holds it.
    header: Header,
    /// The run's sample log, written after each sample's journal line.
    samples: Option<SampleLog>,
    /// Samples finished by the runs a real robot's journal continues (not replayed).
    continued_samples: usize,
    /// What else records the run (its telemetry, an MCAP file).
    recorders: Vec<Box<dyn Recorder>>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> JournalError + '_ {
    move |source| JournalError::Io { path: path.display().to_string(), source }
}

impl Journal {
    /// Starts a new journal; refuses to overwrite one.
    pub fn create(path: &Path, header: &Header) -> Result<Journal, JournalError> {
        let file = OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                JournalError::Exists { path: path.display().to_string() }
            } else {
                io(path)(e)
            }
        })?;
        let mut journal = Journal {
            path: path.to_path_buf(),
            file,
            expected: Default::default(),
            next_line: 2,
            diverged: None,
            truncate_at: None,
            header: header.clone(),
            samples: None,
            continued_samples: 0,
            recorders: Vec::new(),
        };
        let text = serde_json::to_string(header).unwrap_or_default();
        if let Err(e) = journal.write(&text, true) {
            // A journal without its header (a full disk) would block the next run and could
            // not be resumed: it is removed.
            let _ = std::fs::remove_file(path);
            return Err(e);
        }
        Ok(journal)
    }

    /// Opens a journal to resume it. Returns the journal and a note about any recovery made
    /// (a torn last line, or phases of an unfinished sample, which the replay writes again).
    ///
    /// Nothing is written to the file until the replay has matched every line it keeps: a
    /// refused resume (another run's journal, a damaged line, a replay that diverges) leaves
    /// the journal byte for byte as it was. Only the last line may be torn (our writer ends
    /// every line with a newline, so a line without one was cut off mid-write); any other line
    /// that is not a journal line is refused, naming it, never silently dropped with all after it.
    pub fn resume(path: &Path, header: &Header) -> Result<(Journal, Option<String>), JournalError> {
        let Read { found, lines, offset, torn } = read(path, header)?;
        // Replayed with other settings, the run would not be the one journaled.
        if let (Some(was), Some(now)) = (&found.timing, &header.timing)
            && was != now
        {
            let path = path.display().to_string();
            return Err(JournalError::OtherTiming { path, differences: was.differences(now) });
        }
        if let Some((_, line)) = lines.iter().find(|(_, l)| robot::is_vehicle(l)) {
            let robot = serde_json::from_str::<serde_json::Value>(line)
                .ok()
                .and_then(|v| v["robot"].as_str().map(|r| r.escape_debug().to_string()))
                .unwrap_or_default();
            return Err(JournalError::OnRobot { path: path.display().to_string(), robot });
        }
        // Keep everything up to the last completed sample or operator line (both synced);
        // the rest is replayed.
        let last_sample = lines.iter().rposition(|(_, l)| {
            l.starts_with("{\"kind\":\"sample\"") || l.starts_with("{\"kind\":\"operator\"")
        });
        let keep = last_sample.map_or(1, |i| i + 1);
        let dropped = lines.len() - keep;
        let end = lines.get(keep).map_or(offset, |(o, _)| *o);
        let file = OpenOptions::new().read(true).write(true).open(path).map_err(io(path))?;
        let note = match (torn, dropped) {
            (false, 0) => None,
            (true, 0) => Some("the last line was cut off mid-write; it was dropped".to_string()),
            (torn, n) => Some(format!(
                "{}{n} phase line{} of the unfinished sample were dropped and will be run again",
                if torn { "a cut-off last line and " } else { "" },
                if n == 1 { "" } else { "s" }
            )),
        };
        let expected = lines[1..keep].iter().map(|(_, l)| l.clone()).collect();
        let journal = Journal {
            path: path.to_path_buf(),
            file,
            expected,
            next_line: 2,
            diverged: None,
            truncate_at: Some(end),
            header: serde_json::from_str(&lines[0].1).unwrap_or_else(|_| header.clone()),
            samples: None,
            continued_samples: 0,
            recorders: Vec::new(),
        };
        Ok((journal, note))
    }

    /// Whether lines of the earlier run are still to be matched by the replay.
    pub fn replaying(&self) -> bool {
        self.expected.iter().any(|l| !is_detach(l))
    }

    /// The operator's directives of the earlier run, in order, for the replay to take at
    /// the same ticks (detaches left out: the replay goes on past them).
    pub fn script(&self) -> Vec<OperatorLine> {
        self.expected
            .iter()
            .filter_map(|l| operator(l))
            .filter(|o| !matches!(o.directive, Directive::Detach { .. }))
            .collect()
    }

    /// Records an event: checks it against the earlier run while replaying, appends it after.
    /// Returns whether the event is new (not a replay).
    pub fn record(&mut self, event: &Event) -> Result<bool, JournalError> {
        let text = line(event);
        if self.diverged.is_some() {
            return Ok(false);
        }
        while self.expected.front().is_some_and(|l| is_detach(l)) {
            self.expected.pop_front();
            self.next_line += 1;
        }
        if let Some(expected) = self.expected.pop_front() {
            if !compat::same_line(&expected, &text) {
                self.diverged = Some(self.next_line);
            } else {
                self.log_sample(event)?;
            }
            self.next_line += 1;
            return Ok(false);
        }
        let flush = matches!(
            event,
            Event::SampleDone { .. } | Event::Operator { .. } | Event::Fault { .. }
        );
        self.write(&text, flush)?;
        self.next_line += 1;
        self.log_sample(event)?;
        Ok(true)
    }

    /// The sample log's row of a finished sample, after its journal line: new, or one a
    /// replay finds missing (the log holds each visit once).
    fn log_sample(&mut self, event: &Event) -> Result<(), JournalError> {
        if let (Some(log), Event::SampleDone { time_s, visit, sample, taking }) =
            (&mut self.samples, event)
        {
            log.record(*visit, sample, taking, *time_s)?;
        }
        Ok(())
    }

    /// Has `recorder` see the run from here on: every event ([`Journal::observe`]) and
    /// every tick ([`Journal::tick`]).
    pub fn attach(&mut self, recorder: Box<dyn Recorder>) {
        self.recorders.push(recorder);
    }

    /// Shows the recorders an event, with the run's status.
    pub fn observe(&mut self, event: &Event, status: &Status<'_>) -> Result<(), JournalError> {
        for r in &mut self.recorders {
            r.event(event, status).map_err(|why| JournalError::Recorder { why })?;
        }
        Ok(())
    }

    /// Shows the recorders a tick.
    pub fn tick(&mut self, status: &Status<'_>) -> Result<(), JournalError> {
        for r in &mut self.recorders {
            r.tick(status).map_err(|why| JournalError::Recorder { why })?;
        }
        Ok(())
    }

    /// The run is over or left: the recorders complete their files.
    pub fn finish_recording(&mut self) -> Result<(), JournalError> {
        for mut r in std::mem::take(&mut self.recorders) {
            r.finish().map_err(|why| JournalError::Recorder { why })?;
        }
        Ok(())
    }

    /// Keeps `log` as this run's sample log from here on.
    pub fn keep_samples(&mut self, log: SampleLog) {
        self.samples = Some(log);
    }

    /// The samples the journal holds as finished (for a resumed run, those the replay will
    /// match): its sample log keeps as many rows.
    pub fn samples_finished(&self) -> usize {
        let kept = self.expected.iter().filter(|l| l.starts_with("{\"kind\":\"sample\"")).count();
        kept + self.continued_samples
    }

    /// When the run began, as the journal's header says.
    pub fn started_utc(&self) -> Option<&str> {
        self.header.started_utc.as_deref()
    }

    /// The divergence found while replaying, if any.
    pub fn check(&self) -> Result<(), JournalError> {
        match self.diverged {
            Some(line) => {
                Err(JournalError::Diverged { path: self.path.display().to_string(), line })
            }
            None => Ok(()),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, text: &str, sync: bool) -> Result<(), JournalError> {
        // A resumed journal is cut back to what the replay matched only now, when the replay
        // has accepted all of it and the run goes on.
        if let Some(end) = self.truncate_at.take() {
            self.file.set_len(end).map_err(io(&self.path))?;
            self.file.seek(SeekFrom::End(0)).map_err(io(&self.path))?;
        }
        self.file.write_all(text.as_bytes()).map_err(io(&self.path))?;
        self.file.write_all(b"\n").map_err(io(&self.path))?;
        self.file.flush().map_err(io(&self.path))?;
        if sync {
            self.file.sync_data().map_err(io(&self.path))?;
        }
        Ok(())
    }
}
