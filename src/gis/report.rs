//! What an import found, in words (printed, and as the comments atop the field file it
//! writes), and the field file itself: written by hand rather than by serde_yaml so that
//! it reads as the shipped fields do (one line a key, flow style for small mappings, the
//! report above) and its numbers are rounded as they were fitted.

use std::fmt::Write as _;

use super::areas::Areas;
use super::fit::{Fit, Row, Tolerances};
use crate::field::RawField;

/// The report's lines (facts) and warnings (what to look at). The steps: the rows' fit
/// (`describe_fit`), each row's ends against the common extent (`describe_row_ends`), the
/// alleys and the gaps that are not (`describe_alleys`), the headland (`describe_headland`)
/// and the rest of the field file: keep-outs, blocks and the origin (`describe_raw`).
pub(super) fn describe(
    fit: &Fit,
    areas: &Areas,
    raw: &RawField,
    origin_deg: Option<(f64, f64)>,
    tol: &Tolerances,
    report: &mut Vec<String>,
    warnings: &mut Vec<String>,
) {
    describe_fit(fit, tol, report);
    describe_row_ends(fit, tol, warnings);
    warnings.extend(areas.dropped.iter().cloned());
    describe_alleys(fit, areas, report, warnings);
    describe_headland(areas, report, warnings);
    describe_raw(raw, origin_deg, report);
}

/// The row with the largest `measure` and its number (from 1); `(0.0, 1)` when none
/// exceeds 0.
fn worst(fit: &Fit, measure: impl Fn(usize, &Row) -> f64) -> (f64, usize) {
    fit.rows
        .iter()
        .enumerate()
        .map(|(k, r)| (measure(k, r), k + 1))
        .fold((0.0, 1), |a, b| if b.0 > a.0 { b } else { a })
}

/// The fit step: how many rows from how many lines and how numbered, the spacing and its
/// spread, the rows' distance off the even grid, the azimuth, the straightness and
/// parallelism of the worst rows, and the row length.
fn describe_fit(fit: &Fit, tol: &Tolerances, report: &mut Vec<String>) {
    let lines: usize = fit.rows.iter().map(|r| r.pieces.len()).sum();
    let order = if fit.numbered {
        "numbered by their `row` attribute".to_string()
    } else {
        "numbered across the field, row 1 on the left looking along the azimuth (give a `row` attribute to choose)".to_string()
    };
    report.push(format!("{} rows from {lines} lines, {order}", fit.rows.len()));
    report.push(format!(
        "spacing {:.4} m (least squares); adjacent spacings within {:.2} % of the median (tolerance {} %)",
        fit.spacing_m,
        100.0 * fit.spacing_spread,
        100.0 * tol.max_spacing_spread
    ));
    let residual = worst(fit, |k, r| (r.x_m - k as f64 * fit.spacing_m).abs());
    report.push(format!(
        "rows off the even grid by at most {:.3} m (row {})",
        residual.0, residual.1
    ));
    report.push(format!(
        "azimuth {:.6} deg (the rows' direction, clockwise from grid north)",
        fit.frame.azimuth_deg()
    ));
    let (deviation_m, deviation_row) = worst(fit, |_, r| r.deviation_m);
    let (angle_deg, angle_row) = worst(fit, |_, r| r.angle_deg);
    let (off_model_m, off_row) = worst(fit, |_, r| r.off_model_m);
    report.push(format!(
        "straightness: a vertex at most {deviation_m:.3} m from its row's line (row {deviation_row}; tolerance {} m)",
        tol.max_deviation_m
    ));
    report.push(format!(
        "parallelism: rows at most {angle_deg:.3} deg off the common direction (row {angle_row}; tolerance {} deg), {off_model_m:.3} m from a parallel line (row {off_row})",
        tol.max_angle_deg
    ));
    report.push(format!("row length {:.3} m (the median extent of the rows)", fit.length_m));
}

/// The row-ends step: a warning for each row that starts or ends farther from the common
/// extent than the tolerance, short or into a headland.
fn describe_row_ends(fit: &Fit, tol: &Tolerances, warnings: &mut Vec<String>) {
    for (k, row) in fit.rows.iter().enumerate() {
        let (start_m, end_m) = (row.from_y_m, row.to_y_m - fit.length_m);
        if start_m.abs() > tol.max_end_offset_m {
            let how = if start_m > 0.0 {
                "starts late (short)"
            } else {
                "starts early, into the bottom headland"
            };
            warnings.push(format!(
                "row {} {how}: at y {:.2} m, the common start is 0 m",
                k + 1,
                start_m
            ));
        }
        if end_m.abs() > tol.max_end_offset_m {
            let how = if end_m < 0.0 {
                "ends early (short)"
            } else {
                "ends late, into the top headland, where the robot turns"
            };
            warnings.push(format!(
                "row {} {how}: at y {:.2} m, the common end is {:.2} m",
                k + 1,
                row.to_y_m,
                fit.length_m
            ));
        }
    }
}

/// The alleys step: each alley and where it came from (or none), and a warning for each
/// gap not every row has (at most ten named).
fn describe_alleys(fit: &Fit, areas: &Areas, report: &mut Vec<String>, warnings: &mut Vec<String>) {
    if areas.alleys.is_empty() {
        report.push("no alleys".into());
    }
    for (alley, source) in areas.alleys.iter().zip(&areas.alley_sources) {
        report.push(format!(
            "alley at y {:.3} m, {:.3} m wide (from the {source})",
            alley.y_m, alley.width_m
        ));
    }
    const MOST: usize = 10;
    for gap in fit.other_gaps.iter().take(MOST) {
        warnings.push(format!(
            "row {} has a gap at y {:.2}..{:.2} m that not every row has: not an alley (the robot will not turn there)",
            gap.row, gap.from_y_m, gap.to_y_m
        ));
    }
    if fit.other_gaps.len() > MOST {
        warnings
            .push(format!("and {} more gaps that not every row has", fit.other_gaps.len() - MOST));
    }
}

/// The headland step: its depth from the boundary (a warning when the two ends differ), or
/// that there is no boundary and the default stands.
fn describe_headland(areas: &Areas, report: &mut Vec<String>, warnings: &mut Vec<String>) {
    match (areas.headland_m, areas.depths_m) {
        (Some(headland_m), Some((bottom_m, top_m))) => {
            report.push(format!("headland {headland_m:.3} m, from the boundary (bottom {bottom_m:.3} m, top {top_m:.3} m)"));
            if (bottom_m - top_m).abs() > 0.5 {
                warnings.push(format!(
                    "the headlands differ (bottom {bottom_m:.2} m, top {top_m:.2} m): furrow keeps one depth, the smaller"
                ));
            }
        }
        _ => report.push(format!(
            "no boundary: headland_m is left out (the default {} m); import a boundary polygon to set it",
            crate::field::DEFAULT_HEADLAND_M
        )),
    }
}

/// The field-file step: the named keep-outs, the blocked stretches, and the origin in the
/// CRS and in degrees.
fn describe_raw(raw: &RawField, origin_deg: Option<(f64, f64)>, report: &mut Vec<String>) {
    let names: Vec<&str> = raw.obstacles.iter().filter_map(|o| o.name.as_deref()).collect();
    if !names.is_empty() {
        report.push(format!("{} keep-out(s) on the headlands: {}", names.len(), names.join(", ")));
    }
    if !raw.blocked.is_empty() {
        report.push(format!("{} blocked stretch(es)", raw.blocked.len()));
    }
    let origin = raw.origin.as_ref().and_then(|o| o.easting_m.zip(o.northing_m));
    if let Some((easting_m, northing_m)) = origin {
        let place = origin_deg.map_or(String::new(), |(lon, lat)| {
            let (ns, ew) = (if lat >= 0.0 { 'N' } else { 'S' }, if lon >= 0.0 { 'E' } else { 'W' });
            format!(" ({:.8} {ns}, {:.8} {ew})", lat.abs(), lon.abs())
        });
        report.push(format!(
            "origin (row 1's bottom end): easting {easting_m:.4} m, northing {northing_m:.4} m{place}"
        ));
    }
}

/// A number as the file writes it: at most `decimals` places, no trailing zeros, always a
/// decimal point (`180.0`), so YAML reads it as a float.
fn num(x: f64, decimals: usize) -> String {
    let text = format!("{x:.decimals$}");
    if text.trim_start_matches('-').trim_matches(|c| c == '0' || c == '.').is_empty() {
        return "0.0".into();
    }
    let text = if text.contains('.') { text.trim_end_matches('0').to_string() } else { text };
    if text.ends_with('.') { text + "0" } else { text }
}

/// A name as YAML reads it back exactly (a JSON string is a YAML double-quoted scalar).
fn quoted(name: &str) -> String {
    serde_json::to_string(name).unwrap_or_else(|_| "\"field\"".into())
}

/// The field file of an import (`Imported`'s raw field, report and warnings): the report as
/// comments, then the keys.
pub fn to_yaml(
    raw: &RawField,
    report: &[String],
    warnings: &[String],
    sources: &[String],
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Made by `furrow field import` from {}.", sources.join(", "));
    for line in report {
        let _ = writeln!(out, "# {line}");
    }
    for line in warnings {
        let _ = writeln!(out, "# warning: {line}");
    }
    let _ = writeln!(out, "name: {}", quoted(&raw.name));
    let _ = writeln!(out, "rows: {}", raw.rows);
    let _ = writeln!(out, "row_spacing_m: {}", num(raw.row_spacing_m, 4));
    let _ = writeln!(out, "row_length_m: {}", num(raw.row_length_m, 3));
    if let Some(outer) = raw.outer_lanes {
        let _ = writeln!(out, "outer_lanes: {outer}");
    }
    if let Some(headland_m) = raw.headland_m {
        let _ = writeln!(out, "headland_m: {}", num(headland_m, 3));
    }
    if let Some(row_width_m) = raw.row_width_m {
        let _ = writeln!(out, "row_width_m: {}", num(row_width_m, 4));
    }
    if !raw.alleys.is_empty() {
        let _ = writeln!(out, "alleys:");
        for a in &raw.alleys {
            let _ =
                writeln!(out, "  - {{ y_m: {}, width_m: {} }}", num(a.y_m, 3), num(a.width_m, 3));
        }
    }
    if !raw.blocked.is_empty() {
        let _ = writeln!(out, "blocked:");
        for b in &raw.blocked {
            let _ = writeln!(
                out,
                "  - {{ lane: {}, from_y_m: {}, to_y_m: {} }}",
                b.lane,
                num(b.from_y_m, 3),
                num(b.to_y_m, 3)
            );
        }
    }
    if !raw.obstacles.is_empty() {
        let _ = writeln!(out, "obstacles:");
        for o in &raw.obstacles {
            let corners: Vec<String> = o
                .polygon
                .iter()
                .flatten()
                .map(|[x, y]| format!("[{}, {}]", num(*x, 3), num(*y, 3)))
                .collect();
            let name = o.name.as_deref().map(quoted).unwrap_or_default();
            let _ = writeln!(out, "  - {{ name: {name}, polygon: [{}] }}", corners.join(", "));
        }
    }
    let origin = raw.origin.as_ref().and_then(|o| o.easting_m.zip(o.northing_m));
    if let (Some(crs), Some((easting_m, northing_m)), Some(row_azimuth_deg)) =
        (&raw.crs, origin, raw.row_azimuth_deg)
    {
        let _ = writeln!(out, "crs: {crs}");
        let _ = writeln!(
            out,
            "origin: {{ easting_m: {}, northing_m: {} }}",
            num(easting_m, 4),
            num(northing_m, 4)
        );
        let _ = writeln!(out, "row_azimuth_deg: {}", num(row_azimuth_deg, 6));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_are_written_short_and_as_floats() {
        assert_eq!(num(180.0, 3), "180.0");
        assert_eq!(num(0.76, 4), "0.76");
        assert_eq!(num(673.5600000000001, 3), "673.56");
        assert_eq!(num(-0.0001, 3), "0.0");
        assert_eq!(num(-2.5, 3), "-2.5");
        assert_eq!(num(435919.33204, 4), "435919.332");
    }
}
