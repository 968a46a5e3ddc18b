//! `furrow export`: a run's records made afterwards from its journal and the telemetry
//! trace beside it: an MCAP file for Foxglove, of a finished or an interrupted run.

use std::path::{Path, PathBuf};

use super::CliError;
use super::common::{Force, inputs_of, output_failure, say};
use crate::files::Named;
use crate::records::{mcap_file, telemetry};
use crate::sim::journal;

/// The arguments of `furrow export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// A run's journal (runs/NAME.journal.jsonl); its telemetry trace is read from beside it.
    journal: PathBuf,
    /// Write the run as an MCAP file for Foxglove.
    #[arg(long, value_name = "FILE")]
    mcap: PathBuf,
    #[command(flatten)]
    force: Force,
}

/// Writes the MCAP file of the run `journal` recorded.
pub fn export(args: ExportArgs) -> Result<(), CliError> {
    let ExportArgs { journal: path, mcap: out, force: Force { force } } = args;
    let header = journal::read_header(&path).map_err(|e| CliError::Journal(e.to_string()))?;
    let mission_file = Path::new(&header.mission_file);
    // The field is drawn from the mission the run was of.
    let checked = crate::mission::check_file(mission_file);
    let Some(mission) = checked.mission.clone() else {
        return Err(CliError::Journal(format!(
            "{}: the run's mission {} cannot be read now (the field is drawn from it); restore it and export again",
            path.display(),
            mission_file.display()
        )));
    };
    let trace = telemetry::beside(&path);
    // Every file the export reads is an input, the trace too: --force never replaces one.
    let mut inputs =
        vec![Named::new("the journal", &path), Named::new("its telemetry trace", &trace)];
    let read = inputs_of(mission_file, &checked);
    inputs.push(Named::new("the run's mission", read[0]));
    inputs.extend(read[1..].iter().map(|field| Named::new("its field file", field)));
    crate::files::check_distinct(&[Named::new("--mcap", &out)], &inputs).map_err(output_failure)?;
    crate::files::check_regular("--mcap", &out, mcap_file::SEEKS).map_err(output_failure)?;
    crate::files::check_output(&out, &[], force).map_err(output_failure)?;
    let now = journal::Header::new(&mission.name, mission_file, &checked.source.text, header.seed);
    if now.mission_sha256 != header.mission_sha256 {
        err_line!(
            "warning: {} changed since the run; its field is drawn as it is now\n",
            mission_file.display()
        );
    }
    let records = telemetry::read(&trace).map_err(|e| match e {
        telemetry::TelemetryError::Io { source, .. }
            if source.kind() == std::io::ErrorKind::NotFound =>
        {
            CliError::Journal(format!(
                "{}: no telemetry beside the journal ({} is missing; runs before furrow kept telemetry have none)",
                path.display(),
                trace.display()
            ))
        }
        e => CliError::Journal(e.to_string()),
    })?;
    // A trace of another mission (files copied or renamed) would draw its poses on this
    // mission's field.
    let traced = records.iter().find_map(|r| match r {
        telemetry::Record::Segment(s) if s.mission != header.mission => Some(&s.mission),
        _ => None,
    });
    if let Some(traced) = traced {
        return Err(CliError::Journal(format!(
            "{}: the telemetry beside it, {}, is of mission \"{traced}\", the journal of mission \"{}\": its poses would be drawn on the wrong field; put the run's own trace beside the journal",
            path.display(),
            trace.display(),
            header.mission
        )));
    }
    let n = crate::records::export(&records, &mission.field, &out)
        .map_err(|e| CliError::Output(e.to_string()))?;
    say(&format!("mcap: {} ({n} records of {})", out.display(), trace.display()));
    Ok(())
}
