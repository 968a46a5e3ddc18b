//! `furrow bench`: the paper's Table 1 for furrow's planners, and how `astar` scales.
//!
//! Every planner runs on the same queries; every plan is checked by the independent
//! validator; lengths are compared with `astar`'s (which is optimal) and, when given, with a
//! reference (the paper's own per-query lengths). Times are the planner's own, taken around
//! each call; the machine is noisy, so compare figures from one run only.

mod plot;
mod report;
mod stats;

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::batch::timed_plan;
use crate::field::{Field, RawAlley, RawBlock, RawField};
use crate::planner::hybrid::Hybrid;
use crate::planner::hybrid::search::Options as HybridOptions;
use crate::planner::{Dqn, Goal, Heading, LanePose, Model, Planner, PlannerKind, Query, validate};
use crate::robot::Robot;

pub use plot::plot_svg;
pub use report::render_text;
pub use stats::Summary;

/// Queries drawn as the paper drew them: uniform start lane, y and heading; uniform goal row
/// and y. Starts that fall inside a blocked segment are drawn again.
pub fn random_queries(field: &Field, count: usize, seed: u64) -> Vec<Query> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let lanes = field.lanes();
    let length_m = field.row_length_m();
    let mut queries = Vec::with_capacity(count);
    while queries.len() < count {
        let lane = rng.random_range(lanes.clone());
        let y_m = rng.random_range(0.0..=length_m);
        let heading = if rng.random_bool(0.5) { Heading::Up } else { Heading::Down };
        let goal =
            Goal { row: rng.random_range(1..=field.rows()), y_m: rng.random_range(0.0..=length_m) };
        if field.block_at(lane, y_m).is_none() {
            queries.push(Query { start: LanePose { lane, y_m, heading }, goal });
        }
    }
    queries
}

/// A field like the paper's (2.38 m spacing, 207 m rows, no outer lanes) with `rows` rows, a
/// 2 m alley every `alley_every_m` metres, and, when `blocks` is set, a random 2-20 m block in
/// one lane out of ten.
pub fn scaled_field(rows: u32, alley_every_m: f64, blocks: bool, seed: u64) -> Field {
    let length_m = 207.0;
    let mut alleys = Vec::new();
    let mut y_m = alley_every_m;
    while y_m + 1.0 < length_m {
        alleys.push(RawAlley { y_m, width_m: 2.0 });
        y_m += alley_every_m;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut blocked = Vec::new();
    if blocks {
        for lane in 1..rows {
            if rng.random_bool(0.1) {
                let len_m = rng.random_range(2.0..20.0);
                let from_y_m = rng.random_range(0.0..length_m - len_m);
                blocked.push(RawBlock {
                    lane: i64::from(lane),
                    from_y_m,
                    to_y_m: from_y_m + len_m,
                });
            }
        }
    }
    let name = format!("scaled-{rows}{}", if blocks { "-blocked" } else { "" });
    let raw = RawField {
        outer_lanes: Some(false),
        alleys,
        blocked,
        ..RawField::plain(&name, i64::from(rows), 2.38, length_m)
    };
    Field::from_raw(raw).expect("scaled_field builds a valid field")
}

/// One planner's results on a query set.
#[derive(Debug, Clone, Serialize)]
pub struct PlannerRow {
    pub planner: String,
    pub queries: usize,
    /// Plans returned and accepted by the validator.
    pub succeeded: usize,
    /// Plans returned but rejected by the validator (a planner bug; should be 0).
    pub invalid: usize,
    pub success_rate: f64,
    pub time_us: Summary,
    pub mean_length_m: f64,
    /// Length over `astar`'s, on queries both solved.
    pub ratio_mean: f64,
    pub ratio_max: f64,
    /// Share of queries solved with `astar`'s length (within 1e-6 m).
    pub optimal_rate: f64,
    /// Queries whose length matches the reference within 1e-6 m, when a reference is given.
    pub reference_matches: Option<usize>,
    /// The first validator complaints, for the report.
    pub violations: Vec<String>,
    #[serde(skip)]
    pub times_us: Vec<f64>,
    #[serde(skip)]
    pub lengths_m: Vec<Option<f64>>,
}

/// `astar` on one synthetic field size.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRow {
    pub field: String,
    pub rows: u32,
    pub alleys: usize,
    pub blocks: usize,
    pub queries: usize,
    pub success_rate: f64,
    pub time_us: Summary,
}

/// `hybrid-astar` at one grid resolution, guided or naive.
#[derive(Debug, Clone, Serialize)]
pub struct HybridRow {
    pub field: String,
    /// `guided` (the lane-graph heuristic and analytic moves) or `naive`.
    pub search: &'static str,
    pub resolution_m: f64,
    pub cells: usize,
    pub grid_bytes: usize,
    pub queries: usize,
    pub success_rate: f64,
    pub time_us: Summary,
    pub mean_nodes: f64,
    /// Paths with a pose the exact check refuses (a bug; should be 0).
    pub bad_poses: usize,
    /// Length over `astar`'s, on queries both solved.
    pub ratio_mean: f64,
    /// Plans with a row switch around a headland obstacle (a cross with corners).
    pub around: usize,
}

/// Everything `furrow bench` measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub field: String,
    pub rows: u32,
    pub queries: usize,
    pub source: String,
    pub planners: Vec<PlannerRow>,
    pub scaling: Vec<ScaleRow>,
    pub hybrid: Vec<HybridRow>,
}

/// Hybrid A* on the bench field at 10 and 20 cm (the planner row is 5 cm), guided against
/// naive on a small field of the same spacing, where the naive search finishes, and around
/// the headland obstacles of the shipped yard field at 5 cm.
fn hybrid_table(
    field: &Field,
    queries: &[Query],
    optimum: &[Option<f64>],
    seed: u64,
    robot: &Robot,
) -> Vec<HybridRow> {
    let robot = *robot;
    let mut rows = Vec::new();
    for res in [0.1, 0.2] {
        let planner = Hybrid::with(field, &robot, res, HybridOptions::default());
        rows.push(hybrid_row(field, &robot, &planner, "guided", res, queries, optimum));
    }
    let small = Field::from_raw(RawField {
        outer_lanes: Some(false),
        ..RawField::plain("small-6x20", 6, field.row_spacing_m(), 20.0)
    });
    if let Ok(small) = small {
        let qs = random_queries(&small, queries.len().min(20), seed);
        let astar = PlannerKind::Astar.build(&small, &robot);
        let best: Vec<Option<f64>> =
            qs.iter().map(|q| astar.plan(q).ok().map(|p| p.length_m)).collect();
        for (name, options) in [
            ("guided", HybridOptions::default()),
            (
                "naive",
                HybridOptions { guided: false, max_nodes: 300_000, ..HybridOptions::default() },
            ),
        ] {
            let planner = Hybrid::with(&small, &robot, 0.1, options);
            rows.push(hybrid_row(&small, &robot, &planner, name, 0.1, &qs, &best));
        }
    }
    if let Some(yard) = crate::field::builtin::yaml("yard-12")
        .and_then(|text| Field::from_yaml_str(text, "yard-12").ok())
    {
        let qs = random_queries(&yard, queries.len().min(200), seed);
        let astar = PlannerKind::Astar.build(&yard, &robot);
        let best: Vec<Option<f64>> =
            qs.iter().map(|q| astar.plan(q).ok().map(|p| p.length_m)).collect();
        let planner = Hybrid::new(&yard, &robot);
        let res = crate::planner::hybrid::grid::DEFAULT_RESOLUTION_M;
        rows.push(hybrid_row(&yard, &robot, &planner, "guided", res, &qs, &best));
    }
    rows
}

/// One row of the hybrid table: every plan checked by the validator, and its pose path pose
/// by pose with the simulator's exact geometry (wheels off the plants, on the free area, no
/// turn between rows).
#[allow(clippy::too_many_arguments)]
fn hybrid_row(
    field: &Field,
    robot: &Robot,
    planner: &Hybrid,
    search: &'static str,
    resolution_m: f64,
    queries: &[Query],
    optimum: &[Option<f64>],
) -> HybridRow {
    let (cells, grid_bytes) = planner.grid().map_or((0, 0), |g| (g.cells(), g.memory_bytes()));
    let mut times_us = Vec::with_capacity(queries.len());
    let (mut ok, mut nodes, mut ratios, mut bad_poses, mut around) = (0, 0, Vec::new(), 0, 0);
    let bin = std::f64::consts::TAU / crate::planner::hybrid::footprint::HEADING_BINS as f64;
    for (q, best) in queries.iter().zip(optimum.iter().chain(std::iter::repeat(&None))) {
        let started = std::time::Instant::now();
        let result = planner.plan_found(q.start, q.destination());
        times_us.push(started.elapsed().as_secs_f64() * 1e6);
        let Ok((found, plan)) = result else { continue };
        let poses = crate::planner::hybrid::poses::densify(&found.poses, resolution_m, bin);
        if crate::planner::hybrid::poses::check(field, robot, &poses, 1e-6).is_err() {
            bad_poses += 1;
            continue;
        }
        if validate(field, robot, q, &plan).is_ok() {
            ok += 1;
            nodes += found.expanded;
            let corners = |l: &crate::planner::Leg| matches!(l, crate::planner::Leg::Cross { via, .. } if !via.is_empty());
            around += usize::from(plan.legs.iter().any(corners));
            if let Some(best) = best {
                ratios.push(ratio(plan.length_m, *best));
            }
        }
    }
    HybridRow {
        field: field.name().to_string(),
        search,
        resolution_m,
        cells,
        grid_bytes,
        queries: queries.len(),
        success_rate: ok as f64 / queries.len().max(1) as f64,
        time_us: Summary::of(&times_us),
        mean_nodes: nodes as f64 / ok.max(1) as f64,
        bad_poses,
        ratio_mean: mean_or_nan(&ratios),
        around,
    }
}

/// Lengths agree within this.
const SAME_LENGTH_M: f64 = 1e-6;

/// How far the benchmark is: `done` of `total` queries of the part named `what`.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub what: &'a str,
    pub done: usize,
    pub total: usize,
}

/// Where progress goes (a progress bar at the CLI; nothing in tests).
pub type OnProgress<'a> = dyn FnMut(Progress<'_>) + 'a;

/// Below this share of queries planned, a planner's lengths are too few to compare: its
/// ratio to the optimum is not given (it would describe the few easy queries it solved).
pub const MIN_COMPARED_SHARE: f64 = 0.05;

/// Runs a planner over `queries`, validating every plan, telling `on_progress` every 100
/// queries.
fn run_planner(
    name: &str,
    planner: &dyn Planner,
    field: &Field,
    robot: &Robot,
    queries: &[Query],
    on_progress: &mut OnProgress<'_>,
) -> PlannerRow {
    // Warm caches and branch predictors so the first queries are not an outlier.
    for q in queries.iter().take(200) {
        let _ = planner.plan(q);
    }
    let mut times_us = Vec::with_capacity(queries.len());
    let mut lengths_m = Vec::with_capacity(queries.len());
    let mut invalid = 0;
    let mut violations = Vec::new();
    for (i, q) in queries.iter().enumerate() {
        if i % 100 == 0 {
            on_progress(Progress { what: name, done: i, total: queries.len() });
        }
        let (result, us) = timed_plan(planner, q);
        times_us.push(us);
        let length_m = match result {
            Ok(plan) => match validate(field, robot, q, &plan) {
                Ok(length_m) => Some(length_m),
                Err(v) => {
                    invalid += 1;
                    if violations.len() < 5 {
                        violations.push(format!("query {}: {v}", i + 1));
                    }
                    None
                }
            },
            Err(_) => None,
        };
        lengths_m.push(length_m);
    }
    let succeeded = lengths_m.iter().flatten().count();
    // No plan, no mean (an empty float sum is -0.0, which would print as a length).
    let mean_length_m = if succeeded == 0 {
        f64::NAN
    } else {
        lengths_m.iter().flatten().sum::<f64>() / succeeded as f64
    };
    PlannerRow {
        planner: name.to_string(),
        queries: queries.len(),
        succeeded,
        invalid,
        success_rate: succeeded as f64 / queries.len().max(1) as f64,
        time_us: Summary::of(&times_us),
        mean_length_m,
        ratio_mean: f64::NAN,
        ratio_max: f64::NAN,
        optimal_rate: f64::NAN,
        reference_matches: None,
        violations,
        times_us,
        lengths_m,
    }
}

/// A plan's length over the optimum's (a zero-length optimum: 1 plus the length).
fn ratio(length_m: f64, best_m: f64) -> f64 {
    if best_m > 0.0 { length_m / best_m } else { 1.0 + length_m }
}

/// The mean, or NaN for none (an empty float sum is -0.0, which would print as a figure).
fn mean_or_nan(values: &[f64]) -> f64 {
    if values.is_empty() { f64::NAN } else { values.iter().sum::<f64>() / values.len() as f64 }
}

/// Fills in each row's comparison with the optimum (`optimum[i]`, astar's length) and with
/// the reference lengths, when given.
fn compare(row: &mut PlannerRow, optimum: &[Option<f64>], reference: Option<&[f64]>) {
    let mut ratios = Vec::new();
    let mut optimal = 0;
    for (mine, best) in row.lengths_m.iter().zip(optimum) {
        if let (Some(mine), Some(best)) = (mine, best) {
            ratios.push(ratio(*mine, *best));
            optimal += usize::from((mine - best).abs() <= SAME_LENGTH_M);
        }
    }
    if row.success_rate >= MIN_COMPARED_SHARE {
        row.ratio_mean = mean_or_nan(&ratios);
        row.ratio_max = ratios.iter().copied().fold(f64::NAN, f64::max);
    }
    row.optimal_rate = optimal as f64 / row.queries.max(1) as f64;
    row.reference_matches = reference.map(|lengths| {
        row.lengths_m
            .iter()
            .zip(lengths)
            .filter(|(mine, r)| mine.is_some_and(|m| (m - **r).abs() <= SAME_LENGTH_M))
            .count()
    });
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    pub queries: Vec<Query>,
    /// Where the queries came from, for the report.
    pub source: String,
    /// Per-query reference lengths (the paper's), aligned with `queries`.
    pub reference: Option<Vec<f64>>,
    /// Queries per synthetic field in the scaling table; 0 skips it.
    pub scale_queries: usize,
    pub seed: u64,
    /// The robot every planner plans for and every plan is validated for.
    pub robot: Robot,
    /// More DQN models to run beside the shipped planners, with their row names.
    pub models: Vec<(String, Arc<Model>)>,
    /// Queries (the first ones) for `hybrid-astar` and its table; 0 skips both.
    pub hybrid_queries: usize,
}

/// Runs the benchmark.
pub fn run(field: &Field, config: &BenchConfig) -> Report {
    run_with_progress(field, config, &mut |_| {})
}

/// Runs the benchmark, telling `on_progress` how far each part is.
pub fn run_with_progress(
    field: &Field,
    config: &BenchConfig,
    on_progress: &mut OnProgress<'_>,
) -> Report {
    let (queries, robot) = (&config.queries, &config.robot);
    let hybrid_queries = &queries[..config.hybrid_queries.min(queries.len())];
    let mut planners: Vec<PlannerRow> = PlannerKind::ALL
        .iter()
        .filter(|&&k| k != PlannerKind::HybridAstar || !hybrid_queries.is_empty())
        .map(|&k| {
            // Hybrid A* takes milliseconds a query: it runs on the first queries only.
            let qs = if k == PlannerKind::HybridAstar { hybrid_queries } else { queries };
            run_planner(k.name(), k.build(field, robot).as_ref(), field, robot, qs, on_progress)
        })
        .collect();
    for (name, model) in &config.models {
        let planner = Dqn::new(PlannerKind::Dqn, field, robot, Ok(model.clone()));
        planners.push(run_planner(name, &planner, field, robot, queries, on_progress));
    }
    let optimum = planners
        .iter()
        .find(|r| r.planner == PlannerKind::Astar.name())
        .map(|r| r.lengths_m.clone())
        .unwrap_or_default();
    for row in &mut planners {
        compare(row, &optimum, config.reference.as_deref());
    }
    let mut scaling = Vec::new();
    if config.scale_queries > 0 {
        for blocks in [false, true] {
            for rows in [65, 650, 6500] {
                let field = scaled_field(rows, 50.0, blocks, config.seed);
                let queries = random_queries(&field, config.scale_queries, config.seed);
                let astar = PlannerKind::Astar.build(&field, robot);
                let what = format!("astar on {}", field.name());
                let row = run_planner(&what, astar.as_ref(), &field, robot, &queries, on_progress);
                scaling.push(ScaleRow {
                    field: field.name().to_string(),
                    rows,
                    alleys: field.alleys().len(),
                    blocks: field.blocked().len(),
                    queries: queries.len(),
                    success_rate: row.success_rate,
                    time_us: row.time_us,
                });
            }
        }
    }
    let hybrid = if hybrid_queries.is_empty() {
        Vec::new()
    } else {
        on_progress(Progress { what: "hybrid-astar table", done: 0, total: 1 });
        hybrid_table(field, hybrid_queries, &optimum, config.seed, robot)
    };
    Report {
        field: field.name().to_string(),
        rows: field.rows(),
        queries: queries.len(),
        source: config.source.clone(),
        planners,
        scaling,
        hybrid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_queries_are_seeded_and_valid() {
        let field = scaled_field(20, 50.0, true, 3);
        let a = random_queries(&field, 500, 7);
        assert_eq!(a, random_queries(&field, 500, 7));
        assert_ne!(a, random_queries(&field, 500, 8));
        assert!(a.iter().all(|q| q.check(&field).is_ok()));
    }

    #[test]
    fn scaled_fields_have_alleys_and_blocks() {
        let field = scaled_field(650, 50.0, true, 1);
        assert_eq!(field.alleys().len(), 4);
        assert!(field.blocked().len() > 30);
        assert!(scaled_field(65, 50.0, false, 1).blocked().is_empty());
    }
}
