//! An estimate that lies while the filter's health says all is well, on the fake Amiga over
//! loopback: a pose that jumps (across the rows, beyond the headland, a little along the
//! lane), a pose that freezes with fresh messages, a velocity that disagrees with the
//! motion. Each is a fault: zero twist at once, the run paused with the fault said, and the
//! true robot stopped where it was (see `sim::runner::watch` for the rules and their edges).

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use furrow::amiga::fake::{EstimateFault, FakeAmiga, FakeOptions};
use furrow::amiga::link::{Endpoints, Link};
use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
use furrow::control::Limits;
use furrow::robot::FieldPose;
use furrow::sim::{self, Detach, Directive, Event, Noise, SimConfig, SimVehicle, Status};

/// The noise of a filtered RTK estimate (as in tests/amiga.rs).
const FILTERED: Noise =
    Noise { position_m: 0.01, yaw_rad: 0.5_f64 * std::f64::consts::PI / 180.0, slip: 0.02 };

/// 20 m up lane 3 of demo-8 to one sample: long enough to fault on the way.
fn long_mission() -> furrow::mission::Mission {
    let text = "mission \"long\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 2 m, heading up\nsample row 3 at 12.5 m\n";
    let path = std::path::Path::new(crate::support::ROOT).join("missions/long.mission");
    let checked = furrow::mission::check(furrow::mission::Source::new(&path, text));
    checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics))
}

/// What the operator saw: the fault, and at the pause the robot's last twist and true pose.
#[derive(Debug, Default)]
struct Seen {
    faults: Vec<String>,
    fault_at: Option<FieldPose>,
    at_pause: Option<(f32, f32, FieldPose)>,
}

/// Records the fault and the robot at the pause once it stands, then leaves.
struct Watcher<'f> {
    fake: &'f FakeAmiga,
    seen: Seen,
}

impl furrow::sim::Supervisor for Watcher<'_> {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        if let Event::Fault { why, .. } = event {
            self.seen.faults.push(why.clone());
            self.seen.fault_at = self.fake.true_pose();
        }
    }
    fn poll(&mut self, _: &Status<'_>) -> Option<Directive> {
        None
    }
    fn wait(&mut self, _: &Status<'_>) -> Option<Directive> {
        // Until the robot stands (its braking), at most 4 s.
        let started = Instant::now();
        let mut pose = self.fake.true_pose().expect("a pose");
        while started.elapsed() < Duration::from_secs(4) {
            std::thread::sleep(Duration::from_millis(100));
            let now = self.fake.true_pose().expect("a pose");
            let moved = (now.x_m - pose.x_m).hypot(now.y_m - pose.y_m);
            pose = now;
            if moved < 0.001 {
                break;
            }
        }
        let (twist, _) = self.fake.last_twist().expect("twists");
        self.seen.at_pause = Some((twist.linear_velocity_x, twist.angular_velocity, pose));
        Some(Directive::Detach { why: Detach::Quit })
    }
}

/// Runs the long mission on a fake whose filter gets `fault` after `after`; returns what was
/// seen and the robot's start.
fn faulted_after(after: Duration, fault: EstimateFault) -> (Seen, FieldPose) {
    let m = long_mission();
    let start =
        FieldPose { x_m: m.field.lane_x_m(3), y_m: 2.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    let behind = SimVehicle::new(start, Limits::of(&m.robot), FILTERED, 5);
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("an address");
    let fake = FakeAmiga::start(addr, behind, FakeOptions::default()).expect("fake");
    let endpoint = fake.endpoint();
    let link = Link::start(Endpoints { canbus: endpoint.clone(), filter: endpoint, gps: None })
        .expect("link starts");
    let started = Instant::now();
    while link.estimate().is_none() && started.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let calibration = Calibration::at_start(start, start);
    let mut vehicle = AmigaVehicle::new("fake", link, Gate::FIELD, calibration, start, None, None);
    let program = furrow::program::compile(&m);
    let mut watcher = Watcher { fake: &fake, seen: Seen::default() };
    std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(after);
            fake.set_estimate_fault(fault);
        });
        sim::supervise(&m, &program, &SimConfig::default(), &mut vehicle, &mut watcher);
    });
    (watcher.seen, start)
}

/// The fault was said, the robot was commanded to rest and stood, having driven on no more
/// than its braking distance after the fault (1 m/s at the profile's 0.5 m/s², 1 m; the
/// fake brakes at the profile's limit), with 20 cm for the lag.
fn stopped(seen: &Seen, expected: &str) {
    let most_m = 1.2;
    let first = seen.faults.first().unwrap_or_else(|| panic!("no fault: {seen:?}"));
    assert!(first.starts_with("implausible estimate: ") && first.contains(expected), "{first}");
    let (speed, yaw_rate, at_pause) = seen.at_pause.unwrap_or_else(|| panic!("{seen:?}"));
    assert_eq!((speed, yaw_rate), (0.0, 0.0), "commanded to rest");
    let at_fault = seen.fault_at.expect("the robot at the fault");
    let on = (at_pause.x_m - at_fault.x_m).hypot(at_pause.y_m - at_fault.y_m);
    assert!(on <= most_m, "drove {on:.2} m after the fault: {seen:?}");
}

#[test]
fn an_estimate_that_jumps_across_the_rows_is_a_fault() {
    let (seen, start) =
        faulted_after(Duration::from_secs(3), EstimateFault::Shift { dx_m: 10.0, dy_m: 0.0 });
    stopped(&seen, "outside the field among the rows");
    // The true robot stayed in its lane: no circles across the rows.
    let (_, _, at) = seen.at_pause.expect("paused");
    assert!((at.x_m - start.x_m).abs() < 0.1, "{at:?}");
}

#[test]
fn an_estimate_that_jumps_beyond_the_headland_is_a_fault() {
    let (seen, _) =
        faulted_after(Duration::from_secs(3), EstimateFault::Shift { dx_m: 0.0, dy_m: 100.0 });
    stopped(&seen, "beyond the headland");
}

#[test]
fn an_estimate_that_jumps_half_a_metre_along_the_lane_is_a_fault() {
    let (seen, _) =
        faulted_after(Duration::from_secs(3), EstimateFault::Shift { dx_m: 0.0, dy_m: 0.5 });
    stopped(&seen, "jumped");
}

#[test]
fn a_frozen_estimate_while_driving_is_a_fault() {
    let (seen, start) = faulted_after(Duration::from_secs(3), EstimateFault::Freeze);
    // Seen within the freeze window (a second): the robot went about a metre meanwhile, then
    // braked.
    stopped(&seen, "frozen filter or a stuck robot");
    let at = seen.fault_at.expect("the robot at the fault");
    assert!(at.y_m - start.y_m < 6.0, "faulted at {at:?}");
}

#[test]
fn a_velocity_that_disagrees_with_the_motion_is_a_fault() {
    let (seen, _) =
        faulted_after(Duration::from_secs(3), EstimateFault::Velocity { forward_mps: 0.0 });
    stopped(&seen, "the filter reports ");
}
