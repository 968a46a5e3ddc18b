//! The import's polygons in the fitted field frame: the boundary (the headlands' depth),
//! alleys, and keep-outs on the headlands (obstacles). A polygon that does not say what it
//! is is recognised by where it lies: one that holds every row is the boundary, one that
//! crosses every row between the row ends an alley, one wholly beyond a row end a keep-out.

use geo::{Contains, Coord, LineString, Polygon, Rect};

use super::fit::{Fit, Gap};
use super::import_error::ImportError;
use super::layers::{Coords, Feature, Kind, Projected, Shape, round};
use crate::field::{RawAlley, RawObstacle};

/// What the polygons (and the boundary's attributes) add to the rows.
#[derive(Debug, Clone, Default)]
pub struct Areas {
    /// From the boundary: the smaller of the two headlands' depths.
    pub headland_m: Option<f64>,
    /// Each headland's depth (bottom, top), from the boundary.
    pub depths_m: Option<(f64, f64)>,
    pub alleys: Vec<RawAlley>,
    /// Where each alley came from: `"gaps"`, `"polygon"` or `"gaps and polygon"`.
    pub alley_sources: Vec<&'static str>,
    pub obstacles: Vec<RawObstacle>,
    /// The boundary's `outer_lanes` and `row_width_m` attributes, as `field show` writes them.
    pub outer_lanes: Option<bool>,
    pub row_width_m: Option<f64>,
    /// What was read and not used, for the report.
    pub dropped: Vec<String>,
}

/// Places the polygons and reads the boundary's attributes. The steps: the boundary's
/// attributes (`boundary_attributes`), where the rows and lanes lie (`Spans::of`), then for
/// each polygon its outer ring in the field frame (`Ring::of`), what it is (`kind_of`) and
/// its place as the boundary (`place_boundary`), an alley or a keep-out
/// (`place_keep_out`); last the alleys of polygons and of gaps merged (`merge_alleys`).
pub fn place(
    fit: &Fit,
    polygons: &[&Projected],
    boundary: Option<&Feature>,
) -> Result<Areas, ImportError> {
    let mut areas = Areas::default();
    if let Some(b) = boundary {
        boundary_attributes(b, &mut areas);
    }
    let spans = Spans::of(fit, areas.outer_lanes.unwrap_or(true));
    let mut polygon_alleys: Vec<(f64, f64)> = Vec::new();
    let mut boundary_seen = false;
    for p in polygons {
        let Shape::Polygons(list) = &p.shape else { continue };
        for rings in list {
            let ring = Ring::of(fit, p.feature, rings)?;
            match kind_of(p.feature, &ring, &spans)? {
                Kind::Boundary => {
                    if boundary_seen {
                        return Err(feature_error(
                            p.feature,
                            "a second boundary",
                            "give one field boundary (import each field on its own)",
                        ));
                    }
                    boundary_seen = true;
                    place_boundary(p.feature, &ring, &spans, &mut areas)?;
                }
                Kind::Alley => {
                    polygon_alleys.push((ring.y0_m.max(0.0), ring.y1_m.min(spans.length_m)))
                }
                Kind::Obstacle => {
                    let holes = rings.len() - 1;
                    place_keep_out(p.feature, &ring, holes, spans.length_m, &mut areas)?;
                }
                _ => {}
            }
        }
    }
    merge_alleys(&mut areas, &fit.alleys, &polygon_alleys);
    Ok(areas)
}

/// The boundary's attributes step: `outer_lanes` and `row_width_m`, as `field show`
/// writes them (or as GDAL cuts their names for a shapefile).
fn boundary_attributes(boundary: &Feature, areas: &mut Areas) {
    // GDAL cuts a shapefile's attribute names to 10 characters: `outer_lane`.
    let outer = boundary.text("outer_lanes").or_else(|| boundary.text("outer_lane"));
    areas.outer_lanes = outer.and_then(|t| match t.to_lowercase().as_str() {
        "true" | "1" | "yes" => Some(true),
        "false" | "0" | "no" => Some(false),
        _ => None,
    });
    areas.row_width_m = boundary.number("row_width_m").or_else(|| boundary.number("row_width_"));
}

/// Where the fitted rows lie in the field frame.
struct Spans {
    /// Across: from row 1 to the last row.
    rows_x_m: (f64, f64),
    /// Across: from the first lane's centre to the last's.
    lanes_x_m: (f64, f64),
    /// Along: the row length, from 0.
    length_m: f64,
}

impl Spans {
    /// The rows' and lanes' spans of `fit`, with or without the outer lanes.
    fn of(fit: &Fit, outer_lanes: bool) -> Spans {
        let (spacing_m, n) = (fit.spacing_m, fit.rows.len() as f64);
        // The lanes' centres span this across the field.
        let (first_lane, last_lane) = if outer_lanes { (0.0, n) } else { (1.0, n - 1.0) };
        Spans {
            rows_x_m: (0.0, (n - 1.0) * spacing_m),
            lanes_x_m: ((first_lane - 0.5) * spacing_m, (last_lane - 0.5) * spacing_m),
            length_m: fit.length_m,
        }
    }
}

/// A polygon's outer ring in the field frame, and its bounding box.
struct Ring {
    corners: Vec<Coord>,
    polygon: Polygon,
    x0_m: f64,
    x1_m: f64,
    y0_m: f64,
    y1_m: f64,
}

impl Ring {
    /// The ring step: the outer one of `rings` in the field frame; one of fewer than three
    /// corners is refused.
    fn of(fit: &Fit, feature: &Feature, rings: &[Coords]) -> Result<Ring, ImportError> {
        let corners: Vec<Coord> = rings
            .first()
            .map(|r| {
                r.iter().map(|q| fit.frame.to_field(*q)).map(|(x, y)| Coord { x, y }).collect()
            })
            .unwrap_or_default();
        if corners.len() < 3 {
            return Err(feature_error(
                feature,
                "a polygon of fewer than three corners",
                "delete or redraw it",
            ));
        }
        let polygon = Polygon::new(LineString::new(corners.clone()), Vec::new());
        let ys = corners.iter().map(|c| c.y);
        let (y0_m, y1_m) = (ys.clone().fold(f64::MAX, f64::min), ys.fold(f64::MIN, f64::max));
        let xs = corners.iter().map(|c| c.x);
        let (x0_m, x1_m) = (xs.clone().fold(f64::MAX, f64::min), xs.fold(f64::MIN, f64::max));
        Ok(Ring { corners, polygon, x0_m, x1_m, y0_m, y1_m })
    }
}

/// The kind step: what a polygon is, by its `kind` attribute, else by where it lies:
/// holding every row, the boundary; across every row between the row ends, an alley;
/// wholly beyond a row end, a keep-out. Where it lies is read first, so one over part of
/// the rows is refused whatever its `kind` says.
fn kind_of(feature: &Feature, ring: &Ring, spans: &Spans) -> Result<Kind, ImportError> {
    let Ring { x0_m, x1_m, y0_m, y1_m, .. } = *ring;
    let (rows_x_m, length_m) = (spans.rows_x_m, spans.length_m);
    let holds_rows = contains_rect(&ring.polygon, rows_x_m, (0.0, length_m));
    let by_place = if holds_rows {
        Kind::Boundary
    } else if y0_m > 0.0 && y1_m < length_m && x0_m <= rows_x_m.0 && x1_m >= rows_x_m.1 {
        Kind::Alley
    } else if y1_m <= 1e-6 || y0_m >= length_m - 1e-6 {
        Kind::Obstacle
    } else {
        return Err(feature_error(
            feature,
            &format!(
                "a polygon over part of the rows (x {x0_m:.2}..{x1_m:.2} m, y {y0_m:.2}..{y1_m:.2} m; the rows span x 0..{:.2}, y 0..{length_m:.2})",
                rows_x_m.1
            ),
            "say what it is with a `kind` attribute (boundary, alley, keep-out); furrow has no obstacles among the rows: draw a `blocked` line on the lane's centre instead",
        ));
    };
    Ok(feature.kind().unwrap_or(by_place))
}

/// The boundary step: it holds the rows and their lanes, and how deep it reaches beyond
/// each row end is the headland's depth (the smaller of the two is the field's).
fn place_boundary(
    feature: &Feature,
    ring: &Ring,
    spans: &Spans,
    areas: &mut Areas,
) -> Result<(), ImportError> {
    let (lanes_x_m, length_m) = (spans.lanes_x_m, spans.length_m);
    if !contains_rect(&ring.polygon, lanes_x_m, (0.0, length_m)) {
        return Err(feature_error(
            feature,
            "the rows and their lanes reach outside the boundary",
            "the boundary holds the rows and the headlands: redraw it around them",
        ));
    }
    let bottom_m = depth(&ring.polygon, lanes_x_m, |d| (-d, 0.0));
    let top_m = depth(&ring.polygon, lanes_x_m, |d| (length_m, length_m + d));
    areas.depths_m = Some((bottom_m, top_m));
    areas.headland_m = Some(bottom_m.min(top_m));
    Ok(())
}

/// The keep-out step: it lies wholly beyond a row end, and becomes an obstacle of its
/// corners (rounded to the millimetre) and its name; its `holes` are dropped, and said so.
fn place_keep_out(
    feature: &Feature,
    ring: &Ring,
    holes: usize,
    length_m: f64,
    areas: &mut Areas,
) -> Result<(), ImportError> {
    let (y0_m, y1_m) = (ring.y0_m, ring.y1_m);
    if !(y1_m <= 1e-6 || y0_m >= length_m - 1e-6) {
        return Err(feature_error(
            feature,
            &format!(
                "a keep-out that reaches into the rows: it spans y {y0_m:.2}..{y1_m:.2} m, the rows run 0..{length_m:.2}"
            ),
            "keep-outs lie on the headlands, beyond the row ends; for something in a lane, draw a `blocked` line on the lane's centre",
        ));
    }
    let mut corners: Vec<[f64; 2]> =
        ring.corners.iter().map(|c| [round(c.x, 3), round(c.y, 3)]).collect();
    if corners.len() > 1 && corners.first() == corners.last() {
        corners.pop();
    }
    let name = feature
        .place
        .name
        .clone()
        .unwrap_or_else(|| format!("keep-out {}", areas.obstacles.len() + 1));
    if holes > 0 {
        areas.dropped.push(format!(
            "keep-out {name:?} ({}): its {holes} hole(s) dropped: the robot keeps out of all of it",
            feature.place
        ));
    }
    areas.obstacles.push(RawObstacle {
        name: Some(name),
        x_m: None,
        y_m: None,
        polygon: Some(corners),
    });
    Ok(())
}

fn feature_error(feature: &Feature, message: &str, help: &str) -> ImportError {
    ImportError::Feature {
        place: feature.place.clone(),
        message: message.to_string(),
        help: help.to_string(),
    }
}

fn contains_rect(polygon: &Polygon, x: (f64, f64), y: (f64, f64)) -> bool {
    // A hair inside, so a rectangle on the boundary's own edge counts as inside.
    let e = 1e-6;
    let rect = Rect::new(Coord { x: x.0 + e, y: y.0 + e }, Coord { x: x.1 - e, y: y.1 - e });
    polygon.contains(&rect.to_polygon())
}

/// How deep the boundary reaches beyond a row end across the lanes: the largest `d` whose
/// rectangle `rect(d)` it holds, to the nearest millimetre (bisection; the export's 1e-9
/// degrees may put a corner a tenth of a millimetre inside).
fn depth(polygon: &Polygon, x: (f64, f64), rect: impl Fn(f64) -> (f64, f64)) -> f64 {
    let holds = |d: f64| contains_rect(polygon, x, rect(d));
    let (mut lo, mut hi) = (0.0, 1.0);
    while holds(hi) && hi < 1e6 {
        (lo, hi) = (hi, hi * 2.0);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if holds(mid) { lo = mid } else { hi = mid }
    }
    round(lo, 3)
}

/// Alleys from the rows' gaps and from polygons; where both say one, the polygon's extent.
fn merge_alleys(areas: &mut Areas, gaps: &[Gap], polygons: &[(f64, f64)]) {
    let mut all: Vec<(f64, f64, &'static str)> =
        polygons.iter().map(|&(a, b)| (a, b, "polygon")).collect();
    for g in gaps {
        match all.iter_mut().find(|(a, b, _)| *a < g.to_y_m && *b > g.from_y_m) {
            Some(found) => found.2 = "gaps and polygon",
            None => all.push((g.from_y_m, g.to_y_m, "gaps")),
        }
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (from, to, source) in all {
        areas
            .alleys
            .push(RawAlley { y_m: round(0.5 * (from + to), 3), width_m: round(to - from, 3) });
        areas.alley_sources.push(source);
    }
}
