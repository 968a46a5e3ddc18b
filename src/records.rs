//! The records of a run beside its journal, for the people who look at it afterwards: the
//! telemetry trace (`telemetry`: every pose, command, plan and event with its time) and the
//! MCAP file Foxglove opens (`mcap_file`, with the scene `scene` draws), written live from
//! the run's events and ticks ([`RunRecorder`], a [`crate::sim::Recorder`]) or afterwards
//! from a trace (`furrow export`).
//!
//! Architecture invariant: nothing here moves the robot or changes the run: a recorder only
//! sees what the runner reports, and its errors stop the run as the journal's do.

pub mod mcap_file;
mod messages;
pub mod scene;
pub mod telemetry;

use std::path::Path;

use crate::mission::Mission;
use crate::program::{Outcome, Program};
use crate::sim::clock::ClockKind;
use crate::sim::{Event, Recorder, Status, event_line, journal};
use mcap_file::McapOut;
use telemetry::{Level, Pose, Record, Segment, Telemetry};

/// The live recorder of a run: its telemetry trace, and its MCAP file when one was asked
/// for.
#[derive(Debug)]
pub struct RunRecorder {
    samples: usize,
    segment: Segment,
    begun: bool,
    telemetry: Telemetry,
    mcap: Option<McapOut>,
    /// The mission, for the planned path's geometry.
    mission: Mission,
}

impl RunRecorder {
    /// A recorder for a run of `mission` starting at `started_utc` on `clock`, tracing into
    /// `telemetry` and, with `mcap`, writing that file too.
    pub fn new(
        mission: &Mission,
        started_utc: &str,
        clock: ClockKind,
        telemetry: Telemetry,
        mcap: Option<McapOut>,
    ) -> RunRecorder {
        let segment =
            Segment { mission: mission.name.clone(), started_utc: started_utc.to_string(), clock };
        RunRecorder {
            samples: mission.samples.len(),
            segment,
            begun: false,
            telemetry,
            mcap,
            mission: mission.clone(),
        }
    }

    fn write(&mut self, record: &Record) -> Result<(), String> {
        self.telemetry.write(record).map_err(|e| e.to_string())?;
        if let Some(mcap) = &mut self.mcap {
            mcap.write(record).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// The segment and the plan, before the run's first record.
    fn begin(&mut self, status: &Status<'_>) -> Result<(), String> {
        if std::mem::replace(&mut self.begun, true) {
            return Ok(());
        }
        self.write(&Record::Segment(self.segment.clone()))?;
        self.plan(status)
    }

    fn plan(&mut self, status: &Status<'_>) -> Result<(), String> {
        let path = plan_path(status, &self.mission);
        let program = status.program;
        let t = &program.totals;
        let text = format!(
            "plan: {} plans {} of {} samples, {}, est. {}",
            program.planner,
            t.planned,
            t.samples,
            crate::units::metres(t.length_m),
            crate::units::duration(t.duration_s)
        );
        let planner = program.planner.to_string();
        self.write(&Record::Plan { time_s: status.time_s, planner, text, path })
    }
}

/// The path left to drive: from where the robot stands through the trips still to do and
/// the finish (the field frame, rounded to the millimetre).
fn plan_path(status: &Status<'_>, mission: &Mission) -> Vec<[f64; 2]> {
    let program: &Program = status.program;
    let mm = |v: f64| (v * 1e3).round() / 1e3;
    let mut path = vec![[mm(status.pose.x_m), mm(status.pose.y_m)]];
    let trips =
        program.steps[status.next.min(program.steps.len())..].iter().filter_map(|s| {
            match &s.outcome {
                Outcome::Planned(trip) => Some(trip),
                _ => None,
            }
        });
    for trip in trips.chain(program.finish.as_ref()) {
        path.extend(
            crate::program::trip_points(trip, mission).into_iter().map(|(x, y)| [mm(x), mm(y)]),
        );
    }
    path
}

/// How an event matters to whoever reads the log.
fn level(event: &Event) -> Level {
    use crate::sim::SampleStatus;
    match event {
        Event::Fault { .. } => Level::Error,
        Event::SampleDone { sample, .. } if !matches!(sample.status, SampleStatus::Ok { .. }) => {
            Level::Warning
        }
        Event::SampleAttempt { .. } => Level::Warning,
        _ => Level::Info,
    }
}

impl Recorder for RunRecorder {
    fn event(&mut self, event: &Event, status: &Status<'_>) -> Result<(), String> {
        self.begin(status)?;
        let (time_s, text) = event_line(event, self.samples);
        let mut line: serde_json::Value =
            serde_json::from_str(&journal::line(event)).unwrap_or_default();
        if let Event::SampleDone { visit, .. } = event {
            line["visit"] = (*visit).into();
        }
        self.write(&Record::Event { time_s, level: level(event), text, line })?;
        if matches!(event, Event::Replanned { .. }) {
            self.plan(status)?;
        }
        Ok(())
    }

    fn tick(&mut self, status: &Status<'_>) -> Result<(), String> {
        self.begin(status)?;
        let pose = Pose {
            tick: status.tick,
            time_s: status.time_s,
            x_m: status.pose.x_m,
            y_m: status.pose.y_m,
            yaw_rad: status.pose.yaw_rad,
            speed_mps: status.command.speed_mps,
            yaw_rate_rps: status.command.yaw_rate_rps,
            cross_track_m: status.cross_track_m,
            heading_error_rad: status.heading_error_rad,
        };
        self.write(&Record::Pose(pose.rounded()))
    }

    fn finish(&mut self) -> Result<(), String> {
        self.telemetry.flush().map_err(|e| e.to_string())?;
        match self.mcap.take() {
            Some(mcap) => mcap.finish().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

/// Writes the MCAP file `out` of a run from its trace `records` (`furrow export`).
pub fn export(
    records: &[Record],
    field: &crate::field::Field,
    out: &Path,
) -> Result<usize, mcap_file::McapError> {
    let mut mcap = McapOut::create(out, field)?;
    for record in records {
        mcap.write(record)?;
    }
    mcap.finish()?;
    Ok(records.len())
}
