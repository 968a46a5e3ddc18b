//! A journal's first line: which run it records (the mission's text by its hash, the file,
//! the seed), and what planned and drove it (the robot's timing settings, the vehicle).

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::canonical;

/// The first line of a journal: what run it belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub kind: String,
    pub version: u32,
    pub mission: String,
    pub mission_file: String,
    /// SHA-256 of the mission file's text.
    pub mission_sha256: String,
    pub seed: u64,
    /// When the run began (RFC 3339, UTC): a simulated run's sample log counts its clock from
    /// here. Not part of what makes a run the same (journals from before have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started_utc: Option<String>,
    /// The robot's timing settings the run planned with (journals from before `furrow
    /// calibrate` have none). Not part of what makes a run the same: the mission's hash is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
    /// What drove the run: [`SIMULATOR`], or the real robot's name (its robot file's
    /// `name`). Journals from before `furrow calibrate` have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
}

/// What a journal's header names as the vehicle of a simulated run.
pub const SIMULATOR: &str = "simulator";

/// A robot's settings the time model reads, as a journal's header and a robot file's
/// `timing:` section hold them (the mission's `robot:` keys).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    pub speed_mps: f64,
    pub reverse_speed_mps: f64,
    pub accel_mps2: f64,
    pub yaw_rate_dps: f64,
    pub dwell_s: f64,
}

impl Timing {
    /// The timing settings of `robot`.
    pub fn of(robot: &crate::robot::Robot) -> Timing {
        Timing {
            speed_mps: robot.speed_mps,
            reverse_speed_mps: robot.reverse_speed_mps,
            accel_mps2: robot.accel_mps2,
            yaw_rate_dps: robot.yaw_rate_dps,
            dwell_s: robot.dwell_s,
        }
    }

    /// The settings that differ from `now`'s, each as the journal has it and as it is now:
    /// `speed_mps 0.8 (now 1)`.
    pub fn differences(&self, now: &Timing) -> String {
        let settings = |t: &Timing| {
            [
                ("speed_mps", t.speed_mps),
                ("reverse_speed_mps", t.reverse_speed_mps),
                ("accel_mps2", t.accel_mps2),
                ("yaw_rate_dps", t.yaw_rate_dps),
                ("dwell_s", t.dwell_s),
            ]
        };
        let (was, now) = (settings(self), settings(now));
        let differ = was.iter().zip(now).filter(|((_, a), (_, b))| a != b);
        differ
            .map(|((key, a), (_, b))| format!("{key} {a} (now {b})"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `robot` with these settings.
    pub fn on(&self, robot: &crate::robot::Robot) -> crate::robot::Robot {
        crate::robot::Robot {
            speed_mps: self.speed_mps,
            reverse_speed_mps: self.reverse_speed_mps,
            accel_mps2: self.accel_mps2,
            yaw_rate_dps: self.yaw_rate_dps,
            dwell_s: self.dwell_s,
            ..*robot
        }
    }
}

impl Header {
    /// The header of a run of `mission_file` (its text `text`) with `seed`. The file is named
    /// by its canonical path, so a resume finds it however the path is typed.
    pub fn new(mission: &str, mission_file: &Path, text: &str, seed: u64) -> Header {
        Header {
            kind: "header".into(),
            version: 1,
            mission: mission.to_string(),
            mission_file: canonical(mission_file),
            mission_sha256: format!("{:x}", Sha256::digest(text.as_bytes())),
            seed,
            started_utc: Some(crate::sim::clock::now_utc()),
            timing: None,
            vehicle: None,
        }
    }

    /// This header, saying the run planned with `robot`'s timing and was driven by
    /// `vehicle` ([`SIMULATOR`] or the real robot's name).
    pub fn planned_with(self, robot: &crate::robot::Robot, vehicle: &str) -> Header {
        Header { timing: Some(Timing::of(robot)), vehicle: Some(vehicle.to_string()), ..self }
    }

    /// Whether a journal with this header records the run `other` describes: the same
    /// mission text (its hash), the same file and the same seed. The file compares by its
    /// canonical path, so `./m.mission`, an absolute path and a path from another directory
    /// name the same mission (a journal written before paths were canonical holds the path as
    /// typed, resolved from here).
    pub fn same_run(&self, other: &Header) -> bool {
        let same_file = self.mission_file == other.mission_file
            || canonical(Path::new(&self.mission_file)) == other.mission_file;
        self.kind == other.kind
            && self.version == other.version
            && self.mission == other.mission
            && self.mission_sha256 == other.mission_sha256
            && self.seed == other.seed
            && same_file
    }

    /// One line naming the run, for errors: whatever the header holds is shown escaped and
    /// cut on a character boundary.
    pub(super) fn summary(&self) -> String {
        let hash: String = self.mission_sha256.chars().take(12).collect();
        format!(
            "mission {} ({}, sha256 {}..., seed {})",
            self.mission.escape_debug(),
            self.mission_file.escape_debug(),
            hash.escape_debug(),
            self.seed
        )
    }
}
