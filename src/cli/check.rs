//! `furrow check`: every problem of each mission, its program compiled; a mission that
//! checks gets one line (samples, length, est. time, budget left) unless `--quiet`.

use std::path::PathBuf;

use super::CliError;
use super::common::{print_diagnostics, program_diagnostics, verdict};
use super::robot_timing::{RobotArg, compile_for, to_stderr};

/// The arguments of `furrow check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Mission files (.mission or .yaml).
    #[arg(required = true)]
    missions: Vec<PathBuf>,
    /// Print only problems: no line for a mission that checks.
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    robot: RobotArg,
}

/// Checks every mission; the worst of their verdicts (errors over warnings) is the exit.
pub fn check(args: CheckArgs) -> Result<(), CliError> {
    let mut worst = Ok(());
    for path in &args.missions {
        let compiled = compile_for(path, args.robot.robot.as_deref(), &mut to_stderr);
        let result = compiled.and_then(|(checked, mission, program)| {
            let extra = program_diagnostics(&mission, &program, &checked.map);
            print_diagnostics(&checked, &extra);
            let verdict = verdict(&checked, &extra);
            // A mission that checks (warnings or not) says what it will do, in one line.
            if !args.quiet && !matches!(verdict, Err(CliError::MissionErrors)) {
                let summary = crate::program::text::summary(&program, &mission);
                println!("{}: {summary}", path.display());
            }
            verdict
        });
        worst = match (worst, result) {
            (Err(CliError::MissionErrors), _) | (_, Err(CliError::MissionErrors)) => {
                Err(CliError::MissionErrors)
            }
            (Err(e), _) | (_, Err(e)) => Err(e),
            (Ok(()), Ok(())) => Ok(()),
        };
    }
    worst
}
