//! The raw form of a field file: exactly the keys a user may write, nothing checked yet.

use serde::Deserialize;

/// A field file as written. Unknown keys are rejected so that a typo never silently falls
/// back to a default. Counts are signed so that `rows: 0` or `lane: -1` reach the checker
/// and get a message about the field rather than about integer types.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawField {
    pub name: String,
    pub rows: i64,
    pub row_spacing_m: f64,
    pub row_length_m: f64,
    /// Defaults to `true`.
    #[serde(default)]
    pub outer_lanes: Option<bool>,
    #[serde(default)]
    pub alleys: Vec<RawAlley>,
    #[serde(default)]
    pub blocked: Vec<RawBlock>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAlley {
    pub y_m: f64,
    pub width_m: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBlock {
    pub lane: i64,
    pub from_y_m: f64,
    pub to_y_m: f64,
}
