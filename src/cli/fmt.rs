//! `furrow fmt`: missions rewritten in the canonical layout, comments kept, each file
//! replaced atomically (mode and owner kept, a symlink's target formatted); `--check` only
//! prints the diff.

use std::path::PathBuf;

use super::CliError;
use super::common::print_diagnostics;
use crate::mission::{self, Checked, MissionError, Source, SourceMap, Syntax};

/// The arguments of `furrow fmt`.
#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    /// Mission files in the mission language (.mission).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Change nothing: print a diff of what would change and exit 1 if anything would.
    #[arg(long)]
    check: bool,
}

/// Formats each file in place (or, with `--check`, prints its diff); every file is tried,
/// each failure said as it comes, so one bad file does not hide the others'.
pub fn fmt(args: FmtArgs) -> Result<(), CliError> {
    let FmtArgs { files, check: check_only } = args;
    let mut failed = false;
    for path in &files {
        let checked = |diagnostics: Vec<MissionError>, source: Source| Checked {
            source,
            mission: None,
            map: SourceMap::default(),
            diagnostics,
        };
        if mission::syntax_of(path) == Syntax::Yaml {
            err_line!(
                "error: {}: furrow fmt formats missions in the mission language (.mission); YAML is left as written",
                path.display()
            );
            failed = true;
            continue;
        }
        // Checked before reading: a FIFO would block, and a file fmt cannot replace
        // faithfully (read-only, hard-linked) is said at once, not after formatting.
        let target = match crate::files::rewritable(path) {
            Ok(target) => target,
            Err(e) if check_only && !matches!(e, crate::files::RewriteError::NotRegular { .. }) => {
                path.to_path_buf()
            }
            Err(e) => {
                err_line!("error: {e}");
                failed = true;
                continue;
            }
        };
        // Read bounded (a mission file over the limit is refused), named as the user typed it.
        let read = crate::input::read_text(&target, crate::mission::source::MAX_MISSION_BYTES);
        let source = match read {
            Ok(text) => Source::new(path, text),
            Err(e) => {
                err_line!("error: {}: cannot read: {e}", path.display());
                failed = true;
                continue;
            }
        };
        let formatted = match mission::dsl::format_source(&source) {
            Ok(formatted) => formatted,
            Err(errors) => {
                print_diagnostics(&checked(errors, source), &[]);
                err_line!("error: {}: not formatted, nothing was changed", path.display());
                failed = true;
                continue;
            }
        };
        if formatted == source.text {
            continue;
        }
        if check_only {
            let diff = similar::TextDiff::from_lines(&source.text, &formatted);
            let name = path.display().to_string();
            // A closed pipe (`fmt --check | head`) loses the rest of the diff, not the process.
            let diff =
                diff.unified_diff().header(&name, &format!("{name} (formatted)")).to_string();
            let _ = std::io::Write::write_all(&mut std::io::stdout(), diff.as_bytes());
            failed = true;
        } else if let Err(e) = crate::files::rewrite(&target, &formatted) {
            err_line!("error: cannot write {e}; the file is unchanged");
            failed = true;
        } else {
            err_line!("formatted {}", path.display());
        }
    }
    if failed { Err(CliError::NotFormatted) } else { Ok(()) }
}
