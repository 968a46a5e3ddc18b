//! Probe: how well the compact DQN learns an environment of ROWS rows in STEPS steps
//! (`cargo run --release --example dqn_probe -- ROWS STEPS [MAX_ROWS]`).

use furrow::rl::EnvConfig;
use furrow::rl::dqn::{DqnConfig, Trainer, evaluate};

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let rows = args.first().copied().unwrap_or(10) as u32;
    let steps = args.get(1).copied().unwrap_or(100_000) as usize;
    let max_rows = args.get(2).copied().unwrap_or(u64::from(rows)) as u32;
    let env = EnvConfig::new(rows);
    let config = DqnConfig { epsilon_steps: steps / 3, ..DqnConfig::compact(max_rows) };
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
