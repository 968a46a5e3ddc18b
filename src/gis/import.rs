//! The import: layers read from GIS files -> a checked field and its report.
//!
//! Every feature's kind is read (an attribute or its layer's name, else its geometry), the
//! coordinates are checked against their CRS and projected into the field's CRS (PROJ), the
//! rows are fitted (`fit.rs`), the polygons placed in the fitted field frame (`areas.rs`),
//! and the result is checked as any field file is (`Field::check`).

use super::areas;
use super::crs::{self, Source, UtmZone};
use super::fit::{self, Fit, FitError, Piece, Tolerances};
use super::import_error::ImportError;
use super::layers::{Coords, Feature, Kind, Layer, Place, Projected, Shape, round};
use crate::field::{Field, RawBlock, RawField, RawOrigin, number};

/// What the command line may set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// The field's name (else the boundary's `field` attribute, else the first file's name).
    pub name: Option<String>,
    pub tolerances: Tolerances,
}

/// A field made from GIS data, and what was found on the way.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The field as a field file states it (values rounded as the file writes them).
    pub raw: RawField,
    pub field: Field,
    /// What was found, a line each, for the person and the file's comments.
    pub report: Vec<String>,
    /// What the person should look at: rows off the common extent, gaps that are not
    /// alleys, things ignored.
    pub warnings: Vec<String>,
}

/// Makes a field of `layers`, one per file. The steps: the features checked
/// (`checked_features`), each file's CRS read and its coordinates checked (`read_sources`),
/// the field's CRS chosen (`target_crs`) and every feature projected into it (`project`),
/// the features sorted by what they are (`sort_features`), the rows fitted (`fit::fit`) and
/// the polygons placed (`areas::place`), the field file's keys set (`raw_field`), the
/// report worded (`report::describe`), and the field checked as any field file
/// (`checked_field`).
pub fn import(layers: &[Layer], options: &Options) -> Result<Imported, ImportError> {
    let files = layers.iter().map(|l| l.file.as_str()).collect::<Vec<_>>().join(", ");
    let features = checked_features(layers, &files)?;
    let mut report = Vec::new();
    let mut warnings = Vec::new();
    let sources = read_sources(layers, &mut report)?;
    let boundary = features.iter().find(|f| f.kind() == Some(Kind::Boundary)).copied();
    let target = target_crs(layers, &sources, boundary)?;
    report.push(format!("the field's CRS: {} ({})", target.code, target.why));

    let (projected, reference) = project(layers, &sources, &target)?;
    let sorted = sort_features(&projected)?;
    if sorted.pieces.is_empty() {
        return Err(ImportError::NoRows { files });
    }
    let tol = options.tolerances;
    let fit = fit::fit(&sorted.pieces, &tol).map_err(|e| fit_error(e, &sorted.places, &tol))?;
    if fit.rows.len() < 2 {
        return Err(ImportError::OneRow { files });
    }
    let areas = areas::place(&fit, &sorted.polygons, boundary)?;
    let name = options
        .name
        .clone()
        .or_else(|| boundary.and_then(|b| b.text("field")))
        .unwrap_or_else(|| file_stem(&layers[0].file));
    let (raw, origin) = raw_field(name, &fit, &areas, &sorted.blocked_lines, &target, reference)?;

    let origin_deg = wgs84_of(&target, origin);
    super::report::describe(&fit, &areas, &raw, origin_deg, &tol, &mut report, &mut warnings);
    for (kind, count) in sorted.ignored {
        warnings
            .push(format!("ignored {count} {kind} feature(s): furrow derives them from the rows"));
    }
    let field = checked_field(&raw)?;
    Ok(Imported { raw, field, report, warnings })
}

/// The features step: every feature of every layer (there must be some), each a line or a
/// polygon with finite coordinates.
fn checked_features<'a>(layers: &'a [Layer], files: &str) -> Result<Vec<&'a Feature>, ImportError> {
    let features: Vec<&Feature> = layers.iter().flat_map(|l| &l.features).collect();
    if features.is_empty() {
        return Err(ImportError::NoFeatures { files: files.to_string() });
    }
    for feature in &features {
        match feature.shape {
            Shape::Points(_) => return Err(ImportError::Points { place: feature.place.clone() }),
            Shape::Empty => {
                return Err(ImportError::Feature {
                    place: feature.place.clone(),
                    message: "the feature has no geometry".into(),
                    help: "delete it, or digitise what it is".into(),
                });
            }
            _ => {}
        }
        if feature.vertices().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(ImportError::Feature {
                place: feature.place.clone(),
                message: "a coordinate is not a finite number".into(),
                help: "fix the feature's coordinates".into(),
            });
        }
    }
    Ok(features)
}

/// The sources step: each layer's CRS as PROJ knows it, its coordinates checked against
/// it, and a report line a file.
fn read_sources(layers: &[Layer], report: &mut Vec<String>) -> Result<Vec<Source>, ImportError> {
    let sources = layers.iter().map(crs::source).collect::<Result<Vec<Source>, _>>()?;
    for (layer, source) in layers.iter().zip(&sources) {
        crs::check_coordinates(layer, source)?;
        let what = if source.geographic { "longitude/latitude" } else { "projected" };
        let unit = source.unit_note.as_ref().map_or(String::new(), |u| format!(" ({u})"));
        report.push(format!(
            "read {}: {} features, {what} in {}{unit}",
            layer.file,
            layer.features.len(),
            source.label
        ));
    }
    Ok(sources)
}

/// The projected features by what they are.
struct Sorted<'p, 'a> {
    /// The row lines, each line of a feature one piece.
    pieces: Vec<Piece>,
    /// Where each piece came from, for the fit's errors.
    places: Vec<Place>,
    /// The kinds furrow derives itself (lanes, paths, headlands), with their counts.
    ignored: std::collections::BTreeMap<&'static str, usize>,
    blocked_lines: Vec<&'p Projected<'a>>,
    polygons: Vec<&'p Projected<'a>>,
}

/// The sorting step: rows are lines that say they are, or say nothing; blocked lines and
/// polygons are kept for later steps, lanes, paths and headlands counted and ignored, and
/// a feature whose `kind` its geometry contradicts is refused.
fn sort_features<'p, 'a>(projected: &'p [Projected<'a>]) -> Result<Sorted<'p, 'a>, ImportError> {
    let mut sorted = Sorted {
        pieces: Vec::new(),
        places: Vec::new(),
        ignored: Default::default(),
        blocked_lines: Vec::new(),
        polygons: Vec::new(),
    };
    for p in projected {
        let kind = p.feature.kind();
        match (&p.shape, kind) {
            (Shape::Lines(lines), None | Some(Kind::Row)) => {
                for line in lines {
                    sorted
                        .pieces
                        .push(Piece { number: p.feature.row_number(), points: line.clone() });
                    sorted.places.push(p.feature.place.clone());
                }
            }
            (Shape::Lines(_), Some(Kind::Blocked)) => sorted.blocked_lines.push(p),
            (Shape::Lines(_), Some(kind @ (Kind::Lane | Kind::Path))) => {
                *sorted.ignored.entry(kind.name()).or_default() += 1
            }
            (Shape::Polygons(_), Some(kind @ Kind::Headland)) => {
                *sorted.ignored.entry(kind.name()).or_default() += 1
            }
            (Shape::Polygons(_), Some(Kind::Row | Kind::Lane | Kind::Blocked | Kind::Path))
            | (Shape::Lines(_), Some(_)) => {
                let kind = kind.map(Kind::name).unwrap_or_default();
                let (is, should) = if matches!(p.shape, Shape::Lines(_)) {
                    ("a line", "polygon")
                } else {
                    ("a polygon", "line")
                };
                return Err(ImportError::Feature {
                    place: p.feature.place.clone(),
                    message: format!("it says it is a {kind}, but it is {is}"),
                    help: format!("a {kind} is a {should}: fix its geometry or its `kind`"),
                });
            }
            (Shape::Polygons(_), _) => sorted.polygons.push(p),
            _ => {}
        }
    }
    Ok(sorted)
}

/// The field-file step: the keys of the field file from the fit and the areas, values
/// rounded as the file writes them; the origin (row 1's bottom end) in the target CRS's
/// metres, unrounded, beside it. `reference` is the shift `project` took off.
fn raw_field(
    name: String,
    fit: &Fit,
    areas: &areas::Areas,
    blocked_lines: &[&Projected],
    target: &Target,
    reference: [f64; 2],
) -> Result<(RawField, [f64; 2]), ImportError> {
    let mut raw =
        RawField::plain("", fit.rows.len() as i64, round(fit.spacing_m, 4), round(fit.length_m, 3));
    raw.name = name;
    raw.outer_lanes = areas.outer_lanes;
    raw.row_width_m = areas.row_width_m;
    raw.headland_m = areas.headland_m;
    raw.alleys = areas.alleys.clone();
    raw.obstacles = areas.obstacles.clone();
    raw.blocked = blocks(fit, blocked_lines, &raw)?;
    let origin = [fit.frame.origin[0] + reference[0], fit.frame.origin[1] + reference[1]];
    raw.crs = Some(target.code.clone());
    raw.origin = Some(RawOrigin {
        easting_m: Some(round(origin[0], 4)),
        northing_m: Some(round(origin[1], 4)),
        ..RawOrigin::default()
    });
    raw.row_azimuth_deg = Some(round(fit.frame.azimuth_deg(), 6));
    Ok((raw, origin))
}

/// `origin`, in the target CRS's metres, as WGS84 (longitude, latitude), when PROJ can say.
fn wgs84_of(target: &Target, origin: [f64; 2]) -> Option<(f64, f64)> {
    let f = target.metres_per_unit;
    crs::transform(&target.code, "EPSG:4326")
        .ok()
        .and_then(|t| crs::convert(&t, [origin[0] / f, origin[1] / f]).ok())
        .map(|[lon, lat]| (lon, lat))
}

/// The last step: the field file's keys checked as any field file's are; every problem in
/// one message, the first one's help.
fn checked_field(raw: &RawField) -> Result<Field, ImportError> {
    Field::check(raw.clone()).map_err(|kinds| {
        let message = kinds.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ");
        let help = kinds.first().and_then(|k| k.help()).unwrap_or_default();
        ImportError::Field { message, help }
    })
}

/// The CRS a field is written in, why, and the metres of its unit.
struct Target {
    code: String,
    why: String,
    metres_per_unit: f64,
}

/// Every feature in the `target` CRS, in metres (a CRS in feet converted by its unit),
/// shifted by the first vertex (returned): sums of squares far from a false origin lose
/// their precision.
fn project<'a>(
    layers: &'a [Layer],
    sources: &[Source],
    target: &Target,
) -> Result<(Vec<Projected<'a>>, [f64; 2]), ImportError> {
    let mut projected = Vec::new();
    let mut reference = None;
    let (code, f) = (&target.code, target.metres_per_unit);
    for (layer, source) in layers.iter().zip(sources) {
        let proj = crs::transform(&source.definition, code).map_err(|e| {
            let (file, crs) = (layer.file.clone(), source.label.clone());
            ImportError::UnknownCrs { file, crs, message: e.to_string() }
        })?;
        for feature in &layer.features {
            let mut convert = |points: &Coords| -> Result<Coords, ImportError> {
                points
                    .iter()
                    .map(|p| {
                        let [x, y] = crs::convert(&proj, *p).map_err(|e| ImportError::Feature {
                            place: feature.place.clone(),
                            message: format!(
                                "PROJ cannot put ({}, {}) in {code}: {e}",
                                number(&p[0]),
                                number(&p[1])
                            ),
                            help: "check the feature's coordinates and the file's CRS".into(),
                        })?;
                        let (x, y) = (x * f, y * f);
                        let r = *reference.get_or_insert([x, y]);
                        Ok([x - r[0], y - r[1]])
                    })
                    .collect()
            };
            let shape = match &feature.shape {
                Shape::Lines(lines) => {
                    Shape::Lines(lines.iter().map(&mut convert).collect::<Result<_, _>>()?)
                }
                Shape::Polygons(polygons) => Shape::Polygons(
                    polygons
                        .iter()
                        .map(|rings| rings.iter().map(&mut convert).collect::<Result<Vec<_>, _>>())
                        .collect::<Result<_, _>>()?,
                ),
                other => other.clone(),
            };
            projected.push(Projected { feature, shape });
        }
    }
    Ok((projected, reference.unwrap_or([0.0, 0.0])))
}

/// The field's CRS and why: a boundary's `crs` attribute (as `field show` writes it), the
/// data's own projected CRS where it measures metres at the field's centre, or the UTM
/// zone of the data's centre (data in Web Mercator goes through WGS84 into UTM).
fn target_crs(
    layers: &[Layer],
    sources: &[Source],
    boundary: Option<&Feature>,
) -> Result<Target, ImportError> {
    if let Some(code) = boundary.and_then(|b| b.text("crs")) {
        if crs::is_projected(&code) {
            let metres_per_unit = crs::metres_per_unit(&code);
            return Ok(Target {
                code,
                why: "the boundary's `crs` attribute".into(),
                metres_per_unit,
            });
        }
        return Err(ImportError::Feature {
            place: boundary.map(|b| b.place.clone()).unwrap_or_else(|| Place { file: String::new(), index: 0, name: None }),
            message: format!("its `crs` attribute {code} is not a projected CRS PROJ knows"),
            help: "a field's CRS is projected (metres), e.g. EPSG:32616; remove the attribute to use the UTM zone of the field".into(),
        });
    }
    // The data's centre, in longitude/latitude.
    let (layer, source) = layers
        .iter()
        .zip(sources)
        .find(|(l, _)| l.features.iter().any(|f| f.vertices().next().is_some()))
        .unwrap_or((&layers[0], &sources[0]));
    let points = layer.features.iter().flat_map(|f| f.vertices());
    let centre = if source.geographic { centre_deg(points) } else { mean(points) };
    let [lon, lat] = if source.geographic {
        centre
    } else {
        crs::transform(&source.definition, "EPSG:4326")
            .and_then(|t| crs::convert(&t, centre))
            .map_err(|e| ImportError::OffEarth {
                file: layer.file.clone(),
                x: centre[0],
                y: centre[1],
                crs: source.label.clone(),
                message: e.to_string(),
            })?
    };
    let UtmZone { code: utm, name: zone } = crs::utm_zone(lon, lat);
    let utm_target = |why: String| Target { code: utm.clone(), why, metres_per_unit: 1.0 };
    let projected: Vec<&Source> = sources.iter().filter(|s| !s.geographic).collect();
    let hemisphere = if lat >= 0.0 { "N" } else { "S" };
    let side = if lon >= 0.0 { "E" } else { "W" };
    let place = format!(
        "{zone}, the zone of the field's centre, {:.5} {hemisphere}, {:.5} {side}",
        lat.abs(),
        lon.abs()
    );
    if projected.len() == sources.len() {
        let first = projected[0];
        if let Some(code) = &first.code
            && projected.iter().all(|s| s.code.as_ref() == Some(code))
        {
            let Some(scale) = crs::distortion(code, lon, lat) else {
                let unit = first.unit_note.as_ref().map_or(String::new(), |u| {
                    format!("; its unit is the {u}: the coordinates are converted to metres")
                });
                return Ok(Target {
                    code: code.clone(),
                    why: format!("the data's CRS{unit}"),
                    metres_per_unit: first.metres_per_unit,
                });
            };
            return Ok(utm_target(format!(
                "{place}: the data's CRS, {code}, does not measure metres there (a metre on the ground is {:.4} m of its grid; Web Mercator's is 1/cos(latitude)), so the data goes through WGS84 into UTM",
                scale
            )));
        }
        if projected.iter().all(|s| crs::same_as(s, &utm, centre)) {
            return Ok(utm_target(format!("the data's CRS, {zone}")));
        }
        return Ok(utm_target(format!(
            "{zone}, the zone of the field's centre: the data's CRS has no code furrow can name"
        )));
    }
    Ok(utm_target(place))
}

/// The mean of `points`.
fn mean(points: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0f64);
    for p in points {
        (sx, sy, n) = (sx + p[0], sy + p[1], n + 1.0);
    }
    [sx / n.max(1.0), sy / n.max(1.0)]
}

/// The mean of longitude/latitude `points`, on the unwrapped longitudes: a field across the
/// antimeridian (longitudes spanning more than 180 degrees, 179.99 E beside 179.99 W) is
/// averaged with its western longitudes taken 360 degrees east, then wrapped back into
/// -180..180, so its centre is on the field and not half the earth away.
fn centre_deg(points: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    let (mut west, mut east) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut sx, mut sx_east, mut sy, mut n) = (0.0, 0.0, 0.0, 0.0f64);
    for [x, y] in points {
        (west, east) = (west.min(x), east.max(x));
        sx += x;
        sx_east += if x < 0.0 { x + 360.0 } else { x };
        sy += y;
        n += 1.0;
    }
    let n = n.max(1.0);
    if east - west <= 180.0 {
        return [sx / n, sy / n];
    }
    let lon = sx_east / n;
    [if lon > 180.0 { lon - 360.0 } else { lon }, sy / n]
}

fn file_stem(file: &str) -> String {
    let stem = std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = stem.trim_end_matches(".areas").to_string();
    if stem.is_empty() { "field".into() } else { stem }
}

/// Blocked stretches: lines along a lane's centre.
fn blocks(fit: &Fit, lines: &[&Projected], raw: &RawField) -> Result<Vec<RawBlock>, ImportError> {
    let mut out = Vec::new();
    let spacing_m = fit.spacing_m;
    for p in lines {
        let Shape::Lines(lines) = &p.shape else { continue };
        for line in lines {
            let field: Vec<(f64, f64)> = line.iter().map(|q| fit.frame.to_field(*q)).collect();
            let x = field.iter().map(|q| q.0).sum::<f64>() / field.len().max(1) as f64;
            let lane = (x / spacing_m + 0.5).round();
            if (x - (lane - 0.5) * spacing_m).abs() > spacing_m / 4.0 {
                return Err(ImportError::Feature {
                    place: p.feature.place.clone(),
                    message: format!(
                        "a blocked line {x:.2} m across the field is not on a lane's centre"
                    ),
                    help:
                        "draw a blocked stretch on the centre line of its lane (between two rows)"
                            .into(),
                });
            }
            let from = field.iter().map(|q| q.1).fold(f64::MAX, f64::min);
            let to = field.iter().map(|q| q.1).fold(f64::MIN, f64::max);
            let clamp = |y: f64| round(y.clamp(0.0, raw.row_length_m), 3);
            out.push(RawBlock { lane: lane as i64, from_y_m: clamp(from), to_y_m: clamp(to) });
        }
    }
    Ok(out)
}

/// A fit's refusal with the places of the lines it names.
fn fit_error(e: FitError, places: &[Place], tol: &Tolerances) -> ImportError {
    let place = |i: usize| {
        places.get(i).cloned().unwrap_or_else(|| Place {
            file: String::new(),
            index: i,
            name: None,
        })
    };
    match e {
        FitError::NoRows => ImportError::NoRows { files: String::new() },
        FitError::Degenerate { piece } => ImportError::Degenerate { place: place(piece) },
        FitError::Crossing { first, second } => {
            ImportError::Crossing { first: place(first), second: place(second) }
        }
        FitError::Overlap { row, first, second } => {
            ImportError::Overlap { row, first: place(first), second: place(second) }
        }
        FitError::Curved { row, piece, deviation_m } => ImportError::Curved {
            row,
            place: place(piece),
            deviation_m,
            tolerance_m: tol.max_deviation_m,
        },
        FitError::NotParallel { row, piece, angle_deg, off_m } => ImportError::NotParallel {
            row,
            place: place(piece),
            angle_deg,
            off_m,
            tolerance_deg: tol.max_angle_deg,
            tolerance_m: tol.max_deviation_m,
        },
        FitError::Uneven { row, next, piece, gap_m, median_m } => ImportError::Uneven {
            row,
            next,
            place: place(piece),
            gap_m,
            median_m,
            percent: 100.0 * (gap_m - median_m).abs() / median_m,
            tolerance_percent: 100.0 * tol.max_spacing_spread,
        },
        FitError::Numbering { row, piece, number } => {
            ImportError::Numbering { row, place: place(piece), number }
        }
    }
}
