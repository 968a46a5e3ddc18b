//! What PROJ says of a CRS: geographic or projected, its code and name, the metres of its
//! axis unit (PROJJSON), and how its grid measures the ground at a place (its point scale,
//! from PROJ's transform against the WGS84 ellipsoid).
//!
//! The field frame is in metres, so a field's CRS must measure metres where the field lies:
//! a CRS in feet (EPSG:2966, US survey feet) is converted by its unit's metres, and one whose
//! scale at the field is off by more than [`MOST_SCALE_ERROR`] is not used for a field
//! (Web Mercator, EPSG:3857, measures 1/cos(latitude): 1.31 m of grid a metre at 40 N).

use serde_json::Value;

use super::proj_log::{self, ProjSaid};

/// Why PROJ could not describe a CRS or measure its grid. Each reads as the words the
/// field's errors have always quoted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CrsError {
    /// PROJ refused the definition or a transform of it.
    #[error(transparent)]
    Proj(#[from] ProjSaid),
    /// PROJ's PROJJSON of the CRS did not parse (PROJ or `proj`'s fault, not the user's).
    #[error("{0}")]
    Projjson(String),
    /// The transform gave no finite grid at (`lon_deg`, `lat_deg`).
    #[error("PROJ gives no grid there")]
    NoGrid { lon_deg: f64, lat_deg: f64 },
}

/// A CRS as PROJ describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Crs {
    /// PROJJSON's `type`: `ProjectedCRS`, `GeographicCRS`, `GeodeticCRS`, ...
    pub kind: String,
    /// `AUTHORITY:CODE`, when PROJ knows one.
    pub code: Option<String>,
    pub name: String,
    /// The first axis's unit: `metre`, `US survey foot`, `degree`.
    pub unit: String,
    /// Metres in one unit of a projected CRS's axes (1 for metres, 0.3048006 for US survey
    /// feet); 1 for a CRS whose unit is not a length.
    pub metres_per_unit: f64,
}

impl Crs {
    pub fn is_projected(&self) -> bool {
        self.kind == "ProjectedCRS"
    }

    pub fn is_geographic(&self) -> bool {
        self.kind == "GeographicCRS"
    }

    /// `US survey foot, 0.3048006 m` for a CRS not in metres; none for one in metres.
    pub fn unit_note(&self) -> Option<String> {
        (self.is_projected() && self.metres_per_unit != 1.0)
            .then(|| format!("{}, {} m", self.unit, (self.metres_per_unit * 1e7).round() / 1e7))
    }
}

/// A grid that measures the ground to within this (a millimetre a metre) is a field's CRS;
/// UTM within its zone does (0.9996 on its central meridian, 1.001 at its edges at the
/// equator).
pub const MOST_SCALE_ERROR: f64 = 1e-3;

/// What PROJ says of `definition` (`EPSG:2966`, a WKT).
pub fn describe(definition: &str) -> Result<Crs, CrsError> {
    let object = proj_log::new(definition)?;
    let json = object
        .to_projjson(Some(false), None, None)
        .map_err(|e| CrsError::Projjson(e.to_string()))?;
    let value: Value =
        serde_json::from_str(&json).map_err(|e| CrsError::Projjson(e.to_string()))?;
    let text = |v: Option<&Value>| v.and_then(Value::as_str).unwrap_or_default().to_string();
    let code = value.get("id").and_then(|id| {
        let authority = id.get("authority")?.as_str()?;
        let code = id.get("code")?;
        Some(format!(
            "{authority}:{}",
            code.as_str().map_or_else(|| code.to_string(), str::to_string)
        ))
    });
    // PROJJSON writes metres and degrees as a word, any other unit as an object with its
    // factor to the SI unit.
    let unit = value.pointer("/coordinate_system/axis/0/unit");
    let (unit_name, factor) = match unit {
        Some(Value::String(word)) => (word.clone(), 1.0),
        Some(object) => (
            text(object.get("name")),
            object.get("conversion_factor").and_then(Value::as_f64).unwrap_or(1.0),
        ),
        None => (String::new(), 1.0),
    };
    let kind = text(value.get("type"));
    let length = unit.and_then(|u| u.get("type")).and_then(Value::as_str) == Some("LinearUnit")
        || unit_name == "metre";
    let metres_per_unit =
        if kind == "ProjectedCRS" && length && factor > 0.0 { factor } else { 1.0 };
    Ok(Crs { kind, code, name: text(value.get("name")), unit: unit_name, metres_per_unit })
}

/// The grid's metres per metre of ground at (`lon_deg`, `lat_deg`) of the projected CRS
/// `crs` (described by [`describe`]): along the meridian and along the parallel, the one
/// farther from 1. A conformal projection (UTM, Lambert, state planes) scales both alike.
pub fn scale_at(definition: &str, crs: &Crs, lon_deg: f64, lat_deg: f64) -> Result<f64, CrsError> {
    let to_grid = proj_log::between("EPSG:4326", definition)?;
    // 1e-4 degrees: about 11 m, where the ellipsoid's radii hold to a part in 10^12.
    let step_deg = 1e-4;
    let grid = |lon: f64, lat: f64| proj_log::convert(&to_grid, (lon, lat));
    let at = grid(lon_deg, lat_deg)?;
    let north = grid(lon_deg, lat_deg + step_deg)?;
    let east = grid(lon_deg + step_deg, lat_deg)?;
    let metres = |p: (f64, f64)| crs.metres_per_unit * (p.0 - at.0).hypot(p.1 - at.1);
    // WGS84's radii of curvature: along the meridian and along the prime vertical.
    let (a, f) = (6_378_137.0, 1.0 / 298.257_223_563);
    let e2: f64 = f * (2.0 - f);
    let w = |lat: f64| (1.0 - e2 * lat.to_radians().sin().powi(2)).sqrt();
    let meridian_m = a * (1.0 - e2) / w(lat_deg + step_deg / 2.0).powi(3);
    let prime_m = a / w(lat_deg);
    let step = step_deg.to_radians();
    let scale_north = metres(north) / (meridian_m * step);
    let scale_east = metres(east) / (prime_m * lat_deg.to_radians().cos() * step);
    let scale = if (scale_north - 1.0).abs() >= (scale_east - 1.0).abs() {
        scale_north
    } else {
        scale_east
    };
    if scale.is_finite() { Ok(scale) } else { Err(CrsError::NoGrid { lon_deg, lat_deg }) }
}

/// A WGS84 UTM zone; it reads `EPSG:32616 (UTM zone 16N)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UtmZone {
    /// The CRS: `EPSG:32616`.
    pub code: String,
    /// For a person: `UTM zone 16N`.
    pub name: String,
}

impl std::fmt::Display for UtmZone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.code, self.name)
    }
}

/// The WGS84 UTM zone of a longitude and latitude: `EPSG:32616`, `UTM zone 16N`.
pub fn utm_zone(lon_deg: f64, lat_deg: f64) -> UtmZone {
    let zone = (((lon_deg + 180.0) / 6.0).floor() as i64 + 1).clamp(1, 60);
    let (base, hemisphere) = if lat_deg >= 0.0 { (32600, 'N') } else { (32700, 'S') };
    UtmZone { code: format!("EPSG:{}", base + zone), name: format!("UTM zone {zone}{hemisphere}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proj_gives_each_crs_s_unit() {
        let utm = describe("EPSG:32616").expect("PROJ knows UTM");
        assert!(utm.is_projected() && utm.metres_per_unit == 1.0 && utm.unit == "metre");
        assert_eq!(utm.code.as_deref(), Some("EPSG:32616"));
        assert_eq!(utm.unit_note(), None);
        let feet = describe("EPSG:2966").expect("PROJ knows Indiana East (ftUS)");
        assert_eq!(feet.unit, "US survey foot");
        assert!((feet.metres_per_unit - 1200.0 / 3937.0).abs() < 1e-12, "{feet:?}");
        assert_eq!(feet.unit_note().as_deref(), Some("US survey foot, 0.3048006 m"));
        let wgs84 = describe("EPSG:4326").expect("PROJ knows WGS84");
        assert!(wgs84.is_geographic() && wgs84.metres_per_unit == 1.0);
        assert!(describe("EPSG:99999999").is_err());
    }

    #[test]
    fn a_grid_s_scale_is_measured_against_the_ellipsoid() {
        let scale = |code: &str, lon: f64, lat: f64| {
            let crs = describe(code).expect("known");
            scale_at(code, &crs, lon, lat).expect("measured")
        };
        // UTM: 0.9996 on the central meridian (-87 for zone 16), more away from it.
        assert!((scale("EPSG:32616", -87.0, 40.5) - 0.9996).abs() < 1e-7);
        // Web Mercator: 1/cos(latitude), on the sphere's formulas.
        let mercator = scale("EPSG:3857", -87.0, 40.5);
        assert!((mercator - 1.0 / 40.5f64.to_radians().cos()).abs() < 0.01, "{mercator}");
        // A state plane in feet measures metres once its unit is taken.
        assert!((scale("EPSG:2966", -85.7, 40.0) - 1.0).abs() < MOST_SCALE_ERROR);
        // The tolerance's edges: UTM at the equator is 1.001 about 3.03 degrees from its
        // central meridian (-93 for zone 15).
        assert!((scale("EPSG:32615", -93.0 + 2.9, 0.0) - 1.0).abs() < MOST_SCALE_ERROR);
        assert!((scale("EPSG:32615", -93.0 + 3.2, 0.0) - 1.0).abs() > MOST_SCALE_ERROR);
    }

    #[test]
    fn the_utm_zone_is_the_longitude_s() {
        assert_eq!(utm_zone(-93.774, 42.02).code, "EPSG:32615");
        let zone = utm_zone(-87.1, 41.0);
        assert_eq!(zone, UtmZone { code: "EPSG:32616".into(), name: "UTM zone 16N".into() });
        assert_eq!(zone.to_string(), "EPSG:32616 (UTM zone 16N)");
        assert_eq!(utm_zone(151.2, -33.9).code, "EPSG:32756");
        assert_eq!(utm_zone(180.0, -16.8).code, "EPSG:32760");
        assert_eq!(utm_zone(-180.0, -16.8).code, "EPSG:32701");
    }
}
