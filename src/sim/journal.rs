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
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{Directive, Event, PhaseReport, ReplanReport, SampleReport};

/// The first line of a journal: what run it belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub kind: String,
    pub version: u32,
    pub mission: String,
    pub mission_file: String,
    /// SHA-256 of the mission file's text.
    pub mission_sha256: String,
    pub seed: u64,
}

impl Header {
    pub fn new(mission: &str, mission_file: &Path, text: &str, seed: u64) -> Header {
        Header {
            kind: "header".into(),
            version: 1,
            mission: mission.to_string(),
            mission_file: mission_file.display().to_string(),
            mission_sha256: format!("{:x}", Sha256::digest(text.as_bytes())),
            seed,
        }
    }
}

/// One journal line after the header.
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
enum Line<'a> {
    Phase(&'a PhaseReport),
    Sample(&'a SampleReport),
    Operator(OperatorLine),
    Replan {
        time_s: f64,
        #[serde(flatten)]
        replan: &'a ReplanReport,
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
        Event::Replanned { time_s, replan } => Line::Replan { time_s: *time_s, replan },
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
        "{path}: line {line} differs from the replayed run, so the journal does not belong to this mission and seed; start a new journal"
    )]
    Diverged { path: String, line: usize },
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
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> JournalError + '_ {
    move |source| JournalError::Io { path: path.display().to_string(), source }
}

/// A free journal path beside the mission: `NAME.journal.jsonl`, or `NAME.journal.2.jsonl`
/// and so on, so an earlier run's journal is never overwritten.
pub fn default_path(mission_file: &Path) -> PathBuf {
    let stem = mission_file.file_stem().and_then(|s| s.to_str()).unwrap_or("mission");
    let dir = mission_file.parent().unwrap_or(Path::new(""));
    let mut n = 1;
    loop {
        let name = if n == 1 {
            format!("{stem}.journal.jsonl")
        } else {
            format!("{stem}.journal.{n}.jsonl")
        };
        let path = dir.join(name);
        if !path.exists() {
            return path;
        }
        n += 1;
    }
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
        };
        let text = serde_json::to_string(header).unwrap_or_default();
        journal.write(&text, true)?;
        Ok(journal)
    }

    /// Opens a journal to resume it. Returns the journal and a note about any recovery made
    /// (a torn last line, or phases of an unfinished sample, which the replay writes again).
    pub fn resume(path: &Path, header: &Header) -> Result<(Journal, Option<String>), JournalError> {
        let file = File::open(path).map_err(io(path))?;
        let mut lines: Vec<(u64, String)> = Vec::new();
        let mut offset = 0u64;
        let mut torn = false;
        for raw in BufReader::new(file).split(b'\n') {
            let raw = raw.map_err(io(path))?;
            let complete = serde_json::from_slice::<serde_json::Value>(&raw).is_ok();
            if !complete {
                torn = true;
                break;
            }
            lines.push((offset, String::from_utf8_lossy(&raw).into_owned()));
            offset += raw.len() as u64 + 1;
        }
        let not_a_journal = |why: &str| JournalError::NotAJournal {
            path: path.display().to_string(),
            why: why.into(),
        };
        let why = if torn { "its first line is not a journal header" } else { "it is empty" };
        let (_, first) = lines.first().ok_or_else(|| not_a_journal(why))?;
        let found: Header = serde_json::from_str(first)
            .map_err(|_| not_a_journal("its first line is not a journal header"))?;
        if found.kind != "header" || found.version != 1 {
            return Err(not_a_journal("its header is of another version"));
        }
        if found != *header {
            let what = format!(
                "mission {} ({}, sha256 {}..., seed {})",
                found.mission,
                found.mission_file,
                &found.mission_sha256[..12.min(found.mission_sha256.len())],
                found.seed
            );
            let expected = format!(
                "mission {} ({}, sha256 {}..., seed {})",
                header.mission,
                header.mission_file,
                &header.mission_sha256[..12],
                header.seed
            );
            return Err(JournalError::OtherRun {
                path: path.display().to_string(),
                what,
                expected,
            });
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
        file.set_len(end).map_err(io(path))?;
        let mut file = file;
        file.seek(SeekFrom::End(0)).map_err(io(path))?;
        file.sync_all().map_err(io(path))?;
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
        Ok((
            Journal { path: path.to_path_buf(), file, expected, next_line: 2, diverged: None },
            note,
        ))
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
            if expected != text {
                self.diverged = Some(self.next_line);
            }
            self.next_line += 1;
            return Ok(false);
        }
        self.write(&text, matches!(event, Event::SampleDone { .. } | Event::Operator { .. }))?;
        self.next_line += 1;
        Ok(true)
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
        self.file.write_all(text.as_bytes()).map_err(io(&self.path))?;
        self.file.write_all(b"\n").map_err(io(&self.path))?;
        self.file.flush().map_err(io(&self.path))?;
        if sync {
            self.file.sync_data().map_err(io(&self.path))?;
        }
        Ok(())
    }
}
