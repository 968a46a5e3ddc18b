//! Field-file errors: which file, which key, what is wrong, and how to fix it.

use miette::{Diagnostic, SourceSpan};

use crate::snippet::Snippet;

/// An error loading a field file. `origin` names the file; where the offending key can be
/// found in the text, the error carries a window of the text around it ([`Snippet`]: a place
/// past column 65,535 draws too) and the span in that window, for miette to draw.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("field {origin}: {kind}")]
pub struct FieldError {
    pub origin: String,
    pub kind: FieldErrorKind,
    #[source_code]
    src: Option<Snippet>,
    #[label("here")]
    span: Option<SourceSpan>,
    #[help]
    help: Option<String>,
    /// The file's 1-based line the span is on.
    line: Option<usize>,
    /// The file's other errors, found in the same reading (miette draws them too).
    #[related]
    others: Vec<FieldError>,
}

/// What is wrong with a field, with the offending values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldErrorKind {
    #[error("cannot read the file: {message}")]
    Io { message: String },
    #[error("the file is larger than {}, the most furrow reads", crate::input::size(*limit_bytes))]
    TooLarge { limit_bytes: u64 },
    #[error("no such field file, no fields/{spec}.yaml here, and no built-in field of that name")]
    NotFound { spec: String },
    #[error("{message}")]
    Yaml { message: String },
    #[error("lists and mappings are nested more than {max_depth} deep")]
    TooDeep { max_depth: usize },
    #[error("`name` is empty")]
    EmptyName,
    #[error("`rows` is {rows}; a field needs at least 1 row")]
    NoRows { rows: i64 },
    #[error("`rows` is {rows}; a field has at most {} rows", super::limits::MAX_ROWS)]
    TooManyRows { rows: i64 },
    #[error("one row and `outer_lanes: false` leave no lane to drive")]
    NoLanes,
    #[error("`alleys[{index}].width_m` is {width_m}; it must be greater than 0")]
    AlleyWidth { index: usize, width_m: f64 },
    #[error(
        "`alleys[{index}]` at y_m {y_m} with width_m {width_m} is not strictly inside the rows (0, {length_m})"
    )]
    AlleyOutside { index: usize, y_m: f64, width_m: f64, length_m: f64 },
    #[error("`alleys[{first}]` and `alleys[{second}]` overlap")]
    AlleysOverlap { first: usize, second: usize },
    #[error("`blocked[{index}].lane` is {lane}; this field's lanes are {first_lane}..={last_lane}")]
    BlockLane { index: usize, lane: i64, first_lane: u32, last_lane: u32 },
    #[error(
        "`blocked[{index}]` from_y_m {from_y_m} to_y_m {to_y_m} is not inside the rows [0, {length_m}]"
    )]
    BlockOutside { index: usize, from_y_m: f64, to_y_m: f64, length_m: f64 },
    #[error("`crs` is \"{crs}\"; it must name a projected CRS as AUTHORITY:CODE")]
    BadCrs { crs: String },
    #[error("`{key}` is {value}; it must be a finite number")]
    NotFinite { key: &'static str, value: f64 },
    #[error("a geo-reference needs crs, origin and row_azimuth_deg together; missing: {missing}")]
    PartialGeo { missing: String },
    #[error("`origin` {why}")]
    BadOrigin { why: &'static str },
    #[error(
        "`row_width_m` is {row_width_m}; the plant band must be narrower than the row spacing {row_spacing_m}"
    )]
    RowTooWide { row_width_m: f64, row_spacing_m: f64 },
    #[error(
        "`blocked[{index}]` is empty or reversed: from_y_m {from_y_m} must be below to_y_m {to_y_m}"
    )]
    BlockEmpty { index: usize, from_y_m: f64, to_y_m: f64 },
    #[error("obstacle `{name}` needs either `x_m` and `y_m` (a rectangle) or `polygon`")]
    ObstacleShape { index: usize, name: String },
    #[error("obstacle `{name}` is empty: each range in `x_m` and `y_m` must go from low to high")]
    ObstacleEmpty { index: usize, name: String },
    #[error("obstacle `{name}` has a coordinate that is not a finite number")]
    ObstacleNotFinite { index: usize, name: String },
    #[error("obstacle `{name}` has {corners} corners; furrow takes at most {max}")]
    ObstacleCorners { index: usize, name: String, corners: usize, max: usize },
    #[error("obstacle `{name}` is not a simple polygon: {why}")]
    ObstaclePolygon { index: usize, name: String, why: String },
    #[error(
        "obstacle `{name}` reaches into the rows: it spans y {y_lo}..{y_hi}, and the rows run from 0 to {length_m}"
    )]
    ObstacleInRows { index: usize, name: String, y_lo: f64, y_hi: f64, length_m: f64 },
    #[error("obstacle `{name}` lies beyond the headlands ({headland_m} m from the row ends)")]
    ObstacleBeyond { index: usize, name: String, headland_m: f64 },
    #[error("`{key}` is {}; it must be between {} and {}: {why}", number(.value), .range.start(), .range.end())]
    OutOfRange { key: String, value: f64, range: std::ops::RangeInclusive<f64>, why: &'static str },
    #[error("unknown key `{key}` in {context}")]
    UnknownKey {
        key: String,
        context: String,
        /// Where to find it: the top-level key it is under, and the list item.
        under: Option<(&'static str, usize)>,
        suggestion: Option<&'static str>,
        allowed: &'static [&'static str],
    },
    #[error("the field file is missing `{key}`")]
    MissingKey { key: &'static str },
    #[error(
        "this is not a field file: a field file is a YAML mapping of keys (`name`, `rows`, `row_spacing_m`, `row_length_m`, ...)"
    )]
    NotAFieldFile,
    #[error("{what} contains the control character {code}, which furrow will not print")]
    Unprintable { what: String, code: String },
    #[error("`crs` {crs} is not a CRS PROJ knows: {message}")]
    UnknownCrs { crs: String, message: String },
    #[error(
        "`crs` {crs} is a {kind}, not a projected CRS: the field frame is in metres, and its coordinates are not"
    )]
    NotProjected { crs: String, kind: String, utm: Option<String> },
    #[error(
        "`crs` {crs} does not measure metres at the field: a metre on the ground is {} m of its grid there, and the field frame is in metres", (.scale * 1e4).round() / 1e4
    )]
    NotMetres { crs: String, scale: f64, utm: String },
}

/// A number as a person reads it back: `1e308` and `1e-300`, not three hundred digits.
pub fn number(x: &f64) -> String {
    let x = *x;
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) { format!("{x:e}") } else { format!("{x}") }
}

impl FieldErrorKind {
    /// The key the error is about, as `(top-level key, index, sub-key)`, to locate a span.
    fn key(&self) -> Option<(&'static str, Option<usize>, Option<&'static str>)> {
        use FieldErrorKind as K;
        Some(match self {
            K::EmptyName => ("name", None, None),
            K::NoRows { .. } | K::TooManyRows { .. } => ("rows", None, None),
            K::NoLanes => ("outer_lanes", None, None),
            K::AlleyWidth { index, .. } => ("alleys", Some(*index), Some("width_m")),
            K::AlleyOutside { index, .. } => ("alleys", Some(*index), Some("y_m")),
            K::AlleysOverlap { second, .. } => ("alleys", Some(*second), Some("y_m")),
            K::BlockLane { index, .. } => ("blocked", Some(*index), Some("lane")),
            K::BlockOutside { index, .. } | K::BlockEmpty { index, .. } => {
                ("blocked", Some(*index), Some("from_y_m"))
            }
            K::BadCrs { .. } => ("crs", None, None),
            K::RowTooWide { .. } => ("row_width_m", None, None),
            K::NotFinite { key, .. } => (key.split('.').next().unwrap_or(key), None, None),
            K::PartialGeo { .. } => ("name", None, None),
            K::BadOrigin { .. } => ("origin", None, None),
            K::ObstacleShape { index, .. }
            | K::ObstacleEmpty { index, .. }
            | K::ObstacleNotFinite { index, .. }
            | K::ObstaclePolygon { index, .. }
            | K::ObstacleCorners { index, .. }
            | K::ObstacleInRows { index, .. }
            | K::ObstacleBeyond { index, .. } => return Some(("obstacles", Some(*index), None)),
            K::OutOfRange { key, .. } => {
                let (top, rest) = key.split_once('[').unwrap_or((key.as_str(), ""));
                let top = FIELD_KEYS
                    .iter()
                    .copied()
                    .find(|k| *k == top.split('.').next().unwrap_or(top))?;
                let index = rest.split_once(']').and_then(|(i, _)| i.parse().ok());
                let sub = key.rsplit_once('.').map(|(_, s)| s);
                let sub = sub.and_then(|s| {
                    [ALLEY_KEYS, BLOCK_KEYS, OBSTACLE_KEYS].concat().into_iter().find(|k| *k == s)
                });
                (top, index, sub)
            }
            K::MissingKey { .. } | K::NotAFieldFile => return None,
            K::Unprintable { what, .. } if what.contains("obstacles[") => return None,
            K::Unprintable { .. } => ("name", None, None),
            K::UnknownCrs { .. } | K::NotProjected { .. } | K::NotMetres { .. } => {
                ("crs", None, None)
            }
            K::UnknownKey { under: Some((top, index)), .. } => (top, Some(*index), None),
            K::UnknownKey { .. } => return None,
            K::Io { .. }
            | K::TooLarge { .. }
            | K::TooDeep { .. }
            | K::NotFound { .. }
            | K::Yaml { .. } => return None,
        })
    }

    /// The help line for this error, if there is one.
    pub fn help(&self) -> Option<String> {
        use FieldErrorKind as K;
        Some(match self {
            K::NotFound { .. } => {
                "give a path to a field YAML file, or the name of a file in fields/".into()
            }
            K::Yaml { message } => return yaml_help(message),
            K::TooDeep { .. } => {
                "a field nests a few levels (an obstacle's polygon is a list of [x, y] lists); every `[` and `{` counts, in names and comments too".into()
            }
            K::TooLarge { .. } => "a field file is a few kilobytes of YAML: check that this is the field you meant".into(),
            K::NoLanes => "set `outer_lanes: true` or add rows".into(),
            K::BadCrs { .. } => "for example `crs: EPSG:32615` (UTM zone 15N)".into(),
            K::PartialGeo { .. } => {
                "for example: crs: EPSG:32615, origin: { easting_m: 435919.3, northing_m: 4652319.9 }, row_azimuth_deg: 0.0".into()
            }
            K::BadOrigin { .. } => {
                "give `origin: { easting_m: 435919.3, northing_m: 4652319.9 }` in the CRS's metres, or `origin: { lat: 42.0203, lon: -93.774 }` in WGS84 degrees".into()
            }
            K::AlleyOutside { .. } => {
                "an alley is a gap through the rows: its whole width must lie between the row ends".into()
            }
            K::AlleysOverlap { .. } => "merge the two alleys into one or move them apart".into(),
            K::BlockLane { .. } => {
                "lane j is the corridor between rows j and j+1; lanes 0 and N exist only with `outer_lanes: true`".into()
            }
            K::BlockOutside { .. } | K::BlockEmpty { .. } => {
                "write the block as from_y_m < to_y_m, both between 0 and row_length_m".into()
            }
            K::ObstacleShape { .. } | K::ObstacleEmpty { .. } => {
                "for example `{ name: trailer, x_m: [10.0, 12.5], y_m: [-5.0, -2.0] }` or `{ name: pole, polygon: [[3.0, -2.0], [3.3, -2.0], [3.3, -1.7]] }`".into()
            }
            K::ObstacleCorners { max, .. } => format!(
                "simplify the outline to at most {max} corners; a few centimetres of detail do not change the robot's way around it"
            ),
            K::ObstaclePolygon { .. } => {
                "list the corners once each, in order around the outline, without crossing edges".into()
            }
            K::ObstacleInRows { .. } => {
                "headland obstacles lie beyond the row ends (all y <= 0 or all y >= row_length_m); for something in a lane, write a `blocked` stretch".into()
            }
            K::OutOfRange { key, value, .. } => match super::limits::unit_guess(key, *value) {
                Some(guess) => guess,
                None => "give the value in the unit its key names (`_m`: metres, `_deg`: degrees)".into(),
            },
            K::UnknownKey { suggestion: Some(s), allowed, .. } => {
                format!("did you mean `{s}`? the keys here are: {}", allowed.join(", "))
            }
            K::UnknownKey { allowed, .. } => format!("the keys here are: {}", allowed.join(", ")),
            K::MissingKey { key } => {
                format!("add `{key}: ...`; see fields/paper-65.yaml for a complete field")
            }
            K::NotAFieldFile => {
                "name a field file (fields/NAME.yaml), or a shipped field: paper-65, iowa-corn, demo-8, yard-12".into()
            }
            K::Unprintable { .. } => "remove it: names are printed on terminals and in plans".into(),
            K::UnknownCrs { .. } => {
                "name a projected CRS by its EPSG code, for example `crs: EPSG:32615` (UTM zone 15N)".into()
            }
            K::NotProjected { utm: Some(utm), .. } => format!(
                "use the UTM zone of the field, {utm}, and give `origin` in its metres (easting_m, northing_m)"
            ),
            K::NotProjected { .. } => {
                "use the field's UTM zone (EPSG:326ZZ north, EPSG:327ZZ south, ZZ = floor((lon + 180) / 6) + 1) and give `origin` in its metres".into()
            }
            K::NotMetres { utm, .. } => format!(
                "use the UTM zone of the field, {utm}, and give `origin` in its metres; Web Mercator (EPSG:3857) draws maps and does not measure"
            ),
            K::ObstacleBeyond { .. } => {
                "the robot never drives there: remove the obstacle, or widen `headland_m` if the headland is deeper".into()
            }
            _ => return None,
        })
    }
}

/// Keys of a field file, of an alley and of a block, for did-you-mean.
pub(crate) const FIELD_KEYS: &[&str] = &[
    "name",
    "rows",
    "row_spacing_m",
    "row_length_m",
    "outer_lanes",
    "alleys",
    "blocked",
    "headland_m",
    "row_width_m",
    "crs",
    "origin",
    "row_azimuth_deg",
    "obstacles",
];
pub(crate) const ALLEY_KEYS: &[&str] = &["y_m", "width_m"];
pub(crate) const BLOCK_KEYS: &[&str] = &["lane", "from_y_m", "to_y_m"];
pub(crate) const OBSTACLE_KEYS: &[&str] = &["name", "x_m", "y_m", "polygon"];

/// Help for serde_yaml's messages: the nearest key for an unknown one, the form of a missing one.
fn yaml_help(message: &str) -> Option<String> {
    let quoted = |after: &str| {
        let rest = message.split_once(after)?.1;
        rest.split('`').next().map(str::to_string)
    };
    if let Some(unknown) = quoted("unknown field `") {
        let keys = [FIELD_KEYS, ALLEY_KEYS, BLOCK_KEYS, OBSTACLE_KEYS]
            .into_iter()
            .find(|keys| keys.iter().any(|k| message.contains(&format!("`{k}`"))))
            .unwrap_or(FIELD_KEYS);
        let list = keys.join(", ");
        return Some(match crate::suggest::did_you_mean(&unknown, keys) {
            Some(key) => format!("did you mean `{key}`? the keys here are: {list}"),
            None => format!("the keys here are: {list}"),
        });
    }
    if let Some(missing) = quoted("missing field `") {
        return Some(format!(
            "add `{missing}: ...`; see fields/paper-65.yaml for a complete field"
        ));
    }
    None
}

impl FieldError {
    fn new(
        origin: &str,
        kind: FieldErrorKind,
        text: Option<(&str, &line_index::LineIndex)>,
        span: Option<SourceSpan>,
    ) -> Self {
        // The line index counts in u32; no file `Field::load` reads comes near that.
        let text = text.filter(|(t, _)| t.len() < u32::MAX as usize);
        let mut line = None;
        let window = text.zip(span).map(|((text, index), span)| {
            let at = span.offset().min(text.len());
            let at = line_index::TextSize::try_from(at).unwrap_or_default();
            line = Some(index.line_col(at).line as usize + 1);
            Snippet::new(origin, text, index, span)
        });
        let (src, span) = window.map_or((None, None), |(s, span)| (Some(s), Some(span)));
        FieldError {
            origin: origin.to_string(),
            help: kind.help(),
            kind,
            src,
            span,
            line,
            others: Vec::new(),
        }
    }

    /// This error and the file's others, in the order found.
    pub fn all(&self) -> impl Iterator<Item = &FieldError> {
        std::iter::once(self).chain(&self.others)
    }

    /// This error and the file's others, each on its own (none carrying the others).
    pub fn into_each(mut self) -> Vec<FieldError> {
        let others = std::mem::take(&mut self.others);
        std::iter::once(self).chain(others.into_iter().flat_map(FieldError::into_each)).collect()
    }

    /// The 1-based line of the file the error points at, if it points.
    pub fn line(&self) -> Option<usize> {
        self.line
    }

    /// The help line, if there is one.
    pub fn help_text(&self) -> Option<&str> {
        self.help.as_deref()
    }

    /// Every error of a checked file: the first carries the others.
    pub(crate) fn invalid_all(origin: &str, text: &str, kinds: Vec<FieldErrorKind>) -> Self {
        // One line index for all of them: a file with many errors is read once.
        let index = line_index::LineIndex::new(text);
        let mut errors = kinds.into_iter().map(|kind| Self::located(origin, text, &index, kind));
        let mut first = errors
            .next()
            .unwrap_or_else(|| Self::new(origin, FieldErrorKind::NotAFieldFile, None, None));
        first.others = errors.collect();
        first
    }

    /// A file that is not a field file at all: said without quoting any of it.
    pub(crate) fn not_a_field_file(origin: &str) -> Self {
        Self::new(origin, FieldErrorKind::NotAFieldFile, None, None)
    }

    pub(crate) fn io(origin: &str, e: std::io::Error) -> Self {
        Self::new(origin, FieldErrorKind::Io { message: e.to_string() }, None, None)
    }

    pub(crate) fn too_large(origin: &str, limit_bytes: u64) -> Self {
        Self::new(origin, FieldErrorKind::TooLarge { limit_bytes }, None, None)
    }

    pub(crate) fn too_deep(origin: &str, text: &str, offset: usize, max_depth: usize) -> Self {
        let span = SourceSpan::from((offset, 1));
        let index = line_index::LineIndex::new(text);
        Self::new(origin, FieldErrorKind::TooDeep { max_depth }, Some((text, &index)), Some(span))
    }

    pub(crate) fn not_found(spec: &str) -> Self {
        Self::new(spec, FieldErrorKind::NotFound { spec: spec.to_string() }, None, None)
    }

    pub(crate) fn yaml(origin: &str, text: &str, e: &serde_yaml::Error) -> Self {
        let span = e.location().map(|l| SourceSpan::from((l.index(), 1)));
        let index = line_index::LineIndex::new(text);
        let kind = FieldErrorKind::Yaml { message: e.to_string() };
        Self::new(origin, kind, Some((text, &index)), span)
    }

    /// An invalid field, pointing at the key it is about, where that is found in `text`
    /// (whose line index is `index`).
    fn located(
        origin: &str,
        text: &str,
        index: &line_index::LineIndex,
        kind: FieldErrorKind,
    ) -> Self {
        let span = match &kind {
            FieldErrorKind::UnknownKey { key, under: None, .. } => locate(text, key, None, None),
            // The first `key:` under the list it is in (the message names the item).
            FieldErrorKind::UnknownKey { key, under: Some((top, _)), .. } => {
                locate(text, top, Some(0), Some(key))
            }
            _ => kind.key().and_then(|(key, index, sub)| locate(text, key, index, sub)),
        };
        Self::new(origin, kind, Some((text, index)), span)
    }
}

/// Best-effort location of a key in field YAML, for the label miette draws: the top-level
/// `key:` line, then within its value the `index`-th occurrence of `sub:`. serde_yaml keeps no
/// spans of values, and the message names the exact key anyway, so a miss only loses the
/// label, never the error.
fn locate(text: &str, key: &str, index: Option<usize>, sub: Option<&str>) -> Option<SourceSpan> {
    let mut offset = 0;
    let mut top = None;
    for line in text.split_inclusive('\n') {
        if line.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with(':')) {
            top = Some(offset);
        } else if top.is_some() && !line.starts_with([' ', '\t', '-', '#', '\n', '\r']) {
            // The next top-level key ends the value of `key`.
            let start = top?;
            return Some(find_sub(&text[start..offset], start, key, index, sub));
        }
        offset += line.len();
    }
    let start = top?;
    Some(find_sub(&text[start..], start, key, index, sub))
}

fn find_sub(
    value: &str,
    start: usize,
    key: &str,
    index: Option<usize>,
    sub: Option<&str>,
) -> SourceSpan {
    let whole = SourceSpan::from((start, key.len()));
    let Some(index) = index else {
        return whole;
    };
    let Some(sub) = sub else {
        // The `index`-th item of a block-style list (`- ...` lines).
        let mut offset = 0;
        let mut items = value.split_inclusive('\n').filter_map(|line| {
            let at = offset + line.len() - line.trim_start().len();
            offset += line.len();
            line.trim_start().starts_with("- ").then_some(at)
        });
        return items.nth(index).map_or(whole, |at| SourceSpan::from((start + at, 1)));
    };
    let needle = format!("{sub}:");
    value
        .match_indices(&needle)
        .nth(index)
        .map_or(whole, |(at, _)| SourceSpan::from((start + at, sub.len())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_keys_in_flow_and_block_style() {
        let text = "name: x\nalleys: [ {y_m: 1, width_m: 1}, {y_m: 2, width_m: 1} ]\nrows: 3\n";
        let span = locate(text, "alleys", Some(1), Some("y_m")).unwrap();
        assert_eq!(&text[span.offset()..span.offset() + span.len()], "y_m");
        assert_eq!(span.offset(), text.rfind("y_m").unwrap());
        let text = "blocked:\n  - lane: 1\n    from_y_m: 0\n  - lane: 9\nrows: 3\n";
        let span = locate(text, "blocked", Some(1), Some("lane")).unwrap();
        assert_eq!(span.offset(), text.rfind("lane").unwrap());
        let span = locate(text, "rows", None, None).unwrap();
        assert_eq!(span.offset(), text.find("rows").unwrap());
    }
}
