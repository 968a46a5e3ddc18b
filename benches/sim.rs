//! The simulator: one MPC solve (horizon 10), and a whole 100-sample mission on the paper's
//! field. Each iteration checks its result; `furrow sim` prints the real-time factor.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use furrow::control::{Command, ControlConfig, Limits, mpc};
use furrow::mission;
use furrow::program;
use furrow::robot::Robot;
use furrow::sim::{self, SimConfig};

fn mpc_solve(c: &mut Criterion) {
    let config = ControlConfig::default();
    let limits = Limits::of(&Robot::AMIGA);
    let input = mpc::MpcInput {
        lateral_m: 0.04,
        heading_rad: -0.02,
        previous: Command { speed_mps: 0.8, yaw_rate_rps: 0.01 },
        speed_ref_mps: vec![1.0; config.mpc.horizon],
        forward: true,
    };
    c.bench_function("mpc/solve-horizon-10", |b| {
        b.iter(|| {
            let command =
                mpc::solve(&config.mpc, &limits, config.dt_s, black_box(&input)).expect("solves");
            assert!(command.yaw_rate_rps < 0.0);
            command
        })
    });
}

fn mission_100(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fixtures/paper-65-100.mission");
    let m = mission::check_file(&path).mission.expect("the fixture is clean");
    let p = program::compile(&m);
    let config = SimConfig::default();
    let mut group = c.benchmark_group("sim");
    group.sample_size(10);
    group.bench_function("paper-65-100-samples", |b| {
        b.iter(|| {
            let report = sim::simulate(&m, &p, &config, |_| {});
            assert_eq!(report.totals.ok, 100);
            report.totals.sim_time_s
        })
    });
    group.finish();
}

criterion_group!(benches, mpc_solve, mission_100);
criterion_main!(benches);
