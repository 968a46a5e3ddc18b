//! The ranges a field file's numbers must lie in, each with the reason, and the checks of
//! text that fields and missions share: names are printed on terminals, and a BOM or old Mac
//! line endings must not change what a file says.
//!
//! The ranges describe a real crop field worked by an Amiga-class robot; they are generous
//! (vegetable beds to orchards), and they exist so that a typo such as `1e308` is an error
//! naming the key rather than an overflow, a hang or a `null` deep inside a planner.

use std::ops::RangeInclusive;

/// A number's allowed range and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub range: RangeInclusive<f64>,
    pub why: &'static str,
}

impl Limit {
    const fn new(min: f64, max: f64, why: &'static str) -> Limit {
        Limit { range: min..=max, why }
    }

    /// Whether `value` is a finite number inside the range.
    pub fn admits(&self, value: f64) -> bool {
        self.range.contains(&value)
    }
}

/// Most rows a field may have.
pub const MAX_ROWS: i64 = 100_000;

pub const ROW_SPACING_M: Limit =
    Limit::new(0.1, 20.0, "crop rows are 0.1 m (vegetable beds) to 20 m (orchards) apart");
pub const ROW_LENGTH_M: Limit = Limit::new(1.0, 10_000.0, "a field's rows are 1 m to 10 km long");
pub const HEADLAND_M: Limit =
    Limit::new(0.5, 200.0, "a headland is 0.5 m to 200 m deep beyond the row ends");
pub const ROW_WIDTH_M: Limit = Limit::new(
    0.01,
    20.0,
    "a row's plant band is 1 cm to 20 m wide (and narrower than the spacing)",
);
pub const ALLEY_WIDTH_M: Limit = Limit::new(0.1, 1_000.0, "a cross-alley is 0.1 m to 1 km wide");
/// Projected coordinates: no point on the earth lies farther from a CRS's false origin.
pub const CRS_COORDINATE_M: Limit = Limit::new(
    -40_000_000.0,
    40_000_000.0,
    "a projected CRS's coordinates lie within 40,000 km of its origin",
);
pub const LATITUDE_DEG: Limit = Limit::new(-90.0, 90.0, "a latitude is -90 to 90 degrees");
pub const LONGITUDE_DEG: Limit = Limit::new(-180.0, 180.0, "a longitude is -180 to 180 degrees");
pub const ROW_AZIMUTH_DEG: Limit = Limit::new(
    -360.0,
    360.0,
    "an azimuth is an angle clockwise from grid north, -360 to 360 degrees",
);
/// An obstacle's corners: within the headlands, so within this of the field frame's origin.
pub const OBSTACLE_M: Limit = Limit::new(
    -2_000_000.0,
    2_000_000.0,
    "an obstacle's corners are metres in the field frame, within 2,000 km of row 1's bottom end",
);

/// Spacing outside this is allowed but looks like the wrong unit (feet, centimetres).
pub const LIKELY_ROW_SPACING_M: RangeInclusive<f64> = 0.15..=3.0;
/// Rows longer than this are allowed but look like the wrong unit.
pub const LIKELY_ROW_LENGTH_M: f64 = 2_000.0;

/// Values a field may have that look like the wrong unit: spacing over 3 m or under
/// 0.15 m, rows over 2 km. Warnings, not errors: an orchard or a vegetable bed may be so.
pub fn unit_warnings(row_spacing_m: f64, row_length_m: f64) -> Vec<String> {
    let mut out = Vec::new();
    if !LIKELY_ROW_SPACING_M.contains(&row_spacing_m) {
        let guess = if row_spacing_m > 3.0 {
            "given in feet, inches or centimetres? 30-inch rows are 0.762 m"
        } else {
            "given in another unit? 30-inch rows are 0.762 m"
        };
        out.push(format!(
            "row_spacing_m is {row_spacing_m} m, outside the usual {}..{} m of row crops: {guess}",
            LIKELY_ROW_SPACING_M.start(),
            LIKELY_ROW_SPACING_M.end()
        ));
    }
    if row_length_m > LIKELY_ROW_LENGTH_M {
        out.push(format!(
            "row_length_m is {row_length_m} m: rows over {} km are rare; given in feet or centimetres?",
            LIKELY_ROW_LENGTH_M / 1000.0
        ));
    }
    out
}

/// For a row spacing or length out of range, the units that would make it a usual one:
/// `76` is refused as metres, and is 0.76 m in centimetres. None when no unit fits.
pub fn unit_guess(key: &str, value: f64) -> Option<String> {
    let usual = |m: f64| match key {
        "row_spacing_m" => LIKELY_ROW_SPACING_M.contains(&m),
        "row_length_m" => ROW_LENGTH_M.admits(m) && m <= LIKELY_ROW_LENGTH_M,
        _ => false,
    };
    // Each unit's metres as a fraction, so that 3000 mm is exactly 3 m.
    let units = [
        ("mm", 1.0, 1000.0),
        ("cm", 1.0, 100.0),
        ("in", 254.0, 10_000.0),
        ("ft", 3048.0, 10_000.0),
    ];
    let fits: Vec<String> = units
        .iter()
        .map(|(unit, times, per)| (unit, value * times / per))
        .filter(|(_, m)| usual(*m))
        .map(|(unit, m)| format!("{value} {unit} is {} m", (m * 1e4).round() / 1e4))
        .collect();
    (!fits.is_empty() && value.is_finite())
        .then(|| format!("given in another unit? {}: write metres", fits.join(", ")))
}

/// The first character of `text` that must not be printed to a terminal or written into a
/// mission file: a control character (newline, escape, bell, ...) or a bidirectional
/// override, which would break a line or change what a terminal shows.
pub fn unprintable(text: &str) -> Option<char> {
    text.chars().find(|&c| is_unprintable(c))
}

fn is_unprintable(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `text` that came from elsewhere (a robot's error message, a program's output) made safe
/// to print: its terminal escape sequences (colours, titles: `ESC [ ... m`, `ESC ] ... BEL`)
/// dropped, every other character [`unprintable`] finds written as its escape (`\u{7}`),
/// and at most `max_chars` characters kept (an ellipsis says some were cut).
pub fn printable(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    let mut chars = text.chars().peekable();
    let mut kept = 0;
    while let Some(c) = chars.next() {
        if kept == max_chars {
            out.push('…');
            break;
        }
        match c {
            // CSI: parameters and intermediates up to a final byte in @..~.
            '\u{1b}' if chars.peek() == Some(&'[') => {
                chars.next();
                for c in chars.by_ref() {
                    if ('@'..='~').contains(&c) {
                        break;
                    }
                }
            }
            // OSC: up to BEL or ESC \.
            '\u{1b}' if chars.peek() == Some(&']') => {
                while let Some(c) = chars.next() {
                    if c == '\u{7}' || (c == '\u{1b}' && chars.next_if_eq(&'\\').is_some()) {
                        break;
                    }
                }
            }
            c if is_unprintable(c) => {
                out.extend(c.escape_unicode());
                kept += 1;
            }
            c => {
                out.push(c);
                kept += 1;
            }
        }
    }
    out
}

/// Whether [`normalize`] may change `text` (a BOM, or a carriage return).
pub fn needs_normalizing(text: &str) -> bool {
    text.starts_with('\u{feff}') || text.contains('\r')
}

/// A mission's or field file's text as the parsers read it: without a leading UTF-8 byte order mark (which
/// editors on Windows write, and which would otherwise become part of the first key), and
/// with old Mac line endings (a lone CR) as LF, so that lines and columns count as an
/// editor shows them. A CR becomes an LF of the same length, so nothing else moves.
pub fn normalize(text: String) -> String {
    let text = match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    };
    if !text.contains('\r') {
        return text;
    }
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        out.push(if c == '\r' && chars.peek() != Some(&'\n') { '\n' } else { c });
    }
    out
}

/// A character as a person can type it back: `U+001B`.
pub fn code_point(c: char) -> String {
    format!("U+{:04X}", u32::from(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unprintable_finds_controls_and_overrides() {
        assert_eq!(unprintable("plot-101 é"), None);
        assert_eq!(unprintable("a\nb"), Some('\n'));
        assert_eq!(unprintable("\u{1b}[31m"), Some('\u{1b}'));
        assert_eq!(unprintable("x\u{202e}y"), Some('\u{202e}'));
        assert_eq!(code_point('\u{7}'), "U+0007");
        assert!(!ROW_SPACING_M.admits(f64::NAN) && !ROW_SPACING_M.admits(1e308));
    }

    #[test]
    fn printable_drops_terminal_escapes_and_shows_other_controls() {
        assert_eq!(printable("\u{1b}[1;31mE-stop\u{1b}[0m pressed", 200), "E-stop pressed");
        assert_eq!(printable("\u{1b}]0;owned\u{7}title", 200), "title");
        assert_eq!(printable("\u{1b}]0;owned\u{1b}\\title", 200), "title");
        assert_eq!(printable("bell\u{7}\nnext", 200), "bell\\u{7}\\u{a}next");
        assert_eq!(printable("a\u{202e}b", 200), "a\\u{202e}b");
        assert_eq!(printable("lone \u{1b}", 200), "lone \\u{1b}");
        assert_eq!(printable("plot-101 é", 200), "plot-101 é");
        assert_eq!(printable("abcdef", 3), "abc…");
        assert_eq!(printable("abc", 3), "abc");
    }

    #[test]
    fn values_in_the_wrong_unit_are_warned_about() {
        assert!(unit_warnings(0.76, 180.0).is_empty());
        assert!(unit_warnings(30.0, 180.0)[0].contains("row_spacing_m is 30 m"));
        assert_eq!(unit_warnings(0.12, 180.0).len(), 1);
        assert!(unit_warnings(0.76, 5_000.0)[0].contains("row_length_m is 5000 m"));
    }

    #[test]
    fn a_spacing_out_of_range_gets_a_units_hint_too() {
        let hint = unit_guess("row_spacing_m", 76.0).expect("76 cm");
        assert!(hint.contains("76 cm is 0.76 m") && hint.contains("76 in is 1.9304 m"), "{hint}");
        // The edges: 20 m is the most a spacing may be, 300 mm the most a unit makes usual.
        assert_eq!(unit_guess("row_spacing_m", 3001.0), None);
        assert!(unit_guess("row_spacing_m", 3000.0).is_some_and(|h| h.contains("3000 mm is 3 m")));
        assert_eq!(unit_guess("row_spacing_m", 1e308), None);
        assert!(unit_guess("row_length_m", 18_000.0).is_some_and(|h| h.contains("180 m")));
        assert_eq!(unit_guess("headland_m", 600.0), None);
    }
}
