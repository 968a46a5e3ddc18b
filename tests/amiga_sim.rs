//! `furrow amiga-sim` (issue 29): farm-ng's services over a simulated Amiga, rehearsed
//! against with `furrow run --vehicle` as a user would, in two processes; its faults from
//! the input; ports in use and bad input refused.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use crate::amiga_run::{path, run_on_robot};

const MISSION: &str = "mission \"two\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 12 m as \"s-1\"\nsample row 5 at 16 m as \"s-2\"\n";

/// A running `furrow amiga-sim` with `args`: the process, its input and its output lines.
struct AmigaSim {
    child: Child,
    input: Option<ChildStdin>,
    lines: Receiver<String>,
}

impl AmigaSim {
    fn start(args: &[&str]) -> AmigaSim {
        let mut child = Command::new(env!("CARGO_BIN_EXE_furrow"))
            .arg("amiga-sim")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("amiga-sim starts");
        let input = child.stdin.take().expect("stdin");
        let (send, lines) = channel();
        for out in [
            Box::new(child.stdout.take().expect("stdout")) as Box<dyn std::io::Read + Send>,
            Box::new(child.stderr.take().expect("stderr")),
        ] {
            let send = send.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines().map_while(Result::ok) {
                    let _ = send.send(line);
                }
            });
        }
        AmigaSim { child, input: Some(input), lines }
    }

    /// The next line it prints that contains `text`, within 20 s.
    fn said(&self, text: &str) -> String {
        let deadline = std::time::Instant::now() + Duration::from_secs(20);
        while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) if line.contains(text) => return line,
                Ok(_) => {}
                Err(_) => break,
            }
        }
        panic!("amiga-sim never said {text:?}");
    }

    fn tell(&mut self, line: &str) {
        let input = self.input.as_mut().expect("the input is open");
        writeln!(input, "{line}").expect("amiga-sim reads its input");
    }

    /// Ends its input; how it exited, within `seconds`.
    fn end(&mut self, seconds: f64) -> Option<std::process::ExitStatus> {
        self.input = None;
        let deadline = std::time::Instant::now() + Duration::from_secs_f64(seconds);
        while std::time::Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// The canbus and filter ports it says it serves on.
    fn ports(&self) -> (u16, u16) {
        let line = self.said("canbus service (/twist) at");
        let ports: Vec<u16> = line
            .split("http://")
            .skip(1)
            .filter_map(|s| s.split(',').next()?.rsplit(':').next()?.trim().parse().ok())
            .collect();
        assert_eq!(ports.len(), 2, "{line}");
        (ports[0], ports[1])
    }
}

impl Drop for AmigaSim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The field x of a `status` line.
fn field_x(status: &str) -> f64 {
    let rest = status.split("field x ").nth(1).expect(status);
    rest.split_whitespace().next().and_then(|n| n.parse().ok()).expect(status)
}

/// The shipped robots/amiga-sim.yaml with its ports replaced by `canbus` and `filter`.
fn robot_file(dir: &Path, canbus: u16, filter: u16) -> std::path::PathBuf {
    let shipped = std::fs::read_to_string("robots/amiga-sim.yaml").expect("shipped");
    let text = shipped
        .replace("canbus_port: 6001", &format!("canbus_port: {canbus}"))
        .replace("filter_port: 20001", &format!("filter_port: {filter}"));
    assert_ne!(text, shipped, "the shipped file names the default ports");
    let file = dir.join("amiga-sim.yaml");
    std::fs::write(&file, text).expect("robot file");
    file
}

#[test]
fn a_mission_is_rehearsed_on_amiga_sim_with_the_shipped_robot_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = dir.path().join("two.mission");
    std::fs::write(&mission, MISSION).expect("mission");
    let mut sim = AmigaSim::start(&[path(&mission), "--canbus-port", "0", "--filter-port", "0"]);
    let (canbus, filter) = sim.ports();
    let standing = sim.said("the robot stands at lane 3, 10 m facing up on demo-8");
    assert!(standing.contains("it stops 500 ms after the last twist"), "{standing}");
    let robot = robot_file(dir.path(), canbus, filter);
    let (out, report) = run_on_robot(dir.path(), &mission, &robot, 120.0);
    assert!(out.iter().any(|l| l.starts_with("REAL ROBOT amiga-sim")), "{out:#?}");
    let samples = report["samples"].as_array().expect("samples");
    assert_eq!(samples.len(), 2, "{report}");
    // Each within furrow's own tolerance, by its estimate (RTK-like noise of 2 cm, and the
    // control period's lateness when the machine is busy, take it past 5 cm at times).
    for sample in samples {
        assert_eq!(sample["status"], "ok", "{sample}");
    }
    // The truth: it stands at the last sample, half a row spacing from row 5, at 16 m,
    // within 5 cm (the field frame tied to a second of the filter's estimates at rest).
    sim.tell("status");
    let status = sim.said("true pose in the field");
    let number = |key: &str| -> f64 {
        let rest = status.split(key).nth(1).expect(key);
        rest.split_whitespace().next().and_then(|n| n.parse().ok()).expect("a number")
    };
    let field = furrow::field::resolve("demo-8").expect("demo-8");
    let from_row_m = (number("x ") - field.row_x_m(5)).abs();
    assert!((from_row_m - field.row_spacing_m() / 2.0).abs() < 0.05, "{status}");
    assert!((number(", y ") - 16.0).abs() < 0.05, "{status}");
}

#[test]
fn faults_come_from_the_input_and_bad_lines_are_answered() {
    let mut sim = AmigaSim::start(&[
        "--field",
        "demo-8",
        "--start",
        "lane=1,y=0,heading=up",
        "--canbus-port",
        "0",
        "--filter-port",
        "0",
        "--world-offset",
        "-41,7.5,115",
    ]);
    let _ = sim.ports();
    let standing = sim.said("the robot stands at lane 1, 0 m facing up on demo-8");
    // The field's origin at (-41, 7.5) turned 115 degrees: lane 1's start is there in the
    // world, facing up the rows (the field's +y) turned so.
    let x_f = furrow::field::resolve("demo-8").expect("demo-8").lane_x_m(1);
    let turn = 115f64.to_radians();
    let (x, y) = (-41.0 + x_f * turn.cos(), 7.5 + x_f * turn.sin());
    let want = format!("world x {x:.2} m, y {y:.2} m, yaw -155.0 deg");
    assert!(standing.contains(&want), "{standing}\nwanted {want}");
    sim.tell("diverge 0.5");
    sim.said("the filter is not converged for 0.5 s");
    sim.tell("stall 1");
    sim.said("no /state for 1 s");
    sim.tell("sigma 0.3");
    sim.said("the filter's position sigma is 0.3 m");
    sim.tell("dance 3");
    sim.said("`dance 3` is not a fault: diverge S, sigma M, stall S, link S, push M, slip P, estop, clear, die, revive or status");
    sim.tell("link 0.5");
    sim.said("twists go unanswered for 0.5 s");
    sim.tell("slip 0.1");
    sim.said("the wheels slip by 0.1 of their speed");
    sim.tell("slip 2");
    sim.said("`slip 2`: a slip is a share, 0 to 1");
    sim.tell("estop");
    sim.said("the e-stop is down");
    sim.tell("clear");
    sim.said("the e-stop is released");
    // Shoved 0.3 m to its left, facing up the rows: 0.3 m less x in the field.
    sim.tell("status");
    let before = field_x(&sim.said("true pose in the field"));
    sim.tell("push 0.3");
    sim.said("the robot was shoved 0.3 m to its left");
    sim.tell("status");
    let after = field_x(&sim.said("true pose in the field"));
    assert!((before - after - 0.3).abs() < 0.002, "{before} -> {after}");
    sim.tell("stall -1");
    sim.said("`stall -1` needs seconds (a number from 0 to 1000000)");
    sim.tell("die");
    sim.said("the services exited");
    sim.tell("revive");
    sim.said("the services are back on the same ports");
    let status = sim.end(10.0);
    assert!(status.is_some_and(|s| s.success()), "{status:?}");
}

#[test]
fn a_port_in_use_a_bad_mission_and_a_bad_start_are_refused() {
    let held = std::net::TcpListener::bind("127.0.0.1:0").expect("a port");
    let port = held.local_addr().expect("addr").port().to_string();
    let out = crate::support::furrow(
        &[
            "amiga-sim",
            "--field",
            "demo-8",
            "--start",
            "lane=1,y=0,heading=up",
            "--canbus-port",
            &port,
            "--filter-port",
            "0",
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(1));
    let said = crate::support::stderr(&out);
    assert!(
        said.contains(&format!("port {port} on 127.0.0.1 is in use"))
            && said.contains("--canbus-port"),
        "{said}"
    );
    let out = crate::support::furrow(
        &[
            "amiga-sim",
            "--field",
            "demo-8",
            "--start",
            "lane=99,y=0,heading=up",
            "--canbus-port",
            "0",
            "--filter-port",
            "0",
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(3), "{}", crate::support::stderr(&out));
    assert!(crate::support::stderr(&out).contains("lane 99"), "{}", crate::support::stderr(&out));
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.mission");
    std::fs::write(&bad, "mission \"bad\" on field \"demo-8\"\nstart at lane 42, 0 m, heading up\nsample row 3 at 2 m\n").expect("mission");
    let out = crate::support::furrow(
        &["amiga-sim", path(&bad), "--canbus-port", "0", "--filter-port", "0"],
        "",
    );
    assert_eq!(out.status.code(), Some(1), "{}", crate::support::stderr(&out));
}
