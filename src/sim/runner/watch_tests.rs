//! The watch's rules at their edges: each one just inside (no fault) and just outside.

use super::*;
use crate::robot::Robot;

const DT_S: f64 = 0.1;

fn field() -> Field {
    let yaml = "name: t\nrows: 8\nrow_spacing_m: 0.76\nrow_length_m: 30.0\n";
    Field::from_yaml_str(yaml, "t.yaml").expect("a field")
}

fn limits() -> Limits {
    Limits::of(&Robot::AMIGA)
}

const UP: f64 = std::f64::consts::FRAC_PI_2;

/// A robot driving lane 3 up at `speed_mps` from y = 5 m for `ticks` periods, watched;
/// returns the watch and the last observation.
fn driven(speed_mps: f64, ticks: usize) -> (Watch, Observation, Field) {
    let field = field();
    let lane_x_m = field.lane_x_m(3);
    let following = Some(Following { lane_x_m, facing_yaw_rad: UP });
    let mut watch = Watch::default();
    let mut now = Observation {
        time_s: 0.0,
        pose_in_field: FieldPose { x_m: lane_x_m, y_m: 5.0, yaw_rad: UP },
        command: Command::default(),
        following,
        velocity: None,
    };
    for _ in 0..ticks {
        assert_eq!(watch.observe(now, &field, &limits()), None, "{now:?}");
        now.time_s += DT_S;
        now.pose_in_field.y_m += speed_mps * DT_S;
        now.command = Command { speed_mps, yaw_rate_rps: 0.0 };
    }
    (watch, now, field)
}

#[test]
fn a_pose_jump_beyond_what_the_robot_can_move_is_a_fault_and_one_within_it_is_not() {
    // At 1 m/s for a period the robot can move 1.5 * 0.1 + 0.25 = 0.40 m.
    let (watch, now, field) = driven(1.0, 20);
    for (extra_m, fault) in [(0.0, false), (0.25, false), (0.33, true), (0.5, true), (2.3, true)] {
        let mut watch = Watch { recent: watch.recent.clone() };
        let mut jumped = now;
        // Along the lane: no other rule sees it.
        jumped.pose_in_field.y_m += extra_m;
        let why = watch.observe(jumped, &field, &limits());
        assert_eq!(why.is_some(), fault, "{extra_m} m: {why:?}");
        if fault {
            assert!(why.is_some_and(|w| w.contains("jumped")));
        }
    }
}

#[test]
fn a_jump_while_at_rest_is_caught_however_long_the_robot_stood() {
    let (mut watch, mut now, field) = driven(1.0, 20);
    // Braked to rest, then a 30 s dwell: the robot could not have moved but its braking.
    now.command = Command::default();
    assert_eq!(watch.observe(now, &field, &limits()), None);
    now.time_s += 30.0;
    let mut still = now;
    still.pose_in_field.y_m += 0.2;
    assert_eq!(Watch { recent: watch.recent.clone() }.observe(still, &field, &limits()), None);
    now.pose_in_field.y_m += 3.5;
    let why = watch.observe(now, &field, &limits());
    assert!(why.is_some_and(|w| w.contains("jumped")), "a 3.5 m step after a dwell");
}

#[test]
fn a_heading_jump_is_a_fault() {
    let (watch, now, field) = driven(1.0, 20);
    for (deg, fault) in [(5.0_f64, false), (9.0, false), (12.0, true)] {
        let mut turned = now;
        // Off the facing yaw by less than the lane-following bound.
        turned.pose_in_field.yaw_rad += deg.to_radians();
        let mut watch = Watch { recent: watch.recent.clone() };
        assert_eq!(watch.observe(turned, &field, &limits()).is_some(), fault, "{deg} deg");
    }
}

#[test]
fn a_frozen_estimate_while_commanded_to_move_is_a_fault() {
    let (mut watch, mut now, field) = driven(1.0, 20);
    let frozen = now.pose_in_field;
    let mut faulted_at = None;
    for tick in 0..20 {
        now.time_s += DT_S;
        now.pose_in_field = frozen;
        if let Some(why) = watch.observe(now, &field, &limits()) {
            assert!(why.contains("frozen filter or a stuck robot"), "{why}");
            faulted_at = Some(tick);
            break;
        }
    }
    // Called within the window (1 s) once the motion asked for is four times the motion shown.
    let tick = faulted_at.expect("the freeze is seen");
    assert!((6..=10).contains(&tick), "seen after {tick} periods");
}

#[test]
fn a_slow_or_lagging_robot_is_not_frozen() {
    // The robot does a third of what it is asked (heavy slip): more than a quarter.
    let field = field();
    let mut watch = Watch::default();
    let lane_x_m = field.lane_x_m(3);
    let mut now = Observation {
        time_s: 0.0,
        pose_in_field: FieldPose { x_m: lane_x_m, y_m: 5.0, yaw_rad: UP },
        command: Command { speed_mps: 1.0, yaw_rate_rps: 0.0 },
        following: Some(Following { lane_x_m, facing_yaw_rad: UP }),
        velocity: None,
    };
    for _ in 0..40 {
        assert_eq!(watch.observe(now, &field, &limits()), None);
        now.time_s += DT_S;
        now.pose_in_field.y_m += 0.3 * DT_S;
    }
    // Starting from rest the asked motion is under the bound for the first periods.
    let mut start = Watch::default();
    let mut rest = now;
    rest.command = Command { speed_mps: 0.05, yaw_rate_rps: 0.0 };
    for _ in 0..40 {
        assert_eq!(start.observe(rest, &field, &limits()), None);
        rest.time_s += DT_S;
    }
}

#[test]
fn a_turn_in_place_that_the_estimate_does_not_show_is_a_fault() {
    let field = field();
    let mut watch = Watch::default();
    let mut now = Observation {
        time_s: 0.0,
        pose_in_field: FieldPose { x_m: field.lane_x_m(3), y_m: -3.0, yaw_rad: UP },
        command: Command { speed_mps: 0.0, yaw_rate_rps: 0.5 },
        following: None,
        velocity: None,
    };
    let mut seen = false;
    for _ in 0..15 {
        now.time_s += DT_S;
        if watch.observe(now, &field, &limits()).is_some_and(|w| w.contains("turned")) {
            seen = true;
            break;
        }
    }
    assert!(seen, "a frozen heading under a turn in place");
}

#[test]
fn a_velocity_that_disagrees_with_the_motion_is_a_fault_only_where_one_is_reported() {
    let (watch, now, field) = driven(1.0, 20);
    for (reported, fault) in
        [(None, false), (Some(1.0), false), (Some(1.6), false), (Some(0.0), true)]
    {
        let mut watch = Watch { recent: watch.recent.clone() };
        for o in watch.recent.iter_mut() {
            o.velocity =
                reported.map(|forward_mps| BodyVelocity { forward_mps, yaw_rate_rps: 0.0 });
        }
        let mut next = now;
        next.velocity = watch.recent.back().and_then(|o| o.velocity);
        let why = watch.observe(next, &field, &limits());
        assert_eq!(why.is_some(), fault, "{reported:?}: {why:?}");
    }
}

#[test]
fn an_estimate_off_the_field_or_the_lane_is_a_fault() {
    let (watch, now, field) = driven(1.0, 20);
    let lane_x_m = field.lane_x_m(3);
    let half = field.row_spacing_m() / 2.0;
    let cases = [
        // Cross-track: half the row spacing is the bound.
        (lane_x_m + half - 0.01, 10.0, UP, false),
        (lane_x_m + half + 0.01, 10.0, UP, true),
        // Heading: 30 deg.
        (lane_x_m, 10.0, UP + 29_f64.to_radians(), false),
        (lane_x_m, 10.0, UP + 31_f64.to_radians(), true),
        // Off the field, far (the +100 m of a shifted filter).
        (lane_x_m + 100.0, 10.0, UP, true),
        (lane_x_m, 10.0 + 100.0, UP, true),
        (f64::NAN, 10.0, UP, true),
    ];
    for (x_m, y_m, yaw_rad, fault) in cases {
        let mut watch = Watch { recent: watch.recent.clone() };
        // The previous period at the same place, so only the rule under test can fire.
        let mut before = now;
        before.pose_in_field = FieldPose { x_m, y_m, yaw_rad };
        before.following = None;
        watch.recent.clear();
        let mut at = before;
        at.following = now.following;
        at.time_s += DT_S;
        let _ = watch.observe(before, &field, &limits());
        let why = watch.observe(at, &field, &limits());
        assert_eq!(why.is_some(), fault, "({x_m}, {y_m}, {yaw_rad}): {why:?}");
    }
    // Beside the outer lanes, not following any lane: among the rows it is a fault, on the
    // headland it is not.
    let (first, last) = (*field.lanes().start(), *field.lanes().end());
    let left = field.lane_x_m(first) - half;
    let right = field.lane_x_m(last) + half;
    for (x_m, y_m, fault) in [
        (left + 0.01, 10.0, false),
        (left - 0.01, 10.0, true),
        (right + 0.01, 10.0, true),
        (right + 0.5, -2.0, false),
        (lane_x_m, -field.headland_m() + 0.01, false),
        (lane_x_m, -field.headland_m() - 0.01, true),
        (lane_x_m, field.row_length_m() + field.headland_m() + 0.01, true),
    ] {
        let pose = FieldPose { x_m, y_m, yaw_rad: UP };
        assert_eq!(off_field(&field, pose).is_some(), fault, "({x_m}, {y_m})");
    }
}

#[test]
fn after_a_reset_the_estimate_is_taken_as_it_is() {
    let (mut watch, mut now, field) = driven(1.0, 20);
    now.pose_in_field.y_m += 1.0;
    watch.reset();
    assert_eq!(watch.observe(now, &field, &limits()), None);
}
