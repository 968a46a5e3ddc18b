//! The analyzer: a raw mission checked against its field into a [`Mission`].
//!
//! Every check runs even after an earlier one failed, as long as it has what it needs, so
//! one run reports every independent problem of a file.

mod gps;
mod order;
mod policy;
mod resolve;

use std::collections::HashMap;
use std::path::PathBuf;

use super::mission_error::{MissionError, MissionErrorKind as K};
use super::raw::{Part, RawFinish, RawMission, RawPose, RawTarget, RobotKey, Syntax};
use super::source::{Source, Span, Spanned};
use super::{Finish, GpsPoint, Mission, Order, Sample, did_you_mean};
use crate::field::{Field, Geo, GeoError};
use crate::planner::{Cost, Destination, Goal, Heading, LanePose, PlanError, PlannerKind};
use crate::robot::Robot;

use gps::outside_m;
pub use resolve::resolve_field;

/// Where each part of a checked mission was written, for later diagnostics (the
/// interpreter's skipped samples) without putting spans into [`Mission`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceMap {
    /// The span of each sample of [`Mission::samples`] (a range's samples share one).
    pub samples: Vec<Span>,
    /// The field file the mission was checked against (none for a shipped field): an input
    /// that no output may replace.
    pub field_file: Option<PathBuf>,
    /// The budget's statement or key, if the mission has one.
    pub budget: Option<Span>,
    /// The mission's name, for what is said of the whole mission.
    pub mission: Span,
}

const PLANNERS: &[&str] = &PlannerKind::NAMES;
const HEADINGS: &[&str] = &["up", "down"];
const ORDERS: &[&str] = &["as-listed", "nearest", "fastest"];
const COSTS: &[&str] = &Cost::NAMES;

/// Why a row switch's turn time is no setting any more, and what to set instead.
const TURN_IGNORED: &str = "furrow times each row switch as the PID manoeuvre drives it, from the robot's `yaw_rate_dps` and `accel_mps2`";
const TURN_HELP: &str = "remove it; for a robot that turns faster or slower, set its yaw rate (`yaw_rate_dps`, `yaw-rate` in a .mission)";

struct Analyzer<'a> {
    source: &'a Source,
    syntax: Syntax,
    errors: Vec<MissionError>,
    /// The field's PROJ transforms, set up on the first GPS position (`None` until then).
    geo: Option<Result<Geo, GeoError>>,
    /// The field file read, if the field came from one.
    field_file: Option<PathBuf>,
}

/// A GPS sample farther than this from its row is snapped with a warning.
pub const GPS_WARN_M: f64 = 0.15;

/// A GPS sample farther than this share of the row spacing from every row is an error: it
/// is not clear which row it means.
pub const GPS_ERROR_SHARE: f64 = 0.4;

/// Checks `raw` (read from `source`) into a mission. The mission is `None` when something it
/// needs is missing; the caller decides what the diagnostics mean.
pub fn analyze(
    raw: &RawMission,
    source: &Source,
) -> (Option<Mission>, SourceMap, Vec<MissionError>) {
    let mut a =
        Analyzer { source, syntax: raw.syntax, errors: Vec::new(), geo: None, field_file: None };
    let mission = a.mission(raw);
    (
        mission.as_ref().map(|(m, _)| m.clone()),
        mission.map(|(_, s)| s).unwrap_or_default(),
        a.errors,
    )
}

impl Analyzer<'_> {
    fn error(&mut self, span: Span, kind: K) {
        self.errors.push(MissionError::new(span, kind));
    }

    /// A whole number as the user wrote it: digits past the range of i64 read saturated
    /// (`99999999999999999999` as 9223372036854775807), so those are echoed from the file.
    fn written(&self, value: &Spanned<i64>) -> String {
        if value.value != i64::MAX && value.value != i64::MIN {
            return value.value.to_string();
        }
        let end = value.span.offset + value.span.len;
        let text = self.source.text.get(value.span.offset..end).unwrap_or_default();
        let text = text.trim().trim_matches(['"', '\'']);
        match text.char_indices().nth(40) {
            Some((cut, _)) => format!("{}...", &text[..cut]),
            None if text.is_empty() => value.value.to_string(),
            None => text.to_string(),
        }
    }

    fn example(&self, yaml: &'static str, dsl: &'static str) -> &'static str {
        match self.syntax {
            Syntax::Yaml => yaml,
            Syntax::Dsl => dsl,
        }
    }

    fn example_list(
        &self,
        yaml: &'static [&'static str],
        dsl: &'static [&'static str],
    ) -> &'static [&'static str] {
        match self.syntax {
            Syntax::Yaml => yaml,
            Syntax::Dsl => dsl,
        }
    }

    fn mission(&mut self, raw: &RawMission) -> Option<(Mission, SourceMap)> {
        let top = Span::new(0, 0);
        let name = raw.name.as_ref().map(|n| n.value.clone());
        if raw.syntax == Syntax::Dsl && raw.name.is_none() && !raw.unreadable.contains(&Part::Name)
        {
            self.error(
                top,
                K::Missing {
                    what: "its name and field",
                    example: "mission \"nitrate-v6\" on field \"iowa-corn\"",
                },
            );
        }
        let field = raw.field.as_ref().and_then(|f| self.field(f));
        let robot = self.robot(&raw.robot);
        let fit = field.as_ref().zip(robot.as_ref());
        let planner = match &raw.planner {
            Some(p) => self.planner(p, fit),
            None => Some(PlannerKind::Astar),
        };
        // The DSL writes `order as listed` where YAML writes `order: as-listed`.
        let orders = self.example_list(ORDERS, &["as listed", "nearest", "fastest"]);
        let order = self.choice(raw.order.as_ref(), "order", orders).map(|o| match o {
            Some("nearest") => Order::Nearest,
            Some("fastest") => Order::Fastest,
            _ => Order::AsListed,
        });
        // A mission is planned for time unless it asks for length.
        let cost = self.choice(raw.cost.as_ref(), "cost", COSTS).map(|c| match c {
            Some("length") => Cost::Length,
            _ => Cost::Time,
        });
        let on_unreachable = self.on_unreachable(raw.on_unreachable.as_ref());
        let on_sample_failure = self.on_sample_failure(raw.on_sample_failure.as_ref());
        let start = match &raw.start {
            Some(start) => field.as_ref().and_then(|f| self.pose(&start.value, f, "start")),
            None if raw.unreadable.contains(&Part::Start) => None,
            None => {
                let example = self.example(
                    "start: { lane: 4, y_m: 0.0, heading: up }",
                    "start at lane 4, 0 m, heading up",
                );
                self.error(top, K::Missing { what: "where the robot starts", example });
                None
            }
        };
        let finish = match &raw.finish {
            None if raw.unreadable.contains(&Part::Finish) => None,
            None => Some(Finish::Stay),
            Some(Spanned { value: RawFinish::Stay, .. }) => Some(Finish::Stay),
            Some(Spanned { value: RawFinish::Start, .. }) => Some(Finish::Start),
            Some(Spanned { value: RawFinish::Pose(p), .. }) => {
                field.as_ref().and_then(|f| self.pose(p, f, "finish")).map(Finish::Pose)
            }
        };
        let (samples, map) = match &field {
            Some(f) => self.samples(raw, f, robot.as_ref()),
            None => {
                // Without a field, still check what does not need one.
                for s in &raw.samples {
                    if let Some(p) = &s.value.planner {
                        self.planner(p, None);
                    }
                }
                (Vec::new(), SourceMap::default())
            }
        };
        let sequences = match &field {
            Some(_) => self.sequences(raw, &samples, order),
            None => Vec::new(),
        };
        let budget = self.budget(&raw.budget);
        let tour = self.tour(raw, order);
        let most = crate::planner::tour::MOST_SAMPLES;
        if let (Some(Order::Fastest), Some(o)) = (order, &raw.order)
            && samples.len() > most
        {
            self.error(o.span, K::TourTooLarge { samples: samples.len(), most });
        }
        let named = raw.name.as_ref().map_or(top, |n| n.span);
        let mission = Mission {
            name: name?,
            field_name: raw.field.as_ref()?.value.clone(),
            field: field?,
            planner: planner?,
            robot: robot?,
            start: start?,
            order: order?,
            cost: cost?,
            on_unreachable: on_unreachable?,
            on_sample_failure: on_sample_failure?,
            finish: finish?,
            samples,
            sequences,
            budget: budget?,
            tour: tour?,
        };
        let budget = raw.budget.as_ref().map(|b| b.span);
        let map = SourceMap { field_file: self.field_file.clone(), budget, mission: named, ..map };
        Some((mission, map))
    }

    fn field(&mut self, name: &Spanned<String>) -> Option<Field> {
        match resolve_field(&name.value, self.source.dir()) {
            Ok((field, file)) => {
                self.field_file = file;
                for message in field.unit_warnings() {
                    let kind = K::FieldUnits { field: field.name().to_string(), message };
                    self.error(name.span, kind);
                }
                Some(field)
            }
            Err(kinds) => {
                for kind in kinds {
                    self.error(name.span, kind);
                }
                None
            }
        }
    }

    /// The planner named at `p`, which must be able to plan on the field for the robot when
    /// both are known.
    fn planner(
        &mut self,
        p: &Spanned<String>,
        fit: Option<(&Field, &Robot)>,
    ) -> Option<PlannerKind> {
        match p.value.parse::<PlannerKind>() {
            Ok(kind) => {
                if let Some((why, field)) = fit.and_then(|(f, r)| Some((kind.unfit(f, r)?, f))) {
                    let field = field.name().to_string();
                    self.error(p.span, K::PlannerUnfit { planner: kind.name(), field, why });
                    return None;
                }
                Some(kind)
            }
            Err(_) => {
                self.error(
                    p.span,
                    K::UnknownChoice {
                        what: "planner",
                        found: p.value.clone(),
                        suggestion: did_you_mean(&p.value, PLANNERS),
                        choices: PLANNERS,
                    },
                );
                None
            }
        }
    }

    /// One of `choices`, or `Some(None)` when not given (the default).
    fn choice(
        &mut self,
        value: Option<&Spanned<String>>,
        what: &'static str,
        choices: &'static [&'static str],
    ) -> Option<Option<&'static str>> {
        let Some(value) = value else { return Some(None) };
        match choices.iter().find(|c| **c == value.value) {
            Some(c) => Some(Some(*c)),
            None => {
                self.error(
                    value.span,
                    K::UnknownChoice {
                        what,
                        found: value.value.clone(),
                        suggestion: did_you_mean(&value.value, choices),
                        choices,
                    },
                );
                None
            }
        }
    }

    /// A robot setting as the mission's syntax writes it: `` `turn_s` ``, `` `turn` (in robot) ``.
    fn key_name(&self, key: RobotKey) -> String {
        match self.syntax {
            Syntax::Yaml => format!("`{}`", key.yaml_key()),
            Syntax::Dsl => format!("`{}` (in {})", key.dsl_word().0, key.dsl_word().1),
        }
    }

    fn robot(&mut self, settings: &[(RobotKey, Spanned<f64>)]) -> Option<Robot> {
        let mut robot = Robot::AMIGA;
        let mut ok = true;
        for (key, value) in settings {
            if *key == RobotKey::TurnS {
                let key = self.key_name(*key);
                let kind = K::IgnoredSetting { key, why: TURN_IGNORED, help: TURN_HELP };
                self.error(value.span, kind);
                continue;
            }
            let (range, why) = key.range();
            if !range.contains(&value.value) {
                let key = self.key_name(*key);
                self.error(value.span, K::OutOfRange { key, value: value.value, range, why });
                ok = false;
                continue;
            }
            let slot = match key {
                RobotKey::TurnS => continue, // warned of above
                RobotKey::SpeedMps => &mut robot.speed_mps,
                RobotKey::ReverseSpeedMps => &mut robot.reverse_speed_mps,
                RobotKey::DwellS => &mut robot.dwell_s,
                RobotKey::TrackM => &mut robot.track_m,
                RobotKey::WheelWidthM => &mut robot.wheel_width_m,
                RobotKey::ClearanceM => &mut robot.clearance_m,
                RobotKey::LengthM => &mut robot.length_m,
                RobotKey::ArmReachM => &mut robot.arm_reach_m,
                RobotKey::AccelMps2 => &mut robot.accel_mps2,
                RobotKey::YawRateDps => &mut robot.yaw_rate_dps,
                RobotKey::HeadlandMarginM => &mut robot.headland_margin_m,
            };
            *slot = value.value;
        }
        if ok && robot.wheel_width_m >= robot.track_m {
            let span =
                settings.iter().find(|(k, _)| *k == RobotKey::WheelWidthM).map(|(_, v)| v.span);
            let span =
                span.or(settings.iter().find(|(k, _)| *k == RobotKey::TrackM).map(|(_, v)| v.span));
            let (wheel_width_m, track_m) = (robot.wheel_width_m, robot.track_m);
            self.error(span.unwrap_or_default(), K::WheelsOverlap { wheel_width_m, track_m });
            ok = false;
        }
        ok.then_some(robot)
    }

    fn lane(&mut self, lane: &Spanned<i64>, field: &Field) -> Option<u32> {
        let found = u32::try_from(lane.value).ok().filter(|l| field.has_lane(*l));
        if found.is_none() {
            let lanes = field.lanes();
            self.error(
                lane.span,
                K::NoSuchLane {
                    lane: self.written(lane),
                    field: field.name().to_string(),
                    first: *lanes.start(),
                    last: *lanes.end(),
                },
            );
        }
        found
    }

    fn row(&mut self, row: &Spanned<i64>, field: &Field) -> Option<u32> {
        let found = u32::try_from(row.value).ok().filter(|r| field.has_row(*r));
        if found.is_none() {
            self.error(
                row.span,
                K::NoSuchRow {
                    row: self.written(row),
                    field: field.name().to_string(),
                    rows: field.rows(),
                },
            );
        }
        found
    }

    fn y_m(&mut self, y_m: &Spanned<f64>, field: &Field) -> Option<f64> {
        let ok = (0.0..=field.row_length_m()).contains(&y_m.value);
        if !ok {
            self.error(
                y_m.span,
                K::OutsideRows {
                    y_m: y_m.value,
                    field: field.name().to_string(),
                    length_m: field.row_length_m(),
                },
            );
        }
        ok.then_some(y_m.value)
    }

    fn pose(&mut self, pose: &RawPose, field: &Field, what: &'static str) -> Option<LanePose> {
        let (pose, span) = match pose {
            RawPose::Lane { lane, y_m, heading } => {
                let lane_no = self.lane(lane, field);
                let checked_y_m = self.y_m(y_m, field);
                let heading = match heading.value.as_str() {
                    "up" => Some(Heading::Up),
                    "down" => Some(Heading::Down),
                    other => {
                        self.error(
                            heading.span,
                            K::UnknownChoice {
                                what: "heading",
                                found: other.to_string(),
                                suggestion: did_you_mean(other, HEADINGS),
                                choices: HEADINGS,
                            },
                        );
                        None
                    }
                };
                (LanePose { lane: lane_no?, y_m: checked_y_m?, heading: heading? }, y_m.span)
            }
            RawPose::Gps { lat, lon, heading_deg } => {
                let (x_m, y_m) = self.field_xy(lat, lon, field)?;
                let spacing_m = field.row_spacing_m();
                let lanes = field.lanes();
                let nearest = ((x_m / spacing_m + 0.5).round().max(0.0) as u32)
                    .clamp(*lanes.start(), *lanes.end());
                let off_m = (x_m - field.lane_x_m(nearest)).abs();
                let span = lat.span.to(lon.span);
                if off_m > spacing_m / 2.0 {
                    let nearest = format!("lane {nearest}");
                    let outside_m = outside_m(field, x_m, y_m);
                    let flipped = self.flipped(lat.value, lon.value, outside_m, field);
                    let kind = K::GpsFar { what, distance_m: off_m, nearest, outside_m, flipped };
                    self.error(span, kind);
                    return None;
                }
                let y_m = self.y_near_rows(y_m, span, field)?;
                let azimuth_deg = field.geo().map_or(0.0, |g| g.row_azimuth_deg);
                let across_deg = (heading_deg.value - azimuth_deg).rem_euclid(360.0);
                let heading = if !(90.0..=270.0).contains(&across_deg) {
                    Heading::Up
                } else if across_deg > 90.0 && across_deg < 270.0 {
                    Heading::Down
                } else {
                    self.error(
                        heading_deg.span,
                        K::HeadingAcross { heading_deg: heading_deg.value, azimuth_deg },
                    );
                    return None;
                };
                (LanePose { lane: nearest, y_m, heading }, span)
            }
        };
        if let Some(b) = field.block_at(pose.lane, pose.y_m) {
            let (from_y_m, to_y_m) = (b.from_y_m, b.to_y_m);
            self.error(span, K::InBlock { what, lane: pose.lane, from_y_m, to_y_m });
            return None;
        }
        Some(pose)
    }

    fn samples(
        &mut self,
        raw: &RawMission,
        field: &Field,
        robot: Option<&Robot>,
    ) -> (Vec<Sample>, SourceMap) {
        let mut samples: Vec<Sample> = Vec::new();
        // The first sample at each (row, y), by index: one look-up per sample, not a scan.
        let mut seen: HashMap<(u32, u64), usize> = HashMap::new();
        let mut map = SourceMap::default();
        for s in &raw.samples {
            let planner = match &s.value.planner {
                Some(p) => match self.planner(p, robot.map(|r| (field, r))) {
                    Some(k) => Some(k),
                    None => continue,
                },
                None => None,
            };
            let label = s.value.label.as_ref().map(|l| l.value.clone());
            let mut gps = None;
            let (rows, y_span) = match &s.value.target {
                RawTarget::Row { row, y_m } => {
                    let row = self.row(row, field);
                    let checked_y_m = self.y_m(y_m, field);
                    let (Some(row), Some(checked_y_m)) = (row, checked_y_m) else { continue };
                    (vec![(row, checked_y_m)], y_m.span)
                }
                RawTarget::Rows { first, last, span, y_m } => {
                    let checked_y_m = self.y_m(y_m, field);
                    if first.value > last.value {
                        self.error(*span, K::EmptyRange { first: first.value, last: last.value });
                        continue;
                    }
                    let (a, b) = (self.row(first, field), self.row(last, field));
                    let (Some(a), Some(b), Some(checked_y_m)) = (a, b, checked_y_m) else {
                        continue;
                    };
                    ((a..=b).map(|r| (r, checked_y_m)).collect(), y_m.span)
                }
                RawTarget::Gps { lat, lon } => {
                    let Some((x_m, y_m)) = self.field_xy(lat, lon, field) else { continue };
                    let span = lat.span.to(lon.span);
                    let spacing_m = field.row_spacing_m();
                    let row =
                        ((x_m / spacing_m).round().max(0.0) as u32 + 1).clamp(1, field.rows());
                    let snap_m = (x_m - field.row_x_m(row)).abs();
                    if snap_m > GPS_ERROR_SHARE * spacing_m {
                        let outside_m = outside_m(field, x_m, y_m);
                        let flipped = self.flipped(lat.value, lon.value, outside_m, field);
                        self.error(
                            span,
                            K::GpsFar {
                                what: "sample",
                                distance_m: snap_m,
                                nearest: format!("row {row}"),
                                outside_m,
                                flipped,
                            },
                        );
                        continue;
                    }
                    let Some(y_m) = self.y_near_rows(y_m, span, field) else { continue };
                    if snap_m > GPS_WARN_M {
                        self.error(span, K::GpsSnapped { row, distance_m: snap_m });
                    }
                    gps = Some(GpsPoint { lat_deg: lat.value, lon_deg: lon.value, snap_m });
                    (vec![(row, y_m)], span)
                }
            };
            for (row, y_m) in rows {
                let dest = Destination::Sample(Goal { row, y_m });
                if let Some(PlanError::Unreachable { why, .. }) =
                    PlanError::unreachable_on_field(field, dest)
                {
                    self.error(y_span, K::SampleUnreachable { row, y_m, why });
                    continue;
                }
                let key = sample_key(row, y_m);
                if let Some(&i) = key.and_then(|k| seen.get(&k)) {
                    let first_line = self.source.line_col(map.samples[i].offset).0;
                    self.error(s.span, K::DuplicateSample { row, y_m, first_line });
                    continue;
                }
                if let Some(k) = key {
                    seen.insert(k, samples.len());
                }
                samples.push(Sample { row, y_m, label: label.clone(), planner, gps });
                map.samples.push(s.span);
            }
        }
        (samples, map)
    }
}

/// The key two samples share when they are the same sample: the row, and the bits of y with
/// -0 read as 0, so that keys are equal exactly when `row == row && y == y` (the check's
/// tolerance is exact equality); none for a NaN y, which equals nothing.
fn sample_key(row: u32, y_m: f64) -> Option<(u32, u64)> {
    let y_m = if y_m == 0.0 { 0.0 } else { y_m };
    (!y_m.is_nan()).then_some((row, y_m.to_bits()))
}
