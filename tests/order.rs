//! The order people ask for: `sequence` (a bag order), `sequence first`, and a `budget`;
//! kept by every order (as listed, nearest, fastest) and by a replan, in both syntaxes.

use furrow::mission::{Budget, Mission, Source, check};
use furrow::program::{Outcome, Program, Replan, compile, compile_part, over_budget};
use rand::{Rng, SeedableRng};

use crate::support::{furrow, stderr, stdout};

/// A checked mission from the mission language's text.
fn mission(text: &str) -> Mission {
    let checked = check(Source::new("order.mission", text.to_string()));
    checked.mission.unwrap_or_else(|| panic!("{:#?}", checked.diagnostics))
}

/// `n` labelled samples at random on `field` (s1, s2, ...), as mission lines.
fn samples(field: &str, n: usize, seed: u64) -> String {
    let f = furrow::field::resolve(field).expect("shipped");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut seen = std::collections::HashSet::new();
    let mut text = String::new();
    while seen.len() < n {
        let row = rng.random_range(1..=f.rows());
        let y = (rng.random_range(0.0..f.row_length_m()) * 10.0).round() / 10.0;
        let blocked = [row, row - 1].iter().all(|&l| !f.has_lane(l) || f.drive_blocked(l, y, y));
        if !blocked && seen.insert((row, (y * 10.0) as i64)) {
            text.push_str(&format!("sample row {row} at {y} m as \"s{}\"\n", seen.len()));
        }
    }
    text
}

/// The labels of the samples in the program's visiting order.
fn visited(program: &Program, mission: &Mission) -> Vec<String> {
    program
        .steps
        .iter()
        .map(|s| mission.samples[s.sample].label.clone().expect("labelled"))
        .collect()
}

/// Whether `order` keeps `sequence` (each after the one before), and with `first`, has its
/// samples before every other.
fn keeps(order: &[String], sequence: &[&str], first: bool) -> bool {
    let at = |l: &str| order.iter().position(|o| o == l).expect("visited");
    let in_order = sequence.windows(2).all(|w| at(w[0]) < at(w[1]));
    in_order && (!first || sequence.iter().all(|l| at(l) < sequence.len()))
}

#[test]
fn every_order_keeps_the_sequences_and_the_first_samples() {
    for (field, n, seed) in [("paper-65", 10, 1), ("iowa-corn", 30, 2), ("paper-65", 60, 3)] {
        for order in ["nearest", "fastest"] {
            let text = format!(
                "mission \"bags\" on field \"{field}\"\norder {order}\nstart at lane 2, 0 m, heading up\n\
                 finish at start\n{}sequence first \"s5\", \"s2\"\nsequence \"s9\", \"s1\", \"s7\"\n\
                 sequence \"s3\", \"s10\"\n",
                samples(field, n, seed)
            );
            let m = mission(&text);
            assert_eq!(m.sequences.len(), 3);
            let program = compile(&m);
            assert!(program.steps.iter().all(|s| matches!(s.outcome, Outcome::Planned(_))));
            let order_seen = visited(&program, &m);
            assert_eq!(order_seen.len(), n);
            assert!(keeps(&order_seen, &["s5", "s2"], true), "{field} {order}: {order_seen:?}");
            assert!(keeps(&order_seen, &["s9", "s1", "s7"], false), "{order_seen:?}");
            assert!(keeps(&order_seen, &["s3", "s10"], false), "{order_seen:?}");
            // Exact up to 12 samples: the order costs something, never less than none.
            if order == "fastest" && n <= 12 {
                let free = compile(&Mission { sequences: Vec::new(), ..m.clone() });
                let (kept, free) = (program.tour.expect("tour"), free.tour.expect("tour"));
                assert!(kept.proven_optimal && kept.cost >= free.cost - 1e-9);
            }
        }
    }
}

#[test]
fn a_replan_keeps_the_sequences_over_the_samples_left() {
    let text = format!(
        "mission \"bags\" on field \"paper-65\"\norder fastest\nstart at lane 2, 0 m, heading up\n\
         {}sequence first \"s4\", \"s2\", \"s6\"\nsequence \"s8\", \"s1\"\n",
        samples("paper-65", 20, 9)
    );
    let m = mission(&text);
    // s4 is done: s2 and s6 still come first, in that order.
    let label = |l: &str| m.samples.iter().position(|s| s.label.as_deref() == Some(l));
    let done = label("s4").expect("s4");
    let what = Replan { samples: (0..20).filter(|&i| i != done).collect(), ..Replan::all(&m) };
    let program = compile_part(&m, &what);
    let order_seen = visited(&program, &m);
    assert_eq!(order_seen.len(), 19);
    assert!(keeps(&order_seen, &["s2", "s6"], true), "{order_seen:?}");
    assert!(keeps(&order_seen, &["s8", "s1"], false), "{order_seen:?}");
}

#[test]
fn the_mission_language_and_yaml_say_the_same_sequences_and_budget() {
    let dsl = mission(
        "mission \"bags\" on field \"demo-8\"\norder nearest\nstart at lane 1, 0 m, heading up\n\
         budget 1.5 h\nsample row 3 at 12 m as \"a\"\nsample row 6 at 27.5 m as \"b\"\n\
         sample row 4 at 5 m as \"c\"\nsequence first \"c\"\nsequence \"b\", \"a\"\n",
    );
    let yaml = check(Source::new(
        "order.yaml",
        "mission: bags\nfield: demo-8\norder: nearest\nstart: { lane: 1, y_m: 0, heading: up }\n\
         max_duration_s: 5400\nsamples:\n  - { row: 3, y_m: 12, label: a }\n\
         \x20 - { row: 6, y_m: 27.5, label: b }\n  - { row: 4, y_m: 5, label: c }\n\
         sequences:\n  - first: [c]\n  - [b, a]\n"
            .to_string(),
    ));
    let yaml = yaml.mission.unwrap_or_else(|| panic!("{:#?}", yaml.diagnostics));
    assert_eq!(dsl, yaml);
    assert_eq!(dsl.budget, Some(Budget::DurationS(5400.0)));
    assert_eq!(visited(&compile(&dsl), &dsl), ["c", "b", "a"]);
}

#[test]
fn fmt_and_convert_keep_sequences_and_budgets() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bags.mission");
    let text = "mission \"bags\" on field \"demo-8\"\norder nearest\nstart at lane 1, 0 m, heading up\n\
                budget   40 min\nsample row 3 at 12 m as \"a\"\nsample row 6 at 27.5 m as \"b\"\n\
                sequence  first \"b\",\"a\"  # bag order\n";
    std::fs::write(&path, text).expect("written");
    let p = path.to_str().expect("utf-8");
    let fmt = furrow(&["fmt", "--check", p], "");
    assert_eq!(fmt.status.code(), Some(1), "not yet formatted");
    assert!(furrow(&["fmt", p], "").status.success());
    let formatted = std::fs::read_to_string(&path).expect("read");
    assert!(formatted.contains("\nbudget 40 min\n"), "{formatted}");
    assert!(formatted.contains("\nsequence first \"b\", \"a\"  # bag order\n"), "{formatted}");
    let yaml = furrow(&["convert", p, "--to", "yaml"], "");
    let yaml_text = stdout(&yaml);
    assert!(yaml_text.contains("max_duration_s: 2400"), "{yaml_text}");
    let yaml_path = dir.path().join("bags.yaml");
    std::fs::write(&yaml_path, &yaml_text).expect("written");
    let back = furrow(&["convert", yaml_path.to_str().expect("utf-8"), "--to", "dsl"], "");
    let back = stdout(&back);
    assert!(
        back.contains("budget 2400 s") && back.contains("sequence first \"b\", \"a\""),
        "{back}"
    );
    let valid = |name: &str, text: String| {
        let c = check(Source::new(name, text));
        c.mission.unwrap_or_else(|| panic!("{name}: {:#?}", c.diagnostics))
    };
    let (from_yaml, from_dsl) = (valid("bags.yaml", yaml_text), valid("bags.mission", formatted));
    assert_eq!(from_yaml, from_dsl);
}

#[test]
fn over_budget_says_which_samples_fit_and_they_do() {
    let head = "mission \"budget\" on field \"paper-65\"\norder fastest\n\
                start at lane 2, 0 m, heading up\nfinish at start\n";
    let all = samples("paper-65", 20, 4);
    let m = mission(&format!("{head}budget 30 min\n{all}"));
    let program = compile(&m);
    assert!(program.totals.duration_s > 1800.0, "the test needs a mission over 30 min");
    let over = over_budget(&m, &program).expect("over its budget");
    assert!(!over.fit.is_empty() && !over.left_out.is_empty());
    assert_eq!(over.fit.len() + over.left_out.len(), 20);
    // The samples that fit, alone, keep the budget.
    let kept: String = all
        .lines()
        .enumerate()
        .filter(|(i, _)| over.fit.contains(i))
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let smaller = mission(&format!("{head}budget 30 min\n{kept}"));
    let program = compile(&smaller);
    assert!(program.totals.duration_s <= 1800.0, "{} s", program.totals.duration_s);
    assert_eq!(over_budget(&smaller, &program), None);
    // And a distance budget is checked in metres.
    let m = mission(&format!("{head}budget 100 m\n{all}"));
    let over = over_budget(&m, &compile(&m)).expect("over 100 m");
    assert!(matches!(over.budget, Budget::LengthM(100.0)) && over.needed > 100.0);
}

#[test]
fn check_refuses_a_mission_over_its_budget_and_names_what_to_leave_out() {
    let out = furrow(&["check", "tests/bad_missions/over_budget.mission"], "");
    assert_eq!(out.status.code(), Some(1));
    let text = stderr(&out);
    assert!(text.contains("over its budget of 3 min 00 s"), "{text}");
    assert!(text.contains("samples fit") && text.contains("leave out \"plot-"), "{text}");
    let run = furrow(&["sim", "tests/bad_missions/over_budget.mission"], "");
    assert_eq!(run.status.code(), Some(1), "not run: {}", stderr(&run));
}

#[test]
fn check_says_what_a_mission_that_checks_will_do_and_plan_says_the_budget_left() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string("tests/bad_missions/over_budget.mission")
        .expect("mission")
        .replace("budget 3 min", "budget 45 min");
    let path = dir.path().join("kept.mission");
    std::fs::write(&path, text).expect("written");
    let file = path.to_str().expect("utf-8");
    let out = furrow(&["check", file, "missions/demo.mission"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let lines: Vec<String> =
        String::from_utf8_lossy(&out.stdout).lines().map(String::from).collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(lines[0].starts_with(&format!("{file}: 5 samples: 5 planned; ")), "{lines:?}");
    assert!(lines[0].contains("; est. ") && lines[0].contains("; budget 45 min 00 s, "));
    assert!(lines[0].ends_with(" left"), "{lines:?}");
    assert!(
        lines[1].starts_with("missions/demo.mission: 4 samples") && !lines[1].contains("budget")
    );
    // --quiet: nothing for a mission that checks.
    let quiet = furrow(&["check", "--quiet", file], "");
    assert_eq!(quiet.status.code(), Some(0));
    assert!(quiet.stdout.is_empty() && quiet.stderr.is_empty());
    // A broken mission gets its diagnostics and no line; a plan says the budget too.
    let broken = furrow(&["check", "tests/bad_missions/over_budget.mission"], "");
    assert!(broken.stdout.is_empty(), "{}", String::from_utf8_lossy(&broken.stdout));
    let plan = furrow(&["plan", file], "");
    let plan_text = String::from_utf8_lossy(&plan.stdout);
    let totals = plan_text.lines().find(|l| l.starts_with("5 samples: ")).expect("totals");
    assert!(totals.contains("; budget 45 min 00 s, ") && totals.ends_with(" left"), "{plan_text}");
}

#[test]
fn order_fastest_refuses_more_samples_than_a_matrix_holds() {
    let rows: String = (0..2001)
        .map(|i| format!("sample row {} at {} m\n", 1 + i % 65, (i / 65) as f64 * 6.0))
        .collect();
    let text = format!(
        "mission \"big\" on field \"paper-65\"\norder fastest\nstart at lane 2, 0 m, heading up\n{rows}"
    );
    let checked = check(Source::new("big.mission", text));
    assert!(checked.mission.is_none());
    let said: Vec<String> = checked.diagnostics.iter().map(|d| d.to_string()).collect();
    assert!(said.iter().any(|d| d.contains("orders at most 2000 samples")), "{said:?}");
}

#[test]
fn the_tour_settings_choose_the_search_and_the_same_settings_the_same_tour() {
    let head =
        "mission \"t\" on field \"paper-65\"\norder fastest\nstart at lane 2, 0 m, heading up\n";
    let body = samples("paper-65", 40, 5);
    let default = mission(&format!("{head}{body}"));
    assert_eq!(default.tour, furrow::planner::tour::TourOptions { seed: 1, rounds: 3000 });
    let set = mission(&format!("{head}tour seed 9, rounds 20\n{body}"));
    assert_eq!(set.tour, furrow::planner::tour::TourOptions { seed: 9, rounds: 20 });
    let tour = compile(&set).tour.expect("tour");
    assert_eq!(tour.rounds, 20);
    assert_eq!(compile(&set).tour, Some(tour), "the same settings, the same tour");
    let yaml =
        "mission: t\nfield: paper-65\norder: fastest\nstart: { lane: 2, y_m: 0, heading: up }\n\
                tour: { seed: 9, rounds: 20 }\nsamples: []\n"
            .to_string();
    let yaml = check(Source::new("t.yaml", yaml)).mission.expect("valid");
    assert_eq!(yaml.tour, set.tour);
    // Out of range, and without a tour to set.
    let bad = check(Source::new("t.mission", format!("{head}tour rounds -1\n{body}")));
    assert!(bad.mission.is_none(), "{:#?}", bad.diagnostics);
    let unused = check(Source::new(
        "t.mission",
        format!("{}tour seed 2\n{body}", head.replace("order fastest", "order nearest")),
    ));
    let said: Vec<String> = unused.diagnostics.iter().map(|d| d.to_string()).collect();
    assert!(unused.mission.is_some() && said.iter().any(|d| d.contains("no effect")), "{said:?}");
}
