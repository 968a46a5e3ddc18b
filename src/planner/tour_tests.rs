use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::field::Field;
use crate::planner::{Destination, Heading, PlannerKind};

/// A matrix of random costs: `sizes[g]` states in group g, with a finish or not.
fn random(sizes: &[usize], finish: bool, seed: u64) -> Matrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pose = LanePose { lane: 1, y_m: 0.0, heading: Heading::Up };
    let mut states = vec![pose];
    let mut group_of = vec![usize::MAX];
    let mut nodes_of = Vec::new();
    for (g, &k) in sizes.iter().enumerate() {
        nodes_of.push((states.len()..states.len() + k).collect());
        for _ in 0..k {
            states.push(pose);
            group_of.push(g);
        }
    }
    let n = states.len();
    let cost = (0..n * n).map(|_| rng.random_range(1.0..100.0)).collect();
    let to_finish =
        (0..n).map(|_| if finish { rng.random_range(1.0..100.0) } else { 0.0 }).collect();
    Matrix { states, group_of, nodes_of, cost, to_finish, order: Precedence::default() }
}

/// `m` keeping `sequences`.
fn keeping(mut m: Matrix, sequences: &[TourSequence]) -> Matrix {
    let visited = |g: usize| !m.nodes_of[g].is_empty();
    m.order = Precedence::new(m.groups(), sequences, &visited);
    m
}

/// Random sequences over `groups` groups: up to three, one of them maybe first, each group
/// in one at most.
fn random_sequences(groups: usize, seed: u64) -> Vec<TourSequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut free: Vec<usize> = (0..groups).collect();
    let mut sequences = Vec::new();
    for s in 0..rng.random_range(1..=3) {
        let len = rng.random_range(1..=free.len().clamp(1, 4));
        let mut groups = Vec::new();
        for _ in 0..len.min(free.len()) {
            groups.push(free.remove(rng.random_range(0..free.len())));
        }
        sequences.push(TourSequence { groups, first: s == 0 && rng.random_bool(0.5) });
    }
    sequences
}

/// Every order of the groups that keeps the order's constraints and every choice of states.
fn brute_force(m: &Matrix) -> f64 {
    fn go(m: &Matrix, left: &mut Vec<usize>, tour: &mut Vec<usize>, best: &mut f64) {
        if left.is_empty() {
            let groups: Vec<usize> = tour.iter().map(|&n| m.group_of[n]).collect();
            if m.order.kept_by(&groups) {
                *best = best.min(m.tour_cost(tour));
            }
            return;
        }
        for i in 0..left.len() {
            let g = left.remove(i);
            for &node in &m.nodes_of[g].clone() {
                tour.push(node);
                go(m, left, tour, best);
                tour.pop();
            }
            left.insert(i, g);
        }
    }
    let mut left: Vec<usize> = (0..m.groups()).filter(|&g| !m.nodes_of[g].is_empty()).collect();
    let mut best = f64::INFINITY;
    go(m, &mut left, &mut Vec::new(), &mut best);
    best
}

fn never() -> bool {
    false
}

#[test]
fn the_exact_tour_is_the_brute_force_optimum() {
    for seed in 0..40 {
        let sizes: Vec<usize> =
            (0..1 + seed as usize % 6).map(|g| 1 + (g + seed as usize) % 2).collect();
        let m = random(&sizes, seed % 2 == 0, seed);
        let tour = solve(&m, &TourOptions::default(), &never);
        assert!(tour.proven_optimal);
        let best = brute_force(&m);
        assert!((tour.cost - best).abs() < 1e-9, "seed {seed}: {} vs {best}", tour.cost);
        let mut groups: Vec<usize> = tour.visits.iter().map(|v| v.group).collect();
        groups.sort_unstable();
        assert_eq!(groups, (0..sizes.len()).collect::<Vec<_>>(), "every sample once");
    }
}

#[test]
fn the_local_search_is_deterministic_visits_every_sample_once_and_beats_greedy() {
    for seed in 0..6 {
        let sizes = vec![2; 40];
        let m = random(&sizes, true, 100 + seed);
        let options = TourOptions { seed: 7, rounds: 50 };
        let a = solve(&m, &options, &never);
        let b = solve(&m, &options, &never);
        assert_eq!(a, b, "the same problem and seed, the same tour");
        assert!(!a.proven_optimal && !a.stopped && a.rounds == 50);
        let mut groups: Vec<usize> = a.visits.iter().map(|v| v.group).collect();
        groups.sort_unstable();
        assert_eq!(groups, (0..40).collect::<Vec<_>>());
        let greedy = m.tour_cost(&search::greedy(&m));
        assert!(a.cost < greedy, "{} vs greedy {greedy}", a.cost);
    }
}

/// A field's matrix for `n` samples at random (seeded) on `field`, from lane 1's bottom, home
/// again at the end.
fn on_field(field: &Field, n: usize, seed: u64) -> Matrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let groups: Vec<Vec<LanePose>> = (0..n)
        .map(|_| {
            let row = rng.random_range(1..=field.rows());
            let y_m = (rng.random_range(0.0..field.row_length_m()) * 10.0).round() / 10.0;
            crate::planner::Goal { row, y_m }
                .arm_lanes(field)
                .map(|(lane, heading)| LanePose { lane, y_m, heading })
                .collect()
        })
        .collect();
    let start = LanePose { lane: *field.lanes().start(), y_m: 0.0, heading: Heading::Up };
    let problem = TourProblem { start, groups, finish: Some(start), sequences: Vec::new() };
    Matrix::build(field, &Robot::AMIGA, Cost::Time, &problem)
}

#[test]
fn the_local_search_finds_the_optimum_of_small_tours_on_fields() {
    // Ten samples on the paper's field and on iowa-corn: the search alone (not the exact
    // solver) against the exact optimum.
    let mut found = 0;
    for (seed, name) in (0..20).zip(["paper-65", "iowa-corn"].into_iter().cycle()) {
        let field = crate::field::resolve(name).expect("shipped");
        let m = on_field(&field, 10, 300 + seed);
        let exact = m.tour_cost(&exact(&m));
        let searched = search::search(&m, &TourOptions { seed: 1, rounds: 100 }, &never);
        let cost = m.tour_cost(&searched.nodes);
        assert!(cost >= exact - 1e-9);
        // Within 2 % always, and exact most times.
        assert!(cost <= exact * 1.02, "seed {seed} on {name}: {cost} vs {exact}");
        if cost <= exact + 1e-9 {
            found += 1;
        }
    }
    // 16 of 20 on the matrix of the old estimate (lateral metres and a fixed turn time); 14
    // on the time model's, whose fixed costs per drive and turn leave more near-ties.
    assert!(found >= 14, "the search found the optimum of {found} of 20");
}

#[test]
fn a_stop_ends_the_search_and_the_tour_says_so() {
    let m = random(&[2; 30], false, 5);
    let tour = solve(&m, &TourOptions { seed: 1, rounds: 1000 }, &|| true);
    assert!(tour.stopped && tour.rounds == 0 && tour.visits.len() == 30);
}

#[test]
fn a_group_without_states_is_left_out() {
    let m = random(&[2, 0, 1], true, 9);
    let tour = solve(&m, &TourOptions::default(), &never);
    let groups: Vec<usize> = tour.visits.iter().map(|v| v.group).collect();
    assert_eq!(groups.len(), 2);
    assert!(!groups.contains(&1));
}

#[test]
fn the_matrix_is_the_fastest_planners_time_between_states() {
    let field = crate::field::resolve("demo-8").expect("shipped");
    let robot = Robot::AMIGA;
    let start = LanePose { lane: 1, y_m: 0.0, heading: Heading::Up };
    let goals = [(3, 12.0), (6, 27.5), (4, 5.0), (5, 5.0), (2, 22.0)];
    let groups: Vec<Vec<LanePose>> = goals
        .iter()
        .map(|&(row, y_m)| {
            crate::planner::Goal { row, y_m }
                .arm_lanes(&field)
                .map(|(lane, heading)| LanePose { lane, y_m, heading })
                .collect()
        })
        .collect();
    let problem = TourProblem { start, groups, finish: Some(start), sequences: Vec::new() };
    let m = Matrix::build(&field, &robot, Cost::Time, &problem);
    let planner = PlannerKind::Astar.build_for(&field, &robot, Cost::Time);
    let model = crate::timing::TimeModel::of(&robot);
    for a in 0..m.nodes() {
        for b in 1..m.nodes() {
            if a == b {
                continue;
            }
            let plan = planner.plan_to(m.states[a], Destination::Pose(m.states[b]));
            match plan {
                Ok(p) => {
                    let plan_s = p.time_s(&model, &field, m.states[a].heading);
                    assert!((plan_s - m.c(a, b)).abs() < 1e-9, "{plan_s} vs {}", m.c(a, b));
                }
                Err(_) => assert_eq!(m.c(a, b), NO_WAY),
            }
        }
        let home = planner.plan_to(m.states[a], Destination::Pose(start)).expect("home");
        let home_s = home.time_s(&model, &field, m.states[a].heading);
        assert!((home_s - m.to_finish[a]).abs() < 1e-9, "{home_s} vs {}", m.to_finish[a]);
    }
    // In length, the metres of the shortest plans.
    let m = Matrix::build(&field, &robot, Cost::Length, &problem);
    let shortest = PlannerKind::Astar.build(&field, &robot);
    for b in 1..m.nodes() {
        let p = shortest.plan_to(start, Destination::Pose(m.states[b])).expect("reachable");
        assert!((p.length_m - m.c(0, b)).abs() < 1e-9, "{} vs {}", p.length_m, m.c(0, b));
    }
    let tour = solve(&m, &TourOptions::default(), &never);
    assert!(tour.proven_optimal && tour.feasible() && tour.visits.len() == 5);
}

/// The groups of a tour, in its order.
fn groups_of(m: &Matrix, tour: &Tour) -> Vec<usize> {
    tour.nodes.iter().map(|&n| m.group_of[n]).collect()
}

#[test]
fn the_exact_tour_keeping_sequences_is_the_brute_force_optimum() {
    for seed in 0..40 {
        let sizes: Vec<usize> =
            (0..2 + seed as usize % 6).map(|g| 1 + (g + seed as usize) % 2).collect();
        let sequences = random_sequences(sizes.len(), seed);
        let m = keeping(random(&sizes, seed % 2 == 0, 50 + seed), &sequences);
        let tour = solve(&m, &TourOptions::default(), &never);
        assert!(tour.proven_optimal);
        assert!(m.order.kept_by(&groups_of(&m, &tour)), "seed {seed}: {:?}", tour.nodes);
        let best = brute_force(&m);
        assert!((tour.cost - best).abs() < 1e-9, "seed {seed}: {} vs {best}", tour.cost);
    }
}

#[test]
fn the_local_search_keeps_sequences_and_the_first_samples() {
    for seed in 0..8 {
        let m = random(&[2; 40], true, 200 + seed);
        let mut sequences = random_sequences(40, seed);
        // A long sequence too, through the whole field.
        let long: Vec<usize> =
            (0..40).filter(|g| !sequences.iter().any(|s| s.groups.contains(g))).take(12).collect();
        sequences.push(TourSequence { groups: long, first: false });
        let m = keeping(m, &sequences);
        let tour = solve(&m, &TourOptions { seed: 1, rounds: 40 }, &never);
        let groups = groups_of(&m, &tour);
        assert!(m.order.kept_by(&groups), "seed {seed}: {groups:?} against {sequences:?}");
        assert_eq!(groups.len(), 40);
        let greedy = search::greedy(&m);
        let greedy_groups: Vec<usize> = greedy.iter().map(|&n| m.group_of[n]).collect();
        assert!(m.order.kept_by(&greedy_groups));
        assert!(tour.cost <= m.tour_cost(&greedy) + 1e-9);
    }
}

#[test]
fn a_sequence_over_a_left_out_group_keeps_the_others_in_order() {
    // Group 1 has no states: the sequence 2, 1, 0 still puts 2 before 0.
    let m = keeping(
        random(&[2, 0, 1, 2], true, 4),
        &[TourSequence { groups: vec![2, 1, 0], first: true }],
    );
    let tour = solve(&m, &TourOptions::default(), &never);
    let groups = groups_of(&m, &tour);
    assert_eq!(&groups[..2], &[2, 0], "{groups:?}");
}

#[test]
fn a_tour_leaves_out_an_unreachable_first_sample_and_visits_the_rest() {
    // Group 0 no way reaches (its states cleared, as Matrix::build clears them): the exact
    // solver starts from the others only (it indexed past its table before).
    let mut m = random(&[1, 1], false, 3);
    m.nodes_of[0].clear();
    let visited = |g: usize| !m.nodes_of[g].is_empty();
    m.order = Precedence::new(m.groups(), &[], &visited);
    let tour = solve(&m, &TourOptions::default(), &never);
    assert!(tour.proven_optimal);
    assert_eq!(tour.visits.iter().map(|v| v.group).collect::<Vec<_>>(), vec![1]);
}
