//! The mission language's canonical printer: a parsed file in one layout with its comments
//! (`furrow fmt`), and a raw mission from either syntax (`furrow convert --to dsl`).

use super::super::raw::{RawFinish, RawMission, RawPose, RawTarget};
use super::super::source::Source;
use super::{DslFile, Statement, parse};
use crate::mission::MissionError;

/// A number as furrow writes it: the shortest form that reads back the same (`45.2`, `0`).
fn num(x: f64) -> String {
    format!("{x}")
}

fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn pose_text(pose: &RawPose) -> String {
    match pose {
        RawPose::Lane { lane, y_m, heading } => {
            format!("lane {}, {} m, heading {}", lane.value, num(y_m.value), heading.value)
        }
        RawPose::Gps { lat, lon, heading_deg } => {
            format!("{}, heading {} deg", gps_text(lat.value, lon.value), num(heading_deg.value))
        }
    }
}

fn gps_text(lat: f64, lon: f64) -> String {
    let ns = if lat < 0.0 { "S" } else { "N" };
    let ew = if lon < 0.0 { "W" } else { "E" };
    format!("{} {ns}, {} {ew}", num(lat.abs()), num(lon.abs()))
}

/// One statement in the canonical layout.
pub fn statement_text(stmt: &Statement) -> String {
    match stmt {
        Statement::Mission { name, field } => {
            format!("mission {} on field {}", quoted(&name.value), quoted(&field.value))
        }
        Statement::Planner(p) => format!("planner {}", p.value),
        Statement::Robot(settings) => {
            let parts: Vec<String> = settings
                .iter()
                .map(|(key, value)| {
                    let (word, unit) = key.dsl_word();
                    format!("{word} {} {unit}", num(value.value))
                })
                .collect();
            format!("robot {}", parts.join(", "))
        }
        Statement::Start(pose) => format!("start at {}", pose_text(pose)),
        Statement::Order(o) => format!("order {}", o.value.replace('-', " ")),
        Statement::Cost(c) => format!("cost {}", c.value),
        Statement::OnUnreachable(u) => format!("on unreachable {}", u.value),
        Statement::OnSampleFailure(f) => {
            // The language always says how often; YAML may leave it to the default.
            let retry = f
                .retry
                .as_ref()
                .map_or(crate::mission::OnSampleFailure::DEFAULT.retries.into(), |r| r.value);
            match &f.then {
                Some(then) => format!("on sample failure retry {retry} then {}", then.value),
                None => format!("on sample failure retry {retry}"),
            }
        }
        Statement::Finish(RawFinish::Stay) => "finish stay".to_string(),
        Statement::Finish(RawFinish::Start) => "finish at start".to_string(),
        Statement::Finish(RawFinish::Pose(p)) => format!("finish at {}", pose_text(p)),
        Statement::Sample(s) => {
            let mut out = match &s.target {
                RawTarget::Row { row, y_m } => {
                    format!("sample row {} at {} m", row.value, num(y_m.value))
                }
                RawTarget::Rows { first, last, y_m, .. } => {
                    format!("sample rows {}..{} at {} m", first.value, last.value, num(y_m.value))
                }
                RawTarget::Gps { lat, lon } => {
                    format!("sample at {}", gps_text(lat.value, lon.value))
                }
            };
            if let Some(label) = &s.label {
                out.push_str(&format!(" as {}", quoted(&label.value)));
            }
            if let Some(planner) = &s.planner {
                out.push_str(&format!(" using {}", planner.value));
            }
            out
        }
        Statement::Sequence(q) => {
            let labels: Vec<String> = q.labels.iter().map(|l| quoted(&l.value)).collect();
            let first = if q.first { "first " } else { "" };
            format!("sequence {first}{}", labels.join(", "))
        }
        Statement::Budget(b) => format!("budget {} {}", num(b.amount.value), b.unit.word()),
        Statement::Tour(settings) => {
            let parts: Vec<String> =
                settings.iter().map(|(k, v)| format!("{} {}", k.word(), v.value)).collect();
            format!("tour {}", parts.join(", "))
        }
    }
}

/// The canonical layout of a parsed file (`furrow fmt`): one statement per line, single
/// spaces, units and keywords spelled one way, trailing comments two spaces after the
/// statement, runs of blank lines as one, no blank lines at either end. Comments are kept
/// word for word. Formatting a formatted file changes nothing.
pub fn format(file: &DslFile) -> String {
    let mut lines: Vec<String> = Vec::with_capacity(file.lines.len());
    for line in &file.lines {
        let comment = line.comment.as_deref().map(str::trim_end);
        let text = match (&line.statement, comment) {
            (Some(stmt), Some(c)) => format!("{}  {c}", statement_text(&stmt.value)),
            (Some(stmt), None) => statement_text(&stmt.value),
            (None, Some(c)) => c.to_string(),
            (None, None) => String::new(),
        };
        let blank = text.is_empty();
        if blank && lines.last().is_none_or(String::is_empty) {
            continue;
        }
        lines.push(text);
    }
    while lines.last().is_some_and(String::is_empty) {
        lines.pop();
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// The canonical layout of a mission file's text, or its syntax errors (then nothing may be
/// rewritten: a line that does not parse would be lost).
pub fn format_source(source: &Source) -> Result<String, Vec<MissionError>> {
    let (file, errors) = parse(source);
    if errors.is_empty() { Ok(format(&file)) } else { Err(errors) }
}

/// A raw mission (read from YAML) in the mission language, parts in the canonical order.
pub fn write(raw: &RawMission) -> String {
    let mut stmts = Vec::new();
    if let (Some(name), Some(field)) = (&raw.name, &raw.field) {
        stmts.push(Statement::Mission { name: name.clone(), field: field.clone() });
    }
    if let Some(p) = &raw.planner {
        stmts.push(Statement::Planner(p.clone()));
    }
    if !raw.robot.is_empty() {
        stmts.push(Statement::Robot(raw.robot.clone()));
    }
    if let Some(s) = &raw.start {
        stmts.push(Statement::Start(s.value.clone()));
    }
    if let Some(o) = &raw.order {
        stmts.push(Statement::Order(o.clone()));
    }
    if let Some(c) = &raw.cost {
        stmts.push(Statement::Cost(c.clone()));
    }
    if let Some(u) = &raw.on_unreachable {
        stmts.push(Statement::OnUnreachable(u.clone()));
    }
    if let Some(f) = &raw.on_sample_failure {
        stmts.push(Statement::OnSampleFailure(f.value.clone()));
    }
    if let Some(f) = &raw.finish {
        stmts.push(Statement::Finish(f.value.clone()));
    }
    if let Some(b) = &raw.budget {
        stmts.push(Statement::Budget(b.value.clone()));
    }
    if !raw.tour.is_empty() {
        stmts.push(Statement::Tour(raw.tour.clone()));
    }
    let mut out: Vec<String> = stmts.iter().map(statement_text).collect();
    if !raw.samples.is_empty() {
        out.push(String::new());
        out.extend(raw.samples.iter().map(|s| statement_text(&Statement::Sample(s.value.clone()))));
    }
    if !raw.sequences.is_empty() {
        out.push(String::new());
        out.extend(
            raw.sequences.iter().map(|q| statement_text(&Statement::Sequence(q.value.clone()))),
        );
    }
    let mut text = out.join("\n");
    text.push('\n');
    text
}
