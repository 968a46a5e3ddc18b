//! The import's polygons in the fitted field frame: the boundary (the headlands' depth),
//! alleys, and keep-outs on the headlands (obstacles). A polygon that does not say what it
//! is is recognised by where it lies: one that holds every row is the boundary, one that
//! crosses every row between the row ends an alley, one wholly beyond a row end a keep-out.

use geo::{Contains, Coord, LineString, Polygon, Rect};

use super::fit::{Fit, Gap};
use super::import_error::ImportError;
use super::layers::{Feature, Kind, Projected, Shape, round};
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

/// Places the polygons and reads the boundary's attributes.
pub fn place(
    fit: &Fit,
    polygons: &[&Projected],
    boundary: Option<&Feature>,
) -> Result<Areas, ImportError> {
    let mut areas = Areas::default();
    if let Some(b) = boundary {
        // GDAL cuts a shapefile's attribute names to 10 characters: `outer_lane`.
        let outer = b.text("outer_lanes").or_else(|| b.text("outer_lane"));
        areas.outer_lanes = outer.and_then(|t| match t.to_lowercase().as_str() {
            "true" | "1" | "yes" => Some(true),
            "false" | "0" | "no" => Some(false),
            _ => None,
        });
        areas.row_width_m = b.number("row_width_m").or_else(|| b.number("row_width_"));
    }
    let (s, l, n) = (fit.spacing_m, fit.length_m, fit.rows.len() as f64);
    // The lanes' centres span this across the field.
    let (first_lane, last_lane) =
        if areas.outer_lanes.unwrap_or(true) { (0.0, n) } else { (1.0, n - 1.0) };
    let lanes_x = ((first_lane - 0.5) * s, (last_lane - 0.5) * s);
    let rows_x = (0.0, (n - 1.0) * s);
    let mut polygon_alleys: Vec<(f64, f64)> = Vec::new();
    let mut boundary_seen = false;
    for p in polygons {
        let Shape::Polygons(list) = &p.shape else { continue };
        for rings in list {
            let field_ring: Vec<Coord> = rings
                .first()
                .map(|r| {
                    r.iter().map(|q| fit.frame.to_field(*q)).map(|(x, y)| Coord { x, y }).collect()
                })
                .unwrap_or_default();
            if field_ring.len() < 3 {
                return Err(feature_error(
                    p.feature,
                    "a polygon of fewer than three corners",
                    "delete or redraw it",
                ));
            }
            let polygon = Polygon::new(LineString::new(field_ring.clone()), Vec::new());
            let ys = field_ring.iter().map(|c| c.y);
            let (y0, y1) = (ys.clone().fold(f64::MAX, f64::min), ys.fold(f64::MIN, f64::max));
            let xs = field_ring.iter().map(|c| c.x);
            let (x0, x1) = (xs.clone().fold(f64::MAX, f64::min), xs.fold(f64::MIN, f64::max));
            let holds_rows = contains_rect(&polygon, rows_x, (0.0, l));
            let kind = p.feature.kind().unwrap_or(if holds_rows {
                Kind::Boundary
            } else if y0 > 0.0 && y1 < l && x0 <= rows_x.0 && x1 >= rows_x.1 {
                Kind::Alley
            } else if y1 <= 1e-6 || y0 >= l - 1e-6 {
                Kind::Obstacle
            } else {
                return Err(feature_error(
                    p.feature,
                    &format!("a polygon over part of the rows (x {x0:.2}..{x1:.2} m, y {y0:.2}..{y1:.2} m; the rows span x 0..{:.2}, y 0..{l:.2})", rows_x.1),
                    "say what it is with a `kind` attribute (boundary, alley, keep-out); furrow has no obstacles among the rows: draw a `blocked` line on the lane's centre instead",
                ));
            });
            match kind {
                Kind::Boundary => {
                    if boundary_seen {
                        return Err(feature_error(
                            p.feature,
                            "a second boundary",
                            "give one field boundary (import each field on its own)",
                        ));
                    }
                    boundary_seen = true;
                    if !contains_rect(&polygon, lanes_x, (0.0, l)) {
                        return Err(feature_error(
                            p.feature,
                            "the rows and their lanes reach outside the boundary",
                            "the boundary holds the rows and the headlands: redraw it around them",
                        ));
                    }
                    let bottom = depth(&polygon, lanes_x, |d| (-d, 0.0));
                    let top = depth(&polygon, lanes_x, |d| (l, l + d));
                    areas.depths_m = Some((bottom, top));
                    areas.headland_m = Some(bottom.min(top));
                }
                Kind::Alley => polygon_alleys.push((y0.max(0.0), y1.min(l))),
                Kind::Obstacle => {
                    if !(y1 <= 1e-6 || y0 >= l - 1e-6) {
                        return Err(feature_error(
                            p.feature,
                            &format!(
                                "a keep-out that reaches into the rows: it spans y {y0:.2}..{y1:.2} m, the rows run 0..{l:.2}"
                            ),
                            "keep-outs lie on the headlands, beyond the row ends; for something in a lane, draw a `blocked` line on the lane's centre",
                        ));
                    }
                    let mut corners: Vec<[f64; 2]> =
                        field_ring.iter().map(|c| [round(c.x, 3), round(c.y, 3)]).collect();
                    if corners.len() > 1 && corners.first() == corners.last() {
                        corners.pop();
                    }
                    let name = p
                        .feature
                        .place
                        .name
                        .clone()
                        .unwrap_or_else(|| format!("keep-out {}", areas.obstacles.len() + 1));
                    if rings.len() > 1 {
                        areas.dropped.push(format!(
                            "keep-out {name:?} ({}): its {} hole(s) dropped: the robot keeps out of all of it",
                            p.feature.place,
                            rings.len() - 1
                        ));
                    }
                    areas.obstacles.push(RawObstacle {
                        name: Some(name),
                        x_m: None,
                        y_m: None,
                        polygon: Some(corners),
                    });
                }
                _ => {}
            }
        }
    }
    merge_alleys(&mut areas, &fit.alleys, &polygon_alleys);
    Ok(areas)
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
