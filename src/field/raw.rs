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
    /// How far the free headland reaches beyond each row end; defaults to 6 m.
    #[serde(default)]
    pub headland_m: Option<f64>,
    /// Width of a row's plant band, centred on the row; defaults to 0.15 m.
    #[serde(default)]
    pub row_width_m: Option<f64>,
    /// Geo-reference: a projected CRS (`EPSG:32615`), row 1's bottom end in it, and the
    /// direction of the rows. All three or none.
    #[serde(default)]
    pub crs: Option<String>,
    #[serde(default)]
    pub origin: Option<RawOrigin>,
    #[serde(default)]
    pub row_azimuth_deg: Option<f64>,
    /// Things on the headlands the robot must go around: a power pole, a parked trailer, a
    /// grass waterway.
    #[serde(default)]
    pub obstacles: Vec<RawObstacle>,
}

/// A headland obstacle: a rectangle (`x_m` and `y_m` ranges) or a polygon (its corners, in
/// order), in the field frame.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub x_m: Option<[f64; 2]>,
    #[serde(default)]
    pub y_m: Option<[f64; 2]>,
    #[serde(default)]
    pub polygon: Option<Vec<[f64; 2]>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrigin {
    pub easting_m: f64,
    pub northing_m: f64,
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

impl RawField {
    /// A field with no alleys, blocks or geo-reference, and outer lanes by default.
    pub fn plain(name: &str, rows: i64, row_spacing_m: f64, row_length_m: f64) -> RawField {
        RawField {
            name: name.to_string(),
            rows,
            row_spacing_m,
            row_length_m,
            outer_lanes: None,
            alleys: Vec::new(),
            blocked: Vec::new(),
            headland_m: None,
            row_width_m: None,
            crs: None,
            origin: None,
            row_azimuth_deg: None,
            obstacles: Vec::new(),
        }
    }
}
