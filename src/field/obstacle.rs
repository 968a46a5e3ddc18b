//! Headland obstacles: the [`Obstacle`] type and the check that turns a raw obstacle from a
//! field file into one.

use super::{FieldErrorKind, RawObstacle, limits, polygon};

/// Something on a headland the robot must go around (a power pole, a parked trailer, a grass
/// waterway): a simple polygon in the field frame, wholly beyond one row end.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    pub name: String,
    pub polygon: ::geo::Polygon<f64>,
}

impl Obstacle {
    /// The `(min, max)` corners of its bounding box.
    pub fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        use ::geo::BoundingRect;
        // A validated obstacle has at least three finite corners.
        let r = self.polygon.bounding_rect().unwrap_or(::geo::Rect::new((0.0, 0.0), (0.0, 0.0)));
        ((r.min().x, r.min().y), (r.max().x, r.max().y))
    }
}

/// Checks one raw obstacle into an [`Obstacle`] on a field of rows `row_length_m` long.
pub(super) fn obstacle(
    index: usize,
    raw: &RawObstacle,
    row_length_m: f64,
    headland_m: f64,
) -> Result<Obstacle, FieldErrorKind> {
    use ::geo::coord;
    use FieldErrorKind as K;
    let name = raw.name.clone().unwrap_or_else(|| format!("obstacles[{index}]"));
    if let Some(c) = limits::unprintable(&name) {
        let what = format!("the name of obstacles[{index}]");
        return Err(K::Unprintable { what, code: limits::code_point(c) });
    }
    let values = raw.x_m.iter().chain(&raw.y_m).chain(raw.polygon.iter().flatten());
    if values.clone().flatten().any(|v| !v.is_finite()) {
        return Err(K::ObstacleNotFinite { index, name });
    }
    if let Some(&value) = values.flatten().find(|v| !limits::OBSTACLE_M.admits(**v)) {
        let limit = limits::OBSTACLE_M;
        let key = format!("obstacles[{index}]");
        return Err(K::OutOfRange { key, value, range: limit.range, why: limit.why });
    }
    let corners: Vec<[f64; 2]> = match (&raw.x_m, &raw.y_m, &raw.polygon) {
        (Some([x0, x1]), Some([y0, y1]), None) => {
            if !(x0 < x1 && y0 < y1) {
                return Err(K::ObstacleEmpty { index, name });
            }
            vec![[*x0, *y0], [*x1, *y0], [*x1, *y1], [*x0, *y1]]
        }
        (None, None, Some(corners)) => corners.clone(),
        _ => return Err(K::ObstacleShape { index, name }),
    };
    if corners.len() > polygon::MAX_CORNERS {
        let (corners, max) = (corners.len(), polygon::MAX_CORNERS);
        return Err(K::ObstacleCorners { index, name, corners, max });
    }
    if corners.len() < 3 {
        return Err(K::ObstaclePolygon { index, name, why: "it has fewer than 3 corners".into() });
    }
    let ring: Vec<::geo::Coord<f64>> =
        corners.iter().map(|&[x, y]| coord! { x: x, y: y }).collect();
    let polygon = ::geo::Polygon::new(::geo::LineString::new(ring), Vec::new());
    if let Err(e) = polygon::check_ring(polygon.exterior()) {
        return Err(K::ObstaclePolygon { index, name, why: e.to_string() });
    }
    // geo accepts a ring whose corners all lie on one line; the robot cannot go around a line.
    if ::geo::Area::unsigned_area(&polygon) < 1e-6 {
        let why = "it has no area (its corners lie on one line)".into();
        return Err(K::ObstaclePolygon { index, name, why });
    }
    let o = Obstacle { name, polygon };
    let ((_, y_lo), (_, y_hi)) = o.bounds();
    if y_lo < row_length_m && y_hi > 0.0 {
        return Err(K::ObstacleInRows { index, name: o.name, y_lo, y_hi, length_m: row_length_m });
    }
    if y_lo >= row_length_m + headland_m || y_hi <= -headland_m {
        return Err(K::ObstacleBeyond { index, name: o.name, headland_m });
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Field;
    use crate::field::tests::{BASE, field};

    #[test]
    fn obstacles_are_checked_polygons_on_the_headlands() {
        let f = field(&format!(
            "{BASE}obstacles:\n  - {{ name: pole, x_m: [1.0, 1.3], y_m: [-2.0, -1.7] }}\n  - {{ polygon: [[0, 10.5], [2, 10.5], [1, 12]] }}\n"
        ))
        .unwrap();
        assert_eq!(f.obstacles().len(), 2);
        assert_eq!(f.obstacles()[0].name, "pole");
        assert_eq!(f.obstacles()[0].bounds(), ((1.0, -2.0), (1.3, -1.7)));
        assert_eq!(f.obstacles()[1].name, "obstacles[1]");
        let bad = |o: &str| field(&format!("{BASE}obstacles:\n  - {o}\n")).unwrap_err();
        assert!(matches!(bad("{ x_m: [1, 2] }"), FieldErrorKind::ObstacleShape { index: 0, .. }));
        assert!(matches!(
            bad("{ x_m: [2, 1], y_m: [-2, -1] }"),
            FieldErrorKind::ObstacleEmpty { .. }
        ));
        assert!(matches!(
            bad("{ polygon: [[0, -1], [1, -1]] }"),
            FieldErrorKind::ObstaclePolygon { .. }
        ));
        // A bow tie crosses itself.
        assert!(matches!(
            bad("{ polygon: [[0, -1], [1, -2], [1, -1], [0, -2]] }"),
            FieldErrorKind::ObstaclePolygon { .. }
        ));
        assert!(matches!(
            bad("{ x_m: [1, 2], y_m: [-1, 0.5] }"),
            FieldErrorKind::ObstacleInRows { .. }
        ));
        assert!(matches!(
            bad("{ x_m: [1, 2], y_m: [-9, -7] }"),
            FieldErrorKind::ObstacleBeyond { .. }
        ));
        assert!(matches!(
            bad("{ x_m: [1, .nan], y_m: [-2, -1] }"),
            FieldErrorKind::ObstacleNotFinite { .. }
        ));
        // The error points at the obstacle's line.
        let text = format!(
            "{BASE}obstacles:\n  - {{ x_m: [1, 2], y_m: [-2, -1] }}\n  - {{ x_m: [1, 2] }}\n"
        );
        let e = Field::from_yaml_str(&text, "t.yaml").unwrap_err();
        let span = miette::Diagnostic::labels(&e).and_then(|mut l| l.next()).expect("a label");
        assert_eq!(span.offset(), text.rfind("- ").unwrap());
    }
}
