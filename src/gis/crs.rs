//! The import's CRS: what each file's coordinates are (PROJ says whether a CRS is
//! geographic or projected), whether the coordinates look like it (degrees in a projected
//! CRS, metres in a geographic one, latitude and longitude swapped), and the projected CRS
//! the field is written in: the data's own when it is projected and has a code, else the
//! UTM zone of the field's centre.

use proj::Proj;
use serde_json::Value;

use super::import_error::ImportError;
use super::layers::{Layer, SourceCrs};
use super::read::short;

/// What a file's CRS is.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// What PROJ is given to transform from.
    pub definition: String,
    pub geographic: bool,
    /// `AUTHORITY:CODE`, when PROJ knows one.
    pub code: Option<String>,
    /// For messages: `EPSG:32616`, or a WKT's name.
    pub label: String,
}

/// The CRS of a layer, checked by PROJ.
pub fn source(layer: &Layer) -> Result<Source, ImportError> {
    let definition = match &layer.crs {
        SourceCrs::Wgs84 => "EPSG:4326".to_string(),
        SourceCrs::Given { definition, .. } => definition.clone(),
        SourceCrs::Missing => return Err(ImportError::NoPrj { file: layer.file.clone() }),
    };
    let unknown = |message: String| ImportError::UnknownCrs {
        file: layer.file.clone(),
        crs: short(&definition),
        message,
    };
    let object = Proj::new(&definition).map_err(|e| unknown(e.to_string()))?;
    let json = object.to_projjson(Some(false), None, None).map_err(|e| unknown(e.to_string()))?;
    let value: Value = serde_json::from_str(&json).map_err(|e| unknown(e.to_string()))?;
    let kind = value.get("type").and_then(Value::as_str).unwrap_or_default();
    let geographic = match kind {
        "GeographicCRS" => true,
        "ProjectedCRS" => false,
        other => return Err(unknown(format!("a {other}, not a geographic or projected CRS"))),
    };
    let code = value.get("id").and_then(|id| {
        let authority = id.get("authority")?.as_str()?;
        let code = id.get("code")?;
        Some(format!(
            "{authority}:{}",
            code.as_str().map_or_else(|| code.to_string(), str::to_string)
        ))
    });
    let name = value.get("name").and_then(Value::as_str).unwrap_or_default();
    let label = code.clone().unwrap_or_else(|| format!("\"{name}\""));
    Ok(Source { definition, geographic, code, label })
}

/// Refuses coordinates that do not look like the CRS's: outside the degrees of a
/// geographic CRS (and, where latitude and longitude swapped would fit, says so), or all of
/// a layer within a degree's range in a projected one.
pub fn check_coordinates(layer: &Layer, source: &Source) -> Result<(), ImportError> {
    let degrees = |[x, y]: [f64; 2]| x.abs() <= 180.0 && y.abs() <= 90.0;
    // Where UTM is defined, and crops grow.
    let farmed = |[x, y]: [f64; 2]| x.abs() <= 180.0 && (-80.0..=84.0).contains(&y);
    if source.geographic {
        for feature in &layer.features {
            if let Some([x, y]) = feature.vertices().find(|p| !farmed(*p)) {
                let place = feature.place.clone();
                if farmed([y, x]) {
                    return Err(ImportError::Swapped { place, x, y });
                }
                if degrees([x, y]) {
                    return Err(ImportError::Polar { place, x, y });
                }
                return Err(ImportError::NotDegrees { place, x, y, crs: source.label.clone() });
            }
        }
    } else {
        let mut vertices = layer.features.iter().flat_map(|f| f.vertices().map(move |p| (f, p)));
        if let Some((feature, first)) = vertices.next()
            && degrees(first)
            && vertices.all(|(_, p)| degrees(p))
        {
            return Err(ImportError::DegreesInProjected {
                place: feature.place.clone(),
                x: first[0],
                y: first[1],
                crs: source.label.clone(),
            });
        }
    }
    Ok(())
}

/// The WGS84 UTM zone of a longitude and latitude: `(EPSG:32616, "UTM zone 16N")`.
pub fn utm_zone(lon_deg: f64, lat_deg: f64) -> (String, String) {
    let zone = (((lon_deg + 180.0) / 6.0).floor() as i64 + 1).clamp(1, 60);
    let (base, hemisphere) = if lat_deg >= 0.0 { (32600, 'N') } else { (32700, 'S') };
    (format!("EPSG:{}", base + zone), format!("UTM zone {zone}{hemisphere}"))
}

/// `from` to `to`, in (x, y) order: longitude first for geographic CRSs, as the files are.
pub fn transform(from: &str, to: &str) -> Result<Proj, String> {
    Proj::new_known_crs(from, to, None).map_err(|e| e.to_string())
}

/// Whether the projected `source` is `code` (a CRS without an identifier, as a .prj's
/// ESRI WKT is): both take a point and one a kilometre away to the same place.
pub fn same_as(source: &Source, code: &str, near: [f64; 2]) -> bool {
    let Ok(there) = transform(&source.definition, code) else { return false };
    [near, [near[0] + 1000.0, near[1] + 1000.0]].iter().all(|p| {
        there
            .convert((p[0], p[1]))
            .is_ok_and(|(x, y)| (x - p[0]).abs() < 1e-3 && (y - p[1]).abs() < 1e-3)
    })
}

/// Whether PROJ knows `code` as a projected CRS.
pub fn is_projected(code: &str) -> bool {
    let Ok(object) = Proj::new(code) else { return false };
    let json = object.to_projjson(Some(false), None, None).unwrap_or_default();
    serde_json::from_str::<Value>(&json)
        .ok()
        .and_then(|v| v.get("type").and_then(Value::as_str).map(|t| t == "ProjectedCRS"))
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gis::layers::{Feature, Place, Shape};

    fn layer(crs: SourceCrs, points: Vec<[f64; 2]>) -> Layer {
        let feature = Feature {
            place: Place { file: "f".into(), index: 0, name: None },
            shape: Shape::Lines(vec![points]),
            properties: Default::default(),
            layer: None,
        };
        Layer { file: "f".into(), crs, features: vec![feature] }
    }

    #[test]
    fn coordinates_must_look_like_their_crs() {
        let wgs84 = layer(SourceCrs::Wgs84, vec![[-87.1, 41.0]]);
        let geographic = source(&wgs84).expect("PROJ knows WGS84");
        assert!(geographic.geographic);
        assert_eq!(check_coordinates(&wgs84, &geographic), Ok(()));
        let swapped = layer(SourceCrs::Wgs84, vec![[41.0, -87.1], [41.0, -93.0]]);
        assert!(matches!(
            check_coordinates(&swapped, &geographic),
            Err(ImportError::Swapped { .. })
        ));
        let polar = layer(SourceCrs::Wgs84, vec![[100.0, 88.0]]);
        assert!(matches!(check_coordinates(&polar, &geographic), Err(ImportError::Polar { .. })));
        let metres = layer(SourceCrs::Wgs84, vec![[435919.0, 4652319.0]]);
        assert!(matches!(
            check_coordinates(&metres, &geographic),
            Err(ImportError::NotDegrees { .. })
        ));
        let utm = SourceCrs::Given { definition: "EPSG:32616".into(), from: "--crs" };
        let degrees = layer(utm.clone(), vec![[-87.1, 41.0], [-87.1, 41.001]]);
        let projected = source(&degrees).expect("PROJ knows UTM");
        assert_eq!(projected.code.as_deref(), Some("EPSG:32616"));
        assert!(matches!(
            check_coordinates(&degrees, &projected),
            Err(ImportError::DegreesInProjected { .. })
        ));
        assert_eq!(check_coordinates(&layer(utm, vec![[435919.0, 4652319.0]]), &projected), Ok(()));
        let missing = layer(SourceCrs::Missing, vec![]);
        assert!(matches!(super::source(&missing), Err(ImportError::NoPrj { .. })));
    }

    #[test]
    fn the_utm_zone_is_the_centres() {
        assert_eq!(utm_zone(-93.774, 42.02).0, "EPSG:32615");
        assert_eq!(utm_zone(-87.1, 41.0), ("EPSG:32616".into(), "UTM zone 16N".into()));
        assert_eq!(utm_zone(151.2, -33.9).0, "EPSG:32756");
        assert!(is_projected("EPSG:32616") && !is_projected("EPSG:4326"));
    }
}
