//! Missions: what operators write. A mission names a field, a planner, a robot profile, a
//! start pose, the samples, the visiting order and what happens to unreachable samples.
//!
//! The pipeline, one file each: [`source`] (text and spans) -> [`yaml`] or [`dsl`] (syntax
//! into the shared [`raw`] form, every value spanned) -> [`analyze`] (raw form checked
//! against the field into a [`Mission`]) -> `program` (the interpreter, elsewhere). Every
//! problem is a [`MissionError`]: a span plus a kind; all independent problems of a file are
//! reported in one run.
//!
//! Architecture invariant: `mission` knows planners only by name ([`PlannerKind`]) and by
//! the tour's settings and size limit ([`TourOptions`], `tour::MOST_SAMPLES`), and the field
//! only through [`Field`]; it never plans.

mod analyze;
pub mod dsl;
mod mission_error;
pub mod raw;
pub mod source;
pub mod yaml;

use std::path::Path;

use crate::field::Field;
use crate::input::ReadError;
use crate::planner::tour::TourOptions;
use crate::planner::{Cost, LanePose, PlannerKind};
use crate::robot::Robot;

pub use crate::suggest::did_you_mean;
pub use analyze::{SourceMap, analyze};
pub use mission_error::{MissionError, MissionErrorKind, Severity, render};
pub use raw::{Part, RawMission, Syntax};
pub use source::{Source, Span, Spanned};

/// A checked mission: every reference resolved, every value in range.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    pub name: String,
    /// The field as the mission names it.
    pub field_name: String,
    pub field: Field,
    pub planner: PlannerKind,
    pub robot: Robot,
    pub start: LanePose,
    pub order: Order,
    /// What the planners' plans are best in: time unless the mission says `cost length`.
    pub cost: Cost,
    pub on_unreachable: OnUnreachable,
    /// What a sample that fails (a stop out of tolerance, an arm command that fails) gets.
    pub on_sample_failure: OnSampleFailure,
    pub finish: Finish,
    pub samples: Vec<Sample>,
    /// Samples taken in a given order (a bag order); each sample is in one at most.
    pub sequences: Vec<Sequence>,
    /// The most time or distance the mission may take.
    pub budget: Option<Budget>,
    /// How `order fastest` searches above 12 samples (seed and rounds).
    pub tour: TourOptions,
}

impl Mission {
    /// Where the robot ends the mission, if it goes anywhere after the last sample.
    pub fn finish_pose(&self) -> Option<LanePose> {
        match self.finish {
            Finish::Stay => None,
            Finish::Start => Some(self.start),
            Finish::Pose(pose) => Some(pose),
        }
    }
}

/// Samples (indices into [`Mission::samples`]) taken in this order, others maybe between;
/// `first`: before every sample of no `first` sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    pub samples: Vec<usize>,
    pub first: bool,
}

/// A mission's budget: its estimated duration (travel and dwell) or its length at most.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    DurationS(f64),
    LengthM(f64),
}

impl Budget {
    /// The limit: seconds, or metres.
    pub fn limit(self) -> f64 {
        match self {
            Budget::DurationS(s) => s,
            Budget::LengthM(m) => m,
        }
    }
}

/// One sampling point, after ranges are expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub row: u32,
    pub y_m: f64,
    pub label: Option<String>,
    /// This sample's own planner, if it names one.
    pub planner: Option<PlannerKind>,
    /// Where the mission gave it by GPS, and how far it was snapped onto its row.
    pub gps: Option<GpsPoint>,
}

/// A sample given by GPS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsPoint {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Distance from the point to the row it was snapped to.
    pub snap_m: f64,
}

/// The order samples are visited in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    AsListed,
    /// Greedy: always the sample with the cheapest plan from where the robot is.
    Nearest,
    /// The tour: the order and the sides that make the whole mission cheapest in its cost
    /// (exact up to 12 samples, a deterministic local search above).
    Fastest,
}

/// What happens to a sample the planner cannot reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnUnreachable {
    Skip,
    Abort,
}

/// A sample that fails at its stop (the robot stands out of tolerance, or the arm command
/// fails or times out) is tried `retries` more times, then `then` follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OnSampleFailure {
    pub retries: u8,
    pub then: AfterRetries,
}

impl OnSampleFailure {
    /// What a mission that says nothing gets: one retry, then the next sample.
    pub const DEFAULT: OnSampleFailure = OnSampleFailure { retries: 1, then: AfterRetries::Skip };
    /// The most retries a mission may ask for: each may cost an arm cycle and a re-approach.
    pub const MOST_RETRIES: u8 = 10;
}

/// What follows a sample's last failed attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AfterRetries {
    /// The sample is recorded as failed and the robot goes on to the next.
    Skip,
    /// The sample is recorded as failed and the mission ends there.
    Abort,
}

/// Where the robot goes after the last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Finish {
    Stay,
    Start,
    Pose(LanePose),
}

/// The syntax of a mission file, from its extension: `.yaml`/`.yml` are YAML, anything else
/// is the mission language.
pub fn syntax_of(path: &Path) -> Syntax {
    match path.extension().and_then(|e| e.to_str()) {
        Some("yaml" | "yml") => Syntax::Yaml,
        _ => Syntax::Dsl,
    }
}

/// Parses a mission's text into the raw form, in the syntax its file name says; `None` when
/// the text cannot be read as that syntax at all.
pub fn parse(source: &Source) -> (Option<RawMission>, Vec<MissionError>) {
    match syntax_of(&source.path) {
        Syntax::Yaml => yaml::read(source),
        Syntax::Dsl => {
            let (file, mut errors) = dsl::parse(source);
            let (raw, more) = dsl::lower(&file);
            errors.extend(more);
            (Some(raw), errors)
        }
    }
}

/// A mission file read and checked: the mission when it has no errors, and every diagnostic.
#[derive(Debug, Clone)]
pub struct Checked {
    pub source: Source,
    pub mission: Option<Mission>,
    pub map: SourceMap,
    pub diagnostics: Vec<MissionError>,
}

/// Reads, parses and checks a mission file.
pub fn check_file(path: &Path) -> Checked {
    let kind = match Source::read(path) {
        Ok(source) => return check(source),
        Err(ReadError::TooLarge { limit_bytes }) => MissionErrorKind::TooLarge { limit_bytes },
        Err(ReadError::Io(e)) => MissionErrorKind::Io { message: e.to_string() },
    };
    Checked {
        source: Source::new(path, ""),
        mission: None,
        map: SourceMap::default(),
        diagnostics: vec![MissionError::new(Span::default(), kind)],
    }
}

/// Parses and checks a mission's text.
pub fn check(source: Source) -> Checked {
    // A BOM and CR-only line endings read as an editor shows them; only such a text is
    // rebuilt (with its line index), the usual one is taken as it is.
    let source = if crate::field::limits::needs_normalizing(&source.text) {
        let text = crate::field::limits::normalize(source.text);
        Source::new(source.path, text)
    } else {
        source
    };
    let (raw, mut diagnostics) = parse(&source);
    let (mission, map) = match raw {
        Some(raw) => {
            let (mission, map, more) = analyze(&raw, &source);
            diagnostics.extend(more);
            (mission, map)
        }
        None => (None, SourceMap::default()),
    };
    let mission = mission.filter(|_| diagnostics.iter().all(|d| d.severity() == Severity::Warning));
    // A mission that is otherwise sound but samples nothing only drives to its finish.
    if mission.as_ref().is_some_and(|m| m.samples.is_empty()) {
        diagnostics.push(MissionError::new(map.mission, MissionErrorKind::NoSamples));
    }
    diagnostics.sort_by_key(|d| d.span.offset);
    Checked { source, mission, map, diagnostics }
}
