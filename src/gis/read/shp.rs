//! ESRI Shapefile: the .shp's shapes (the `shapefile` crate), the .dbf's records as
//! attributes when it is there, and the .prj's WKT as the CRS (PROJ reads ESRI WKT).

use std::path::Path;

use serde_json::{Map, Value};
use shapefile::dbase::FieldValue;
use shapefile::{Shape, ShapeReader};

use super::super::import_error::ImportError;
use super::super::layers::{self, Coords, Feature, Layer, Place, SourceCrs};
use crate::input::MAX_FILE_BYTES;

pub(super) fn read(path: &Path) -> Result<Layer, ImportError> {
    let file = path.display().to_string();
    let read_error = |message: String| ImportError::Read { file: file.clone(), message };
    let parse = |message: String| ImportError::Parse {
        file: file.clone(),
        format: "ESRI Shapefile",
        message,
    };
    for part in ["shp", "dbf", "shx", "prj"] {
        let size = std::fs::metadata(path.with_extension(part)).map(|m| m.len()).unwrap_or(0);
        if size > MAX_FILE_BYTES {
            return Err(read_error(format!(
                "its .{part} is larger than {}",
                crate::input::size(MAX_FILE_BYTES)
            )));
        }
    }
    if !path.is_file() {
        return Err(read_error("no such file".into()));
    }
    let mut shapes = ShapeReader::from_path(path).map_err(|e| parse(e.to_string()))?;
    let shapes: Vec<Shape> =
        shapes.iter_shapes().collect::<Result<_, _>>().map_err(|e| parse(e.to_string()))?;
    let dbf = path.with_extension("dbf");
    let records: Vec<Map<String, Value>> = if dbf.is_file() {
        let mut reader = shapefile::dbase::Reader::from_path(&dbf)
            .map_err(|e| parse(format!("its .dbf: {e}")))?;
        let records = reader.read().map_err(|e| parse(format!("its .dbf: {e}")))?;
        // A record a shape, in order: with fewer or more, the attributes (kinds, row
        // numbers) would belong to the wrong shapes.
        if records.len() != shapes.len() {
            return Err(parse(format!(
                "its .dbf has {} records for the .shp's {} shapes: they are not one layer (a file replaced, or cut short); export the layer again",
                records.len(),
                shapes.len()
            )));
        }
        records.into_iter().map(attributes).collect()
    } else {
        Vec::new()
    };
    let prj = path.with_extension("prj");
    let crs = match std::fs::read_to_string(&prj) {
        Ok(wkt) if !wkt.trim().is_empty() => {
            SourceCrs::Given { definition: wkt.trim().to_string(), from: ".prj" }
        }
        _ => SourceCrs::Missing,
    };
    // The layer's name is the file's, as GDAL names it.
    let layer_name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let features = shapes
        .into_iter()
        .enumerate()
        .map(|(index, shape)| {
            let properties = records.get(index).cloned().unwrap_or_default();
            let place = Place { file: file.clone(), index, name: super::name_of(&properties) };
            Feature { place, shape: convert(shape), properties, layer: layer_name.clone() }
        })
        .collect();
    Ok(Layer { file, crs, features })
}

fn attributes(record: shapefile::dbase::Record) -> Map<String, Value> {
    let mut out = Map::new();
    for (name, value) in record {
        let value = match value {
            FieldValue::Character(Some(s)) | FieldValue::Memo(s) => Value::String(s),
            FieldValue::Numeric(Some(x)) | FieldValue::Double(x) | FieldValue::Currency(x) => {
                serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
            }
            FieldValue::Float(Some(x)) => {
                serde_json::Number::from_f64(f64::from(x)).map_or(Value::Null, Value::Number)
            }
            FieldValue::Integer(i) => Value::from(i),
            FieldValue::Logical(Some(b)) => Value::Bool(b),
            _ => Value::Null,
        };
        out.insert(name, value);
    }
    out
}

fn xy<P: shapefile::record::traits::HasXY>(points: &[P]) -> Coords {
    points.iter().map(|p| [p.x(), p.y()]).collect()
}

fn rings<P: shapefile::record::traits::HasXY>(
    rings: &[shapefile::PolygonRing<P>],
) -> Vec<Vec<Coords>> {
    // A shapefile lists a polygon's outer rings, each followed by its holes.
    let mut polygons: Vec<Vec<Coords>> = Vec::new();
    for ring in rings {
        match ring {
            shapefile::PolygonRing::Outer(p) => polygons.push(vec![xy(p)]),
            shapefile::PolygonRing::Inner(p) => match polygons.last_mut() {
                Some(polygon) => polygon.push(xy(p)),
                None => polygons.push(vec![xy(p)]),
            },
        }
    }
    polygons
}

fn convert(shape: Shape) -> layers::Shape {
    use layers::Shape as S;
    match shape {
        Shape::NullShape => S::Empty,
        Shape::Point(_) | Shape::PointM(_) | Shape::PointZ(_) => S::Points(1),
        Shape::Multipoint(m) => S::Points(m.points().len()),
        Shape::MultipointM(m) => S::Points(m.points().len()),
        Shape::MultipointZ(m) => S::Points(m.points().len()),
        Shape::Polyline(l) => S::Lines(l.parts().iter().map(|p| xy(p)).collect()),
        Shape::PolylineM(l) => S::Lines(l.parts().iter().map(|p| xy(p)).collect()),
        Shape::PolylineZ(l) => S::Lines(l.parts().iter().map(|p| xy(p)).collect()),
        Shape::Polygon(p) => S::Polygons(rings(p.rings())),
        Shape::PolygonM(p) => S::Polygons(rings(p.rings())),
        Shape::PolygonZ(p) => S::Polygons(rings(p.rings())),
        Shape::Multipatch(_) => S::Empty,
    }
}
