//! The search's unit tests: arcs' geometry, plans against the lane graph's optimum and the
//! exact pose check, the naive search's node count, and the errors.

use std::f64::consts::TAU;

use super::moves::advance;
use super::*;
use crate::planner::Goal;
use crate::robot::Robot;

fn sample(row: u32, y_m: f64) -> Destination {
    Destination::Sample(Goal { row, y_m })
}

fn setup(yaml: &str, resolution_m: f64) -> (Field, Grid, Footprint) {
    let field = Field::from_yaml_str(yaml, "t").expect("valid");
    let robot = Robot::AMIGA;
    let grid = Grid::of(&field, &robot, resolution_m).expect("grid");
    let footprint = Footprint::new(&robot, resolution_m, super::super::footprint::HEADING_BINS);
    (field, grid, footprint)
}

/// 8 rows 2.38 m apart (the paper's spacing), 30 m long, no outer lanes.
const SMALL: &str =
    "name: s\nrows: 8\nrow_spacing_m: 2.38\nrow_length_m: 30.0\nouter_lanes: false\n";

#[test]
fn arcs_turn_by_their_angle_and_keep_their_length() {
    let p = FieldPose { x_m: 1.0, y_m: 2.0, yaw_rad: 0.0 };
    let q = advance(p, 1.0, FRAC_PI_2);
    // A quarter circle of radius 2/pi.
    let r = 2.0 / std::f64::consts::PI;
    assert!((q.x_m - (1.0 + r)).abs() < 1e-12 && (q.y_m - (2.0 + r)).abs() < 1e-12);
    assert!((q.yaw_rad - FRAC_PI_2).abs() < 1e-12);
    let back = advance(p, -0.5, 0.0);
    assert!((back.x_m - 0.5).abs() < 1e-12 && back.y_m == 2.0);
}

#[test]
fn straight_along_a_lane_is_the_lane_graphs_length() {
    let (field, grid, footprint) = setup(SMALL, 0.05);
    let astar = Astar::new(&field, &Robot::AMIGA);
    let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
    // Lane 3 facing up, goal row 3 at 20 m: drive straight up 15 m.
    let found = search
        .run(LanePose { lane: 3, y_m: 5.0, heading: Heading::Up }, sample(3, 20.0))
        .expect("found");
    assert!((found.driven_m - 15.0).abs() < 1e-9, "{}", found.driven_m);
    assert!(found.expanded < 10, "{}", found.expanded);
}

#[test]
fn a_lane_change_goes_over_the_headland_and_every_pose_is_clear() {
    let (field, grid, footprint) = setup(SMALL, 0.05);
    let robot = Robot::AMIGA;
    let astar = Astar::new(&field, &Robot::AMIGA);
    let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
    let start = LanePose { lane: 2, y_m: 4.0, heading: Heading::Up };
    let goal = Goal { row: 6, y_m: 6.0 };
    let found = search.run(start, Destination::Sample(goal)).expect("found");
    let optimum = crate::planner::PlannerKind::Astar
        .build(&field, &Robot::AMIGA)
        .plan_to(start, Destination::Sample(goal))
        .expect("astar")
        .length_m;
    // Out of the rows at the bottom (4 m plus the turning margin, twice), across, in.
    assert!(found.driven_m >= optimum - 1e-9, "{} < {optimum}", found.driven_m);
    assert!(found.driven_m <= optimum + 4.0 * 2.0 + 2.0, "{} vs {optimum}", found.driven_m);
    for p in &found.poses {
        let exact = crate::robot::clearance::check(&field, &robot, *p);
        assert_eq!(exact.violated_row, None, "{p:?}");
    }
    let last = found.poses.last().expect("poses");
    assert!((last.y_m - 6.0).abs() < 0.06);
}

#[test]
fn the_naive_search_finds_the_same_kind_of_path_with_far_more_nodes() {
    // Lanes 2.5 m apart, so that the naive search's half-metre steps reach their centres.
    let yaml = "name: s\nrows: 4\nrow_spacing_m: 2.5\nrow_length_m: 8.0\nouter_lanes: false\nheadland_m: 4.0\n";
    let (field, grid, footprint) = setup(yaml, 0.1);
    let start = LanePose { lane: 1, y_m: 3.0, heading: Heading::Up };
    let goal = Goal { row: 3, y_m: 4.0 };
    let astar = Astar::new(&field, &Robot::AMIGA);
    let guided = Search::new(&field, &grid, &footprint, &astar, Options::default());
    let naive = Options { guided: false, max_nodes: 400_000, ..Options::default() };
    let naive = Search::new(&field, &grid, &footprint, &astar, naive);
    let a = guided.run(start, Destination::Sample(goal)).expect("guided");
    let b = naive.run(start, Destination::Sample(goal)).expect("naive");
    assert!(b.expanded > a.expanded, "{} vs {}", b.expanded, a.expanded);
}

#[test]
fn plans_on_a_small_field_are_astars_and_every_pose_passes_the_exact_check() {
    use rand::{Rng, SeedableRng};
    let (field, grid, footprint) = setup(SMALL, 0.05);
    let robot = Robot::AMIGA;
    let astar = Astar::new(&field, &Robot::AMIGA);
    let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
    let astar = crate::planner::PlannerKind::Astar.build(&field, &Robot::AMIGA);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..40 {
        let heading = if rng.random_bool(0.5) { Heading::Up } else { Heading::Down };
        let start =
            LanePose { lane: rng.random_range(1..=7), y_m: rng.random_range(0.0..30.0), heading };
        let goal = Goal { row: rng.random_range(1..=8), y_m: rng.random_range(0.0..30.0) };
        let found = search.run(start, Destination::Sample(goal)).expect("found");
        let poses = super::super::poses::densify(&found.poses, 0.05, TAU / 72.0);
        super::super::poses::check(&field, &robot, &poses, 1e-6)
            .unwrap_or_else(|e| panic!("{start:?} -> {goal:?}: {e}"));
        let plan =
            super::super::poses::project(&field, start, &found.poses, goal.y_m, |_, _, _| false);
        let dest = Destination::Sample(goal);
        let length_m = crate::planner::validate_to(&field, &Robot::AMIGA, start, dest, &plan)
            .unwrap_or_else(|v| panic!("{start:?} -> {goal:?}: {v}\n{plan:?}"));
        let best_m = astar.plan_to(start, dest).expect("astar").length_m;
        assert!((length_m - best_m).abs() < 1e-6, "{start:?} -> {goal:?}: {length_m} vs {best_m}");
    }
}

#[test]
fn an_unclear_start_and_a_tiny_budget_are_errors() {
    let (field, grid, footprint) = setup(SMALL, 0.05);
    let tiny = Options { max_nodes: 3, guided: false, ..Options::default() };
    let astar = Astar::new(&field, &Robot::AMIGA);
    let search = Search::new(&field, &grid, &footprint, &astar, tiny);
    let start = LanePose { lane: 2, y_m: 4.0, heading: Heading::Up };
    let goal = sample(6, 6.0);
    assert_eq!(search.run(start, goal), Err(SearchError::Budget { nodes: 3 }));
    // A goal inside a blocked stretch of both its lanes.
    let yaml = format!(
        "{SMALL}blocked:\n  - {{ lane: 5, from_y_m: 2.0, to_y_m: 9.0 }}\n  - {{ lane: 6, from_y_m: 2.0, to_y_m: 9.0 }}\n"
    );
    let (field, grid, footprint) = setup(&yaml, 0.05);
    let astar = Astar::new(&field, &Robot::AMIGA);
    let search = Search::new(&field, &grid, &footprint, &astar, Options::default());
    assert_eq!(search.run(start, goal), Err(SearchError::GoalNotClear));
    let inside = LanePose { lane: 5, y_m: 5.0, heading: Heading::Up };
    assert_eq!(search.run(inside, goal), Err(SearchError::StartNotClear));
}
