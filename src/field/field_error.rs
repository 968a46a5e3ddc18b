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
    #[error("`rows` is {rows}; furrow supports at most 4294967295 rows")]
    TooManyRows { rows: i64 },
    #[error("`{key}` is {value}; it must be a number greater than 0")]
    NotPositive { key: &'static str, value: f64 },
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
}

impl FieldErrorKind {
    /// The key the error is about, as `(top-level key, index, sub-key)`, to locate a span.
    fn key(&self) -> Option<(&'static str, Option<usize>, Option<&'static str>)> {
        use FieldErrorKind as K;
        Some(match self {
            K::EmptyName => ("name", None, None),
            K::NoRows { .. } | K::TooManyRows { .. } => ("rows", None, None),
            K::NotPositive { key, .. } => (key, None, None),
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
            K::ObstacleShape { index, .. }
            | K::ObstacleEmpty { index, .. }
            | K::ObstacleNotFinite { index, .. }
            | K::ObstaclePolygon { index, .. }
            | K::ObstacleCorners { index, .. }
            | K::ObstacleInRows { index, .. }
            | K::ObstacleBeyond { index, .. } => return Some(("obstacles", Some(*index), None)),
            K::Io { .. }
            | K::TooLarge { .. }
            | K::TooDeep { .. }
            | K::NotFound { .. }
            | K::Yaml { .. } => {
                return None;
            }
        })
    }

    fn help(&self) -> Option<String> {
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
            K::ObstacleBeyond { .. } => {
                "the robot never drives there: remove the obstacle, or widen `headland_m` if the headland is deeper".into()
            }
            _ => return None,
        })
    }
}

/// Keys of a field file, of an alley and of a block, for did-you-mean.
const FIELD_KEYS: &[&str] = &[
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
const ALLEY_KEYS: &[&str] = &["y_m", "width_m"];
const BLOCK_KEYS: &[&str] = &["lane", "from_y_m", "to_y_m"];
const OBSTACLE_KEYS: &[&str] = &["name", "x_m", "y_m", "polygon"];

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
        text: Option<&str>,
        span: Option<SourceSpan>,
    ) -> Self {
        // The line index counts in u32; no file `Field::load` reads comes near that.
        let text = text.filter(|t| t.len() < u32::MAX as usize);
        let window = text.zip(span).map(|(text, span)| {
            let index = line_index::LineIndex::new(text);
            Snippet::new(origin, text, &index, span)
        });
        let (src, span) = window.map_or((None, None), |(s, span)| (Some(s), Some(span)));
        FieldError { origin: origin.to_string(), help: kind.help(), kind, src, span }
    }

    pub(crate) fn io(origin: &str, e: std::io::Error) -> Self {
        Self::new(origin, FieldErrorKind::Io { message: e.to_string() }, None, None)
    }

    pub(crate) fn too_large(origin: &str, limit_bytes: u64) -> Self {
        Self::new(origin, FieldErrorKind::TooLarge { limit_bytes }, None, None)
    }

    pub(crate) fn too_deep(origin: &str, text: &str, offset: usize, max_depth: usize) -> Self {
        let span = SourceSpan::from((offset, 1));
        Self::new(origin, FieldErrorKind::TooDeep { max_depth }, Some(text), Some(span))
    }

    pub(crate) fn not_found(spec: &str) -> Self {
        Self::new(spec, FieldErrorKind::NotFound { spec: spec.to_string() }, None, None)
    }

    pub(crate) fn yaml(origin: &str, text: &str, e: &serde_yaml::Error) -> Self {
        let span = e.location().map(|l| SourceSpan::from((l.index(), 1)));
        Self::new(origin, FieldErrorKind::Yaml { message: e.to_string() }, Some(text), span)
    }

    pub(crate) fn invalid(origin: &str, text: &str, kind: FieldErrorKind) -> Self {
        let span = kind.key().and_then(|(key, index, sub)| locate(text, key, index, sub));
        Self::new(origin, kind, Some(text), span)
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
