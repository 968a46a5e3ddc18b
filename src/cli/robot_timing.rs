//! A robot file's timing settings in place of a mission's (`--robot ROBOT_FILE` on `check`,
//! `plan`, `sim` and `run`; `run --vehicle` drives that robot with them): what `furrow
//! calibrate --write` fits, so the estimate, the budget check and the plan are the robot's.

use std::path::Path;

use super::CliError;
use super::calibrate::tidy;
use super::common::{check_file, compile_file};
use crate::amiga::config::RobotFile;
use crate::calibrate::Setting;
use crate::mission::raw::RobotKey;
use crate::mission::{Checked, Mission};

use crate::program::{self, Program};
use crate::sim::journal::Timing;

/// The option, as `check`, `plan`, `sim` and `run` take it.
#[derive(clap::Args, Debug, Default)]
pub struct RobotArg {
    /// Plan and estimate with the timing settings of this robot file (its `timing:`
    /// section, as `furrow calibrate --write` fits them) in place of the mission's `robot:`
    /// ones; a note names each setting replaced.
    #[arg(long, value_name = "ROBOT_FILE")]
    pub robot: Option<std::path::PathBuf>,
}

/// The mission at `path`, checked, with the timing of `robot_file` (if one is given); each
/// replaced setting is said through `note`.
pub(super) fn check_for(
    path: &Path,
    robot_file: Option<&Path>,
    note: &mut dyn FnMut(&str),
) -> Result<(Checked, Mission), CliError> {
    let (checked, mut mission) = check_file(path)?;
    if let Some(file) = robot_file {
        for line in with_robot_timing(&mut mission, file)? {
            note(&format!("note: {line}"));
        }
    }
    Ok((checked, mission))
}

/// The mission at `path`, checked and compiled, with the timing of `robot_file` (if one is
/// given); each replaced setting is said through `note`.
pub(super) fn compile_for(
    path: &Path,
    robot_file: Option<&Path>,
    note: &mut dyn FnMut(&str),
) -> Result<(Checked, Mission, Program), CliError> {
    let Some(file) = robot_file else { return compile_file(path) };
    let (checked, mission) = check_for(path, Some(file), note)?;
    let program = program::compile(&mission);
    Ok((checked, mission, program))
}

/// A note on standard error, where it stays out of a command's output (`plan --json`).
pub(super) fn to_stderr(line: &str) {
    err_line!("{line}");
}

/// `mission` with the timing settings of the robot file at `robot_file` (its `timing:`
/// section, as `furrow calibrate --write` fits them) in place of the mission's: the run
/// plans, estimates and drives with them. A note for each setting replaced, naming the file.
/// A setting outside the range a mission may give it is refused.
pub(super) fn with_robot_timing(
    mission: &mut Mission,
    robot_file: &Path,
) -> Result<Vec<String>, CliError> {
    let file = RobotFile::load(robot_file).map_err(|e| CliError::Run(e.to_string()))?;
    let mut timing = Timing::of(&mission.robot);
    let mut notes = Vec::new();
    for (key, value) in file.timing.settings {
        let Some(setting) = Setting::ALL.into_iter().find(|s| s.key() == key) else { continue };
        let Some(robot_key) = RobotKey::ALL.into_iter().find(|k| k.yaml_key() == key) else {
            continue;
        };
        let (range, why) = robot_key.range();
        if !range.contains(&value) {
            return Err(CliError::Run(format!(
                "{}: timing.{key} is {value}; {why} (fit it again with furrow calibrate, or remove it)",
                robot_file.display()
            )));
        }
        let (before, unit) = (setting.get(&timing), setting.unit());
        if before != value {
            setting.set(&mut timing, value);
            notes.push(format!(
                "robot file {} sets {} {} {unit} (the mission says {} {unit})",
                robot_file.display(),
                setting.name(),
                tidy(value),
                tidy(before)
            ));
        }
    }
    mission.robot = timing.on(&mission.robot);
    Ok(notes)
}
