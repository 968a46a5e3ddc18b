//! furrow: mission-scripting engine and terminal UI for crop-row field robots.
//!
//! The pipeline, one module per stage (see ARCHITECTURE.md):
//! [`field`] (rows, lanes, alleys, blocks) -> [`planner`] (the planners, the plan contract
//! and its validator) -> [`batch`] (the plan-query JSON lines contract) -> [`bench`] (the
//! paper's Table 1 and beyond).

pub mod batch;
pub mod bench;
pub mod field;
pub mod planner;
