//! GPS positions in a mission: a latitude and longitude into the field frame (through the
//! field's geo-reference, set up once), onto the rows' length, and, for a point far off the
//! field, whether a flipped sign or swapped axes would put it on the field.

use super::{Analyzer, GPS_ERROR_SHARE, K};
use crate::field::Field;
use crate::field::limits::{LATITUDE_DEG, LONGITUDE_DEG};
use crate::mission::source::{Span, Spanned};

impl Analyzer<'_> {
    /// A GPS position in the field frame, or an error when the field has no geo-reference.
    pub(super) fn field_xy(
        &mut self,
        lat: &Spanned<f64>,
        lon: &Spanned<f64>,
        field: &Field,
    ) -> Option<(f64, f64)> {
        let span = lat.span.to(lon.span);
        if !(-90.0..=90.0).contains(&lat.value) {
            self.error(
                lat.span,
                K::BadCoordinate {
                    what: "the latitude",
                    value: lat.value,
                    kind: "latitude (-90 to 90)",
                },
            );
            return None;
        }
        if !(-180.0..=180.0).contains(&lon.value) {
            self.error(
                lon.span,
                K::BadCoordinate {
                    what: "the longitude",
                    value: lon.value,
                    kind: "longitude (-180 to 180)",
                },
            );
            return None;
        }
        let Some(reference) = field.geo() else {
            self.error(span, K::NoGeoReference { field: field.name().to_string() });
            return None;
        };
        let geo = self.geo.get_or_insert_with(|| reference.geo());
        let result = match geo {
            Ok(geo) => geo.field_from_wgs84(lat.value, lon.value),
            Err(e) => Err(e.clone()),
        };
        match result {
            Ok(xy) => Some(xy),
            Err(e) => {
                self.error(span, K::Geo { message: e.to_string() });
                None
            }
        }
    }

    /// For a GPS point `off_field_m` off the field (beyond its headlands): where it would lie
    /// with a sign flipped (a hemisphere typed wrong, `93.77 E` for `93.77 W`) or latitude
    /// and longitude swapped, in words, when that puts it on the field or its headlands.
    pub(super) fn flipped(
        &mut self,
        lat: f64,
        lon: f64,
        off_field_m: f64,
        field: &Field,
    ) -> Option<String> {
        let reach_m = field.headland_m();
        if off_field_m <= reach_m {
            return None;
        }
        let Some(Ok(geo)) = &self.geo else { return None };
        let ns = |lat: f64| format!("{} {}", lat.abs(), if lat < 0.0 { 'S' } else { 'N' });
        let ew = |lon: f64| format!("{} {}", lon.abs(), if lon < 0.0 { 'W' } else { 'E' });
        let candidates = [
            (lat, -lon, format!("the longitude {} (not {})", ew(-lon), ew(lon))),
            (-lat, lon, format!("the latitude {} (not {})", ns(-lat), ns(lat))),
            (-lat, -lon, format!("{}, {} (both signs flipped)", ns(-lat), ew(-lon))),
            (lon, lat, format!("latitude and longitude swapped ({}, {})", ns(lon), ew(lat))),
        ];
        candidates.into_iter().find_map(|(lat, lon, words)| {
            if !(LATITUDE_DEG.admits(lat) && LONGITUDE_DEG.admits(lon)) {
                return None;
            }
            let (x_m, y_m) = geo.field_from_wgs84(lat, lon).ok()?;
            (outside_m(field, x_m, y_m) <= reach_m).then_some(words)
        })
    }

    /// A GPS y clamped onto the rows and rounded to the millimetre; an error when it lies beyond a row end by more than
    /// the GPS tolerance.
    pub(super) fn y_near_rows(&mut self, y_m: f64, span: Span, field: &Field) -> Option<f64> {
        let length_m = field.row_length_m();
        let tolerance_m = GPS_ERROR_SHARE * field.row_spacing_m();
        if y_m < -tolerance_m || y_m > length_m + tolerance_m {
            self.error(span, K::OutsideRows { y_m, field: field.name().to_string(), length_m });
            return None;
        }
        // GPS is good to about 2 cm; keep millimetres so plans do not show float noise.
        Some(((y_m * 1000.0).round() / 1000.0).clamp(0.0, length_m))
    }
}

/// How far a point of the field frame lies outside the rectangle of the rows (0 inside).
pub(super) fn outside_m(field: &Field, x_m: f64, y_m: f64) -> f64 {
    let last_row_x_m = field.row_x_m(field.rows());
    let dx_m = (-x_m).max(x_m - last_row_x_m).max(0.0);
    let dy_m = (-y_m).max(y_m - field.row_length_m()).max(0.0);
    dx_m.hypot(dy_m)
}
