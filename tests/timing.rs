//! The time model against the simulator: a mission's estimate (`furrow plan`'s `est.`, the
//! budget check's, the UI's ETA) within 3 % of the simulated run, and each phase's within
//! 5 % or half a second of that phase as simulated, on every bundled mission and on random
//! missions over random fields with alleys, blocks and headland obstacles, random robots,
//! random orders and seeds. On the random missions the whole run is the simulator's with its
//! noise (seeded at random) and each phase is checked against the same run without it: the
//! noise moves a single stop or turn by a few control periods either way (a turn-around of
//! 13.5 s takes 13.2 to 14.3 s over eight seeds), which no estimate made before the run can
//! know.

use furrow::field::Field;
use furrow::mission::{Finish, Mission, OnSampleFailure, OnUnreachable, Order, Sample};
use furrow::planner::tour::TourOptions;
use furrow::planner::{Cost, Heading, LanePose, PlannerKind};
use furrow::program::{Outcome, Phase, Program, compile};
use furrow::robot::Robot;
use furrow::sim::{Noise, Report, SimConfig, simulate};
use furrow::timing::{ESTIMATE_TOLERANCE, Piece, TimeModel};
use proptest::prelude::*;

use crate::properties::fields_with_alleys;

/// A phase's estimate may be this far off the simulated phase: 5 %, or half a second.
fn phase_tolerance_s(simulated_s: f64) -> f64 {
    (0.05 * simulated_s).max(0.5)
}

/// Every phase of the program, in the order the runner drives them.
fn phases(program: &Program) -> Vec<&Phase> {
    let trips = program.steps.iter().filter_map(|s| match &s.outcome {
        Outcome::Planned(trip) => Some(trip),
        _ => None,
    });
    trips.chain(program.finish.as_ref()).flat_map(|t| &t.phases).collect()
}

/// What is wrong with `program`'s estimate against the simulated `report`: the whole run's
/// error as a share, and the phases off by more than their tolerance.
fn misses(program: &Program, report: &Report) -> (f64, Vec<String>) {
    let (estimate_s, simulated_s) = (program.totals.duration_s, report.totals.sim_time_s);
    let share = (estimate_s - simulated_s) / simulated_s.max(1e-9);
    let planned = phases(program);
    let mut wrong = Vec::new();
    if planned.len() != report.phases.len() {
        wrong.push(format!("{} phases planned, {} run", planned.len(), report.phases.len()));
    }
    for (phase, run) in planned.iter().zip(&report.phases) {
        let off_s = phase.duration_s() - run.time_s;
        if off_s.abs() > phase_tolerance_s(run.time_s) {
            wrong.push(format!(
                "{} ({}): estimate {:.1} s, simulated {:.1} s",
                run.words,
                run.phase,
                phase.duration_s(),
                run.time_s
            ));
        }
    }
    (share, wrong)
}

#[test]
fn every_bundled_missions_estimate_is_within_3_percent_of_its_simulated_run() {
    let mut table = Vec::new();
    for path in crate::support::example_missions() {
        let checked = furrow::mission::check_file(&path);
        let Some(mission) = checked.mission else { continue };
        let program = compile(&mission);
        let report = simulate(&mission, &program, &SimConfig::default(), |_| {});
        let (share, wrong) = misses(&program, &report);
        table.push(format!("{}: {:+.2} %", path.display(), 100.0 * share));
        journaled_pieces_are_the_estimate(&mission.robot, &program, &report);
        assert!(
            share.abs() <= ESTIMATE_TOLERANCE && wrong.is_empty(),
            "{}: estimate {:.1} s, simulated {:.1} s ({:+.2} %)\n{}",
            path.display(),
            program.totals.duration_s,
            report.totals.sim_time_s,
            100.0 * share,
            wrong.join("\n")
        );
    }
    assert!(table.len() >= 6, "{table:?}");
}

/// What a run journals of each phase is what the program estimated: its `planned_s` is
/// the phase's `duration_s`, and the time model's time of its journaled pieces (as the
/// journal holds them, through JSON) is that again, so `furrow calibrate` fits the very sum
/// the estimate is. A clean run interrupts nothing.
fn journaled_pieces_are_the_estimate(robot: &Robot, program: &Program, report: &Report) {
    let model = TimeModel::of(robot);
    let planned = phases(program);
    assert_eq!(planned.len(), report.phases.len());
    for (phase, run) in planned.iter().zip(&report.phases) {
        assert_eq!(run.planned_s, phase.duration_s(), "{}", run.words);
        assert!(!run.pieces.is_empty() && !run.interrupted, "{}: {:?}", run.words, run.pieces);
        let text = serde_json::to_string(&run.pieces).expect("pieces are JSON");
        let pieces: Vec<Piece> = serde_json::from_str(&text).expect("and read back");
        let model_s = model.pieces_s(&pieces);
        assert!((model_s - run.planned_s).abs() < 1e-9, "{}: {text}: {model_s} s", run.words);
    }
}

/// A robot within the settings' ranges an Amiga-class robot has in the field: speeds of
/// 0.3 to 2 m/s (reverse 0.2 m/s up to the forward speed), 0.1 to 3 m/s2, 10 to 120 deg/s,
/// a dwell of 1 to 40 s. (The settings' outer ranges, such as 0.01 m/s2, make runs the
/// simulator takes minutes over; the model's laws are the same there.)
fn robots() -> impl Strategy<Value = Robot> {
    (0.3f64..2.0, 0.0f64..1.0, 0.1f64..3.0, 10.0f64..120.0, 1.0f64..40.0).prop_map(
        |(speed_mps, reverse, accel_mps2, yaw_rate_dps, dwell_s)| Robot {
            speed_mps,
            reverse_speed_mps: 0.2 + reverse * (speed_mps - 0.2),
            accel_mps2,
            yaw_rate_dps,
            dwell_s,
            ..Robot::AMIGA
        },
    )
}

/// A mission on `field`: from the first lane's bottom end, 1 to 3 samples, in `order`; the
/// robot's wheels run in the lanes beside its own, as a robot fit for the field's rows does
/// (a wheel on the plants fails the sample, and the run is no longer the program's).
fn mission(field: Field, robot: Robot, picks: &[(u32, f64)], order: Order, home: bool) -> Mission {
    let robot = Robot { track_m: 2.0 * field.row_spacing_m(), ..robot };
    let lane = *field.lanes().start();
    let mut samples: Vec<Sample> = Vec::new();
    for &(row, at) in picks {
        let row = 1 + row % field.rows();
        let y_m = (at * field.row_length_m() * 2.0).round() / 2.0;
        if !samples.iter().any(|s| s.row == row && s.y_m == y_m) {
            samples.push(Sample { row, y_m, label: None, planner: None, gps: None });
        }
    }
    Mission {
        name: "random".into(),
        field_name: "random".into(),
        field,
        planner: PlannerKind::Astar,
        robot,
        start: LanePose { lane, y_m: 0.0, heading: Heading::Up },
        order,
        cost: Cost::Time,
        on_unreachable: OnUnreachable::Skip,
        on_sample_failure: OnSampleFailure::DEFAULT,
        finish: if home { Finish::Start } else { Finish::Stay },
        samples,
        sequences: Vec::new(),
        budget: None,
        tour: TourOptions::default(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_random_missions_estimate_is_within_3_percent_of_its_simulated_run(
        field in fields_with_alleys(4.0),
        robot in robots(),
        picks in proptest::collection::vec((0u32..20, 0.0f64..1.0), 1..4),
        order in prop_oneof![Just(Order::AsListed), Just(Order::Nearest), Just(Order::Fastest)],
        home in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let mission = mission(field, robot, &picks, order, home);
        let program = compile(&mission);
        prop_assume!(program.totals.planned > 0);
        let config = SimConfig { seed, ..SimConfig::default() };
        let mut retried = false;
        let report = simulate(&mission, &program, &config, |e| {
            retried |= matches!(e, furrow::sim::Event::SampleAttempt { .. });
        });
        // A sample the robot stopped out of tolerance at is driven to again: the run has
        // phases the program does not, by design.
        prop_assume!(!retried && report.totals.failed == 0);
        let (share, _) = misses(&program, &report);
        // Each phase against the same run without the pose estimate's noise, which moves a
        // single stop by a few control periods either way.
        let exact = SimConfig { noise: Noise::NONE, ..config };
        let (_, wrong) = misses(&program, &simulate(&mission, &program, &exact, |_| {}));
        prop_assert!(
            share.abs() <= ESTIMATE_TOLERANCE && wrong.is_empty(),
            "estimate {:.1} s, simulated {:.1} s ({:+.2} %)\n{}\n{robot:?}",
            program.totals.duration_s,
            report.totals.sim_time_s,
            100.0 * share,
            wrong.join("\n")
        );
    }
}
