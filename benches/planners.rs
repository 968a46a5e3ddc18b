//! One query of each planner on the paper's field, and astar on a wide field with alleys and
//! blocks. Each iteration checks the planned length so the work cannot be optimised away.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::bench::{random_queries, scaled_field};
use furrow::field::Field;
use furrow::planner::{Goal, Heading, PlannerKind, Pose, Query};

fn paper_field() -> Field {
    Field::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fields/paper-65.yaml"))
        .expect("paper-65 loads")
}

fn one_query(c: &mut Criterion) {
    let field = paper_field();
    // The paper's first query: lane 32 at 78 m facing up, to row 47 at 30 m: 141.32 m.
    let query = Query {
        start: Pose { lane: 32, y: 78.0, heading: Heading::Up },
        goal: Goal { row: 47, y: 30.0 },
    };
    for kind in PlannerKind::ALL {
        let planner = kind.build(&field);
        c.bench_function(&format!("{kind}/paper-65/one-query"), |b| {
            b.iter(|| {
                let plan = planner.plan(black_box(&query)).expect("plans");
                assert!((plan.length_m - 141.32).abs() < 1e-9);
                plan
            })
        });
    }
}

fn random_batch(c: &mut Criterion) {
    for (name, field) in [
        ("paper-65", paper_field()),
        ("6500-rows-alleys-blocks", scaled_field(6500, 50.0, true, 1)),
    ] {
        let queries = random_queries(&field, 256, 7);
        let astar = PlannerKind::Astar.build(&field);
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

criterion_group!(benches, one_query, random_batch);
criterion_main!(benches);
