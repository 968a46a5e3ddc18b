//! The terminal UI of `furrow run`: its state, its drawing and its terminal loop. The UI
//! reads [`Snapshot`]s of a live run ([`crate::live`]) and answers keys with named
//! [`Action`]s that become [`RunCommand`]s for the run; it never changes the run itself.
//!
//! State and update logic ([`app`]) live apart from drawing ([`view`]: one widget per
//! panel in its own area, laid out by [`view::layout`]; `impl Widget for &App` draws them
//! all), so the logic is tested without a terminal and whole frames with ratatui's
//! `TestBackend`. [`term`] is the terminal edge; [`headless`] is the same run without a
//! terminal (progress lines for the caller to print), ending in the same [`term::UiOutcome`];
//! both catch the signals of [`signals`] with its one watcher.

pub mod app;
mod current_action;
mod events;
mod field_map;
mod header;
pub mod headless;
mod keys;
mod map;
mod overlay;
mod panel;
mod plan_statistics;
mod popups;
mod replan_box;
mod robot_panel;
mod row_position;
pub mod signals;
pub mod term;
mod text;
pub mod view;

pub use app::{
    Action, App, FieldMap, Mark, Overlay, RunCommand, RunState, Snapshot, Target, UiEvent, Update,
    View, action_for,
};
