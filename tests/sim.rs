//! The dry run: controllers track, switches land in their lanes, limits hold, crops are safe,
//! and the bundled missions run clean.

use std::path::Path;

use furrow::control::{Command, Limits};
use furrow::mission::{self, Mission};
use furrow::program::{self, Program};
use furrow::robot::FieldPose;
use furrow::sim::{self, Noise, Report, SampleStatus, SimConfig, SimVehicle};

use crate::support::{Recording, mission};

/// Runs `m` with `noise` and `seed`, recording every command the controllers sent.
fn run(m: &Mission, noise: Noise, seed: u64) -> (Program, Report, Vec<Command>) {
    let p = program::compile(m);
    let config = SimConfig { noise, seed, ..SimConfig::default() };
    let mut v = Recording::new(SimVehicle::at_start(m, noise, seed));
    let report = sim::run(m, &p, &config, &mut v, |_| {});
    (p, report, v.sent)
}

/// A mission on the paper's field from its text.
fn paper_mission(body: &str) -> Mission {
    let text = format!("mission \"t\" on field \"paper-65\"\n{body}");
    let c = mission::check(mission::Source::new(Path::new("missions/t.mission"), text));
    c.mission.unwrap_or_else(|| panic!("{:#?}", c.diagnostics))
}

#[test]
fn forward_lane_following_holds_the_lane() {
    // 200 m up lane 10, forward.
    let m = paper_mission("start at lane 10, 0 m, heading up\nsample row 10 at 200 m\n");
    let (_, r, _) = run(&m, Noise::default(), 3);
    let lane = r.phases.iter().find(|p| p.phase == "FollowLane").expect("a lane phase");
    assert!(lane.rms_cross_track_m < 0.05, "{lane:?}");
    assert!(lane.max_cross_track_m < 0.10, "{lane:?}");
    assert!(matches!(r.samples[0].status, SampleStatus::Ok { .. }), "{:?}", r.samples[0]);
}

#[test]
fn reverse_following_converges_from_an_offset() {
    // Lane 10 facing up, the sample 50 m behind: a reverse drive, started 10 cm off the lane.
    let m = paper_mission("start at lane 10, 100 m, heading up\nsample row 10 at 50 m\n");
    let p = program::compile(&m);
    let config = SimConfig::default();
    let start = FieldPose {
        x_m: m.field.lane_x_m(10) + 0.10,
        y_m: 100.0,
        yaw_rad: std::f64::consts::FRAC_PI_2,
    };
    let mut v = SimVehicle::new(start, Limits::of(&m.robot), config.noise, 5);
    let r = sim::run(&m, &p, &config, &mut v, |_| {});
    let lane = &r.phases[0];
    assert_eq!(lane.phase, "FollowLane");
    assert!(lane.end_lateral_m < 0.02, "converged to {} m", lane.end_lateral_m);
    assert!(
        matches!(r.samples[0].status, SampleStatus::Ok { lateral_error_m, .. } if lateral_error_m < 0.02),
        "{:?}",
        r.samples[0]
    );
}

#[test]
fn bundled_missions_dry_run_clean_and_switches_land_in_their_lanes() {
    for path in crate::support::example_missions() {
        let m = mission(path.to_str().expect("utf-8"));
        for seed in [1, 2] {
            let (_, r, sent) = run(&m, Noise::default(), seed);
            assert!(r.failures.is_empty(), "{}: {:#?}", path.display(), r.failures);
            assert_eq!(r.totals.ok, m.samples.len(), "{}", path.display());
            for p in r.phases.iter().filter(|p| p.phase == "SwitchLane") {
                assert!(
                    p.end_lateral_m < 0.05 && p.end_heading_deg < 3.0,
                    "{}: {p:?}",
                    path.display()
                );
            }
            let limits = Limits::of(&m.robot);
            let mut previous = Command::default();
            for c in sent {
                assert!(
                    limits.admits(previous, c, SimConfig::default().control.dt_s),
                    "{c:?} after {previous:?}"
                );
                previous = c;
            }
        }
    }
}

#[test]
fn a_too_wide_robot_fails_crop_safety_at_the_right_row() {
    // Wheels 2.38 m apart in 2.38 m lanes run on the rows themselves: in lane 20 facing up,
    // the left wheels run on row 20.
    let m = paper_mission(
        "robot track 2.38 m\nstart at lane 20, 10 m, heading up\nsample row 20 at 60 m\n",
    );
    let (_, r, _) = run(&m, Noise::default(), 1);
    let first = r.failures.first().expect("a crop-safety failure");
    assert_eq!(first.row, Some(20), "{first:?}");
    assert_eq!(first.sample, Some(1));
    assert!(first.why.contains("row 20"), "{first:?}");
    assert!(matches!(r.samples[0].status, SampleStatus::Failed { .. }));
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let m = mission("missions/demo.mission");
    let (_, a, _) = run(&m, Noise::default(), 7);
    let (_, b, _) = run(&m, Noise::default(), 7);
    let (_, c, _) = run(&m, Noise::default(), 8);
    assert_eq!(a, b);
    assert_ne!(a.totals.driven_m, c.totals.driven_m);
}

#[test]
fn furrow_sim_prints_a_recap_and_exits_by_outcome() {
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("report.json");
    let journal = dir.path().join("demo.journal.jsonl");
    let (json_arg, journal_arg) = (json.to_str().expect("utf-8"), journal.to_str().expect("utf-8"));
    let out = crate::support::furrow(
        &["sim", "missions/demo.mission", "--json", json_arg, "--journal", journal_arg],
        "",
    );
    let text = crate::support::stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}{}", crate::support::stderr(&out));
    assert!(
        text.contains("SIM RECAP") && text.contains("samples   ok=4    skipped=0    failed=0"),
        "{text}"
    );
    assert!(
        text.lines().filter(|l| l.contains("sample ") && l.contains("/4")).count() == 4,
        "one line per sample: {text}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("report")).expect("JSON");
    assert_eq!(report["totals"]["ok"], 4);
    let j2 = dir.path().join("skip.jsonl");
    let out = crate::support::furrow(
        &[
            "sim",
            "tests/bad_missions/skipped_sample.mission",
            "--journal",
            j2.to_str().expect("utf-8"),
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(2), "{}", crate::support::stdout(&out));
    let out = crate::support::furrow(&["sim", "tests/bad_missions/many_errors.mission"], "");
    assert_eq!(out.status.code(), Some(1));
    // An existing journal is never overwritten.
    let again = crate::support::furrow(
        &["sim", "missions/demo.mission", "--journal", journal.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(again.status.code(), Some(1));
    assert!(crate::support::stderr(&again).contains("already exists; resume it with --resume"));
}

/// The JSON report of a run, with nothing that depends on the wall clock.
fn report_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("report")).expect("JSON")
}

/// Completed samples in a journal (0 while it does not exist yet).
fn samples_in(journal: &Path) -> usize {
    std::fs::read_to_string(journal).map_or(0, |t| t.matches("{\"kind\":\"sample\"").count())
}

/// Waits until a running journal holds `n` samples, or `seconds` have passed.
fn wait_for_samples(journal: &Path, n: usize, seconds: u64) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    while samples_in(journal) < n && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn a_killed_run_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().expect("temp dir");
    let arg = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let whole = crate::support::furrow(
        &[
            "sim",
            "missions/iowa-corn.yaml",
            "--json",
            &arg("whole.json"),
            "--journal",
            &arg("whole.jsonl"),
        ],
        "",
    );
    assert_eq!(whole.status.code(), Some(0), "{}", crate::support::stdout(&whole));

    // The same run, paced so it can be killed in the middle, with SIGKILL.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(["sim", "missions/iowa-corn.yaml", "--speed", "150", "--journal", &arg("cut.jsonl")])
        .current_dir(crate::support::ROOT)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("furrow sim starts");
    let journal = dir.path().join("cut.jsonl");
    let samples_done = || samples_in(&journal);
    wait_for_samples(&journal, 3, 120);
    child.kill().expect("killed");
    child.wait().expect("reaped");
    let done = samples_done();
    assert!((3..9).contains(&done), "killed mid-run, after {done} samples");

    let resumed = crate::support::furrow(
        &[
            "sim",
            "missions/iowa-corn.yaml",
            "--resume",
            &arg("cut.jsonl"),
            "--json",
            &arg("resumed.json"),
        ],
        "",
    );
    let text = crate::support::stdout(&resumed);
    assert_eq!(resumed.status.code(), Some(0), "{text}{}", crate::support::stderr(&resumed));
    assert!(text.contains("resuming"), "{text}");
    assert!(!text.contains("sample 1/9"), "completed samples are not run again: {text}");
    assert_eq!(
        report_json(&dir.path().join("resumed.json")),
        report_json(&dir.path().join("whole.json"))
    );
    // The resumed journal is the uninterrupted one, line for line after the header.
    let lines = |name: &str| {
        std::fs::read_to_string(dir.path().join(name))
            .expect("journal")
            .lines()
            .skip(1)
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(lines("cut.jsonl"), lines("whole.jsonl"));

    // Another seed, or another mission, is refused.
    let other = crate::support::furrow(
        &["sim", "missions/iowa-corn.yaml", "--seed", "2", "--resume", &arg("cut.jsonl")],
        "",
    );
    assert_eq!(other.status.code(), Some(1));
    assert!(crate::support::stderr(&other).contains("not to this run"));
    let other = crate::support::furrow(
        &["sim", "missions/iowa-corn.mission", "--resume", &arg("cut.jsonl")],
        "",
    );
    assert_eq!(other.status.code(), Some(1));
}

#[test]
fn a_short_arm_cannot_reach_the_row() {
    // Rows are 1.19 m from the lane's centre on the paper's field.
    let m = paper_mission(
        "robot reach 1 m\nstart at lane 20, 10 m, heading up\nsample row 20 at 30 m\n",
    );
    let (_, r, _) = run(&m, Noise::NONE, 1);
    assert!(
        matches!(&r.samples[0].status, SampleStatus::Failed { why } if why.contains("beyond the arm's reach")),
        "{:?}",
        r.samples[0]
    );
}

#[test]
fn a_terminated_headless_run_stops_the_robot_and_resumes_from_its_journal() {
    let dir = tempfile::tempdir().expect("temp dir");
    let arg = |name: &str| dir.path().join(name).to_str().expect("utf-8").to_string();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(["run", "missions/demo.mission", "--headless", "--speed", "40"])
        .args(["--journal", &arg("cut.jsonl")])
        .current_dir(crate::support::ROOT)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("furrow run starts");
    let journal = dir.path().join("cut.jsonl");
    wait_for_samples(&journal, 1, 60);
    let pid = child.id().to_string();
    let killed = std::process::Command::new("kill").args(["-TERM", &pid]).status();
    assert!(killed.expect("kill runs").success());
    let out = child.wait_with_output().expect("reaped");
    let text = crate::support::stdout(&out);
    assert_eq!(out.status.code(), Some(143), "{text}");
    assert!(text.contains("left      furrow was terminated"), "{text}");
    assert!(text.contains("resume with: furrow run missions/demo.mission --resume"), "{text}");
    let lines = std::fs::read_to_string(&journal).expect("journal");
    assert!(crate::terminal::paused_then_left(&lines, "terminate"), "{lines}");

    let resumed = crate::support::furrow(
        &[
            "run",
            "missions/demo.mission",
            "--headless",
            "--speed",
            "0",
            "--resume",
            &arg("cut.jsonl"),
        ],
        "",
    );
    let text = crate::support::stdout(&resumed);
    assert_eq!(resumed.status.code(), Some(0), "{text}{}", crate::support::stderr(&resumed));
    assert!(text.contains("resumed: the journal was replayed"), "{text}");
    assert!(text.contains("samples   ok=4"), "{text}");
}

#[test]
fn a_tampered_journal_stops_the_resumed_run_with_the_line_that_differs() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("demo.jsonl");
    let arg = path.to_str().expect("utf-8");
    let first = crate::support::furrow(&["sim", "missions/demo.mission", "--journal", arg], "");
    assert_eq!(first.status.code(), Some(0));
    let text = std::fs::read_to_string(&path).expect("journal");
    // The first phase's planned metres, 9 prepended (0.76 reads 90.76).
    let at = text.find("\"planned_m\":").expect("the journal has a phase line") + 12;
    let tampered = format!("{}9{}", &text[..at], &text[at..]);
    std::fs::write(&path, &tampered).expect("written");
    let resumed = crate::support::furrow(
        &["run", "missions/demo.mission", "--headless", "--speed", "0", "--resume", arg],
        "",
    );
    let err = crate::support::stderr(&resumed);
    assert_eq!(resumed.status.code(), Some(1), "{err}");
    assert!(err.contains("line 2 differs from the replayed run"), "{err}");
    // Resuming drops the unfinished tail (the finish trip's phases) and appends nothing.
    let now = std::fs::read_to_string(&path).expect("journal");
    assert!(tampered.starts_with(&now) && now.ends_with("}\n"), "nothing appended: {now}");
}

#[test]
fn progress_lines_and_the_recap_number_samples_as_taken_with_their_labels() {
    // Listed far, near, middle: the tour takes them near, middle, far.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("order.mission");
    std::fs::write(
        &path,
        "mission \"order\" on field \"demo-8\"\nstart at lane 1, 0 m, heading up\norder fastest\n\
         sample row 7 at 25 m as \"far\"\nsample row 2 at 3 m as \"near\"\nsample row 4 at 10 m\n",
    )
    .expect("written");
    let out = crate::support::furrow(
        &[
            "sim",
            path.to_str().expect("utf-8"),
            "--journal",
            dir.path().join("j.jsonl").to_str().expect("utf-8"),
        ],
        "",
    );
    let text = crate::support::stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}{}", crate::support::stderr(&out));
    let first = text.find("sample 1/3 (mission #2, near) row 2 at 3 m: ok");
    let second = text.find("sample 2/3 (mission #3) row 4 at 10 m: ok");
    let third = text.find("sample 3/3 (mission #1, far) row 7 at 25 m: ok");
    assert!(first.is_some() && second.is_some() && third.is_some(), "{text}");
    assert!(first < second && second < third, "{text}");
}
