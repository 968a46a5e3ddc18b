//! The dry run: a compiled [`Program`] executed on a simulated robot with the paper's
//! controllers, checked for crop safety, headland containment and sample accuracy.
//!
//! Architecture invariant: the simulator knows nothing of mission syntax. It reads a
//! [`Program`] (phases) and the [`Mission`]'s field and robot profile, and drives a
//! [`Vehicle`]; nothing here parses, plans or prints.

pub mod clock;
pub mod journal;
mod recorder;
mod report;
pub mod run_paths;
mod runner;
pub mod sample_log;

pub mod vehicle;

use serde::Serialize;

use crate::control::ControlConfig;
use crate::mission::Mission;
use crate::program::Program;

pub use recorder::Recorder;
pub use report::{
    Failure, PhaseReport, Report, SampleReport, SampleStatus, Totals, event_line, render_recap,
};
pub use runner::{
    After, Detach, Directive, Event, ReplanReport, Status, Supervisor, Taking, run, supervise,
    supervise_after,
};
pub use vehicle::{
    BodyVelocity, GpsState, LinkState, Noise, SampleSite, SimVehicle, Vehicle, start_pose,
};

/// How to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimConfig {
    pub control: ControlConfig,
    pub noise: Noise,
    /// Seed of every random draw: the same seed gives the same run, bit for bit.
    pub seed: u64,
    /// The robot must stop this close to a sample's y, in its lane, to sample it.
    pub sample_tol_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            control: ControlConfig::default(),
            noise: Noise::default(),
            seed: 1,
            sample_tol_m: 0.05,
        }
    }
}

/// Simulates `program` (compiled from `mission`) on a [`SimVehicle`] at the mission's start.
pub fn simulate(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    on_event: impl FnMut(&Event),
) -> Report {
    let mut vehicle = SimVehicle::at_start(mission, config.noise, config.seed);
    run(mission, program, config, &mut vehicle, on_event)
}
