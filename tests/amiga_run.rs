//! `furrow run --vehicle` end to end: the binary drives an in-process fake Amiga (a
//! `SimVehicle` behind an EventService on 127.0.0.1) through a robot file, headless, with
//! the sample action a shell script; a killed and restarted robot pauses the run until the
//! operator resumes it on standard input. Every wait is bounded.

use std::io::{BufRead, BufReader, Write};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use furrow::amiga::fake::{FakeAmiga, FakeOptions, FilterHealth};
use furrow::control::Limits;
use furrow::robot::FieldPose;
use furrow::sim::{Noise, SimVehicle};

/// Two samples 4 m apart up lane 3 of demo-8, a short dwell.
const MISSION: &str = "mission \"two\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 12 m as \"s-1\"\nsample row 3 at 16 m as \"s-2\"\n";

/// A fake Amiga standing at the mission's start, in a world frame offset and turned from
/// the field's (the start calibration ties them).
pub(crate) fn fake_at_start() -> (FakeAmiga, FieldPose) {
    let start_in_world = FieldPose { x_m: -41.0, y_m: 7.5, yaw_rad: 2.0 };
    let limits = Limits::of(&furrow::robot::Robot::AMIGA);
    // The filter's output, not raw GPS: a centimetre of noise (RTK, filtered).
    let noise = Noise { position_m: 0.01, ..Noise::default() };
    let behind = SimVehicle::new(start_in_world, limits, noise, 9);
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("an address");
    let fake = FakeAmiga::start(addr, behind, FakeOptions::default()).expect("the fake starts");
    (fake, start_in_world)
}

/// A mission, a robot file for `fake` and a sample script (appending its arguments to
/// `samples.txt`) in a fresh directory.
pub(crate) fn setup(fake: &FakeAmiga) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let port: u16 =
        fake.endpoint().rsplit(':').next().and_then(|p| p.parse().ok()).expect("a port");
    setup_ports(port, port)
}

/// [`setup`] for a robot whose services listen on these ports of 127.0.0.1.
fn setup_ports(canbus: u16, filter: u16) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mission = dir.path().join("two.mission");
    std::fs::write(&mission, MISSION).expect("mission written");
    let script = dir.path().join("sample.sh");
    let log = dir.path().join("samples.txt");
    std::fs::write(
        &script,
        format!("#!/bin/sh\necho \"$1 $2 $FURROW_SAMPLE_LABEL\" >> '{}'\n", log.display()),
    )
    .expect("script written");
    let robot = dir.path().join("fake.yaml");
    std::fs::write(
        &robot,
        format!(
            "name: fake-amiga\namiga:\n  host: 127.0.0.1\n  canbus_port: {canbus}\n  filter_port: {filter}\nsample:\n  command: [/bin/sh, {}, \"{{row}}\", \"{{y_m}}\"]\n  timeout_s: 10\n",
            script.display()
        ),
    )
    .expect("robot file written");
    (dir, mission, robot)
}

/// `furrow run` with `args`, its stdout read line by line (its stderr drained, so a full
/// pipe never blocks it).
pub(crate) fn start(args: &[&str]) -> (Child, Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(args)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("furrow runs");
    let lines = lines_of(child.stdout.take().expect("stdout"));
    let _ = lines_of(child.stderr.take().expect("stderr"));
    (child, lines)
}

/// The lines `from` gives, read to its end on a thread of their own.
pub(crate) fn lines_of(from: impl std::io::Read + Send + 'static) -> Receiver<String> {
    let (tx, lines) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(from).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    lines
}

/// Waits for a line containing `text`, at most `seconds`; every line seen goes to `seen`.
pub(crate) fn wait_for(
    lines: &Receiver<String>,
    text: &str,
    seconds: f64,
    seen: &mut Vec<String>,
) -> bool {
    let started = Instant::now();
    while started.elapsed().as_secs_f64() < seconds {
        if let Ok(line) = lines.recv_timeout(Duration::from_millis(100)) {
            let found = line.contains(text);
            seen.push(line);
            if found {
                return true;
            }
        }
    }
    false
}

/// Waits for the process's end, at most `seconds` (killed after that).
pub(crate) fn finish(mut child: Child, seconds: f64) -> Option<std::process::ExitStatus> {
    let started = Instant::now();
    while started.elapsed().as_secs_f64() < seconds {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

pub(crate) fn path(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// The robot's distance from `to` in the world frame.
fn moved(fake: &FakeAmiga, to: FieldPose) -> f64 {
    let p = fake.true_pose().expect("a pose");
    (p.x_m - to.x_m).hypot(p.y_m - to.y_m)
}

/// `furrow run MISSION --vehicle ROBOT --headless --go --json DIR/report.json`, waited for
/// at most `seconds` (it must end by itself, successfully): its lines and its report.
pub(crate) fn run_on_robot(
    dir: &Path,
    mission: &Path,
    robot: &Path,
    seconds: f64,
) -> (Vec<String>, serde_json::Value) {
    let json = dir.join("report.json");
    let args = [
        "run",
        path(mission),
        "--vehicle",
        path(robot),
        "--headless",
        "--go",
        "--json",
        path(&json),
    ];
    let (child, lines) = start(&args);
    let status = finish(child, seconds);
    let out: Vec<String> = lines.try_iter().collect();
    assert!(status.is_some_and(|s| s.success()), "{status:?}\n{}", out.join("\n"));
    let text = std::fs::read_to_string(&json).expect("the report");
    (out, serde_json::from_str(&text).expect("the report is JSON"))
}

#[test]
fn furrow_run_drives_the_robot_of_a_robot_file_to_every_sample() {
    let (fake, start_in_world) = fake_at_start();
    let (dir, mission, robot) = setup(&fake);
    let (out, report) = run_on_robot(dir.path(), &mission, &robot, 90.0);
    assert!(out.iter().any(|l| l.starts_with("REAL ROBOT fake-amiga")), "{out:#?}");
    let samples = report["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), 2, "{report}");
    for sample in samples {
        assert_eq!(sample["status"], "ok", "{sample}");
        let y_error = sample["y_error_m"].as_f64().expect("sampled");
        let lateral = sample["lateral_error_m"].as_f64().expect("sampled");
        assert!(y_error < 0.05 && lateral < 0.05, "{sample}");
    }
    // The arm's program ran at each sample with the sample's row, y and label.
    let taken = std::fs::read_to_string(dir.path().join("samples.txt")).expect("samples taken");
    assert_eq!(taken, "3 12.000 s-1\n3 16.000 s-2\n");
    // 6 m up the lane, in the robot's own (turned, offset) world frame; at rest at the end.
    let d = moved(&fake, start_in_world);
    assert!((d - 6.0).abs() < 0.1, "moved {d} m");
    let (last, _) = fake.last_twist().expect("twists");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
}

#[test]
fn a_killed_robot_pauses_the_run_until_the_operator_resumes_it() {
    let (mut fake, _) = fake_at_start();
    let (dir, mission, robot) = setup(&fake);
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let (mut child, lines) = start(&args);
    let mut seen = Vec::new();
    assert!(wait_for(&lines, "sample 1/2", 60.0, &mut seen), "{seen:#?}");
    fake.kill();
    assert!(wait_for(&lines, "fault: ", 10.0, &mut seen), "no fault: {seen:#?}");
    std::thread::sleep(Duration::from_millis(500));
    fake.restart().expect("the fake comes back on its port");
    // Paused: the robot back does not move it until the operator says so.
    let at = fake.true_pose().expect("a pose");
    std::thread::sleep(Duration::from_millis(1500));
    assert!(moved(&fake, at) < 0.01, "moved before the resume");
    let stdin = child.stdin.as_mut().expect("stdin");
    // A line that is not text is answered, and the next one still taken.
    stdin.write_all(b"\xff\xfe\nresume\n").expect("resume sent");
    stdin.flush().expect("flushed");
    assert!(wait_for(&lines, "sample 2/2", 60.0, &mut seen), "{seen:#?}");
    assert!(seen.iter().any(|l| l.contains("is no command")), "{seen:#?}");
    let status = finish(child, 30.0).expect("the run ends by itself");
    seen.extend(lines.try_iter());
    assert!(status.success(), "{status:?}\n{}", seen.join("\n"));
    let fault = seen.iter().find(|l| l.contains("fault: ")).expect("a fault line");
    assert!(fault.contains("the robot is stopped and the run paused"), "{fault}");
    assert!(seen.iter().any(|l| l.contains("sample 2/2 (s-2) row 3 at 16 m: ok")), "{seen:#?}");
    // The journal has the fault with its time and the link's state then.
    let journal =
        std::fs::read_to_string(dir.path().join("runs/two.journal.jsonl")).expect("journal");
    let fault =
        journal.lines().find(|l| l.starts_with("{\"kind\":\"fault\"")).expect("a fault line");
    for key in ["\"time_s\"", "\"link\":{", "\"estimate_age_s\"", "\"latency_ms\""] {
        assert!(fault.contains(key), "{fault}");
    }
}

/// A run on the robot left after its first sample (the operator quit) is continued from
/// its journal where the robot stands: nothing of the past is driven again, the second
/// sample is planned from there and taken, and the report holds both.
#[test]
fn a_stopped_run_on_the_robot_continues_from_where_the_robot_stands() {
    let (fake, _) = fake_at_start();
    let (dir, mission, robot) = setup(&fake);
    let journal = dir.path().join("run.jsonl");
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let first: Vec<&str> = args.iter().copied().chain(["--journal", path(&journal)]).collect();
    let (mut child, lines) = start(&first);
    let mut seen = Vec::new();
    assert!(wait_for(&lines, "sample 1/2", 60.0, &mut seen), "{seen:#?}");
    let stdin = child.stdin.as_mut().expect("stdin");
    stdin.write_all(b"quit\n").expect("quit sent");
    stdin.flush().expect("flushed");
    let status = finish(child, 30.0).expect("the run leaves");
    seen.extend(lines.try_iter());
    assert!(status.success(), "{status:?}\n{}", seen.join("\n"));
    let hint = seen.iter().find(|l| l.starts_with("resume with:")).expect("a resume hint");
    assert!(hint.contains("--vehicle") && hint.contains("--resume"), "{hint}");
    let json = dir.path().join("report.json");
    let resumed: Vec<&str> =
        args.iter().copied().chain(["--resume", path(&journal), "--json", path(&json)]).collect();
    let (child, lines) = start(&resumed);
    let status = finish(child, 90.0).expect("the continued run ends by itself");
    let out: Vec<String> = lines.try_iter().collect();
    assert!(status.success(), "{status:?}\n{}", out.join("\n"));
    let said = out.iter().find(|l| l.starts_with("continuing on fake-amiga")).expect("says so");
    assert!(said.contains("1 of 2 samples were finished, the other 1 are planned"), "{said}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("report")).expect("JSON");
    let statuses: Vec<&str> = report["samples"]
        .as_array()
        .expect("samples")
        .iter()
        .map(|s| s["status"].as_str().unwrap_or("?"))
        .collect();
    assert_eq!(statuses, ["ok", "ok"], "{report}");
    // Each sample was taken once; the journal holds both runs' robot lines.
    let taken = std::fs::read_to_string(dir.path().join("samples.txt")).expect("samples taken");
    assert_eq!(taken, "3 12.000 s-1\n3 16.000 s-2\n");
    let text = std::fs::read_to_string(&journal).expect("journal");
    assert_eq!(text.lines().filter(|l| l.starts_with("{\"kind\":\"vehicle\"")).count(), 2);
    // Its sample log goes on where the first run's ended, in the computer's UTC.
    let log = sample_log(&dir.path().join("run.samples.csv"));
    let rows: Vec<(&str, &str, &str, &str)> = log
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str(), r[19].as_str(), r[21].as_str()))
        .collect();
    assert_eq!(rows, [("1", "s-1", "utc", "ok"), ("2", "s-2", "utc", "ok")]);
    // Replaying it on the simulator is refused.
    let sim = crate::support::furrow(
        &["run", path(&mission), "--headless", "--resume", path(&journal)],
        "",
    );
    assert_eq!(sim.status.code(), Some(1));
    assert!(crate::support::stderr(&sim).contains("cannot be replayed"));
}

/// A sample log's rows, each its fields, checked to have the log's columns.
fn sample_log(path: &Path) -> Vec<Vec<String>> {
    let mut reader = csv::Reader::from_path(path).expect("a sample log");
    let header: Vec<&str> = reader.headers().expect("a header").iter().collect();
    assert_eq!(header, furrow::sim::sample_log::COLUMNS);
    assert_eq!(
        (header[19], header[21], header[22], header[23]),
        ("clock", "status", "why", "attempts")
    );
    reader.records().map(|r| r.expect("a row").iter().map(str::to_string).collect()).collect()
}

/// The arm's program fails: the first sample once (taken at the retry), the second every
/// time (failed after its two attempts, the run going on); each attempt runs the program
/// and the sample log counts them, with the program's own words for why.
#[test]
fn a_failing_arm_is_retried_and_its_attempts_logged() {
    let (fake, _) = fake_at_start();
    let (dir, mission, robot) = setup(&fake);
    let (once, log) = (dir.path().join("s1.once"), dir.path().join("samples.txt"));
    let script = format!(
        "#!/bin/sh\necho \"$1 $2 $FURROW_SAMPLE_LABEL\" >> '{}'\ncase \"$FURROW_SAMPLE_LABEL\" in\n  s-1) [ -f '{once}' ] && exit 0; touch '{once}'; echo 'gripper jammed' >&2; exit 1;;\n  s-2) echo 'no stalk found' >&2; exit 3;;\nesac\n",
        log.display(),
        once = once.display()
    );
    std::fs::write(dir.path().join("sample.sh"), script).expect("script written");
    let journal = dir.path().join("run.jsonl");
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let args: Vec<&str> = args.iter().copied().chain(["--journal", path(&journal)]).collect();
    let (child, lines) = start(&args);
    let status = finish(child, 90.0).expect("the run ends by itself");
    let out: Vec<String> = lines.try_iter().collect();
    assert_eq!(status.code(), Some(2), "a sample failed\n{}", out.join("\n"));
    let taken = std::fs::read_to_string(&log).expect("samples taken");
    assert_eq!(taken, "3 12.000 s-1\n3 12.000 s-1\n3 16.000 s-2\n3 16.000 s-2\n");
    assert!(
        out.iter().any(|l| l.contains("sample 1/2 (s-1): attempt 1 of 2 failed")
            && l.contains("gripper jammed")),
        "{out:#?}"
    );
    let text = std::fs::read_to_string(&journal).expect("journal");
    assert_eq!(text.matches("{\"kind\":\"attempt\"").count(), 2, "{text}");
    let rows = sample_log(&dir.path().join("run.samples.csv"));
    assert_eq!(rows.len(), 2);
    let (first, second) = (&rows[0], &rows[1]);
    assert_eq!((first[1].as_str(), first[21].as_str(), first[23].as_str()), ("s-1", "ok", "2"));
    assert_eq!(
        (second[1].as_str(), second[21].as_str(), second[23].as_str()),
        ("s-2", "failed", "2")
    );
    assert!(second[22].contains("no stalk found"), "{second:?}");
    // The trace of the real run: its clock is UTC, a pose every control period, and the
    // attempts among its events.
    let trace = std::fs::read_to_string(dir.path().join("run.telemetry.jsonl")).expect("a trace");
    let first = trace.lines().next().expect("a segment");
    assert!(first.starts_with("{\"kind\":\"segment\"") && first.contains("\"clock\":\"utc\""));
    assert!(trace.matches("{\"kind\":\"pose\"").count() > 20, "poses at the control rate");
    assert_eq!(trace.matches("trying again").count(), 2);
    // Taken now, by the computer's clock.
    let at =
        time::OffsetDateTime::parse(&second[18], &time::format_description::well_known::Rfc3339)
            .expect("an RFC 3339 time");
    let age = (time::OffsetDateTime::now_utc() - at).as_seconds_f64();
    assert!((0.0..120.0).contains(&age), "{at}");
}

#[test]
fn a_robot_whose_filter_has_not_converged_is_not_driven() {
    let (fake, start_in_world) = fake_at_start();
    fake.set_health(FilterHealth { converged: false, sigma_m: 0.5 });
    let (_dir, mission, robot) = setup(&fake);
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let (child, lines) = start(&args);
    let status = finish(child, 60.0).expect("furrow gives up by itself");
    assert_eq!(status.code(), Some(1));
    let _ = lines.try_iter().count();
    assert!(moved(&fake, start_in_world) < 0.01);
}

#[test]
fn a_real_robot_is_never_driven_without_an_explicit_go_or_from_a_bad_robot_file() {
    let (fake, start_in_world) = fake_at_start();
    let (dir, mission, robot) = setup(&fake);
    let headless = crate::support::furrow(
        &["run", path(&mission), "--vehicle", path(&robot), "--headless"],
        "",
    );
    assert_eq!(headless.status.code(), Some(64));
    assert!(crate::support::stderr(&headless).contains("starts only with --go"));
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "name: x\namiga:\n  hots: 127.0.0.1\n").expect("written");
    let o = crate::support::furrow(
        &["run", path(&mission), "--vehicle", path(&bad), "--headless", "--go"],
        "",
    );
    // Exit 1, as `run` documents for every error before it starts.
    assert_eq!(o.status.code(), Some(1), "{}", crate::support::stderr(&o));
    let e = crate::support::stderr(&o);
    assert!(e.contains("bad.yaml") && e.contains("unknown field `hots`"), "{e}");
    assert!(e.contains("did you mean `host`?"), "{e}");
    assert!(moved(&fake, start_in_world) < 0.01);
}

/// Against farm-ng's own SDK: `furrow run --headless` drives the mission on the Python fake
/// Amiga (farm-ng-core's EventServiceGrpc, farm-ng-amiga's messages, a noisy unicycle) to
/// every sample; the fake killed after the first sample and started again (the robot where
/// it stood), the run is paused with the fault said, and once resumed ends every sample.
#[test]
#[ignore = "needs farm-ng's Python SDK (tests/peers/requirements.txt): .ci/run installs it into target/peers; then cargo test --test integration peers -- --ignored"]
fn peers_furrow_run_drives_the_vendor_sdk_robot_through_a_restart() {
    let python = crate::amiga::peers_python();
    assert!(python.exists(), "no {} (see the #[ignore] reason)", python.display());
    let (canbus, filter) = (crate::amiga::free_port(), crate::amiga::free_port());
    let (dir, mission, robot) = setup_ports(canbus, filter);
    let state = dir.path().join("robot-state.txt");
    let script = Path::new(crate::support::ROOT).join("tests/peers/fake_amiga.py");
    let start_fake = || {
        let mut child = Command::new(&python)
            .arg(&script)
            .args(["--canbus-port", &canbus.to_string(), "--filter-port", &filter.to_string()])
            .args(["--x", "-41.0", "--y", "7.5", "--yaw", "2.0", "--noise", "0.01"])
            .args(["--lifetime", "120", "--state", path(&state)])
            .stdout(Stdio::piped())
            .spawn()
            .expect("the fake Amiga starts");
        // Its lines read to the end (a closed pipe would fail its prints), the first awaited.
        let first = lines_of(child.stdout.take().expect("its stdout"));
        let ready = first.recv_timeout(Duration::from_secs(30));
        assert_eq!(ready.as_deref(), Ok("ready"), "the fake did not come up");
        child
    };
    let mut fake = start_fake();
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let (mut child, lines) = start(&args);
    let mut seen = Vec::new();
    assert!(wait_for(&lines, "sample 1/2", 60.0, &mut seen), "{seen:#?}");
    let _ = fake.kill();
    let _ = fake.wait();
    assert!(wait_for(&lines, "fault: ", 10.0, &mut seen), "no fault: {seen:#?}");
    let mut fake = start_fake();
    std::thread::sleep(Duration::from_millis(1000));
    let stdin = child.stdin.as_mut().expect("stdin");
    stdin.write_all(b"resume\n").expect("resume sent");
    stdin.flush().expect("flushed");
    let done = wait_for(&lines, "sample 2/2", 60.0, &mut seen);
    let status = finish(child, 30.0);
    let _ = fake.kill();
    let _ = fake.wait();
    seen.extend(lines.try_iter());
    assert!(done, "{seen:#?}");
    assert!(status.is_some_and(|s| s.success()), "{status:?}\n{}", seen.join("\n"));
    for (n, label) in [("1/2", "s-1"), ("2/2", "s-2")] {
        assert!(
            seen.iter()
                .any(|l| l.contains(&format!("sample {n} ({label}) row 3")) && l.contains(": ok")),
            "{seen:#?}"
        );
    }
    let taken = std::fs::read_to_string(dir.path().join("samples.txt")).expect("samples taken");
    assert_eq!(taken, "3 12.000 s-1\n3 16.000 s-2\n");
}
