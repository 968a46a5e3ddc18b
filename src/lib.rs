//! furrow: mission-scripting engine and terminal UI for crop-row field robots.
//!
//! The pipeline, one module per stage (see ARCHITECTURE.md):
//! [`field`] (rows, lanes, alleys, blocks) and [`robot`] (the profile, its footprint, how
//! deep a row switch reaches) -> [`planner`] (the planners, the plan contract
//! and its validator) -> [`batch`] (the plan-query JSON lines contract) -> [`bench`] (the
//! paper's Table 1 and beyond); [`gis`] (fields from GIS files, and back as GeoJSON); [`mission`] (what operators write) -> [`program`] (planner
//! calls and controller phases) -> [`sim`] (the runner, on a simulated robot) -> [`live`] (a
//! run on its own thread, paced, commanded, journaled; [`records`] traces it and writes its
//! MCAP file) -> [`session`] (a run as one thing: its vehicle, the simulator or a real
//! robot, and its records) -> [`tui`] (the terminal UI). [`cli`]
//! is the `furrow` command's edge, the one module that prints.
//!
//! Planning one query on the paper's field:
//!
//! ```
//! use furrow::field::{Field, builtin};
//! use furrow::planner::{Goal, Heading, LanePose, PlannerKind, Query, validate};
//! use furrow::robot::Robot;
//!
//! let field = Field::from_yaml_str(builtin::yaml("paper-65").unwrap(), "paper-65")?;
//! // The robot decides which row switches headland obstacles obstruct.
//! let robot = Robot::AMIGA;
//! let planner = PlannerKind::Astar.build(&field, &robot);
//! let query = Query {
//!     start: LanePose { lane: 32, y_m: 78.0, heading: Heading::Up },
//!     goal: Goal { row: 47, y_m: 30.0 },
//! };
//! let plan = planner.plan(&query)?;
//! // Back out by the bottom row end, 14 lanes across, into lane 46 facing down.
//! assert!((plan.length_m - (78.0 + 14.0 * 2.38 + 30.0)).abs() < 1e-9);
//! assert_eq!(plan.actions(), Some(vec![[0, 1], [1, 47], [1, 1]]));
//! assert!(validate(&field, &robot, &query, &plan).is_ok());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod amiga;
pub mod batch;
pub mod bench;
pub mod calibrate;
pub mod cli;
pub mod control;
pub mod field;
pub mod files;
pub mod gis;
pub mod input;
pub mod lines;
pub mod live;
pub mod mission;
pub mod planner;
pub mod program;
pub mod records;
pub mod rl;
pub mod robot;
pub mod session;
pub mod sim;
mod snippet;
mod suggest;
pub mod timing;
pub mod tui;
pub mod units;
