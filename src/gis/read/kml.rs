//! KML and KMZ (the `kml` crate; a KMZ's `doc.kml`, or its first .kml, is unzipped with the
//! `zip` crate). KML is WGS84 longitude/latitude. A Folder is a layer (its name may say
//! what its placemarks are); a Placemark is a feature, its `name` and its ExtendedData
//! (`SimpleData`, as GDAL writes it, or `Data`) its attributes.

use std::io::Read;
use std::path::Path;

use serde_json::{Map, Value};

use super::super::import_error::ImportError;
use super::super::layers::{Coords, Feature, Layer, Place, Shape, SourceCrs};
use crate::input::MAX_FILE_BYTES;

/// Deepest element nesting a KML file may have: the `kml` crate reads nested folders by
/// recursion, and a hostile file of a million nested folders must be an error, not a stack
/// overflow. Real files nest a handful of levels.
const MAX_DEPTH: usize = 256;

/// Whether the XML's elements nest deeper than `max` (a scan of the tags; comments and
/// declarations are passed over).
fn too_deep(text: &str, max: usize) -> bool {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(at) = bytes[i..].iter().position(|&b| b == b'<') {
        let start = i + at + 1;
        let Some(len) = bytes[start..].iter().position(|&b| b == b'>') else { break };
        let tag = &bytes[start..start + len];
        match tag.first() {
            Some(b'/') => depth = depth.saturating_sub(1),
            Some(b'?' | b'!') | None => {}
            Some(_) if tag.last() == Some(&b'/') => {}
            Some(_) => {
                depth += 1;
                if depth > max {
                    return true;
                }
            }
        }
        i = start + len + 1;
    }
    false
}

pub(super) fn read(file: &str, text: &str) -> Result<Layer, ImportError> {
    let parse =
        |message: String| ImportError::Parse { file: file.to_string(), format: "KML", message };
    if too_deep(text, MAX_DEPTH) {
        return Err(parse(format!("its elements nest more than {MAX_DEPTH} deep")));
    }
    let root: kml::Kml = text.parse().map_err(|e: kml::Error| parse(e.to_string()))?;
    let mut features = Vec::new();
    walk(file, &root, None, &mut features).map_err(parse)?;
    Ok(Layer { file: file.to_string(), crs: SourceCrs::Wgs84, features })
}

/// The KML document inside a KMZ: `doc.kml` (Google Earth's name), else the first `.kml`.
pub(super) fn kmz_document(path: &Path) -> Result<String, ImportError> {
    let file = path.display().to_string();
    let parse = |message: String| ImportError::Parse { file: file.clone(), format: "KMZ", message };
    let size = std::fs::metadata(path)
        .map_err(|e| ImportError::Read { file: file.clone(), message: e.to_string() })?
        .len();
    if size > MAX_FILE_BYTES {
        return Err(ImportError::Read {
            file: file.clone(),
            message: format!("larger than {}", crate::input::size(MAX_FILE_BYTES)),
        });
    }
    let opened = std::fs::File::open(path)
        .map_err(|e| ImportError::Read { file: file.clone(), message: e.to_string() })?;
    let mut archive = zip::ZipArchive::new(opened).map_err(|e| parse(e.to_string()))?;
    let names: Vec<String> = (0..archive.len())
        .filter_map(|i| archive.by_index(i).ok().and_then(|e| e.name().ok().map(|n| n.to_string())))
        .collect();
    let name = names
        .iter()
        .find(|n| n.eq_ignore_ascii_case("doc.kml"))
        .or_else(|| names.iter().find(|n| n.to_lowercase().ends_with(".kml")))
        .ok_or_else(|| parse("no .kml inside".into()))?
        .clone();
    let entry = archive.by_name(&name).map_err(|e| parse(e.to_string()))?;
    // The entry's size as the archive says it may lie: bound what is read.
    let mut text = String::new();
    entry
        .take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| parse(format!("{name}: {e}")))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(parse(format!(
            "{name} unzips to more than {}",
            crate::input::size(MAX_FILE_BYTES)
        )));
    }
    Ok(text)
}

fn walk(
    file: &str,
    node: &kml::Kml,
    folder: Option<&str>,
    out: &mut Vec<Feature>,
) -> Result<(), String> {
    use kml::Kml as K;
    match node {
        K::KmlDocument(d) => d.elements.iter().try_for_each(|e| walk(file, e, folder, out)),
        K::Document { elements, .. } => {
            elements.iter().try_for_each(|e| walk(file, e, folder, out))
        }
        K::Folder(f) => {
            let name = f.name.as_deref().or(folder);
            f.elements.iter().try_for_each(|e| walk(file, e, name, out))
        }
        K::Placemark(p) => {
            let mut properties = Map::new();
            if let Some(name) = &p.name {
                properties.insert("name".into(), Value::String(name.clone()));
            }
            for child in &p.children {
                extended_data(child, &mut properties);
            }
            let shape = match &p.geometry {
                Some(g) => shape(g)?,
                None => Shape::Empty,
            };
            let index = out.len();
            let place = Place { file: file.to_string(), index, name: super::name_of(&properties) };
            out.push(Feature { place, shape, properties, layer: folder.map(str::to_string) });
            Ok(())
        }
        _ => Ok(()),
    }
}

/// `SimpleData name="k">v` and `Data name="k"><value>v` anywhere under ExtendedData.
fn extended_data(element: &kml::types::Element, out: &mut Map<String, Value>) {
    let value = match element.name.as_str() {
        "SimpleData" => element.content.clone(),
        "Data" => {
            element.children.iter().find(|c| c.name == "value").and_then(|c| c.content.clone())
        }
        _ => None,
    };
    if let (Some(name), Some(value)) = (element.attrs.get("name"), value) {
        out.insert(name.clone(), Value::String(value.trim().to_string()));
    }
    for child in &element.children {
        extended_data(child, out);
    }
}

fn coords(points: &[kml::types::Coord]) -> Result<Coords, String> {
    points
        .iter()
        .map(|c| {
            if c.x.is_finite() && c.y.is_finite() {
                Ok([c.x, c.y])
            } else {
                Err("a coordinate is not a finite number".to_string())
            }
        })
        .collect()
}

fn shape(geometry: &kml::types::Geometry) -> Result<Shape, String> {
    use kml::types::Geometry as G;
    Ok(match geometry {
        G::Point(_) => Shape::Points(1),
        G::LineString(l) => Shape::Lines(vec![coords(&l.coords)?]),
        G::LinearRing(r) => Shape::Polygons(vec![vec![coords(&r.coords)?]]),
        G::Polygon(p) => {
            let mut rings = vec![coords(&p.outer.coords)?];
            for inner in &p.inner {
                rings.push(coords(&inner.coords)?);
            }
            Shape::Polygons(vec![rings])
        }
        G::MultiGeometry(m) => {
            let mut shapes = m.geometries.iter().map(shape).collect::<Result<Vec<_>, _>>()?;
            super::merge(&mut shapes)?
        }
        _ => Shape::Empty,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gdal_kml_reads_with_its_folder_and_extended_data() {
        let text = r##"<?xml version="1.0" encoding="utf-8" ?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document id="root_doc">
<Folder><name>rows</name>
  <Placemark><name>r1</name>
    <ExtendedData><SchemaData schemaUrl="#rows">
      <SimpleData name="kind">row</SimpleData><SimpleData name="row">1</SimpleData>
    </SchemaData></ExtendedData>
    <LineString><coordinates>-87.1,41.0 -87.1,41.001,3</coordinates></LineString>
  </Placemark>
  <Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>0,0 1,0 1,1 0,0</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>
</Folder></Document></kml>"##;
        let layer = read("t.kml", text).expect("reads");
        assert_eq!(layer.features.len(), 2);
        let row = &layer.features[0];
        assert_eq!(row.shape, Shape::Lines(vec![vec![[-87.1, 41.0], [-87.1, 41.001]]]));
        assert_eq!(row.row_number(), Some(1));
        assert_eq!(row.layer.as_deref(), Some("rows"));
        assert_eq!(row.kind(), Some(super::super::super::layers::Kind::Row));
        assert!(matches!(layer.features[1].shape, Shape::Polygons(_)));
    }

    #[test]
    fn hostile_kml_is_an_error_not_a_crash() {
        let deep =
            format!("<kml>{}{}</kml>", "<Folder>".repeat(100_000), "</Folder>".repeat(100_000));
        assert!(matches!(read("deep.kml", &deep), Err(ImportError::Parse { .. })));
        assert!(!too_deep("<a><b/><c></c><!-- <x> --></a>", 2));
        assert!(too_deep("<a><b><c></c></b></a>", 2));
        // Whatever these give, they give it without a panic.
        for text in ["", "<", "<kml><Placemark><LineString><coordinates>a,b</coordinates>", "\u{0}"]
        {
            let _ = read("bad.kml", text);
        }
    }
}
