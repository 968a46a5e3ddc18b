//! A robot file's checks before the first motion, end to end: ports that are not their
//! services (a split fake Amiga, canbus and filter on two ports of 127.0.0.1, as on the
//! brain), a sample program that cannot run or would run a label as code, a port that
//! refuses; and the texts a robot sends, printed without their terminal escapes. Every wait
//! is bounded; nothing here needs a network beyond loopback.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use furrow::amiga::fake::{FakeAmiga, FakeOptions};
use furrow::amiga::link::{Endpoints, Link, LinkError, Twist};
use furrow::amiga::probe::{self, Service};
use furrow::amiga::vehicle::{Gate, ready};
use furrow::control::Limits;
use furrow::robot::{FieldPose, Robot};
use furrow::sim::{Noise, SimVehicle};

use crate::amiga_run::path;

const MISSION: &str = "mission \"one\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 12 m as \"s-1\"\n";

const START: FieldPose = FieldPose { x_m: -41.0, y_m: 7.5, yaw_rad: 2.0 };

fn vehicle() -> SimVehicle {
    let noise = Noise { position_m: 0.01, ..Noise::default() };
    SimVehicle::new(START, Limits::of(&Robot::AMIGA), noise, 9)
}

fn any_port() -> SocketAddr {
    "127.0.0.1:0".parse().expect("an address")
}

/// The canbus and the filter on two ports.
fn split() -> FakeAmiga {
    FakeAmiga::start_split(any_port(), any_port(), vehicle(), FakeOptions::default())
        .expect("the fake starts on loopback")
}

fn port(endpoint: &str) -> u16 {
    endpoint.rsplit(':').next().and_then(|p| p.parse().ok()).expect("a port")
}

/// A mission and a robot file `amiga` (its `amiga:` section's body) with `extra` after it.
fn robot_file(amiga: &str, extra: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mission = dir.path().join("one.mission");
    std::fs::write(&mission, MISSION).expect("mission written");
    let robot = dir.path().join("robot.yaml");
    std::fs::write(&robot, format!("name: fake-amiga\namiga: {{{amiga}}}\n{extra}"))
        .expect("robot file written");
    (dir, mission, robot)
}

/// `furrow run MISSION --vehicle ROBOT --headless --go`, which must fail before it drives:
/// its exit code and its standard error.
fn refused(mission: &Path, robot: &Path) -> (Option<i32>, String) {
    let o = crate::support::furrow(
        &["run", path(mission), "--vehicle", path(robot), "--headless", "--go"],
        "",
    );
    (o.status.code(), crate::support::stderr(&o))
}

fn moved(fake: &FakeAmiga) -> f64 {
    let p = fake.true_pose().expect("a pose");
    (p.x_m - START.x_m).hypot(p.y_m - START.y_m)
}

#[test]
fn swapped_ports_are_named_by_the_services_that_answered() {
    let fake = split();
    let (canbus, filter) = (port(&fake.endpoint()), port(&fake.filter_endpoint()));
    let swapped = format!("host: 127.0.0.1, canbus_port: {filter}, filter_port: {canbus}");
    let (_dir, mission, robot) = robot_file(&swapped, "");
    let (code, e) = refused(&mission, &robot);
    assert_eq!(code, Some(1), "{e}");
    assert!(e.contains("robot.yaml: the ports are not fake-amiga's services"), "{e}");
    let canbus_said = format!(
        "amiga.canbus_port (http://127.0.0.1:{filter}) answered as the `filter` service: the \
         `filter` service (it publishes /state as farm_ng.filter.proto.FilterState)"
    );
    assert!(e.contains(&canbus_said), "{e}");
    assert!(
        e.contains(&format!(
            "amiga.filter_port (http://127.0.0.1:{canbus}) answered as the `canbus` service"
        )),
        "{e}"
    );
    assert!(e.contains("amiga.canbus_port and amiga.filter_port look swapped"), "{e}");
    // Only the filter's port wrong: that one is named, and no swap is claimed.
    let both_canbus = format!("host: 127.0.0.1, canbus_port: {canbus}, filter_port: {canbus}");
    let (_dir, mission, robot) = robot_file(&both_canbus, "");
    let (code, e) = refused(&mission, &robot);
    assert_eq!(code, Some(1), "{e}");
    assert!(e.contains("amiga.filter_port") && !e.contains("amiga.canbus_port ("), "{e}");
    assert!(!e.contains("swapped"), "{e}");
    assert!(moved(&fake) < 0.01);
}

/// Without the check before connecting, what the issue saw: the filter's port answers the
/// stop (an EventService without a handler replies with an empty message) and the canbus's
/// keeps the subscription to /state open and silent; `listUris` tells them apart.
#[test]
fn the_services_of_a_split_robot_say_what_they_are() {
    let fake = split();
    let (canbus, filter) = (fake.endpoint(), fake.filter_endpoint());
    let listing = probe::list(&canbus, Duration::from_secs(2)).expect("the canbus answers");
    assert_eq!(listing.services, ["canbus"]);
    assert_eq!(listing.not(Service::Canbus), None);
    let listing = probe::list(&filter, Duration::from_secs(2)).expect("the filter answers");
    assert_eq!(listing.not(Service::Filter), None);
    assert!(listing.not(Service::Canbus).is_some());
    // In their places, the robot is ready.
    let link = Link::start(Endpoints { canbus: canbus.clone(), filter: filter.clone(), gps: None })
        .expect("link starts");
    ready(&link, &Gate::FIELD, Duration::from_secs(10)).expect("ready");
    drop(link);
    let swapped =
        Link::start(Endpoints { canbus: filter, filter: canbus, gps: None }).expect("link starts");
    let why = ready(&swapped, &Gate::FIELD, Duration::from_secs(1)).expect_err("not ready");
    assert_eq!(why, "no estimate from the filter yet");
    // The stop "answered", and nothing moved.
    assert!(swapped.stats().twists_sent >= 1, "{:?}", swapped.stats());
    assert!(moved(&fake) < 0.01);
}

#[test]
fn a_sample_program_that_cannot_run_is_refused_before_the_first_motion() {
    let fake = split();
    let (canbus, filter) = (port(&fake.endpoint()), port(&fake.filter_endpoint()));
    let amiga = format!("host: 127.0.0.1, canbus_port: {canbus}, filter_port: {filter}");
    for (sample, expected) in [
        ("[/no/such/arm]", "sample.command: /no/such/arm cannot be run"),
        ("[no-such-arm-program, \"{row}\"]", "`no-such-arm-program` is not found on PATH"),
        ("[/bin/sh, -c, \"echo sampling {label} >&2\"]", "`{label}` is inside the code"),
    ] {
        let extra = format!("sample: {{command: {sample}, timeout_s: 5}}\n");
        let (_dir, mission, robot) = robot_file(&amiga, &extra);
        let (code, e) = refused(&mission, &robot);
        assert_eq!(code, Some(1), "{sample}: {e}");
        assert!(e.contains("robot.yaml") && e.contains(expected), "{sample}: {e}");
    }
    assert_eq!(fake.last_twist().map(|(_, n)| n), Some(0), "nothing was sent");
}

/// A port nothing listens on: the wait for the robot ends with the address and the cause,
/// not "transport error" alone.
#[test]
fn a_refused_port_is_named_with_its_cause() {
    let closed = crate::amiga::free_port();
    let amiga = format!("host: 127.0.0.1, canbus_port: {closed}, filter_port: {closed}");
    let (_dir, mission, robot) = robot_file(&amiga, "");
    let (code, e) = refused(&mission, &robot);
    assert_eq!(code, Some(1), "{e}");
    let at = format!("cannot connect to http://127.0.0.1:{closed}: transport error: ");
    assert!(e.contains(&at) && e.to_lowercase().contains("connection refused"), "{e}");
    assert!(
        e.contains(&format!("amiga.filter_port (http://127.0.0.1:{closed}) does not say")),
        "{e}"
    );
}

#[test]
fn a_canbus_error_is_printed_without_its_terminal_escapes() {
    let options = FakeOptions {
        refuse_with: Some("\u{1b}[1;31mE-STOP\u{1b}[0m pressed\u{7}"),
        ..FakeOptions::default()
    };
    let fake = FakeAmiga::start(any_port(), vehicle(), options).expect("the fake starts");
    let link =
        Link::start(Endpoints { canbus: fake.endpoint(), filter: fake.endpoint(), gps: None })
            .expect("link starts");
    let e = link.command_now(Twist::ZERO, Duration::from_secs(2)).expect_err("refused");
    assert_eq!(e, LinkError::Refused("E-STOP pressed\\u{7}".into()));
    assert_eq!(
        link.stats().last_error.as_deref(),
        Some("the canbus service refused the command: E-STOP pressed\\u{7}")
    );
    let why = ready(&link, &Gate::FIELD, Duration::from_millis(500)).expect_err("not ready");
    assert!(!why.contains('\u{1b}') && why.contains("E-STOP pressed"), "{why}");
}
