//! Probe: how well the compact DQN learns an environment of ROWS rows in STEPS steps
//! (`cargo run --release --example dqn_probe -- ROWS STEPS [MAX_ROWS] [paper|relative]`).

use furrow::rl::dqn::{DqnConfig, Trainer, evaluate};
use furrow::rl::{EnvConfig, Formulation};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default)
    };
    let rows = number(0, 10) as u32;
    let steps = number(1, 100_000) as usize;
    let max_rows = number(2, u64::from(rows)) as u32;
    let formulation = match args.get(3).map(String::as_str) {
        Some("relative") => Formulation::Relative,
        _ => Formulation::Paper,
    };
    let env = EnvConfig::new(rows);
    let config =
        DqnConfig { epsilon_steps: steps / 3, formulation, ..DqnConfig::compact(max_rows) };
    let mut trainer = Trainer::new(config, env).expect("trainer");
    let started = std::time::Instant::now();
    let mut next = steps / 5;
    while trainer.steps() < steps {
        trainer.step().expect("step");
        if trainer.steps() == next {
            let rate = evaluate(&trainer.agent, env, 300, 1_000_000).expect("evaluates");
            println!(
                "{rows} rows, {} steps, {:.0} s: greedy {:.1}%",
                next,
                started.elapsed().as_secs_f64(),
                100.0 * rate
            );
            next += steps / 5;
        }
    }
}
