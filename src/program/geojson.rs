//! A program as GeoJSON in WGS84, for QGIS: the planned path as a LineString, the start and
//! the samples as Points. Written with serde_json: a FeatureCollection of three geometry
//! kinds is a few lines, and the `geojson` crate would add geo-types for nothing more.

use serde_json::{Value, json};

use super::{Outcome, Phase, Program, Trip};
use crate::field::GeoError;
use crate::mission::Mission;

/// Why a program cannot be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeoJsonError {
    #[error(
        "field {field} has no geo-reference (crs, origin, row_azimuth_deg), so the path has no place on the earth"
    )]
    NoGeoReference { field: String },
    #[error(transparent)]
    Geo(#[from] GeoError),
}

/// The path and samples of `program` as a GeoJSON FeatureCollection.
pub fn to_geojson(program: &Program, mission: &Mission) -> Result<Value, GeoJsonError> {
    let field = &mission.field;
    let reference = field
        .geo()
        .ok_or_else(|| GeoJsonError::NoGeoReference { field: field.name().to_string() })?;
    let geo = reference.geo()?;
    let lonlat = |x: f64, y: f64| -> Result<Value, GeoError> {
        let (lat, lon) = geo.wgs84_from_field(x, y)?;
        Ok(json!([lon, lat]))
    };
    let start = mission.start;
    let mut path = vec![lonlat(field.lane_x_m(start.lane), start.y)?];
    let trips = program
        .steps
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        })
        .chain(program.finish.as_ref());
    for trip in trips {
        push_trip(&mut path, trip, lonlat, field)?;
    }
    let mut features = vec![
        json!({
            "type": "Feature",
            "geometry": { "type": "LineString", "coordinates": path },
            "properties": { "kind": "path", "mission": program.mission, "length_m": program.totals.length_m },
        }),
        json!({
            "type": "Feature",
            "geometry": { "type": "Point", "coordinates": lonlat(field.lane_x_m(start.lane), start.y)? },
            "properties": { "kind": "start", "lane": start.lane, "y_m": start.y, "heading": start.heading.name() },
        }),
    ];
    for step in &program.steps {
        let outcome = match step.outcome {
            Outcome::Planned(_) => "planned",
            Outcome::Skipped { .. } => "skipped",
            Outcome::Failed { .. } => "failed",
        };
        let snap_m = mission.samples.get(step.sample).and_then(|s| s.gps).map(|g| g.snap_m);
        features.push(json!({
            "type": "Feature",
            "geometry": { "type": "Point", "coordinates": lonlat(field.row_x_m(step.row), step.y_m)? },
            "properties": {
                "kind": "sample",
                "index": step.sample + 1,
                "row": step.row,
                "y_m": step.y_m,
                "label": step.label,
                "outcome": outcome,
                "gps_snap_m": snap_m,
            },
        }));
    }
    Ok(json!({ "type": "FeatureCollection", "features": features }))
}

/// Appends the corners of a trip: the end of every lane drive and every lane switch.
fn push_trip(
    path: &mut Vec<Value>,
    trip: &Trip,
    lonlat: impl Fn(f64, f64) -> Result<Value, GeoError>,
    field: &crate::field::Field,
) -> Result<(), GeoError> {
    for phase in &trip.phases {
        match phase {
            Phase::FollowLane { lane, to_y, .. } => {
                path.push(lonlat(field.lane_x_m(*lane), *to_y)?)
            }
            Phase::SwitchLane { to_lane, y, via, .. } => {
                // A switch around an obstacle goes by its corners.
                for c in via {
                    path.push(lonlat(c.x_m, c.y_m)?);
                }
                path.push(lonlat(field.lane_x_m(*to_lane), *y)?)
            }
            Phase::Sample { .. } => {}
        }
    }
    Ok(())
}
