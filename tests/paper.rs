//! The paper's own 10,000 queries (../shared/crop_rl/): both exact planners reproduce the
//! paper's per-query lengths, except the 16 starts the conversion moved from y = -1 to 0.

use std::io::BufReader;
use std::path::PathBuf;

use furrow::batch::{read_lengths, read_queries};
use furrow::planner::PlannerKind;

use crate::support::{ROOT, plan, shipped};

fn data_dir() -> PathBuf {
    std::env::var_os("FURROW_CROP_RL")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(ROOT).join("../shared/crop_rl"))
}

#[test]
fn exact_planners_match_the_papers_lengths() {
    let dir = data_dir();
    let open = |name: &str| {
        let path = dir.join(name);
        let file = std::fs::File::open(&path).unwrap_or_else(|e| {
            panic!(
                "the paper's data is missing at {} ({e}); set FURROW_CROP_RL to its folder",
                path.display()
            )
        });
        (path.display().to_string(), BufReader::new(file))
    };
    let (path, file) = open("queries.jsonl");
    let queries = read_queries(&path, file).expect("queries parse");
    let (path, file) = open("paper_lengths.txt");
    let lengths = read_lengths(&path, file).expect("lengths parse");
    assert_eq!(queries.len(), 10_000);
    assert_eq!(lengths.len(), 10_000);

    let field = shipped("paper-65");
    for kind in [PlannerKind::Heuristic, PlannerKind::Astar] {
        let mut clamped = 0;
        for (i, (q, paper)) in queries.iter().zip(&lengths).enumerate() {
            let plan = plan(kind, &field, q)
                .unwrap_or_else(|e| panic!("{kind} fails query {}: {e}", i + 1));
            if (plan.length_m - paper).abs() <= 1e-6 {
                continue;
            }
            // The paper counted these starts at y = -1; furrow's data clamps them to 0.
            assert!(
                q.start.y == 0.0 && (plan.length_m - (paper + 1.0)).abs() <= 1e-6,
                "{kind}, query {}: {} m, the paper has {paper} m",
                i + 1,
                plan.length_m
            );
            clamped += 1;
        }
        assert_eq!(clamped, 16, "{kind}: exactly the 16 clamped starts differ, by 1 m");
    }
}
