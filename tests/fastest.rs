//! `astar` built for time, on random fields with alleys, blocks and headland obstacles and
//! random robots: every plan valid, and as fast as an oracle's by the same time model. The
//! oracle is Dijkstra over an explicit graph of every (lane, y, heading) the robot can stand
//! at, with a dense edge for every drive between two of them (from rest to rest) and for
//! every row switch (timed whole by `TimeModel::cross_s`, the runner's own stages), written
//! here and sharing nothing with the planner's layered graph.

use furrow::field::Field;
use furrow::planner::{Cost, Destination, Heading, LanePose, Plan, PlannerKind, validate_to};
use furrow::robot::Robot;
use furrow::timing::TimeModel;
use proptest::prelude::*;

use crate::properties::{Grid, blocks, cases, grid, shortest, switch_clear};

/// Seconds a plan takes by the time model, from a start facing `heading`.
pub(crate) fn plan_time_s(plan: &Plan, field: &Field, robot: &Robot, heading: Heading) -> f64 {
    plan.time_s(&TimeModel::of(robot), field, heading)
}

/// The fastest time by brute force, or `None` when `dest` cannot be reached.
fn oracle(field: &Field, robot: &Robot, start: LanePose, dest: Destination) -> Option<f64> {
    let model = TimeModel::of(robot);
    let Grid { crossings, ys, lanes, blocks } = grid(field, start.y_m, dest.y());
    let (nl, ny) = (lanes.len(), ys.len());
    let clear = |y: f64, a: u32, b: u32| switch_clear(field, y, a, b);
    let id = |li: usize, yi: usize, h: usize| (li * ny + yi) * 2 + h;
    let mut edges: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nl * ny * 2];
    for (li, &lane) in lanes.iter().enumerate() {
        for yi in 0..ny {
            for yj in 0..ny {
                let (a, b) = (ys[yi].min(ys[yj]), ys[yi].max(ys[yj]));
                let open = !blocks.iter().any(|&(l, from, to)| l == lane && a < to && b > from);
                if yi == yj || !open {
                    continue;
                }
                // h = 0 faces up: driving up is forward, down is reverse.
                let up = ys[yj] > ys[yi];
                edges[id(li, yi, 0)].push((id(li, yj, 0), model.lane_s(b - a, up)));
                edges[id(li, yi, 1)].push((id(li, yj, 1), model.lane_s(b - a, !up)));
            }
            let y = ys[yi];
            if !crossings.contains(&y) {
                continue;
            }
            for (lj, &other) in lanes.iter().enumerate() {
                if !clear(y, lane, other) {
                    continue;
                }
                for h in 0..2 {
                    for h2 in 0..2 {
                        if li != lj || h != h2 {
                            let ways = (h == 0, h2 == 0);
                            let cost = model.cross_s(field, y, (lane, other), ways, &[]);
                            edges[id(li, yi, h)].push((id(lj, yi, h2), cost));
                        }
                    }
                }
            }
        }
    }
    let lane_index = |lane: u32| lanes.iter().position(|&l| l == lane);
    let y_index = |y: f64| ys.iter().position(|&v| v == y).expect("y is in the grid");
    let h_index = |h: Heading| usize::from(h == Heading::Down);
    let from = id(lane_index(start.lane)?, y_index(start.y_m), h_index(start.heading));
    let goal_y = y_index(dest.y());
    let goals: Vec<usize> = dest
        .end_states(field)
        .into_iter()
        .flatten()
        .filter_map(|(lane, h)| lane_index(lane).map(|li| id(li, goal_y, h_index(h))))
        .collect();
    shortest(&edges, from, &goals)
}

/// A robot with the Amiga's size (the oracle's sweep) and random speeds, acceleration and
/// turn rate.
fn robots() -> impl Strategy<Value = Robot> {
    (0.3f64..1.5, 0.1f64..1.0, 0.2f64..2.0, 10.0f64..90.0).prop_map(
        |(speed, reverse, accel_mps2, yaw_rate_dps)| Robot {
            speed_mps: speed,
            reverse_speed_mps: (reverse * speed).max(0.05),
            accel_mps2,
            yaw_rate_dps,
            ..Robot::AMIGA
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn fastest_astar_is_valid_and_as_fast_as_the_oracle(
        (field, q) in cases(), robot in robots(), to_pose in any::<bool>(), up in any::<bool>(),
    ) {
        let dest = if to_pose {
            let lanes = field.lanes();
            let lane = q.goal.row.clamp(*lanes.start(), *lanes.end());
            let heading = if up { Heading::Up } else { Heading::Down };
            Destination::Pose(LanePose { lane, y_m: q.goal.y_m, heading })
        } else {
            q.destination()
        };
        prop_assume!(dest.check(&field).is_ok());
        let inside = |lane: u32, y: f64| blocks(&field).iter().any(|&(l, a, b)| l == lane && a < y && y < b);
        prop_assume!(!matches!(dest, Destination::Pose(p) if inside(p.lane, p.y_m)));
        let planner = PlannerKind::Astar.build_for(&field, &robot, Cost::Time);
        prop_assert_eq!(planner.cost(), Cost::Time);
        let best = oracle(&field, &robot, q.start, dest);
        match planner.plan_to(q.start, dest) {
            Ok(p) => {
                validate_to(&field, &robot, q.start, dest, &p).map_err(|v| TestCaseError::fail(format!("{v}\n{p:#?}")))?;
                let best = best.expect("astar found a plan, so the oracle must");
                let t = plan_time_s(&p, &field, &robot, q.start.heading);
                prop_assert!((t - best).abs() < 1e-6, "astar {t} s vs oracle {best} s\n{p:#?}");
                // Never longer in time than the shortest plan, which is a plan too.
                let shortest = PlannerKind::Astar.build(&field, &robot).plan_to(q.start, dest).expect("reachable");
                prop_assert!(t <= plan_time_s(&shortest, &field, &robot, q.start.heading) + 1e-6);
            }
            Err(e) => {
                prop_assert!(matches!(e, furrow::planner::PlanError::Unreachable { .. }), "{e}");
                prop_assert_eq!(best, None);
            }
        }
    }
}

/// The program's estimate of a mission planned for time is the planner's time exactly: every
/// planned step's duration is its plan's seconds plus the dwell, on every bundled mission;
/// and `cost length` keeps the shortest plans.
#[test]
fn a_missions_estimate_is_its_plans_time_and_cost_length_keeps_the_shortest() {
    use furrow::mission::Mission;
    use furrow::program::{Outcome, compile};
    for path in crate::support::example_missions() {
        let checked = furrow::mission::check_file(&path);
        let Some(mission) = checked.mission else { continue };
        // A mission that does not say `cost length` (paper-65's does) plans for time.
        let says_length = checked.source.text.contains("cost length");
        let default = if says_length { Cost::Length } else { Cost::Time };
        assert_eq!(mission.cost, default, "{}", path.display());
        let mission = Mission { cost: Cost::Time, ..mission };
        let program = compile(&mission);
        let mut at = mission.start;
        for step in &program.steps {
            if let Outcome::Planned(trip) = &step.outcome {
                let from = std::mem::replace(&mut at, trip.end);
                if step.planner != PlannerKind::Astar {
                    continue;
                }
                let plan_s = plan_time_s(&trip.plan, &mission.field, &mission.robot, from.heading);
                let expected = plan_s + mission.robot.dwell_s;
                assert!(
                    (trip.duration_s - expected).abs() < 1e-6,
                    "{} sample {}: estimate {} s, plan {plan_s} s + dwell",
                    path.display(),
                    step.sample + 1,
                    trip.duration_s
                );
            }
        }
        let shortest = Mission { cost: Cost::Length, ..mission.clone() };
        let by_length = compile(&shortest);
        for (a, b) in by_length.steps.iter().zip(&program.steps) {
            if let (Outcome::Planned(l), Outcome::Planned(t)) = (&a.outcome, &b.outcome) {
                // The same start, the first step: length's plan is no longer than time's.
                if a.sample == b.sample && a.sample == program.steps[0].sample {
                    assert!(l.length_m <= t.length_m + 1e-9, "{}", path.display());
                    assert!(t.duration_s <= l.duration_s + 1e-9, "{}", path.display());
                }
            }
        }
    }
}

/// `order fastest` on random missions of the paper's field and iowa-corn: never slower than
/// the same mission as listed or nearest-next, every sample once, the same tour every time;
/// exact (proven optimal) up to 12 samples.
#[test]
fn the_fastest_order_beats_as_listed_and_nearest_and_is_the_same_every_time() {
    use furrow::mission::{Mission, Order, Source, check};
    use furrow::program::{Outcome, compile};
    use rand::{Rng, SeedableRng};
    for (n, field) in [(6, "paper-65"), (12, "iowa-corn"), (40, "paper-65"), (60, "iowa-corn")] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
        let f = furrow::field::resolve(field).expect("shipped");
        let mut text = format!(
            "mission \"tour\" on field \"{field}\"\norder fastest\nstart at lane 2, 0 m, heading up\n"
        );
        for _ in 0..n {
            let row = rng.random_range(1..=f.rows());
            let y = (rng.random_range(0.0..f.row_length_m()) * 10.0).round() / 10.0;
            text.push_str(&format!("sample row {row} at {y} m\n"));
        }
        let checked = check(Source::new("tour.mission", text));
        let mission = checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics));
        assert_eq!(mission.order, Order::Fastest);
        let fastest = compile(&mission);
        let tour = fastest.tour.expect("a tour report");
        assert_eq!(tour.proven_optimal, n <= 12, "{n} samples");
        assert_eq!(compile(&mission), fastest, "the same mission, the same tour");
        let mut visited: Vec<usize> = fastest.steps.iter().map(|s| s.sample).collect();
        visited.sort_unstable();
        assert_eq!(visited, (0..n).collect::<Vec<_>>());
        assert!(fastest.steps.iter().all(|s| matches!(s.outcome, Outcome::Planned(_))));
        for order in [Order::AsListed, Order::Nearest] {
            let other = compile(&Mission { order, ..mission.clone() });
            assert!(
                fastest.totals.duration_s <= other.totals.duration_s + 1e-6,
                "{n} on {field}: fastest {} s, {order:?} {} s",
                fastest.totals.duration_s,
                other.totals.duration_s
            );
        }
        // The tour's cost is the program's travel time: its estimate less the dwells.
        let travel = fastest.totals.duration_s - n as f64 * mission.robot.dwell_s;
        assert!((tour.cost - travel).abs() < 1e-6, "tour {} vs program {travel}", tour.cost);
    }
}

/// Against PyVRP on the same cost matrix (benches/tour_peer.py): furrow's tour of 20 and 60
/// random samples on paper-65 within 1 % of the best PyVRP finds in 3 s.
#[test]
#[ignore = "needs PyVRP (tests/peers/requirements.txt): .ci/run installs it into target/peers; then cargo test --test integration peers -- --ignored"]
fn peers_the_tour_is_within_a_percent_of_pyvrp() {
    let python = crate::amiga::peers_python();
    assert!(python.exists(), "no {} (see the #[ignore] reason)", python.display());
    let script = std::path::Path::new(crate::support::ROOT).join("benches/tour_peer.py");
    let out = std::process::Command::new(&python)
        .arg(&script)
        .args(["--furrow", env!("CARGO_BIN_EXE_furrow"), "--samples", "20", "60"])
        .args(["--seconds", "3", "--max-gap", "1.0"])
        .output()
        .expect("the peer script runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        text.lines().filter(|l| l.trim_start().starts_with(char::is_numeric)).count(),
        2,
        "{text}"
    );
}
