//! A command's outputs checked together before it writes any, and the files a run makes
//! before it starts, removed again if it does not start.
//!
//! Two names are one file when they lead to the same place: an existing file by its device
//! and inode (a symlink or a hard link is the file it leads to), a file still to be made by
//! its folder's canonical path and its name (`out/x`, `./out/x` and `/abs/out/x` are one
//! place, before `out/` exists too). A character device (`/dev/null`, a terminal) is a
//! stream that takes each output whole in turn, so it may take more than one.

use std::io;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Component, Path, PathBuf};

use super::{OutputError, folder_of};

/// A file a command reads or writes, and what it is to the command, for errors (`--mcap`,
/// `the telemetry trace`, `the mission`).
#[derive(Debug, Clone)]
pub struct Named {
    pub what: String,
    pub path: PathBuf,
}

impl Named {
    pub fn new(what: impl Into<String>, path: &Path) -> Named {
        Named { what: what.into(), path: path.to_path_buf() }
    }
}

/// Where a file is: see the module doc.
#[derive(Debug, PartialEq, Eq)]
enum Place {
    Inode(u64, u64),
    Path(PathBuf),
}

/// The place of `path`; none for a character device.
fn place(path: &Path) -> Option<Place> {
    match std::fs::metadata(path) {
        Ok(m) if m.file_type().is_char_device() => None,
        Ok(m) => Some(Place::Inode(m.dev(), m.ino())),
        Err(_) => Some(Place::Path(resolved(path))),
    }
}

/// `path` with its longest existing ancestor made canonical and the rest, still to be made,
/// read as written (`..` there takes back the name before it, as it will once that is made).
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let parts: Vec<Component> = absolute.components().collect();
    for k in (1..=parts.len()).rev() {
        let Ok(mut found) = std::fs::canonicalize(parts[..k].iter().collect::<PathBuf>()) else {
            continue;
        };
        for part in &parts[k..] {
            match part {
                Component::ParentDir => {
                    found.pop();
                }
                Component::CurDir => {}
                other => found.push(other),
            }
        }
        return found;
    }
    absolute
}

/// Refuses any two of `outputs` that are one file, and any output that is one of `inputs`,
/// `--force` or not: it replaces an old output, never an input or another output of the same
/// command. Checked before anything is written; the first output named keeps its file.
pub fn check_distinct(outputs: &[Named], inputs: &[Named]) -> Result<(), OutputError> {
    let places: Vec<Option<Place>> = outputs.iter().map(|o| place(&o.path)).collect();
    let inputs: Vec<(&Named, Option<Place>)> =
        inputs.iter().map(|input| (input, place(&input.path))).collect();
    for (i, output) in outputs.iter().enumerate() {
        let Some(here) = &places[i] else { continue };
        let path = output.path.display().to_string();
        if let Some((input, _)) = inputs.iter().find(|(_, p)| p.as_ref() == Some(here)) {
            let input = input.what.clone();
            return Err(OutputError::IsNamedInput { what: output.what.clone(), path, input });
        }
        if let Some(j) = (0..i).find(|&j| places[j].as_ref() == Some(here)) {
            let first = outputs[j].what.clone();
            return Err(OutputError::Same { what: output.what.clone(), path, first });
        }
    }
    Ok(())
}

/// Whether `path` is a device, FIFO or socket: a stream, written to directly.
pub fn is_stream(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Refuses a device, FIFO, socket or folder where a record needs a regular file (`why`:
/// what is done to it that a stream cannot take); a path with nothing there yet is a file
/// to be made.
pub fn check_regular(what: &str, path: &Path, why: &'static str) -> Result<(), OutputError> {
    let Ok(m) = std::fs::metadata(path) else { return Ok(()) };
    let t = m.file_type();
    let kind = match () {
        _ if t.is_file() => return Ok(()),
        _ if t.is_dir() => "a folder",
        _ if t.is_fifo() => "a FIFO",
        _ if t.is_socket() => "a socket",
        _ => "a device",
    };
    let (what, path) = (what.to_string(), path.display().to_string());
    Err(OutputError::NotAFile { what, path, kind, why })
}

/// Whether `path` can be written, tried without changing anything: an existing file is
/// opened for writing (not cut), else a file is made and removed in its folder, which must
/// exist (with `folder_made`, the command makes it: its nearest existing ancestor is tried).
/// A device or FIFO is a stream and is not tried (opening a FIFO waits for its reader).
pub fn check_writable(path: &Path, folder_made: bool) -> Result<(), OutputError> {
    let name = || path.display().to_string();
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            let why = "is a folder".to_string();
            return Err(OutputError::NotWritable { path: name(), folder: name(), why });
        }
        Ok(m) if m.is_file() => {
            return std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map(drop)
                .map_err(|source| OutputError::Io { path: name(), source });
        }
        Ok(_) => return Ok(()),
        Err(_) => {}
    }
    let mut folder = folder_of(path);
    if folder_made {
        while std::fs::symlink_metadata(folder).is_err()
            && let Some(parent) = folder.parent().filter(|p| !p.as_os_str().is_empty())
        {
            folder = parent;
        }
    }
    let shown = || folder.display().to_string();
    match std::fs::metadata(folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            let why = "is not a folder".to_string();
            return Err(OutputError::NotWritable { path: name(), folder: shown(), why });
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(OutputError::NoFolder { path: name(), folder: shown() });
        }
        Err(e) => {
            let why = format!("cannot be read ({})", e.kind());
            return Err(OutputError::NotWritable { path: name(), folder: shown(), why });
        }
    }
    match tempfile::Builder::new().prefix(".furrow-").tempfile_in(folder) {
        Ok(probe) => probe.close().map_err(|source| OutputError::Io { path: name(), source }),
        Err(e) => {
            let why = format!("takes no new file ({})", e.kind());
            Err(OutputError::NotWritable { path: name(), folder: shown(), why })
        }
    }
}

/// The files (and folders) a run makes before it starts. Dropped without [`keep`]
/// (the run could not start), it removes them again, so a run that could not start leaves
/// nothing behind: no empty journal that blocks the next run, no log of a run that never was.
///
/// [`keep`]: Provisional::keep
#[derive(Debug, Default)]
pub struct Provisional {
    files: Vec<PathBuf>,
    folders: Vec<PathBuf>,
    kept: bool,
}

impl Provisional {
    /// `path` is about to be made: if nothing is there now, whatever is there after (if only
    /// an empty file left by a failed write) is this run's.
    pub fn making(&mut self, path: &Path) {
        if std::fs::symlink_metadata(path).is_err() && !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
    }

    /// `path` was made anew over an old output (`--force`): its old content is gone, what
    /// it holds now is this run's.
    pub fn made(&mut self, path: &Path) {
        if !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
    }

    /// Makes the folder `dir` and any missing above it, as this run's.
    pub fn make_folder(&mut self, dir: &Path) -> io::Result<()> {
        let missing: Vec<PathBuf> = dir
            .ancestors()
            .filter(|d| !d.as_os_str().is_empty())
            .take_while(|d| std::fs::symlink_metadata(d).is_err())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(dir)?;
        // Deepest first: the order they are removed in.
        self.folders.extend(missing);
        Ok(())
    }

    /// The run started: what it made is its record.
    pub fn keep(mut self) {
        self.kept = true;
    }
}

impl Drop for Provisional {
    fn drop(&mut self) {
        if self.kept {
            return;
        }
        for file in self.files.iter().rev() {
            let _ = std::fs::remove_file(file);
        }
        // Only an empty folder is removed: nothing of anyone else's goes with it.
        for folder in &self.folders {
            let _ = std::fs::remove_dir(folder);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(what: &str, path: &Path) -> Named {
        Named::new(what, path)
    }

    #[test]
    fn two_names_of_one_file_are_refused_and_devices_are_streams() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.csv");
        // Not made yet: one place however it is written, its folder missing too.
        let dotted = dir.path().join(".").join("a.csv");
        let err = check_distinct(&[named("--samples", &a), named("--mcap", &dotted)], &[])
            .expect_err("the same file");
        assert!(matches!(&err, OutputError::Same { first, .. } if first == "--samples"), "{err}");
        let deep = dir.path().join("out/x.mcap");
        let again = dir.path().join("out/../out/x.mcap");
        assert!(check_distinct(&[named("a", &deep), named("b", &again)], &[]).is_err());
        // Existing: a symlink and a hard link are the file they lead to.
        std::fs::write(&a, "x").expect("write");
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&a, &link).expect("symlink");
        let hard = dir.path().join("hard.csv");
        std::fs::hard_link(&a, &hard).expect("link");
        for other in [&link, &hard] {
            let err = check_distinct(&[named("--json", other)], &[named("the mission", &a)])
                .expect_err("an input");
            assert!(err.to_string().contains("is an input of this command (the mission)"), "{err}");
        }
        // Two files side by side, and a character device twice, are fine.
        let b = dir.path().join("a.geojson");
        check_distinct(&[named("a", &a), named("b", &b)], &[]).expect("distinct");
        let null = Path::new("/dev/null");
        check_distinct(&[named("a", null), named("b", null)], &[]).expect("a stream");
    }

    #[test]
    fn a_record_needs_a_regular_file_in_a_folder_that_takes_one() {
        let dir = tempfile::tempdir().expect("tempdir");
        let why = "it is appended to";
        let err = check_regular("--mcap", Path::new("/dev/null"), why).expect_err("a device");
        assert!(err.to_string().contains("/dev/null is a device; it is appended to"), "{err}");
        check_regular("--mcap", &dir.path().join("new.mcap"), why).expect("to be made");
        assert!(check_regular("--mcap", dir.path(), why).is_err());

        let missing = dir.path().join("out").join("x.mcap");
        let err = check_writable(&missing, false).expect_err("no folder");
        let folder = dir.path().join("out").display().to_string();
        assert!(matches!(&err, OutputError::NoFolder { folder: f, .. } if *f == folder), "{err}");
        check_writable(&missing, true).expect("the folder is made: its parent is tried");
        let file = dir.path().join("f");
        std::fs::write(&file, "x").expect("write");
        let under_a_file = file.join("x.mcap");
        let err = check_writable(&under_a_file, false).expect_err("a file for a folder");
        assert!(err.to_string().contains("is not a folder"), "{err}");
        check_writable(&file, false).expect("an existing file opens");
        assert_eq!(std::fs::read_to_string(&file).expect("read"), "x", "and is not changed");
        // Nothing is left of the probe.
        let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert_eq!(left.len(), 1);
    }

    #[test]
    fn what_a_run_that_did_not_start_made_is_removed() {
        let dir = tempfile::tempdir().expect("tempdir");
        let old = dir.path().join("old.csv");
        std::fs::write(&old, "the lab's").expect("write");
        let runs = dir.path().join("runs").join("deep");
        let journal = runs.join("j.jsonl");
        {
            let mut made = Provisional::default();
            made.make_folder(&runs).expect("made");
            made.making(&journal);
            std::fs::write(&journal, "").expect("an empty journal");
            made.making(&old);
        }
        assert!(!dir.path().join("runs").exists(), "the folders it made went too");
        assert_eq!(std::fs::read_to_string(&old).expect("kept"), "the lab's");
        let mut made = Provisional::default();
        made.make_folder(&runs).expect("made");
        made.making(&journal);
        std::fs::write(&journal, "{}").expect("a journal");
        made.keep();
        assert!(journal.exists(), "a run that started keeps its records");
    }
}
