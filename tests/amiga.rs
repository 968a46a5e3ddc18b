//! The Amiga link against an in-process fake Amiga on 127.0.0.1: commands reach the robot,
//! estimates come back, the last command is a stop, the robot stops without commands, a
//! restarted robot is found again, and a slow one is measured. Every wait is bounded.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use furrow::amiga::fake::{FakeAmiga, FakeOptions, FilterHealth};
use furrow::amiga::link::{Endpoints, Link, Twist};
use furrow::control::Limits;
use furrow::robot::{FieldPose, Robot};
use furrow::sim::{Noise, SimVehicle};

const ANY_PORT: &str = "127.0.0.1:0";

/// The noise of a filter's output (RTK, filtered): a centimetre. The simulator's default
/// (2 cm, raw) on every estimate would fail a 5 cm check now and then, by chance alone.
const FILTERED: Noise =
    Noise { position_m: 0.01, yaw_rad: 0.5_f64 * std::f64::consts::PI / 180.0, slip: 0.02 };

fn fake(options: FakeOptions) -> FakeAmiga {
    let start = FieldPose { x_m: 2.0, y_m: 5.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    let vehicle = SimVehicle::new(start, Limits::of(&Robot::AMIGA), Noise::default(), 1);
    let addr: SocketAddr = ANY_PORT.parse().expect("an address");
    FakeAmiga::start(addr, vehicle, options).expect("the fake starts on loopback")
}

fn link_to(fake: &FakeAmiga) -> Link {
    let endpoint = fake.endpoint();
    Link::start(Endpoints { canbus: endpoint.clone(), filter: endpoint, gps: None })
        .expect("link starts")
}

/// Waits until `ready` holds, at most `seconds`.
fn wait_until(seconds: f64, mut ready: impl FnMut() -> bool) -> bool {
    let started = Instant::now();
    while started.elapsed().as_secs_f64() < seconds {
        if ready() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    ready()
}

/// Streams `twist` at 20 Hz for `seconds`.
fn drive(link: &Link, twist: Twist, seconds: f64) {
    let started = Instant::now();
    while started.elapsed().as_secs_f64() < seconds {
        link.command(twist);
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn commands_reach_the_robot_and_estimates_come_back() {
    let fake = fake(FakeOptions::default());
    let mut link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()), "no estimate: {:?}", link.stats());
    let estimate = link.estimate().expect("an estimate");
    let pose = estimate.state.pose.and_then(|p| p.a_from_b).and_then(|i| i.translation);
    let pose = pose.expect("a position");
    assert!((pose.x - 2.0).abs() < 0.1 && (pose.y - 5.0).abs() < 0.1, "{pose:?}");
    assert!(estimate.state.has_converged);
    assert!(estimate.received.elapsed() < Duration::from_millis(500));
    // Forward at 0.5 m/s, facing up: the robot moves up the rows.
    drive(&link, Twist { speed_mps: 0.5, yaw_rate_rps: 0.0 }, 1.5);
    let moved = fake.true_pose().expect("a pose").y_m - 5.0;
    assert!(moved > 0.2, "moved {moved} m");
    let stats = link.stats();
    assert!(stats.canbus_up && stats.filter_up && stats.twists_sent > 10, "{stats:?}");
    assert!(stats.last_latency_ms.is_some_and(|ms| ms < 100.0), "{stats:?}");
    // Stopping sends a zero twist, which the robot took last.
    link.stop().expect("the stop is answered");
    let (last, _) = fake.last_twist().expect("a twist");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
}

#[test]
fn dropping_the_link_stops_the_robot() {
    let fake = fake(FakeOptions::default());
    let link = link_to(&fake);
    drive(&link, Twist { speed_mps: 0.4, yaw_rate_rps: 0.1 }, 0.5);
    let (moving, _) = fake.last_twist().expect("a twist");
    assert!(moving.linear_velocity_x > 0.3, "{moving:?}");
    drop(link);
    let (last, _) = fake.last_twist().expect("a twist");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
}

#[test]
fn without_commands_the_robot_stops_by_itself() {
    let fake =
        fake(FakeOptions { command_timeout: Duration::from_millis(300), ..FakeOptions::default() });
    let link = link_to(&fake);
    drive(&link, Twist { speed_mps: 0.5, yaw_rate_rps: 0.0 }, 1.0);
    // No more commands (furrow's control loop stalled, say): the link's watchdog sends a stop
    // and the robot's own timeout would act too; after the braking (0.5 m/s at 0.5 m/s2) the
    // robot stands.
    std::thread::sleep(Duration::from_millis(1800));
    let a = fake.true_pose().expect("a pose");
    std::thread::sleep(Duration::from_millis(300));
    let b = fake.true_pose().expect("a pose");
    assert!((b.y_m - a.y_m).abs() < 0.02, "still moving: {a:?} -> {b:?}");
    drop(link);
}

#[test]
fn a_restarted_robot_is_found_again() {
    let mut fake = fake(FakeOptions::default());
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.stats().filter_up && link.estimate().is_some()));
    fake.kill();
    // The link notices: commands fail, the estimate ages.
    assert!(link.command_now(Twist::ZERO, Duration::from_millis(200)).is_err());
    assert!(wait_until(3.0, || !link.stats().filter_up), "{:?}", link.stats());
    let before = link.stats().states_received;
    fake.restart().expect("the fake comes back on its port");
    assert!(
        wait_until(8.0, || link.stats().states_received > before + 5),
        "no estimates after the restart: {:?}",
        link.stats()
    );
    assert!(
        link.command_now(Twist::ZERO, Duration::from_millis(500)).is_ok(),
        "{:?}",
        link.stats()
    );
    let stats = link.stats();
    assert!(stats.reconnects >= 1 && stats.canbus_up && stats.filter_up, "{stats:?}");
}

#[test]
fn a_slow_robot_is_measured_and_a_lost_command_is_an_error() {
    let fake = fake(FakeOptions { latency: Duration::from_millis(100), ..FakeOptions::default() });
    let link = link_to(&fake);
    let latency = link.command_now(Twist::ZERO, Duration::from_secs(2)).expect("answered");
    assert!(latency >= Duration::from_millis(100), "{latency:?}");
    assert!(link.stats().last_latency_ms.is_some_and(|ms| ms >= 100.0));
    // Within less than its latency, the command is lost.
    let lost = link.command_now(Twist::ZERO, Duration::from_millis(50));
    assert!(lost.is_err(), "{lost:?}");
}

#[test]
fn the_filter_says_when_it_has_not_converged() {
    let fake = fake(FakeOptions::default());
    let link = link_to(&fake);
    fake.set_health(FilterHealth { converged: false, sigma_m: 0.8 });
    assert!(wait_until(5.0, || link.estimate().is_some_and(|e| !e.state.has_converged
        && e.state.uncertainty_diagonal.as_ref().is_some_and(|u| u.data[0] > 0.5))));
}

/// The Python the peer tests run: FURROW_PEERS_PYTHON, or the virtual environment `.ci/run`
/// makes in target/peers.
pub(crate) fn peers_python() -> std::path::PathBuf {
    std::env::var_os("FURROW_PEERS_PYTHON").map(Into::into).unwrap_or_else(|| {
        std::path::Path::new(crate::support::ROOT).join("target/peers/bin/python")
    })
}

/// A free port on loopback (bound and let go; the fake binds it a moment later).
pub(crate) fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind(ANY_PORT).expect("a free port");
    listener.local_addr().expect("its address").port()
}

/// Against farm-ng's own SDK: a fake Amiga on farm-ng-core's EventServiceGrpc with the
/// farm-ng-amiga messages decodes furrow's twists (by the type the URI names) and streams
/// FilterStates furrow decodes; the last twist it takes from furrow is a stop.
#[test]
#[ignore = "needs farm-ng's Python SDK (tests/peers/requirements.txt): .ci/run installs it into target/peers; then cargo test --test integration peers -- --ignored"]
fn peers_the_vendor_sdk_takes_our_twists_and_we_read_its_state() {
    use std::io::BufRead;
    let python = peers_python();
    assert!(python.exists(), "no {} (see the #[ignore] reason)", python.display());
    let (canbus, filter) = (free_port(), free_port());
    let script = std::path::Path::new(crate::support::ROOT).join("tests/peers/fake_amiga.py");
    let mut child = std::process::Command::new(&python)
        .arg(&script)
        .args(["--canbus-port", &canbus.to_string(), "--filter-port", &filter.to_string()])
        .args(["--x", "2.0", "--y", "5.0", "--yaw", "1.5707963", "--lifetime", "40"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("the fake Amiga starts");
    let stdout = child.stdout.take().expect("its stdout");
    let (lines_tx, lines) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if lines_tx.send(line).is_err() {
                break;
            }
        }
    });
    let ready = lines.recv_timeout(Duration::from_secs(30));
    assert_eq!(ready.as_deref(), Ok("ready"), "the fake did not come up");
    let mut link = Link::start(Endpoints {
        canbus: format!("http://127.0.0.1:{canbus}"),
        filter: format!("http://127.0.0.1:{filter}"),
        gps: None,
    })
    .expect("link starts");
    assert!(wait_until(10.0, || link.estimate().is_some()), "no state: {:?}", link.stats());
    let y = |link: &Link| {
        let e = link.estimate().expect("an estimate");
        e.state.pose.and_then(|p| p.a_from_b).and_then(|i| i.translation).map(|t| t.y)
    };
    let y0 = y(&link).expect("a position");
    assert!((y0 - 5.0).abs() < 1e-6, "y {y0}");
    drive(&link, Twist { speed_mps: 0.5, yaw_rate_rps: 0.0 }, 1.5);
    let moved = y(&link).expect("a position") - y0;
    assert!(moved > 0.3, "moved {moved} m: {:?}", link.stats());
    link.stop().expect("the stop is answered");
    let _ = child.kill();
    let _ = child.wait();
    let twists: Vec<String> = lines.try_iter().filter(|l| l.starts_with("twist ")).collect();
    assert!(twists.iter().any(|t| t == "twist 0.500 0.000"), "{twists:?}");
    assert_eq!(twists.last().map(String::as_str), Some("twist 0.000 0.000"));
}

/// The runner drives a short mission through the Amiga vehicle over gRPC on loopback, in
/// real time, with the fake's filter world frame offset and turned from the field's (the
/// start calibration ties them): the sample is reached within 5 cm and the robot is at rest.
#[test]
fn a_mission_runs_on_the_amiga_vehicle_over_the_link() {
    use furrow::amiga::estimate::world_pose;
    use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
    use furrow::sim::{self, SampleStatus, SimConfig};

    let m = short_mission();
    let start_in_field =
        FieldPose { x_m: m.field.lane_x_m(3), y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    // The filter's world: the robot at (512.3, -88.1) facing 0.4 rad.
    let start_in_world = FieldPose { x_m: 512.3, y_m: -88.1, yaw_rad: 0.4 };
    let noise = FILTERED;
    let behind = SimVehicle::new(start_in_world, Limits::of(&m.robot), noise, 3);
    let addr: SocketAddr = ANY_PORT.parse().expect("an address");
    let fake = FakeAmiga::start(addr, behind, FakeOptions::default()).expect("fake");
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()));
    let seen = link.estimate().as_ref().and_then(world_pose).expect("a world pose");
    let calibration = Calibration::at_start(seen, start_in_field);
    let mut vehicle =
        AmigaVehicle::new("fake", link, Gate::FIELD, calibration, start_in_field, None, None);
    let program = furrow::program::compile(&m);
    let report = sim::run(&m, &program, &SimConfig::default(), &mut vehicle, |_| {});
    assert!(report.failures.is_empty(), "{:#?}", report.failures);
    let Some(SampleStatus::Ok { y_error_m, lateral_error_m }) =
        report.samples.first().map(|s| s.status.clone())
    else {
        panic!("{:#?}", report.samples);
    };
    assert!(y_error_m < 0.05 && lateral_error_m < 0.05, "{y_error_m} {lateral_error_m}");
    // At rest: the last command the robot took is a stop.
    drop(vehicle);
    let (last, _) = fake.last_twist().expect("twists");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
}

/// A short mission on demo-8: 2.5 m up lane 3 to one sample, a 0.2 s dwell.
fn short_mission() -> furrow::mission::Mission {
    let text = "mission \"short\" on field \"demo-8\"\nrobot dwell 0.2 s\nstart at lane 3, 10 m, heading up\nsample row 3 at 12.5 m\n";
    let path = std::path::Path::new(crate::support::ROOT).join("missions/short.mission");
    let checked = furrow::mission::check(furrow::mission::Source::new(&path, text));
    checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics))
}

/// A short mission on demo-8 and a fake Amiga to run it on, its world frame the field's.
fn short_mission_on_a_fake() -> (furrow::mission::Mission, FakeAmiga, FieldPose) {
    let m = short_mission();
    let start =
        FieldPose { x_m: m.field.lane_x_m(3), y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    let behind = SimVehicle::new(start, Limits::of(&m.robot), FILTERED, 5);
    let addr: SocketAddr = ANY_PORT.parse().expect("an address");
    let fake = FakeAmiga::start(addr, behind, FakeOptions::default()).expect("fake");
    (m, fake, start)
}

/// A supervisor that records faults and, at each pause, hands the fake to `on_pause`, then
/// resumes (the operator, once the cause is gone).
struct Operator<'f, F> {
    fake: &'f FakeAmiga,
    faults: Vec<String>,
    on_pause: F,
}

impl<F: FnMut(&FakeAmiga)> furrow::sim::Supervisor for Operator<'_, F> {
    fn event(&mut self, event: &furrow::sim::Event, _: &furrow::sim::Status<'_>) {
        if let furrow::sim::Event::Fault { why, .. } = event {
            self.faults.push(why.clone());
        }
    }
    fn poll(&mut self, _: &furrow::sim::Status<'_>) -> Option<furrow::sim::Directive> {
        None
    }
    fn wait(&mut self, _: &furrow::sim::Status<'_>) -> Option<furrow::sim::Directive> {
        (self.on_pause)(self.fake);
        // A good estimate comes within a few of the filter's periods.
        std::thread::sleep(Duration::from_millis(300));
        Some(furrow::sim::Directive::Resume)
    }
}

/// The localisation gate: with the filter not converged the robot does not move; the run
/// pauses with the fault said, and goes on once the filter is good and the operator resumes.
#[test]
fn no_motion_until_the_filter_has_converged() {
    use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
    use furrow::sim::{self, SampleStatus, SimConfig};
    let (m, fake, start) = short_mission_on_a_fake();
    fake.set_health(FilterHealth { converged: false, sigma_m: 0.3 });
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()));
    let mut vehicle = AmigaVehicle::new(
        "fake",
        link,
        Gate::FIELD,
        Calibration::at_start(start, start),
        start,
        None,
        None,
    );
    let program = furrow::program::compile(&m);
    let mut moved_m = Vec::new();
    let mut operator = Operator {
        fake: &fake,
        faults: Vec::new(),
        on_pause: |fake: &FakeAmiga| {
            let p = fake.true_pose().expect("a pose");
            moved_m.push((p.x_m - start.x_m).hypot(p.y_m - start.y_m));
            fake.set_health(FilterHealth::default());
        },
    };
    let report = sim::supervise(&m, &program, &SimConfig::default(), &mut vehicle, &mut operator);
    let faults = operator.faults.clone();
    assert_eq!(
        faults.first().map(String::as_str),
        Some("the filter has not converged"),
        "{faults:?}"
    );
    assert!(
        moved_m.first().is_some_and(|d| *d < 0.01),
        "moved before the gate opened: {moved_m:?}"
    );
    assert!(matches!(report.samples[0].status, SampleStatus::Ok { .. }), "{:#?}", report.samples);
}

/// Estimates stop coming mid-run (the filter's stream is gone): once the estimate is over
/// 0.3 s old the run pauses with its age said and the robot commanded to rest; the stream
/// back and the run resumed, it ends at its sample.
#[test]
fn a_stale_estimate_stops_the_robot_and_pauses_the_run() {
    use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
    use furrow::sim::{self, SampleStatus, SimConfig};
    let (m, fake, start) = short_mission_on_a_fake();
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()));
    let mut vehicle = AmigaVehicle::new(
        "fake",
        link,
        Gate::FIELD,
        Calibration::at_start(start, start),
        start,
        None,
        None,
    );
    let program = furrow::program::compile(&m);
    let mut at_pause = Vec::new();
    let (report, faults) = std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(Duration::from_millis(1500));
            fake.set_streaming(false);
        });
        let mut operator = Operator {
            fake: &fake,
            faults: Vec::new(),
            on_pause: |fake: &FakeAmiga| {
                at_pause.push(fake.last_twist().expect("twists").0);
                fake.set_streaming(true);
            },
        };
        let report =
            sim::supervise(&m, &program, &SimConfig::default(), &mut vehicle, &mut operator);
        (report, operator.faults)
    });
    let first = faults.first().expect("a fault");
    assert!(first.starts_with("the filter's estimate is") && first.contains("s old"), "{faults:?}");
    let stopped = at_pause.first().expect("paused");
    assert_eq!((stopped.linear_velocity_x, stopped.angular_velocity), (0.0, 0.0));
    assert!(matches!(report.samples[0].status, SampleStatus::Ok { .. }), "{:#?}", report.samples);
}

/// The link's watchdog: a caller that stalls (one command, then nothing) has the robot
/// stopped by the link within its watchdog, long before the robot's own timeout; meanwhile
/// the fresh command is repeated at 20 Hz.
#[test]
fn a_stalled_caller_has_the_robot_stopped_by_the_link() {
    use furrow::amiga::link::WATCHDOG;
    let fake =
        fake(FakeOptions { command_timeout: Duration::from_secs(30), ..FakeOptions::default() });
    let link = link_to(&fake);
    link.command(Twist { speed_mps: 0.4, yaw_rate_rps: 0.0 });
    assert!(wait_until(2.0, || fake.last_twist().is_some_and(|(t, _)| t.linear_velocity_x > 0.3)));
    let (_, taken) = fake.last_twist().expect("twists");
    std::thread::sleep(WATCHDOG + Duration::from_millis(300));
    let (last, total) = fake.last_twist().expect("twists");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
    // Repeated while fresh: at 20 Hz, several in the watchdog's 300 ms.
    assert!(total >= taken + 3, "{taken} then {total}");
    assert_eq!(link.stats().watchdog_stops, 1, "{:?}", link.stats());
}

/// A live run (the UI's and `furrow run --headless`'s) driving the Amiga vehicle instead of
/// the simulated robot: it runs to the end, journaled, and reports the sample reached.
#[test]
fn a_live_run_drives_the_amiga_vehicle() {
    use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
    use furrow::live::{AfterReplay, LiveOptions, LiveRun, Update};
    use furrow::sim::SampleStatus;
    use furrow::sim::journal::{Header, Journal};
    let (m, fake, start) = short_mission_on_a_fake();
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()));
    let vehicle = AmigaVehicle::new(
        "fake",
        link,
        Gate::FIELD,
        Calibration::at_start(start, start),
        start,
        None,
        None,
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("short.mission");
    let header = Header::new(&m.name, &path, "short", 1);
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header).expect("journal");
    let options = LiveOptions { speed: 1.0, fps: 10.0, after_replay: AfterReplay::Go };
    let (tx, rx) = std::sync::mpsc::channel();
    let run = LiveRun::start(
        std::sync::mpsc::channel(),
        m,
        furrow::sim::SimConfig::default(),
        journal,
        options,
        furrow::live::Drive::Robot {
            name: "fake".into(),
            vehicle: Box::new(vehicle),
            begin: furrow::live::Begin::Start,
        },
        move |update| {
            if let Update::Finished(f) = update {
                let _ = tx.send(f);
            }
        },
    );
    let finished = rx.recv_timeout(Duration::from_secs(60)).expect("the run ends");
    let report = run.join().expect("a report");
    assert_eq!(finished.journal_error, None);
    assert!(matches!(report.samples[0].status, SampleStatus::Ok { .. }), "{:#?}", report.samples);
    let journal = std::fs::read_to_string(dir.path().join("j.jsonl")).expect("journal");
    assert!(journal.contains("\"kind\":\"sample\""), "{journal}");
    // The vehicle went with the run's thread: its link sent the last stop.
    let (last, _) = fake.last_twist().expect("twists");
    assert_eq!((last.linear_velocity_x, last.angular_velocity), (0.0, 0.0));
}

/// A robot whose reported pose slides sideways (a wheel sliding into a furrow) onto the
/// plants: on a real robot (a vehicle with a link) that is a geofence fault, the robot is
/// commanded to rest and the run pauses; the simulator only records the failure.
struct Slid {
    inner: SimVehicle,
    real: bool,
    last_sent: furrow::control::Command,
    /// Every command sent, with the time it was sent at.
    sent: Vec<(f64, furrow::control::Command)>,
}

impl Slid {
    /// Sliding sideways at 10 cm/s from the first second on: no jump, the wheel on the
    /// plants before the robot is half a row off its lane (a jump is tests/amiga_faults.rs).
    fn offset(&self, mut pose: FieldPose) -> FieldPose {
        use furrow::sim::Vehicle;
        pose.x_m += 0.1 * (self.inner.time_s() - 1.0).max(0.0);
        pose
    }
}

impl furrow::sim::Vehicle for Slid {
    fn estimate(&mut self) -> FieldPose {
        let pose = self.inner.true_pose();
        self.offset(pose)
    }
    fn true_pose(&self) -> FieldPose {
        self.offset(self.inner.true_pose())
    }
    fn send(&mut self, command: furrow::control::Command) {
        self.last_sent = command;
        self.sent.push((self.inner.time_s(), command));
        self.inner.send(command);
    }
    fn advance(&mut self, dt_s: f64) {
        self.inner.advance(dt_s);
    }
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn link(&self) -> Option<furrow::sim::LinkState> {
        self.real.then(furrow::sim::LinkState::default)
    }
}

#[test]
fn the_geofence_stops_a_real_robot_on_the_plants() {
    use furrow::sim::{Detach, Directive, Event, SimConfig, Status, Supervisor};
    struct Watch {
        faults: Vec<String>,
        fault_at: Option<f64>,
        fault_shown_at_the_pause: Option<bool>,
    }
    impl Supervisor for Watch {
        fn event(&mut self, event: &Event, _: &Status<'_>) {
            if let Event::Fault { why, time_s, .. } = event {
                self.faults.push(why.clone());
                self.fault_at.get_or_insert(*time_s);
            }
        }
        fn poll(&mut self, _: &Status<'_>) -> Option<Directive> {
            None
        }
        fn wait(&mut self, status: &Status<'_>) -> Option<Directive> {
            self.fault_shown_at_the_pause.get_or_insert(status.fault.is_some());
            Some(Directive::Detach { why: Detach::Quit })
        }
    }
    let m = short_mission();
    let start =
        FieldPose { x_m: m.field.lane_x_m(3), y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    for real in [true, false] {
        let inner = SimVehicle::new(start, Limits::of(&m.robot), Noise::NONE, 1);
        let mut slid = Slid { inner, real, last_sent: Default::default(), sent: Vec::new() };
        let mut watch =
            Watch { faults: Vec::new(), fault_at: None, fault_shown_at_the_pause: None };
        let program = furrow::program::compile(&m);
        let report =
            furrow::sim::supervise(&m, &program, &SimConfig::default(), &mut slid, &mut watch);
        if real {
            let fault = watch.faults.first().expect("a geofence fault");
            assert!(fault.starts_with("geofence: a wheel runs over the plants of row"), "{fault}");
            assert_eq!(watch.fault_shown_at_the_pause, Some(true));
            assert_eq!(slid.last_sent, furrow::control::Command::default());
            // Commanded to rest at once, not braked by a ramp of commands over the plants.
            let at = watch.fault_at.expect("the fault's time");
            let first = slid.sent.iter().find(|(t, _)| *t >= at).map(|(_, c)| *c);
            assert_eq!(first, Some(furrow::control::Command::default()), "fault at {at} s");
            assert!(report.detached.is_some());
        } else {
            assert!(watch.faults.is_empty(), "{:?}", watch.faults);
            assert!(report.failures.iter().any(|f| f.why.contains("plants")), "{report:#?}");
        }
    }
}

/// A slow robot: at 100 ms of latency per command the mission still ends at its sample
/// within 5 cm; past the link's 200 ms command timeout every command is lost, which is a
/// fault: the run pauses with the link said down and the robot's last command is a stop.
#[test]
fn latency_is_driven_through_and_a_lost_link_is_a_fault() {
    use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
    use furrow::sim::{self, SampleStatus, SimConfig};
    for latency_ms in [100, 250] {
        let m = short_mission();
        let start =
            FieldPose { x_m: m.field.lane_x_m(3), y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
        let behind = SimVehicle::new(start, Limits::of(&m.robot), FILTERED, 5);
        let addr: SocketAddr = ANY_PORT.parse().expect("an address");
        let options =
            FakeOptions { latency: Duration::from_millis(latency_ms), ..FakeOptions::default() };
        let fake = FakeAmiga::start(addr, behind, options).expect("fake");
        let link = link_to(&fake);
        assert!(wait_until(5.0, || link.estimate().is_some()));
        let calibration = Calibration::at_start(start, start);
        let mut vehicle =
            AmigaVehicle::new("slow", link, Gate::FIELD, calibration, start, None, None);
        let program = furrow::program::compile(&m);
        let mut at_pause = Vec::new();
        let mut operator = Operator {
            fake: &fake,
            faults: Vec::new(),
            on_pause: |fake: &FakeAmiga| {
                std::thread::sleep(Duration::from_millis(600));
                at_pause.push(fake.last_twist().expect("twists").0);
            },
        };
        let config = SimConfig::default();
        let report = if latency_ms < 200 {
            sim::supervise(&m, &program, &config, &mut vehicle, &mut operator)
        } else {
            // One pause is enough: quit at it.
            struct Quit<'o, O>(&'o mut O);
            impl<O: furrow::sim::Supervisor> furrow::sim::Supervisor for Quit<'_, O> {
                fn event(&mut self, e: &furrow::sim::Event, s: &furrow::sim::Status<'_>) {
                    self.0.event(e, s);
                }
                fn poll(&mut self, s: &furrow::sim::Status<'_>) -> Option<furrow::sim::Directive> {
                    self.0.poll(s)
                }
                fn wait(&mut self, s: &furrow::sim::Status<'_>) -> Option<furrow::sim::Directive> {
                    self.0.wait(s);
                    Some(furrow::sim::Directive::Detach { why: furrow::sim::Detach::Quit })
                }
            }
            sim::supervise(&m, &program, &config, &mut vehicle, &mut Quit(&mut operator))
        };
        let faults = operator.faults.clone();
        if latency_ms < 200 {
            assert!(faults.is_empty(), "{faults:?}");
            let Some(SampleStatus::Ok { y_error_m, lateral_error_m }) =
                report.samples.first().map(|s| s.status.clone())
            else {
                panic!("{:#?}", report.samples);
            };
            assert!(y_error_m < 0.05 && lateral_error_m < 0.05, "{y_error_m} {lateral_error_m}");
            let latency = vehicle.link_stats().last_latency_ms.expect("measured");
            assert!(latency >= 100.0, "{latency}");
        } else {
            let first = faults.first().expect("a fault");
            assert!(first.starts_with("the link to the canbus service is down"), "{faults:?}");
            let stopped = at_pause.first().expect("paused");
            assert_eq!((stopped.linear_velocity_x, stopped.angular_velocity), (0.0, 0.0));
        }
    }
}

/// `furrow amiga-sim`'s e-stop and lost link, on the fake: with the e-stop down the twists
/// are answered and the robot stays at rest; released, it drives; a silenced link answers
/// no twist in time and the robot stops as without commands.
#[test]
fn the_estop_holds_the_robot_and_a_silenced_link_answers_nothing() {
    let fake = fake(FakeOptions::default());
    let link = link_to(&fake);
    assert!(wait_until(5.0, || link.estimate().is_some()), "{:?}", link.stats());
    let forward = Twist { speed_mps: 0.5, yaw_rate_rps: 0.0 };
    fake.set_estop(true);
    drive(&link, forward, 1.0);
    let held = fake.true_pose().expect("a pose").y_m - 5.0;
    assert!(held.abs() < 0.02, "moved {held} m with the e-stop down");
    assert!(link.command_now(forward, Duration::from_millis(500)).is_ok(), "answered");
    fake.set_estop(false);
    drive(&link, forward, 1.0);
    let moved = fake.true_pose().expect("a pose").y_m - 5.0;
    assert!(moved > 0.2, "moved {moved} m once released");
    fake.silence(Duration::from_secs(2));
    assert!(link.command_now(forward, Duration::from_millis(300)).is_err(), "no answer");
    let at = fake.true_pose().expect("a pose").y_m;
    std::thread::sleep(Duration::from_millis(1500));
    let coasted = fake.true_pose().expect("a pose").y_m - at;
    assert!(coasted < 0.5, "went on {coasted} m with its twists unanswered");
}
