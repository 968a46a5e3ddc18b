//! What the readers give the import: features with their place in the input, their
//! geometry in the file's coordinates, their attributes, and the file's CRS as it says it;
//! and what each feature is (a row, the boundary, a keep-out...), read from an attribute or
//! the layer's name (the convention the README documents).

use std::fmt;

use serde_json::{Map, Value};

/// Where a feature is, for messages: the file, its index there (1-based in text) and its
/// name, if it has one.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    pub file: String,
    /// 0-based index among the file's features.
    pub index: usize,
    pub name: Option<String>,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}, feature {}", self.file, self.index + 1)?;
        if let Some(name) = &self.name {
            write!(f, " ({name:?})")?;
        }
        Ok(())
    }
}

/// A ring or line's vertices, `[x, y]` in the file's CRS (longitude, latitude for WGS84).
pub type Coords = Vec<[f64; 2]>;

/// A feature's geometry.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// LineStrings (a MultiLineString gives several).
    Lines(Vec<Coords>),
    /// Polygons, each its exterior ring then its holes.
    Polygons(Vec<Vec<Coords>>),
    /// Points: not part of a field (how many).
    Points(usize),
    /// No geometry at all.
    Empty,
}

/// One feature as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Feature {
    pub place: Place,
    pub shape: Shape,
    /// Attributes (GeoJSON properties, a shapefile's .dbf record, KML's ExtendedData).
    pub properties: Map<String, Value>,
    /// The layer it is in: a GeoJSON collection's `name`, a shapefile's file name, a KML
    /// folder's name.
    pub layer: Option<String>,
}

/// A file's CRS, as the file (or `--crs`) says it.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceCrs {
    /// WGS84 longitude/latitude: RFC 7946 GeoJSON, KML.
    Wgs84,
    /// A CRS PROJ reads: `EPSG:32616`, or a .prj's WKT.
    Given { definition: String, from: &'static str },
    /// A shapefile without a .prj and no `--crs`.
    Missing,
}

/// One input file's features.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    pub file: String,
    pub crs: SourceCrs,
    pub features: Vec<Feature>,
}

/// A feature with its coordinates in the field's CRS, shifted by the import's reference
/// point (so that sums of squares keep their precision far from a false origin).
#[derive(Debug, Clone)]
pub struct Projected<'a> {
    pub feature: &'a Feature,
    pub shape: Shape,
}

/// `x` to `decimals` places, without float noise (and without `-0`).
pub fn round(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (x * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

/// What a feature is in a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A row's centre line (or a piece of it, broken at an alley).
    Row,
    /// A lane centre line (`field show` writes them): furrow derives lanes, so ignored.
    Lane,
    /// A blocked stretch of a lane, drawn on the lane's centre line.
    Blocked,
    /// The field's boundary: the headlands' extent.
    Boundary,
    /// Something on a headland to go around.
    Obstacle,
    /// A cross-alley.
    Alley,
    /// A headland area (`field show` writes them): derived from the boundary, so ignored.
    Headland,
    /// A planned path (`plan --geojson` writes them): not the field, ignored.
    Path,
}

impl Kind {
    /// The word `field show` writes in `kind`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Row => "row",
            Kind::Lane => "lane",
            Kind::Blocked => "blocked",
            Kind::Boundary => "boundary",
            Kind::Obstacle => "obstacle",
            Kind::Alley => "alley",
            Kind::Headland => "headland",
            Kind::Path => "trip",
        }
    }

    /// Whether this kind is drawn as a line (else as a polygon).
    pub fn is_line(self) -> bool {
        matches!(self, Kind::Row | Kind::Lane | Kind::Blocked | Kind::Path)
    }

    /// The kind a name says, word by word: `row`, `rows`, `crop_rows_2026`, `keep-out`,
    /// `Field boundary`... `None` when no word is known.
    pub fn from_words(name: &str) -> Option<Kind> {
        let lower = name.to_lowercase();
        let words: Vec<&str> = lower
            .split(|c: char| !c.is_alphanumeric())
            .filter(|w| !w.is_empty())
            .map(|w| w.strip_suffix('s').filter(|s| s.len() > 2).unwrap_or(w))
            .collect();
        let has = |w: &str| words.contains(&w);
        let joined = words.concat();
        // Most specific first: a "headland keep-out" is a keep-out.
        if has("keepout")
            || joined.contains("keepout")
            || has("exclusion")
            || has("obstacle")
            || has("nogo")
        {
            Some(Kind::Obstacle)
        } else if has("headland") {
            Some(Kind::Headland)
        } else if has("boundary") || has("border") || has("outline") || has("perimeter") {
            Some(Kind::Boundary)
        } else if has("alley") || has("crossalley") {
            Some(Kind::Alley)
        } else if has("blocked") || has("block") {
            Some(Kind::Blocked)
        } else if has("lane") {
            Some(Kind::Lane)
        } else if has("trip") || has("finish") || has("path") {
            Some(Kind::Path)
        } else if has("row") || has("centerline") || has("centreline") || has("abline") {
            Some(Kind::Row)
        } else {
            None
        }
    }
}

/// The attributes that may say what a feature is, in the order they are asked.
pub const KIND_ATTRIBUTES: &[&str] = &["kind", "type", "class", "role", "layer"];

impl Feature {
    /// What the feature says it is: a `kind` (or `type`, `class`, `role`, `layer`)
    /// attribute, else its layer's name when that kind has the feature's geometry (a layer
    /// `headland-rows` of lines is rows). `None`: the geometry decides.
    pub fn kind(&self) -> Option<Kind> {
        for key in KIND_ATTRIBUTES {
            let value = self
                .properties
                .iter()
                .find(|(k, _)| k.eq_ignore_ascii_case(key))
                .and_then(|(_, v)| v.as_str());
            if let Some(kind) = value.and_then(Kind::from_words) {
                return Some(kind);
            }
        }
        let kind = self.layer.as_deref().and_then(Kind::from_words)?;
        let fits = match self.shape {
            Shape::Lines(_) => kind.is_line(),
            Shape::Polygons(_) => !kind.is_line(),
            Shape::Points(_) | Shape::Empty => true,
        };
        fits.then_some(kind)
    }

    /// A text attribute, by name in any case.
    pub fn text(&self, key: &str) -> Option<String> {
        let value = self.properties.iter().find(|(k, _)| k.eq_ignore_ascii_case(key))?.1;
        match value {
            Value::String(s) if !s.trim().is_empty() => Some(s.trim().to_string()),
            Value::Number(n) => Some(n.to_string()),
            Value::Bool(b) => Some(b.to_string()),
            _ => None,
        }
    }

    /// A number attribute (a number, or text that reads as one).
    pub fn number(&self, key: &str) -> Option<f64> {
        let value = self.properties.iter().find(|(k, _)| k.eq_ignore_ascii_case(key))?.1;
        match value {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => s.trim().parse().ok(),
            _ => None,
        }
        .filter(|x: &f64| x.is_finite())
    }

    /// The feature's `row` number, when it is a whole number.
    pub fn row_number(&self) -> Option<i64> {
        self.number("row").filter(|x| x.fract() == 0.0 && x.abs() < 1e9).map(|x| x as i64)
    }

    /// Every vertex of the geometry.
    pub fn vertices(&self) -> Box<dyn Iterator<Item = [f64; 2]> + '_> {
        match &self.shape {
            Shape::Lines(lines) => Box::new(lines.iter().flatten().copied()),
            Shape::Polygons(polygons) => Box::new(polygons.iter().flatten().flatten().copied()),
            Shape::Points(_) | Shape::Empty => Box::new(std::iter::empty()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_say_the_kind_word_by_word() {
        for (name, kind) in [
            ("row", Some(Kind::Row)),
            ("Rows", Some(Kind::Row)),
            ("corn_rows_2026", Some(Kind::Row)),
            ("keep-out", Some(Kind::Obstacle)),
            ("Keep out", Some(Kind::Obstacle)),
            ("headland keepouts", Some(Kind::Obstacle)),
            ("Field boundary", Some(Kind::Boundary)),
            ("alleys", Some(Kind::Alley)),
            ("lane", Some(Kind::Lane)),
            ("headland", Some(Kind::Headland)),
            ("blocked", Some(Kind::Blocked)),
            ("trip", Some(Kind::Path)),
            ("borrow", None),
            ("iowa", None),
        ] {
            assert_eq!(Kind::from_words(name), kind, "{name}");
        }
    }
}
