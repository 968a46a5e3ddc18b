//! A journal of a run on a real robot: the robot and the calibration that tied its world to
//! the field (a `vehicle` line, written as the run starts), and continuing it. A real robot
//! cannot replay its past, so a stopped run on it is *continued*: the journal is read for the
//! samples finished and the calibration, nothing is replayed, and the new lines go after the
//! old ones (only a torn last line is dropped).

use serde::{Deserialize, Serialize};

use super::Header;
use super::{Journal, JournalError, OpenOptions, Path, Read, SampleReport, io, read};

/// The real robot a run drove and its calibration, `field_from_world` (x and y in metres, the
/// rotation in radians), as it stood before the first motion; `samples_before`: finished
/// before this run began (0 at the start); `alignment`: how the calibration was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleLine {
    pub robot: String,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    pub samples_before: usize,
    /// Journals from before furrow aligned by GPS have none: the start pose.
    #[serde(default)]
    pub alignment: Alignment,
}

/// How a run's field frame was tied to the robot's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Alignment {
    /// The start-pose calibration: the robot was placed at the mission's start.
    #[default]
    Start,
    /// The GPS put the robot in the field; its heading came from the placement and was
    /// refined from the fixes as it drove.
    Gps,
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
enum Tagged {
    Vehicle(VehicleLine),
}

/// What a journal to continue holds of the run so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Continued {
    /// The last robot line: the robot and the calibration to keep.
    pub vehicle: VehicleLine,
    /// Every sample finished, in the order they finished.
    pub done: Vec<SampleReport>,
    /// A recovery made (a torn last line dropped).
    pub note: Option<String>,
}

/// Whether a journal line is a robot's `vehicle` line.
pub fn is_vehicle(line: &str) -> bool {
    line.starts_with("{\"kind\":\"vehicle\"")
}

impl Journal {
    /// Records the robot this run drives and its calibration.
    pub fn record_vehicle(&mut self, vehicle: &VehicleLine) -> Result<(), JournalError> {
        let text = serde_json::to_string(&Tagged::Vehicle(vehicle.clone())).unwrap_or_default();
        self.write(&text, true)?;
        self.next_line += 1;
        Ok(())
    }

    /// Opens the journal of a run on a real robot to continue it: its header checked against
    /// `header`, its samples and its robot's calibration read; nothing is replayed and nothing
    /// written until the run records its first line (then only a torn last line is dropped).
    pub fn continue_on_robot(
        path: &Path,
        header: &Header,
    ) -> Result<(Journal, Continued), JournalError> {
        let Read { lines, offset, torn, .. } = read(path, header)?;
        let name = || path.display().to_string();
        let mut vehicle = None;
        let mut done = Vec::new();
        for (n, (_, line)) in lines.iter().enumerate().skip(1) {
            let corrupt =
                |why: &str| JournalError::Corrupt { path: name(), line: n + 1, why: why.into() };
            if is_vehicle(line) {
                let Tagged::Vehicle(v) =
                    serde_json::from_str(line).map_err(|_| corrupt("it is not a vehicle line"))?;
                vehicle = Some(v);
            } else if line.starts_with("{\"kind\":\"sample\"") {
                done.push(
                    serde_json::from_str(line).map_err(|_| corrupt("it is not a sample line"))?,
                );
            }
        }
        let Some(vehicle) = vehicle else {
            return Err(JournalError::NotOnRobot { path: name() });
        };
        let file = OpenOptions::new().read(true).write(true).open(path).map_err(io(path))?;
        let note = torn.then(|| "the last line was cut off mid-write; it was dropped".to_string());
        let journal = Journal {
            path: path.to_path_buf(),
            file,
            expected: Default::default(),
            next_line: lines.len() + 1,
            diverged: None,
            truncate_at: Some(offset),
            header: serde_json::from_str(&lines[0].1).unwrap_or_else(|_| header.clone()),
            samples: None,
            continued_samples: done.len(),
            recorders: Vec::new(),
        };
        Ok((journal, Continued { vehicle, done, note }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Event, SampleStatus};

    fn sample(index: usize) -> Event {
        let status = SampleStatus::Ok { y_error_m: 0.01, lateral_error_m: 0.02 };
        let sample = SampleReport { index, row: 3, y_m: 12.0, label: Some("s".into()), status };
        Event::SampleDone { time_s: 1.0, visit: 1, sample, taking: Default::default() }
    }

    #[test]
    fn a_vehicle_line_from_before_gps_alignment_reads_as_the_start_pose() {
        let old = r#"{"robot":"amiga","x_m":1.0,"y_m":2.0,"yaw_rad":0.1,"samples_before":0}"#;
        let line: VehicleLine = serde_json::from_str(old).expect("an old line reads");
        assert_eq!(line.alignment, Alignment::Start);
        let new = serde_json::to_string(&VehicleLine { alignment: Alignment::Gps, ..line })
            .expect("serialises");
        assert!(new.contains(r#""alignment":"gps""#), "{new}");
    }

    #[test]
    fn a_robots_journal_is_continued_with_its_samples_and_calibration_and_refused_as_a_replay() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("j.jsonl");
        let header = Header::new("m", &dir.path().join("m.mission"), "text", 1);
        let vehicle = VehicleLine {
            robot: "amiga".into(),
            x_m: 1.5,
            y_m: -2.0,
            yaw_rad: 0.3,
            samples_before: 0,
            alignment: Alignment::Gps,
        };
        let mut journal = Journal::create(&path, &header).expect("created");
        journal.record_vehicle(&vehicle).expect("vehicle line");
        journal.record(&sample(2)).expect("a sample");
        drop(journal);
        // A torn last line is dropped.
        let mut text = std::fs::read_to_string(&path).expect("read");
        text.push_str("{\"kind\":\"phase\"");
        std::fs::write(&path, &text).expect("torn");
        let (mut journal, continued) =
            Journal::continue_on_robot(&path, &header).expect("continued");
        assert_eq!(continued.vehicle, vehicle);
        assert_eq!(continued.done.iter().map(|s| s.index).collect::<Vec<_>>(), vec![2]);
        assert!(continued.note.is_some());
        journal.record(&sample(1)).expect("appended");
        let lines: Vec<String> =
            std::fs::read_to_string(&path).expect("read").lines().map(String::from).collect();
        assert_eq!(lines.len(), 4, "{lines:#?}");
        assert!(lines[3].contains("\"index\":1"));
        // Replaying it on the simulator is refused, naming why.
        let e = Journal::resume(&path, &header).expect_err("a robot's run is not replayed");
        assert!(e.to_string().contains("real robot amiga"), "{e}");
        // And a simulator's journal is not continued on a robot.
        let sim = dir.path().join("sim.jsonl");
        Journal::create(&sim, &header).expect("created");
        let e = Journal::continue_on_robot(&sim, &header).expect_err("no robot");
        assert!(e.to_string().contains("simulator"), "{e}");
    }
}
