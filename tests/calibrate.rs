//! `furrow calibrate`: the settings of a robot that differs from the mission's, recovered
//! from the journals of its dry runs (issue 28), and every bad input refused by name.

use std::path::{Path, PathBuf};

use crate::support::{furrow, stderr, stdout};

/// The robot the runs were made with: none of its timing settings is the Amiga's.
const TRUE_ROBOT: &str =
    "robot speed 0.8 m/s, reverse 0.35 m/s, accel 0.3 m/s2, yaw-rate 22 deg/s, dwell 12 s";

/// `mission`'s text with [`TRUE_ROBOT`]'s settings, after its planner line.
fn with_true_robot(mission: &str) -> String {
    let text = std::fs::read_to_string(mission).expect("mission");
    let mut out = String::new();
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        if line.starts_with("planner ") {
            out.push_str(TRUE_ROBOT);
            out.push('\n');
        }
    }
    out
}

/// Dry runs of the missions `missions` with the true robot, one journal each, in `dir`.
fn journals(dir: &Path, missions: &[(&str, u64)]) -> Vec<PathBuf> {
    let mut made = Vec::new();
    for (i, (mission, seed)) in missions.iter().enumerate() {
        let copy = dir.join(format!("m{i}.mission"));
        std::fs::write(&copy, with_true_robot(mission)).expect("copy");
        let journal = dir.join(format!("m{i}.journal.jsonl"));
        let seed = seed.to_string();
        let args = ["sim", copy.to_str().expect("utf-8"), "--seed", &seed, "--journal"];
        let out = furrow(&[&args[..], &[journal.to_str().expect("utf-8")]].concat(), "");
        assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
        made.push(journal);
    }
    made
}

fn arg(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// Runs `furrow calibrate` with `args` and the journals; its JSON.
fn calibrate_json(journals: &[PathBuf], args: &[&str]) -> serde_json::Value {
    let mut all = vec!["calibrate", "--json"];
    all.extend(journals.iter().map(|j| arg(j)));
    all.extend(args);
    let out = furrow(&all, "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    serde_json::from_str(&stdout(&out)).expect("JSON")
}

#[test]
fn calibrating_on_dry_runs_recovers_the_robot_that_drove_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    // demo reverses and samples; yard-12 drives around the trailer (turns that are not 90
    // degrees); two seeds of demo.
    let made = journals(
        dir.path(),
        &[
            ("missions/demo.mission", 1),
            ("missions/demo.mission", 2),
            ("missions/yard-12.mission", 1),
        ],
    );
    let fit = calibrate_json(&made, &["--mission", "missions/demo.mission"]);
    let wanted = [
        ("speed_mps", 0.8),
        ("reverse_speed_mps", 0.35),
        ("accel_mps2", 0.3),
        ("yaw_rate_dps", 22.0),
        ("dwell_s", 12.0),
    ];
    for (key, want) in wanted {
        let s = fit["settings"].as_array().expect("settings").iter().find(|s| s["key"] == key);
        let s = s.expect("listed");
        assert_eq!(s["outcome"], "fitted", "{s}");
        let got = s["after"].as_f64().expect("a number");
        assert!((got - want).abs() <= 0.05 * want, "{key}: {got}, wanted {want}\n{fit:#}");
        assert!(s["spread"].as_f64().is_some_and(|x| x >= 0.0), "{s}");
    }
    let after = fit["error_after"]["total_percent"].as_f64().expect("a number");
    assert!(after.abs() <= 3.0, "{fit:#}");
    // The Amiga's settings are well off these runs phase by phase (their errors cancel in
    // part over a whole run: a shorter dwell against slower drives).
    let (rms_before, rms_after) =
        (fit["error_before"]["rms_s"].as_f64(), fit["error_after"]["rms_s"].as_f64());
    assert!(rms_before > rms_after.map(|r| 10.0 * r), "{fit:#}");
    // The text says it too, with the block for a mission.
    let mut args = vec!["calibrate"];
    args.extend(made.iter().map(|j| arg(j)));
    args.extend(["--mission", "missions/demo.mission"]);
    let out = furrow(&args, "");
    let text = stdout(&out);
    assert!(text.contains("speed          1 -> 0.79"), "{text}");
    assert!(text.contains("dwell          30 -> 12 ± 0.05"), "{text}");
    assert!(text.contains("robot:\n  speed_mps: 0.79"), "{text}");
    assert!(text.contains("of the simulator: "), "{text}");
}

#[test]
fn a_setting_no_phase_informs_is_kept_and_said_so() {
    // The field's one lane: only lanes, forward, and the samples; no turn, no reversing.
    let dir = tempfile::tempdir().expect("tempdir");
    let field = "name: one-lane\nrows: 2\nrow_spacing_m: 0.76\nrow_length_m: 40.0\n";
    std::fs::write(dir.path().join("one-lane.yaml"), field).expect("field");
    let mission = format!(
        "mission \"straight\" on field \"one-lane.yaml\"\nplanner astar\n{TRUE_ROBOT}\nstart at lane 1, 0 m, heading up\n\
         sample row 1 at 10 m\nsample row 1 at 22 m\nsample row 1 at 35 m\n"
    );
    std::fs::write(dir.path().join("straight.mission"), mission).expect("mission");
    let journal = dir.path().join("straight.journal.jsonl");
    let path = dir.path().join("straight.mission");
    let out = furrow(&["sim", arg(&path), "--journal", arg(&journal)], "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    let out = furrow(&["calibrate", arg(&journal)], "");
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr(&out));
    assert!(text.contains("reverse speed  0.35 m/s kept: no phase reverses"), "{text}");
    assert!(text.contains("yaw rate       22 deg/s kept: no phase turns"), "{text}");
    assert!(text.contains("reverse_speed_mps: 0.35  # kept: no phase reverses"), "{text}");
}

/// `furrow calibrate ARGS`: its exit code and standard error. It never panics (101).
fn refused(args: &[&str]) -> (Option<i32>, String) {
    let out = furrow(&[&["calibrate"][..], args].concat(), "");
    assert_ne!(out.status.code(), Some(101), "a panic: {}", stderr(&out));
    (out.status.code(), stderr(&out))
}

/// A copy of the journal `from` at `to`, each line changed by `f`.
fn edited(from: &Path, to: &Path, f: impl Fn(usize, &str) -> Option<String>) {
    let text = std::fs::read_to_string(from).expect("journal");
    let lines: Vec<String> = text.lines().enumerate().filter_map(|(i, l)| f(i, l)).collect();
    std::fs::write(to, lines.join("\n") + "\n").expect("written");
}

#[test]
fn journals_a_fit_cannot_use_are_refused_by_name_saying_why() {
    let dir = tempfile::tempdir().expect("tempdir");
    let made = journals(dir.path(), &[("missions/demo.mission", 1)]);
    let good = &made[0];
    let at = |name: &str| dir.path().join(name);
    // Another furrow's: another header version, or phases without pieces.
    edited(good, &at("v2.jsonl"), |i, l| {
        Some(if i == 0 { l.replace("\"version\":1", "\"version\":2") } else { l.into() })
    });
    let (code, e) = refused(&[arg(&at("v2.jsonl"))]);
    assert_eq!(code, Some(1));
    assert!(
        e.contains("v2.jsonl was written by another furrow (journal version 2")
            && e.contains("re-run the mission with this furrow"),
        "{e}"
    );
    edited(good, &at("old.jsonl"), |_, l| {
        Some(match l.find(",\"planned_s\":") {
            Some(cut) => format!("{}}}", &l[..cut]),
            None => l.into(),
        })
    });
    let (code, e) = refused(&[arg(&at("old.jsonl"))]);
    assert_eq!(code, Some(1));
    assert!(e.contains("old.jsonl was written by a furrow before `furrow calibrate`"), "{e}");
    // Two robots: the simulator's journal and a real robot's.
    edited(good, &at("north.jsonl"), |i, l| {
        Some(if i == 0 {
            l.replace("\"vehicle\":\"simulator\"", "\"vehicle\":\"amiga-north\"")
        } else {
            l.into()
        })
    });
    let (code, e) = refused(&[arg(good), arg(&at("north.jsonl"))]);
    assert_eq!(code, Some(1));
    assert!(
        e.contains("was driven by the simulator and")
            && e.contains("north.jsonl by the robot `amiga-north`"),
        "{e}"
    );
    // Not a journal, empty, missing, a directory.
    std::fs::write(at("notes.txt"), "field notes\n").expect("written");
    std::fs::write(at("empty.jsonl"), "").expect("written");
    for (path, why) in [
        (at("notes.txt"), "is not a furrow journal: its first line is not a journal header"),
        (at("empty.jsonl"), "is not a furrow journal: it is empty"),
        (at("missing.jsonl"), "missing.jsonl: cannot read it"),
        (dir.path().to_path_buf(), "cannot read it"),
    ] {
        let (code, e) = refused(&[arg(&path)]);
        assert_eq!(code, Some(1), "{e}");
        assert!(e.contains(why) && e.contains(arg(&path)), "{path:?}: {e}");
    }
    // Too few clean phases: the counts.
    edited(good, &at("short.jsonl"), |i, l| (i < 3).then(|| l.to_string()));
    let (code, e) = refused(&[arg(&at("short.jsonl"))]);
    assert_eq!(code, Some(1));
    assert!(e.contains("the journals have 2 clean phases") && e.contains("needs at least"), "{e}");
    // Hostile numbers: refused by line, never a panic or a fit that runs for ever.
    for (from, to) in [
        ("\"time_s\":", "\"time_s\":-3,\"x\":"),
        ("\"time_s\":", "\"time_s\":1e308,\"x\":"),
        ("\"lane_m\":", "\"lane_m\":1e300,\"x\":"),
        ("\"pieces\":[", "\"pieces\":[{\"turn_deg\":\"NaN\"},"),
    ] {
        edited(good, &at("hostile.jsonl"), |i, l| {
            Some(if i == 1 { l.replacen(from, to, 1) } else { l.into() })
        });
        let (code, e) = refused(&[arg(&at("hostile.jsonl"))]);
        assert_eq!(code, Some(1), "{to}: {e}");
        assert!(e.contains("hostile.jsonl: line 2 "), "{to}: {e}");
    }
    // A header's timing no robot has: refused, not fitted from.
    edited(good, &at("zero.jsonl"), |i, l| {
        Some(if i == 0 { l.replace("\"speed_mps\":0.8", "\"speed_mps\":0.0") } else { l.into() })
    });
    let (code, e) = refused(&[arg(&at("zero.jsonl"))]);
    assert_eq!(code, Some(1));
    assert!(e.contains("timing settings are not all positive numbers"), "{e}");
}

#[test]
fn the_fit_is_written_into_a_robot_file_keeping_what_the_user_wrote() {
    let dir = tempfile::tempdir().expect("tempdir");
    let made = journals(dir.path(), &[("missions/demo.mission", 1)]);
    let run = |robot: &Path| {
        let out = furrow(
            &[
                "calibrate",
                arg(&made[0]),
                "--mission",
                "missions/demo.mission",
                "--write",
                arg(robot),
            ],
            "",
        );
        assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
        stdout(&out)
    };
    // A new file: a robot file the run can use, named after it, with the fitted timing.
    let new = dir.path().join("x.yaml");
    assert!(run(&new).contains("made the robot file"));
    let file = furrow::amiga::config::RobotFile::load(&new).expect("a robot file");
    assert_eq!(file.name, "x");
    let keys: Vec<&str> = file.timing.settings.iter().map(|(k, _)| *k).collect();
    assert_eq!(keys, ["speed_mps", "reverse_speed_mps", "accel_mps2", "yaw_rate_dps", "dwell_s"]);
    let speed = file.timing.settings[0].1;
    assert!((speed - 0.8).abs() < 0.04, "{speed}");
    // An existing one keeps every byte the user wrote, comments too; written again, its
    // timing section is replaced, not repeated.
    let shipped = std::fs::read_to_string("robots/amiga.yaml").expect("shipped");
    let mine = dir.path().join("amiga.yaml");
    std::fs::write(&mine, &shipped).expect("copy");
    assert!(run(&mine).contains("wrote the fitted timing into"));
    let once = std::fs::read_to_string(&mine).expect("written");
    assert!(once.starts_with(&shipped), "{once}");
    assert!(
        once[shipped.len()..].starts_with("timing:  # fitted by furrow calibrate from "),
        "{once}"
    );
    run(&mine);
    let twice = std::fs::read_to_string(&mine).expect("written");
    assert_eq!(twice, once);
    assert_eq!(twice.matches("\ntiming:").count(), 1);
}

/// A run on a robot whose file has a `timing:` section plans, estimates and drives with
/// it, says so for each setting it replaces, and journals it.
#[test]
fn a_run_on_a_robot_file_with_timing_plans_with_it_and_says_so() {
    let (fake, _) = crate::amiga_run::fake_at_start();
    let (dir, mission, robot) = crate::amiga_run::setup(&fake);
    let mut text = std::fs::read_to_string(&robot).expect("robot file");
    text.push_str("timing:\n  speed_mps: 0.6\n  dwell_s: 0.2\n");
    std::fs::write(&robot, text).expect("written");
    let (out, report) = crate::amiga_run::run_on_robot(dir.path(), &mission, &robot, 90.0);
    let note =
        format!("note: robot file {} sets speed 0.6 m/s (the mission says 1 m/s)", arg(&robot));
    assert!(out.contains(&note), "{out:#?}");
    // The mission's dwell is 0.2 s already: nothing replaced, nothing said.
    assert!(!out.iter().any(|l| l.contains("sets dwell")), "{out:#?}");
    assert_eq!(report["samples"].as_array().map(Vec::len), Some(2), "{report}");
    let journal =
        std::fs::read_to_string(dir.path().join("runs/two.journal.jsonl")).expect("journal");
    let header: serde_json::Value =
        serde_json::from_str(journal.lines().next().expect("header")).expect("JSON");
    assert_eq!(header["timing"]["speed_mps"], 0.6, "{header}");
    assert_eq!(header["vehicle"], "fake-amiga", "{header}");
    // The first lane, 2 m at 0.6 m/s, was estimated so.
    let phase: serde_json::Value = serde_json::from_str(
        journal.lines().find(|l| l.contains("\"kind\":\"phase\"")).expect("a phase"),
    )
    .expect("JSON");
    let model = furrow::timing::TimeModel::of(&furrow::robot::Robot {
        speed_mps: 0.6,
        dwell_s: 0.2,
        ..furrow::robot::Robot::AMIGA
    });
    assert_eq!(phase["planned_s"].as_f64(), Some(model.lane_s(2.0, true)), "{phase}");
}

/// A mission on demo-8 with `budget` (e.g. `budget 40 s`) or none.
fn two_samples(dir: &Path, budget: &str) -> PathBuf {
    let mission = dir.join("two.mission");
    let text = format!(
        "mission \"two\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 12 m\nsample row 5 at 16 m\n{budget}\n"
    );
    std::fs::write(&mission, text).expect("mission written");
    mission
}

/// The estimate `furrow plan --json` prints for `mission`, with `more` arguments.
fn estimate_s(mission: &Path, more: &[&str]) -> f64 {
    let out = furrow(&[&["plan", arg(mission), "--json"][..], more].concat(), "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let plan: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    plan["totals"]["duration_s"].as_f64().expect("a duration")
}

/// `check`, `plan` and `sim` take `--robot ROBOT_FILE` as `run --vehicle` does: the
/// estimate, the budget check and the dry run are the robot file's robot's, each replaced
/// setting is said (on standard error, out of `plan --json`), and a dry run made so resumes
/// only with the same timing.
#[test]
fn check_plan_and_sim_estimate_and_drive_with_a_robot_files_timing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let robot = dir.path().join("slow.yaml");
    std::fs::write(
        &robot,
        "name: slow\namiga:\n  host: 127.0.0.1\n  canbus_port: 6001\n  filter_port: 20001\ntiming:\n  speed_mps: 0.4\n  accel_mps2: 0.2\n",
    )
    .expect("robot file");
    let mission = two_samples(dir.path(), "");
    let mission_s = estimate_s(&mission, &[]);
    let robot_s = estimate_s(&mission, &["--robot", arg(&robot)]);
    // The program the robot file's settings compile to, exactly.
    let text = std::fs::read_to_string(&mission).expect("mission");
    let checked = furrow::mission::check(furrow::mission::Source::new("two.mission", text));
    let mut m = checked.mission.expect("checks");
    m.robot = furrow::robot::Robot { speed_mps: 0.4, accel_mps2: 0.2, ..m.robot };
    assert_eq!(robot_s, furrow::program::compile(&m).totals.duration_s);
    assert!(robot_s > mission_s + 5.0, "{robot_s} s against {mission_s} s");
    let out = furrow(&["plan", arg(&mission), "--robot", arg(&robot)], "");
    let note =
        format!("note: robot file {} sets speed 0.4 m/s (the mission says 1 m/s)", arg(&robot));
    assert!(stderr(&out).contains(&note), "{}", stderr(&out));

    // A budget the mission's robot keeps and the robot file's does not.
    let budget = format!("budget {} s", ((mission_s + robot_s) / 2.0).round());
    let mission = two_samples(dir.path(), &budget);
    let out = furrow(&["check", arg(&mission)], "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    let out = furrow(&["check", arg(&mission), "--robot", arg(&robot)], "");
    assert_ne!(out.status.code(), Some(0), "{}", stdout(&out));
    assert!(stderr(&out).contains("over its budget"), "{}", stderr(&out));

    // The dry run drives the robot file's robot: it takes what the estimate says.
    let mission = two_samples(dir.path(), "");
    let (journal, report) = (dir.path().join("j.jsonl"), dir.path().join("r.json"));
    let sim = ["sim", arg(&mission), "--robot", arg(&robot), "--journal", arg(&journal)];
    let out = furrow(&[&sim[..], &["--json", arg(&report)]].concat(), "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    assert!(stdout(&out).contains(&note), "{}", stdout(&out));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    let sim_s = report["totals"]["sim_time_s"].as_f64().expect("a time");
    assert!((sim_s - robot_s).abs() <= 0.03 * sim_s, "simulated {sim_s} s, estimated {robot_s} s");
    // Resumed without the robot file, the replay would be another run: refused, the
    // journal as it was.
    let before = std::fs::read(&journal).expect("journal");
    let out = furrow(&["sim", arg(&mission), "--resume", arg(&journal)], "");
    assert_ne!(out.status.code(), Some(0), "{}", stdout(&out));
    let said = stderr(&out);
    assert!(
        said.contains("other timing settings (speed_mps 0.4 (now 1), accel_mps2 0.2 (now 0.5))"),
        "{said}"
    );
    assert!(said.contains("--robot ROBOT_FILE"), "{said}");
    assert_eq!(std::fs::read(&journal).expect("journal"), before);
    let out =
        furrow(&["sim", arg(&mission), "--resume", arg(&journal), "--robot", arg(&robot)], "");
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
    // Queries on a field have no mission for the file's timing to replace.
    let out = furrow(
        &[
            "plan",
            "--field",
            "demo-8",
            "--from",
            "lane=1,y=0,heading=up",
            "--to",
            "row=2,y=3",
            "--robot",
            arg(&robot),
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(64), "{}", stderr(&out));
}
