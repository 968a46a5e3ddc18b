//! Text the UI shows: a replan candidate's change against the plan in use, signed numbers
//! and clock times, and what the robot drives to.

use crate::live::{Candidate, Target};
use crate::units::{duration, metres};

/// `+671 m (+112%), ETA +21 min 25 s`: a candidate against the plan in use.
pub fn signed_change(c: &Candidate) -> String {
    let (dm, dt) = (c.length_m - c.current_m, c.eta_s - c.current_eta_s);
    format!(
        "{} ({}), ETA {}",
        signed(dm.round(), metres(dm.abs())),
        signed_percent(c.longer_by()),
        signed(dt.round(), duration(dt.abs()))
    )
}

/// `text` with the sign of `v` (`+` for nothing).
pub(super) fn signed(v: f64, text: String) -> String {
    format!("{}{text}", if v < 0.0 { "-" } else { "+" })
}

/// `+112%`, `-3%`, `+0%` (never `-0%`).
pub(super) fn signed_percent(fraction: f64) -> String {
    let percent = (100.0 * fraction).round();
    signed(percent, format!("{}%", percent.abs()))
}

/// `00:21:53`.
pub fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    format!("{:02}:{:02}:{:02}", s / 3600, (s % 3600) / 60, s % 60)
}

/// What the robot drives to, in words: `sample 3: row 30 at 120.0 m "north"`, `the finish`.
pub fn target_words(target: &Target) -> String {
    match target {
        Target::Sample { index, row, y_m, label } => {
            let label = label.as_ref().map(|l| format!(" \"{l}\"")).unwrap_or_default();
            format!("sample {index}: row {row} at {y_m:.1} m{label}")
        }
        Target::Finish => "the finish".to_string(),
    }
}
