//! The raw form of a mission: what a YAML or DSL file says, every value with its span, nothing
//! checked against a field yet. Both syntaxes lower into this one form, so the analyzer (and
//! every diagnostic it makes) is shared.

use super::source::{Span, Spanned};

/// Which syntax a mission was written in; diagnostics word their help in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    Yaml,
    Dsl,
}

/// A mission as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMission {
    pub syntax: Syntax,
    pub name: Option<Spanned<String>>,
    pub field: Option<Spanned<String>>,
    pub planner: Option<Spanned<String>>,
    pub robot: Vec<(RobotKey, Spanned<f64>)>,
    pub start: Option<Spanned<RawPose>>,
    pub order: Option<Spanned<String>>,
    /// `time` or `length`.
    pub cost: Option<Spanned<String>>,
    pub on_unreachable: Option<Spanned<String>>,
    /// `on sample failure retry 2 then abort`: how often a failed sample is tried again, and
    /// what follows the last failure.
    pub on_sample_failure: Option<Spanned<RawSampleFailure>>,
    pub finish: Option<Spanned<RawFinish>>,
    pub samples: Vec<Spanned<RawSample>>,
    /// Samples to take in a given order, by their labels.
    pub sequences: Vec<Spanned<RawSequence>>,
    /// The most time or distance the mission may take.
    pub budget: Option<Spanned<RawBudget>>,
    /// `tour seed 7, rounds 500`: the settings as written.
    pub tour: Vec<(TourKey, Spanned<i64>)>,
    /// Parts that were written but could not be read (already reported): the analyzer does
    /// not call them missing.
    pub unreadable: Vec<Part>,
}

/// A one-off part of a mission, for [`RawMission::unreadable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Name,
    Start,
    Finish,
}

impl RawMission {
    pub fn empty(syntax: Syntax) -> RawMission {
        RawMission {
            syntax,
            name: None,
            field: None,
            planner: None,
            robot: Vec::new(),
            start: None,
            order: None,
            cost: None,
            on_unreachable: None,
            on_sample_failure: None,
            finish: None,
            samples: Vec::new(),
            sequences: Vec::new(),
            budget: None,
            tour: Vec::new(),
            unreadable: Vec::new(),
        }
    }
}

/// A sample-failure policy as written; a part left out takes the default (YAML only: the
/// mission language always says how often to retry).
#[derive(Debug, Clone, PartialEq)]
pub struct RawSampleFailure {
    pub retry: Option<Spanned<i64>>,
    pub then: Option<Spanned<String>>,
}

/// A robot-profile setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotKey {
    SpeedMps,
    ReverseSpeedMps,
    TurnS,
    DwellS,
    TrackM,
    WheelWidthM,
    ClearanceM,
    LengthM,
    ArmReachM,
    AccelMps2,
    YawRateDps,
    HeadlandMarginM,
}

impl RobotKey {
    pub const ALL: [RobotKey; 12] = [
        RobotKey::SpeedMps,
        RobotKey::ReverseSpeedMps,
        RobotKey::TurnS,
        RobotKey::DwellS,
        RobotKey::TrackM,
        RobotKey::WheelWidthM,
        RobotKey::ClearanceM,
        RobotKey::LengthM,
        RobotKey::ArmReachM,
        RobotKey::AccelMps2,
        RobotKey::YawRateDps,
        RobotKey::HeadlandMarginM,
    ];

    /// The YAML key.
    pub fn yaml_key(self) -> &'static str {
        match self {
            RobotKey::SpeedMps => "speed_mps",
            RobotKey::ReverseSpeedMps => "reverse_speed_mps",
            RobotKey::TurnS => "turn_s",
            RobotKey::DwellS => "dwell_s",
            RobotKey::TrackM => "track_m",
            RobotKey::WheelWidthM => "wheel_width_m",
            RobotKey::ClearanceM => "clearance_m",
            RobotKey::LengthM => "length_m",
            RobotKey::ArmReachM => "arm_reach_m",
            RobotKey::AccelMps2 => "accel_mps2",
            RobotKey::YawRateDps => "yaw_rate_dps",
            RobotKey::HeadlandMarginM => "headland_margin_m",
        }
    }

    /// The values an Amiga-class field robot can have for this setting, and why: a typo
    /// such as `track_m: 1e12` or `speed_mps: 1e-300` is an error here, not a planner that
    /// runs for minutes or an estimate of billions of hours.
    pub fn range(self) -> (std::ops::RangeInclusive<f64>, &'static str) {
        match self {
            RobotKey::SpeedMps | RobotKey::ReverseSpeedMps => {
                (0.05..=5.0, "a field robot drives at 0.05 to 5 m/s")
            }
            RobotKey::TurnS => (0.5..=600.0, "a row switch's turning takes 0.5 s to 10 min"),
            RobotKey::DwellS => (0.1..=3600.0, "a sample takes 0.1 s to an hour"),
            RobotKey::TrackM => (0.3..=5.0, "a field robot's track is 0.3 to 5 m"),
            RobotKey::WheelWidthM => (0.02..=1.0, "a wheel is 2 cm to 1 m wide"),
            RobotKey::ClearanceM => (0.05..=3.0, "a field robot's ground clearance is 5 cm to 3 m"),
            RobotKey::LengthM => (0.3..=6.0, "a field robot is 0.3 to 6 m long"),
            RobotKey::ArmReachM => (0.1..=5.0, "a sampling arm reaches 0.1 to 5 m"),
            RobotKey::AccelMps2 => (0.01..=10.0, "a field robot accelerates at 0.01 to 10 m/s2"),
            RobotKey::YawRateDps => (1.0..=360.0, "a field robot turns at 1 to 360 deg/s"),
            RobotKey::HeadlandMarginM => {
                (0.0..=5.0, "a row switch turns 0 to 5 m clear of the row ends")
            }
        }
    }

    /// The DSL word and unit: `speed 1.0 m/s`.
    pub fn dsl_word(self) -> (&'static str, &'static str) {
        match self {
            RobotKey::SpeedMps => ("speed", "m/s"),
            RobotKey::ReverseSpeedMps => ("reverse", "m/s"),
            RobotKey::TurnS => ("turn", "s"),
            RobotKey::DwellS => ("dwell", "s"),
            RobotKey::TrackM => ("track", "m"),
            RobotKey::WheelWidthM => ("wheel", "m"),
            RobotKey::ClearanceM => ("clearance", "m"),
            RobotKey::LengthM => ("length", "m"),
            RobotKey::ArmReachM => ("reach", "m"),
            RobotKey::AccelMps2 => ("accel", "m/s2"),
            RobotKey::YawRateDps => ("yaw-rate", "deg/s"),
            RobotKey::HeadlandMarginM => ("margin", "m"),
        }
    }
}

/// A pose as written: on the lane graph, or by GPS with a compass heading.
#[derive(Debug, Clone, PartialEq)]
pub enum RawPose {
    Lane { lane: Spanned<i64>, y_m: Spanned<f64>, heading: Spanned<String> },
    Gps { lat: Spanned<f64>, lon: Spanned<f64>, heading_deg: Spanned<f64> },
}

/// Where the mission ends.
#[derive(Debug, Clone, PartialEq)]
pub enum RawFinish {
    Stay,
    Start,
    Pose(RawPose),
}

/// One sample line: a row, a range of rows, or a GPS point, with options.
#[derive(Debug, Clone, PartialEq)]
pub struct RawSample {
    pub target: RawTarget,
    pub label: Option<Spanned<String>>,
    pub planner: Option<Spanned<String>>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum RawTarget {
    Row {
        row: Spanned<i64>,
        y_m: Spanned<f64>,
    },
    /// `rows: "40..44"`: every row from `first` to `last`, both included.
    Rows {
        first: Spanned<i64>,
        last: Spanned<i64>,
        span: Span,
        y_m: Spanned<f64>,
    },
    Gps {
        lat: Spanned<f64>,
        lon: Spanned<f64>,
    },
}

/// `sequence [first] "a", "b"`: the samples labelled so, taken in this order; with `first`,
/// before every other sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RawSequence {
    pub first: bool,
    pub labels: Vec<Spanned<String>>,
}

/// `budget 45 min`: an amount and the unit it was written in.
#[derive(Debug, Clone, PartialEq)]
pub struct RawBudget {
    pub amount: Spanned<f64>,
    pub unit: BudgetUnit,
}

/// The units a budget is written in: time, or metres for a distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetUnit {
    Hours,
    Minutes,
    Seconds,
    Metres,
}

impl BudgetUnit {
    /// The mission language's word for it.
    pub fn word(self) -> &'static str {
        match self {
            BudgetUnit::Hours => "h",
            BudgetUnit::Minutes => "min",
            BudgetUnit::Seconds => "s",
            BudgetUnit::Metres => "m",
        }
    }

    /// Seconds (or metres) in one of it.
    pub fn scale(self) -> f64 {
        match self {
            BudgetUnit::Hours => 3600.0,
            BudgetUnit::Minutes => 60.0,
            BudgetUnit::Seconds | BudgetUnit::Metres => 1.0,
        }
    }
}

/// A setting of the tour's search (`order fastest` above 12 samples).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TourKey {
    Seed,
    Rounds,
}

impl TourKey {
    pub const ALL: [TourKey; 2] = [TourKey::Seed, TourKey::Rounds];

    /// The word in both syntaxes: `seed`, `rounds`.
    pub fn word(self) -> &'static str {
        match self {
            TourKey::Seed => "seed",
            TourKey::Rounds => "rounds",
        }
    }
}
