//! Mission diagnostics: a span plus a kind, as casey/just does it. Errors stop a mission from
//! compiling; warnings (skipped samples) do not. Each renders with miette, with the file,
//! line and column, the source line, an underline and, where we can, help.

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, SourceSpan};

use crate::snippet::Snippet;

use super::source::{Source, Span};

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Warning,
    Error,
}

/// One problem in a mission file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{kind}")]
pub struct MissionError {
    pub span: Span,
    pub kind: MissionErrorKind,
}

impl MissionError {
    pub fn new(span: Span, kind: MissionErrorKind) -> MissionError {
        MissionError { span, kind }
    }

    pub fn severity(&self) -> Severity {
        if self.kind.is_warning() { Severity::Warning } else { Severity::Error }
    }
}

/// What is wrong, in words a person reads; never a grammar rule's name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionErrorKind {
    #[error("cannot read the mission: {message}")]
    Io { message: String },
    #[error("the mission file is larger than {}, the most furrow reads", crate::input::size(*limit_bytes))]
    TooLarge { limit_bytes: u64 },
    #[error("this is not valid YAML: {message}")]
    Yaml { message: String },
    #[error("expected {expected}")]
    Syntax { expected: String },
    #[error("unknown key `{key}` in {context}")]
    UnknownKey {
        key: String,
        context: &'static str,
        suggestion: Option<&'static str>,
        allowed: &'static [&'static str],
    },
    #[error("{context} is missing `{key}`")]
    MissingKey { key: &'static str, context: &'static str, example: &'static str },
    #[error("`{key}` is given twice")]
    DuplicateKey { key: String },
    #[error("`{key}` should be {expected}, {}", not_found(.found))]
    WrongType { key: String, expected: &'static str, found: String },
    #[error("unknown {what} \"{found}\"")]
    UnknownChoice {
        what: &'static str,
        found: String,
        suggestion: Option<&'static str>,
        choices: &'static [&'static str],
    },
    #[error("the `{planner}` planner cannot plan on field {field}: {why}")]
    PlannerUnfit { planner: &'static str, field: String, why: String },
    #[error("the mission does not say {what}")]
    Missing { what: &'static str, example: &'static str },
    #[error("{what} is given twice")]
    Repeated { what: &'static str },
    #[error("{key} is {}; it must be between {} and {}: {why}", crate::field::number(.value), .range.start(), .range.end())]
    OutOfRange { key: String, value: f64, range: std::ops::RangeInclusive<f64>, why: &'static str },
    #[error(
        "the wheels ({wheel_width_m} m wide) are wider than the track ({track_m} m): they would overlap"
    )]
    WheelsOverlap { wheel_width_m: f64, track_m: f64 },
    #[error("{what} contains the control character {code}, which furrow will not print")]
    Unprintable { what: String, code: String },
    #[error("the file holds a second YAML document; a mission is one document")]
    SecondDocument,
    #[error(
        "a sample gives both {first} and {second}; it is either a row and y_m, a range of rows, or a GPS point"
    )]
    SampleTwoWays { first: &'static str, second: &'static str },
    #[error("no field file \"{name}\" was found")]
    FieldNotFound { name: String, searched: Vec<String>, suggestion: Option<&'static str> },
    #[error("the field file {path} is broken{}: {message}", .line.map(|l| format!(" at line {l}")).unwrap_or_default())]
    FieldInvalid { path: String, line: Option<usize>, message: String, help: Option<String> },
    /// A warning: a field value that looks like the wrong unit.
    #[error("field {field}: {message}")]
    FieldUnits { field: String, message: String },
    #[error("lane {lane} does not exist in field {field}")]
    NoSuchLane { lane: String, field: String, first: u32, last: u32 },
    #[error("row {row} does not exist in field {field}")]
    NoSuchRow { row: String, field: String, rows: u32 },
    #[error("y {} m is outside the rows of field {field}, which run from 0 to {} m", mm(.y_m), mm(.length_m))]
    OutsideRows { y_m: f64, field: String, length_m: f64 },
    #[error("the {what} is inside the blocked segment {from_y_m}..{to_y_m} m of lane {lane}")]
    InBlock { what: &'static str, lane: u32, from_y_m: f64, to_y_m: f64 },
    #[error("row {row} at {} m cannot be sampled: {why}", mm(.y_m))]
    SampleUnreachable { row: u32, y_m: f64, why: String },
    #[error("row {row} at {} m is sampled twice", mm(.y_m))]
    DuplicateSample { row: u32, y_m: f64, first_line: usize },
    #[error("the range {first}..{last} has no rows")]
    EmptyRange { first: i64, last: i64 },
    #[error("GPS positions need a geo-referenced field, and field {field} has none")]
    NoGeoReference { field: String },
    #[error("{what} is {value}, which is not a {kind}")]
    BadCoordinate { what: &'static str, value: f64, kind: &'static str },
    #[error("the {what} is {}{distance_m:.2} m from {nearest}, the nearest", outside(.outside_m))]
    GpsFar {
        what: &'static str,
        distance_m: f64,
        nearest: String,
        outside_m: f64,
        /// Where a flipped sign or swapped axes would put the point on the field, in words.
        flipped: Option<String>,
    },
    /// A warning: a GPS sample was moved onto its row.
    #[error("this GPS point is {distance_m:.2} m from row {row}; it is snapped onto the row")]
    GpsSnapped { row: u32, distance_m: f64 },
    #[error("heading {} deg runs across the rows (they run at {} deg)", mm(.heading_deg), mm(.azimuth_deg))]
    HeadingAcross { heading_deg: f64, azimuth_deg: f64 },
    #[error("{message}")]
    Geo { message: String },
    /// A warning: the sample is skipped (`on_unreachable: skip`).
    #[error("sample {index} (row {row} at {y_m} m) is skipped: {why}")]
    Skipped { index: usize, row: u32, y_m: f64, why: String },
    /// The mission aborts at this sample (`on_unreachable: abort`).
    #[error("the mission aborts at sample {index} (row {row} at {y_m} m): {why}")]
    Aborts { index: usize, row: u32, y_m: f64, why: String },
    #[error("no sample is labelled \"{label}\"")]
    UnknownLabel { label: String, suggestion: Option<String> },
    #[error("{count} samples are labelled \"{label}\"; a sequence names one sample")]
    AmbiguousLabel { label: String, count: usize },
    #[error("the sample \"{label}\" is already in the sequence on line {first_line}")]
    SequencedTwice { label: String, first_line: usize },
    #[error("`order as listed` takes \"{earlier}\" before \"{label}\", against this sequence")]
    AgainstListing { label: String, earlier: String },
    #[error("`order fastest` orders at most {most} samples, and the mission has {samples}")]
    TourTooLarge { samples: usize, most: usize },
    #[error("{what} is {value}; {limit}")]
    Limit { what: &'static str, value: String, limit: &'static str, help: &'static str },
    /// A warning: the tour's settings without a tour.
    #[error("the tour settings have no effect: the order is not `fastest`")]
    TourUnused,
    /// A warning: nothing to sample.
    #[error("the mission has no samples")]
    NoSamples,
    #[error("none of the {samples} samples can be reached")]
    NothingReachable { samples: usize },
    #[error(
        "the mission takes {needed}, over its budget of {budget}: {fit} of {samples} samples fit"
    )]
    OverBudget { needed: String, budget: String, fit: usize, samples: usize, leave_out: String },
    /// A warning: the budget holds, but by less than the estimate's own tolerance.
    #[error(
        "the mission takes {needed}, within {margin} of its budget of {budget}: the estimate is good to about 3%"
    )]
    NearBudget { needed: String, budget: String, margin: String },
    /// A warning: a robot setting an older furrow read, which means nothing now.
    #[error("{key} is ignored: {why}")]
    IgnoredSetting { key: String, why: &'static str, help: &'static str },
}

/// What a wrong value was: `not \`six\``, or that nothing was given (`samples: null`).
fn not_found(found: &str) -> String {
    if found.is_empty() { "but nothing is given".to_string() } else { format!("not `{found}`") }
}

/// A number in a message, to the millimetre (or thousandth): `300`, `45.2`, never
/// `299.99955380351815`.
fn mm(x: &f64) -> String {
    format!("{}", (x * 1000.0).round() / 1000.0 + 0.0)
}

/// How far outside the field a GPS point is, when it is well outside: `1100 m outside the
/// field and `.
fn outside(outside_m: &f64) -> String {
    if *outside_m < 1.0 {
        return String::new();
    }
    format!("{} m outside the field and ", outside_m.round())
}

impl MissionErrorKind {
    pub fn is_warning(&self) -> bool {
        matches!(
            self,
            MissionErrorKind::Skipped { .. }
                | MissionErrorKind::GpsSnapped { .. }
                | MissionErrorKind::NoSamples
                | MissionErrorKind::TourUnused
                | MissionErrorKind::FieldUnits { .. }
                | MissionErrorKind::NearBudget { .. }
                | MissionErrorKind::IgnoredSetting { .. }
        )
    }

    /// The text under the underline.
    fn label(&self) -> &'static str {
        use MissionErrorKind as K;
        match self {
            K::Syntax { .. } | K::Yaml { .. } => "here",
            K::UnknownKey { .. } => "unknown key",
            K::MissingKey { .. } | K::Missing { .. } => "in here",
            K::DuplicateKey { .. } | K::Repeated { .. } => "again here",
            K::WrongType { .. }
            | K::OutOfRange { .. }
            | K::WheelsOverlap { .. }
            | K::Unprintable { .. }
            | K::BadCoordinate { .. } => "this value",
            K::SecondDocument => "second document",
            K::SampleTwoWays { .. } => "this sample",
            K::UnknownChoice { .. } => "not known",
            K::PlannerUnfit { .. } => "this planner",
            K::FieldNotFound { .. }
            | K::FieldInvalid { .. }
            | K::FieldUnits { .. }
            | K::NoGeoReference { .. } => "this field",
            K::NoSuchLane { .. } => "no such lane",
            K::NoSuchRow { .. } => "no such row",
            K::OutsideRows { .. } => "outside the rows",
            K::InBlock { .. } => "blocked",
            K::SampleUnreachable { .. } | K::Skipped { .. } | K::Aborts { .. } => "this sample",
            K::GpsFar { .. } | K::GpsSnapped { .. } | K::Geo { .. } => "this point",
            K::HeadingAcross { .. } => "this heading",
            K::DuplicateSample { .. } => "sampled again",
            K::EmptyRange { .. } => "empty range",
            K::UnknownLabel { .. } | K::AmbiguousLabel { .. } | K::SequencedTwice { .. } => {
                "this label"
            }
            K::AgainstListing { .. } => "this sequence",
            K::TourTooLarge { .. } => "this order",
            K::TourUnused => "these settings",
            K::Limit { .. } => "this value",
            K::NoSamples | K::NothingReachable { .. } => "this mission",
            K::OverBudget { .. } | K::NearBudget { .. } => "this budget",
            K::IgnoredSetting { .. } => "ignored",
            K::Io { .. } | K::TooLarge { .. } => "",
        }
    }

    /// How to fix it, where we can say.
    pub fn help(&self) -> Option<String> {
        use MissionErrorKind as K;
        Some(match self {
            K::UnknownKey { suggestion: Some(s), allowed, .. } => {
                format!("did you mean `{s}`? allowed here: {}", allowed.join(", "))
            }
            K::UnknownKey { allowed, .. } => format!("allowed here: {}", allowed.join(", ")),
            K::MissingKey { example, .. } | K::Missing { example, .. } => {
                format!("add it, for example: {example}")
            }
            K::UnknownChoice { suggestion: Some(s), choices, .. } => {
                format!("did you mean \"{s}\"? choose one of: {}", choices.join(", "))
            }
            K::UnknownChoice { choices, .. } => format!("choose one of: {}", choices.join(", ")),
            K::PlannerUnfit { .. } => "`astar` plans on every field".to_string(),
            K::OutOfRange { .. } => {
                "check the number and its unit; leave the setting out for the Amiga's default".to_string()
            }
            K::WheelsOverlap { .. } => "the track is measured between the wheels' centres".to_string(),
            K::Unprintable { code, .. } => format!(
                "remove the {code}: names and labels are printed on terminals and written into mission files"
            ),
            K::SecondDocument => {
                "remove the `---` line and what follows, or put the second mission in its own file".to_string()
            }
            K::SampleTwoWays { .. } => {
                "split it into two samples, or keep one of the two".to_string()
            }
            K::FieldNotFound { searched, suggestion: Some(s), .. } => {
                format!("did you mean \"{s}\"? looked for {}", searched.join(", "))
            }
            K::FieldNotFound { searched, .. } => format!("looked for {}", searched.join(", ")),
            K::FieldInvalid { help, .. } => return help.clone(),
            K::FieldUnits { .. } => {
                "field files are in metres (`_m`); if the value is right (an orchard, a bed), the warning can stay".to_string()
            }
            K::NoSuchLane { first, last, .. } => {
                format!("its lanes are {first}..={last}; lane j runs between rows j and j+1")
            }
            K::NoSuchRow { rows, .. } => format!("its rows are 1..={rows}"),
            K::InBlock { .. } => "move it to either end of the blocked segment".to_string(),
            K::DuplicateSample { first_line, .. } => {
                format!("the first is on line {first_line}; remove one of them")
            }
            K::EmptyRange { .. } => "write the lower row first, e.g. 40..44".to_string(),
            K::TooLarge { .. } => "split the mission into several smaller files".to_string(),
            K::GpsFar { flipped: Some(flipped), .. } => format!(
                "with {flipped} the point is on the field: is a sign or a hemisphere (N/S, E/W) flipped?"
            ),
            K::GpsFar { .. } => {
                "check the coordinates (and the field's origin and row_azimuth_deg), or give the sample as a row and y".to_string()
            }
            K::GpsSnapped { .. } => "check the point, or give the sample as a row and y".to_string(),
            K::HeadingAcross { .. } => "give a heading along the rows, up or down them".to_string(),
            K::NoGeoReference { .. } => {
                "give samples as a row and y, or add crs, origin and row_azimuth_deg to the field"
                    .to_string()
            }
            K::SampleUnreachable { .. } => {
                "move the sample out of the blocked stretch, or clear a lane beside it in the field file"
                    .to_string()
            }
            K::Skipped { .. } | K::Aborts { .. } => {
                "`astar` plans around blocks and through alleys: `using astar` on this sample".to_string()
            }
            K::UnknownLabel { suggestion: Some(s), .. } => {
                format!("did you mean \"{s}\"? a sequence names samples by their labels (`as \"plot-101\"`)")
            }
            K::UnknownLabel { .. } => {
                "a sequence names samples by their labels: give the sample one (`as \"plot-101\"`)".to_string()
            }
            K::AmbiguousLabel { .. } => {
                "give each sample its own label (a `rows` range gives its label to every row)".to_string()
            }
            K::SequencedTwice { .. } => "name each sample in one sequence at most".to_string(),
            K::AgainstListing { .. } => {
                "list the samples in the sequence's order, or let furrow order them: `order fastest`".to_string()
            }
            K::TourTooLarge { .. } => {
                "split the mission into missions of fewer samples, or use `order nearest`".to_string()
            }
            K::Limit { help, .. } => help.to_string(),
            K::TourUnused => "add `order fastest`, or remove the tour settings".to_string(),
            K::NoSamples => "add samples: `sample row 12 at 45.2 m`".to_string(),
            K::NothingReachable { .. } => {
                "check the samples against the field's blocks and obstacles (`furrow plan` says why for each)".to_string()
            }
            K::OverBudget { leave_out, .. } => {
                format!("raise the budget, or leave out {leave_out}")
            }
            K::NearBudget { .. } => {
                "raise the budget by a few percent, or leave a sample out".to_string()
            }
            K::IgnoredSetting { help, .. } => help.to_string(),
            _ => return None,
        })
    }
}

/// A [`MissionError`] with the window of its file around it, for miette to draw.
#[derive(Debug)]
struct Located<'a> {
    error: &'a MissionError,
    source: Snippet,
    /// The error's span in the window.
    span: SourceSpan,
}

impl std::fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for Located<'_> {}

impl Diagnostic for Located<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.error.severity() {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
        self.error.kind.help().map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let label = self.error.kind.label();
        let label = (!label.is_empty()).then(|| label.to_string());
        Some(Box::new(std::iter::once(LabeledSpan::new_with_span(label, self.span))))
    }
}

/// Renders diagnostics of one file as miette draws them; `color` picks the theme, `width`
/// wraps lines (`None`: no wrapping). Each is drawn from a [`Snippet`] of the file around it,
/// so many diagnostics cost what they show, and a place past column 65,535 draws too.
pub fn render(
    source: &Source,
    errors: &[MissionError],
    color: bool,
    width: Option<usize>,
) -> String {
    let theme = if color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
    let mut handler = GraphicalReportHandler::new_themed(theme);
    handler = match width {
        Some(w) => handler.with_width(w),
        None => handler.with_width(usize::MAX / 4).with_wrap_lines(false),
    };
    let mut out = String::new();
    for error in errors {
        let (snippet, span) =
            Snippet::new(source.name(), &source.text, source.index(), error.span.into());
        let located = Located { error, source: snippet.with_language("yaml"), span };
        let _ = handler.render_report(&mut out, &located);
    }
    out
}
