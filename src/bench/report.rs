//! The text table of `furrow bench`, laid out like the paper's Table 1.

use std::fmt::Write;

use super::Report;

/// The paper's Table 1, for comparison: planner, mean planning time, success rate.
const PAPER: &[(&str, &str, &str)] =
    &[("DQN", "2780", "96.33%"), ("heuristic", "280", "100%"), ("graph A*", "1400", "99.13%")];

fn pct(x: f64) -> String {
    if x.is_nan() { "-".into() } else { format!("{:.2}%", 100.0 * x) }
}

fn num(x: f64, decimals: usize) -> String {
    if x.is_nan() { "-".into() } else { format!("{x:.decimals$}") }
}

/// Renders a report for a person: the planners' table with its notes, the paper's figures,
/// hybrid-astar by grid resolution, and astar's scaling.
pub fn render_text(report: &Report) -> String {
    let mut out = String::new();
    planners_table(&mut out, report);
    paper_table(&mut out);
    hybrid_table(&mut out, report);
    scaling_table(&mut out, report);
    out
}

/// The header, a row per planner, and which planners ran fewer queries or made invalid plans.
fn planners_table(out: &mut String, report: &Report) {
    let _ = writeln!(
        out,
        "furrow bench: field {} ({} rows), {} queries ({})\n",
        report.field, report.rows, report.queries, report.source
    );
    let _ = writeln!(
        out,
        "{:<13} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>11} {:>10} {:>10}{}",
        "planner",
        "mean_us",
        "p50_us",
        "p99_us",
        "max_us",
        "success",
        "optimal",
        "mean_len_m",
        "ratio_avg",
        "ratio_max",
        if report.planners.iter().any(|p| p.reference_matches.is_some()) {
            "   = reference"
        } else {
            ""
        }
    );
    for p in &report.planners {
        let reference =
            p.reference_matches.map(|m| format!("   {m}/{}", p.queries)).unwrap_or_default();
        let _ = writeln!(
            out,
            "{:<13} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>11} {:>10} {:>10}{}",
            p.planner,
            num(p.time_us.mean, 3),
            num(p.time_us.p50, 3),
            num(p.time_us.p99, 3),
            num(p.time_us.max, 1),
            pct(p.success_rate),
            pct(p.optimal_rate),
            num(p.mean_length_m, 2),
            num(p.ratio_mean, 4),
            num(p.ratio_max, 4),
            reference,
        );
    }
    for p in report.planners.iter().filter(|p| p.queries < report.queries) {
        let _ =
            writeln!(out, "{}: the first {} queries only (--hybrid-queries)", p.planner, p.queries);
    }
    for p in report.planners.iter().filter(|p| p.invalid > 0) {
        let _ = writeln!(out, "\n{}: {} plans failed validation:", p.planner, p.invalid);
        for v in &p.violations {
            let _ = writeln!(out, "  {v}");
        }
    }
}

/// The paper's Table 1, for comparison.
fn paper_table(out: &mut String) {
    let _ = writeln!(out, "\nthe paper (Table 1, 10,000 queries on 65 rows; its own machine):");
    for (name, us, success) in PAPER {
        let _ = writeln!(out, "{name:<10} {us:>9} us mean, {success} success");
    }
}

/// hybrid-astar by grid resolution (when it ran), and the runs whose paths had a pose the
/// exact check refuses.
fn hybrid_table(out: &mut String, report: &Report) {
    if !report.hybrid.is_empty() {
        let _ = writeln!(
            out,
            "\nhybrid-astar by grid resolution (the row above is 5 cm; guided: the lane-graph and obstacle\nheuristics and analytic moves; naive: neither, on a small field, within 300,000 nodes;\nyard-12 has headland obstacles: ratio is to astar's lane-graph plan there, around counts\nthe plans that switch rows around an obstacle):"
        );
        let _ = writeln!(
            out,
            "{:<12} {:<7} {:>6} {:>11} {:>8} {:>8} {:>8} {:>10} {:>10} {:>10} {:>9} {:>7} {:>7}",
            "field",
            "search",
            "cell_m",
            "cells",
            "grid_MB",
            "queries",
            "success",
            "mean_ms",
            "p50_ms",
            "p99_ms",
            "nodes",
            "ratio",
            "around"
        );
        for h in &report.hybrid {
            let _ = writeln!(
                out,
                "{:<12} {:<7} {:>6} {:>11} {:>8} {:>8} {:>8} {:>10} {:>10} {:>10} {:>9} {:>7} {:>7}",
                h.field,
                h.search,
                num(h.resolution_m, 2),
                h.cells,
                num(h.grid_bytes as f64 / 1e6, 1),
                h.queries,
                pct(h.success_rate),
                num(h.time_us.mean / 1e3, 3),
                num(h.time_us.p50 / 1e3, 3),
                num(h.time_us.p99 / 1e3, 3),
                num(h.mean_nodes, 1),
                num(h.ratio_mean, 4),
                h.around,
            );
        }
    }
    for h in report.hybrid.iter().filter(|h| h.bad_poses > 0) {
        let _ = writeln!(
            out,
            "{} {} at {} m: {} paths with a pose the exact check refuses",
            h.field, h.search, h.resolution_m, h.bad_poses
        );
    }
}

/// astar on the synthetic wide fields (when it ran).
fn scaling_table(out: &mut String, report: &Report) {
    if !report.scaling.is_empty() {
        let _ = writeln!(out, "\nastar scaling (2.38 m rows, 207 m long, a 2 m alley every 50 m):");
        let _ = writeln!(
            out,
            "{:<20} {:>6} {:>6} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}",
            "field",
            "rows",
            "alleys",
            "blocks",
            "queries",
            "mean_us",
            "p50_us",
            "p99_us",
            "success"
        );
        for s in &report.scaling {
            let _ = writeln!(
                out,
                "{:<20} {:>6} {:>6} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}",
                s.field,
                s.rows,
                s.alleys,
                s.blocks,
                s.queries,
                num(s.time_us.mean, 3),
                num(s.time_us.p50, 3),
                num(s.time_us.p99, 3),
                pct(s.success_rate),
            );
        }
    }
}
