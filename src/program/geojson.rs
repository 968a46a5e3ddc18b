//! A program as GeoJSON in WGS84, for QGIS and GDAL: two FeatureCollections, each of one
//! geometry type so that either converts to a shapefile as it is (`ogr2ogr -f "ESRI
//! Shapefile"` takes one geometry type per layer): the start and the samples as Points, and
//! the planned path as LineStrings, one per trip, its row switches out on the headland where
//! the robot turns (`Robot::switch_exit_m`, as the runner drives them); the field's own
//! layers are `gis::field_layers`. Coordinates are rounded to 1e-9 degrees
//! (0.1 mm) and metres to the millimetre, so no float noise (`673.5600000000001`) reaches a
//! GIS table. Written as serde_json values, as `gis::export` writes the field's layers.

use serde_json::{Value, json};

use super::{Crossing, Outcome, Phase, Program, Trip};
use crate::field::GeoError;
use crate::gis::export::{FieldGeo, metres};
use crate::mission::Mission;

/// Why a program cannot be exported: the field is not geo-referenced, or PROJ failed.
pub use crate::gis::ExportError as GeoJsonError;

/// The two layers of a program.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoJsonLayers {
    /// The start and the samples: a FeatureCollection of Points.
    pub points: Value,
    /// The planned path: a FeatureCollection of LineStrings, one per trip (to a sample, or to
    /// the finish).
    pub path: Value,
}

/// The path and samples of `program` as GeoJSON layers.
pub fn to_geojson(program: &Program, mission: &Mission) -> Result<GeoJsonLayers, GeoJsonError> {
    let field = &mission.field;
    let geo = FieldGeo::of(field)?;
    let lonlat = |x: f64, y: f64| geo.lonlat(x, y);
    let start = mission.start;
    let mut from = lonlat(field.lane_x_m(start.lane), start.y_m)?;
    let mut lines = Vec::new();
    let trips = program.steps.iter().filter_map(|s| match &s.outcome {
        Outcome::Planned(trip) => Some((Some(s), trip)),
        _ => None,
    });
    for (step, trip) in trips.chain(program.finish.as_ref().map(|t| (None, t))) {
        let mut path = vec![from.clone()];
        push_trip(&mut path, trip, lonlat, mission)?;
        from = path.last().cloned().unwrap_or(from);
        lines.push(json!({
            "type": "Feature",
            "geometry": { "type": "LineString", "coordinates": path },
            "properties": {
                "kind": if step.is_some() { "trip" } else { "finish" },
                "sample": step.map(|s| s.sample + 1),
                "length_m": metres(trip.length_m),
            },
        }));
    }
    let mut points = vec![json!({
        "type": "Feature",
        "geometry": { "type": "Point", "coordinates": lonlat(field.lane_x_m(start.lane), start.y_m)? },
        "properties": {
            "kind": "start", "mission": program.mission, "lane": start.lane,
            "y_m": metres(start.y_m), "heading": start.heading.name(),
            "path_length_m": metres(program.totals.length_m),
        },
    })];
    // A planned sample's visit: its number in the order the robot will take it (the sample
    // log's and the progress lines' number); a skipped or failed one has none.
    let mut visits = 0;
    for step in &program.steps {
        let visit = matches!(step.outcome, Outcome::Planned(_)).then(|| {
            visits += 1;
            visits
        });
        let outcome = match step.outcome {
            Outcome::Planned(_) => "planned",
            Outcome::Skipped { .. } => "skipped",
            Outcome::Failed { .. } => "failed",
        };
        let snap_m = mission.samples.get(step.sample).and_then(|s| s.gps).map(|g| metres(g.snap_m));
        points.push(json!({
            "type": "Feature",
            "geometry": { "type": "Point", "coordinates": lonlat(field.row_x_m(step.row), step.y_m)? },
            "properties": {
                "kind": "sample",
                "visit": visit,
                "index": step.sample + 1,
                "row": step.row,
                "y_m": metres(step.y_m),
                "label": step.label,
                "outcome": outcome,
                "gps_snap_m": snap_m,
            },
        }));
    }
    Ok(GeoJsonLayers {
        points: json!({ "type": "FeatureCollection", "features": points }),
        path: json!({ "type": "FeatureCollection", "features": lines }),
    })
}

/// Appends the corners of a trip: the end of every lane drive, and every row switch by
/// where the robot turns: out on the headland (or in the alley), across, and back in.
fn push_trip(
    path: &mut Vec<Value>,
    trip: &Trip,
    lonlat: impl Fn(f64, f64) -> Result<Value, GeoError>,
    mission: &Mission,
) -> Result<(), GeoError> {
    for (x, y) in trip_points(trip, mission) {
        path.push(lonlat(x, y)?);
    }
    Ok(())
}

/// The corners of a trip in the field frame, after where it starts: the end of every lane
/// drive, and every row switch by where the robot turns (out on the headland or in the
/// alley, across, and back in; a switch around an obstacle by its corners).
pub fn trip_points(trip: &Trip, mission: &Mission) -> Vec<(f64, f64)> {
    let field = &mission.field;
    let clear = mission.robot.switch_exit_m();
    let mut path = Vec::new();
    for phase in &trip.phases {
        match phase {
            Phase::FollowLane { lane, to_y_m, .. } => path.push((field.lane_x_m(*lane), *to_y_m)),
            Phase::SwitchLane { at, from_lane, to_lane, y_m, via, .. } => {
                if via.is_empty() {
                    let turn_y_m = match at {
                        Crossing::Bottom => -clear,
                        Crossing::Top => field.row_length_m() + clear,
                        Crossing::Alley(alley_y_m) => *alley_y_m,
                    };
                    if turn_y_m != *y_m {
                        path.push((field.lane_x_m(*from_lane), turn_y_m));
                        path.push((field.lane_x_m(*to_lane), turn_y_m));
                    }
                }
                path.extend(via.iter().map(|c| (c.x_m, c.y_m)));
                path.push((field.lane_x_m(*to_lane), *y_m))
            }
            Phase::Sample { .. } => {}
        }
    }
    path
}
