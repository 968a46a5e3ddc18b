//! A run's outputs, each a file of its own, checked before the run starts; a run that cannot
//! start leaves nothing behind, and one stopped by a write error says how to go on. The
//! regression tests of furrow#26 (items 7-12, 16), named after the defects.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::amiga_run::{finish, path, start};
use crate::support::{ROOT, furrow, stderr, stdout};

const DEMO: &str = "missions/demo.mission";
const GPS: &str = "missions/iowa-corn-gps.mission";

/// The names of the files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `furrow sim MISSION ARGS...`, which must be refused as an output (exit 4) with `says`
/// and leave `dir` as it was.
fn refused(mission: &str, args: &[&str], dir: &Path, says: &str) {
    let before = listing(dir);
    let mut all = vec!["sim", mission];
    all.extend_from_slice(args);
    let out = furrow(&all, "");
    assert_eq!(out.status.code(), Some(4), "{args:?}: {}{}", stdout(&out), stderr(&out));
    assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    assert_eq!(listing(dir), before, "{args:?}: nothing made or removed");
}

#[test]
fn two_records_on_one_path_overwrote_each_other() {
    let dir = tempfile::tempdir().expect("tempdir");
    let at = |name: &str| dir.path().join(name).display().to_string();
    let (j, x) = (at("j.jsonl"), at("x.csv"));
    refused(DEMO, &["--journal", &j, "--mcap", &j], dir.path(), "is also --journal");
    refused(
        DEMO,
        &["--journal", &j, "--samples", &x, "--mcap", &x],
        dir.path(),
        "is also --samples",
    );
    // The trace beside the journal is an output too.
    let run = at("RUN.journal.jsonl");
    let trace = at("RUN.telemetry.jsonl");
    refused(
        DEMO,
        &["--journal", &run, "--mcap", &trace],
        dir.path(),
        "is also the telemetry trace",
    );
    // So is the sample log beside it, however the path is spelled.
    let spelled = format!(
        "{}/./../{}/RUN.samples.csv",
        at(""),
        dir.path().file_name().expect("name").to_string_lossy()
    );
    refused(DEMO, &["--journal", &run, "--json", &spelled], dir.path(), "is also the sample log");
    // An existing file: the lab's CSV is kept, --force or not.
    std::fs::write(&x, "the lab's\n").expect("write");
    refused(
        DEMO,
        &["--journal", &j, "--samples", &x, "--mcap", &x, "--force"],
        dir.path(),
        "is also --samples",
    );
    assert_eq!(std::fs::read_to_string(&x).expect("kept"), "the lab's\n");
    // Distinct files run.
    let out = furrow(
        &["sim", DEMO, "--journal", &j, "--samples", &at("a.csv"), "--mcap", &at("a.mcap")],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(Path::new(&at("a.mcap")).is_file() && Path::new(&at("a.csv")).is_file());
}

#[test]
fn force_replaced_the_runs_own_records() {
    let dir = tempfile::tempdir().expect("tempdir");
    let at = |name: &str| dir.path().join(name).display().to_string();
    let (j, x) = (at("j.jsonl"), at("x.csv"));
    refused(DEMO, &["--journal", &j, "--samples", &j, "--force"], dir.path(), "is also --journal");
    refused(
        DEMO,
        &["--journal", &j, "--samples", &x, "--json", &x, "--force"],
        dir.path(),
        "--json",
    );
    // An input stays an input with --force: the mission, for a record too.
    let mission = dir.path().join("m.mission");
    std::fs::copy(format!("{ROOT}/{DEMO}"), &mission).expect("copied");
    let m = mission.display().to_string();
    refused(
        &m,
        &["--journal", &j, "--mcap", &m, "--force"],
        dir.path(),
        "is an input of this command (the mission)",
    );
    // export: the journal and the trace it reads are inputs.
    let out = furrow(&["sim", DEMO, "--journal", &j], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let trace = dir.path().join("j.telemetry.jsonl");
    let kept = std::fs::read(&trace).expect("trace");
    for target in [trace.display().to_string(), j.clone()] {
        let out = furrow(&["export", &j, "--mcap", &target, "--force"], "");
        assert_eq!(out.status.code(), Some(4), "{target}: {}", stderr(&out));
        assert!(stderr(&out).contains("an input of this command"), "{}", stderr(&out));
    }
    assert_eq!(std::fs::read(&trace).expect("trace"), kept, "the trace it reads is kept");
    let out = furrow(&["export", &j, "--mcap", &at("j.mcap")], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn a_sample_log_named_geojson_was_replaced_by_its_points() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("g.journal.jsonl");
    let log = dir.path().join("lab.geojson");
    let args = ["sim", GPS, "--journal", path(&journal), "--samples", path(&log)];
    let out = furrow(&args, "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let csv = std::fs::read_to_string(&log).expect("the log");
    assert!(csv.starts_with("visit,label,"), "the CSV is where --samples says: {csv}");
    let points = std::fs::read_to_string(dir.path().join("lab.geojson.geojson")).expect("points");
    assert_eq!(points.matches("\"Point\"").count(), 3);
    // A run cut after its first sample resumes into the same log.
    let text = std::fs::read_to_string(&journal).expect("journal");
    let first = text.find("{\"kind\":\"sample\"").expect("a sample line");
    let end = first + text[first..].find('\n').expect("a newline") + 1;
    std::fs::write(&journal, &text[..end]).expect("cut");
    let out = furrow(&["sim", GPS, "--resume", path(&journal), "--samples", path(&log)], "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    assert_eq!(std::fs::read_to_string(&log).expect("the log"), csv, "row for row");
}

#[test]
fn side_files_were_written_into_dev() {
    let made = ["/dev/null.path.geojson", "/dev/null.field.geojson", "/dev/null.areas.geojson"];
    let out = furrow(&["plan", GPS, "--geojson", "/dev/null"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stderr(&out).contains("were not written"), "{}", stderr(&out));
    let out = furrow(&["field", "show", "iowa-corn", "--geojson", "/dev/null"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stderr(&out).contains("areas layer that goes beside one"), "{}", stderr(&out));
    for file in made {
        assert!(!Path::new(file).exists(), "{file}");
    }
    // A file still gets its layers.
    let dir = tempfile::tempdir().expect("tempdir");
    let points = dir.path().join("p.geojson");
    let out = furrow(&["plan", GPS, "--geojson", path(&points)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        listing(dir.path()),
        ["p.areas.geojson", "p.field.geojson", "p.geojson", "p.path.geojson"]
    );
    // A record on a device is refused, with what it is.
    let j = dir.path().join("j.jsonl");
    refused(
        DEMO,
        &["--journal", path(&j), "--samples", "/dev/null"],
        dir.path(),
        "/dev/null is a device",
    );
}

#[test]
fn an_mcap_file_to_a_fifo_hung_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("f.mcap");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(made.success());
    let journal = dir.path().join("j.jsonl");
    // Refused before the run, with no reader there: it must not wait for one.
    let (child, _lines) = start(&["sim", DEMO, "--journal", path(&journal), "--mcap", path(&fifo)]);
    let status = finish(child, 120.0).expect("it ends by itself");
    assert_eq!(status.code(), Some(4));
    assert_eq!(listing(dir.path()), ["f.mcap"], "no journal, log or trace");
    let out = furrow(&["sim", DEMO, "--journal", path(&journal), "--mcap", "/dev/null"], "");
    assert_eq!(out.status.code(), Some(4));
    assert!(
        stderr(&out).contains("is a device; an MCAP file is written with seeks"),
        "{}",
        stderr(&out)
    );
    // export too.
    let out = furrow(&["sim", DEMO, "--journal", path(&journal)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let (child, _lines) = start(&["export", path(&journal), "--mcap", path(&fifo)]);
    assert_eq!(finish(child, 120.0).expect("it ends by itself").code(), Some(4));
}

#[test]
fn an_unwritable_output_left_a_journal_and_sent_the_next_run_to_journal_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = dir.path().join("m.mission");
    std::fs::copy(format!("{ROOT}/{DEMO}"), &mission).expect("copied");
    let missing = dir.path().join("out").join("x.mcap");
    let out = furrow(&["sim", path(&mission), "--mcap", path(&missing)], "");
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    let folder = dir.path().join("out").display().to_string();
    let err = stderr(&out);
    assert!(err.contains(&format!("the folder {folder} does not exist")), "{err}");
    assert!(!err.contains("out/.tmp"), "the folder is named, not a temporary file: {err}");
    // A folder that is a file.
    std::fs::write(dir.path().join("file"), "").expect("write");
    let under = dir.path().join("file").join("x.csv");
    let out = furrow(&["sim", path(&mission), "--samples", path(&under)], "");
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert!(stderr(&out).contains("is not a folder"), "{}", stderr(&out));
    assert_eq!(listing(dir.path()), ["file", "m.mission"], "no runs/ folder, no journal");
    let out = furrow(&["sim", path(&mission)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(dir.path().join("runs/m.journal.jsonl").is_file(), "the first journal's name");
    // An output into a missing folder, from any command, names the folder.
    let out = furrow(&["plan", path(&mission), "--json", "--geojson", path(&missing)], "");
    assert!(
        stderr(&out).contains(&format!("the folder {folder} does not exist")),
        "{}",
        stderr(&out)
    );
}

/// `furrow ARGS...` in the repository root, its files limited to `blocks` (`ulimit -f`: 512
/// or 1024 bytes a block, by the shell) as a full disk limits them: a write past it fails
/// (EFBIG; the signal it would send is ignored).
fn with_file_limit(blocks: u32, args: &[&str]) -> Output {
    let script = format!("trap '' XFSZ; ulimit -f {blocks} && exec \"$0\" \"$@\"");
    Command::new("sh")
        .args(["-c", &script, env!("CARGO_BIN_EXE_furrow")])
        .args(args)
        .current_dir(ROOT)
        .env("NO_COLOR", "1")
        .output()
        .expect("sh runs")
}

#[test]
fn a_full_disk_at_the_start_left_an_empty_journal_that_blocked_the_next_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    let args = ["sim", DEMO, "--journal", path(&journal)];
    let out = with_file_limit(0, &args);
    assert_eq!(out.status.code(), Some(1), "{}{}", stdout(&out), stderr(&out));
    assert!(stderr(&out).contains("j.jsonl"), "{}", stderr(&out));
    assert_eq!(listing(dir.path()), Vec::<String>::new(), "nothing left behind");
    let out = furrow(&args, "");
    assert_eq!(out.status.code(), Some(0), "the next run starts: {}", stderr(&out));
}

#[test]
fn a_write_error_stopped_the_run_as_an_operators_quit_without_how_to_resume() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal: PathBuf = dir.path().join("j.jsonl");
    // One block holds the journal's header and its stop, not the trace's plan line.
    let out =
        with_file_limit(1, &["sim", "missions/iowa-corn.mission", "--journal", path(&journal)]);
    let (text, err) = (stdout(&out), stderr(&out));
    assert_eq!(out.status.code(), Some(1), "{text}{err}");
    assert!(err.contains("j.telemetry.jsonl"), "names the file: {err}");
    assert!(text.contains("the run stopped: a record could not be written"), "{text}");
    let resume = format!(
        "resume with: furrow run missions/iowa-corn.mission --resume {}",
        journal.display()
    );
    assert!(text.contains(&resume), "{text}");
    // The journal's stop says why (the disk also cut the line after it).
    let lines = std::fs::read_to_string(&journal).expect("journal");
    let stop = lines.lines().find(|l| l.contains("\"detach\"")).expect("a detach line");
    let stop: serde_json::Value = serde_json::from_str(stop).expect("JSON");
    assert_eq!(stop["why"], "unwritable", "{lines}");
    assert!(!lines.contains("\"why\":\"quit\""), "{lines}");
    // Once the disk has room, the run goes on from its journal.
    let out = furrow(&["sim", "missions/iowa-corn.mission", "--resume", path(&journal)], "");
    assert!(out.status.code().is_some_and(|c| c <= 2), "{}{}", stdout(&out), stderr(&out));
    assert!(stdout(&out).contains("resuming"), "{}", stdout(&out));
}
