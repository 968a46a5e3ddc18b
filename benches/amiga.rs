//! The Amiga link on loopback against the in-process fake: one twist's round trip (command to
//! the robot's answer), and the 10 Hz control period as the runner steps it (send, then wait
//! for the period's end). The period group also prints its jitter (mean and p99 of
//! |period - 100 ms|) and furrow's processor use while driving, from /proc/self/stat.
//! `amiga/align-one-fix` is what a GPS fix costs the control thread on a geo-referenced
//! field: pairing it with the filter's estimates, PROJ's conversion and the refit.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::amiga::fake::{FakeAmiga, FakeOptions};
use furrow::amiga::link::{Endpoints, Link, Twist};
use furrow::amiga::vehicle::{AmigaVehicle, Calibration, Gate};
use furrow::control::{Command, Limits};
use furrow::robot::{FieldPose, Robot};
use furrow::sim::{Noise, SimVehicle, Vehicle};

fn fake_and_link() -> (FakeAmiga, Link, FieldPose) {
    let start = FieldPose { x_m: 2.0, y_m: 5.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    let vehicle = SimVehicle::new(start, Limits::of(&Robot::AMIGA), Noise::default(), 1);
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("an address");
    let fake = FakeAmiga::start(addr, vehicle, FakeOptions::default()).expect("fake");
    let endpoint = fake.endpoint();
    let link = Link::start(Endpoints { canbus: endpoint.clone(), filter: endpoint, gps: None })
        .expect("link");
    let started = Instant::now();
    while link.estimate().is_none() && started.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(link.estimate().is_some(), "the fake streams its state");
    (fake, link, start)
}

fn round_trip(c: &mut Criterion) {
    let (_fake, link, _) = fake_and_link();
    c.bench_function("amiga/twist-round-trip", |b| {
        b.iter(|| link.command_now(Twist::ZERO, Duration::from_secs(1)).expect("answered"))
    });
}

/// User and system processor seconds of this process so far (Linux).
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command's closing parenthesis; utime and stime are 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn control_period(c: &mut Criterion) {
    let (_fake, link, start) = fake_and_link();
    let mut vehicle = AmigaVehicle::new(
        "fake",
        link,
        Gate::FIELD,
        Calibration::at_start(start, start),
        start,
        None,
        None,
    );
    let command = Command { speed_mps: 0.3, yaw_rate_rps: 0.0 };
    let mut periods = Vec::new();
    let (cpu0, wall0) = (cpu_s(), Instant::now());
    let mut group = c.benchmark_group("amiga");
    group.sample_size(20).measurement_time(Duration::from_secs(10));
    group.bench_function("control-period-10hz", |b| {
        b.iter_custom(|n| {
            let started = Instant::now();
            for _ in 0..n {
                let at = Instant::now();
                let _ = vehicle.estimate();
                vehicle.send(command);
                vehicle.advance(0.1);
                periods.push(at.elapsed().as_secs_f64());
            }
            started.elapsed()
        })
    });
    group.finish();
    let cpu = cpu0.zip(cpu_s()).map(|(a, b)| b - a);
    let wall = wall0.elapsed().as_secs_f64();
    let mut jitter_ms: Vec<f64> = periods.iter().map(|p| (p - 0.1).abs() * 1e3).collect();
    jitter_ms.sort_by(f64::total_cmp);
    let p99 = jitter_ms.get(jitter_ms.len() * 99 / 100).copied().unwrap_or(f64::NAN);
    let mean = jitter_ms.iter().sum::<f64>() / jitter_ms.len().max(1) as f64;
    // The fake runs in this process too: the share is an upper bound on furrow's own.
    let share = cpu.map_or(f64::NAN, |c| 100.0 * c / wall);
    eprintln!(
        "amiga/control-period-10hz: {} periods, jitter mean {mean:.2} ms, p99 {p99:.2} ms; processor {share:.1}% of a core (furrow and the fake)",
        periods.len()
    );
}

fn align_one_fix(c: &mut Criterion) {
    use furrow::amiga::align::{Aligner, GpsSetup, PLACEMENT_SIGMA_RAD};
    use furrow::amiga::link::{Estimate, Fix};
    use furrow::amiga::proto::amiga::{FilterState, GpsFrame, GpsFrameStatus};
    use furrow::amiga::proto::core::{Isometry3F64, Pose, Vec3F64};
    use nalgebra::{Isometry2, Vector2};
    let reference = furrow::field::GeoReference {
        crs: "EPSG:32615".into(),
        origin_easting_m: 435_919.332,
        origin_northing_m: 4_652_319.856,
        row_azimuth_deg: 1.5,
    };
    let (lat, lon) = reference.geo().expect("PROJ").wgs84_from_field(2.0, 5.0).expect("converts");
    let now = Instant::now();
    // The last 32 estimates, 50 ms apart, the robot standing at (2, 5).
    let estimates: Vec<Estimate> = (0..32)
        .map(|i| {
            let translation = Some(Vec3F64 { x: 2.0, y: 5.0, z: 0.0 });
            let a_from_b = Some(Isometry3F64 { translation, ..Default::default() });
            let state = FilterState {
                pose: Some(Pose { a_from_b, ..Default::default() }),
                has_converged: true,
                ..Default::default()
            };
            Estimate { state, received: now - Duration::from_millis(50 * (32 - i)) }
        })
        .collect();
    let frame = GpsFrame {
        latitude: lat,
        longitude: lon,
        horizontal_accuracy: 0.012,
        status: Some(GpsFrameStatus { gnss_fix_ok: true, ..Default::default() }),
        ..Default::default()
    };
    let fix = Fix { frame, received: now - Duration::from_millis(75) };
    let setup = GpsSetup { antenna_in_robot: Vector2::new(-0.4, 0.2), max_sigma_m: 0.03 };
    let mut aligner = Aligner::new(reference, setup, Isometry2::identity(), PLACEMENT_SIGMA_RAD);
    c.bench_function("amiga/align-one-fix", |b| {
        b.iter(|| aligner.ingest(&estimates, vec![fix.clone()]).expect("near the field"))
    });
}

criterion_group!(benches, round_trip, control_period, align_one_fix);
criterion_main!(benches);
