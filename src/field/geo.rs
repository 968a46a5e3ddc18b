//! Geo-referencing: where a field lies on the earth, and the transforms between WGS84
//! latitude/longitude, the field's projected CRS, and the field frame.
//!
//! lat/lon <-> CRS goes through PROJ (the `proj` crate, built from its bundled sources so
//! every machine runs the same PROJ); CRS <-> field frame is a rigid motion (a nalgebra
//! isometry): the origin is row 1's bottom end, +y runs along the rows at `row_azimuth_deg`
//! clockwise from grid north, and +x is 90 degrees clockwise from +y (towards higher rows).
//! The field frame is in metres: a CRS in feet is converted by its unit (`crs.rs`), so
//! `origin_easting_m` is metres whatever the CRS's unit, and a CRS that does not measure
//! metres where the field lies (Web Mercator) is refused.

use std::cell::RefCell;
use std::rc::Rc;

use nalgebra::{Isometry2, Point2, Vector2};
use proj::Proj;

use super::crs::{self, CrsError, MOST_SCALE_ERROR};
use super::proj_log::{self, ProjSaid};

/// A field's geo-reference, as its file states it.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoReference {
    /// A projected CRS as `AUTHORITY:CODE`, e.g. `EPSG:32615` (UTM 15N).
    pub crs: String,
    /// Row 1's bottom end in the CRS, in metres (a CRS in feet: its coordinates times the
    /// metres of its foot).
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
    /// Metres in one unit of the CRS (1, or 0.3048006 for US survey feet).
    metres_per_unit: f64,
    /// Field frame to CRS (metres).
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

    /// Whether PROJ knows the CRS and it is projected (in metres, as the field frame is):
    /// a geographic CRS such as EPSG:4326 would read an origin in degrees as metres and put
    /// every GPS point in the wrong place. For a geographic CRS the error names the UTM
    /// zone of the origin (read as longitude and latitude) as the fix.
    pub fn check_projected(&self) -> Result<(), super::FieldErrorKind> {
        use super::FieldErrorKind as K;
        let crs = self.crs.clone();
        let described = crs::describe(&self.crs)
            .map_err(|e| K::UnknownCrs { crs: crs.clone(), message: e.to_string() })?;
        match described.kind.as_str() {
            "ProjectedCRS" => Ok(()),
            "" => Err(K::UnknownCrs { crs, message: "PROJ cannot describe it".into() }),
            kind => {
                let utm = self.origin_utm_zone();
                let kind = match kind {
                    "GeographicCRS" => "geographic CRS (latitude and longitude in degrees)".into(),
                    "GeodeticCRS" => "geocentric CRS".into(),
                    other => format!("{other} (not a map projection)"),
                };
                Err(K::NotProjected { crs, kind, utm })
            }
        }
    }

    /// Whether the projected CRS measures metres at the origin (its scale within
    /// [`MOST_SCALE_ERROR`] of 1): the field frame's metres are the grid's, and Web
    /// Mercator's are 1/cos(latitude) of the ground's. The error names the origin's UTM zone.
    pub fn check_measures(&self) -> Result<(), super::FieldErrorKind> {
        use super::FieldErrorKind as K;
        let unknown = |e: CrsError| K::UnknownCrs { crs: self.crs.clone(), message: e.to_string() };
        let described = crs::describe(&self.crs).map_err(unknown)?;
        let (lon, lat) = self.origin_wgs84(&described).map_err(unknown)?;
        let scale = crs::scale_at(&self.crs, &described, lon, lat).map_err(unknown)?;
        if (scale - 1.0).abs() <= MOST_SCALE_ERROR {
            return Ok(());
        }
        let utm = crs::utm_zone(lon, lat).to_string();
        Err(K::NotMetres { crs: self.crs.clone(), scale, utm })
    }

    /// The origin in WGS84 (longitude, latitude).
    fn origin_wgs84(&self, described: &crs::Crs) -> Result<(f64, f64), CrsError> {
        let to_wgs84 = proj_log::between(&self.crs, "EPSG:4326")?;
        let metres_per_unit = described.metres_per_unit;
        let origin_in_crs_units =
            (self.origin_easting_m / metres_per_unit, self.origin_northing_m / metres_per_unit);
        Ok(proj_log::convert(&to_wgs84, origin_in_crs_units)?)
    }

    /// The UTM zone of the origin, read in the CRS as (longitude, latitude): `EPSG:32615
    /// (UTM zone 15N)`.
    fn origin_utm_zone(&self) -> Option<String> {
        let to_wgs84 = proj_log::between(&self.crs, "EPSG:4326").ok()?;
        let point = (self.origin_easting_m, self.origin_northing_m);
        let (lon, lat) = proj_log::convert(&to_wgs84, point).ok()?;
        if !((-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat)) {
            return None;
        }
        Some(crs::utm_zone(lon, lat).to_string())
    }

    /// `f` with this reference's transforms, set up once per thread and kept: a PROJ object
    /// cannot move between threads, and setting one up reads PROJ's database (milliseconds),
    /// too slow for every GPS fix.
    pub fn with_geo<R>(&self, f: impl FnOnce(&Geo) -> R) -> Result<R, GeoError> {
        thread_local! {
            static KEPT: RefCell<Vec<(GeoReference, Rc<Geo>)>> = const { RefCell::new(Vec::new()) };
        }
        let found = KEPT
            .with(|kept| kept.borrow().iter().find(|(r, _)| r == self).map(|(_, geo)| geo.clone()));
        let geo = match found {
            Some(geo) => geo,
            None => {
                let geo = Rc::new(self.geo()?);
                KEPT.with(|kept| {
                    let mut kept = kept.borrow_mut();
                    // A run uses one field; a few kept are plenty.
                    if kept.len() == 4 {
                        kept.remove(0);
                    }
                    kept.push((self.clone(), geo.clone()));
                });
                geo
            }
        };
        Ok(f(&geo))
    }

    /// Sets up the PROJ transforms between WGS84 and this field's CRS.
    pub fn geo(&self) -> Result<Geo, GeoError> {
        let err = |e: CrsError| GeoError { crs: self.crs.clone(), message: e.to_string() };
        let said = |e: ProjSaid| err(e.into());
        Ok(Geo {
            to_crs: proj_log::between("EPSG:4326", &self.crs).map_err(said)?,
            from_crs: proj_log::between(&self.crs, "EPSG:4326").map_err(said)?,
            metres_per_unit: crs::describe(&self.crs).map_err(err)?.metres_per_unit,
            crs_from_field: self.crs_from_field(),
        })
    }
}

/// WGS84 latitude/longitude to `crs`'s easting/northing in metres, for an origin a field
/// file gives in degrees.
pub fn crs_from_wgs84(crs: &str, lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), GeoError> {
    let err = |e: CrsError| GeoError { crs: crs.to_string(), message: e.to_string() };
    let said = |e: ProjSaid| err(e.into());
    let metres_per_unit = crs::describe(crs).map_err(err)?.metres_per_unit;
    let to_crs = proj_log::between("EPSG:4326", crs).map_err(said)?;
    let (easting, northing) = proj_log::convert(&to_crs, (lon_deg, lat_deg)).map_err(said)?;
    Ok((easting * metres_per_unit, northing * metres_per_unit))
}

impl Geo {
    /// WGS84 latitude/longitude (degrees) to the CRS's easting/northing (metres).
    pub fn crs_from_wgs84(&self, lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), GeoError> {
        // `new_known_crs` normalises axis order to (longitude, latitude).
        let (e, n) = self.to_crs.convert((lon_deg, lat_deg)).map_err(|e| self.error(e))?;
        Ok((e * self.metres_per_unit, n * self.metres_per_unit))
    }

    /// The CRS's easting/northing (metres) to WGS84 latitude/longitude.
    pub fn wgs84_from_crs(&self, easting_m: f64, northing_m: f64) -> Result<(f64, f64), GeoError> {
        let metres_per_unit = self.metres_per_unit;
        let in_crs_units = (easting_m / metres_per_unit, northing_m / metres_per_unit);
        let (lon, lat) = self.from_crs.convert(in_crs_units).map_err(|e| self.error(e))?;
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

    fn iowa(row_azimuth_deg: f64) -> GeoReference {
        GeoReference {
            crs: "EPSG:32615".into(),
            origin_easting_m: 435_919.332,
            origin_northing_m: 4_652_319.856,
            row_azimuth_deg,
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
    fn regression_geographic_crs_is_refused_with_its_utm_zone() {
        let mut geographic = iowa(0.0);
        geographic.crs = "EPSG:4326".into();
        (geographic.origin_easting_m, geographic.origin_northing_m) = (-93.774, 42.0203);
        match geographic.check_projected() {
            Err(crate::field::FieldErrorKind::NotProjected { utm, .. }) => {
                assert_eq!(utm.as_deref(), Some("EPSG:32615 (UTM zone 15N)"));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(iowa(0.0).check_projected(), Ok(()));
        let mut unknown = iowa(0.0);
        unknown.crs = "EPSG:99999999".into();
        assert!(matches!(
            unknown.check_projected(),
            Err(crate::field::FieldErrorKind::UnknownCrs { .. })
        ));
    }

    #[test]
    fn an_unknown_crs_is_an_error() {
        let mut bad = iowa(0.0);
        bad.crs = "EPSG:999999".into();
        assert!(bad.geo().is_err());
    }
}
