//! Writing what furrow produces without losing what the user wrote.
//!
//! One rule for every output flag (`--json`, `--geojson`, `--plot`): an output is written to
//! a temporary file beside it and renamed into place, so a crash leaves the old file or the
//! new one, never half of one; it never replaces a file the command reads (the mission, its
//! field, a batch); and it does not replace an existing file unless the user says `--force`.
//! A device or FIFO (`--json /dev/stdout`) is written to directly: that replaces nothing.
//! Journals and checkpoints are records, not reports: they are never replaced at all.
//! Before anything is written an output's folder must exist and take a new file, so a
//! command fails at its start, naming the folder, not after its work.
//!
//! A command with several outputs (a run's journal, sample log, trace, MCAP file and report)
//! checks them together first (`outputs`): no two of them one file, none an input, `--force`
//! or not; and what a run makes before it starts is removed again if it cannot start.
//!
//! `furrow fmt` rewrites a mission in place: the file's mode and owner are kept, a symlink's
//! target is formatted (the link stays a link), and files that cannot be replaced faithfully
//! (read-only, hard-linked, not regular) are refused with the reason.

use std::io::{self, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

mod outputs;
pub use outputs::{Named, Provisional, check_distinct, check_regular, check_writable, is_stream};

/// Why an output was not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path} is an input of this command; write the output to another file")]
    IsInput { path: String },
    #[error("{path} exists; add --force to replace it, or choose another file")]
    Exists { path: String },
    #[error("{what} {path} is an input of this command ({input}); write it to another file")]
    IsNamedInput { what: String, path: String, input: String },
    #[error(
        "{what} {path} is also {first}: each output of a run needs a file of its own (--force replaces an old output, never another of the same run); choose another file for one of them"
    )]
    Same { what: String, path: String, first: String },
    #[error("{what} {path} is {kind}; {why}: give the path of a file")]
    NotAFile { what: String, path: String, kind: &'static str, why: &'static str },
    #[error(
        "the folder {folder} does not exist; make it (mkdir -p {folder}) or write {path} elsewhere"
    )]
    NoFolder { path: String, folder: String },
    #[error("{path} cannot be written: {folder} {why}")]
    NotWritable { path: String, folder: String, why: String },
    #[error("{path}: {source}")]
    Io { path: String, source: io::Error },
}

/// Why `fmt` leaves a file as it is.
#[derive(Debug, thiserror::Error)]
pub enum RewriteError {
    #[error("{path} is not a regular file ({what}); fmt rewrites mission files only")]
    NotRegular { path: String, what: &'static str },
    #[error("{path} is read-only; make it writable (chmod u+w) to format it")]
    ReadOnly { path: String },
    #[error(
        "{path} has {links} hard links; fmt replaces a file atomically, which would split them: format a copy, or break the link first (`furrow fmt --check` shows the change)"
    )]
    HardLinked { path: String, links: u64 },
    #[error("{path}: {source}")]
    Io { path: String, source: io::Error },
}

/// Whether two paths name the same file (same device and inode).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether an output may go to `path`, by the rule in the module doc; a command checks
/// before its work, so a long run is not lost to an output it cannot write.
pub fn check_output(path: &Path, inputs: &[&Path], force: bool) -> Result<(), OutputError> {
    check_output_to(path, inputs, force, false)
}

/// [`check_output`] for an output whose folder the command makes (with `folder_made`) when
/// it writes it.
pub fn check_output_to(
    path: &Path,
    inputs: &[&Path],
    force: bool,
    folder_made: bool,
) -> Result<(), OutputError> {
    let name = || path.display().to_string();
    if inputs.iter().any(|input| same_file(path, input)) {
        return Err(OutputError::IsInput { path: name() });
    }
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() && !force => Err(OutputError::Exists { path: name() }),
        _ => check_writable(path, folder_made),
    }
}

/// Writes an output of a command that reads `inputs`, by the rule in the module doc.
pub fn write_output(
    path: &Path,
    bytes: &[u8],
    inputs: &[&Path],
    force: bool,
) -> Result<(), OutputError> {
    check_output(path, inputs, force)?;
    let io_error = |source| OutputError::Io { path: path.display().to_string(), source };
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        // A device or a FIFO: a stream, nothing to replace.
        let mut file = std::fs::OpenOptions::new().write(true).open(path).map_err(io_error)?;
        return file.write_all(bytes).map_err(io_error);
    }
    // Without --force the rename refuses a file that appeared since the check above.
    replace(path, bytes, None, !force).map_err(|e| match e.kind() {
        io::ErrorKind::AlreadyExists => OutputError::Exists { path: path.display().to_string() },
        _ => io_error(e),
    })
}

/// Writes `bytes` to a temporary file in `path`'s folder and renames it over `path`.
/// `keep` is the metadata of the file replaced, whose mode and owner the new one takes;
/// `no_clobber` refuses to replace a file at all.
fn replace(
    path: &Path,
    bytes: &[u8],
    keep: Option<&std::fs::Metadata>,
    no_clobber: bool,
) -> io::Result<()> {
    let dir = folder_of(path);
    // A new file gets the mode any program's new file gets (0666 less the umask), not the
    // temporary file's 0600: a field file or a plan is for the team to read.
    use std::os::unix::fs::PermissionsExt;
    let mut tmp = tempfile::Builder::new()
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
        // The error names the folder, not the temporary file that was never made.
        .map_err(|e| io::Error::new(e.kind(), format!("in {}: {}", dir.display(), e.kind())))?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    if let Some(m) = keep {
        std::fs::set_permissions(tmp.path(), m.permissions())?;
        // Only root can give a file away; for anyone else the owner is already theirs.
        if m.uid() != tmp.as_file().metadata()?.uid() || m.gid() != tmp.as_file().metadata()?.gid()
        {
            std::os::unix::fs::chown(tmp.path(), Some(m.uid()), Some(m.gid()))?;
        }
    }
    if no_clobber {
        tmp.persist_noclobber(path).map_err(|e| e.error)?;
    } else {
        tmp.persist(path).map_err(|e| e.error)?;
    }
    Ok(())
}

/// The folder a file goes in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// The file `fmt` reads and rewrites for `path`: a symlink's target (resolved), checked to
/// be a regular, writable file with one link. Returns the path to read and replace.
pub fn rewritable(path: &Path) -> Result<PathBuf, RewriteError> {
    let name = || path.display().to_string();
    let io_error = |source| RewriteError::Io { path: name(), source };
    let target = std::fs::canonicalize(path).map_err(io_error)?;
    let m = std::fs::metadata(&target).map_err(io_error)?;
    if !m.is_file() {
        let what = if m.is_dir() { "a directory" } else { "a device, FIFO or socket" };
        return Err(RewriteError::NotRegular { path: name(), what });
    }
    if m.permissions().readonly() {
        return Err(RewriteError::ReadOnly { path: name() });
    }
    if m.nlink() > 1 {
        return Err(RewriteError::HardLinked { path: name(), links: m.nlink() });
    }
    Ok(target)
}

/// Replaces the file at `target` (from [`rewritable`]) with `text` atomically, keeping its
/// mode and owner.
pub fn rewrite(target: &Path, text: &str) -> Result<(), RewriteError> {
    let io_error = |source| RewriteError::Io { path: target.display().to_string(), source };
    let m = std::fs::metadata(target).map_err(io_error)?;
    replace(target, text.as_bytes(), Some(&m), false).map_err(io_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn an_output_never_replaces_an_input_and_replaces_others_only_when_forced() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mission = dir.path().join("m.mission");
        std::fs::write(&mission, "mission m\n").expect("write");
        let err = write_output(&mission, b"{}", &[&mission], true).expect_err("an input");
        assert!(matches!(err, OutputError::IsInput { .. }), "{err}");
        // The same file by another name is still the input.
        let other_name = dir.path().join(".").join("m.mission");
        assert!(write_output(&other_name, b"{}", &[&mission], true).is_err());
        assert_eq!(std::fs::read_to_string(&mission).expect("read"), "mission m\n");

        let report = dir.path().join("r.json");
        write_output(&report, b"1", &[&mission], false).expect("new file");
        let err = write_output(&report, b"2", &[&mission], false).expect_err("exists");
        assert!(err.to_string().contains("--force"), "{err}");
        write_output(&report, b"3", &[&mission], true).expect("forced");
        assert_eq!(std::fs::read_to_string(&report).expect("read"), "3");
        // A device is a stream: written, not replaced.
        write_output(Path::new("/dev/null"), b"x", &[], false).expect("/dev/null");
    }

    #[test]
    fn rewriting_keeps_mode_and_formats_a_symlinks_target() {
        let dir = tempfile::tempdir().expect("tempdir");
        let real = dir.path().join("real.mission");
        std::fs::write(&real, "old").expect("write");
        std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).expect("chmod");
        let link = dir.path().join("link.mission");
        std::os::unix::fs::symlink(&real, &link).expect("symlink");
        let target = rewritable(&link).expect("rewritable");
        rewrite(&target, "new").expect("rewrite");
        assert!(std::fs::symlink_metadata(&link).expect("lstat").file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&real).expect("read"), "new");
        let mode = std::fs::metadata(&real).expect("stat").permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
    }

    #[test]
    fn read_only_hard_linked_and_special_files_are_not_rewritten() {
        let dir = tempfile::tempdir().expect("tempdir");
        let ro = dir.path().join("ro.mission");
        std::fs::write(&ro, "x").expect("write");
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).expect("chmod");
        assert!(matches!(rewritable(&ro), Err(RewriteError::ReadOnly { .. })));
        let a = dir.path().join("a.mission");
        std::fs::write(&a, "x").expect("write");
        std::fs::hard_link(&a, dir.path().join("b.mission")).expect("link");
        assert!(matches!(rewritable(&a), Err(RewriteError::HardLinked { links: 2, .. })));
        assert!(matches!(rewritable(dir.path()), Err(RewriteError::NotRegular { .. })));
        assert!(matches!(rewritable(Path::new("/dev/null")), Err(RewriteError::NotRegular { .. })));
    }
}
