//! One query of each planner on the paper's field (hybrid-astar also around the yard's
//! trailer), astar on a wide field with alleys and blocks, astar's fastest plans (`cost
//! time`: building its time graph, and a query), and one forward pass of the DQN's network. Each iteration checks its result so the work cannot be optimised away.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::bench::{random_queries, scaled_field};
use furrow::field::Field;
use furrow::planner::{Cost, Goal, Heading, LanePose, PlannerKind, Query, Shipped};
use furrow::rl::dqn::Agent;
use furrow::rl::{CropRowEnv, EnvConfig};
use furrow::robot::Robot;

fn paper_field() -> Field {
    Field::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fields/paper-65.yaml"))
        .expect("paper-65 loads")
}

fn one_query(c: &mut Criterion) {
    let field = paper_field();
    // The paper's first query: lane 32 at 78 m facing up, to row 47 at 30 m: 141.32 m.
    let query = Query {
        start: LanePose { lane: 32, y_m: 78.0, heading: Heading::Up },
        goal: Goal { row: 47, y_m: 30.0 },
    };
    // dqn-paper does not reach this goal (its formulation does not learn 65 rows).
    for kind in [PlannerKind::Heuristic, PlannerKind::Astar, PlannerKind::Dqn] {
        let planner = kind.build(&field, &Robot::AMIGA);
        let expected = planner.plan(&query).expect("plans").length_m;
        assert!(kind == PlannerKind::Dqn || (expected - 141.32).abs() < 1e-9);
        c.bench_function(&format!("{kind}/paper-65/one-query"), |b| {
            b.iter(|| {
                let plan = planner.plan(black_box(&query)).expect("plans");
                assert_eq!(plan.length_m, expected);
                plan
            })
        });
    }
}

/// hybrid-astar on the 5 cm grid: the paper's first query, and the yard's switch around the
/// trailer (lane 3 at 10 m facing down to row 11 at 5 m).
fn hybrid(c: &mut Criterion) {
    let yard = Field::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fields/yard-12.yaml"))
        .expect("yard-12 loads");
    let cases = [
        (
            "paper-65",
            paper_field(),
            Query {
                start: LanePose { lane: 32, y_m: 78.0, heading: Heading::Up },
                goal: Goal { row: 47, y_m: 30.0 },
            },
        ),
        (
            "yard-12-around",
            yard,
            Query {
                start: LanePose { lane: 3, y_m: 10.0, heading: Heading::Down },
                goal: Goal { row: 11, y_m: 5.0 },
            },
        ),
    ];
    for (name, field, query) in cases {
        let planner = PlannerKind::HybridAstar.build(&field, &Robot::AMIGA);
        let expected = planner.plan(&query).expect("plans");
        furrow::planner::validate(&field, &Robot::AMIGA, &query, &expected).expect("valid");
        c.bench_function(&format!("hybrid-astar/{name}/one-query"), |b| {
            b.iter(|| {
                let plan = planner.plan(black_box(&query)).expect("plans");
                assert_eq!(plan.length_m, expected.length_m);
                plan
            })
        });
    }
}

/// One forward pass of the shipped network: candle (as trained) against the nalgebra
/// evaluation the planner uses, on the same input.
fn dqn_forward(c: &mut Criterion) {
    let model = Shipped::Relative.model().expect("shipped model");
    let dir = tempfile::tempdir().expect("tempdir");
    let weights = dir.path().join("dqn.safetensors");
    std::fs::write(&weights, include_bytes!("../models/dqn.safetensors")).expect("copied");
    let mut agent = Agent::new(model.config().clone()).expect("agent");
    agent.load(&weights).expect("loads");
    let mut env = CropRowEnv::new(EnvConfig::new(65));
    env.reset(7);
    let mut input = Vec::new();
    model.config().encode(&env, &mut input);
    let q = model.q_values(&input);
    c.bench_function("dqn-forward/nalgebra", |b| b.iter(|| model.q_values(black_box(&input))));
    c.bench_function("dqn-forward/candle", |b| {
        b.iter(|| {
            let theirs = agent.q_values(black_box(&input)).expect("forward");
            assert!((theirs[0] - q[0]).abs() < 1e-4);
            theirs
        })
    });
}

fn random_batch(c: &mut Criterion) {
    for (name, field) in [
        ("paper-65", paper_field()),
        ("6500-rows-alleys-blocks", scaled_field(6500, 50.0, true, 1)),
    ] {
        let queries = random_queries(&field, 256, 7);
        let astar = PlannerKind::Astar.build(&field, &Robot::AMIGA);
        let expected: Vec<f64> =
            queries.iter().map(|q| astar.plan(q).expect("plans").length_m).collect();
        let mut i = 0;
        c.bench_function(&format!("astar/{name}/random-query"), |b| {
            b.iter(|| {
                i = (i + 1) % queries.len();
                let plan = astar.plan(black_box(&queries[i])).expect("plans");
                assert_eq!(plan.length_m, expected[i]);
                plan
            })
        });
    }
}

/// `astar` with `cost time` (the time graph): built for the paper's field with the Amiga's
/// time model, and one random query of 256 (the fastest plan's time checked).
fn fastest(c: &mut Criterion) {
    let field = paper_field();
    c.bench_function("astar-fastest/paper-65/build", |b| {
        b.iter(|| PlannerKind::Astar.build_for(black_box(&field), &Robot::AMIGA, Cost::Time))
    });
    let queries = random_queries(&field, 256, 7);
    let astar = PlannerKind::Astar.build_for(&field, &Robot::AMIGA, Cost::Time);
    let expected: Vec<f64> =
        queries.iter().map(|q| astar.plan(q).expect("plans").length_m).collect();
    let mut i = 0;
    c.bench_function("astar-fastest/paper-65/random-query", |b| {
        b.iter(|| {
            i = (i + 1) % queries.len();
            let plan = astar.plan(black_box(&queries[i])).expect("plans");
            assert_eq!(plan.length_m, expected[i]);
            plan
        })
    });
}

criterion_group!(benches, one_query, random_batch, fastest, hybrid, dqn_forward);
criterion_main!(benches);
