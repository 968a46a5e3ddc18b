//! The import's CRS: what each file's coordinates are (PROJ says whether a CRS is
//! geographic or projected, and its unit), whether the coordinates look like it (degrees in
//! a projected CRS, metres in a geographic one, latitude and longitude swapped, beyond the
//! earth), and the projected CRS the field is written in: the data's own when it is
//! projected, has a code and measures metres at the field (`field::crs`), else the UTM zone
//! of the field's centre.

use proj::Proj;

use super::import_error::ImportError;
use super::layers::{Layer, SourceCrs};
use super::read::short;
use crate::field::crs::{self as field_crs, MOST_SCALE_ERROR};
use crate::field::limits::CRS_COORDINATE_M;
use crate::field::proj_log;

pub use crate::field::crs::{UtmZone, utm_zone};

/// PROJ refused a transform or a point: what it was asked, and what it said. It reads as
/// PROJ's words alone (`crs not found`), as the messages that quote it always have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProjError {
    /// PROJ has no transform from the CRS `from` to `to`.
    #[error("{said}")]
    Transform { from: String, to: String, said: String },
    /// The transform cannot take `point`.
    #[error("{said}")]
    Point { point: [f64; 2], said: String },
}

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
    /// Metres in one unit of a projected CRS (1, or 0.3048006 for US survey feet).
    pub metres_per_unit: f64,
    /// `US survey foot, 0.3048006 m` for a projected CRS not in metres.
    pub unit_note: Option<String>,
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
    let described = field_crs::describe(&definition).map_err(|e| unknown(e.to_string()))?;
    let geographic = match described.kind.as_str() {
        "GeographicCRS" => true,
        "ProjectedCRS" => false,
        other => return Err(unknown(format!("a {other}, not a geographic or projected CRS"))),
    };
    let label = described.code.clone().unwrap_or_else(|| format!("\"{}\"", described.name));
    Ok(Source {
        definition,
        geographic,
        code: described.code.clone(),
        label,
        metres_per_unit: described.metres_per_unit,
        unit_note: described.unit_note(),
    })
}

/// Refuses coordinates that do not look like the CRS's: outside the degrees of a
/// geographic CRS (and, where latitude and longitude swapped would fit, says so), all of
/// a layer within a degree's range in a projected one, or farther from a projected CRS's
/// origin than any place on the earth.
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
        return Ok(());
    }
    let on_earth =
        |p: [f64; 2]| p.iter().all(|c| CRS_COORDINATE_M.admits(c * source.metres_per_unit));
    for feature in &layer.features {
        if let Some([x, y]) = feature.vertices().find(|p| !on_earth(*p)) {
            let (place, crs) = (feature.place.clone(), source.label.clone());
            return Err(ImportError::NotOnEarth { place, x, y, crs });
        }
    }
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
    Ok(())
}

/// `from` to `to`, in (x, y) order: longitude first for geographic CRSs, as the files are.
pub fn transform(from: &str, to: &str) -> Result<Proj, ProjError> {
    proj_log::between(from, to).map_err(|proj_log::ProjSaid(said)| ProjError::Transform {
        from: from.to_string(),
        to: to.to_string(),
        said,
    })
}

/// `point` through `proj`, with PROJ's words when it fails.
pub fn convert(proj: &Proj, point: [f64; 2]) -> Result<[f64; 2], ProjError> {
    proj_log::convert(proj, (point[0], point[1]))
        .map(|(x, y)| [x, y])
        .map_err(|proj_log::ProjSaid(said)| ProjError::Point { point, said })
}

/// Whether the projected `source` is `code` (a CRS without an identifier, as a .prj's
/// ESRI WKT is): both take a point and one a kilometre away to the same place.
pub fn same_as(source: &Source, code: &str, near: [f64; 2]) -> bool {
    let Ok(there) = transform(&source.definition, code) else { return false };
    [near, [near[0] + 1000.0, near[1] + 1000.0]].iter().all(|p| {
        convert(&there, *p).is_ok_and(|[x, y]| (x - p[0]).abs() < 1e-3 && (y - p[1]).abs() < 1e-3)
    })
}

/// Whether PROJ knows `code` as a projected CRS.
pub fn is_projected(code: &str) -> bool {
    field_crs::describe(code).is_ok_and(|c| c.is_projected())
}

/// The metres in one unit of the projected CRS `code` (1 when PROJ cannot say).
pub fn metres_per_unit(code: &str) -> f64 {
    field_crs::describe(code).map_or(1.0, |c| c.metres_per_unit)
}

/// The scale of the projected CRS `definition` at (`lon_deg`, `lat_deg`) when it is off by
/// more than the field's tolerance (none when it measures metres there).
pub fn distortion(definition: &str, lon_deg: f64, lat_deg: f64) -> Option<f64> {
    let described = field_crs::describe(definition).ok()?;
    let scale = field_crs::scale_at(definition, &described, lon_deg, lat_deg).ok()?;
    ((scale - 1.0).abs() > MOST_SCALE_ERROR).then_some(scale)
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
        assert_eq!(
            check_coordinates(&layer(utm.clone(), vec![[435919.0, 4652319.0]]), &projected),
            Ok(())
        );
        // Beyond 40,000 km of the origin is no place on the earth (in the CRS's metres).
        let far = |x: f64| layer(utm.clone(), vec![[x, 4652319.0], [435919.0, 4652319.0]]);
        assert_eq!(check_coordinates(&far(4.0e7), &projected), Ok(()));
        assert!(matches!(
            check_coordinates(&far(4.0001e7), &projected),
            Err(ImportError::NotOnEarth { .. })
        ));
        let feet = SourceCrs::Given { definition: "EPSG:2966".into(), from: "--crs" };
        let in_feet = source(&layer(feet.clone(), vec![])).expect("PROJ knows EPSG:2966");
        let feet_far = layer(feet, vec![[1.3e8, 0.0], [0.0, 0.0]]);
        assert_eq!(check_coordinates(&feet_far, &in_feet), Ok(()), "1.3e8 ft is 39,624 km");
        let missing = layer(SourceCrs::Missing, vec![]);
        assert!(matches!(super::source(&missing), Err(ImportError::NoPrj { .. })));
    }

    #[test]
    fn proj_s_refusals_say_what_it_was_asked_and_read_as_its_words() {
        let Err(e) = transform("EPSG:4326", "EPSG:99999999") else { panic!("no such CRS") };
        let ProjError::Transform { from, to, said } = &e else { panic!("{e:?}") };
        assert_eq!((from.as_str(), to.as_str()), ("EPSG:4326", "EPSG:99999999"));
        assert!(said.contains("crs not found"), "{said}");
        assert_eq!(&e.to_string(), said);
        let to_utm = transform("EPSG:4326", "EPSG:32616").expect("PROJ knows UTM");
        let Err(e) = convert(&to_utm, [0.0, 100.0]) else { panic!("latitude 100 is no place") };
        let ProjError::Point { point, said } = &e else { panic!("{e:?}") };
        assert_eq!(*point, [0.0, 100.0]);
        assert_eq!(&e.to_string(), said);
    }

    #[test]
    fn projected_codes_are_known_with_their_units() {
        assert!(is_projected("EPSG:32616") && !is_projected("EPSG:4326"));
        assert_eq!(metres_per_unit("EPSG:32616"), 1.0);
        assert!((metres_per_unit("EPSG:2966") - 0.3048006).abs() < 1e-7);
        assert_eq!(distortion("EPSG:32616", -87.0, 40.5), None);
        assert!(distortion("EPSG:3857", -87.0, 40.5).is_some_and(|s| (s - 1.315).abs() < 0.01));
    }
}
