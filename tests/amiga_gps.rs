//! `furrow run --vehicle` on a geo-referenced field with a GPS, end to end: the binary drives
//! an in-process fake Amiga whose filter's world frame is turned and offset from the field's,
//! placed at the mission's start but turned 1.5 degrees from its lane (a placement by eye);
//! the GPS puts it in the field, corrects its heading as it drives, refuses a robot away from
//! the start, and pauses the run when the GPS and the filter disagree. Every wait is bounded.

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use nalgebra::{Isometry2, Vector2};

use crate::amiga_run::{finish, path, run_on_robot, start, wait_for};
use furrow::amiga::fake::{FakeAmiga, FakeGps, FakeOptions};
use furrow::control::Limits;
use furrow::field::{Field, builtin};
use furrow::robot::FieldPose;
use furrow::sim::{Noise, SimVehicle};

/// Two samples up lane 3 of the geo-referenced iowa-corn, 24 m apart.
const MISSION: &str = "mission \"gps\" on field \"iowa-corn\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 14 m as \"g-1\"\nsample row 3 at 34 m as \"g-2\"\n";

/// The antenna on the robot: behind the centre and to its left.
const ANTENNA: (f64, f64) = (-0.4, 0.2);

fn iowa() -> Field {
    let text = builtin::yaml("iowa-corn").expect("a shipped field");
    Field::from_yaml_str(text, "iowa-corn").expect("iowa-corn reads")
}

/// The filter's world frame: turned 37 degrees from the field's and far off.
fn field_from_world() -> Isometry2<f64> {
    Isometry2::new(Vector2::new(-812.4, 233.9), 37f64.to_radians())
}

/// A fake Amiga with a GPS, standing where `in_field` is (the filter, behind it, in its own
/// world frame).
fn fake_at(in_field: FieldPose) -> FakeAmiga {
    let field = Isometry2::new(Vector2::new(in_field.x_m, in_field.y_m), in_field.yaw_rad);
    let world = field_from_world().inverse() * field;
    let in_world = FieldPose {
        x_m: world.translation.x,
        y_m: world.translation.y,
        yaw_rad: world.rotation.angle(),
    };
    let limits = Limits::of(&furrow::robot::Robot::AMIGA);
    let noise = Noise { position_m: 0.01, ..Noise::default() };
    let behind = SimVehicle::new(in_world, limits, noise, 5);
    let gps = FakeGps {
        reference: iowa().geo().expect("iowa-corn is geo-referenced").clone(),
        field_from_world: field_from_world(),
        antenna_in_robot: Vector2::new(ANTENNA.0, ANTENNA.1),
        period: Duration::from_millis(100),
        sigma_m: 0.012,
        offset_m: Vector2::zeros(),
    };
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("an address");
    FakeAmiga::start_with(addr, behind, FakeOptions::default(), Some(gps)).expect("fake starts")
}

/// The mission's start, the robot turned `turn_deg` from the lane and `dx_m` across it.
fn placed(turn_deg: f64, dx_m: f64) -> FieldPose {
    FieldPose {
        x_m: iowa().lane_x_m(3) + dx_m,
        y_m: 10.05,
        yaw_rad: std::f64::consts::FRAC_PI_2 + turn_deg.to_radians(),
    }
}

/// The fake's true pose in the field.
fn true_in_field(fake: &FakeAmiga) -> FieldPose {
    let p = fake.true_pose().expect("a pose");
    let field = field_from_world() * Isometry2::new(Vector2::new(p.x_m, p.y_m), p.yaw_rad);
    FieldPose {
        x_m: field.translation.x,
        y_m: field.translation.y,
        yaw_rad: field.rotation.angle(),
    }
}

/// The mission and a robot file with a `gps` section for `fake`, in a fresh directory.
fn setup(fake: &FakeAmiga) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let port = fake.endpoint().rsplit(':').next().map(str::to_string).expect("a port");
    setup_ports("fake-amiga", [&port, &port, &port])
}

/// The mission and a robot file named `name` whose canbus, filter and gps services listen on
/// `ports` of 127.0.0.1, in a fresh directory.
fn setup_ports(name: &str, ports: [&str; 3]) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let [canbus, filter, gps] = ports;
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mission = dir.path().join("gps.mission");
    std::fs::write(&mission, MISSION).expect("mission written");
    let robot = dir.path().join("fake.yaml");
    let (forward, left) = ANTENNA;
    std::fs::write(
        &robot,
        format!(
            "name: {name}\namiga:\n  host: 127.0.0.1\n  canbus_port: {canbus}\n  filter_port: {filter}\ngps:\n  port: {gps}\n  antenna: {{ forward_m: {forward}, left_m: {left} }}\n"
        ),
    )
    .expect("robot file written");
    (dir, mission, robot)
}

#[test]
fn the_gps_puts_the_robot_in_the_field_and_corrects_a_placement_turned_from_its_lane() {
    let fake = fake_at(placed(1.5, 0.0));
    let (dir, mission, robot) = setup(&fake);
    let (out, report) = run_on_robot(dir.path(), &mission, &robot, 120.0);
    let ready = out.iter().find(|l| l.contains("is ready")).expect("a ready line");
    assert!(ready.contains("the GPS puts it 0.0") && ready.contains("refined"), "{ready}");
    let samples = report["samples"].as_array().expect("samples");
    assert!(samples.iter().all(|s| s["status"] == "ok"), "{report}");
    // The truth, which furrow never saw: the robot ends at the second sample, in its lane.
    // Placed 1.5 degrees off and not corrected, it would be 0.6 m across at 34 m.
    let end = true_in_field(&fake);
    let lane_x = iowa().lane_x_m(3);
    assert!((end.x_m - lane_x).abs() < 0.05 && (end.y_m - 34.0).abs() < 0.05, "{end:?}");
    let text = std::fs::read_to_string(dir.path().join("runs/gps.journal.jsonl")).expect("journal");
    let vehicle = text.lines().find(|l| l.starts_with("{\"kind\":\"vehicle\"")).expect("a line");
    assert!(vehicle.contains("\"alignment\":\"gps\""), "{vehicle}");
}

#[test]
fn a_robot_the_gps_finds_away_from_the_start_is_not_driven() {
    // In the next lane: a start-pose calibration could not tell.
    let fake = fake_at(placed(0.0, 0.76));
    let (_dir, mission, robot) = setup(&fake);
    let before = fake.true_pose().expect("a pose");
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let out = crate::support::furrow(&args, "");
    assert_eq!(out.status.code(), Some(1), "{}", crate::support::stdout(&out));
    let err = crate::support::stderr(&out);
    assert!(err.contains("the GPS puts fake-amiga in lane 4"), "{err}");
    // 0.76 m across, give or take the GPS's noise.
    let off: f64 = err
        .split(" m from the mission's start")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("the distance");
    assert!((off - 0.76).abs() < 0.04 && err.contains("drive it to the start"), "{err}");
    let after = fake.true_pose().expect("a pose");
    assert!((after.x_m - before.x_m).hypot(after.y_m - before.y_m) < 0.01, "it moved");
}

#[test]
fn a_gps_that_jumps_away_from_the_filter_pauses_the_run_until_it_agrees_again() {
    let fake = fake_at(placed(0.0, 0.0));
    let (_dir, mission, robot) = setup(&fake);
    let args = ["run", path(&mission), "--vehicle", path(&robot), "--headless", "--go"];
    let (mut child, lines) = start(&args);
    let mut seen = Vec::new();
    assert!(wait_for(&lines, "sample 1/2", 60.0, &mut seen), "{seen:#?}");
    fake.set_gps_offset(Vector2::new(0.0, 1.0));
    assert!(wait_for(&lines, "fault: ", 10.0, &mut seen), "no fault: {seen:#?}");
    let fault = seen.iter().find(|l| l.contains("fault: ")).expect("a fault line");
    // 1 m off, give or take the GPS's noise.
    let off: f64 = fault
        .split("the GPS and the filter disagree by ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("the distance");
    assert!((off - 1.0).abs() < 0.1, "{fault}");
    fake.set_gps_offset(Vector2::zeros());
    std::thread::sleep(Duration::from_millis(500));
    let stdin = child.stdin.as_mut().expect("stdin");
    stdin.write_all(b"resume\n").expect("resume sent");
    stdin.flush().expect("flushed");
    assert!(wait_for(&lines, "sample 2/2", 60.0, &mut seen), "{seen:#?}");
    let status = finish(child, 30.0).expect("the run ends by itself");
    seen.extend(lines.try_iter());
    assert!(status.success(), "{status:?}\n{}", seen.join("\n"));
    assert!(seen.iter().any(|l| l.contains("sample 2/2 (g-2) row 3 at 34 m: ok")), "{seen:#?}");
}

/// Against the vendor's SDK and an independent PROJ (pyproj): the Python fake Amiga with its
/// GPS service (farm-ng-amiga's GpsFrame on /pvt, the antenna's latitude and longitude from
/// pyproj) placed 1.5 degrees off its lane; `furrow run --headless` aligns the field by its
/// fixes and ends at the last sample within 5 cm of the truth.
#[test]
#[ignore = "needs farm-ng's Python SDK and pyproj (tests/peers/requirements.txt): .ci/run installs them into target/peers; then cargo test --test integration peers -- --ignored"]
fn peers_furrow_run_aligns_a_geo_referenced_field_by_the_vendor_sdk_gps() {
    use std::process::{Command, Stdio};
    let python = crate::amiga::peers_python();
    assert!(python.exists(), "no {} (see the #[ignore] reason)", python.display());
    let ports = [crate::amiga::free_port(), crate::amiga::free_port(), crate::amiga::free_port()];
    let [canbus, filter, gps] = ports.map(|p| p.to_string());
    let (dir, mission, robot) = setup_ports("sdk-amiga", [&canbus, &filter, &gps]);
    let (forward, left) = ANTENNA;
    let field = iowa();
    let reference = field.geo().expect("geo-referenced");
    let truth = field_from_world();
    let at = placed(1.5, 0.0);
    let world = truth.inverse() * Isometry2::new(Vector2::new(at.x_m, at.y_m), at.yaw_rad);
    let state = dir.path().join("robot-state.txt");
    let script = std::path::Path::new(crate::support::ROOT).join("tests/peers/fake_amiga.py");
    let num = |v: f64| format!("{v}");
    let mut fake = Command::new(&python)
        .arg(&script)
        .args(["--canbus-port", &canbus, "--filter-port", &filter, "--gps-port", &gps])
        .args(["--x", &num(world.translation.x), "--y", &num(world.translation.y)])
        .args(["--yaw", &num(world.rotation.angle()), "--noise", "0.01"])
        .args(["--crs", &reference.crs, "--azimuth", &num(reference.row_azimuth_deg)])
        .args(["--origin", &num(reference.origin_easting_m), &num(reference.origin_northing_m)])
        .args(["--field-from-world", &num(truth.translation.x), &num(truth.translation.y)])
        .arg(num(truth.rotation.angle()))
        .args(["--antenna", &num(forward), &num(left), "--gps-noise", "0.012"])
        .args(["--lifetime", "120", "--state", path(&state)])
        .stdout(Stdio::piped())
        .spawn()
        .expect("the fake Amiga starts");
    let fake_lines = crate::amiga_run::lines_of(fake.stdout.take().expect("its stdout"));
    let ready = fake_lines.recv_timeout(Duration::from_secs(30));
    assert_eq!(ready.as_deref(), Ok("ready"), "the fake did not come up");
    let (_, report) = run_on_robot(dir.path(), &mission, &robot, 120.0);
    let _ = fake.kill();
    let _ = fake.wait();
    let samples = report["samples"].as_array().expect("samples");
    assert!(samples.len() == 2 && samples.iter().all(|s| s["status"] == "ok"), "{report}");
    let text = std::fs::read_to_string(&state).expect("the fake's pose");
    let v: Vec<f64> = text.split_whitespace().filter_map(|n| n.parse().ok()).collect();
    let end = truth * nalgebra::Point2::new(v[0], v[1]);
    let lane_x = field.lane_x_m(3);
    assert!((end.x - lane_x).abs() < 0.05 && (end.y - 34.0).abs() < 0.05, "{end}");
}
