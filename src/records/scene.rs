//! What Foxglove draws of a field and a plan: `foxglove.SceneUpdate` entities in the field
//! frame for the 3D panel (rows as their plant bands' centre lines, headlands, alleys,
//! blocked lane stretches, obstacles, the planned path) and GeoJSON in WGS84 for the Map
//! panel (the field's layers as `field show --geojson` writes them, and the path).

use serde_json::{Value, json};

use crate::field::Field;

/// Colours, as Foxglove's `{r, g, b, a}`.
const ROW: [f64; 4] = [0.2, 0.6, 0.2, 1.0];
const HEADLAND: [f64; 4] = [0.6, 0.5, 0.3, 1.0];
const ALLEY: [f64; 4] = [0.8, 0.7, 0.4, 1.0];
const BLOCKED: [f64; 4] = [0.9, 0.1, 0.1, 1.0];
const OBSTACLE: [f64; 4] = [1.0, 0.5, 0.0, 1.0];
const PLAN: [f64; 4] = [0.1, 0.4, 1.0, 1.0];

/// Foxglove's line types.
const LINE_STRIP: u8 = 0;
const LINE_LOOP: u8 = 1;
const LINE_LIST: u8 = 2;

fn line(kind: u8, points: &[(f64, f64)], thickness: f64, color: [f64; 4]) -> Value {
    let points: Vec<Value> =
        points.iter().map(|&(x, y)| json!({ "x": x, "y": y, "z": 0.0 })).collect();
    json!({
        "type": kind,
        "pose": { "position": { "x": 0.0, "y": 0.0, "z": 0.0 },
                  "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } },
        "thickness": thickness,
        "scale_invariant": false,
        "points": points,
        "color": { "r": color[0], "g": color[1], "b": color[2], "a": color[3] },
        "colors": [],
        "indices": [],
    })
}

/// One entity of lines, kept until replaced (a lifetime of zero).
fn entity(id: &str, timestamp: &Value, lines: Vec<Value>) -> Value {
    json!({
        "timestamp": timestamp, "frame_id": "field", "id": id,
        "lifetime": { "sec": 0, "nsec": 0 }, "frame_locked": false, "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": lines,
        "triangles": [], "texts": [], "models": [],
    })
}

fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> [(f64, f64); 4] {
    [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
}

/// The field in the field frame: one `SceneUpdate` of an entity per kind of feature.
pub fn field_scene(field: &Field, timestamp: Value) -> Value {
    let spacing = field.row_spacing_m();
    let (first, last) = (*field.lanes().start(), *field.lanes().end());
    let x0 = field.lane_x_m(first).min(field.row_x_m(1)) - spacing / 2.0;
    let x1 = field.lane_x_m(last).max(field.row_x_m(field.rows())) + spacing / 2.0;
    let (length, headland) = (field.row_length_m(), field.headland_m());
    let mut rows = Vec::new();
    for row in 1..=field.rows() {
        let x = field.row_x_m(row);
        for (from, to) in field.planted_stretches() {
            rows.extend([(x, from), (x, to)]);
        }
    }
    let headlands = vec![
        line(LINE_LOOP, &rectangle(x0, -headland, x1, 0.0), 0.05, HEADLAND),
        line(LINE_LOOP, &rectangle(x0, length, x1, length + headland), 0.05, HEADLAND),
    ];
    let alleys = field
        .alleys()
        .iter()
        .map(|a| {
            let (y0, y1) = (a.y_m - a.width_m / 2.0, a.y_m + a.width_m / 2.0);
            line(LINE_LOOP, &rectangle(x0, y0, x1, y1), 0.05, ALLEY)
        })
        .collect();
    let mut blocked = Vec::new();
    for b in field.blocked() {
        let x = field.lane_x_m(b.lane);
        blocked.extend([(x, b.from_y_m), (x, b.to_y_m)]);
    }
    let obstacles = field
        .obstacles()
        .iter()
        .map(|o| {
            let ring: Vec<(f64, f64)> =
                o.polygon.exterior().points().map(|p| (p.x(), p.y())).collect();
            line(LINE_LOOP, &ring, 0.08, OBSTACLE)
        })
        .collect();
    let mut entities = vec![
        entity("rows", &timestamp, vec![line(LINE_LIST, &rows, field.row_width_m(), ROW)]),
        entity("headlands", &timestamp, headlands),
        entity("alleys", &timestamp, alleys),
        entity("obstacles", &timestamp, obstacles),
    ];
    if !blocked.is_empty() {
        entities.push(entity("blocked", &timestamp, vec![line(LINE_LIST, &blocked, 0.1, BLOCKED)]));
    }
    json!({ "deletions": [], "entities": entities })
}

/// The planned path (field frame) as a `SceneUpdate` replacing the last.
pub fn plan_scene(path: &[[f64; 2]], timestamp: Value) -> Value {
    let points: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
    let lines = vec![line(LINE_STRIP, &points, 0.06, PLAN)];
    json!({ "deletions": [], "entities": [entity("plan", &timestamp, lines)] })
}

/// The field's layers in WGS84 as one FeatureCollection (its lines, then its areas), for a
/// geo-referenced field.
pub fn field_geojson(field: &Field) -> Option<String> {
    let layers = crate::gis::field_layers(field).ok()?;
    let mut features = layers.lines["features"].as_array().cloned().unwrap_or_default();
    features.extend(layers.areas["features"].as_array().cloned().unwrap_or_default());
    let collection = json!({ "type": "FeatureCollection", "features": features });
    Some(collection.to_string())
}

/// The planned path in WGS84, for a geo-referenced field.
pub fn plan_geojson(field: &Field, path: &[[f64; 2]]) -> Option<String> {
    let geo = crate::gis::export::FieldGeo::of(field).ok()?;
    let coordinates: Vec<Value> =
        path.iter().map(|p| geo.lonlat(p[0], p[1])).collect::<Result<_, _>>().ok()?;
    let feature = json!({
        "type": "Feature",
        "geometry": { "type": "LineString", "coordinates": coordinates },
        "properties": { "kind": "plan" },
    });
    Some(json!({ "type": "FeatureCollection", "features": [feature] }).to_string())
}
