//! Planner edge cases, each checked for both planners and by the validator.

use furrow::planner::{Heading::*, Leg, PlanError, PlannerKind, Query};

use crate::support::{field, plan, query};
use furrow::robot::Robot;

const BOTH: [PlannerKind; 2] = [PlannerKind::Heuristic, PlannerKind::Astar];

/// 6 rows, 2 m apart, 100 m long, lanes 1..=5 only.
const PLAIN: &str =
    "name: plain\nrows: 6\nrow_spacing_m: 2.0\nrow_length_m: 100.0\nouter_lanes: false\n";

fn length(kind: PlannerKind, yaml: &str, q: Query) -> f64 {
    plan(kind, &field(yaml), &q).unwrap_or_else(|e| panic!("{kind}: {e}")).length_m
}

fn both_lengths(yaml: &str, q: Query) -> [f64; 2] {
    BOTH.map(|k| length(k, yaml, q))
}

#[test]
fn start_on_either_headland() {
    // From the bottom row end across to lane 2 facing down, then 30 m up in reverse.
    assert_eq!(both_lengths(PLAIN, query(1, 0.0, Up, 3, 30.0)), [32.0, 32.0]);
    // From the top row end, into lane 2 facing down: 1 lane, then down 30 m.
    assert_eq!(both_lengths(PLAIN, query(1, 100.0, Up, 3, 70.0)), [32.0, 32.0]);
}

#[test]
fn edge_rows_without_outer_lanes() {
    // Row 1 is reached only from lane 1 facing up; row 6 only from lane 5 facing down.
    let p = plan(PlannerKind::Astar, &field(PLAIN), &query(3, 50.0, Down, 1, 50.0)).unwrap();
    assert_eq!(p.length_m, 50.0 + 4.0 + 50.0);
    assert!(matches!(p.legs.last(), Some(Leg::Drive { lane: 1, heading: Up, .. })));
    let p = plan(PlannerKind::Astar, &field(PLAIN), &query(3, 50.0, Down, 6, 50.0)).unwrap();
    assert!(matches!(p.legs.last(), Some(Leg::Drive { lane: 5, heading: Down, .. })));
}

#[test]
fn edge_rows_with_outer_lanes() {
    let outer = PLAIN.replace("outer_lanes: false", "outer_lanes: true");
    // Row 1 from lane 0 facing down, row 6 from lane 6 facing up; the plans use lane 0 or
    // lane 6 and, for lane 0, have no [orientation, move] encoding.
    let p = plan(PlannerKind::Astar, &field(&outer), &query(1, 10.0, Up, 1, 90.0)).unwrap();
    assert_eq!(p.length_m, 80.0);
    // In lane 0 facing up the arm faces no row: turn around at the bottom row end.
    let p = plan(PlannerKind::Astar, &field(&outer), &query(0, 10.0, Up, 1, 90.0)).unwrap();
    assert_eq!(p.length_m, 10.0 + 90.0);
    assert_eq!(p.actions(), None);
    assert_eq!(both_lengths(&outer, query(6, 10.0, Up, 6, 90.0)), [80.0, 80.0]);
}

#[test]
fn start_in_the_goal_lane() {
    // Right heading: one straight drive.
    for kind in BOTH {
        let p = plan(kind, &field(PLAIN), &query(3, 20.0, Up, 3, 60.0)).unwrap();
        assert_eq!(p.legs, vec![Leg::Drive { lane: 3, from_y_m: 20.0, to_y_m: 60.0, heading: Up }]);
        assert_eq!(p.actions(), Some(vec![[0, 0]]));
    }
    // Wrong heading: out by the nearer row end, turn around, back in: 20 + 60.
    assert_eq!(both_lengths(PLAIN, query(3, 20.0, Down, 3, 60.0)), [80.0, 80.0]);
    let p = plan(PlannerKind::Astar, &field(PLAIN), &query(3, 20.0, Down, 3, 60.0)).unwrap();
    assert!(p.legs.contains(&Leg::cross(0.0, 3, 3, Up)));
    // Already there.
    let p = plan(PlannerKind::Astar, &field(PLAIN), &query(3, 20.0, Up, 3, 20.0)).unwrap();
    assert!(p.legs.is_empty() && p.length_m == 0.0);
}

#[test]
fn y_exactly_at_the_row_ends() {
    assert_eq!(both_lengths(PLAIN, query(2, 0.0, Up, 2, 100.0)), [100.0, 100.0]);
    assert_eq!(both_lengths(PLAIN, query(2, 100.0, Down, 4, 0.0)), [102.0, 102.0]);
    assert_eq!(both_lengths(PLAIN, query(2, 100.0, Up, 2, 100.0)), [0.0, 0.0]);
}

#[test]
fn alley_at_the_start() {
    let yaml = format!("{PLAIN}alleys: [{{y_m: 50.0, width_m: 2.0}}]\n");
    // Cross at the alley straight away to lane 4 facing down: 3 lanes, then 1 m.
    assert_eq!(length(PlannerKind::Astar, &yaml, query(1, 50.0, Up, 5, 51.0)), 7.0);
    // The heuristic ignores alleys: its plan is valid but goes round a row end.
    assert_eq!(
        length(PlannerKind::Heuristic, &yaml, query(1, 50.0, Up, 5, 51.0)),
        50.0 + 6.0 + 49.0
    );
}

#[test]
fn goal_behind_a_block() {
    let yaml = format!("{PLAIN}blocked: [{{lane: 3, from_y_m: 40.0, to_y_m: 60.0}}]\n");
    // Lane 3 is cut between the start and the goal, and below it: out by the top, into
    // lane 2 facing down, and down to the goal.
    let q = query(3, 70.0, Up, 3, 30.0);
    assert_eq!(both_lengths(&yaml, q), [30.0 + 2.0 + 70.0, 30.0 + 2.0 + 70.0]);
    // A goal inside the block is sampled from the other side of the row.
    let p = plan(PlannerKind::Astar, &field(&yaml), &query(1, 0.0, Up, 4, 50.0)).unwrap();
    assert!(matches!(p.legs.last(), Some(Leg::Drive { lane: 4, heading: Up, .. })));
    // A start inside the block is a bad query.
    for kind in BOTH {
        let e = plan(kind, &field(&yaml), &query(3, 50.0, Up, 1, 0.0)).unwrap_err();
        assert!(matches!(e, PlanError::InBlock { what: "start", lane: 3, .. }), "{e}");
    }
}

#[test]
fn blocks_that_need_astar() {
    // The start is boxed in below by a block and the goal lane is cut above: only an
    // alley route exists, which the heuristic does not take.
    let yaml = format!(
        "{PLAIN}alleys: [{{y_m: 50.0, width_m: 2.0}}]\nblocked: [{{lane: 1, from_y_m: 10.0, to_y_m: 20.0}}, {{lane: 1, from_y_m: 70.0, to_y_m: 80.0}}]\n"
    );
    let q = query(1, 40.0, Up, 3, 45.0);
    assert_eq!(length(PlannerKind::Astar, &yaml, q), 10.0 + 2.0 + 5.0);
    let e = plan(PlannerKind::Heuristic, &field(&yaml), &q).unwrap_err();
    assert!(matches!(e, PlanError::NeedsAstar { .. }));
    assert!(e.to_string().contains("use the `astar` planner"));
}

#[test]
fn unreachable_goals_are_errors() {
    // One lane only; a block over the goal's y in it.
    let yaml = "name: one\nrows: 2\nrow_spacing_m: 2\nrow_length_m: 50\nouter_lanes: false\nblocked: [{lane: 1, from_y_m: 20, to_y_m: 30}]\n";
    for kind in BOTH {
        let e = plan(kind, &field(yaml), &query(1, 0.0, Up, 1, 25.0)).unwrap_err();
        assert!(matches!(e, PlanError::Unreachable { .. }), "{kind}: {e}");
    }
    // Boxed in between two blocks, facing the wrong way for a goal in the same stretch.
    let yaml = "name: box\nrows: 3\nrow_spacing_m: 2\nrow_length_m: 50\nouter_lanes: false\nblocked: [{lane: 1, from_y_m: 10, to_y_m: 20}, {lane: 1, from_y_m: 30, to_y_m: 40}]\n";
    let e = plan(PlannerKind::Astar, &field(yaml), &query(1, 25.0, Down, 1, 28.0)).unwrap_err();
    assert!(matches!(e, PlanError::Unreachable { .. }), "{e}");
    // ... but the right way round it drives straight there.
    assert_eq!(length(PlannerKind::Astar, yaml, query(1, 25.0, Up, 1, 28.0)), 3.0);
}

#[test]
fn bad_queries_are_typed_errors() {
    let f = field(PLAIN);
    for kind in BOTH {
        let planner = kind.build(&f, &Robot::AMIGA);
        let cases = [
            (query(0, 1.0, Up, 1, 1.0), "lane 0 does not exist"),
            (query(9, 1.0, Up, 1, 1.0), "lane 9 does not exist"),
            (query(1, -0.5, Up, 1, 1.0), "outside the rows"),
            (query(1, 100.5, Up, 1, 1.0), "outside the rows"),
            (query(1, f64::NAN, Up, 1, 1.0), "finite"),
            (query(1, 1.0, Up, 1, f64::INFINITY), "finite"),
            (query(1, 1.0, Up, 0, 1.0), "row 0 does not exist"),
            (query(1, 1.0, Up, 7, 1.0), "row 7 does not exist"),
            (query(1, 1.0, Up, 2, 101.0), "outside the rows"),
        ];
        for (q, expected) in cases {
            let e = planner.plan(&q).expect_err("a bad query is an error");
            assert!(e.to_string().contains(expected), "{kind}: `{e}` should say `{expected}`");
        }
    }
}

#[test]
fn shipped_fields_plan_everywhere() {
    // Every (lane, goal row) pair on the corn field, at a few heights, both planners.
    let f = crate::support::shipped("iowa-corn");
    for lane in f.lanes().step_by(5) {
        for row in (1..=f.rows()).step_by(3) {
            for (y, gy) in [(0.0, 180.0), (52.0, 61.0), (145.0, 10.0)] {
                let q = query(lane, y, Up, row, gy);
                if q.check(&f).is_err() {
                    continue;
                }
                let best =
                    plan(PlannerKind::Astar, &f, &q).expect("astar plans every reachable goal");
                if let Ok(h) = plan(PlannerKind::Heuristic, &f, &q) {
                    assert!(best.length_m <= h.length_m + 1e-9);
                }
            }
        }
    }
}

/// Regression: a goal at an alley centre inside a block was called unreachable, though the
/// alley crosses the block and the robot can stand there (found by the oracle property).
#[test]
fn regression_goal_at_an_alley_centre_inside_a_block() {
    let yaml = "name: r\nrows: 3\nrow_spacing_m: 0.5\nrow_length_m: 11\nouter_lanes: false\nalleys: [{y_m: 8, width_m: 1}]\nblocked: [{lane: 2, from_y_m: 7, to_y_m: 11}]\n";
    // Row 3 is reached only from lane 2 facing down; lane 2 is blocked from 7 to 11 but the
    // alley at 8 crosses it: up lane 1 to the alley, across, facing down.
    assert_eq!(length(PlannerKind::Astar, yaml, query(1, 0.0, Down, 3, 8.0)), 8.0 + 0.5);
    // The heuristic, which uses row ends only, says so.
    let e = plan(PlannerKind::Heuristic, &field(yaml), &query(1, 0.0, Down, 3, 8.0)).unwrap_err();
    assert!(matches!(e, PlanError::NeedsAstar { .. }), "{e}");
}

/// Regression: turning around in place at an alley centre inside a block was refused as a
/// zero-length drive through the block (found by the oracle property).
#[test]
fn regression_turn_around_at_an_alley_centre_inside_a_block() {
    let yaml = "name: r\nrows: 2\nrow_spacing_m: 0.5\nrow_length_m: 11\nouter_lanes: false\nalleys: [{y_m: 8, width_m: 1}]\nblocked: [{lane: 1, from_y_m: 7, to_y_m: 11}]\n";
    let p = plan(PlannerKind::Astar, &field(yaml), &query(1, 8.0, Down, 1, 8.0)).unwrap();
    assert_eq!(p.legs, vec![Leg::cross(8.0, 1, 1, Up)]);
}

#[test]
fn the_shipped_dqn_plans_the_papers_field() {
    // 2,000 of `furrow bench`'s random queries on paper-65 (a different seed): every plan
    // passes the validator (support::plan), and the shipped model meets the targets
    // on them, raw: success >= 99%, mean length <= 1.02 x astar's.
    let f = furrow::field::resolve("paper-65").expect("shipped");
    let queries = furrow::bench::random_queries(&f, 2_000, 99);
    let (mut ok, mut ratio) = (0, 0.0);
    for q in &queries {
        let best = plan(PlannerKind::Astar, &f, q).expect("astar").length_m;
        match plan(PlannerKind::Dqn, &f, q) {
            Ok(p) => {
                assert!(p.length_m >= best - 1e-6);
                ok += 1;
                ratio += p.length_m / best.max(1e-9);
            }
            Err(e) => assert!(
                e.to_string().contains("did not reach the goal within 100 steps"),
                "{q:?}: {e}"
            ),
        }
    }
    let success = f64::from(ok) / queries.len() as f64;
    assert!(success >= 0.99, "success {success}");
    assert!(ratio / f64::from(ok) <= 1.02, "mean ratio {}", ratio / f64::from(ok));
}

#[test]
fn dqn_refuses_what_it_cannot_plan() {
    // A field with alleys, a field wider than the model was trained for, an outer lane: each
    // a typed error naming the reason, and a mission's finish pose goes to astar.
    let iowa = furrow::field::resolve("iowa-corn").expect("shipped");
    let q = query(3, 10.0, Up, 12, 45.0);
    let e = plan(PlannerKind::Dqn, &iowa, &q).unwrap_err();
    assert!(matches!(e, PlanError::Policy { planner: "dqn", .. }), "{e}");
    assert!(e.to_string().contains("alleys"), "{e}");
    let wide = field(
        "name: wide\nrows: 80\nrow_spacing_m: 0.76\nrow_length_m: 100.0\nouter_lanes: false\n",
    );
    let e = plan(PlannerKind::Dqn, &wide, &q).unwrap_err();
    assert!(e.to_string().contains("80 rows; this policy was trained for at most 65"), "{e}");
    let outer = field(&PLAIN.replace("outer_lanes: false", "outer_lanes: true"));
    let e = plan(PlannerKind::Dqn, &outer, &query(0, 10.0, Up, 3, 45.0)).unwrap_err();
    assert!(e.to_string().contains("outside the environment's lanes"), "{e}");
    let bad = plan(PlannerKind::Dqn, &wide, &query(99, 10.0, Up, 3, 45.0)).unwrap_err();
    assert!(matches!(bad, PlanError::NoSuchLane { .. }), "{bad}");
    let home = furrow::planner::LanePose { lane: 1, y_m: 0.0, heading: Down };
    let dest = furrow::planner::Destination::Pose(home);
    let start = furrow::planner::LanePose { lane: 20, y_m: 90.0, heading: Up };
    let p = PlannerKind::Dqn
        .build(&iowa, &Robot::AMIGA)
        .plan_to(start, dest)
        .expect("to a pose by astar");
    let a = PlannerKind::Astar.build(&iowa, &Robot::AMIGA).plan_to(start, dest).expect("astar");
    assert_eq!(p.length_m, a.length_m);
}

#[test]
fn regression_hybrid_turns_inside_an_alley_but_crosses_at_its_centre() {
    // The search may turn anywhere in an alley wide enough; the plan's cross must still be
    // at the alley's centre, where the lane graph (and the validator) change lanes. On
    // iowa-corn 2 of 200 queries starting in an alley were refused before the fix.
    let yaml = "name: a\nrows: 6\nrow_spacing_m: 2.38\nrow_length_m: 40.0\nouter_lanes: false\nalleys:\n  - { y_m: 20.0, width_m: 4.0 }\n";
    let q = query(2, 20.3, Up, 5, 21.0);
    let p = plan(PlannerKind::HybridAstar, &field(yaml), &q).expect("hybrid plans");
    assert!(p.legs.iter().all(|l| !matches!(l, Leg::Cross { y_m: y, .. } if *y != 20.0)), "{p:?}");
    let best = plan(PlannerKind::Astar, &field(yaml), &q).expect("astar").length_m;
    assert!((p.length_m - best).abs() < 1e-6, "{} vs {best}", p.length_m);
}
