use super::*;

/// The ranges of the mission analysis, as the CLI passes them (the library's own code may
/// not read the mission's syntax, where they are defined; a test may).
fn ranges(s: Setting) -> (RangeInclusive<f64>, &'static str) {
    use crate::mission::raw::RobotKey;
    let key = match s {
        Setting::SpeedMps => RobotKey::SpeedMps,
        Setting::ReverseSpeedMps => RobotKey::ReverseSpeedMps,
        Setting::AccelMps2 => RobotKey::AccelMps2,
        Setting::YawRateDps => RobotKey::YawRateDps,
        Setting::DwellS => RobotKey::DwellS,
    };
    key.range()
}

fn robot(speed_mps: f64, reverse_speed_mps: f64, accel_mps2: f64, yaw: f64, dwell_s: f64) -> Robot {
    Robot { speed_mps, reverse_speed_mps, accel_mps2, yaw_rate_dps: yaw, dwell_s, ..Robot::AMIGA }
}

/// Phases of lanes forward and back, switch lines, turns and samples, as `truth` takes them.
fn phases(truth: &Robot, reversing: bool) -> Vec<Observed> {
    let model = TimeModel::of(truth);
    let mut pieces = Vec::new();
    for (i, length_m) in [3.0, 7.5, 12.0, 18.0, 25.0, 31.0, 40.0].into_iter().enumerate() {
        pieces.push(vec![Piece::Lane { lane_m: length_m, forward: true }]);
        if reversing && i % 2 == 0 {
            pieces.push(vec![Piece::Lane { lane_m: length_m, forward: false }]);
        }
        pieces.push(vec![
            Piece::Line { line_m: 1.9, forward: true },
            Piece::Turn { turn_deg: 90.0 },
            Piece::Line { line_m: 1.5 * (i + 1) as f64, forward: true },
            Piece::Turn { turn_deg: -90.0 },
            Piece::Line { line_m: 1.9, forward: true },
        ]);
        pieces.push(vec![Piece::Turn { turn_deg: 180.0 }]);
        pieces.push(vec![Piece::Dwell { dwell_s: 30.0 }]);
    }
    pieces.into_iter().map(|p| Observed { time_s: model.pieces_s(&p), pieces: p }).collect()
}

#[test]
fn a_fit_recovers_the_settings_that_made_the_times() {
    let truth = robot(0.8, 0.35, 0.3, 22.0, 12.0);
    let fit = fit(&phases(&truth, true), &Robot::AMIGA, &ranges).expect("fits");
    let want = Timing::of(&truth);
    for f in &fit.settings {
        let (got, wanted) = (f.after, f.setting.get(&want));
        assert!((got - wanted).abs() <= 0.03 * wanted, "{f:?}: wanted {wanted}");
        assert!(matches!(f.outcome, Outcome::Fitted { .. }), "{f:?}");
    }
    assert!(fit.error_after.total_percent().abs() < 1.0, "{:?}", fit.error_after);
    assert!(fit.error_before.rms_s > 5.0 * fit.error_after.rms_s.max(0.01), "{fit:?}");
}

#[test]
fn a_setting_no_phase_informs_is_kept_and_said_so() {
    let truth = robot(0.8, 0.35, 0.3, 22.0, 12.0);
    let fit = fit(&phases(&truth, false), &Robot::AMIGA, &ranges).expect("fits");
    let reverse = fit.settings.iter().find(|f| f.setting == Setting::ReverseSpeedMps);
    let reverse = reverse.expect("listed");
    assert_eq!(reverse.outcome, Outcome::Kept { why: "no phase reverses" });
    assert_eq!((reverse.before, reverse.after), (0.5, 0.5));
    assert_eq!(fit.after.reverse_speed_mps, 0.5);
}

#[test]
fn fewer_phases_than_settings_are_refused_with_the_counts() {
    let truth = robot(0.8, 0.35, 0.3, 22.0, 12.0);
    let few = &phases(&truth, true)[..2];
    let e = fit(few, &Robot::AMIGA, &ranges).expect_err("too few");
    assert_eq!(e, CalibrateError::TooFew { clean: 2, needed: 3 });
    assert!(e.to_string().contains("2 clean phases") && e.to_string().contains("at least 3"));
}

#[test]
fn a_fit_past_a_range_is_reported_and_not_taken() {
    // Lanes only, taking ten times what an Amiga takes: a speed below 0.05 m/s.
    let lanes: Vec<Observed> = [5.0, 10.0, 20.0, 40.0]
        .map(|m| Observed {
            pieces: vec![Piece::Lane { lane_m: m, forward: true }],
            time_s: 30.0 * m,
        })
        .into();
    let fit = fit(&lanes, &Robot::AMIGA, &ranges).expect("fits");
    let speed = &fit.settings[0];
    assert!(matches!(speed.outcome, Outcome::OutOfRange { .. }), "{speed:?}");
    assert_eq!(fit.after.speed_mps, 1.0, "kept as it was");
}
