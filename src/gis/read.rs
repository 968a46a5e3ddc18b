//! Reading GIS files into [`Layer`]s: GeoJSON here (the `geojson` crate), ESRI Shapefile
//! in `read/shp.rs` (the `shapefile` crate) and KML/KMZ in `read/kml.rs` (the `kml` crate),
//! chosen by the file's extension. Every reader bounds what it reads (64 MB a file, as
//! missions and fields) and turns a malformed file into an error naming it, never a panic.

mod kml;
mod shp;

use std::path::Path;

use serde_json::{Map, Value};

use super::import_error::ImportError;
use super::layers::{Coords, Feature, Layer, Place, Shape, SourceCrs};
use crate::input::{MAX_FILE_BYTES, ReadError};

/// Reads one file; `crs` is `--crs`, for files that state none.
pub fn read(path: &Path, crs: Option<&str>) -> Result<Layer, ImportError> {
    let file = path.display().to_string();
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or_default().to_lowercase();
    let layer = match extension.as_str() {
        "geojson" | "json" => geojson(&file, &text(path)?)?,
        "shp" => shp::read(path)?,
        "kml" => kml::read(&file, &text(path)?)?,
        "kmz" => kml::read(&file, &kml::kmz_document(path)?)?,
        _ => return Err(ImportError::Format { file }),
    };
    with_given_crs(layer, crs)
}

/// `--crs` for a file that states no CRS; a file that states another is refused.
fn with_given_crs(mut layer: Layer, crs: Option<&str>) -> Result<Layer, ImportError> {
    let Some(given) = crs else { return Ok(layer) };
    match &layer.crs {
        SourceCrs::Missing => {
            layer.crs = SourceCrs::Given { definition: given.to_string(), from: "--crs" };
        }
        SourceCrs::Given { definition, .. } if definition.eq_ignore_ascii_case(given) => {}
        SourceCrs::Wgs84 if is_wgs84(given) => {}
        stated => {
            let stated = match stated {
                SourceCrs::Given { definition, from } => {
                    format!("{} (its {from})", short(definition))
                }
                _ => "WGS84 longitude/latitude".to_string(),
            };
            return Err(ImportError::CrsConflict {
                file: layer.file,
                stated,
                given: given.to_string(),
            });
        }
    }
    Ok(layer)
}

/// A CRS definition for a message: a code as it is, WKT by its name.
pub(super) fn short(definition: &str) -> String {
    if definition.len() <= 40 {
        return definition.to_string();
    }
    let name = definition.split('"').nth(1).unwrap_or("WKT");
    format!("\"{name}\" (WKT)")
}

/// Whether a CRS name is WGS84 longitude/latitude as GeoJSON means it.
pub(super) fn is_wgs84(name: &str) -> bool {
    let n = name.to_ascii_uppercase();
    n == "EPSG:4326" || n.ends_with("CRS84") || n.ends_with("EPSG::4326") || n == "WGS84"
}

fn text(path: &Path) -> Result<String, ImportError> {
    crate::input::read_text(path, MAX_FILE_BYTES).map_err(|e| ImportError::Read {
        file: path.display().to_string(),
        message: match e {
            ReadError::Io(e) => e.to_string(),
            ReadError::TooLarge { limit_bytes } => {
                format!("larger than {}", crate::input::size(limit_bytes))
            }
        },
    })
}

/// A GeoJSON file's text (`file` names it in errors): a FeatureCollection, a Feature or a
/// bare Geometry. Its CRS is WGS84 (RFC 7946) unless it carries the old `crs` member GDAL
/// still writes for projected data.
pub fn geojson(file: &str, text: &str) -> Result<Layer, ImportError> {
    let parse =
        |message: String| ImportError::Parse { file: file.to_string(), format: "GeoJSON", message };
    let value: geojson::GeoJson = text.parse().map_err(|e: geojson::Error| parse(e.to_string()))?;
    let (features, members) = match value {
        geojson::GeoJson::FeatureCollection(c) => (c.features, c.foreign_members),
        geojson::GeoJson::Feature(f) => (vec![f], None),
        geojson::GeoJson::Geometry(g) => (vec![geojson::Feature::from(g)], None),
    };
    let members = members.unwrap_or_default();
    let layer_name = members.get("name").and_then(Value::as_str).map(str::to_string);
    let crs = match members
        .get("crs")
        .and_then(|c| c.pointer("/properties/name"))
        .and_then(Value::as_str)
    {
        None => SourceCrs::Wgs84,
        Some(name) if is_wgs84(name) => SourceCrs::Wgs84,
        Some(name) => SourceCrs::Given { definition: crs_code(name), from: "`crs` member" },
    };
    let mut out = Vec::with_capacity(features.len());
    for (index, feature) in features.into_iter().enumerate() {
        let properties = feature.properties.unwrap_or_default();
        let place = Place { file: file.to_string(), index, name: name_of(&properties) };
        let shape = match feature.geometry {
            None => Shape::Empty,
            Some(g) => shape(&g.value).map_err(|m| parse(format!("feature {}: {m}", index + 1)))?,
        };
        out.push(Feature { place, shape, properties, layer: layer_name.clone() });
    }
    Ok(Layer { file: file.to_string(), crs, features: out })
}

/// `urn:ogc:def:crs:EPSG::32616` as `EPSG:32616`; other names as they are.
fn crs_code(name: &str) -> String {
    match name.strip_prefix("urn:ogc:def:crs:") {
        Some(rest) => {
            let parts: Vec<&str> = rest.split(':').collect();
            match (parts.first(), parts.last()) {
                (Some(authority), Some(code)) if !code.is_empty() => format!("{authority}:{code}"),
                _ => name.to_string(),
            }
        }
        None => name.to_string(),
    }
}

/// A feature's name: a `name` (or `Name`, `label`, `id`) attribute.
pub(super) fn name_of(properties: &Map<String, Value>) -> Option<String> {
    ["name", "label", "id"].iter().find_map(|key| {
        let (_, v) = properties.iter().find(|(k, _)| k.eq_ignore_ascii_case(key))?;
        match v {
            Value::String(s) if !s.trim().is_empty() => Some(s.trim().chars().take(80).collect()),
            Value::Number(n) => Some(n.to_string()),
            _ => None,
        }
    })
}

fn position(p: &geojson::Position) -> Result<[f64; 2], String> {
    match p.as_slice() {
        [x, y, ..] if x.is_finite() && y.is_finite() => Ok([*x, *y]),
        [_, _, ..] => Err("a coordinate is not a finite number".into()),
        _ => Err("a position has fewer than two coordinates".into()),
    }
}

fn line(points: &[geojson::Position]) -> Result<Coords, String> {
    points.iter().map(position).collect()
}

fn shape(value: &geojson::GeometryValue) -> Result<Shape, String> {
    use geojson::GeometryValue as G;
    let polygon = |rings: &Vec<Vec<geojson::Position>>| {
        rings.iter().map(|r| line(r)).collect::<Result<Vec<_>, _>>()
    };
    Ok(match value {
        G::Point { .. } => Shape::Points(1),
        G::MultiPoint { coordinates } => Shape::Points(coordinates.len()),
        G::LineString { coordinates } => Shape::Lines(vec![line(coordinates)?]),
        G::MultiLineString { coordinates } => {
            Shape::Lines(coordinates.iter().map(|l| line(l)).collect::<Result<_, _>>()?)
        }
        G::Polygon { coordinates } => Shape::Polygons(vec![polygon(coordinates)?]),
        G::MultiPolygon { coordinates } => {
            Shape::Polygons(coordinates.iter().map(polygon).collect::<Result<_, _>>()?)
        }
        G::GeometryCollection { geometries } => {
            let mut shapes =
                geometries.iter().map(|g| shape(&g.value)).collect::<Result<Vec<_>, _>>()?;
            merge(&mut shapes)?
        }
    })
}

/// One shape of several of the same type; a mix of lines and polygons is an error.
pub(super) fn merge(shapes: &mut Vec<Shape>) -> Result<Shape, String> {
    let mut out = Shape::Empty;
    for shape in shapes.drain(..) {
        out = match (out, shape) {
            (Shape::Empty, s) | (s, Shape::Empty) => s,
            (Shape::Points(a), Shape::Points(b)) => Shape::Points(a + b),
            (Shape::Points(a), _) | (_, Shape::Points(a)) => Shape::Points(a),
            (Shape::Lines(mut a), Shape::Lines(b)) => {
                a.extend(b);
                Shape::Lines(a)
            }
            (Shape::Polygons(mut a), Shape::Polygons(b)) => {
                a.extend(b);
                Shape::Polygons(a)
            }
            _ => {
                return Err(
                    "a geometry collection mixes lines and polygons: give each its own feature"
                        .into(),
                );
            }
        };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geojson_reads_lines_polygons_and_the_old_crs_member() {
        let text = r#"{"type":"FeatureCollection","name":"rows",
            "crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::32616"}},
            "features":[
              {"type":"Feature","properties":{"row":1,"name":"r1"},"geometry":{"type":"LineString","coordinates":[[1,2],[3,4,5]]}},
              {"type":"Feature","properties":null,"geometry":{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,0]]]}},
              {"type":"Feature","properties":{},"geometry":null}
            ]}"#;
        let layer = geojson("f.geojson", text).expect("reads");
        assert_eq!(
            layer.crs,
            SourceCrs::Given { definition: "EPSG:32616".into(), from: "`crs` member" }
        );
        assert_eq!(layer.features[0].shape, Shape::Lines(vec![vec![[1.0, 2.0], [3.0, 4.0]]]));
        assert_eq!(layer.features[0].place.name.as_deref(), Some("r1"));
        assert_eq!(layer.features[0].row_number(), Some(1));
        assert!(matches!(layer.features[1].shape, Shape::Polygons(_)));
        assert_eq!(layer.features[2].shape, Shape::Empty);
        assert_eq!(layer.features[0].layer.as_deref(), Some("rows"));
    }

    #[test]
    fn bad_geojson_is_an_error_naming_the_file() {
        for text in ["", "{", "[1,2]", r#"{"type":"LineString","coordinates":[[1],[2]]}"#] {
            match geojson("bad.geojson", text) {
                Err(ImportError::Parse { file, .. }) => assert_eq!(file, "bad.geojson"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }
}
