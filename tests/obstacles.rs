//! Headland obstacles: the lane-graph planners see the row switches they obstruct and plan
//! another way or refuse; hybrid-astar drives around them, and its plan, replayed by the
//! validator pose by pose, the exact footprint check and the simulator, never touches one.

use furrow::field::Field;
use furrow::planner::hybrid::{Hybrid, poses};
use furrow::planner::{Corner, Heading::*, Leg, Plan, PlanError, PlannerKind, validate};
use furrow::robot::Robot;

use crate::support::{Recording, field, plan, query, shipped};

/// The yard with a stack of bales on the top headland as well, behind the same lanes as the
/// trailer: no row switch of the lane graph gets past either.
fn walled() -> Field {
    let text = std::fs::read_to_string(format!("{}/fields/yard-12.yaml", crate::support::ROOT))
        .expect("shipped");
    field(&format!("{text}  - {{ name: bales, x_m: [3.6, 5.9], y_m: [41.2, 44.5] }}\n"))
}

#[test]
fn the_lane_graph_switches_elsewhere_and_hybrid_astar_goes_around() {
    let yard = shipped("yard-12");
    // From lane 3 at 10 m facing down to row 11 at 5 m: the plain switch at the bottom row
    // end (10 + 7 lanes x 0.76 + 5 = 20.32 m) runs into the trailer.
    let q = query(3, 10.0, Down, 11, 5.0);
    let open = yard.without_obstacles();
    assert!((plan(PlannerKind::Astar, &open, &q).expect("plans").length_m - 20.32).abs() < 1e-9);
    // So the lane graph goes over the top row end: 30 + 5.32 + 35.
    for kind in [PlannerKind::Heuristic, PlannerKind::Astar] {
        let p = plan(kind, &yard, &q).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert!((p.length_m - 70.32).abs() < 1e-9, "{kind}: {}", p.length_m);
        assert!(p.legs.iter().all(|l| !matches!(l, Leg::Cross { y_m: y, .. } if *y == 0.0)));
    }
    // Hybrid A* goes around the trailer at the bottom: one cross with its corners, beyond
    // the trailer's far side (y -4.5) by more than half the robot's width.
    let p = plan(PlannerKind::HybridAstar, &yard, &q).expect("hybrid plans around");
    let Some(Leg::Cross { y_m: y, from_lane: 3, to_lane: 10, via, .. }) =
        p.legs.iter().find(|l| matches!(l, Leg::Cross { .. }))
    else {
        panic!("one cross from lane 3 to lane 10: {p:?}");
    };
    assert_eq!(*y, 0.0);
    assert!(via.len() >= 2 && via.iter().any(|c| c.y_m < -4.5 - 0.825), "{via:?}");
    assert!(p.length_m < 40.0, "around the trailer is shorter than over the top: {}", p.length_m);
    // Every pose of the search's path is clear by the exact geometry.
    let h = Hybrid::new(&yard, &Robot::AMIGA);
    let (found, _) = h.plan_found(q.start, q.destination()).expect("plans");
    let dense = poses::densify(&found.poses, 0.02, 1f64.to_radians());
    assert_eq!(poses::check(&yard, &Robot::AMIGA, &dense, 1e-6), Ok(()));
}

#[test]
fn where_every_lane_graph_route_is_obstructed_the_errors_say_so() {
    let f = walled();
    let q = query(3, 10.0, Down, 11, 5.0);
    match plan(PlannerKind::Heuristic, &f, &q) {
        Err(PlanError::NeedsAstar { why }) => {
            assert!(why.contains("trailer") && why.contains("bales"), "{why}")
        }
        other => panic!("the heuristic should refuse: {other:?}"),
    }
    match plan(PlannerKind::Astar, &f, &q) {
        Err(PlanError::Unreachable { why, .. }) => {
            assert!(why.contains("hybrid-astar") && why.contains("trailer"), "{why}")
        }
        other => panic!("astar should find no route: {other:?}"),
    }
    let p = plan(PlannerKind::HybridAstar, &f, &q).expect("hybrid-astar goes around");
    assert!(p.legs.iter().any(|l| matches!(l, Leg::Cross { via, .. } if !via.is_empty())));
    // The DQN planners know no obstacles: they refuse the field.
    assert!(PlannerKind::Dqn.unfit(&f, &Robot::AMIGA).is_some_and(|why| why.contains("obstacles")));
}

#[test]
fn the_validator_refuses_a_switch_through_an_obstacle() {
    let yard = shipped("yard-12");
    let q = query(3, 10.0, Down, 11, 5.0);
    let x = |lane: u32| yard.lane_x_m(lane);
    let plain = Plan {
        length_m: 10.0 + 7.0 * 0.76 + 5.0,
        legs: vec![
            Leg::Drive { lane: 3, from_y_m: 10.0, to_y_m: 0.0, heading: Down },
            Leg::cross(0.0, 3, 10, Down),
            Leg::Drive { lane: 10, from_y_m: 0.0, to_y_m: 5.0, heading: Down },
        ],
    };
    let e = validate(&yard, &Robot::AMIGA, &q, &plain).expect_err("through the trailer");
    assert!(e.to_string().contains("obstacle `trailer`"), "{e}");
    // Its own way, by corners: straight under the trailer is fine, through it is not.
    let around = |depth: f64| {
        let via = vec![
            Corner { x_m: x(3), y_m: -depth, yaw_deg: 0.0 },
            Corner { x_m: x(10), y_m: -depth, yaw_deg: -90.0 },
        ];
        let cross = Leg::Cross { y_m: 0.0, from_lane: 3, to_lane: 10, heading: Down, via };
        let length_m = 10.0 + depth + 7.0 * 0.76 + depth + 5.0;
        Plan { length_m, legs: vec![plain.legs[0].clone(), cross, plain.legs[2].clone()] }
    };
    let length =
        validate(&yard, &Robot::AMIGA, &q, &around(6.0)).expect("6 m down clears the trailer");
    assert!((length - (10.0 + 12.0 + 5.32 + 5.0)).abs() < 1e-9);
    let e = validate(&yard, &Robot::AMIGA, &q, &around(3.0)).expect_err("3 m down is inside it");
    assert!(e.to_string().contains("trailer"), "{e}");
    // A corner off its lane, or a last corner facing the wrong way, is refused too.
    let mut bad = around(6.0);
    if let Leg::Cross { via, .. } = &mut bad.legs[1] {
        via[1].yaw_deg = 90.0;
    }
    assert!(
        validate(&yard, &Robot::AMIGA, &q, &bad)
            .expect_err("faces up")
            .to_string()
            .contains("does not face")
    );
}

#[test]
fn the_simulator_drives_the_corners_and_stops_at_an_obstacle() {
    use furrow::program::{self, Outcome, Phase};
    use furrow::sim::{self, Noise, SimConfig, SimVehicle};
    let m = furrow::mission::check_file(std::path::Path::new("missions/yard-12.mission"))
        .mission
        .expect("clean");
    let p = program::compile(&m);
    let corners: usize = p
        .steps
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        })
        .flat_map(|t| &t.phases)
        .map(|p| match p {
            Phase::SwitchLane { via, .. } => via.len(),
            _ => 0,
        })
        .sum();
    assert!(corners >= 2, "the program switches around the trailer");
    let config = SimConfig::default();
    let run = |m: &furrow::mission::Mission, p: &program::Program| {
        let mut v = SimVehicle::at_start(m, Noise::default(), 1);
        sim::run(m, p, &config, &mut v, |_| {})
    };
    let report = run(&m, &p);
    assert!(report.failures.is_empty(), "{:#?}", report.failures);
    // The same mission planned as if the headland were empty, driven on the real one: the
    // plain switch runs into the trailer, and the run says so.
    let open = furrow::mission::Mission {
        field: m.field.without_obstacles(),
        planner: PlannerKind::Astar,
        ..m.clone()
    };
    let report = run(&m, &program::compile(&open));
    let said = format!("{:?}", report.failures);
    assert!(said.contains("headland obstacle `trailer`"), "{said}");
}

use proptest::prelude::*;

/// A small corn field with one rectangular obstacle on a headland, anywhere from touching the
/// row end to the headland's far side, and maybe a 3 m cross-alley and a blocked stretch.
fn yards() -> impl Strategy<Value = Field> {
    let obstacle = (any::<bool>(), 0.0f64..1.0, 0.3f64..3.0, 0.0f64..4.0, 0.3f64..3.0);
    let extras = (any::<bool>(), proptest::option::of((0.0f64..1.0, 0.0f64..1.0, 1.0f64..8.0)));
    (6u32..12, 15u32..40, obstacle, extras).prop_filter_map(
        "valid field",
        |(rows, length, (top, x, width, gap, depth), (alley, block))| {
            let length = f64::from(length);
            let x0 = x * f64::from(rows) * 0.76;
            let (y0, y1) =
                if top { (length + gap, length + gap + depth) } else { (-gap - depth, -gap) };
            let mut yaml = format!(
                "name: y\nrows: {rows}\nrow_spacing_m: 0.76\nrow_length_m: {length}\nheadland_m: 8.0\nobstacles:\n  - {{ x_m: [{x0}, {}], y_m: [{y0}, {y1}] }}\n",
                x0 + width
            );
            if alley {
                yaml.push_str(&format!("alleys: [{{ y_m: {}, width_m: 3.0 }}]\n", length / 2.0));
            }
            if let Some((lane, from, len)) = block {
                let lane = (lane * f64::from(rows + 1)) as u32;
                let from = from * (length - len).max(0.0);
                yaml.push_str(&format!(
                    "blocked: [{{ lane: {lane}, from_y_m: {from}, to_y_m: {} }}]\n",
                    (from + len).min(length)
                ));
            }
            Field::from_yaml_str(&yaml, "yard").ok()
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Whatever the obstacle (and alley and block), a hybrid-astar plan is valid, its every pose clear by the exact
    /// geometry, and it plans wherever the lane graph does.
    #[test]
    fn hybrid_plans_are_valid_clear_and_as_complete_as_the_lane_graph(
        f in yards(), s in (0.0f64..1.0, 0.0f64..1.0, any::<bool>()), g in (0.0f64..1.0, 0.0f64..1.0),
    ) {
        let lanes = f.lane_count();
        let lane = f.lanes().start() + ((s.0 * f64::from(lanes)) as u32).min(lanes - 1);
        let row = 1 + ((g.0 * f64::from(f.rows())) as u32).min(f.rows() - 1);
        let heading = if s.2 { Up } else { Down };
        let q = query(lane, s.1 * f.row_length_m(), heading, row, g.1 * f.row_length_m());
        prop_assume!(q.check(&f).is_ok());
        // Hybrid A* sees obstacles on its 5 cm grid: a start or goal within a cell of where
        // the lane graph ends a lane (the obstacle's reach) is the grid's call, not the lane
        // graph's (a start 4 mm past the reach was a case).
        let cell = furrow::planner::hybrid::grid::DEFAULT_RESOLUTION_M;
        let at_reach = |lane: u32, y: f64| {
            crate::properties::blocks(&f).iter().any(|&(l, a, b)| {
                l == lane && ((y - a).abs() < cell || (y - b).abs() < cell)
            })
        };
        prop_assume!(!at_reach(q.start.lane, q.start.y_m));
        prop_assume!(!q.goal.arm_lanes(&f).any(|(lane, _)| at_reach(lane, q.goal.y_m)));
        let astar = plan(PlannerKind::Astar, &f, &q);
        let robot = Robot::AMIGA;
        match Hybrid::new(&f, &robot).plan_found(q.start, q.destination()) {
            Ok((found, p)) => {
                prop_assert!(validate(&f, &Robot::AMIGA, &q, &p).is_ok(), "{:?}", validate(&f, &Robot::AMIGA, &q, &p));
                let dense = poses::densify(&found.poses, 0.02, 1f64.to_radians());
                prop_assert_eq!(poses::check(&f, &robot, &dense, 1e-6), Ok(()));
            }
            Err(e) => prop_assert!(astar.is_err(), "astar plans it, hybrid-astar says: {e}"),
        }
    }
}

/// Regression: the planners and the validator took the row switch's depth from the
/// controllers' default margin while the runner took it from its own configuration, so a
/// robot set to keep a larger margin was planned through switches it then drove into. Now
/// the margin is the mission's robot setting, and the lane graph, the validator and the
/// runner all read `Robot::switch_depth_m`.
#[test]
fn regression_planner_validator_and_runner_disagreed_on_the_switch_depth() {
    use furrow::program::{self, Outcome};
    use furrow::sim::{self, Noise, SimConfig, SimVehicle};

    let dir = tempfile::tempdir().expect("temp dir");
    // A pallet on the bottom headland 3 to 5 m below the row end, behind lanes 3 to 10:
    // beyond the Amiga's switch (2 x 1.08 + 0.3 = 2.46 m), within one with a 1.5 m margin.
    let yard = std::fs::read_to_string(format!("{}/fields/yard-12.yaml", crate::support::ROOT))
        .expect("shipped");
    let yard = &yard[..yard.find("obstacles:").expect("obstacles")];
    let field_yaml =
        format!("{yard}obstacles:\n  - {{ name: pallet, x_m: [3.6, 5.9], y_m: [-5.0, -3.0] }}\n");
    std::fs::write(dir.path().join("pallet.yaml"), field_yaml).expect("field written");
    let mission = |robot: &str| {
        let text = format!(
            "mission \"deep\" on field \"pallet.yaml\"\ncost length\n{robot}start at lane 3, 10 m, heading down\nsample row 11 at 5 m\n"
        );
        let path = dir.path().join("deep.mission");
        let c = furrow::mission::check(furrow::mission::Source::new(&path, text));
        c.mission.unwrap_or_else(|| panic!("{:#?}", c.diagnostics))
    };
    for (robot, margin_m, planned_m) in [("", 0.3, 20.32), ("robot margin 1.5 m\n", 1.5, 70.32)] {
        let m = mission(robot);
        assert_eq!(m.robot.headland_margin_m, margin_m);
        let depth_m = m.robot.switch_depth_m();
        // Planned: the bottom switch only where it clears the pallet.
        let p = program::compile(&m);
        let Outcome::Planned(trip) = &p.steps[0].outcome else {
            panic!("planned: {:?}", p.steps[0].outcome);
        };
        assert!((trip.length_m - planned_m).abs() < 1e-9, "margin {margin_m}: {}", trip.length_m);
        // Validated with the same depth: the plain bottom switch (lane 3 to lane 10) is
        // refused exactly when the depth reaches the pallet.
        let q = query(3, 10.0, Down, 11, 5.0);
        assert_eq!(validate(&m.field, &m.robot, &q, &trip.plan), Ok(planned_m));
        let bottom = Plan {
            length_m: 20.32,
            legs: vec![
                Leg::Drive { lane: 3, from_y_m: 10.0, to_y_m: 0.0, heading: Down },
                Leg::cross(0.0, 3, 10, Down),
                Leg::Drive { lane: 10, from_y_m: 0.0, to_y_m: 5.0, heading: Down },
            ],
        };
        let refused = validate(&m.field, &m.robot, &q, &bottom).is_err();
        assert_eq!(refused, depth_m > 3.0, "margin {margin_m}, depth {depth_m}");
        // Driven with the same depth: the robot's centre goes the margin and one turn radius
        // beyond the row end, so its turning circle reaches the depth and no farther.
        let config = SimConfig { noise: Noise::default(), seed: 1, ..SimConfig::default() };
        let mut v = Recording::new(SimVehicle::at_start(&m, Noise::default(), 1));
        let report = sim::run(&m, &p, &config, &mut v, |_| {});
        assert!(report.failures.is_empty(), "{:#?}", report.failures);
        // The farthest the robot's centre went beyond either row end.
        let length_m = m.field.row_length_m();
        let beyond_m = v.poses.iter().map(|p| (-p.y_m).max(p.y_m - length_m)).fold(0.0, f64::max);
        let driven_m = beyond_m + m.robot.turn_radius_m();
        assert!((driven_m - depth_m).abs() < 0.05, "drove {driven_m} m deep, planned {depth_m}");
    }
}
