//! [`Overlay`]: what is drawn over the panels. Both the app's state (`app.rs`) and the key
//! map (`keys.rs`, whose keys mean other things in each overlay) name it, so it lives below
//! both.

/// What is drawn over the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    None,
    Help,
    ConfirmQuit,
    /// A replan candidate against the plan in use (the `p` key).
    Replan,
    /// The run's recap, once it has ended.
    Recap,
    /// A real robot: drive it? (before the first motion)
    ConfirmDrive,
}
