//! Geo-referencing: where a field lies on the earth, and the transforms between WGS84
//! latitude/longitude, the field's projected CRS, and the field frame.
//!
//! lat/lon <-> CRS goes through PROJ (the `proj` crate, built from its bundled sources so
//! every machine runs the same PROJ); CRS <-> field frame is a rigid motion (a nalgebra
//! isometry): the origin is row 1's bottom end, +y runs along the rows at `row_azimuth_deg`
//! clockwise from grid north, and +x is 90 degrees clockwise from +y (towards higher rows).

use nalgebra::{Isometry2, Point2, Vector2};
use proj::Proj;

/// A field's geo-reference, as its file states it.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoReference {
    /// A projected CRS as `AUTHORITY:CODE`, e.g. `EPSG:32615` (UTM 15N).
    pub crs: String,
    /// Row 1's bottom end in the CRS.
    pub origin_easting_m: f64,
    pub origin_northing_m: f64,
    /// Direction of the field's +y, clockwise from grid north.
    pub row_azimuth_deg: f64,
}

/// A geo-reference failed to set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot use the CRS {crs}: {message}")]
pub struct GeoError {
    pub crs: String,
    pub message: String,
}

/// The transforms of one geo-referenced field, ready to use. Holds PROJ objects, so build it
/// once per task (checking a mission, writing GeoJSON), not per point.
#[derive(Debug)]
pub struct Geo {
    to_crs: Proj,
    from_crs: Proj,
    /// Field frame to CRS.
    crs_from_field: Isometry2<f64>,
}

impl GeoReference {
    /// The rigid motion from the field frame to the CRS.
    pub fn crs_from_field(&self) -> Isometry2<f64> {
        // A field-frame rotation by -azimuth takes +y (0, 1) to (sin a, cos a): the azimuth,
        // clockwise from north, in (easting, northing).
        Isometry2::new(
            Vector2::new(self.origin_easting_m, self.origin_northing_m),
            -self.row_azimuth_deg.to_radians(),
        )
    }

    /// Sets up the PROJ transforms between WGS84 and this field's CRS.
    pub fn geo(&self) -> Result<Geo, GeoError> {
        let err =
            |e: proj::ProjCreateError| GeoError { crs: self.crs.clone(), message: e.to_string() };
        Ok(Geo {
            to_crs: Proj::new_known_crs("EPSG:4326", &self.crs, None).map_err(err)?,
            from_crs: Proj::new_known_crs(&self.crs, "EPSG:4326", None).map_err(err)?,
            crs_from_field: self.crs_from_field(),
        })
    }
}

impl Geo {
    /// WGS84 latitude/longitude (degrees) to the CRS's easting/northing (metres).
    pub fn crs_from_wgs84(&self, lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), GeoError> {
        // `new_known_crs` normalises axis order to (longitude, latitude).
        self.to_crs.convert((lon_deg, lat_deg)).map_err(|e| self.error(e))
    }

    /// The CRS's easting/northing to WGS84 latitude/longitude.
    pub fn wgs84_from_crs(&self, easting_m: f64, northing_m: f64) -> Result<(f64, f64), GeoError> {
        let (lon, lat) =
            self.from_crs.convert((easting_m, northing_m)).map_err(|e| self.error(e))?;
        Ok((lat, lon))
    }

    /// WGS84 to the field frame: `(x_m, y_m)`.
    pub fn field_from_wgs84(&self, lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), GeoError> {
        let (e, n) = self.crs_from_wgs84(lat_deg, lon_deg)?;
        let p = self.crs_from_field.inverse_transform_point(&Point2::new(e, n));
        Ok((p.x, p.y))
    }

    /// The field frame to WGS84: `(lat_deg, lon_deg)`.
    pub fn wgs84_from_field(&self, x_m: f64, y_m: f64) -> Result<(f64, f64), GeoError> {
        let p = self.crs_from_field.transform_point(&Point2::new(x_m, y_m));
        self.wgs84_from_crs(p.x, p.y)
    }

    fn error(&self, e: proj::ProjError) -> GeoError {
        GeoError { crs: String::from("(transform)"), message: e.to_string() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iowa(azimuth: f64) -> GeoReference {
        GeoReference {
            crs: "EPSG:32615".into(),
            origin_easting_m: 435_919.332,
            origin_northing_m: 4_652_319.856,
            row_azimuth_deg: azimuth,
        }
    }

    #[test]
    fn wgs84_to_utm_matches_the_known_value() {
        let geo = iowa(0.0).geo().expect("PROJ sets up");
        let (e, n) = geo.crs_from_wgs84(42.0203, -93.7740).expect("converts");
        assert!((e - 435_919.332).abs() <= 1e-3, "easting {e}");
        assert!((n - 4_652_319.856).abs() <= 1e-3, "northing {n}");
        // The origin is the field frame's (0, 0).
        let (x, y) = geo.field_from_wgs84(42.0203, -93.7740).expect("converts");
        assert!(x.abs() <= 1e-3 && y.abs() <= 1e-3, "({x}, {y})");
    }

    #[test]
    fn field_frame_round_trips_within_a_millimetre() {
        for azimuth in [0.0, 1.5, 90.0, 213.7] {
            let geo = iowa(azimuth).geo().expect("PROJ sets up");
            for (x, y) in [(0.0, 0.0), (36.48, 180.0), (-0.38, 60.0), (12.0, -3.0)] {
                let (lat, lon) = geo.wgs84_from_field(x, y).expect("converts");
                let (x2, y2) = geo.field_from_wgs84(lat, lon).expect("converts");
                assert!(
                    (x - x2).abs() <= 1e-3 && (y - y2).abs() <= 1e-3,
                    "{azimuth}: ({x}, {y}) -> ({x2}, {y2})"
                );
            }
        }
    }

    #[test]
    fn rows_run_along_the_azimuth() {
        // With rows running east (azimuth 90), +y is east and +x is south.
        let geo = iowa(90.0);
        let m = geo.crs_from_field();
        let p = m.transform_point(&Point2::new(0.0, 100.0));
        assert!((p.x - (435_919.332 + 100.0)).abs() < 1e-6 && (p.y - 4_652_319.856).abs() < 1e-6);
        let p = m.transform_point(&Point2::new(10.0, 0.0));
        assert!((p.x - 435_919.332).abs() < 1e-6 && (p.y - (4_652_319.856 - 10.0)).abs() < 1e-6);
    }

    #[test]
    fn an_unknown_crs_is_an_error() {
        let mut bad = iowa(0.0);
        bad.crs = "EPSG:999999".into();
        assert!(bad.geo().is_err());
    }
}
