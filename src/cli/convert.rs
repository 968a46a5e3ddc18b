//! `furrow convert`: a mission printed in the other syntax (the mission language or YAML).

use std::io::{self, Write};
use std::path::PathBuf;

use super::CliError;
use super::common::{output_error, print_diagnostics};
use crate::mission::{self, Checked};

/// The arguments of `furrow convert`.
#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// A mission file (.mission or .yaml).
    file: PathBuf,
    /// The syntax to print.
    #[arg(long, value_parser = ["dsl", "yaml"])]
    to: String,
}

/// Prints the mission in `--to`'s syntax. One that does not parse is refused with its
/// syntax errors; one that parses is converted as written, whatever else a check says.
pub fn convert(args: ConvertArgs) -> Result<(), CliError> {
    let checked = mission::check_file(&args.file);
    let (raw, errors) = mission::parse(&checked.source);
    let Some(raw) = raw.filter(|_| errors.is_empty()) else {
        print_diagnostics(&Checked { diagnostics: errors, ..checked }, &[]);
        return Err(CliError::MissionErrors);
    };
    let text = match args.to.as_str() {
        "yaml" => mission::yaml::write(&raw).map_err(|e| CliError::Output(e.to_string()))?,
        _ => mission::dsl::write(&raw),
    };
    io::stdout().lock().write_all(text.as_bytes()).map_err(output_error)
}
