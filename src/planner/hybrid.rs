//! Hybrid A* over the field's occupancy grid (issue 7, in progress: not yet a planner users
//! can name).
//!
//! The paper tried a naive hybrid A* over the whole field at 5 cm a cell and found it too
//! slow to use. [`grid`] rasterizes a field into layers of plant bands and blocked lane
//! segments; [`footprint`] precomputes the cells the robot's wheels cover at each heading
//! bin, so a collision check is a walk over a short list of cell offsets; [`search`] is the
//! A* over poses with the lane graph's heuristic and analytic moves (or without them, the
//! naive search); [`poses`] densifies a found path, checks every pose with the simulator's
//! exact geometry and projects it onto the plan contract's legs.

pub mod footprint;
pub mod grid;
pub mod poses;
pub mod search;
