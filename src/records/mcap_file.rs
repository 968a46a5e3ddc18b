//! A run as an MCAP file for Foxglove: the telemetry's records written as messages with
//! Foxglove's well-known JSON schemas (`schemas/`), chunked and compressed with zstd by the
//! `mcap` crate. JSON, not protobuf: Foxglove reads both, the schemas need no code
//! generation, and compressed the file is small (the 100-sample paper mission: 2.7 MB per
//! simulated hour; see the README).
//!
//! A chunk is closed at every sample and when it holds 256 KiB, so a run that is killed
//! leaves a file readable up to its last complete chunk; `finish` writes the summary.
//! Timestamps are the run's clock: its start (UTC) plus the run's time.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use serde_json::{Value, json};

use serde::Serialize;

use super::messages::{
    Control, FrameTransform, LocationFix, PoseInFrame, PoseValue, Quaternion, Time, Vector3,
};
use super::scene;
use super::telemetry::{Pose, Record};
use crate::field::Field;

/// Every topic, its schema and what it holds (for the README and the tests).
pub const TOPICS: &[(&str, &str, &str)] = &[
    ("/robot/pose", "foxglove.PoseInFrame", "the robot in the field frame, every control period"),
    ("/tf", "foxglove.FrameTransform", "field -> robot, every control period"),
    (
        "/robot/gps",
        "foxglove.LocationFix",
        "the robot in WGS84, twice a second (geo-referenced fields)",
    ),
    (
        "/control",
        "furrow.Control",
        "the command (speed, yaw rate) and the errors (cross-track, heading), every control period",
    ),
    (
        "/field",
        "foxglove.SceneUpdate",
        "rows, lanes' blocked stretches, headlands, alleys and obstacles, once",
    ),
    ("/plan", "foxglove.SceneUpdate", "the planned path, at the start and after each replan"),
    ("/map/field", "foxglove.GeoJSON", "the field's layers in WGS84, once (geo-referenced fields)"),
    ("/map/plan", "foxglove.GeoJSON", "the planned path in WGS84 (geo-referenced fields)"),
    (
        "/samples",
        "furrow.Sample",
        "each sample as it finishes, its journal line with its visit number",
    ),
    (
        "/log",
        "foxglove.Log",
        "every event: samples and attempts, planner calls, operator commands, faults",
    ),
];

const CONTROL_SCHEMA: &str = r#"{"title":"furrow.Control","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"speed_mps":{"type":"number"},"yaw_rate_rps":{"type":"number"},"cross_track_m":{"type":"number"},"heading_error_rad":{"type":"number"}}}"#;
const SAMPLE_SCHEMA: &str = r#"{"title":"furrow.Sample","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"visit":{"type":"integer"},"index":{"type":"integer"},"label":{"type":["string","null"]},"row":{"type":"integer"},"y_m":{"type":"number"},"status":{"type":"string"},"why":{"type":"string"}}}"#;

/// Each schema's JSON Schema text, by name.
const SCHEMAS: &[(&str, &str)] = &[
    ("foxglove.PoseInFrame", include_str!("schemas/PoseInFrame.json")),
    ("foxglove.FrameTransform", include_str!("schemas/FrameTransform.json")),
    ("foxglove.LocationFix", include_str!("schemas/LocationFix.json")),
    ("foxglove.SceneUpdate", include_str!("schemas/SceneUpdate.json")),
    ("foxglove.GeoJSON", include_str!("schemas/GeoJSON.json")),
    ("foxglove.Log", include_str!("schemas/Log.json")),
    ("furrow.Control", CONTROL_SCHEMA),
    ("furrow.Sample", SAMPLE_SCHEMA),
];

/// Uncompressed bytes a chunk holds at most before it is closed.
const CHUNK_BYTES: u64 = 256 * 1024;
/// Control periods between GPS fixes: 2 Hz at the 0.1 s period.
const FIX_EVERY: u64 = 5;

/// Why an MCAP file goes to a regular file only: its summary points back into it.
pub const SEEKS: &str = "an MCAP file is written with seeks";

#[derive(Debug, thiserror::Error)]
#[error("{path}: {why}")]
pub struct McapError {
    pub path: String,
    pub why: String,
}

/// An MCAP file being written.
pub struct McapOut {
    path: String,
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
    /// The run's start, in ns since the Unix epoch (from its segment).
    started_ns: u64,
    field: Field,
    /// The field drawn already.
    drew_field: bool,
    /// Each message's JSON, reused.
    buffer: Vec<u8>,
}

impl std::fmt::Debug for McapOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapOut").field("path", &self.path).finish_non_exhaustive()
    }
}

impl McapOut {
    /// A new file at `path` for a run on `field` (replacing one there: the caller checked
    /// that it may). A device or FIFO is refused: the writer seeks back in its file (and
    /// opening a FIFO waits for a reader).
    pub fn create(path: &Path, field: &Field) -> Result<McapOut, McapError> {
        let name = path.display().to_string();
        let err = |why: String| McapError { path: name.clone(), why };
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
            return Err(err(format!("it is not a regular file; {SEEKS}: give the path of a file")));
        }
        let file = File::create(path).map_err(|e| err(e.to_string()))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .library(format!("furrow {}", env!("CARGO_PKG_VERSION")));
        let mut writer = mcap::Writer::with_options(BufWriter::new(file), options)
            .map_err(|e| err(e.to_string()))?;
        let mut channels = BTreeMap::new();
        let geo = field.geo().is_some();
        for (topic, schema_name, _) in TOPICS {
            if !geo && matches!(*topic, "/robot/gps" | "/map/field" | "/map/plan") {
                continue;
            }
            let text = SCHEMAS
                .iter()
                .find(|(name, _)| name == schema_name)
                .map(|(_, text)| *text)
                .ok_or_else(|| err(format!("no schema {schema_name}")))?;
            let id = writer
                .add_schema(schema_name, "jsonschema", text.as_bytes())
                .map_err(|e| err(e.to_string()))?;
            let channel = writer
                .add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(|e| err(e.to_string()))?;
            channels.insert(*topic, channel);
        }
        Ok(McapOut {
            path: name,
            writer,
            channels,
            sequence: 0,
            started_ns: 0,
            field: field.clone(),
            drew_field: false,
            buffer: Vec::with_capacity(1024),
        })
    }

    /// Writes the messages of one record.
    pub fn write(&mut self, record: &Record) -> Result<(), McapError> {
        match record {
            Record::Segment(segment) => {
                let started = time::OffsetDateTime::parse(
                    &segment.started_utc,
                    &time::format_description::well_known::Rfc3339,
                )
                .map_err(|e| self.error(format!("the run's start: {e}")))?;
                self.started_ns = u64::try_from(started.unix_timestamp_nanos()).unwrap_or(0);
                if !self.drew_field {
                    self.drew_field = true;
                    let at = self.started_ns;
                    self.send("/field", at, &scene::field_scene(&self.field, stamp(at)))?;
                    if let Some(layers) = scene::field_geojson(&self.field) {
                        self.send("/map/field", at, &json!({ "geojson": layers }))?;
                    }
                }
                Ok(())
            }
            Record::Pose(pose) => self.pose(pose),
            Record::Plan { time_s, path, text, .. } => {
                let at = self.at(*time_s);
                self.log(at, 2, text)?;
                self.send("/plan", at, &scene::plan_scene(path, stamp(at)))?;
                if let Some(geojson) = scene::plan_geojson(&self.field, path) {
                    self.send("/map/plan", at, &json!({ "geojson": geojson }))?;
                }
                Ok(())
            }
            Record::Event { time_s, level, text, line } => {
                let at = self.at(*time_s);
                self.log(at, level.foxglove(), text)?;
                if line["kind"] == "sample" {
                    let mut sample = line.clone();
                    sample["timestamp"] = stamp(at);
                    self.send("/samples", at, &sample)?;
                    // Each sample closes a chunk: a killed run keeps every sample before it.
                    self.writer.flush().map_err(|e| self.error(e.to_string()))?;
                }
                Ok(())
            }
        }
    }

    fn pose(&mut self, pose: &Pose) -> Result<(), McapError> {
        let at = self.at(pose.time_s);
        let timestamp = Time::of_ns(at);
        // Rounded to 1e-7 (a 0.00001 deg turn): full doubles only add bytes that do not
        // compress.
        let q = |v: f64| (v * 1e7).round() / 1e7;
        let (qz, qw) = (q((pose.yaw_rad / 2.0).sin()), q((pose.yaw_rad / 2.0).cos()));
        let position = Vector3 { x: pose.x_m, y: pose.y_m, z: 0.0 };
        let orientation = Quaternion { x: 0.0, y: 0.0, z: qz, w: qw };
        let pose_value = PoseValue { position, orientation };
        let in_frame = PoseInFrame { timestamp, frame_id: "field", pose: pose_value };
        self.send("/robot/pose", at, &in_frame)?;
        let transform = FrameTransform {
            timestamp,
            parent_frame_id: "field",
            child_frame_id: "robot",
            translation: position,
            rotation: orientation,
        };
        self.send("/tf", at, &transform)?;
        let control = Control {
            timestamp,
            speed_mps: pose.speed_mps,
            yaw_rate_rps: pose.yaw_rate_rps,
            cross_track_m: pose.cross_track_m,
            heading_error_rad: pose.heading_error_rad,
        };
        self.send("/control", at, &control)?;
        if pose.tick.is_multiple_of(FIX_EVERY)
            && let Some(geo) = self.field.geo()
            && let Ok(Ok((lat, lon))) = geo.with_geo(|g| g.wgs84_from_field(pose.x_m, pose.y_m))
        {
            // No covariance is known here: type 0 (unknown), as Foxglove's schema says.
            let fix = LocationFix {
                timestamp,
                frame_id: "robot",
                latitude: (lat * 1e9).round() / 1e9,
                longitude: (lon * 1e9).round() / 1e9,
                altitude: 0.0,
                position_covariance: [0.0; 9],
                position_covariance_type: 0,
            };
            self.send("/robot/gps", at, &fix)?;
        }
        Ok(())
    }

    fn log(&mut self, at: u64, level: u8, text: &str) -> Result<(), McapError> {
        let log = json!({
            "timestamp": stamp(at), "level": level, "message": text,
            "name": "furrow", "file": "", "line": 0,
        });
        self.send("/log", at, &log)
    }

    /// The run's time `time_s` as ns since the Unix epoch.
    fn at(&self, time_s: f64) -> u64 {
        self.started_ns + (time_s.max(0.0) * 1e9).round() as u64
    }

    fn send(&mut self, topic: &str, at: u64, message: &impl Serialize) -> Result<(), McapError> {
        let Some(&channel_id) = self.channels.get(topic) else { return Ok(()) };
        let mut data = std::mem::take(&mut self.buffer);
        data.clear();
        serde_json::to_writer(&mut data, message).map_err(|e| self.error(e.to_string()))?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: at,
            publish_time: at,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let written = self.writer.write_to_known_channel(&header, &data);
        self.buffer = data;
        written.map_err(|e| self.error(e.to_string()))
    }

    /// Writes the summary: the file is complete.
    pub fn finish(mut self) -> Result<(), McapError> {
        self.writer.finish().map_err(|e| self.error(e.to_string()))?;
        Ok(())
    }

    fn error(&self, why: String) -> McapError {
        McapError { path: self.path.clone(), why }
    }
}

/// A Foxglove time of ns since the epoch.
fn stamp(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}
