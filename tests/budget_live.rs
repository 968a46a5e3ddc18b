//! A live run against its mission's budget: the time to spare on every sample's line, a
//! projected finish past the budget said at once, and the plan that keeps it previewed in
//! the replan box and taken (`b`, `fit` headless) as one journaled directive that a resume
//! replays.

use furrow::live::{Candidate, RunCommand, Update};
use furrow::mission::{Budget, Mission};
use furrow::program;
use furrow::sim::journal::Journal;
use furrow::sim::{Report, SampleStatus};
use furrow::timing::ESTIMATE_TOLERANCE;

use crate::operate::header;
use crate::support::mission;

/// The demo mission with a time budget of `budget_s`.
fn demo(budget_s: f64) -> Mission {
    Mission { budget: Some(Budget::DurationS(budget_s)), ..mission("missions/demo.mission") }
}

/// A live run of `m` as fast as it goes (see [`crate::operate::live_with`]).
fn live(
    m: Mission,
    journal: Journal,
    answer: impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static,
) -> (Report, Vec<Update>) {
    crate::operate::live_with(m, 10.0, journal, answer)
}

/// Seconds in a duration as furrow writes it: `5 min 37 s`, `1 h 02 min`, `40 s`.
fn seconds(text: &str) -> f64 {
    let words: Vec<&str> = text.split(' ').collect();
    words
        .chunks(2)
        .map(|pair| {
            let n: f64 = pair[0].parse().expect(text);
            n * match pair.get(1) {
                Some(&"h") => 3600.0,
                Some(&"min") => 60.0,
                Some(&"s") => 1.0,
                _ => panic!("{text}"),
            }
        })
        .sum()
}

fn logged(updates: &[Update]) -> Vec<(f64, String)> {
    updates
        .iter()
        .filter_map(|u| match u {
            Update::Log(t, text) => Some((*t, text.clone())),
            _ => None,
        })
        .collect()
}

#[test]
fn a_run_within_its_budget_says_the_time_to_spare_on_each_sample_and_is_never_over() {
    let m = demo(600.0);
    let estimate_s = program::compile(&m).totals.duration_s;
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let (report, updates) = live(m, journal, |_| Vec::new());
    let lines = logged(&updates);
    let samples: Vec<&String> =
        lines.iter().map(|(_, t)| t).filter(|t| t.starts_with("sample ")).collect();
    assert_eq!(samples.len(), 4, "{lines:?}");
    // Each says the finish the run then projects, which is where it ends (within the
    // estimate's tolerance), and what that leaves of the budget.
    let took_s = report.totals.sim_time_s;
    for line in &samples {
        let (_, rest) = line.split_once("; budget 10 min 00 s: ETA ").expect(line);
        let (eta, margin) = rest.split_once(", ").expect(line);
        let eta_s = seconds(eta);
        assert!((eta_s - took_s).abs() <= ESTIMATE_TOLERANCE * took_s, "{line}: {took_s} s");
        assert_eq!(margin, format!("{} to spare", furrow::units::duration(600.0 - eta_s)));
    }
    assert!(lines.iter().all(|(_, t)| !t.contains("OVER BUDGET")), "{lines:?}");
    // Every snapshot projects the finish: at the start, the estimate, and that is the run's
    // time within the estimate's tolerance.
    let projected: Vec<f64> = updates
        .iter()
        .filter_map(|u| match u {
            Update::Snapshot(s) => s.budget.map(|b| b.projected()),
            _ => None,
        })
        .collect();
    assert!(projected.len() >= 4, "{}", projected.len());
    let first = projected[0];
    assert!((first - estimate_s).abs() < 1.0, "{first} against the estimate {estimate_s}");
    assert!((first - took_s).abs() <= ESTIMATE_TOLERANCE * took_s, "{first} against {took_s}");
}

/// Answers an over-budget run: asks for a preview at the alert, takes the plan that keeps
/// the budget once one is shown, pauses after its replan, and then resumes (or, when
/// `leave`, quits).
fn keep_the_budget(leave: bool) -> impl FnMut(&Update) -> Vec<RunCommand> + Send + 'static {
    let (mut fitted, mut replanned, mut left) = (false, false, false);
    move |update| match update {
        Update::Log(_, t) if t.starts_with("OVER BUDGET") && !fitted => {
            vec![RunCommand::PreviewReplan]
        }
        Update::Snapshot(s) if !fitted && s.candidate.as_ref().is_some_and(|c| c.fit.is_some()) => {
            fitted = true;
            vec![RunCommand::FitBudget]
        }
        Update::Log(_, t) if t.starts_with("replanned") && !replanned => {
            replanned = true;
            vec![RunCommand::Pause]
        }
        Update::Snapshot(s) if s.paused && replanned && !left => {
            left = true;
            if leave {
                vec![RunCommand::Detach(furrow::sim::Detach::Quit)]
            } else {
                vec![RunCommand::Resume]
            }
        }
        _ => Vec::new(),
    }
}

#[test]
fn a_run_over_its_budget_says_so_at_once_and_the_plan_that_keeps_it_is_shown_and_taken() {
    // The demo's estimate is 5 min 37 s: 3 min cannot hold its four samples.
    let budget_s = 180.0;
    let dir = tempfile::tempdir().expect("tempdir");
    let path = |name: &str| dir.path().join(name);
    let journal = Journal::create(&path("kept.jsonl"), &header()).expect("journal");
    let (report, updates) = live(demo(budget_s), journal, keep_the_budget(false));
    let lines = logged(&updates);
    let (alert_s, alert) = lines.iter().find(|(_, t)| t.starts_with("OVER BUDGET")).expect("alert");
    assert!(
        alert.contains("budget 3 min 00 s: ETA 5 min") && alert.contains(" over; p shows"),
        "{alert}"
    );
    assert!(*alert_s < 1.0, "said at once, not at {alert_s} s");
    // The preview shows the plan that keeps the budget: the samples it leaves out, and a
    // finish within it.
    let candidate: Candidate = updates
        .iter()
        .find_map(|u| match u {
            Update::Snapshot(s) => s.candidate.as_deref().filter(|c| c.fit.is_some()).cloned(),
            _ => None,
        })
        .expect("a candidate with a plan that keeps the budget");
    let fit = candidate.fit.as_ref().expect("a fit");
    assert!(!fit.left_out.is_empty() && fit.planned + fit.left_out.len() == 4, "{fit:?}");
    assert!(!fit.budget.over() && fit.eta_s <= budget_s, "{fit:?}");
    // Taken: the samples it left out are skipped, saying why, the rest sampled, and the run
    // finishes within the budget (the estimate's tolerance).
    let left_out: Vec<usize> = fit.left_out.iter().map(|&(i, _)| i).collect();
    for s in &report.samples {
        match &s.status {
            SampleStatus::Skipped { why } => {
                assert!(left_out.contains(&s.index), "{s:?} / {left_out:?}");
                assert_eq!(why, "left out to keep the budget of 3 min 00 s");
            }
            other => assert!(matches!(other, SampleStatus::Ok { .. }), "{other:?}"),
        }
    }
    assert_eq!(report.totals.skipped, left_out.len(), "{report:#?}");
    let took_s = report.totals.sim_time_s;
    assert!(took_s <= budget_s * (1.0 + ESTIMATE_TOLERANCE), "{took_s} s");
    assert!(lines.iter().any(|(_, t)| t.starts_with("within the budget again: ")), "{lines:?}");
    assert!(lines.iter().any(|(_, t)| t == "operator: leave out what the budget cannot hold"));
    let text = std::fs::read_to_string(path("kept.jsonl")).expect("journal");
    assert_eq!(text.matches("\"command\":\"fit\"").count(), 1, "{text}");
    // A run left after the fit resumes, from its journal, to exactly the run never left.
    let journal = Journal::create(&path("left.jsonl"), &header()).expect("journal");
    let (left, _) = live(demo(budget_s), journal, keep_the_budget(true));
    assert!(left.detached.is_some(), "{left:#?}");
    let (journal, _) = Journal::resume(&path("left.jsonl"), &header()).expect("resumes");
    let (resumed, _) = live(demo(budget_s), journal, |_| Vec::new());
    assert_eq!(resumed, report);
    let journal_lines = crate::operate::lines;
    assert_eq!(journal_lines(&path("left.jsonl")), journal_lines(&path("kept.jsonl")));
}

#[test]
fn a_fit_when_the_plan_keeps_the_budget_leaves_nothing_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    let journal = Journal::create(&dir.path().join("j.jsonl"), &header()).expect("journal");
    let mut asked = false;
    let (report, updates) = live(demo(600.0), journal, move |u| match u {
        Update::Log(_, t) if t.starts_with("sample 1/4") && !asked => {
            asked = true;
            vec![RunCommand::FitBudget]
        }
        _ => Vec::new(),
    });
    assert_eq!(report.totals.ok, 4, "{report:#?}");
    let lines = logged(&updates);
    let replanned = lines.iter().find(|(_, t)| t.starts_with("replanned")).expect("a replan");
    assert!(
        replanned.1.ends_with("; the plan keeps the budget; nothing left out"),
        "{replanned:?}"
    );
}

#[test]
fn headless_the_input_line_fit_keeps_the_budget() {
    // `fit` on standard input is the UI's `b`: journaled, carried out where the robot stops
    // (here nothing is left out: the demo keeps 10 min).
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string("missions/demo.mission").expect("demo");
    let path = dir.path().join("demo.mission");
    std::fs::write(&path, format!("{text}budget 10 min\n")).expect("written");
    let file = path.to_str().expect("utf-8");
    let out = crate::support::furrow(&["run", file, "--headless", "--speed", "50"], "fit\n");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("operator: leave out what the budget cannot hold"), "{stdout}");
    assert!(stdout.contains("; the plan keeps the budget; nothing left out"), "{stdout}");
    let journal = std::fs::read_to_string(dir.path().join("runs/demo.journal.jsonl"));
    assert!(journal.expect("journal").contains("\"command\":\"fit\""));
}
