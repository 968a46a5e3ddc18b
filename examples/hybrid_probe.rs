//! Probe: hybrid A* on a field at a resolution: grid size and build time, then planning time
//! and nodes on random queries (`cargo run --release --example hybrid_probe -- FIELD RES N [naive]`).

use std::time::Instant;

use furrow::bench::random_queries;
use furrow::planner::hybrid::Hybrid;
use furrow::planner::hybrid::search::Options;
use furrow::robot::Robot;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let field =
        furrow::field::resolve(args.first().map_or("paper-65", String::as_str)).expect("field");
    let res: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.05);
    let n: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(50);
    let guided = args.get(3).map(String::as_str) != Some("naive");
    let robot = Robot::AMIGA;
    let budget = if guided { 2_000_000 } else { 300_000 };
    let options = Options { guided, max_nodes: budget, ..Options::default() };
    let t = Instant::now();
    let planner = Hybrid::with(&field, &robot, res, options);
    let grid = planner.grid().expect("grid");
    println!(
        "{}: {:?} cells ({:.1} M), {:.1} MB, built in {:.0} ms",
        field.name(),
        grid.size(),
        grid.cells() as f64 / 1e6,
        grid.memory_bytes() as f64 / 1e6,
        t.elapsed().as_secs_f64() * 1e3
    );
    let mut times = Vec::new();
    let mut nodes = 0;
    let mut failed = 0;
    for q in random_queries(&field, n, 1) {
        let t = Instant::now();
        match planner.plan_found(q.start, q.destination()) {
            Ok((f, _)) => nodes += f.expanded,
            Err(e) => {
                failed += 1;
                eprintln!("{q:?}: {e}");
            }
        }
        times.push((t.elapsed().as_secs_f64() * 1e3, q));
    }
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (max, worst) = times[times.len() - 1];
    println!(
        "{n} queries: {failed} failed, median {:.2} ms, max {max:.2} ms ({worst:?}), mean nodes {:.1}",
        times[times.len() / 2].0,
        nodes as f64 / n as f64
    );
}
