//! A field as GeoJSON in WGS84 for QGIS, and for `field import` to read back: two
//! FeatureCollections of one geometry type each (a shapefile layer holds one type, so
//! `ogr2ogr -f "ESRI Shapefile"` converts either as it is).
//!
//! - lines: each row's planted stretches (`kind: row`, `row`, `from_y_m`, `to_y_m`), each
//!   lane's centre line (`kind: lane`) and each blocked stretch on its lane's centre
//!   (`kind: blocked`);
//! - areas: the boundary (`kind: boundary`: the lanes and both headlands, with the
//!   field's name, CRS, `outer_lanes` and `row_width_m` as attributes, so an import gives
//!   the same field back), the two headlands, the alleys and the obstacles.
//!
//! Coordinates are rounded to 1e-9 degrees (0.1 mm), metres to the millimetre, so no float
//! noise (`673.5600000000001`) reaches a GIS table. Rings run counter-clockwise (RFC 7946).

use serde_json::{Value, json};

use crate::field::{Field, GeoError};

/// Why a field (or a path on it) cannot be placed on the earth.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    #[error(
        "field {field} has no geo-reference (crs, origin, row_azimuth_deg), so it has no place on the earth"
    )]
    NoGeoReference { field: String },
    #[error(transparent)]
    Geo(#[from] GeoError),
}

/// A geo-referenced field's transforms, for GeoJSON positions.
#[derive(Debug)]
pub struct FieldGeo {
    geo: crate::field::Geo,
}

impl FieldGeo {
    /// The field's transforms, or why it has none.
    pub fn of(field: &Field) -> Result<FieldGeo, ExportError> {
        let reference = field
            .geo()
            .ok_or_else(|| ExportError::NoGeoReference { field: field.name().to_string() })?;
        Ok(FieldGeo { geo: reference.geo()? })
    }

    /// A field-frame point as a GeoJSON position: `[lon, lat]`, to 1e-9 degrees.
    pub fn lonlat(&self, x_m: f64, y_m: f64) -> Result<Value, GeoError> {
        let (lat, lon) = self.geo.wgs84_from_field(x_m, y_m)?;
        Ok(json!([degrees(lon), degrees(lat)]))
    }
}

/// A coordinate in degrees, to 1e-9 (0.1 mm).
pub fn degrees(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// A distance in metres, to the millimetre.
pub fn metres(x: f64) -> f64 {
    let r = (x * 1e3).round() / 1e3;
    if r == 0.0 { 0.0 } else { r }
}

/// The two layers of a field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldLayers {
    /// Rows, lanes and blocked stretches: LineStrings.
    pub lines: Value,
    /// The boundary, headlands, alleys and obstacles: Polygons.
    pub areas: Value,
}

fn feature(geometry: Value, properties: Value) -> Value {
    json!({ "type": "Feature", "geometry": geometry, "properties": properties })
}

fn collection(name: &str, features: Vec<Value>) -> Value {
    json!({ "type": "FeatureCollection", "name": name, "features": features })
}

impl FieldGeo {
    /// A LineString through field-frame `points`.
    fn line(&self, points: &[(f64, f64)]) -> Result<Value, GeoError> {
        let coordinates =
            points.iter().map(|&(x, y)| self.lonlat(x, y)).collect::<Result<Vec<_>, _>>()?;
        Ok(json!({ "type": "LineString", "coordinates": coordinates }))
    }

    /// A Polygon of field-frame `corners`: counter-clockwise in the field frame, which is
    /// counter-clockwise on the map (the frame is a rotation of easting/northing); the ring
    /// is closed.
    fn ring(&self, corners: &[(f64, f64)]) -> Result<Value, GeoError> {
        let mut c: Vec<(f64, f64)> = corners.to_vec();
        let area2: f64 =
            c.iter().zip(c.iter().cycle().skip(1)).map(|(a, b)| a.0 * b.1 - b.0 * a.1).sum();
        if area2 < 0.0 {
            c.reverse();
        }
        if let Some(first) = c.first().copied() {
            c.push(first);
        }
        let coordinates =
            c.iter().map(|&(x, y)| self.lonlat(x, y)).collect::<Result<Vec<_>, _>>()?;
        Ok(json!({ "type": "Polygon", "coordinates": [coordinates] }))
    }

    /// The field-frame rectangle `x0..x1` by `y0..y1` as a Polygon.
    fn rect(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Result<Value, GeoError> {
        self.ring(&[(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    }
}

/// The field's features in WGS84, each with its `name` and `kind`: the lines layer
/// (`line_features`), then the areas layer (`area_features`).
pub fn field_layers(field: &Field) -> Result<FieldLayers, ExportError> {
    let geo = FieldGeo::of(field)?;
    let lines = line_features(field, &geo)?;
    let areas = area_features(field, &geo)?;
    Ok(FieldLayers { lines: collection("field", lines), areas: collection("areas", areas) })
}

/// The lines layer: each row's planted stretches, each lane's centre line and each blocked
/// stretch on its lane's centre.
fn line_features(field: &Field, geo: &FieldGeo) -> Result<Vec<Value>, GeoError> {
    let row_length_m = field.row_length_m();
    let mut lines = Vec::new();
    for row in 1..=field.rows() {
        let x_m = field.row_x_m(row);
        for (from, to) in field.planted_stretches() {
            lines.push(feature(
                geo.line(&[(x_m, from), (x_m, to)])?,
                json!({ "kind": "row", "name": format!("row {row}"), "row": row,
                        "from_y_m": metres(from), "to_y_m": metres(to) }),
            ));
        }
    }
    for lane in field.lanes() {
        let x_m = field.lane_x_m(lane);
        lines.push(feature(
            geo.line(&[(x_m, 0.0), (x_m, row_length_m)])?,
            json!({ "kind": "lane", "name": format!("lane {lane}"), "lane": lane,
                    "from_y_m": 0.0, "to_y_m": metres(row_length_m) }),
        ));
    }
    for b in field.blocked() {
        let x_m = field.lane_x_m(b.lane);
        lines.push(feature(
            geo.line(&[(x_m, b.from_y_m), (x_m, b.to_y_m)])?,
            json!({ "kind": "blocked", "name": format!("lane {} blocked", b.lane), "lane": b.lane,
                    "from_y_m": metres(b.from_y_m), "to_y_m": metres(b.to_y_m) }),
        ));
    }
    Ok(lines)
}

/// The areas layer: the boundary (with the attributes an import reads back), the two
/// headlands, the alleys and the obstacles.
fn area_features(field: &Field, geo: &FieldGeo) -> Result<Vec<Value>, GeoError> {
    let crs = field.geo().map(|r| r.crs.clone()).unwrap_or_default();
    let row_length_m = field.row_length_m();
    let lanes = field.lanes();
    let row_spacing_m = field.row_spacing_m();
    let (x0, x1) = (
        field.lane_x_m(*lanes.start()) - row_spacing_m / 2.0,
        field.lane_x_m(*lanes.end()) + row_spacing_m / 2.0,
    );
    let headland_m = field.headland_m();
    let width = x1 - x0;
    let mut areas = vec![feature(
        geo.rect(x0, x1, -headland_m, row_length_m + headland_m)?,
        json!({ "kind": "boundary", "name": field.name(), "field": field.name(),
                "crs": crs, "outer_lanes": field.outer_lanes(),
                "row_width_m": metres(field.row_width_m()), "headland_m": metres(headland_m),
                "area_ha": (width * (row_length_m + 2.0 * headland_m) / 10.0).round() / 1e3 }),
    )];
    let ends = [("bottom", -headland_m, 0.0), ("top", row_length_m, row_length_m + headland_m)];
    for (end, y0, y1) in ends {
        areas.push(feature(
            geo.rect(x0, x1, y0, y1)?,
            json!({ "kind": "headland", "name": format!("{end} headland"), "end": end,
                    "depth_m": metres(headland_m) }),
        ));
    }
    for (i, a) in field.alleys().iter().enumerate() {
        let (y0, y1) = (a.y_m - a.width_m / 2.0, a.y_m + a.width_m / 2.0);
        areas.push(feature(
            geo.rect(x0, x1, y0, y1)?,
            json!({ "kind": "alley", "name": format!("alley {}", i + 1),
                    "y_m": metres(a.y_m), "width_m": metres(a.width_m) }),
        ));
    }
    for o in field.obstacles() {
        let corners: Vec<(f64, f64)> = o.polygon.exterior().coords().map(|c| (c.x, c.y)).collect();
        // geo closes its rings: the last corner repeats the first.
        let open = &corners[..corners.len().saturating_sub(1)];
        areas.push(feature(geo.ring(open)?, json!({ "kind": "obstacle", "name": o.name })));
    }
    Ok(areas)
}

/// Items joined by commas, or `none`.
fn listed(items: &[String]) -> String {
    if items.is_empty() { "none".to_string() } else { items.join(", ") }
}

/// The field for a person: its rows, lanes, alleys, blocks, obstacles, geo-reference and
/// area.
pub fn describe(field: &Field) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let (row_spacing_m, row_length_m) = (field.row_spacing_m(), field.row_length_m());
    let lanes = field.lanes();
    let _ = writeln!(out, "field {}", field.name());
    let _ = writeln!(
        out,
        "rows      {} rows, {row_spacing_m} m apart, {row_length_m} m long (row k at x = (k-1) x {row_spacing_m} m)",
        field.rows()
    );
    let _ = writeln!(
        out,
        "lanes     {} lanes, {}..={}{}",
        field.lane_count(),
        lanes.start(),
        lanes.end(),
        if field.outer_lanes() { " (with the outer lanes beyond the edge rows)" } else { "" }
    );
    let _ = writeln!(
        out,
        "headlands {} m beyond each row end; plant band {} m wide",
        field.headland_m(),
        field.row_width_m()
    );
    let alleys: Vec<String> =
        field.alleys().iter().map(|a| format!("y {} m ({} m wide)", a.y_m, a.width_m)).collect();
    let _ = writeln!(out, "alleys    {}", listed(&alleys));
    let blocks: Vec<String> = field
        .blocked()
        .iter()
        .map(|b| format!("lane {} y {}..{} m", b.lane, b.from_y_m, b.to_y_m))
        .collect();
    let _ = writeln!(out, "blocked   {}", listed(&blocks));
    let obstacles: Vec<String> = field
        .obstacles()
        .iter()
        .map(|o| {
            let ((x0, y0), (x1, y1)) = o.bounds();
            format!("{} (x {x0}..{x1} m, y {y0}..{y1} m)", o.name)
        })
        .collect();
    let _ = writeln!(out, "obstacles {}", listed(&obstacles));
    let width = field.lane_x_m(*lanes.end()) - field.lane_x_m(*lanes.start()) + row_spacing_m;
    let headland_m = field.headland_m();
    let _ = writeln!(
        out,
        "area      {:.2} ha planted ({:.1} x {row_length_m} m), {:.2} ha with the headlands",
        width * row_length_m / 1e4,
        width,
        width * (row_length_m + 2.0 * headland_m) / 1e4
    );
    match field.geo() {
        None => {
            let _ = writeln!(
                out,
                "geo       none (no crs, origin, row_azimuth_deg: GPS positions and GeoJSON need them)"
            );
        }
        Some(r) => {
            let _ = write!(
                out,
                "geo       {}, origin (row 1's bottom end) easting {} m, northing {} m, rows at {} deg from grid north",
                r.crs, r.origin_easting_m, r.origin_northing_m, r.row_azimuth_deg
            );
            if let Ok((lat, lon)) = r.with_geo(|g| g.wgs84_from_field(0.0, 0.0)).and_then(|x| x) {
                let (ns, ew) =
                    (if lat >= 0.0 { 'N' } else { 'S' }, if lon >= 0.0 { 'E' } else { 'W' });
                let _ = write!(out, "; origin at {:.8} {ns}, {:.8} {ew}", lat.abs(), lon.abs());
            }
            let _ = writeln!(out);
        }
    }
    out
}
