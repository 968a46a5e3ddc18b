//! The tour (`order fastest`) on seeded random missions of 12, 20, 50, 100, 200 and 500
//! samples on paper-65 and iowa-corn (alleys, blocks): the cost matrix's build and the
//! solve, timed by criterion; each case also prints the tour's travel time against the
//! greedy nearest-next order's (the mission compiled with `order nearest`) and whether it is
//! proven optimal. The comparison with PyVRP on the same matrix is benches/tour_peer.py.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use furrow::mission::{Mission, Order, Source, check};
use furrow::planner::tour::{Matrix, TourOptions, solve};
use furrow::program::{Replan, compile, tour_problem};
use rand::{Rng, SeedableRng};

/// A seeded random mission of `n` samples on `field`, from lane 1's bottom and home again.
fn mission(field: &str, n: usize) -> Mission {
    let f = furrow::field::resolve(field).expect("a shipped field");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
    let mut text = format!(
        "mission \"tour\" on field \"{field}\"\norder fastest\nstart at lane 1, 0 m, heading up\nfinish at start\n"
    );
    // Each sample once (a sample twice is an error), none in a stretch blocked on both
    // sides (no sample to order).
    let mut seen = std::collections::HashSet::new();
    while seen.len() < n {
        let row = rng.random_range(1..=f.rows());
        let y = (rng.random_range(0.0..f.row_length_m()) * 10.0).round() / 10.0;
        let lanes = [row, row - 1];
        let blocked = lanes.iter().all(|&l| !f.has_lane(l) || f.drive_blocked(l, y, y));
        if !blocked && seen.insert((row, (y * 10.0) as i64)) {
            text.push_str(&format!("sample row {row} at {y} m\n"));
        }
    }
    let checked = check(Source::new("tour.mission", text));
    checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics))
}

fn tours(c: &mut Criterion) {
    let mut group = c.benchmark_group("tour");
    group.sample_size(10);
    for field in ["paper-65", "iowa-corn"] {
        for n in [12, 20, 50, 100, 200, 500] {
            let m = mission(field, n);
            let problem = tour_problem(&m, &Replan::all(&m));
            let id = format!("{field}/{n}");
            group.bench_function(BenchmarkId::new("matrix", &id), |b| {
                b.iter(|| Matrix::build(&m.field, &m.robot, m.cost, &problem))
            });
            let matrix = Matrix::build(&m.field, &m.robot, m.cost, &problem);
            let options = TourOptions::default();
            group.bench_function(BenchmarkId::new("solve", &id), |b| {
                b.iter(|| solve(&matrix, &options, &|| false))
            });
            let tour = solve(&matrix, &options, &|| false);
            let nearest = compile(&Mission { order: Order::Nearest, ..m.clone() });
            let greedy_s = nearest.totals.duration_s - n as f64 * m.robot.dwell_s;
            eprintln!(
                "tour {id}: {:.0} s of travel ({}), nearest {greedy_s:.0} s: {:.1} % less",
                tour.cost,
                if tour.proven_optimal { "proven optimal" } else { "local search" },
                100.0 * (greedy_s - tour.cost) / greedy_s
            );
        }
    }
    group.finish();
}

criterion_group!(benches, tours);
criterion_main!(benches);
