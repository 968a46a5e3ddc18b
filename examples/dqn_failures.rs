//! Why the DQN planner fails where it fails: the errors of a model on random paper-65
//! queries, counted (`cargo run --release --example dqn_failures -- MODEL [QUERIES]`).

use std::collections::BTreeMap;
use std::sync::Arc;

use furrow::bench::random_queries;
use furrow::planner::{Dqn, Model, Planner, PlannerKind};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().map_or("models/dqn.safetensors", String::as_str);
    let count = args.get(1).and_then(|n| n.parse().ok()).unwrap_or(10_000);
    // The planner reads no file: the weights and the sidecar are read here.
    let weights = std::fs::read(path).expect("the weights read");
    let side = std::fs::read_to_string(furrow::rl::train::sidecar(path.as_ref()))
        .expect("the sidecar reads");
    let model = Model::from_bytes(&weights, &side, path).expect("the model loads");
    let field = furrow::field::resolve("paper-65").expect("shipped field");
    let planner =
        Dqn::new(PlannerKind::Dqn, &field, &furrow::robot::Robot::AMIGA, Ok(Arc::new(model)));
    let mut why: BTreeMap<String, usize> = BTreeMap::new();
    for q in random_queries(&field, count, 1) {
        if let Err(e) = planner.plan(&q) {
            if why.is_empty() {
                println!("first failure: {q:?}");
            }
            // Step numbers differ; count by the kind of failure.
            let text = e.to_string();
            let kind = text.split(" at step").next().unwrap_or(&text).to_string();
            *why.entry(kind).or_default() += 1;
        }
    }
    for (kind, n) in why {
        println!("{n:6}  {kind}");
    }
}
