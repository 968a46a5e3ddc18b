//! YAML missions: read into the shared [`RawMission`] with a span on every value, and written
//! back (`furrow convert --to yaml`).
//!
//! Reading goes through marked-yaml, not serde_yaml: serde_yaml keeps no spans and stops at
//! the first error, and a mission's diagnostics need both the place of every value and every
//! independent error of the file in one run. Writing goes through serde_yaml.

mod write;

use marked_yaml::{LoaderOptions, Marker, Node};

pub use write::write;

use super::mission_error::{MissionError, MissionErrorKind as K};
use super::raw::{
    BudgetUnit, Part, RawBudget, RawFinish, RawMission, RawPose, RawSample, RawSampleFailure,
    RawSequence, RawTarget, RobotKey, Syntax, TourKey,
};
use super::source::{Source, Span, Spanned};

const TOP_KEYS: &[&str] = &[
    "mission",
    "field",
    "planner",
    "robot",
    "start",
    "order",
    "cost",
    "on_unreachable",
    "on_sample_failure",
    "finish",
    "samples",
    "sequences",
    "max_duration_s",
    "max_length_m",
    "tour",
];
const TOUR_KEYS: &[&str] = &["seed", "rounds"];
const SAMPLE_FAILURE_KEYS: &[&str] = &["retry", "then"];
const ROBOT_KEYS: &[&str] = &[
    "speed_mps",
    "reverse_speed_mps",
    "turn_s",
    "dwell_s",
    "track_m",
    "wheel_width_m",
    "clearance_m",
    "length_m",
    "arm_reach_m",
    "accel_mps2",
    "yaw_rate_dps",
    "headland_margin_m",
];
const LANE_POSE_KEYS: &[&str] = &["lane", "y_m", "heading"];
const GPS_POSE_KEYS: &[&str] = &["lat", "lon", "heading_deg"];
const POSE_KEYS: &[&str] = &["lane", "y_m", "heading", "lat", "lon", "heading_deg"];
const SAMPLE_KEYS: &[&str] = &["row", "rows", "y_m", "lat", "lon", "label", "planner"];

/// Reads a YAML mission; returns what could be read (nothing, when the text is not YAML at
/// all) and every error found.
pub fn read(source: &Source) -> (Option<RawMission>, Vec<MissionError>) {
    let mut reader = Reader { source, errors: Vec::new() };
    let raw = reader.mission();
    (raw, reader.errors)
}

struct Reader<'s> {
    source: &'s Source,
    errors: Vec<MissionError>,
}

/// A mapping's entries, each with its key's span.
type Entries<'n> = Vec<(Spanned<&'n str>, &'n Node)>;

impl Reader<'_> {
    fn error(&mut self, span: Span, kind: K) {
        self.errors.push(MissionError::new(span, kind));
    }

    fn offset(&self, m: &Marker) -> usize {
        self.source.offset_of(m.line(), m.column())
    }

    /// The span of a node: a scalar's whole token (quotes included), a collection's extent.
    fn span(&self, node: &Node) -> Span {
        let Some(start) = node.span().start() else { return Span::default() };
        let offset = self.offset(start);
        let len = match (node, node.span().end()) {
            (Node::Scalar(s), _) => {
                let rest = &self.source.text[offset..];
                match rest.chars().next() {
                    Some(q @ ('"' | '\'')) => rest[1..].find(q).map_or(rest.len(), |i| i + 2),
                    _ => s.as_str().len().max(1),
                }
            }
            (_, Some(end)) => self.offset(end).saturating_sub(offset).max(1),
            _ => 1,
        };
        Span::new(offset, len)
    }

    fn mission(&mut self) -> Option<RawMission> {
        let mut raw = RawMission::empty(Syntax::Yaml);
        let options = LoaderOptions::default().error_on_duplicate_keys(true).prevent_coercion(true);
        let root = match marked_yaml::parse_yaml_with_options(0, &self.source.text, options) {
            Ok(root) => root,
            Err(e) => {
                self.load_error(e);
                return None;
            }
        };
        let whole = Span::new(0, self.source.text.find('\n').unwrap_or(self.source.text.len()));
        if let Some(at) = second_document(&self.source.text) {
            self.error(Span::new(at, 3), K::SecondDocument);
        }
        let entries = self.entries(&root, "the mission", TOP_KEYS)?;
        let given = |k: &str| entries.iter().any(|(key, _)| key.value == k);
        let (has_name, has_field) = (given("mission"), given("field"));
        for (key, value) in entries {
            match key.value {
                "mission" => raw.name = self.string(value, "mission"),
                "field" => raw.field = self.string(value, "field"),
                "planner" => raw.planner = self.string(value, "planner"),
                "order" => raw.order = self.string(value, "order"),
                "cost" => raw.cost = self.string(value, "cost"),
                "on_unreachable" => raw.on_unreachable = self.string(value, "on_unreachable"),
                "on_sample_failure" => {
                    let entries = self.entries(value, "`on_sample_failure`", SAMPLE_FAILURE_KEYS);
                    let mut policy = RawSampleFailure { retry: None, then: None };
                    for (key, value) in entries.unwrap_or_default() {
                        match key.value {
                            "retry" => policy.retry = self.integer(value, "retry"),
                            _ => policy.then = self.string(value, "then"),
                        }
                    }
                    raw.on_sample_failure = Some(Spanned::new(policy, self.span(value)));
                }
                "robot" => raw.robot = self.robot(value),
                "start" => {
                    raw.start =
                        self.pose(value, "start").map(|p| Spanned::new(p, self.span(value)));
                    if raw.start.is_none() {
                        raw.unreadable.push(Part::Start);
                    }
                }
                "finish" => {
                    raw.finish = self.finish(value);
                    if raw.finish.is_none() {
                        raw.unreadable.push(Part::Finish);
                    }
                }
                "samples" => raw.samples = self.samples(value),
                "sequences" => raw.sequences = self.sequences(value),
                "tour" => {
                    for (key, value) in self.entries(value, "`tour`", TOUR_KEYS).unwrap_or_default()
                    {
                        let k = TourKey::ALL.into_iter().find(|k| k.word() == key.value);
                        if let (Some(k), Some(v)) = (k, self.integer(value, key.value)) {
                            raw.tour.push((k, v));
                        }
                    }
                }
                "max_duration_s" | "max_length_m" => {
                    let unit = match key.value {
                        "max_duration_s" => BudgetUnit::Seconds,
                        _ => BudgetUnit::Metres,
                    };
                    if raw.budget.is_some() {
                        self.error(key.span, K::Repeated { what: "the budget" });
                    } else if let Some(amount) = self.number(value, key.value) {
                        let span = key.span.to(amount.span);
                        raw.budget = Some(Spanned::new(RawBudget { amount, unit }, span));
                    }
                }
                _ => unreachable!("entries() keeps only allowed keys"),
            }
        }
        if !has_name {
            self.error(
                whole,
                K::MissingKey {
                    key: "mission",
                    context: "the mission",
                    example: "mission: nitrate-v6",
                },
            );
        }
        if !has_field {
            self.error(
                whole,
                K::MissingKey { key: "field", context: "the mission", example: "field: iowa-corn" },
            );
        }
        Some(raw)
    }

    fn load_error(&mut self, e: marked_yaml::LoadError) {
        use marked_yaml::LoadError as L;
        let (marker, message) = match &e {
            L::TopLevelMustBeMapping(m) => {
                (*m, "a mission is a mapping of keys (`mission:`, `field:`, ...)".to_string())
            }
            L::TopLevelMustBeSequence(m) => (*m, "expected a list".to_string()),
            L::UnexpectedAnchor(m) => {
                (*m, "anchors (`&name`) are not allowed in missions".to_string())
            }
            L::MappingKeyMustBeScalar(m) => (*m, "keys must be plain words".to_string()),
            L::UnexpectedTag(m) => (*m, "tags (`!tag`) are not allowed in missions".to_string()),
            L::ScanError(m, scan) => (*m, scan.info().to_string()),
            L::DuplicateKey(d) => {
                let at = d.key.span().start().copied();
                let span = at
                    .map_or(Span::default(), |m| Span::new(self.offset(&m), d.key.as_str().len()));
                self.error(span, K::DuplicateKey { key: d.key.as_str().to_string() });
                return;
            }
        };
        let offset = self.offset(&marker);
        self.error(Span::new(offset, 1), K::Yaml { message });
    }

    /// A mapping's entries with known keys; unknown keys are reported with a did-you-mean.
    fn entries<'n>(
        &mut self,
        node: &'n Node,
        context: &'static str,
        allowed: &'static [&'static str],
    ) -> Option<Entries<'n>> {
        let Some(map) = node.as_mapping() else {
            let found = node_kind(node);
            self.error(
                self.span(node),
                K::WrongType { key: context.to_string(), expected: "a mapping of keys", found },
            );
            return None;
        };
        let mut out = Vec::new();
        for (key, value) in map.iter() {
            let span = key
                .span()
                .start()
                .map_or(Span::default(), |m| Span::new(self.offset(m), key.as_str().len().max(1)));
            match allowed.iter().find(|k| **k == key.as_str()) {
                Some(k) => out.push((Spanned::new(*k, span), value)),
                None => self.error(
                    span,
                    K::UnknownKey {
                        key: key.as_str().to_string(),
                        context,
                        suggestion: super::did_you_mean(key.as_str(), allowed),
                        allowed,
                    },
                ),
            }
        }
        Some(out)
    }

    fn scalar<'n>(&mut self, node: &'n Node, key: &str, expected: &'static str) -> Option<&'n str> {
        match node.as_scalar() {
            Some(s) => Some(s.as_str()),
            None => {
                self.error(
                    self.span(node),
                    K::WrongType { key: key.to_string(), expected, found: node_kind(node) },
                );
                None
            }
        }
    }

    fn string(&mut self, node: &Node, key: &str) -> Option<Spanned<String>> {
        let s = self.scalar(node, key, "a word or a quoted text")?;
        if let Some(c) = crate::field::limits::unprintable(s) {
            let (what, code) = (format!("`{key}`"), crate::field::limits::code_point(c));
            self.error(self.span(node), K::Unprintable { what, code });
            return None;
        }
        Some(Spanned::new(s.to_string(), self.span(node)))
    }

    fn number(&mut self, node: &Node, key: &str) -> Option<Spanned<f64>> {
        let s = self.scalar(node, key, "a number")?;
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Some(Spanned::new(v, self.span(node))),
            _ => {
                self.error(
                    self.span(node),
                    K::WrongType {
                        key: key.to_string(),
                        expected: "a number",
                        found: s.to_string(),
                    },
                );
                None
            }
        }
    }

    fn integer(&mut self, node: &Node, key: &str) -> Option<Spanned<i64>> {
        let s = self.scalar(node, key, "a whole number")?;
        let digits = s.trim().strip_prefix(['-', '+']).unwrap_or(s.trim());
        let whole = !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit());
        match s.trim().parse::<i64>() {
            Ok(v) => Some(Spanned::new(v, self.span(node))),
            // A whole number past i64 saturates, as the DSL's do: the range check then says
            // what the value may be, quoting it as written.
            Err(_) if whole => {
                let v = if s.trim().starts_with('-') { i64::MIN } else { i64::MAX };
                Some(Spanned::new(v, self.span(node)))
            }
            Err(_) => {
                self.error(
                    self.span(node),
                    K::WrongType {
                        key: key.to_string(),
                        expected: "a whole number",
                        found: s.to_string(),
                    },
                );
                None
            }
        }
    }

    fn robot(&mut self, node: &Node) -> Vec<(RobotKey, Spanned<f64>)> {
        let mut out = Vec::new();
        for (key, value) in self.entries(node, "`robot`", ROBOT_KEYS).unwrap_or_default() {
            let robot_key = RobotKey::ALL.into_iter().find(|k| k.yaml_key() == key.value);
            if let (Some(k), Some(v)) = (robot_key, self.number(value, key.value)) {
                out.push((k, v));
            }
        }
        out
    }

    /// A pose mapping: `{lane, y_m, heading}` or `{lat, lon, heading_deg}`.
    fn pose(&mut self, node: &Node, context: &'static str) -> Option<RawPose> {
        let entries = self.entries(node, context, POSE_KEYS)?;
        let get = |k: &str| entries.iter().find(|(key, _)| key.value == k).map(|(_, v)| *v);
        let gps = get("lat").is_some() || get("lon").is_some();
        let (keys, example) = if gps {
            (GPS_POSE_KEYS, "{ lat: 42.0203, lon: -93.7740, heading_deg: 0.0 }")
        } else {
            (LANE_POSE_KEYS, "{ lane: 4, y_m: 0.0, heading: up }")
        };
        let span = self.span(node);
        let mut complete = true;
        for key in keys {
            if get(key).is_none() {
                self.error(span, K::MissingKey { key, context, example });
                complete = false;
            }
        }
        for (key, _) in entries.iter().filter(|(k, _)| !keys.contains(&k.value)) {
            self.error(
                key.span,
                K::UnknownKey {
                    key: key.value.to_string(),
                    context,
                    suggestion: None,
                    allowed: keys,
                },
            );
            complete = false;
        }
        if !complete {
            return None;
        }
        let field = |r: &mut Self, k: &str| get(k).and_then(|n| r.number(n, k));
        Some(if gps {
            RawPose::Gps {
                lat: field(self, "lat")?,
                lon: field(self, "lon")?,
                heading_deg: field(self, "heading_deg")?,
            }
        } else {
            let lane = get("lane").and_then(|n| self.integer(n, "lane"));
            let y_m = field(self, "y_m");
            let heading = get("heading").and_then(|n| self.string(n, "heading"));
            RawPose::Lane { lane: lane?, y_m: y_m?, heading: heading? }
        })
    }

    fn finish(&mut self, node: &Node) -> Option<Spanned<RawFinish>> {
        let span = self.span(node);
        if let Some(s) = node.as_scalar() {
            return match s.as_str() {
                "stay" => Some(Spanned::new(RawFinish::Stay, span)),
                "start" => Some(Spanned::new(RawFinish::Start, span)),
                other => {
                    self.error(
                        span,
                        K::UnknownChoice {
                            what: "finish",
                            found: other.to_string(),
                            suggestion: super::did_you_mean(other, &["stay", "start"]),
                            choices: &["stay", "start", "{ lane: 0, y_m: 0.0, heading: up }"],
                        },
                    );
                    None
                }
            };
        }
        self.pose(node, "`finish`").map(|p| Spanned::new(RawFinish::Pose(p), span))
    }

    fn samples(&mut self, node: &Node) -> Vec<Spanned<RawSample>> {
        let Some(list) = node.as_sequence() else {
            self.error(
                self.span(node),
                K::WrongType {
                    key: "samples".into(),
                    expected: "a list of samples",
                    found: node_kind(node),
                },
            );
            return Vec::new();
        };
        list.iter()
            .filter_map(|item| self.sample(item).map(|s| Spanned::new(s, self.span(item))))
            .collect()
    }

    /// `sequences: [[a, b], { first: [c, d] }]`: each a list of labels, or `first:` and one.
    fn sequences(&mut self, node: &Node) -> Vec<Spanned<RawSequence>> {
        let expected = "a list of sequences, each a list of labels or `first: [labels]`";
        let Some(list) = node.as_sequence() else {
            let found = node_kind(node);
            self.error(self.span(node), K::WrongType { key: "sequences".into(), expected, found });
            return Vec::new();
        };
        let mut out = Vec::new();
        for item in list.iter() {
            let (first, labels_node) = match item.as_mapping() {
                Some(_) => {
                    let entries = self.entries(item, "a sequence", &["first"]).unwrap_or_default();
                    match entries.first() {
                        Some((_, labels)) => (true, *labels),
                        None => continue,
                    }
                }
                None => (false, item),
            };
            let Some(labels) = labels_node.as_sequence() else {
                let found = node_kind(labels_node);
                let key = "a sequence".to_string();
                self.error(self.span(labels_node), K::WrongType { key, expected, found });
                continue;
            };
            let labels = labels.iter().filter_map(|l| self.string(l, "label")).collect();
            out.push(Spanned::new(RawSequence { first, labels }, self.span(item)));
        }
        out
    }

    fn sample(&mut self, node: &Node) -> Option<RawSample> {
        let entries = self.entries(node, "a sample", SAMPLE_KEYS)?;
        let get = |k: &str| entries.iter().find(|(key, _)| key.value == k).map(|(_, v)| *v);
        let span = self.span(node);
        let label = get("label").and_then(|n| self.string(n, "label"));
        let planner = get("planner").and_then(|n| self.string(n, "planner"));
        let target = match (get("row"), get("rows"), get("lat"), get("lon")) {
            (Some(row), None, None, None) => {
                let row = self.integer(row, "row");
                let y_m = self.required_number(get("y_m"), span, "y_m");
                RawTarget::Row { row: row?, y_m: y_m? }
            }
            (None, Some(rows), None, None) => {
                let range = self.range(rows);
                let y_m = self.required_number(get("y_m"), span, "y_m");
                let (first, last, span) = range?;
                RawTarget::Rows { first, last, span, y_m: y_m? }
            }
            (None, None, Some(lat), Some(lon)) => {
                if let Some((k, _)) = entries.iter().find(|(k, _)| k.value == "y_m") {
                    self.error(
                        k.span,
                        K::UnknownKey {
                            key: "y_m".into(),
                            context: "a GPS sample",
                            suggestion: None,
                            allowed: &["lat", "lon", "label", "planner"],
                        },
                    );
                }
                RawTarget::Gps { lat: self.number(lat, "lat")?, lon: self.number(lon, "lon")? }
            }
            (None, None, Some(_), None) | (None, None, None, Some(_)) => {
                let key = if get("lat").is_some() { "lon" } else { "lat" };
                let example = "{ lat: 42.02031, lon: -93.77412 }";
                self.error(span, K::MissingKey { key, context: "a GPS sample", example });
                return None;
            }
            (row, rows, lat, lon) if [row, rows, lat.or(lon)].iter().flatten().count() > 1 => {
                let given: Vec<&'static str> = [
                    ("`row`", row.is_some()),
                    ("`rows`", rows.is_some()),
                    ("`lat` and `lon`", lat.is_some() || lon.is_some()),
                ]
                .into_iter()
                .filter_map(|(k, g)| g.then_some(k))
                .collect();
                self.error(span, K::SampleTwoWays { first: given[0], second: given[1] });
                return None;
            }
            _ => {
                self.error(span, K::MissingKey {
                    key: "row",
                    context: "a sample",
                    example: "{ row: 12, y_m: 45.2 }, { rows: \"40..44\", y_m: 100.0 } or { lat: 42.02031, lon: -93.77412 }",
                });
                return None;
            }
        };
        Some(RawSample { target, label, planner })
    }

    fn required_number(
        &mut self,
        node: Option<&Node>,
        span: Span,
        key: &'static str,
    ) -> Option<Spanned<f64>> {
        match node {
            Some(n) => self.number(n, key),
            None => {
                self.error(
                    span,
                    K::MissingKey { key, context: "a sample", example: "{ row: 12, y_m: 45.2 }" },
                );
                None
            }
        }
    }

    /// `"40..44"`.
    fn range(&mut self, node: &Node) -> Option<(Spanned<i64>, Spanned<i64>, Span)> {
        let span = self.span(node);
        let text = self.scalar(node, "rows", "a range like \"40..44\"")?;
        let parsed = text
            .split_once("..")
            .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)));
        match parsed {
            Some((a, b)) => Some((Spanned::new(a, span), Spanned::new(b, span), span)),
            None => {
                self.error(
                    span,
                    K::WrongType {
                        key: "rows".into(),
                        expected: "a range like \"40..44\"",
                        found: text.to_string(),
                    },
                );
                None
            }
        }
    }
}

/// The offset of a `---` line that starts a second document (marked-yaml reads only the
/// first and would drop the rest without a word). A `---` before any content starts the
/// first document; one with nothing but comments after it is harmless.
fn second_document(text: &str) -> Option<usize> {
    let mut offset = 0;
    let mut content = false;
    let mut marker = None;
    for line in text.split_inclusive('\n') {
        let is_marker =
            line.starts_with("---") && line[3..].chars().next().is_none_or(char::is_whitespace);
        let blank = line.trim().is_empty() || line.trim_start().starts_with('#');
        if is_marker {
            if content && marker.is_none() {
                marker = Some(offset);
            }
            content = true;
        } else if !blank {
            if marker.is_some() {
                return marker;
            }
            content = true;
        }
        offset += line.len();
    }
    None
}

fn node_kind(node: &Node) -> String {
    match node {
        // `samples: null`, `samples: ~` and `samples:` give nothing; saying "not ``" hid that.
        Node::Scalar(s) if matches!(s.as_str().trim(), "" | "null" | "~") => String::new(),
        Node::Scalar(s) => s.as_str().to_string(),
        Node::Mapping(_) => "a mapping".into(),
        Node::Sequence(_) => "a list".into(),
    }
}
