//! What a fit reads of a run's journal: its header (the version, the timing the run planned
//! with, what drove it) and each phase line's pieces and time, interrupted phases counted
//! and left out. A journal this cannot use is refused by name, saying why and what to do:
//! another furrow's (another header version, or phases without pieces), not a journal, a
//! line that is not a phase a robot can drive.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use serde::Deserialize;

use super::Observed;
use crate::lines::{BoundedLines, MAX_LINE_BYTES, RawLine};
use crate::sim::journal::{Header, SIMULATOR, Timing, VehicleLine, is_vehicle};
use crate::timing::Piece;

/// What a fit reads of one journal.
#[derive(Debug, Clone, PartialEq)]
pub struct Journaled {
    /// What drove the run: [`SIMULATOR`] or the real robot's name.
    pub vehicle: String,
    /// The timing the run planned with (journals of before `furrow calibrate` have none).
    pub timing: Option<Timing>,
    /// Its clean phases, in order.
    pub phases: Vec<Observed>,
    /// Phases left out: interrupted (a pause, fault, skip, replan or detach in them, or a
    /// sample tried again).
    pub interrupted: usize,
}

/// Why journals cannot be calibrated from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrateError {
    #[error("{path}: cannot read it: {why}")]
    Read { path: String, why: String },
    #[error("{path} is not a furrow journal: {why}")]
    NotAJournal { path: String, why: String },
    #[error(
        "{path} was written by another furrow (journal version {version}; this furrow reads version 1); re-run the mission with this furrow and calibrate from its journal"
    )]
    OtherVersion { path: String, version: String },
    #[error(
        "{path} was written by a furrow before `furrow calibrate`: its phases do not say what the time model timed (no `pieces`); re-run the mission with this furrow (`furrow sim` or `furrow run`) and calibrate from the new journal"
    )]
    NoPieces { path: String },
    #[error("{path}: line {line} {why}")]
    BadLine { path: String, line: usize, why: String },
    #[error(
        "{first} was driven by {first_vehicle} and {other} by {other_vehicle}: calibrate one robot's journals at a time"
    )]
    OtherRobot { first: String, first_vehicle: String, other: String, other_vehicle: String },
    #[error(
        "the journals have {clean} clean phases; fitting the settings their phases inform needs at least {needed}: give more journals"
    )]
    TooFew { clean: usize, needed: usize },
    #[error("the fit did not converge ({why})")]
    NoFit { why: String },
}

/// A phase line, as much of it as a fit reads.
#[derive(Deserialize)]
struct PhaseLine {
    time_s: f64,
    #[serde(default)]
    pieces: Option<Vec<Piece>>,
    #[serde(default)]
    interrupted: bool,
}

/// The most pieces a phase has: a row switch around obstacles has a few dozen.
const MAX_PIECES: usize = 1000;

/// Reads the journal at `path` for a fit.
pub fn read_journal(path: &Path) -> Result<Journaled, CalibrateError> {
    let shown = path.display().to_string();
    let read = |e: std::io::Error| CalibrateError::Read { path: shown.clone(), why: e.to_string() };
    let file = File::open(path).map_err(read)?;
    let mut lines = BoundedLines::new(BufReader::new(file), MAX_LINE_BYTES);
    let not_a_journal =
        |why: &str| CalibrateError::NotAJournal { path: shown.clone(), why: why.into() };
    let first = match lines.next() {
        None => return Err(not_a_journal("it is empty")),
        Some(Err(e)) => return Err(read(e)),
        Some(Ok((_, RawLine::Line { bytes, .. }))) => bytes,
        Some(Ok((_, RawLine::TooLong))) => return Err(not_a_journal("its first line is 1 MiB")),
    };
    let header = header(&shown, &first)?;
    let mut journaled = Journaled {
        vehicle: header.vehicle.clone().unwrap_or_else(|| SIMULATOR.to_string()),
        timing: header.timing,
        phases: Vec::new(),
        interrupted: 0,
    };
    let mut robot_line = None;
    for entry in lines {
        let (line, raw) = entry.map_err(read)?;
        let bad = |why: String| CalibrateError::BadLine { path: shown.clone(), line, why };
        let bytes = match raw {
            RawLine::Line { terminated: false, .. } => break, // torn mid-write: never promised
            RawLine::Line { bytes, .. } => bytes,
            RawLine::TooLong => return Err(bad("is longer than 1 MiB".into())),
        };
        let text = String::from_utf8(bytes).map_err(|_| bad("is not UTF-8 text".into()))?;
        journaled.take(&text, &mut robot_line, &shown).map_err(|e| e.or_bad(bad))?;
    }
    // A real robot's journal names it in its vehicle line (and, from this furrow on, in its
    // header too).
    if let Some(robot) = robot_line {
        journaled.vehicle = robot;
    }
    Ok(journaled)
}

/// Why a line cannot be read: the line's own fault (said of it), or the journal's.
enum LineError {
    Bad(String),
    Journal(CalibrateError),
}

impl LineError {
    fn or_bad(self, bad: impl FnOnce(String) -> CalibrateError) -> CalibrateError {
        match self {
            LineError::Bad(why) => bad(why),
            LineError::Journal(e) => e,
        }
    }
}

impl Journaled {
    /// Takes one line after the header: a vehicle line names the robot (the first one,
    /// into `robot_line`), a phase line is a clean phase or an interrupted one; the others
    /// a fit does not read.
    fn take(
        &mut self,
        text: &str,
        robot_line: &mut Option<String>,
        path: &str,
    ) -> Result<(), LineError> {
        if is_vehicle(text) {
            let v: VehicleLine = serde_json::from_str(text)
                .map_err(|_| LineError::Bad("is not a vehicle line".into()))?;
            robot_line.get_or_insert(v.robot);
        } else if text.starts_with("{\"kind\":\"phase\"") {
            let phase: PhaseLine = serde_json::from_str(text)
                .map_err(|e| LineError::Bad(format!("is not a phase line: {e}")))?;
            let Some(pieces) = phase.pieces else {
                return Err(LineError::Journal(CalibrateError::NoPieces { path: path.into() }));
            };
            check_phase(phase.time_s, &pieces).map_err(LineError::Bad)?;
            if phase.interrupted {
                self.interrupted += 1;
            } else {
                self.phases.push(Observed { pieces, time_s: phase.time_s });
            }
        }
        Ok(())
    }
}

/// The header of a journal whose first line is `first`, checked for a fit: this furrow's
/// version, and timing settings that are numbers a robot can have.
fn header(path: &str, first: &[u8]) -> Result<Header, CalibrateError> {
    let not_a_journal =
        |why: &str| CalibrateError::NotAJournal { path: path.into(), why: why.into() };
    let value: serde_json::Value = serde_json::from_slice(first)
        .map_err(|_| not_a_journal("its first line is not a journal header"))?;
    if value.get("kind").and_then(|k| k.as_str()) != Some("header") {
        return Err(not_a_journal("its first line is not a journal header"));
    }
    match value.get("version") {
        Some(v) if v.as_u64() == Some(1) => {}
        Some(v) => {
            let version =
                v.to_string().chars().take(40).collect::<String>().escape_debug().to_string();
            return Err(CalibrateError::OtherVersion { path: path.into(), version });
        }
        None => return Err(not_a_journal("its header has no version")),
    }
    let header: Header = serde_json::from_value(value)
        .map_err(|e| not_a_journal(&format!("its header is not furrow's ({e})")))?;
    if let Some(t) = &header.timing {
        let all = [t.speed_mps, t.reverse_speed_mps, t.accel_mps2, t.yaw_rate_dps, t.dwell_s];
        if !all.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(not_a_journal("its header's timing settings are not all positive numbers"));
        }
    }
    Ok(header)
}

/// Whether a phase line's time and pieces are a phase a robot can drive.
fn check_phase(time_s: f64, pieces: &[Piece]) -> Result<(), String> {
    if !(time_s.is_finite() && (0.0..=1e6).contains(&time_s)) {
        return Err(format!("gives the phase a time of {time_s} s; a phase takes 0 to 10^6 s"));
    }
    if pieces.is_empty() || pieces.len() > MAX_PIECES {
        return Err(format!("has {} pieces; a phase has 1 to {MAX_PIECES}", pieces.len()));
    }
    for piece in pieces {
        let fine = match *piece {
            Piece::Lane { lane_m: m, .. } | Piece::Line { line_m: m, .. } => {
                m.is_finite() && (0.0..=1e4).contains(&m)
            }
            Piece::Turn { turn_deg } => turn_deg.is_finite() && turn_deg.abs() <= 360.0,
            Piece::Dwell { dwell_s } => dwell_s.is_finite() && (0.0..=1e5).contains(&dwell_s),
        };
        if !fine {
            return Err(format!("has the piece {piece:?}, which no robot drives"));
        }
    }
    Ok(())
}

/// Refuses journals of two vehicles: `journals` are `(path, journal)`.
pub fn same_vehicle(journals: &[(String, Journaled)]) -> Result<(), CalibrateError> {
    let Some((first, one)) = journals.first() else { return Ok(()) };
    for (other, j) in &journals[1..] {
        if j.vehicle != one.vehicle {
            let shown = |v: &str| {
                if v == SIMULATOR {
                    "the simulator".to_string()
                } else {
                    format!("the robot `{}`", v.escape_debug())
                }
            };
            return Err(CalibrateError::OtherRobot {
                first: first.clone(),
                first_vehicle: shown(&one.vehicle),
                other: other.clone(),
                other_vehicle: shown(&j.vehicle),
            });
        }
    }
    Ok(())
}
