//! The pieces into rows: each piece's extent along and across the common direction, a
//! check that no two pieces cross, the pieces grouped into rows (by their `row` numbers or
//! by their offsets across the rows), the rows ordered across the field and each row's
//! pieces along it.

use super::{FitError, Piece, Tolerances, dot, median};

/// A piece's extent along (`u`) and across (`v`) the common direction.
#[derive(Debug, Clone, Copy)]
pub(super) struct Extent {
    pub(super) u: (f64, f64),
    pub(super) v: (f64, f64),
    pub(super) v_mean: f64,
}

/// The extents step: each piece's extent along (`u`) and across (`v`) the rows, and its
/// mean offset across them.
pub(super) fn extents(pieces: &[Piece], along: [f64; 2], across: [f64; 2]) -> Vec<Extent> {
    pieces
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
        .collect()
}

/// The rows step: the pieces grouped into rows (`group`), the rows ordered across the
/// field (their `row` numbers, if given, must rise in that order), and each row's pieces
/// ordered along it, no two on the same stretch.
pub(super) fn rows(
    pieces: &[Piece],
    extents: &[Extent],
    numbered: bool,
    tol: &Tolerances,
) -> Result<Vec<Vec<usize>>, FitError> {
    let mut rows = group(pieces, extents, numbered, tol);
    rows.sort_by(|a, b| mean_v(a, extents).total_cmp(&mean_v(b, extents)));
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
    Ok(rows)
}

/// The mean offset across the rows of a row's pieces.
fn mean_v(row: &[usize], extents: &[Extent]) -> f64 {
    row.iter().map(|&i| extents[i].v_mean).sum::<f64>() / row.len() as f64
}

/// Two pieces whose extents overlap both along and across the rows, and whose lines meet;
/// two on one line (a row digitised twice) are left to the row check, which says so.
pub(super) fn check_crossings(
    pieces: &[Piece],
    extents: &[Extent],
    tol: &Tolerances,
) -> Result<(), FitError> {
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
