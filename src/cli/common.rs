//! What several commands share: compiling a mission file with its diagnostics printed, the
//! exit verdict of a compiled mission, the robot of the commands without a mission, the
//! batch input, and stdout lines that survive a closed pipe.

use std::fs::File;
use std::io::{self, BufReader, IsTerminal, Write};
use std::path::Path;

use super::CliError;
use crate::batch::BatchFileError;
use crate::mission::{self, Checked, Mission, MissionError, MissionErrorKind, Severity, SourceMap};
use crate::program::{self, Outcome, Program};

/// `--force`, for every command that writes an output file.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct Force {
    /// Replace an existing output file (--json, --geojson, --plot); an input, or another
    /// output of the same command, is never replaced.
    #[arg(long)]
    pub force: bool,
}

/// The robot of the commands that plan without a mission (`plan --field`, `plan --batch`,
/// `bench`): the Amiga profile a mission starts from, as their help says.
pub(super) const ROBOT_WITHOUT_MISSION: crate::robot::Robot = crate::robot::Robot::AMIGA;

pub(super) fn output_error(e: io::Error) -> CliError {
    CliError::Output(e.to_string())
}

pub(super) fn output_failure(e: crate::files::OutputError) -> CliError {
    CliError::Output(e.to_string())
}

/// Writes each JSON value (GeoJSON layers) to its file, pretty, by the outputs' rule.
pub(super) fn write_json_files(
    files: &[(&Path, &serde_json::Value)],
    inputs: &[&Path],
    force: bool,
) -> Result<(), CliError> {
    for (file, value) in files {
        let text =
            serde_json::to_string_pretty(value).map_err(|e| CliError::Output(e.to_string()))?;
        crate::files::write_output(file, (text + "\n").as_bytes(), inputs, force)
            .map_err(output_failure)?;
    }
    Ok(())
}

/// Prints a file's diagnostics to stderr: coloured and wrapped on a terminal (unless
/// NO_COLOR is set), plain and unwrapped into pipes.
pub(super) fn print_diagnostics(checked: &Checked, extra: &[MissionError]) {
    let all: Vec<MissionError> = checked.diagnostics.iter().chain(extra).cloned().collect();
    if all.is_empty() {
        return;
    }
    let terminal = io::stderr().is_terminal();
    let color = terminal && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let width = terminal.then(|| terminal_width().unwrap_or(100));
    err_text!("{}", mission::render(&checked.source, &all, color, width));
    let errors = all.iter().filter(|d| d.severity() == Severity::Error).count();
    let warnings = all.len() - errors;
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let name = checked.source.name();
    match (errors, warnings) {
        (0, w) => err_line!("warning: {name}: {}", count(w, "warning")),
        (e, 0) => err_line!("error: {name}: {}", count(e, "error")),
        (e, w) => err_line!("error: {name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}

/// The terminal's width from $COLUMNS, where the shell exports it.
fn terminal_width() -> Option<usize> {
    std::env::var("COLUMNS").ok()?.parse().ok()
}

/// The diagnostics a compiled program adds: skipped samples (warnings), an abort, a mission
/// none of whose samples can be reached, and a budget it does not keep (errors).
pub(super) fn program_diagnostics(
    mission: &Mission,
    program: &Program,
    map: &SourceMap,
) -> Vec<MissionError> {
    let mut out: Vec<MissionError> = program
        .steps
        .iter()
        .filter_map(|step| {
            let span = map.samples.get(step.sample).copied().unwrap_or_default();
            let (row, y_m, index) = (step.row, step.y_m, step.sample + 1);
            let kind = match &step.outcome {
                Outcome::Skipped { why } => {
                    MissionErrorKind::Skipped { index, row, y_m, why: why.clone() }
                }
                Outcome::Failed { why } => {
                    MissionErrorKind::Aborts { index, row, y_m, why: why.clone() }
                }
                Outcome::Planned(_) => return None,
            };
            Some(MissionError::new(span, kind))
        })
        .collect();
    let samples = mission.samples.len();
    if samples > 0 && program.totals.planned == 0 && program.aborted_at.is_none() {
        let kind = MissionErrorKind::NothingReachable { samples };
        out.push(MissionError::new(map.mission, kind));
    }
    let span = map.budget.unwrap_or_default();
    if let Some(over) = program::over_budget(mission, program) {
        out.push(MissionError::new(span, over_budget_kind(mission, &over)));
    } else if let Some((needed_s, budget_s)) = program::near_budget(mission, program) {
        let say = crate::units::duration;
        let (needed, budget, margin) = (say(needed_s), say(budget_s), say(budget_s - needed_s));
        out.push(MissionError::new(span, MissionErrorKind::NearBudget { needed, budget, margin }));
    }
    out
}

/// An [`program::OverBudget`] in words: what the program takes, the budget, and the first
/// few samples to leave out.
fn over_budget_kind(mission: &Mission, over: &program::OverBudget) -> MissionErrorKind {
    use crate::mission::Budget;
    let (needed, budget) = match over.budget {
        Budget::DurationS(s) => (crate::units::duration(over.needed), crate::units::duration(s)),
        Budget::LengthM(m) => (crate::units::metres(over.needed), crate::units::metres(m)),
    };
    const NAMED: usize = 5;
    let mut names: Vec<String> = over
        .left_out
        .iter()
        .take(NAMED)
        .map(|&i| {
            let s = &mission.samples[i];
            let at = format!("row {} at {} m", s.row, s.y_m);
            match &s.label {
                Some(label) => format!("\"{label}\" ({at})"),
                None => at,
            }
        })
        .collect();
    if over.left_out.len() > NAMED {
        names.push(format!("{} more", over.left_out.len() - NAMED));
    }
    let mut leave_out = names.join(", ");
    if mission.order != crate::mission::Order::Fastest {
        leave_out.push_str("; or try `order fastest`");
    }
    MissionErrorKind::OverBudget {
        needed,
        budget,
        fit: over.fit.len(),
        samples: over.fit.len() + over.left_out.len(),
        leave_out,
    }
}

/// Checks one mission file; prints its diagnostics when it has errors. `Err` carries the
/// exit.
pub(super) fn check_file(path: &Path) -> Result<(Checked, Mission), CliError> {
    let checked = mission::check_file(path);
    let Some(m) = checked.mission.clone() else {
        print_diagnostics(&checked, &[]);
        return Err(CliError::MissionErrors);
    };
    Ok((checked, m))
}

/// Checks and compiles one mission file; prints its diagnostics when it has errors. `Err`
/// carries the exit.
pub(super) fn compile_file(path: &Path) -> Result<(Checked, Mission, Program), CliError> {
    let (checked, m) = check_file(path)?;
    let program = program::compile(&m);
    Ok((checked, m, program))
}

/// Exit status of a compiled mission: errors (abort) first, then warnings.
pub(super) fn verdict(checked: &Checked, extra: &[MissionError]) -> Result<(), CliError> {
    let all = checked.diagnostics.iter().chain(extra);
    let (mut errors, mut warnings) = (0, 0);
    for d in all {
        match d.severity() {
            Severity::Error => errors += 1,
            Severity::Warning => warnings += 1,
        }
    }
    if errors > 0 {
        Err(CliError::MissionErrors)
    } else if warnings > 0 {
        Err(CliError::MissionWarnings)
    } else {
        Ok(())
    }
}

/// The files a mission command reads: the mission and its field file (if not shipped).
pub(super) fn inputs_of<'a>(path: &'a Path, checked: &'a Checked) -> Vec<&'a Path> {
    std::iter::once(path).chain(checked.map.field_file.as_deref()).collect()
}

/// A batch input: the file at `path`, or standard input for `-`.
pub(super) fn open(path: &str) -> Result<Box<dyn io::BufRead>, CliError> {
    if path == "-" {
        return Ok(Box::new(io::stdin().lock()));
    }
    let file =
        File::open(path).map_err(|source| BatchFileError::Io { path: path.to_string(), source })?;
    Ok(Box::new(BufReader::new(file)))
}

/// Progress goes to stdout; a closed pipe (`| head`) must not stop the run.
pub(super) fn say(text: &str) {
    let _ = writeln!(io::stdout(), "{text}");
}
