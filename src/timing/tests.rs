use super::*;
use crate::control::mpc::LaneFollower;
use crate::robot::FieldPose;
use crate::sim::{Noise, SimVehicle, Vehicle};

fn amiga() -> TimeModel {
    TimeModel::of(&Robot::AMIGA)
}

#[test]
fn the_amiga_s_lines_and_turns_take_what_its_controllers_take() {
    let m = amiga();
    // 1 m/s at 0.5 m/s2: speeding up and slowing into the stop add 4.2 s to a cruise.
    assert!((m.lane_s(12.0, true) - 16.2).abs() < 0.05, "{}", m.lane_s(12.0, true));
    assert!((m.lane_s(12.0, false) - 26.7).abs() < 0.05, "{}", m.lane_s(12.0, false));
    // Below the cruise length, the periods exactly: 3 m (the cruise starts at 3.2 m).
    assert!((m.lane_s(3.0, true) - 7.2).abs() < 1e-9, "{}", m.lane_s(3.0, true));
    // 90 degrees at 30 deg/s is 3 s turning, the PID's tail and the stop the rest.
    assert!((m.turn_90_s() - 3.9).abs() < 1e-9, "{}", m.turn_90_s());
    assert!((m.turn_180_s() - 6.9).abs() < 1e-9, "{}", m.turn_180_s());
    assert_eq!(m.lane_s(0.0, true), 0.0);
    assert_eq!(m.turn_s(0.0), 0.0);
}

#[test]
fn a_line_is_never_faster_than_its_top_speed_and_grows_with_its_length() {
    // Grows within a period: where the periods fall moves a stop by one.
    let m = TimeModel::of(&Robot {
        speed_mps: 1.3,
        reverse_speed_mps: 0.4,
        accel_mps2: 0.8,
        ..Robot::AMIGA
    });
    for forward in [true, false] {
        let top = if forward { 1.3 } else { 0.4 };
        let mut last_s = 0.0;
        for cm in 0..3000 {
            let length_m = f64::from(cm) / 100.0;
            let t_s = m.lane_s(length_m, forward);
            assert!(t_s >= length_m / top - 1e-9, "{length_m} m in {t_s} s");
            assert!(t_s >= last_s - 0.1 - 1e-9, "{length_m} m: {t_s} s after {last_s} s");
            last_s = t_s;
        }
        // From the cruise length on, a metre more is a metre at top speed.
        let full_m = m.cruise_m(forward);
        let more = m.lane_s(full_m + 7.0, forward) - m.lane_s(full_m, forward);
        assert!((more - 7.0 / top).abs() < 1e-9);
    }
}

/// Drives `command` (from the previous command) on a noiseless simulated robot, a control
/// period at a time, until it says done; then brakes to rest as the runner does. Seconds.
fn drive(
    vehicle: &mut SimVehicle,
    limits: &Limits,
    dt_s: f64,
    mut command: impl FnMut(FieldPose, Command) -> Option<Command>,
) -> f64 {
    let start_s = vehicle.time_s();
    let mut previous = Command::default();
    for _ in 0..100_000 {
        let Some(c) = command(vehicle.true_pose(), previous) else { break };
        vehicle.send(c);
        vehicle.advance(dt_s);
        previous = c;
    }
    while previous != Command::default() {
        previous = limits.clamp(previous, Command::default(), dt_s);
        vehicle.send(previous);
        vehicle.advance(dt_s);
    }
    vehicle.time_s() - start_s
}

#[test]
fn a_row_switch_takes_what_the_pid_manoeuvre_takes_on_the_simulator() {
    let field = crate::field::resolve("demo-8").expect("shipped");
    let control = ControlConfig::default();
    for robot in [Robot::AMIGA, Robot { accel_mps2: 1.5, yaw_rate_dps: 60.0, ..Robot::AMIGA }] {
        let m = TimeModel::new(&robot, &control);
        let limits = Limits::of(&robot);
        // At the bottom row end facing up (reversing out), to lane 5 facing down; at the top
        // facing up (forward out) to lane 1; a turn-around at the top.
        for (y_m, lanes, ways) in [
            (0.0, (2, 5), (true, false)),
            (field.row_length_m(), (4, 1), (true, true)),
            (field.row_length_m(), (3, 3), (true, false)),
        ] {
            let mut switch = row_switch(&control, &field, &robot, y_m, lanes, ways, &[]);
            let expected_s = m.switch_s(&switch, facing_yaw(ways.0));
            assert!((expected_s - m.cross_s(&field, y_m, lanes, ways, &[])).abs() < 1e-12);
            let start =
                FieldPose { x_m: field.lane_x_m(lanes.0), y_m, yaw_rad: facing_yaw(ways.0) };
            let mut vehicle = SimVehicle::new(start, limits, Noise::NONE, 1);
            let taken_s = drive(&mut vehicle, &limits, control.dt_s, |pose, previous| {
                switch.command(pose, previous, &limits, &control)
            });
            // A period a stage, where the lines' lateral corrections and the turns' tolerance
            // shift a stop.
            assert!(
                (taken_s - expected_s).abs() <= 0.5,
                "{lanes:?} at {y_m}: model {expected_s} s, driven {taken_s} s"
            );
        }
    }
}

#[test]
fn a_lane_takes_what_the_mpc_takes_on_the_simulator() {
    let field = crate::field::resolve("demo-8").expect("shipped");
    let control = ControlConfig::default();
    let robot = Robot::AMIGA;
    let (m, limits) = (TimeModel::new(&robot, &control), Limits::of(&robot));
    for (length_m, forward) in [(0.6, true), (2.5, true), (12.0, true), (5.0, false)] {
        let x_m = field.lane_x_m(2);
        let start = FieldPose { x_m, y_m: 1.0, yaw_rad: facing_yaw(true) };
        let to_y_m = if forward { 1.0 + length_m } else { 1.0 - length_m };
        let follower = LaneFollower::new(x_m, to_y_m, true, forward);
        let mut vehicle = SimVehicle::new(start, limits, Noise::NONE, 1);
        let taken_s = drive(&mut vehicle, &limits, control.dt_s, |pose, previous| {
            follower.command(pose, previous, &limits, &control).map(|c| c.expect("solves"))
        });
        let expected_s = m.lane_s(length_m, forward);
        assert!(
            (taken_s - expected_s).abs() <= 0.25,
            "{length_m} m: model {expected_s} s, MPC {taken_s} s"
        );
    }
}
