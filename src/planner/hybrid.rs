//! Hybrid A* over the field's occupancy grid (issue 7, in progress: the grid and the robot's
//! footprint so far; no planner uses them yet).
//!
//! The paper tried a naive hybrid A* over the whole field at 5 cm a cell and found it too
//! slow to use. The pieces here are what a practical one stands on: [`grid`] rasterizes a
//! field into layers of plant bands and blocked lane segments, [`footprint`] precomputes the
//! cells the robot covers at each of the heading bins, so a collision check is a walk over a
//! short list of cell offsets.

pub mod footprint;
pub mod grid;
