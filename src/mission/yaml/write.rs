//! YAML missions written back (`furrow convert --to yaml`) with serde_yaml, in the schema the
//! reader takes.

use serde::Serialize;

use super::super::raw::{BudgetUnit, RawFinish, RawMission, RawPose, RawTarget};
use super::super::source::Spanned;

/// A mission in the YAML schema, for writing with serde_yaml.
#[derive(Serialize)]
struct YamlMission<'a> {
    mission: &'a str,
    field: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    planner: Option<&'a str>,
    #[serde(skip_serializing_if = "serde_yaml::Mapping::is_empty")]
    robot: serde_yaml::Mapping,
    #[serde(skip_serializing_if = "Option::is_none")]
    start: Option<serde_yaml::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    order: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cost: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    on_unreachable: Option<&'a str>,
    #[serde(skip_serializing_if = "serde_yaml::Mapping::is_empty")]
    on_sample_failure: serde_yaml::Mapping,
    #[serde(skip_serializing_if = "Option::is_none")]
    finish: Option<serde_yaml::Value>,
    #[serde(skip_serializing_if = "serde_yaml::Mapping::is_empty")]
    tour: serde_yaml::Mapping,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_duration_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_length_m: Option<f64>,
    samples: Vec<serde_yaml::Mapping>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    sequences: Vec<serde_yaml::Value>,
}

fn pose_value(pose: &RawPose) -> serde_yaml::Value {
    let mut m = serde_yaml::Mapping::new();
    match pose {
        RawPose::Lane { lane, y_m, heading } => {
            m.insert("lane".into(), lane.value.into());
            m.insert("y_m".into(), y_m.value.into());
            m.insert("heading".into(), heading.value.clone().into());
        }
        RawPose::Gps { lat, lon, heading_deg } => {
            m.insert("lat".into(), lat.value.into());
            m.insert("lon".into(), lon.value.into());
            m.insert("heading_deg".into(), heading_deg.value.into());
        }
    }
    serde_yaml::Value::Mapping(m)
}

/// Writes a raw mission as YAML.
pub fn write(raw: &RawMission) -> Result<String, serde_yaml::Error> {
    fn name(s: &Option<Spanned<String>>) -> Option<&str> {
        s.as_ref().map(|s| s.value.as_str())
    }
    let mut robot = serde_yaml::Mapping::new();
    for (key, value) in &raw.robot {
        robot.insert(key.yaml_key().into(), value.value.into());
    }
    let samples = raw
        .samples
        .iter()
        .map(|s| {
            let mut m = serde_yaml::Mapping::new();
            match &s.value.target {
                RawTarget::Row { row, y_m } => {
                    m.insert("row".into(), row.value.into());
                    m.insert("y_m".into(), y_m.value.into());
                }
                RawTarget::Rows { first, last, y_m, .. } => {
                    m.insert("rows".into(), format!("{}..{}", first.value, last.value).into());
                    m.insert("y_m".into(), y_m.value.into());
                }
                RawTarget::Gps { lat, lon } => {
                    m.insert("lat".into(), lat.value.into());
                    m.insert("lon".into(), lon.value.into());
                }
            }
            if let Some(label) = &s.value.label {
                m.insert("label".into(), label.value.clone().into());
            }
            if let Some(planner) = &s.value.planner {
                m.insert("planner".into(), planner.value.clone().into());
            }
            m
        })
        .collect();
    let sequences = raw
        .sequences
        .iter()
        .map(|q| {
            let labels: Vec<serde_yaml::Value> =
                q.value.labels.iter().map(|l| l.value.clone().into()).collect();
            let labels = serde_yaml::Value::Sequence(labels);
            if q.value.first {
                let mut m = serde_yaml::Mapping::new();
                m.insert("first".into(), labels);
                serde_yaml::Value::Mapping(m)
            } else {
                labels
            }
        })
        .collect();
    // YAML gives a budget in seconds or metres.
    let budget =
        raw.budget.as_ref().map(|b| (b.value.unit, b.value.amount.value * b.value.unit.scale()));
    let mut tour = serde_yaml::Mapping::new();
    for (key, value) in &raw.tour {
        tour.insert(key.word().into(), value.value.into());
    }
    let mut on_sample_failure = serde_yaml::Mapping::new();
    if let Some(f) = &raw.on_sample_failure {
        if let Some(retry) = &f.value.retry {
            on_sample_failure.insert("retry".into(), retry.value.into());
        }
        if let Some(then) = &f.value.then {
            on_sample_failure.insert("then".into(), then.value.clone().into());
        }
    }
    let mission = YamlMission {
        mission: name(&raw.name).unwrap_or_default(),
        field: name(&raw.field).unwrap_or_default(),
        planner: name(&raw.planner),
        robot,
        start: raw.start.as_ref().map(|p| pose_value(&p.value)),
        // The mission language writes `as listed`; YAML `as-listed`.
        order: raw
            .order
            .as_ref()
            .map(|o| if o.value == "as listed" { "as-listed" } else { o.value.as_str() }),
        cost: name(&raw.cost),
        on_unreachable: name(&raw.on_unreachable),
        on_sample_failure,
        finish: raw.finish.as_ref().map(|f| match &f.value {
            RawFinish::Stay => "stay".into(),
            RawFinish::Start => "start".into(),
            RawFinish::Pose(p) => pose_value(p),
        }),
        tour,
        max_duration_s: budget.filter(|(u, _)| *u != BudgetUnit::Metres).map(|(_, v)| v),
        max_length_m: budget.filter(|(u, _)| *u == BudgetUnit::Metres).map(|(_, v)| v),
        samples,
        sequences,
    };
    serde_yaml::to_string(&mission)
}
