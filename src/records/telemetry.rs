//! The telemetry trace: a run as it happened, one JSON line per record, beside its journal
//! (`runs/NAME.telemetry.jsonl`). The journal is made for resuming and holds no pose; this
//! holds the robot's pose and command at every control period, the planned path at the start
//! and after each replan, and every event with its time and words, so a real run's record
//! never depends on replaying a simulation. `furrow export` makes an MCAP file of it.
//!
//! A simulated run that is resumed replays from its start, and its trace is written again
//! from the start; a real robot's continued run appends a new segment. Lines are buffered and
//! written at each event and every few seconds of the run, so a kill loses at most those
//! seconds; a line cut mid-write is dropped when the trace is read.

use std::fs::{File, OpenOptions};
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::lines::{BoundedLines, MAX_LINE_BYTES, RawLine};
use crate::sim::clock::ClockKind;

/// One line of the trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Record {
    /// A run (or a robot's continued run) begins: its clock, from which every `time_s`
    /// after counts.
    Segment(Segment),
    /// The robot at one control period.
    Pose(Pose),
    /// The path planned from here (the field frame), at the start and after each replan,
    /// with what the plan says in words.
    Plan { time_s: f64, planner: String, text: String, path: Vec<[f64; 2]> },
    /// An event: its words as the log shows them, how it matters, and its journal line.
    Event { time_s: f64, level: Level, text: String, line: serde_json::Value },
}

/// A run's clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub mission: String,
    /// RFC 3339, UTC.
    pub started_utc: String,
    /// `simulated` or `utc` (a real robot's, the computer's clock).
    pub clock: ClockKind,
}

/// The robot's pose (field frame), its command and its errors at one control period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub tick: u64,
    pub time_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    pub speed_mps: f64,
    pub yaw_rate_rps: f64,
    pub cross_track_m: f64,
    pub heading_error_rad: f64,
}

/// How an event matters, as Foxglove's log levels say it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    Info,
    Warning,
    Error,
}

impl Level {
    /// The `foxglove.Log` level.
    pub fn foxglove(self) -> u8 {
        match self {
            Level::Info => 2,
            Level::Warning => 3,
            Level::Error => 4,
        }
    }
}

impl Pose {
    /// The pose rounded as the trace keeps it (0.1 mm, 1e-5 rad): no float noise in a file
    /// read by people and tools.
    pub fn rounded(self) -> Pose {
        let r = |v: f64, s: f64| (v * s).round() / s;
        Pose {
            tick: self.tick,
            time_s: r(self.time_s, 1e3),
            x_m: r(self.x_m, 1e4),
            y_m: r(self.y_m, 1e4),
            yaw_rad: r(self.yaw_rad, 1e5),
            speed_mps: r(self.speed_mps, 1e4),
            yaw_rate_rps: r(self.yaw_rate_rps, 1e5),
            cross_track_m: r(self.cross_track_m, 1e4),
            heading_error_rad: r(self.heading_error_rad, 1e5),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path} already exists; remove it, or replace it with --force")]
    Exists { path: String },
    #[error("{path}: line {line} is not a telemetry record ({why})")]
    Corrupt { path: String, line: usize, why: String },
}

/// The trace beside a journal: `runs/NAME.journal.jsonl` traces into
/// `runs/NAME.telemetry.jsonl`.
pub fn beside(journal: &Path) -> PathBuf {
    crate::sim::run_paths::beside(journal, "telemetry", "jsonl")
}

/// Pose lines between writes: five seconds of a run at the control rate.
const FLUSH_EVERY: usize = 50;

/// A trace being written.
#[derive(Debug)]
pub struct Telemetry {
    path: PathBuf,
    out: BufWriter<File>,
    unflushed: usize,
}

impl Telemetry {
    /// A new trace at `path` (one there is replaced only with `replace`: a simulated run's
    /// resume writes its trace again from the start).
    pub fn create(path: &Path, replace: bool) -> Result<Telemetry, TelemetryError> {
        let mut options = OpenOptions::new();
        options.write(true);
        match replace {
            true => options.create(true).truncate(true),
            false => options.create_new(true),
        };
        let file = options.open(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => {
                TelemetryError::Exists { path: path.display().to_string() }
            }
            _ => io(path)(e),
        })?;
        Ok(Telemetry { path: path.to_path_buf(), out: BufWriter::new(file), unflushed: 0 })
    }

    /// The trace at `path` continued (a real robot's continued run), or begun if missing.
    pub fn append(path: &Path) -> Result<Telemetry, TelemetryError> {
        let file = OpenOptions::new().create(true).append(true).open(path).map_err(io(path))?;
        Ok(Telemetry { path: path.to_path_buf(), out: BufWriter::new(file), unflushed: 0 })
    }

    /// Writes `record`: events at once, poses every few seconds of the run.
    pub fn write(&mut self, record: &Record) -> Result<(), TelemetryError> {
        let io = io(&self.path);
        serde_json::to_writer(&mut self.out, record).map_err(|e| io(e.into()))?;
        self.out.write_all(b"\n").map_err(&io)?;
        self.unflushed += 1;
        if !matches!(record, Record::Pose(_)) || self.unflushed >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), TelemetryError> {
        self.unflushed = 0;
        self.out.flush().map_err(io(&self.path))
    }
}

/// Every record of the trace at `path`. A last line cut mid-write is left out; any other
/// line that is not a record is an error naming it.
pub fn read(path: &Path) -> Result<Vec<Record>, TelemetryError> {
    let file = File::open(path).map_err(io(path))?;
    let mut records = Vec::new();
    let lines = BoundedLines::new(BufReader::new(file), MAX_LINE_BYTES);
    let corrupt = |line: usize, why: String| TelemetryError::Corrupt {
        path: path.display().to_string(),
        line,
        why,
    };
    for entry in lines {
        let (line, raw) = entry.map_err(io(path))?;
        let bytes = match raw {
            RawLine::Line { terminated: false, .. } => break,
            RawLine::Line { bytes, .. } => bytes,
            RawLine::TooLong => return Err(corrupt(line, "it is longer than 1 MiB".into())),
        };
        records.push(serde_json::from_slice(&bytes).map_err(|e| corrupt(line, e.to_string()))?);
    }
    Ok(records)
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> TelemetryError + use<> {
    let path = path.display().to_string();
    move |source| TelemetryError::Io { path: path.clone(), source }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_reads_back_without_its_torn_last_line() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("t.jsonl");
        let mut t = Telemetry::create(&path, false).expect("created");
        let segment = Segment {
            mission: "m".into(),
            started_utc: "2026-06-01T12:00:00Z".into(),
            clock: ClockKind::Simulated,
        };
        let pose = Pose {
            tick: 1,
            time_s: 0.1,
            x_m: 1.23456789,
            y_m: 2.0,
            yaw_rad: 1.2345678,
            speed_mps: 0.5,
            yaw_rate_rps: 0.0,
            cross_track_m: 0.01,
            heading_error_rad: 0.002,
        }
        .rounded();
        t.write(&Record::Segment(segment.clone())).expect("written");
        t.write(&Record::Pose(pose)).expect("written");
        t.flush().expect("flushed");
        assert!(matches!(Telemetry::create(&path, false), Err(TelemetryError::Exists { .. })));
        let mut text = std::fs::read_to_string(&path).expect("read");
        text.push_str("{\"kind\":\"pose\",\"tick\":2,");
        std::fs::write(&path, &text).expect("torn");
        let records = read(&path).expect("read");
        assert_eq!(records, vec![Record::Segment(segment), Record::Pose(pose)]);
        assert_eq!(pose.x_m, 1.2346);
        std::fs::write(&path, text.replace("\"tick\":1", "\"tick\":\"one\"")).expect("edited");
        assert!(matches!(read(&path), Err(TelemetryError::Corrupt { line: 2, .. })));
    }
}
