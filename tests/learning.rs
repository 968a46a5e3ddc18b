//! The DQN learns: short training runs on the paper's environment with 5 rows, in the paper's
//! formulation and in furrow's goal-relative one.
//!
//! It runs single-threaded (`.cargo/config.toml` sets RAYON_NUM_THREADS=1 for cargo's runs):
//! candle's CPU matmul is faster so for networks this small.

use furrow::rl::dqn::{DqnConfig, Trainer, evaluate};
use furrow::rl::{EnvConfig, Formulation};

#[test]
fn a_short_training_run_learns_a_five_row_field() {
    let env = EnvConfig::new(5);
    let mut trainer = Trainer::new(DqnConfig::compact(5), env).expect("trainer");
    let started = std::time::Instant::now();
    let mut episodes = Vec::new();
    while trainer.steps() < 70_000 {
        if let Some(log) = trainer.step().expect("step") {
            episodes.push(log);
        }
    }
    // Greedy, on episodes the training never drew.
    let rate = evaluate(&trainer.agent, env, 500, 1_000_000).expect("evaluates");
    eprintln!(
        "{} episodes, {} steps in {:.1} s; greedy success {:.1}%",
        episodes.len(),
        trainer.steps(),
        started.elapsed().as_secs_f64(),
        100.0 * rate
    );
    assert!(rate >= 0.9, "greedy success {rate}");
    // The log is whole: every episode counted, rewards higher at the end than at the start.
    assert!(episodes.windows(2).all(|w| w[1].episode == w[0].episode + 1));
    let mean = |s: &[furrow::rl::dqn::EpisodeLog]| {
        s.iter().map(|e| f64::from(e.reward)).sum::<f64>() / s.len() as f64
    };
    let k = episodes.len() / 10;
    assert!(mean(&episodes[episodes.len() - k..]) > mean(&episodes[..k]) + 10.0);
}

#[test]
fn the_relative_formulation_learns_five_rows_and_holds_on_thirty() {
    // Its input and output do not depend on the field's size, so a policy learnt on 5 rows
    // plans on 30 it never saw (the planner still refuses fields wider than the training).
    let config = DqnConfig {
        formulation: Formulation::Relative,
        epsilon_steps: 8_000,
        ..DqnConfig::compact(30)
    };
    let mut trainer = Trainer::new(config, EnvConfig::new(5)).expect("trainer");
    while trainer.steps() < 25_000 {
        trainer.step().expect("step");
    }
    let five = evaluate(&trainer.agent, EnvConfig::new(5), 500, 1_000_000).expect("evaluates");
    let thirty = evaluate(&trainer.agent, EnvConfig::new(30), 500, 1_000_000).expect("evaluates");
    eprintln!("greedy success: {:.1}% on 5 rows, {:.1}% on 30", 100.0 * five, 100.0 * thirty);
    assert!(five >= 0.95 && thirty >= 0.9, "{five} {thirty}");
}

#[test]
fn furrow_train_writes_a_checkpoint_a_log_and_curves_and_never_overwrites() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("tiny.safetensors");
    let svg = dir.path().join("curves.svg");
    let (out_arg, svg_arg) = (out.to_str().expect("utf-8"), svg.to_str().expect("utf-8"));
    let args = [
        "train",
        "--from",
        "3",
        "--to",
        "5",
        "--step",
        "2",
        "--stage-steps",
        "600",
        "--out",
        out_arg,
        "--plot",
        svg_arg,
    ];
    let run = crate::support::furrow(&args, "");
    let text = crate::support::stdout(&run);
    assert_eq!(run.status.code(), Some(0), "{text}{}", crate::support::stderr(&run));
    assert!(text.contains("trained 1200 steps"), "{text}");
    assert!(out.exists() && dir.path().join("tiny.json").exists());
    let csv = std::fs::read_to_string(dir.path().join("tiny.csv")).expect("log");
    assert!(csv.starts_with(furrow::rl::curves::CSV_HEADER));
    assert!(csv.lines().count() > 10, "{csv}");
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("success rate"));
    let sidecar = std::fs::read_to_string(dir.path().join("tiny.json")).expect("sidecar");
    assert!(sidecar.contains("\"stage\": 2"), "{sidecar}");

    let again = crate::support::furrow(&args, "");
    assert_eq!(again.status.code(), Some(1));
    assert!(crate::support::stderr(&again).contains("exists; resume it with --resume"));
    // Resuming a finished run trains nothing more and keeps the log.
    let resumed = crate::support::furrow(&["train", "--resume", out_arg, "--out", out_arg], "");
    assert_eq!(resumed.status.code(), Some(0), "{}", crate::support::stderr(&resumed));
    assert_eq!(std::fs::read_to_string(dir.path().join("tiny.csv")).expect("log"), csv);

    // `furrow bench --model` runs the new model beside the shipped planners, validated.
    let field = dir.path().join("five.yaml");
    std::fs::write(
        &field,
        "name: five\nrows: 5\nrow_spacing_m: 0.76\nrow_length_m: 50.0\nouter_lanes: false\n",
    )
    .expect("field written");
    let field = field.to_str().expect("utf-8");
    let bench = ["bench", "--field", field, "--queries", "50", "--scale-queries", "0", "--json"];
    let out = crate::support::furrow(&[&bench[..], &["--model", out_arg]].concat(), "");
    assert_eq!(out.status.code(), Some(0), "{}", crate::support::stderr(&out));
    let report: serde_json::Value =
        serde_json::from_str(&crate::support::stdout(&out)).expect("JSON report");
    let rows = report["planners"].as_array().expect("planners");
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[5]["planner"], "dqn:tiny");
    assert!(rows.iter().all(|r| r["invalid"] == 0), "{rows:?}");
    let missing = dir.path().join("none.safetensors");
    let out = crate::support::furrow(
        &[&bench[..], &["--model", missing.to_str().expect("utf-8")]].concat(),
        "",
    );
    assert_eq!(out.status.code(), Some(3));
    assert!(crate::support::stderr(&out).contains("none.safetensors"));
}
