//! furrow's one integration-test binary: one module per feature.

mod amiga;
mod amiga_gps;
mod amiga_run;
mod architecture;
mod batch;
mod cli;
mod fastest;
mod fields;
mod files;
mod format;
mod gis;
mod hostile_input;
mod learning;
mod missions;
mod obstacles;
mod operate;
mod order;
mod paper;
mod planners;
mod properties;
mod readme;
mod records;
mod sim;
mod support;
mod terminal;
mod tui;
