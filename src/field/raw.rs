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

/// Row 1's bottom end: `easting_m` and `northing_m` in the field's CRS, or `lat` and `lon`
/// in WGS84 degrees (converted through the CRS).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrigin {
    #[serde(default)]
    pub easting_m: Option<f64>,
    #[serde(default)]
    pub northing_m: Option<f64>,
    #[serde(default)]
    pub lat: Option<f64>,
    #[serde(default)]
    pub lon: Option<f64>,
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

/// The keys of a field file's origin.
pub(crate) const ORIGIN_KEYS: &[&str] = &["easting_m", "northing_m", "lat", "lon"];

/// Every unknown and missing key of a field file's mapping, found before serde reads it
/// (serde stops at the first, and words it as a list of every key).
pub(crate) fn key_errors(map: &serde_yaml::Mapping) -> Vec<super::FieldErrorKind> {
    use super::FieldErrorKind as K;
    use super::field_error::{ALLEY_KEYS, BLOCK_KEYS, FIELD_KEYS, OBSTACLE_KEYS};
    let name = |k: &serde_yaml::Value| match k {
        serde_yaml::Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
    };
    let unknown =
        |key: String, context: String, under, allowed: &'static [&'static str]| K::UnknownKey {
            suggestion: crate::suggest::did_you_mean(&key, allowed),
            key,
            context,
            under,
            allowed,
        };
    let mut errors = Vec::new();
    for key in map.keys().map(name).filter(|k| !FIELD_KEYS.contains(&k.as_str())) {
        errors.push(unknown(key, "the field".into(), None, FIELD_KEYS));
    }
    for key in ["name", "rows", "row_spacing_m", "row_length_m"] {
        if !map.contains_key(key) {
            errors.push(K::MissingKey { key });
        }
    }
    for (top, allowed) in
        [("alleys", ALLEY_KEYS), ("blocked", BLOCK_KEYS), ("obstacles", OBSTACLE_KEYS)]
    {
        let Some(items) = map.get(top).and_then(serde_yaml::Value::as_sequence) else { continue };
        for (index, item) in items.iter().enumerate() {
            let Some(item) = item.as_mapping() else { continue };
            for key in item.keys().map(name).filter(|k| !allowed.contains(&k.as_str())) {
                errors.push(unknown(key, format!("`{top}[{index}]`"), Some((top, index)), allowed));
            }
        }
    }
    if let Some(origin) = map.get("origin").and_then(serde_yaml::Value::as_mapping) {
        for key in origin.keys().map(name).filter(|k| !ORIGIN_KEYS.contains(&k.as_str())) {
            errors.push(unknown(key, "`origin`".into(), Some(("origin", 0)), ORIGIN_KEYS));
        }
    }
    errors
}
