//! Where a run's files go: the default journal in `runs/` beside the mission, and the files
//! of the run named beside its journal (the sample log and its GeoJSON, the telemetry
//! trace), so the journal, the sample log and the records agree on one rule.

use std::path::{Path, PathBuf};

/// The folder that journals go to by default: `runs/` beside the mission, one place for a
/// version-controlled missions folder to ignore.
pub const RUNS_DIR: &str = "runs";

/// A file of the run a journal records, beside it: `runs/NAME.journal.2.jsonl` has
/// `runs/NAME.WHAT.2.EXT` (a journal not so named, `x.jsonl`, has `x.WHAT.EXT`).
pub fn beside(journal: &Path, what: &str, ext: &str) -> PathBuf {
    let name = journal.file_name().and_then(|n| n.to_str()).unwrap_or("run.jsonl");
    let stem = name.strip_suffix(".jsonl").unwrap_or(name);
    let stem = match stem.split_once(".journal") {
        Some((before, after)) => format!("{before}.{what}{after}"),
        None => format!("{stem}.{what}"),
    };
    journal.with_file_name(format!("{stem}.{ext}"))
}

/// A free journal path in `runs/` beside the mission (the caller makes the folder if it is
/// missing): `runs/NAME.journal.jsonl`, or `runs/NAME.journal.2.jsonl` and so on, so an
/// earlier run's journal (or sample log) is never overwritten.
pub fn default_path(mission_file: &Path) -> PathBuf {
    let stem = mission_file.file_stem().and_then(|s| s.to_str()).unwrap_or("mission");
    let dir = mission_file.parent().unwrap_or(Path::new("")).join(RUNS_DIR);
    let mut n = 1;
    loop {
        let name = if n == 1 {
            format!("{stem}.journal.jsonl")
        } else {
            format!("{stem}.journal.{n}.jsonl")
        };
        let path = dir.join(name);
        // Free for its sample log and telemetry too, which go beside it.
        let log = LogPaths::beside(&path);
        let telemetry = beside(&path, "telemetry", "jsonl");
        let taken = [&path, &log.csv, &log.geojson, &telemetry];
        if taken.iter().all(|p| std::fs::symlink_metadata(p).is_err()) {
            return path;
        }
        n += 1;
    }
}

/// The sample log's files: the CSV, and the GeoJSON beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct LogPaths {
    pub csv: PathBuf,
    pub geojson: PathBuf,
}

impl LogPaths {
    /// `FILE` and its GeoJSON beside it: `lab.csv` has `lab.geojson`, and a log named
    /// otherwise keeps its whole name, `lab.txt` has `lab.txt.geojson` (`lab.geojson`,
    /// `lab.geojson.geojson`), so the GeoJSON is never the log itself.
    pub fn at(csv: &Path) -> LogPaths {
        use std::os::unix::ffi::{OsStrExt, OsStringExt};
        let name = csv.file_name().map_or(&[][..], |n| n.as_bytes());
        let stem = name.strip_suffix(b".csv").filter(|s| !s.is_empty()).unwrap_or(name);
        let geojson = [stem, &b".geojson"[..]].concat();
        let geojson = csv.with_file_name(std::ffi::OsString::from_vec(geojson));
        LogPaths { csv: csv.to_path_buf(), geojson }
    }

    /// The log beside a journal: `runs/NAME.journal.2.jsonl` keeps its samples in
    /// `runs/NAME.samples.2.csv` (a journal not so named, `x.jsonl`, in `x.samples.csv`).
    pub fn beside(journal: &Path) -> LogPaths {
        LogPaths::at(&beside(journal, "samples", "csv"))
    }
}
