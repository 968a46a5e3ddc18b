//! The DQN learns: a short training run on the paper's environment with 5 rows.
//!
//! It runs single-threaded (`.cargo/config.toml` sets RAYON_NUM_THREADS=1 for cargo's runs):
//! candle's CPU matmul is faster so for networks this small.

use furrow::rl::EnvConfig;
use furrow::rl::dqn::{DqnConfig, Trainer, evaluate};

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
