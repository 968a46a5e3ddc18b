//! The sample log: the lab's record of a run. One CSV row per sample in the order taken (the
//! visit number is the bag's number), appended and synced as each sample finishes, and the
//! same rows as GeoJSON points (WGS84) beside it for a geo-referenced field, rewritten
//! atomically after each row.
//!
//! A resumed run continues the same log: the rows its journal vouches for are kept, any
//! beyond are cut, and the replay writes the rows a killed run did not get to (each row is
//! written after its journal line, so the log is never ahead of the journal). Like the
//! journal, nothing is cut until the run writes its first new row.
//!
//! Times: a real robot's samples carry the UTC time they were taken; a simulated run's carry
//! the simulated clock from the run's start (its journal's `started_utc`), and the `clock`
//! column says `simulated`.

use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};
use time::OffsetDateTime;

use super::clock::{Clock, ClockKind, utc_millis};
pub use super::run_paths::LogPaths;
use super::{SampleReport, SampleStatus, Taking};
use crate::field::Field;
use crate::mission::Mission;
use crate::robot::FieldPose;

/// One sample as the log holds it (the CSV's columns, in order). Positions are in the field
/// frame, in metres; a value that does not apply (no stop for a sample never reached, no
/// lat/lon without a geo-reference) is empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// 1.. in the order taken: the bag's number.
    pub visit: usize,
    /// The mission's label, or `sample-N` from its place in the mission (stable across runs).
    pub label: String,
    /// The sample's place in the mission, from 1.
    pub mission_index: usize,
    pub row: u32,
    pub y_m: f64,
    /// The sample's position in WGS84: as the mission gave it by GPS, else the row at
    /// `y_m`.
    pub lat: Option<f64>,
    pub lon: Option<f64>,
    /// The stop its trip planned: the lane, the way the robot faces, the lane's centre at y.
    pub lane: Option<u32>,
    pub heading: Option<String>,
    pub planned_x_m: Option<f64>,
    pub planned_y_m: Option<f64>,
    /// Where the robot stood at its last attempt.
    pub stop_x_m: Option<f64>,
    pub stop_y_m: Option<f64>,
    pub stop_yaw_deg: Option<f64>,
    /// The stop's distance from the planned stop, along the lane and across it.
    pub stop_error_m: Option<f64>,
    pub y_error_m: Option<f64>,
    pub lateral_error_m: Option<f64>,
    /// The side of the robot the sample's row was on at the stop (`left` for the arm).
    pub arm_side: Option<String>,
    /// When the sample finished (RFC 3339, UTC); `clock` says which clock.
    pub time_utc: String,
    /// `utc` (a real robot: the computer's clock) or `simulated` (the run's start plus the
    /// simulated time).
    pub clock: ClockKind,
    /// Seconds since the run began, on the run's clock.
    pub run_time_s: f64,
    /// `ok`, `failed` or `skipped`, and why for the last two.
    pub status: String,
    pub why: String,
    /// Attempts at the stop (0: never reached; over 1: retried, `on_sample_failure`).
    pub attempts: u32,
    /// The mission and the field, by name, for the lab to merge logs on (empty in the rows
    /// of a log an older furrow began).
    #[serde(default)]
    pub mission: String,
    #[serde(default)]
    pub field: String,
    /// Where the robot stood, in WGS84, and the way it faced as a compass bearing (degrees
    /// clockwise from true north), where the field is geo-referenced.
    #[serde(default)]
    pub stop_lat: Option<f64>,
    #[serde(default)]
    pub stop_lon: Option<f64>,
    #[serde(default)]
    pub stop_bearing_deg: Option<f64>,
}

/// The CSV header: the columns of [`Row`].
pub const COLUMNS: &[&str] = &[
    "visit",
    "label",
    "mission_index",
    "row",
    "y_m",
    "lat",
    "lon",
    "lane",
    "heading",
    "planned_x_m",
    "planned_y_m",
    "stop_x_m",
    "stop_y_m",
    "stop_yaw_deg",
    "stop_error_m",
    "y_error_m",
    "lateral_error_m",
    "arm_side",
    "time_utc",
    "clock",
    "run_time_s",
    "status",
    "why",
    "attempts",
    "mission",
    "field",
    "stop_lat",
    "stop_lon",
    "stop_bearing_deg",
];

/// The columns of the logs furrow wrote before `mission` and what follows: such a log is
/// resumed, and rewritten with every column at its first new row.
const COLUMNS_BEFORE_NAMES: usize = 24;

#[derive(Debug, thiserror::Error)]
pub enum SampleLogError {
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error(
        "the sample log {path} already exists; choose another with --samples FILE, or replace it with --force"
    )]
    Exists { path: String },
    #[error(
        "the sample log {path} is not one furrow wrote ({why}); nothing was changed: move it away to start a new one beside the journal"
    )]
    Foreign { path: String, why: String },
}

/// An open sample log, appending.
#[derive(Debug)]
pub struct SampleLog {
    paths: LogPaths,
    file: File,
    /// Every row the log holds, kept ones first: the GeoJSON is written from them.
    rows: Vec<Row>,
    field: Field,
    /// The mission's samples' GPS points, where it gave them so (by mission index - 1).
    gps: Vec<Option<(f64, f64)>>,
    clock: Clock,
    mission: String,
    /// Where a resumed log is cut back to before its first new row.
    truncate_at: Option<u64>,
    /// A resumed log of an older furrow's columns: rewritten whole at its first new row.
    upgrade: bool,
}

impl SampleLog {
    /// Whether a new log for a run on `field` may go to `paths`: not over one there, unless
    /// `force` (checked before a run begins, so a refused log leaves nothing behind).
    pub fn check_free(paths: &LogPaths, field: &Field, force: bool) -> Result<(), SampleLogError> {
        let geo = field.geo().is_some();
        for path in [Some(&paths.csv), geo.then_some(&paths.geojson)].into_iter().flatten() {
            if !force && std::fs::symlink_metadata(path).is_ok() {
                return Err(SampleLogError::Exists { path: path.display().to_string() });
            }
        }
        Ok(())
    }

    /// Starts a new log for a run of `mission`; refuses to replace one unless `force`.
    pub fn create(
        paths: LogPaths,
        mission: &Mission,
        clock: Clock,
        force: bool,
    ) -> Result<SampleLog, SampleLogError> {
        SampleLog::check_free(&paths, &mission.field, force)?;
        let io = io(&paths.csv);
        let mut options = OpenOptions::new();
        options.write(true);
        match force {
            true => options.create(true).truncate(true),
            false => options.create_new(true),
        };
        let new = std::fs::symlink_metadata(&paths.csv).is_err();
        let file = options.open(&paths.csv).map_err(&io)?;
        let mut log = SampleLog {
            paths,
            file,
            rows: Vec::new(),
            field: mission.field.clone(),
            gps: gps_points(mission),
            clock,
            mission: mission.name.clone(),
            truncate_at: None,
            upgrade: false,
        };
        let header = COLUMNS.join(",") + "\n";
        let begun = log.append(header.as_bytes()).and_then(|()| log.write_geojson());
        if let Err(e) = begun {
            // A log without its header (a full disk) would be refused by a resume: gone.
            if new {
                let _ = std::fs::remove_file(&log.paths.csv);
            }
            return Err(e);
        }
        Ok(log)
    }

    /// Opens the log of a run being resumed, keeping its first `keep` rows (the samples its
    /// journal finished); a log that is missing is started anew. Returns the log and a note
    /// about what was recovered. Nothing is written until the first new row.
    pub fn resume(
        paths: LogPaths,
        mission: &Mission,
        clock: Clock,
        keep: usize,
    ) -> Result<(SampleLog, Option<String>), SampleLogError> {
        if std::fs::symlink_metadata(&paths.csv).is_err() {
            let note =
                format!("the sample log {} was missing; it is started anew", paths.csv.display());
            return Ok((SampleLog::create(paths, mission, clock, true)?, Some(note)));
        }
        let io = io(&paths.csv);
        let name = paths.csv.display().to_string();
        let foreign = |why: String| SampleLogError::Foreign { path: name.clone(), why };
        let bytes = std::fs::read(&paths.csv).map_err(&io)?;
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header = reader.headers().map_err(|e| foreign(e.to_string()))?.clone();
        let upgrade = header.iter().eq(COLUMNS[..COLUMNS_BEFORE_NAMES].iter().copied());
        if !upgrade && header.iter().ne(COLUMNS.iter().copied()) {
            return Err(foreign("its columns are not a furrow sample log's".into()));
        }
        let mut rows = Vec::new();
        let mut end = reader.position().byte();
        let mut records = reader.into_deserialize::<Row>();
        while rows.len() < keep {
            let Some(row) = records.next() else { break };
            let at = records.reader().position().byte();
            // A row without its newline was cut mid-write (even if what is there reads): it
            // is written again. Any other bad row is someone's edit, and refused.
            let torn = at == 0 || bytes.get(at as usize - 1) != Some(&b'\n');
            let row = match row {
                _ if torn => break,
                Ok(row) if row.visit == rows.len() + 1 => row,
                Ok(_) => return Err(foreign(format!("row {} is out of order", rows.len() + 1))),
                Err(e) => return Err(foreign(e.to_string())),
            };
            rows.push(row);
            end = at;
        }
        let note = (end < bytes.len() as u64).then(|| {
            format!(
                "the sample log {} held rows past the journal's {} finished samples; they are written again",
                paths.csv.display(),
                rows.len()
            )
        });
        let file = OpenOptions::new().write(true).open(&paths.csv).map_err(&io)?;
        let (field, gps) = (mission.field.clone(), gps_points(mission));
        let mission = mission.name.clone();
        let truncate_at = Some(end);
        let log = SampleLog { paths, file, rows, field, gps, clock, mission, truncate_at, upgrade };
        Ok((log, note))
    }

    pub fn paths(&self) -> &LogPaths {
        &self.paths
    }

    /// Records a finished sample (`visit` its number in the order taken, at run time
    /// `time_s`); a visit the log already holds (a replay's) is left as it is.
    pub fn record(
        &mut self,
        visit: usize,
        sample: &SampleReport,
        taking: &Taking,
        time_s: f64,
    ) -> Result<(), SampleLogError> {
        if visit <= self.rows.len() {
            return Ok(());
        }
        let row = self.row(visit, sample, taking, time_s);
        let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        let io = io(&self.paths.csv);
        writer.serialize(&row).map_err(|e| io(e.into()))?;
        let bytes = writer.into_inner().map_err(|e| io(e.into_error()))?;
        self.append(&bytes)?;
        self.rows.push(row);
        self.write_geojson()
    }

    fn row(&self, visit: usize, sample: &SampleReport, taking: &Taking, time_s: f64) -> Row {
        let field = &self.field;
        let given = self.gps.get(sample.index.wrapping_sub(1)).copied().flatten();
        let on_row = || {
            let (x, y) = (field.row_x_m(sample.row), sample.y_m);
            field.geo()?.with_geo(|g| g.wgs84_from_field(x, y)).ok()?.ok()
        };
        let (lat, lon) = given
            .or_else(on_row)
            .map_or((None, None), |(lat, lon)| (Some(round(lat, 1e9)), Some(round(lon, 1e9))));
        let planned = taking.planned.map(|p| (p, field.lane_x_m(p.lane)));
        let stop = taking.stop_in_field;
        let errors = planned.zip(stop).map(|((p, x), s)| {
            ((s.x_m - x).hypot(s.y_m - p.y_m), (s.y_m - p.y_m).abs(), (s.x_m - x).abs())
        });
        let (status, why) = match &sample.status {
            SampleStatus::Ok { .. } => ("ok", String::new()),
            SampleStatus::Failed { why } => ("failed", why.clone()),
            SampleStatus::Skipped { why } => ("skipped", why.clone()),
        };
        let time_utc = match self.clock {
            Clock::Simulated { started } => {
                utc_millis(started + time::Duration::milliseconds((time_s * 1e3).round() as i64))
            }
            Clock::Utc => utc_millis(OffsetDateTime::now_utc()),
        };
        let clock = self.clock.kind();
        let mm = |v: f64| round(v, 1e4);
        let (stop_lat, stop_lon, stop_bearing_deg) = stop
            .and_then(|s| stop_on_earth(field, s))
            .map_or((None, None, None), |(lat, lon, b)| {
                (Some(round(lat, 1e9)), Some(round(lon, 1e9)), Some(round(b, 1e2)))
            });
        Row {
            visit,
            label: sample.label.clone().unwrap_or_else(|| format!("sample-{}", sample.index)),
            mission_index: sample.index,
            row: sample.row,
            y_m: sample.y_m,
            lat,
            lon,
            lane: planned.map(|(p, _)| p.lane),
            heading: planned.map(|(p, _)| p.heading.name().to_string()),
            planned_x_m: planned.map(|(_, x)| mm(x)),
            planned_y_m: planned.map(|(p, _)| mm(p.y_m)),
            stop_x_m: stop.map(|s| mm(s.x_m)),
            stop_y_m: stop.map(|s| mm(s.y_m)),
            stop_yaw_deg: stop.map(|s| round(s.yaw_rad.to_degrees(), 1e2)),
            stop_error_m: errors.map(|e| mm(e.0)),
            y_error_m: errors.map(|e| mm(e.1)),
            lateral_error_m: errors.map(|e| mm(e.2)),
            arm_side: stop.map(|s| side(s, field.row_x_m(sample.row), sample.y_m).to_string()),
            time_utc,
            clock,
            run_time_s: round(time_s, 1e3),
            status: status.to_string(),
            why,
            attempts: taking.attempts,
            mission: self.mission.clone(),
            field: field.name().to_string(),
            stop_lat,
            stop_lon,
            stop_bearing_deg,
        }
    }

    /// Appends `bytes` to the CSV and syncs it, cutting a resumed log back first.
    fn append(&mut self, bytes: &[u8]) -> Result<(), SampleLogError> {
        let io = io(&self.paths.csv);
        if std::mem::take(&mut self.upgrade) {
            self.truncate_at = None;
            self.rewrite_whole()?;
        }
        if let Some(end) = self.truncate_at.take() {
            self.file.set_len(end).map_err(&io)?;
        }
        self.file.seek(SeekFrom::End(0)).map_err(&io)?;
        self.file.write_all(bytes).map_err(&io)?;
        self.file.sync_data().map_err(&io)
    }

    /// Writes the header and the rows kept in today's columns, replacing the file
    /// atomically (a crash leaves the old log or the new one), and appends from there.
    fn rewrite_whole(&mut self) -> Result<(), SampleLogError> {
        let io = io(&self.paths.csv);
        let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        writer.write_record(COLUMNS).map_err(|e| io(e.into()))?;
        for row in &self.rows {
            writer.serialize(row).map_err(|e| io(e.into()))?;
        }
        let bytes = writer.into_inner().map_err(|e| io(e.into_error()))?;
        let folder = self.paths.csv.parent().filter(|p| !p.as_os_str().is_empty());
        let mut temp =
            tempfile::NamedTempFile::new_in(folder.unwrap_or(Path::new("."))).map_err(&io)?;
        temp.write_all(&bytes).map_err(&io)?;
        temp.as_file().sync_data().map_err(&io)?;
        self.file = temp.persist(&self.paths.csv).map_err(|e| io(e.error))?;
        Ok(())
    }

    /// The GeoJSON of every row, replacing the last (a field without a geo-reference has
    /// none).
    fn write_geojson(&self) -> Result<(), SampleLogError> {
        if self.field.geo().is_none() {
            return Ok(());
        }
        let features: Vec<serde_json::Value> = self
            .rows
            .iter()
            .filter_map(|row| {
                let (lat, lon) = (row.lat?, row.lon?);
                let properties = serde_json::to_value(row).ok()?;
                Some(serde_json::json!({
                    "type": "Feature",
                    "geometry": { "type": "Point", "coordinates": [lon, lat] },
                    "properties": properties,
                }))
            })
            .collect();
        let collection = serde_json::json!({
            "type": "FeatureCollection",
            "name": "samples",
            "features": features,
        });
        let text = serde_json::to_string_pretty(&collection).unwrap_or_default() + "\n";
        let path = &self.paths.geojson;
        crate::files::write_output(path, text.as_bytes(), &[], true).map_err(|e| {
            SampleLogError::Io {
                path: path.display().to_string(),
                source: std::io::Error::other(e),
            }
        })
    }
}

/// A stop in WGS84 and the way the robot faced as a compass bearing (degrees clockwise from
/// true north, [0, 360)), where the field is geo-referenced: the bearing of the step of a
/// metre ahead, carried through the field's geo-reference (so the grid's convergence is in
/// it).
fn stop_on_earth(field: &Field, stop: FieldPose) -> Option<(f64, f64, f64)> {
    let ahead = (stop.x_m + stop.yaw_rad.cos(), stop.y_m + stop.yaw_rad.sin());
    let both = field.geo()?.with_geo(|g| {
        Ok::<_, crate::field::GeoError>((
            g.wgs84_from_field(stop.x_m, stop.y_m)?,
            g.wgs84_from_field(ahead.0, ahead.1)?,
        ))
    });
    let ((lat, lon), (lat2, lon2)) = both.ok()?.ok()?;
    let east = (lon2 - lon).to_radians() * lat.to_radians().cos();
    let north = (lat2 - lat).to_radians();
    let bearing_deg = east.atan2(north).to_degrees().rem_euclid(360.0);
    Some((lat, lon, bearing_deg))
}

fn gps_points(mission: &Mission) -> Vec<Option<(f64, f64)>> {
    mission.samples.iter().map(|s| s.gps.map(|g| (g.lat_deg, g.lon_deg))).collect()
}

/// Which side of a robot standing at `pose` the point (`x_m`, `y_m`) is.
fn side(pose: FieldPose, x_m: f64, y_m: f64) -> &'static str {
    let (hx, hy) = (pose.yaw_rad.cos(), pose.yaw_rad.sin());
    let cross = hx * (y_m - pose.y_m) - hy * (x_m - pose.x_m);
    if cross >= 0.0 { "left" } else { "right" }
}

fn round(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SampleLogError + use<> {
    let path = path.display().to_string();
    move |source| SampleLogError::Io { path: path.clone(), source }
}

#[cfg(test)]
#[path = "sample_log_tests.rs"]
mod tests;
