//! The `furrow` command: parses the arguments, hands the command to [`furrow::cli`] and exits
//! with the code of how it went. Everything a command does, prints included, is in the
//! library's `cli` module; this file only wires it to the process.

use std::io::{self, IsTerminal};
use std::process::ExitCode;

use clap::Parser;
use furrow::cli::{self, Cli, Command};

fn main() -> ExitCode {
    let args = match Cli::try_parse() {
        Ok(args) => args,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(64) } else { ExitCode::SUCCESS };
        }
    };
    // Wrap diagnostics to the terminal; unwrapped into pipes and logs, so they stay greppable.
    let on_terminal = io::stderr().is_terminal();
    let _ = miette::set_hook(Box::new(move |_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(on_terminal).build())
    }));
    let result = match args.command {
        Command::Check(args) => cli::check::check(args),
        Command::Plan(args) => cli::plan::plan(args),
        Command::Sim(args) => cli::run::sim(args),
        Command::Run(args) => cli::run::run(args),
        Command::Train(args) => cli::train::train(args),
        Command::Fmt(args) => cli::fmt::fmt(args),
        Command::Convert(args) => cli::convert::convert(args),
        Command::Export(args) => cli::export::export(args),
        Command::Field(args) => cli::field::field(args),
        Command::Bench(args) => cli::bench::bench(args),
        Command::AmigaSim(args) => cli::amiga_sim::amiga_sim(args),
        Command::Calibrate(args) => cli::calibrate::calibrate(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            e.print();
            ExitCode::from(e.exit_code())
        }
    }
}
