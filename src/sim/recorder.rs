//! What records a run beside its journal (a telemetry trace, an MCAP file): it sees every
//! event and every tick, through the journal it is attached to, and is finished with the run.
//! The simulator only calls it; the recorders themselves live above (`crate::records`).

use super::{Event, Status};

/// A record of a run kept beside its journal. An error stops the run as a journal error
/// does: the robot brakes to rest and the run is left, to be resumed.
pub trait Recorder: Send + std::fmt::Debug {
    /// An event, with the run's status as it happened.
    fn event(&mut self, event: &Event, status: &Status<'_>) -> Result<(), String>;
    /// One tick (a control period, or a sample's dwell).
    fn tick(&mut self, status: &Status<'_>) -> Result<(), String>;
    /// The run is over or left: everything is written and the files completed.
    fn finish(&mut self) -> Result<(), String>;
}
