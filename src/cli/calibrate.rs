//! `furrow calibrate JOURNAL... [--mission M] [--write ROBOT.yaml] [--json]`: the robot's
//! timing settings fitted to what its runs took (`crate::calibrate`), printed before and
//! after with their spreads, the estimate's error on those runs before and after, and a
//! `robot:` block for a mission; `--write` puts the fitted settings into a robot file's
//! `timing:` section (atomically, the rest of the file kept as written).

use std::path::{Path, PathBuf};

use serde_json::json;

use super::CliError;
use super::common::{ROBOT_WITHOUT_MISSION, check_file, output_failure, say};
use crate::amiga::config::{RobotFile, with_timing_section};
use crate::calibrate::{self, EstimateError, Fit, Journaled, Outcome, Setting};
use crate::mission::raw::RobotKey;
use crate::robot::Robot;
use crate::sim::journal::SIMULATOR;

/// The arguments of `furrow calibrate`.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    /// Journals of runs of one robot (runs/NAME.journal.jsonl), simulated or real.
    #[arg(required = true, value_name = "JOURNAL")]
    journals: Vec<PathBuf>,
    /// Start from this mission's robot (its `robot:` block) instead of the settings the
    /// journals' runs planned with.
    #[arg(long, value_name = "MISSION")]
    mission: Option<PathBuf>,
    /// Write the fitted settings into this robot file's `timing:` section (made if it does
    /// not exist); a run with `--vehicle` on it then plans and drives with them.
    #[arg(long, value_name = "ROBOT_FILE")]
    write: Option<PathBuf>,
    /// Print the fit as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Fits the robot's timing settings to the journals' runs.
pub fn calibrate(args: CalibrateArgs) -> Result<(), CliError> {
    let CalibrateArgs { journals, mission, write, json } = args;
    let mut read = Vec::new();
    for path in &journals {
        let journaled = calibrate::read_journal(path).map_err(journal_error)?;
        read.push((path.display().to_string(), journaled));
    }
    calibrate::same_vehicle(&read).map_err(journal_error)?;
    let before = robot_before(mission.as_deref(), &read)?;
    let phases: Vec<_> = read.iter().flat_map(|(_, j)| j.phases.iter().cloned()).collect();
    let interrupted: usize = read.iter().map(|(_, j)| j.interrupted).sum();
    let fit = calibrate::fit(&phases, &before, &range).map_err(journal_error)?;
    let vehicle = read[0].1.vehicle.clone();
    if json {
        say(&serde_json::to_string_pretty(&as_json(&fit, &vehicle, interrupted))
            .unwrap_or_default());
    } else {
        say(&text(&fit, &vehicle, journals.len(), interrupted));
    }
    if let Some(robot_file) = write {
        let note = write_robot_file(&robot_file, &fit, &vehicle, &journals)?;
        if !json {
            say(&note);
        }
    }
    Ok(())
}

fn journal_error(e: calibrate::CalibrateError) -> CliError {
    CliError::Journal(e.to_string())
}

/// The mission analysis's range of a setting: the one `furrow check` holds a mission to.
fn range(s: Setting) -> (std::ops::RangeInclusive<f64>, &'static str) {
    let key = match s {
        Setting::SpeedMps => RobotKey::SpeedMps,
        Setting::ReverseSpeedMps => RobotKey::ReverseSpeedMps,
        Setting::AccelMps2 => RobotKey::AccelMps2,
        Setting::YawRateDps => RobotKey::YawRateDps,
        Setting::DwellS => RobotKey::DwellS,
    };
    key.range()
}

/// The robot the fit starts from: the mission's, else the first journal's header's timing.
fn robot_before(mission: Option<&Path>, read: &[(String, Journaled)]) -> Result<Robot, CliError> {
    if let Some(path) = mission {
        let (_, mission) = check_file(path)?;
        return Ok(mission.robot);
    }
    let (path, first) = &read[0];
    match first.timing {
        Some(timing) => Ok(timing.on(&ROBOT_WITHOUT_MISSION)),
        None => Err(CliError::Journal(format!(
            "{path}'s header does not say which robot settings the run planned with; give the mission's with --mission MISSION"
        ))),
    }
}

/// A value as a person and a YAML file read it: four significant digits, no trailing zeros.
pub(super) fn tidy(value: f64) -> String {
    significant(value, 4)
}

/// `value` to `digits` significant digits, no trailing zeros.
fn significant(value: f64, digits: i32) -> String {
    if !value.is_finite() || value == 0.0 {
        return format!("{value}");
    }
    let digits = (digits - 1 - value.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let text = format!("{value:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn vehicle_name(vehicle: &str) -> String {
    if vehicle == SIMULATOR {
        "the simulator".into()
    } else {
        format!("the robot `{}`", vehicle.escape_debug())
    }
}

fn error_line(e: &EstimateError) -> String {
    format!(
        "{} estimated for {} driven ({:+.2} %), RMS {:.2} s a phase",
        crate::units::duration(e.estimate_s),
        crate::units::duration(e.actual_s),
        e.total_percent(),
        e.rms_s
    )
}

/// The fit for a person.
fn text(fit: &Fit, vehicle: &str, journals: usize, interrupted: usize) -> String {
    let mut out = format!(
        "calibrated from {journals} journal{} of {}: {} clean phases ({interrupted} interrupted left out)\n",
        if journals == 1 { "" } else { "s" },
        vehicle_name(vehicle),
        fit.phases
    );
    for f in &fit.settings {
        let (name, unit) = (f.setting.name(), f.setting.unit());
        let line = match &f.outcome {
            Outcome::Fitted { spread: Some(s) } => {
                format!("{} -> {} ± {} {unit}", tidy(f.before), tidy(f.after), significant(*s, 2))
            }
            Outcome::Fitted { spread: None } => format!(
                "{} -> {} {unit} (its spread is unknown: the phases cannot tell it from the others)",
                tidy(f.before),
                tidy(f.after)
            ),
            Outcome::OutOfRange { range, why } => format!(
                "{} {unit} kept: the fit gives {} {unit}, at or past the end of {}..{} ({why}); not written",
                tidy(f.before),
                tidy(f.after),
                tidy(*range.start()),
                tidy(*range.end())
            ),
            Outcome::Kept { why } => format!("{} {unit} kept: {why}", tidy(f.before)),
        };
        out.push_str(&format!("  {name:<14} {line}\n"));
    }
    out.push_str(&format!("estimate before: {}\n", error_line(&fit.error_before)));
    out.push_str(&format!("estimate after:  {}\n", error_line(&fit.error_after)));
    out.push_str("for a mission (its robot: block):\n");
    out.push_str(&robot_block(fit, "robot:", "  "));
    out.trim_end().to_string()
}

/// The fitted timing as a YAML block under `head`: every setting, kept ones commented so.
fn robot_block(fit: &Fit, head: &str, indent: &str) -> String {
    let mut out = format!("{head}\n");
    for f in &fit.settings {
        let value = tidy(f.setting.get(&fit.after));
        let note = match f.outcome {
            Outcome::Fitted { .. } => String::new(),
            Outcome::OutOfRange { .. } => "  # kept: the fit is out of range".into(),
            Outcome::Kept { why } => format!("  # kept: {why}"),
        };
        out.push_str(&format!("{indent}{}: {value}{note}\n", f.setting.key()));
    }
    out
}

fn as_json(fit: &Fit, vehicle: &str, interrupted: usize) -> serde_json::Value {
    let settings: Vec<_> = fit
        .settings
        .iter()
        .map(|f| {
            let (outcome, spread, why) = match &f.outcome {
                Outcome::Fitted { spread } => ("fitted", *spread, None),
                Outcome::OutOfRange { why, .. } => ("out_of_range", None, Some(*why)),
                Outcome::Kept { why } => ("kept", None, Some(*why)),
            };
            json!({"key": f.setting.key(), "before": f.before, "after": f.after,
                "outcome": outcome, "spread": spread, "why": why})
        })
        .collect();
    let error = |e: &EstimateError| {
        json!({"estimate_s": e.estimate_s, "actual_s": e.actual_s,
            "total_percent": e.total_percent(), "rms_s": e.rms_s})
    };
    let robot: serde_json::Map<String, serde_json::Value> =
        Setting::ALL.iter().map(|s| (s.key().to_string(), json!(s.get(&fit.after)))).collect();
    json!({"vehicle": vehicle, "phases": fit.phases, "interrupted": interrupted,
        "settings": settings, "error_before": error(&fit.error_before),
        "error_after": error(&fit.error_after), "robot": robot})
}

/// The `timing:` section of a robot file: the settings fitted in range (a kept one is the
/// mission's, not the robot's, so it stays the mission's to say).
fn timing_section(fit: &Fit, journals: usize) -> Option<String> {
    let fitted: Vec<_> =
        fit.settings.iter().filter(|f| matches!(f.outcome, Outcome::Fitted { .. })).collect();
    if fitted.is_empty() {
        return None;
    }
    let mut out = format!(
        "timing:  # fitted by furrow calibrate from {} phases of {journals} journal{}\n",
        fit.phases,
        if journals == 1 { "" } else { "s" }
    );
    for f in fitted {
        out.push_str(&format!("  {}: {}\n", f.setting.key(), tidy(f.after)));
    }
    Some(out)
}

/// Writes the fit's `timing:` section into the robot file at `path`, atomically: an existing
/// file keeps everything else as written (it must be a robot file before and after); a new
/// one is a robot file for the journals' robot with the Amiga's default services.
fn write_robot_file(
    path: &Path,
    fit: &Fit,
    vehicle: &str,
    journals: &[PathBuf],
) -> Result<String, CliError> {
    let shown = path.display();
    let Some(section) = timing_section(fit, journals.len()) else {
        return Err(CliError::Journal(format!(
            "no setting was fitted within its range, so nothing was written to {shown}"
        )));
    };
    let invalid = |why: String| CliError::Journal(format!("{shown}: {why}; it was not changed"));
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    if !path.exists() {
        let name = if vehicle == SIMULATOR {
            path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or("robot".into())
        } else {
            vehicle.to_string()
        };
        let text = new_robot_file(&name, &section);
        RobotFile::parse(&text, &base).map_err(invalid)?;
        let inputs: Vec<&Path> = journals.iter().map(PathBuf::as_path).collect();
        crate::files::write_output(path, text.as_bytes(), &inputs, false)
            .map_err(output_failure)?;
        return Ok(format!("made the robot file {shown} with the fitted timing"));
    }
    RobotFile::load(path).map_err(|e| CliError::Journal(format!("{e}; it was not changed")))?;
    let target = crate::files::rewritable(path).map_err(|e| CliError::Output(e.to_string()))?;
    let text = std::fs::read_to_string(&target).map_err(|e| invalid(e.to_string()))?;
    let edited = with_timing_section(&text, &section);
    RobotFile::parse(&edited, &base).map_err(invalid)?;
    crate::files::rewrite(&target, &edited).map_err(|e| CliError::Output(e.to_string()))?;
    Ok(format!("wrote the fitted timing into {shown}'s timing: section"))
}

/// A new robot file: the robot's name, the Amiga's services where a robot file says them
/// first (furrow on the brain), and `section`.
fn new_robot_file(name: &str, section: &str) -> String {
    let quoted = serde_json::to_string(name).unwrap_or_else(|_| "\"robot\"".into());
    format!(
        "# A robot file made by `furrow calibrate --write`, for `furrow run MISSION --vehicle\n\
         # THIS_FILE`: check the amiga section (the Amiga's own services, as on its brain)\n\
         # before driving; robots/amiga.yaml describes every section.\n\
         name: {quoted}\n\
         amiga:\n  host: localhost\n  canbus_port: 6001\n  filter_port: 20001\n\
         {section}"
    )
}
