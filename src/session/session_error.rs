//! Why a run could not be made: a journal, a record or an output that cannot be made or
//! read, or a robot that is not ready. Each says what to do, in its own words.

use crate::files::OutputError;
use crate::sim::journal::JournalError;
use crate::sim::sample_log::SampleLogError;

#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The journal cannot be made, resumed or written.
    #[error("{0}")]
    Journal(#[from] JournalError),
    /// The sample log cannot be made or resumed.
    #[error("{0}")]
    SampleLog(#[from] SampleLogError),
    /// The telemetry trace or the MCAP file cannot be made.
    #[error("{0}")]
    Records(String),
    /// An output is not where it may be written (an input, another output, not writable).
    #[error("{0}")]
    Output(#[from] OutputError),
    /// The robot file, or the robot, is not ready to run.
    #[error("{0}")]
    Robot(String),
}
