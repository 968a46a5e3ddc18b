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

mod rows;

use nalgebra::{Matrix2, Vector2};

use rows::{Extent, check_crossings, extents, rows};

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

/// Fits straight parallel rows to `pieces` (coordinates in metres; for precision, near
/// each other rather than near a false origin: the caller may shift them). The steps: the
/// common direction (`direction`) and which way along it the rows run (`orient`), each
/// piece's extent in that frame (`extents`) and that no two pieces cross
/// (`check_crossings`), the pieces grouped into rows ordered across the field (`rows`),
/// each row's own line (`row_line`), the spacing (`spacing`), and the frame at the common
/// extent with the rows and gaps in it (`fitted_rows`, `gaps`).
pub fn fit(pieces: &[Piece], tol: &Tolerances) -> Result<Fit, FitError> {
    if pieces.is_empty() {
        return Err(FitError::NoRows);
    }
    let direction = direction(pieces)?;
    let numbered = pieces.iter().all(|p| p.number.is_some());
    let along = orient(direction, pieces, numbered);
    let across = across_of(along);
    let extents = extents(pieces, along, across);
    check_crossings(pieces, &extents, tol)?;
    let rows = rows(pieces, &extents, numbered, tol)?;
    let lines = rows
        .iter()
        .enumerate()
        .map(|(k, row)| row_line(k, row, pieces, along, tol))
        .collect::<Result<Vec<RowLine>, FitError>>()?;
    let offsets: Vec<f64> = lines.iter().map(|line| line.offset).collect();
    let (spacing_m, spacing_spread) = spacing(&offsets, &rows, tol)?;

    // The fitted grid: row 1's offset, from the rows' mean offset and the spacing.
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

    let fitted = fitted_rows(rows, &lines, &starts, &ends, v0, u0);
    let (alleys, other_gaps) = gaps(&fitted, &extents, u0);
    Ok(Fit {
        frame,
        spacing_m,
        spacing_spread,
        length_m: u1 - u0,
        rows: fitted,
        alleys,
        other_gaps,
        numbered,
    })
}

/// The direction across the rows (+x) of a direction along them (+y): 90 degrees
/// clockwise.
fn across_of(along: [f64; 2]) -> [f64; 2] {
    [along[1], -along[0]]
}

/// The common-direction step: every piece centred on its own mean, their scatters summed,
/// and the direction of the largest spread (total least squares); a piece of no length is
/// refused.
fn direction(pieces: &[Piece]) -> Result<[f64; 2], FitError> {
    let mut pooled = Matrix2::zeros();
    for (index, piece) in pieces.iter().enumerate() {
        let (s, _) = scatter(piece.points.iter().copied());
        if piece.points.len() < 2 || s.trace().is_nan() || s.trace() <= 1e-12 {
            return Err(FitError::Degenerate { piece: index });
        }
        pooled += s;
    }
    principal(pooled).ok_or(FitError::NoRows)
}

/// The orientation step: which way along the common direction `along` the rows run (+y).
/// With row numbers on every piece, the way that puts +x towards the higher numbers;
/// without, the way whose azimuth is in [-45, 135).
fn orient(along: [f64; 2], pieces: &[Piece], numbered: bool) -> [f64; 2] {
    let turned = [-along[0], -along[1]];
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
            return turned;
        }
    } else {
        // Rows run one way or the other; without numbers, the way whose azimuth is in
        // [-45, 135): rows running north-south point north (row 1 the westmost), east-west
        // east (row 1 the northmost). The cut lies on the diagonals, away from the usual
        // directions, where a hair of noise would otherwise turn the numbering round.
        let azimuth_deg = along[0].atan2(along[1]).to_degrees();
        if !(-45.0..135.0).contains(&azimuth_deg) {
            return turned;
        }
    }
    along
}

/// One row's own line, as the row-line step measures it.
struct RowLine {
    /// The offset of the row's mean across the common direction.
    offset: f64,
    /// The largest distance of a vertex from the row's own straight line.
    deviation_m: f64,
    /// The angle between the row's own line and the common direction.
    angle_deg: f64,
    /// The largest distance of a vertex from the parallel line through the row's mean.
    off_model_m: f64,
}

/// The row-line step, for row `k` (from 0) of the pieces `row`: the row's own straight
/// line, no vertex farther from it than the tolerance (else curved), then its angle to the
/// common direction `along` and its vertices' distance from the parallel line through its
/// mean (else not parallel).
fn row_line(
    k: usize,
    row: &[usize],
    pieces: &[Piece],
    along: [f64; 2],
    tol: &Tolerances,
) -> Result<RowLine, FitError> {
    let across = across_of(along);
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
    let angle_deg = dot(d, along).abs().min(1.0).acos().to_degrees();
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
    if angle_deg > tol.max_angle_deg || off.0 > tol.max_deviation_m {
        return Err(FitError::NotParallel { row: k + 1, piece: off.1, angle_deg, off_m: off.0 });
    }
    Ok(RowLine { offset, deviation_m: worst.0, angle_deg, off_model_m: off.0 })
}

/// The spacing step: the median of adjacent rows' offsets, each within the tolerated
/// spread of it (else uneven, named by the rows `rows`), then the least-squares slope of
/// offset on row index, the reported spacing. The spacing and the largest spread; both 0
/// for one row.
fn spacing(offsets: &[f64], rows: &[Vec<usize>], tol: &Tolerances) -> Result<(f64, f64), FitError> {
    if rows.len() <= 1 {
        return Ok((0.0, 0.0));
    }
    let mut spread = 0.0;
    let gaps: Vec<f64> = offsets.windows(2).map(|w| w[1] - w[0]).collect();
    let median_m = median(&mut gaps.clone());
    for (k, gap) in gaps.iter().enumerate() {
        let off = (gap - median_m).abs() / median_m;
        spread = f64::max(spread, off);
        if off > tol.max_spacing_spread {
            return Err(FitError::Uneven {
                row: k + 1,
                next: k + 2,
                piece: rows[k + 1][0],
                gap_m: *gap,
                median_m,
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
    Ok((num / den, spread))
}

/// The rows in the field frame: each one's offset from row 1's fitted place `v0`, its
/// extent from the common start `u0`, and its own line's measures.
fn fitted_rows(
    rows: Vec<Vec<usize>>,
    lines: &[RowLine],
    starts: &[f64],
    ends: &[f64],
    v0: f64,
    u0: f64,
) -> Vec<Row> {
    rows.into_iter()
        .zip(lines)
        .enumerate()
        .map(|(k, (pieces, line))| Row {
            pieces,
            x_m: line.offset - v0,
            from_y_m: starts[k] - u0,
            to_y_m: ends[k] - u0,
            deviation_m: line.deviation_m,
            angle_deg: line.angle_deg,
            off_model_m: line.off_model_m,
        })
        .collect()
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
