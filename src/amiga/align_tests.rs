use std::time::{Duration, Instant};

use nalgebra::{Isometry2, Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::*;
use crate::amiga::proto::amiga::{FilterState, GpsFrame, GpsFrameStatus};
use crate::amiga::proto::core::{Isometry3F64, Pose, Vec3F64};

fn iowa() -> GeoReference {
    GeoReference {
        crs: "EPSG:32615".into(),
        origin_easting_m: 435_919.332,
        origin_northing_m: 4_652_319.856,
        row_azimuth_deg: 1.5,
    }
}

/// The filter's world frame in this test: turned 37 degrees from the field's and far off.
fn field_from_world() -> Isometry2<f64> {
    Isometry2::new(Vector2::new(-812.4, 233.9), 37f64.to_radians())
}

fn estimate(in_world: FieldPose, received: Instant) -> Estimate {
    let translation = Some(Vec3F64 { x: in_world.x_m, y: in_world.y_m, z: 0.0 });
    let a_from_b = Some(Isometry3F64 { translation, ..Default::default() });
    let state = FilterState {
        pose: Some(Pose { a_from_b, ..Default::default() }),
        has_converged: true,
        heading: in_world.yaw_rad,
        ..Default::default()
    };
    Estimate { state, received }
}

/// A fix of the antenna at `in_field`, as degrees (or radians) the way the service sends.
fn fix(in_field: Point2<f64>, sigma_m: f32, radians: bool, received: Instant) -> Fix {
    let (lat, lon) =
        iowa().with_geo(|g| g.wgs84_from_field(in_field.x, in_field.y)).unwrap().unwrap();
    let (latitude, longitude) =
        if radians { (lat.to_radians(), lon.to_radians()) } else { (lat, lon) };
    let frame = GpsFrame {
        latitude,
        longitude,
        horizontal_accuracy: sigma_m,
        status: Some(GpsFrameStatus { gnss_fix_ok: true, diff_soln: true, ..Default::default() }),
        ..Default::default()
    };
    Fix { frame, received }
}

/// The robot in the field along `path` (seconds to pose), its antenna at `antenna`: the
/// filter's estimates at 20 Hz and fixes at 10 Hz, with `noise_m` on each fix, fed to
/// `aligner` as they would come. Returns the last robot pose in the world.
fn drive(
    aligner: &mut Aligner,
    seconds: f64,
    path: impl Fn(f64) -> FieldPose,
    antenna: Vector2<f64>,
    noise_m: f64,
    radians: bool,
) -> FieldPose {
    let truth = field_from_world();
    let in_world = |t: f64| {
        let p = path(t);
        let world = truth.inverse() * Isometry2::new(Vector2::new(p.x_m, p.y_m), p.yaw_rad);
        FieldPose {
            x_m: world.translation.x,
            y_m: world.translation.y,
            yaw_rad: world.rotation.angle(),
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let normal = Normal::new(0.0, noise_m.max(1e-12)).expect("a normal");
    // Instants from the past, so nothing here waits.
    let t0 = Instant::now() - Duration::from_secs_f64(seconds + 1.0);
    let at = |t: f64| t0 + Duration::from_secs_f64(t);
    let mut estimates: Vec<Estimate> = Vec::new();
    let mut t = 0.0;
    while t <= seconds {
        estimates.push(estimate(in_world(t), at(t)));
        estimates.push(estimate(in_world(t + 0.05), at(t + 0.05)));
        // A fix between the two, at t + 0.025.
        let p = path(t + 0.025);
        let on_robot = Rotation2::new(p.yaw_rad) * antenna;
        let noisy = Vector2::new(normal.sample(&mut rng), normal.sample(&mut rng));
        let antenna_in_field = Point2::new(p.x_m, p.y_m) + on_robot + noisy;
        let fixes = vec![fix(antenna_in_field, noise_m.max(0.01) as f32, radians, at(t + 0.025))];
        let recent = &estimates[estimates.len().saturating_sub(32)..];
        aligner.ingest(recent, fixes).expect("the fixes are near the field");
        t += 0.1;
    }
    in_world(seconds)
}

fn up_lane_3(speed_mps: f64) -> impl Fn(f64) -> FieldPose {
    move |t| FieldPose {
        x_m: 2.28,
        y_m: 10.0 + speed_mps * t,
        yaw_rad: std::f64::consts::FRAC_PI_2,
    }
}

fn setup(antenna: Vector2<f64>) -> GpsSetup {
    GpsSetup { antenna_in_robot: antenna, max_sigma_m: 0.03 }
}

/// The prior: the truth turned by `error_deg` (the placement's error), and shifted.
fn prior(error_deg: f64) -> Isometry2<f64> {
    let truth = field_from_world();
    Isometry2::new(
        truth.translation.vector + Vector2::new(0.7, -0.4),
        truth.rotation.angle() + error_deg.to_radians(),
    )
}

fn angle_error_deg(fit: Isometry2<f64>) -> f64 {
    (fit.rotation.angle() - field_from_world().rotation.angle()).to_degrees()
}

#[test]
fn driving_up_a_lane_corrects_a_placement_a_degree_and_a_half_off() {
    let antenna = Vector2::new(0.0, 0.0);
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(1.5), PLACEMENT_SIGMA_RAD);
    let end = drive(&mut aligner, 25.0, up_lane_3(1.0), antenna, 0.015, false);
    let fit = aligner.fit();
    assert!(angle_error_deg(fit).abs() < 0.1, "{} deg", angle_error_deg(fit));
    // Where the robot is now, as the fit has it: within 2 cm of the truth (lane 3, 35 m).
    let here = fit * Point2::new(end.x_m, end.y_m);
    assert!((here.x - 2.28).abs() < 0.02 && (here.y - 35.0).abs() < 0.02, "{here}");
    let state = aligner.state();
    assert!(state.fixes >= 240 && state.baseline_m > 24.0, "{state:?}");
    assert!((state.turned_deg + 1.5).abs() < 0.1, "{state:?}");
    assert_eq!(aligner.disagreement_m(), None);
}

#[test]
fn standing_still_the_fixes_set_where_the_robot_is_and_the_placement_its_heading() {
    let antenna = Vector2::new(0.0, 0.0);
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(1.5), PLACEMENT_SIGMA_RAD);
    let end = drive(&mut aligner, 3.0, up_lane_3(0.0), antenna, 0.01, false);
    let fit = aligner.fit();
    // No baseline: the heading stays the placement's (it cannot be seen standing).
    assert!((angle_error_deg(fit) - 1.5).abs() < 0.01, "{}", angle_error_deg(fit));
    // The position is the GPS's, not the prior's 0.8 m off.
    let here = fit * Point2::new(end.x_m, end.y_m);
    assert!((here.x - 2.28).abs() < 0.01 && (here.y - 10.0).abs() < 0.01, "{here}");
}

#[test]
fn an_antenna_off_the_robot_centre_is_carried_to_it() {
    // Behind and left of the centre; the robot turns, so a wrong offset would show.
    let antenna = Vector2::new(-0.45, 0.3);
    let turning = |t: f64| FieldPose {
        x_m: 5.0 + 3.0 * (0.2 * t).cos(),
        y_m: 20.0 + 3.0 * (0.2 * t).sin(),
        yaw_rad: 0.2 * t + std::f64::consts::FRAC_PI_2,
    };
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(-2.0), PLACEMENT_SIGMA_RAD);
    let end = drive(&mut aligner, 20.0, turning, antenna, 0.01, false);
    let fit = aligner.fit();
    assert!(angle_error_deg(fit).abs() < 0.1, "{}", angle_error_deg(fit));
    let truth = turning(20.0);
    let here = fit * Point2::new(end.x_m, end.y_m);
    assert!((here.x - truth.x_m).abs() < 0.02 && (here.y - truth.y_m).abs() < 0.02, "{here}");
}

#[test]
fn fixes_in_radians_are_read_as_radians_and_a_far_fix_is_an_error() {
    let antenna = Vector2::new(0.0, 0.0);
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(0.0), PLACEMENT_SIGMA_RAD);
    let end = drive(&mut aligner, 2.0, up_lane_3(0.0), antenna, 0.01, true);
    let here = aligner.fit() * Point2::new(end.x_m, end.y_m);
    assert!((here.x - 2.28).abs() < 0.01 && (here.y - 10.0).abs() < 0.01, "{here}");

    let mut far = Aligner::new(iowa(), setup(antenna), prior(0.0), PLACEMENT_SIGMA_RAD);
    let now = Instant::now();
    let origin = FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad: 0.0 };
    let estimates = [estimate(origin, now), estimate(origin, now + Duration::from_millis(50))];
    let mut paris = fix(Point2::new(0.0, 0.0), 0.01, false, now + Duration::from_millis(25));
    (paris.frame.latitude, paris.frame.longitude) = (48.8566, 2.3522);
    match far.ingest(&estimates, vec![paris]) {
        Err(AlignError::FarFromField { km, .. }) => assert!(km > 5000.0, "{km}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn inaccurate_or_invalid_fixes_are_left_out_and_a_jumping_gps_is_a_disagreement() {
    let antenna = Vector2::new(0.0, 0.0);
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(0.0), PLACEMENT_SIGMA_RAD);
    let end = drive(&mut aligner, 2.0, up_lane_3(0.0), antenna, 0.01, false);
    let before = aligner.state().fixes;
    let now = Instant::now();
    let world = |dt_ms: u64| estimate(end, now + Duration::from_millis(dt_ms));
    let estimates = [world(0), world(50)];
    let at = now + Duration::from_millis(25);
    let mut invalid = fix(Point2::new(2.28, 10.0), 0.01, false, at);
    invalid.frame.status = Some(GpsFrameStatus::default());
    let coarse = fix(Point2::new(2.28, 10.0), 0.5, false, at);
    aligner.ingest(&estimates, vec![invalid, coarse]).expect("near the field");
    assert_eq!(aligner.state().fixes, before);
    // Fixes 1.2 m off where the filter has the robot: out of the fit, and after ten a fault.
    for i in 0..10 {
        assert_eq!(aligner.disagreement_m(), None, "after {i}");
        let jumped = fix(Point2::new(3.48, 10.0), 0.01, false, at);
        aligner.ingest(&estimates, vec![jumped]).expect("near the field");
    }
    assert_eq!(aligner.state().fixes, before);
    let off = aligner.disagreement_m().expect("a disagreement");
    assert!((off - 1.2).abs() < 0.05, "{off}");
}

#[test]
fn a_fix_newer_than_every_estimate_waits_for_the_next_one() {
    let antenna = Vector2::new(0.0, 0.0);
    let mut aligner = Aligner::new(iowa(), setup(antenna), prior(0.0), PLACEMENT_SIGMA_RAD);
    let now = Instant::now();
    let p = FieldPose { x_m: 0.0, y_m: 0.0, yaw_rad: 0.0 };
    let first = [estimate(p, now)];
    let truth = field_from_world() * Point2::new(0.5, 0.0);
    let waiting = fix(truth, 0.01, false, now + Duration::from_millis(25));
    aligner.ingest(&first, vec![waiting]).expect("near the field");
    assert_eq!(aligner.state().fixes, 0);
    // The next estimate has the robot a metre on: the fix, halfway, is paired at 0.5 m.
    let q = FieldPose { x_m: 1.0, ..p };
    let both = [first[0].clone(), estimate(q, now + Duration::from_millis(50))];
    aligner.ingest(&both, Vec::new()).expect("near the field");
    assert_eq!(aligner.state().fixes, 1);
    let at = aligner.fit() * Point2::new(0.5, 0.0);
    assert!((at - truth).norm() < 1e-6, "{at} vs {truth}");
}
