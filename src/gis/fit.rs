//! The fit: straight parallel rows from digitised row lines, in a projected CRS (metres).
//!
//! The row direction is a total least-squares fit over every vertex, each line centred on
//! its own mean (a field wider than long would otherwise give the direction *across* the
//! rows); pieces are grouped into rows by their offset across that direction (or by a `row`
//! number they carry), rows are ordered across the field, and the spacing is the median of
//! adjacent offsets (robust: one misplaced row is refused by name rather than averaged in),
//! refined by least squares over all rows for the reported value. The common extent is the
//! median start and end; gaps every row shares are alleys. Written here rather than taken
//! from a crate: no GIS crate fits a row model, and the sums are a few lines of nalgebra.

use nalgebra::{Matrix2, Vector2};

/// How far digitised rows may stray from furrow's model of straight, parallel, evenly
/// spaced rows before the import refuses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// A vertex's largest distance from its row's straight line (and from where a row
    /// parallel to the others runs).
    pub max_deviation_m: f64,
    /// A row's largest angle to the common direction.
    pub max_angle_deg: f64,
    /// The largest difference of two adjacent rows' spacing from the median, as a fraction.
    pub max_spacing_spread: f64,
    /// How far a row's end may lie from the common extent before the report names it.
    pub max_end_offset_m: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            max_deviation_m: 0.05,
            max_angle_deg: 0.2,
            max_spacing_spread: 0.05,
            max_end_offset_m: 0.5,
        }
    }
}

/// One digitised line of a row (a row may be several, broken at alleys), in the target
/// CRS's metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// The row number the data gives (`row` attribute), if any.
    pub number: Option<i64>,
    pub points: Vec<[f64; 2]>,
}

/// The field frame in the CRS: row 1's bottom end, the direction of the rows (+y) and the
/// direction across them (+x, 90 degrees clockwise from +y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub origin: [f64; 2],
    pub along: [f64; 2],
    pub across: [f64; 2],
}

impl Frame {
    /// A CRS point in the field frame: `(x_m, y_m)`.
    pub fn to_field(&self, p: [f64; 2]) -> (f64, f64) {
        let (de, dn) = (p[0] - self.origin[0], p[1] - self.origin[1]);
        (de * self.across[0] + dn * self.across[1], de * self.along[0] + dn * self.along[1])
    }

    /// The direction of +y, clockwise from grid north, in `[0, 360)`.
    pub fn azimuth_deg(&self) -> f64 {
        self.along[0].atan2(self.along[1]).to_degrees().rem_euclid(360.0)
    }
}

/// One fitted row, numbered across the field from 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The pieces (indices into the input) that make it, along the row.
    pub pieces: Vec<usize>,
    /// Its measured offset across the rows from row 1's fitted place, in metres (the fitted
    /// grid puts it at `(k-1)·s`).
    pub x_m: f64,
    /// Its extent along the rows in the field frame.
    pub from_y_m: f64,
    pub to_y_m: f64,
    /// The largest distance of a vertex from the row's own straight line.
    pub deviation_m: f64,
    /// The angle between the row's own line and the common direction.
    pub angle_deg: f64,
    /// The largest distance of a vertex from a line in the common direction through the
    /// row's mean: how far the row strays from parallel.
    pub off_model_m: f64,
}

/// A gap in the row lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// The row it is in (1..); 0 for a gap every row shares.
    pub row: usize,
    pub from_y_m: f64,
    pub to_y_m: f64,
}

/// The rows fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub frame: Frame,
    pub spacing_m: f64,
    /// The largest difference of adjacent rows' spacing from the median, as a fraction.
    pub spacing_spread: f64,
    pub length_m: f64,
    pub rows: Vec<Row>,
    /// Gaps every row shares: the alleys (their common part).
    pub alleys: Vec<Gap>,
    /// Gaps not every row shares: not alleys, reported.
    pub other_gaps: Vec<Gap>,
    /// Whether the rows' order came from their `row` numbers (else from the azimuth, chosen
    /// in `[-45, 135)`).
    pub numbered: bool,
}

/// Why rows cannot be fitted; piece indices name the input lines.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("no row lines")]
    NoRows,
    #[error("a row line has no length (all its points are one place)")]
    Degenerate { piece: usize },
    #[error("two row lines cross")]
    Crossing { first: usize, second: usize },
    #[error("two lines lie on the same stretch of one row")]
    Overlap { row: usize, first: usize, second: usize },
    #[error("row {row} is curved: a vertex lies {deviation_m:.3} m from its straight line")]
    Curved { row: usize, piece: usize, deviation_m: f64 },
    #[error("row {row} is not parallel to the others")]
    NotParallel { row: usize, piece: usize, angle_deg: f64, off_m: f64 },
    #[error("uneven spacing: rows {row} and {next} are {gap_m:.3} m apart")]
    Uneven { row: usize, next: usize, piece: usize, gap_m: f64, median_m: f64 },
    #[error("the row numbers disagree with the rows' order across the field")]
    Numbering { row: usize, piece: usize, number: i64 },
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The unit direction of the largest spread of a scatter matrix's points.
fn principal(scatter: Matrix2<f64>) -> Option<[f64; 2]> {
    let (sxx, sxy, syy) = (scatter[(0, 0)], scatter[(0, 1)], scatter[(1, 1)]);
    let spread = sxx + syy;
    if spread.is_nan() || spread <= 0.0 {
        return None;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some([theta.cos(), theta.sin()])
}

/// The scatter of points about their mean, and the mean.
fn scatter(points: impl Iterator<Item = [f64; 2]> + Clone) -> (Matrix2<f64>, [f64; 2]) {
    let (mut n, mut mean) = (0.0f64, Vector2::zeros());
    for p in points.clone() {
        n += 1.0;
        mean += Vector2::new(p[0], p[1]);
    }
    mean /= n.max(1.0);
    let mut s = Matrix2::zeros();
    for p in points {
        let d = Vector2::new(p[0], p[1]) - mean;
        s += d * d.transpose();
    }
    (s, [mean.x, mean.y])
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) }
}

/// A piece's extent along (`u`) and across (`v`) the common direction.
#[derive(Debug, Clone, Copy)]
struct Extent {
    u: (f64, f64),
    v: (f64, f64),
    v_mean: f64,
}

/// Fits straight parallel rows to `pieces` (coordinates in metres; for precision, near
/// each other rather than near a false origin: the caller may shift them).
pub fn fit(pieces: &[Piece], tol: &Tolerances) -> Result<Fit, FitError> {
    if pieces.is_empty() {
        return Err(FitError::NoRows);
    }
    // The common direction: every piece centred on its own mean, scatters summed.
    let mut pooled = Matrix2::zeros();
    for (index, piece) in pieces.iter().enumerate() {
        let (s, _) = scatter(piece.points.iter().copied());
        if piece.points.len() < 2 || s.trace().is_nan() || s.trace() <= 1e-12 {
            return Err(FitError::Degenerate { piece: index });
        }
        pooled += s;
    }
    let mut along = principal(pooled).ok_or(FitError::NoRows)?;
    let numbered = pieces.iter().all(|p| p.number.is_some());
    let across_of = |d: [f64; 2]| [d[1], -d[0]];
    if numbered {
        // +x towards higher row numbers.
        let across = across_of(along);
        let (mut sn, mut sv, mut snv, mut n) = (0.0, 0.0, 0.0, 0.0);
        for piece in pieces {
            let number = piece.number.unwrap_or(0) as f64;
            for p in &piece.points {
                let v = dot(*p, across);
                (sn, sv, snv, n) = (sn + number, sv + v, snv + number * v, n + 1.0);
            }
        }
        if snv - sn * sv / n < 0.0 {
            along = [-along[0], -along[1]];
        }
    } else {
        // Rows run one way or the other; without numbers, the way whose azimuth is in
        // [-45, 135): rows running north-south point north (row 1 the westmost), east-west
        // east (row 1 the northmost). The cut lies on the diagonals, away from the usual
        // directions, where a hair of noise would otherwise turn the numbering round.
        let azimuth = along[0].atan2(along[1]).to_degrees();
        if !(-45.0..135.0).contains(&azimuth) {
            along = [-along[0], -along[1]];
        }
    }
    let across = across_of(along);

    let extents: Vec<Extent> = pieces
        .iter()
        .map(|piece| {
            let (mut u, mut v, mut sum) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN), 0.0);
            for p in &piece.points {
                let (pu, pv) = (dot(*p, along), dot(*p, across));
                u = (u.0.min(pu), u.1.max(pu));
                v = (v.0.min(pv), v.1.max(pv));
                sum += pv;
            }
            Extent { u, v, v_mean: sum / piece.points.len() as f64 }
        })
        .collect();
    check_crossings(pieces, &extents, tol)?;

    let mut rows = group(pieces, &extents, numbered, tol);
    rows.sort_by(|a, b| mean_v(a, &extents).total_cmp(&mean_v(b, &extents)));
    if numbered {
        for pair in rows.windows(2) {
            let (a, b) = (pieces[pair[0][0]].number, pieces[pair[1][0]].number);
            if a >= b {
                let row = rows.iter().position(|r| r == &pair[1]).unwrap_or(0) + 1;
                return Err(FitError::Numbering { row, piece: pair[1][0], number: b.unwrap_or(0) });
            }
        }
    }
    for (k, row) in rows.iter_mut().enumerate() {
        row.sort_by(|a, b| extents[*a].u.0.total_cmp(&extents[*b].u.0));
        for pair in row.windows(2) {
            if extents[pair[0]].u.1 - extents[pair[1]].u.0 > 1e-3 {
                return Err(FitError::Overlap { row: k + 1, first: pair[0], second: pair[1] });
            }
        }
    }

    // Each row's own line: curvature, then whether it is parallel to the common direction.
    let mut offsets = Vec::with_capacity(rows.len());
    let mut own = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let points = row.iter().flat_map(|&i| pieces[i].points.iter().copied());
        let (s, mean) = scatter(points.clone());
        let d = principal(s).unwrap_or(along);
        let normal = across_of(d);
        let mut worst = (0.0, row[0]);
        for &i in row {
            for p in &pieces[i].points {
                let off = (dot(*p, normal) - dot(mean, normal)).abs();
                if off > worst.0 {
                    worst = (off, i);
                }
            }
        }
        if worst.0 > tol.max_deviation_m {
            return Err(FitError::Curved { row: k + 1, piece: worst.1, deviation_m: worst.0 });
        }
        let angle = dot(d, along).abs().min(1.0).acos().to_degrees();
        let offset = dot(mean, across);
        let mut off = (0.0f64, row[0]);
        for &i in row {
            for p in &pieces[i].points {
                let d = (dot(*p, across) - offset).abs();
                if d > off.0 {
                    off = (d, i);
                }
            }
        }
        if angle > tol.max_angle_deg || off.0 > tol.max_deviation_m {
            return Err(FitError::NotParallel {
                row: k + 1,
                piece: off.1,
                angle_deg: angle,
                off_m: off.0,
            });
        }
        own.push((worst.0, angle, off.0));
        offsets.push(offset);
    }

    // Spacing: the median of adjacent offsets, each within the spread; then least squares.
    let mut spacing_m = 0.0;
    let mut spread = 0.0;
    if rows.len() > 1 {
        let gaps: Vec<f64> = offsets.windows(2).map(|w| w[1] - w[0]).collect();
        let med = median(&mut gaps.clone());
        for (k, gap) in gaps.iter().enumerate() {
            let off = (gap - med).abs() / med;
            spread = f64::max(spread, off);
            if off > tol.max_spacing_spread {
                return Err(FitError::Uneven {
                    row: k + 1,
                    next: k + 2,
                    piece: rows[k + 1][0],
                    gap_m: *gap,
                    median_m: med,
                });
            }
        }
        let n = offsets.len() as f64;
        let (sk, sv) =
            offsets.iter().enumerate().fold((0.0, 0.0), |(a, b), (k, v)| (a + k as f64, b + v));
        let (km, vm) = (sk / n, sv / n);
        let (mut num, mut den) = (0.0, 0.0);
        for (k, v) in offsets.iter().enumerate() {
            num += (k as f64 - km) * (v - vm);
            den += (k as f64 - km).powi(2);
        }
        spacing_m = num / den;
    }
    let mean_k = (offsets.len() as f64 - 1.0) / 2.0;
    let mean_v = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let v0 = mean_v - spacing_m * mean_k;

    // The common extent: the median start and end.
    let starts: Vec<f64> = rows.iter().map(|r| extents[r[0]].u.0).collect();
    let ends: Vec<f64> =
        rows.iter().map(|r| r.iter().map(|&i| extents[i].u.1).fold(f64::MIN, f64::max)).collect();
    let u0 = median(&mut starts.clone());
    let u1 = median(&mut ends.clone());
    let origin = [u0 * along[0] + v0 * across[0], u0 * along[1] + v0 * across[1]];
    let frame = Frame { origin, along, across };

    let mut fitted = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let (deviation_m, angle_deg, off_model_m) = own[k];
        fitted.push(Row {
            pieces: row.clone(),
            x_m: offsets[k] - v0,
            from_y_m: starts[k] - u0,
            to_y_m: ends[k] - u0,
            deviation_m,
            angle_deg,
            off_model_m,
        });
    }
    let (alleys, other_gaps) = gaps(&fitted, &extents, u0);
    Ok(Fit {
        frame,
        spacing_m,
        spacing_spread: spread,
        length_m: u1 - u0,
        rows: fitted,
        alleys,
        other_gaps,
        numbered,
    })
}

fn mean_v(row: &[usize], extents: &[Extent]) -> f64 {
    row.iter().map(|&i| extents[i].v_mean).sum::<f64>() / row.len() as f64
}

/// Two pieces whose extents overlap both along and across the rows, and whose lines meet;
/// two on one line (a row digitised twice) are left to the row check, which says so.
fn check_crossings(pieces: &[Piece], extents: &[Extent], tol: &Tolerances) -> Result<(), FitError> {
    use geo::Intersects;
    let mut order: Vec<usize> = (0..pieces.len()).collect();
    order.sort_by(|a, b| extents[*a].v.0.total_cmp(&extents[*b].v.0));
    let line = |i: usize| {
        geo::LineString::from(pieces[i].points.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>())
    };
    let mut active: Vec<usize> = Vec::new();
    for &i in &order {
        active.retain(|&a| extents[a].v.1 >= extents[i].v.0);
        for &a in &active {
            let (ea, ei) = (extents[a], extents[i]);
            let overlap_u = ea.u.1.min(ei.u.1) - ea.u.0.max(ei.u.0);
            let same_line = (ea.v_mean - ei.v_mean).abs() <= tol.max_deviation_m;
            if overlap_u > 1e-3 && !same_line && line(a).intersects(&line(i)) {
                let (first, second) = (a.min(i), a.max(i));
                return Err(FitError::Crossing { first, second });
            }
        }
        active.push(i);
    }
    Ok(())
}

/// The pieces of each row: by their `row` numbers, or by their offsets across the rows
/// (pieces closer than a third of the typical step between offsets are one row).
fn group(
    pieces: &[Piece],
    extents: &[Extent],
    numbered: bool,
    tol: &Tolerances,
) -> Vec<Vec<usize>> {
    if numbered {
        let mut by_number: std::collections::BTreeMap<i64, Vec<usize>> = Default::default();
        for (i, piece) in pieces.iter().enumerate() {
            by_number.entry(piece.number.unwrap_or(0)).or_default().push(i);
        }
        return by_number.into_values().collect();
    }
    let mut order: Vec<usize> = (0..pieces.len()).collect();
    order.sort_by(|a, b| extents[*a].v_mean.total_cmp(&extents[*b].v_mean));
    let steps: Vec<f64> = order
        .windows(2)
        .map(|w| extents[w[1]].v_mean - extents[w[0]].v_mean)
        .filter(|s| *s > tol.max_deviation_m)
        .collect();
    let join = if steps.is_empty() { f64::INFINITY } else { median(&mut steps.clone()) / 3.0 };
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for &i in &order {
        let v = extents[i].v_mean;
        match rows.last_mut() {
            Some(row) if v - last < join => row.push(i),
            _ => rows.push(vec![i]),
        }
        last = v;
    }
    rows
}

/// The gaps between each row's pieces; those every row shares (overlapping) are alleys,
/// their common part; the rest are reported.
fn gaps(rows: &[Row], extents: &[Extent], u0: f64) -> (Vec<Gap>, Vec<Gap>) {
    const MIN_GAP_M: f64 = 0.1;
    let per_row: Vec<Vec<Gap>> = rows
        .iter()
        .enumerate()
        .map(|(k, row)| {
            row.pieces
                .windows(2)
                .map(|w| Gap {
                    row: k + 1,
                    from_y_m: extents[w[0]].u.1 - u0,
                    to_y_m: extents[w[1]].u.0 - u0,
                })
                .filter(|g| g.to_y_m - g.from_y_m >= MIN_GAP_M)
                .collect()
        })
        .collect();
    let mut used: Vec<Vec<bool>> = per_row.iter().map(|g| vec![false; g.len()]).collect();
    let mut alleys = Vec::new();
    for (first, candidate) in per_row.first().into_iter().flatten().enumerate() {
        let mut common = (candidate.from_y_m, candidate.to_y_m);
        let mut matched = vec![Some(first)];
        for gaps in per_row.iter().skip(1) {
            let found = gaps.iter().position(|g| g.from_y_m < common.1 && g.to_y_m > common.0);
            if let Some(j) = found {
                common = (common.0.max(gaps[j].from_y_m), common.1.min(gaps[j].to_y_m));
            }
            matched.push(found);
        }
        if matched.iter().all(Option::is_some) && common.1 - common.0 >= MIN_GAP_M {
            for (k, j) in matched.iter().enumerate() {
                if let Some(j) = j {
                    used[k][*j] = true;
                }
            }
            alleys.push(Gap { row: 0, from_y_m: common.0, to_y_m: common.1 });
        }
    }
    let other = per_row
        .iter()
        .zip(&used)
        .flat_map(|(gaps, used)| gaps.iter().zip(used).filter(|(_, u)| !**u).map(|(g, _)| *g))
        .collect();
    (alleys, other)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of a field with spacing `s`, length `l`, azimuth `az`, origin (0, 0).
    fn field(rows: usize, s: f64, l: f64, az_deg: f64) -> Vec<Piece> {
        let a = az_deg.to_radians();
        let (along, across) = ([a.sin(), a.cos()], [a.cos(), -a.sin()]);
        (0..rows)
            .map(|k| {
                let x = k as f64 * s;
                let p = |y: f64| [x * across[0] + y * along[0], x * across[1] + y * along[1]];
                // Alternate directions, as a person digitises them.
                let points =
                    if k % 2 == 0 { vec![p(0.0), p(l)] } else { vec![p(l), p(l / 2.0), p(0.0)] };
                Piece { number: None, points }
            })
            .collect()
    }

    #[test]
    fn a_clean_field_fits_exactly() {
        let mut pieces = field(10, 0.76, 180.0, 33.0);
        pieces.swap(2, 7);
        let fit = fit(&pieces, &Tolerances::default()).expect("fits");
        assert_eq!(fit.rows.len(), 10);
        assert!((fit.spacing_m - 0.76).abs() < 1e-9, "{}", fit.spacing_m);
        assert!((fit.length_m - 180.0).abs() < 1e-9);
        assert!((fit.frame.azimuth_deg() - 33.0).abs() < 1e-9);
        assert!(fit.frame.origin[0].abs() < 1e-9 && fit.frame.origin[1].abs() < 1e-9);
        assert!(fit.alleys.is_empty() && fit.other_gaps.is_empty());
    }

    #[test]
    fn without_numbers_the_azimuth_is_in_minus_45_to_135_and_numbers_turn_it() {
        let pieces = field(4, 1.0, 50.0, 213.0);
        let fit1 = fit(&pieces, &Tolerances::default()).expect("fits");
        assert!((fit1.frame.azimuth_deg() - 33.0).abs() < 1e-9);
        let numbered: Vec<Piece> = pieces
            .into_iter()
            .enumerate()
            .map(|(k, p)| Piece { number: Some(k as i64 + 1), ..p })
            .collect();
        let fit2 = fit(&numbered, &Tolerances::default()).expect("fits");
        assert!((fit2.frame.azimuth_deg() - 213.0).abs() < 1e-9, "{}", fit2.frame.azimuth_deg());
        assert!(fit2.frame.origin[0].abs() < 1e-9 && fit2.frame.origin[1].abs() < 1e-9);
    }

    #[test]
    fn gaps_every_row_shares_are_alleys() {
        let mut pieces = Vec::new();
        for k in 0..5 {
            let x = k as f64;
            pieces.push(Piece { number: None, points: vec![[x, 0.0], [x, 40.0]] });
            pieces.push(Piece { number: None, points: vec![[x, 43.0], [x, 100.0]] });
        }
        // A gap of row 3 alone is not an alley.
        pieces[5] = Piece { number: None, points: vec![[2.0, 43.0], [2.0, 70.0]] };
        pieces.push(Piece { number: None, points: vec![[2.0, 72.0], [2.0, 100.0]] });
        let fit = fit(&pieces, &Tolerances::default()).expect("fits");
        assert_eq!(fit.alleys, vec![Gap { row: 0, from_y_m: 40.0, to_y_m: 43.0 }]);
        assert_eq!(fit.other_gaps, vec![Gap { row: 3, from_y_m: 70.0, to_y_m: 72.0 }]);
    }

    #[test]
    fn curved_crossing_and_uneven_rows_are_refused() {
        let mut curved = field(4, 1.0, 50.0, 0.0);
        curved[2].points = vec![[2.0, 0.0], [2.3, 25.0], [2.0, 50.0]];
        assert!(matches!(
            fit(&curved, &Tolerances::default()),
            Err(FitError::Curved { row: 3, .. })
        ));
        let mut crossing = field(4, 1.0, 50.0, 0.0);
        crossing[1].points = vec![[1.0, 0.0], [2.5, 50.0]];
        assert!(matches!(fit(&crossing, &Tolerances::default()), Err(FitError::Crossing { .. })));
        let mut doubled = field(4, 1.0, 50.0, 0.0);
        doubled.push(Piece { number: None, points: vec![[2.0, 10.0], [2.0, 40.0]] });
        assert!(matches!(
            fit(&doubled, &Tolerances::default()),
            Err(FitError::Overlap { row: 3, .. })
        ));
        let mut uneven = field(5, 1.0, 50.0, 0.0);
        for p in &mut uneven[4].points {
            p[0] += 0.3;
        }
        assert!(matches!(
            fit(&uneven, &Tolerances::default()),
            Err(FitError::Uneven { row: 4, next: 5, .. })
        ));
        let mut skewed = field(5, 1.0, 100.0, 0.0);
        skewed[3].points = vec![[3.0, 0.0], [3.2, 100.0]];
        assert!(matches!(
            fit(&skewed, &Tolerances::default()),
            Err(FitError::NotParallel { row: 4, .. })
        ));
        assert_eq!(fit(&[], &Tolerances::default()), Err(FitError::NoRows));
    }
}
