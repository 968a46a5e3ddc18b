//! The paper's own 10,000 queries (../shared/crop_rl/): both exact planners reproduce the
//! paper's per-query lengths, except the 16 starts the conversion moved from y = -1 to 0; the
//! shipped DQN meets the targets on them.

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

fn paper_data() -> (Vec<furrow::planner::Query>, Vec<f64>) {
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
    (queries, lengths)
}

#[test]
fn exact_planners_match_the_papers_lengths() {
    let (queries, lengths) = paper_data();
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
                q.start.y_m == 0.0 && (plan.length_m - (paper + 1.0)).abs() <= 1e-6,
                "{kind}, query {}: {} m, the paper has {paper} m",
                i + 1,
                plan.length_m
            );
            clamped += 1;
        }
        assert_eq!(clamped, 16, "{kind}: exactly the 16 clamped starts differ, by 1 m");
    }
}

#[test]
fn the_dqn_beats_the_papers_dqn_on_its_queries() {
    // Raw success >= 99% (the paper's DQN: 96.33%) and a mean length within 2% of the
    // optimum, every plan validated (support::plan).
    let (queries, _) = paper_data();
    let field = shipped("paper-65");
    let (mut ok, mut ratio) = (0u32, 0.0);
    for q in &queries {
        let best = plan(PlannerKind::Astar, &field, q).expect("astar").length_m;
        if let Ok(p) = plan(PlannerKind::Dqn, &field, q) {
            ok += 1;
            ratio += p.length_m / best.max(1e-9);
        }
    }
    let success = f64::from(ok) / queries.len() as f64;
    assert!(success >= 0.99, "success {success}");
    assert!(ratio / f64::from(ok) <= 1.02, "mean ratio {}", ratio / f64::from(ok));
}
