//! The journal and the other files a run reads and writes, against damaged, hostile and
//! oddly named input: regression tests named after the defects they fixed.

use std::path::Path;

use crate::support::{ROOT, furrow, stderr, stdout};

/// A finished `furrow sim` of the demo mission, journaled to `journal`.
fn finished_run(journal: &Path) {
    let out = furrow(&["sim", "missions/demo.mission", "--journal", arg(journal)], "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
}

fn arg(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

fn resume(journal: &Path) -> std::process::Output {
    furrow(&["sim", "missions/demo.mission", "--resume", arg(journal)], "")
}

#[test]
fn regression_a_corrupt_middle_line_silently_changed_the_resumed_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    finished_run(&journal);
    let text = std::fs::read_to_string(&journal).expect("journal");
    let mut lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 5);
    lines[3] = "{\"kind\":\"sample\",\"index\":1, garbage";
    let damaged = lines.join("\n") + "\n";
    std::fs::write(&journal, &damaged).expect("damaged");
    let out = resume(&journal);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    assert!(stderr(&out).contains("line 4 is damaged"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&journal).expect("journal"), damaged, "left as it was");
    // Invalid UTF-8 in the middle is damage too, named the same way.
    let mut bytes = damaged.replace("garbage", "").into_bytes();
    let at = bytes.iter().position(|&b| b == b'\n').expect("a newline") + 3;
    bytes[at] = 0xff;
    std::fs::write(&journal, &bytes).expect("damaged");
    let out = resume(&journal);
    assert!(stderr(&out).contains("line 2 is damaged (it is not UTF-8 text)"), "{}", stderr(&out));
    assert_eq!(std::fs::read(&journal).expect("journal"), bytes);
}

#[test]
fn regression_a_refused_resume_truncated_the_journal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    finished_run(&journal);
    let text = std::fs::read_to_string(&journal).expect("journal");
    // A sample line that parses but is not what the replay makes, and after the last sample
    // a phase line (which a resume cuts and replays): the replay diverges, the resume is
    // refused, and the file must be exactly as it was.
    let first_sample =
        text.lines().position(|l| l.starts_with("{\"kind\":\"sample\"")).expect("a sample");
    let phase = text.lines().find(|l| l.starts_with("{\"kind\":\"phase\"")).expect("a phase");
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[first_sample] = lines[first_sample].replacen("\"index\":1", "\"index\":7", 1);
    lines.push(phase.to_string());
    let changed = lines.join("\n") + "\n";
    std::fs::write(&journal, &changed).expect("changed");
    let out = resume(&journal);
    assert_eq!(out.status.code(), Some(1), "{}{}", stdout(&out), stderr(&out));
    assert!(stderr(&out).contains("differs from the replayed run"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&journal).expect("journal"), changed, "byte for byte");
}

#[test]
fn a_torn_last_line_is_dropped_even_when_it_parses() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    finished_run(&journal);
    let whole = std::fs::read_to_string(&journal).expect("journal");
    // Cut after the last line's closing brace, before its newline.
    std::fs::write(&journal, whole.trim_end_matches('\n')).expect("cut");
    let out = resume(&journal);
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    assert!(stdout(&out).contains("cut-off last line"), "{}", stdout(&out));
    assert_eq!(std::fs::read_to_string(&journal).expect("journal"), whole, "written again");
}

#[test]
fn regression_a_multibyte_journal_header_panicked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    let header = serde_json::json!({
        "kind": "header", "version": 1, "mission": "demo\u{1b}[2J", "mission_file": "m",
        "mission_sha256": "éééééééééééééééé", "seed": 1
    });
    std::fs::write(&journal, format!("{header}\n")).expect("header");
    let out = resume(&journal);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("not to this run") && err.contains("éééééééééééé..."), "{err}");
    assert!(!err.contains('\u{1b}'), "control characters are escaped: {err:?}");
}

#[test]
fn regression_resume_depended_on_how_the_mission_path_was_typed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = dir.path().join("j.jsonl");
    finished_run(&journal);
    let absolute = format!("{ROOT}/missions/demo.mission");
    for typed in ["./missions/demo.mission", absolute.as_str(), "missions/../missions/demo.mission"]
    {
        let out = furrow(&["sim", typed, "--resume", arg(&journal)], "");
        assert_eq!(out.status.code(), Some(0), "{typed}: {}", stderr(&out));
        assert!(stdout(&out).contains("resuming"), "{typed}: {}", stdout(&out));
    }
    // From another directory.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(["sim", &absolute, "--resume", arg(&journal)])
        .current_dir(dir.path())
        .output()
        .expect("furrow runs");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn regression_every_sim_left_a_journal_beside_the_mission() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = dir.path().join("demo.mission");
    std::fs::copy(format!("{ROOT}/missions/demo.mission"), &mission).expect("copied");
    let out = furrow(&["sim", arg(&mission)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let expected = dir.path().join("runs").join("demo.journal.jsonl");
    assert!(expected.is_file(), "{}", stdout(&out));
    let entries: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(entries.len(), 2, "only the mission and runs/ beside it");
    // The recap says where the journal is.
    let tail: String = stdout(&out).lines().rev().take(3).collect::<Vec<_>>().join("\n");
    assert!(tail.contains(&format!("journal: {}", expected.display())), "{tail}");
}

#[test]
fn regression_report_outputs_overwrote_the_mission() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = dir.path().join("m.mission");
    std::fs::copy(format!("{ROOT}/missions/demo.mission"), &mission).expect("copied");
    let text = std::fs::read_to_string(&mission).expect("mission");
    let journal = dir.path().join("j.jsonl");
    for args in [
        vec!["sim", arg(&mission), "--json", arg(&mission), "--journal", arg(&journal)],
        vec!["sim", arg(&mission), "--json", arg(&mission), "--force"],
        vec!["plan", arg(&mission), "--geojson", arg(&mission), "--force"],
    ] {
        let out = furrow(&args, "");
        assert_eq!(out.status.code(), Some(4), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("is an input of this command"), "{}", stderr(&out));
        assert_eq!(std::fs::read_to_string(&mission).expect("mission"), text, "{args:?}");
    }
    assert!(!journal.exists(), "refused before the run started");
    // The mission's field file is an input too.
    let field = format!("{ROOT}/fields/iowa-corn.yaml");
    let copy = dir.path().join("iowa-corn.yaml");
    std::fs::copy(&field, &copy).expect("field copied");
    let field_text = std::fs::read_to_string(&copy).expect("field");
    let on_field = dir.path().join("f.mission");
    std::fs::write(&on_field, format!("mission \"f\" on field \"{}\"\nstart at lane 1, 0 m, heading up\nsample row 2 at 5 m\n", copy.display()))
        .expect("mission");
    let out = furrow(&["sim", arg(&on_field), "--json", arg(&copy), "--force"], "");
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert!(stderr(&out).contains("is an input of this command"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&copy).expect("field"), field_text);
    // Another existing file is replaced only with --force.
    let report = dir.path().join("r.json");
    std::fs::write(&report, "keep").expect("report");
    let out = furrow(&["sim", arg(&mission), "--json", arg(&report)], "");
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&report).expect("report"), "keep");
    let out = furrow(&["sim", arg(&mission), "--json", arg(&report), "--force"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&report).expect("report").contains("\"totals\""));
}

#[test]
fn regression_a_closed_stderr_panicked() {
    // Both ends of stderr closed before furrow writes its diagnostics.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(["check", "tests/bad_missions/many_errors.mission"])
        .current_dir(ROOT)
        .stderr(writer)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("furrow runs");
    assert_eq!(out.code(), Some(1), "the mission's verdict, not a panic (101)");
}

#[test]
fn regression_fmt_broke_links_and_protection() {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};
    let dir = tempfile::tempdir().expect("tempdir");
    let messy = "mission   \"m\" on field \"demo-8\"\nstart at lane 1, 0 m, heading up\nsample row 3 at 12 m\n";
    let real = dir.path().join("real.mission");
    std::fs::write(&real, messy).expect("mission");
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).expect("chmod");
    let link = dir.path().join("link.mission");
    std::os::unix::fs::symlink(&real, &link).expect("symlink");
    let out = furrow(&["fmt", arg(&link)], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&link).expect("lstat").file_type().is_symlink());
    let formatted = std::fs::read_to_string(&real).expect("target");
    assert!(formatted.starts_with("mission \"m\" on field"), "{formatted}");
    assert_ne!(formatted, messy);
    let mode = std::fs::metadata(&real).expect("stat").permissions().mode() & 0o777;
    assert_eq!(mode, 0o640, "mode kept");

    let read_only = dir.path().join("ro.mission");
    std::fs::write(&read_only, messy).expect("mission");
    std::fs::set_permissions(&read_only, std::fs::Permissions::from_mode(0o444)).expect("chmod");
    let out = furrow(&["fmt", arg(&read_only)], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is read-only"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&read_only).expect("kept"), messy);

    let linked = dir.path().join("a.mission");
    std::fs::write(&linked, messy).expect("mission");
    std::fs::hard_link(&linked, dir.path().join("b.mission")).expect("hard link");
    let out = furrow(&["fmt", arg(&linked)], "");
    assert!(stderr(&out).contains("has 2 hard links"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&linked).expect("kept"), messy);

    let fifo = dir.path().join("f.mission");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(made.success());
    let out = furrow(&["fmt", arg(&fifo)], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is not a regular file"), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&fifo).expect("lstat").file_type().is_fifo());
}

#[test]
fn regression_resume_of_dev_zero_grew_without_bound() {
    let out = furrow(&["sim", "missions/demo.mission", "--resume", "/dev/zero"], "");
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("line 1 is damaged (it is longer than 1 MiB)"),
        "{}",
        stderr(&out)
    );
}
