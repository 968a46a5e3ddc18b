//! Shared test harness: running the binary, building fields and queries, checking plans.

use std::io::Write;
use std::process::{Command, Output, Stdio};

use furrow::field::Field;
use furrow::planner::{Goal, Heading, LanePose, Plan, PlanError, PlannerKind, Query, validate};
use furrow::robot::Robot;

/// The repository root.
pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Runs `furrow` with `args` in the repository root, feeding `stdin`.
pub fn furrow(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_furrow"))
        .args(args)
        .current_dir(ROOT)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("furrow runs");
    child.stdin.take().expect("stdin").write_all(stdin.as_bytes()).expect("stdin written");
    child.wait_with_output().expect("furrow finishes")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A field from YAML text, which must be valid.
pub fn field(yaml: &str) -> Field {
    Field::from_yaml_str(yaml, "test").unwrap_or_else(|e| panic!("test field is valid: {e}"))
}

/// A shipped field by name.
pub fn shipped(name: &str) -> Field {
    Field::load(&std::path::Path::new(ROOT).join("fields").join(format!("{name}.yaml")))
        .expect("shipped field loads")
}

pub fn query(lane: u32, y: f64, heading: Heading, row: u32, goal_y: f64) -> Query {
    Query { start: LanePose { lane, y_m: y, heading }, goal: Goal { row, y_m: goal_y } }
}

/// Plans `q` with `kind` and, when a plan comes back, checks it with the validator and
/// checks that its reported length is the replayed one.
pub fn plan(kind: PlannerKind, field: &Field, q: &Query) -> Result<Plan, PlanError> {
    let result = kind.build(field, &Robot::AMIGA).plan(q);
    if let Ok(plan) = &result {
        let length = validate(field, &Robot::AMIGA, q, plan).unwrap_or_else(|v| {
            panic!("{kind} produced an invalid plan for {q:?}: {v}\n{plan:#?}")
        });
        assert!((length - plan.length_m).abs() < 1e-6);
    }
    result
}

/// The example missions in `missions/` (mission files only: a dry run leaves its journal
/// in `missions/runs/`).
pub fn example_missions() -> Vec<std::path::PathBuf> {
    let mut paths: Vec<std::path::PathBuf> = std::fs::read_dir(format!("{ROOT}/missions"))
        .expect("missions/ exists")
        .map(|e| e.expect("entry").path())
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("mission" | "yaml")))
        .collect();
    paths.sort();
    paths
}

/// A bundled mission file, which must check clean.
pub fn mission(path: &str) -> furrow::mission::Mission {
    let c = furrow::mission::check_file(std::path::Path::new(path));
    c.mission.unwrap_or_else(|| panic!("{path}: {:#?}", c.diagnostics))
}

/// A simulated robot that records every command sent to it, and its true pose after each
/// control period.
pub struct Recording {
    pub inner: furrow::sim::SimVehicle,
    pub sent: Vec<furrow::control::Command>,
    pub poses: Vec<furrow::robot::FieldPose>,
}

impl Recording {
    pub fn new(inner: furrow::sim::SimVehicle) -> Recording {
        Recording { inner, sent: Vec::new(), poses: Vec::new() }
    }
}

impl furrow::sim::Vehicle for Recording {
    fn estimate(&mut self) -> furrow::robot::FieldPose {
        self.inner.estimate()
    }
    fn true_pose(&self) -> furrow::robot::FieldPose {
        self.inner.true_pose()
    }
    fn send(&mut self, command: furrow::control::Command) {
        self.sent.push(command);
        self.inner.send(command);
    }
    fn advance(&mut self, dt_s: f64) {
        self.inner.advance(dt_s);
        self.poses.push(self.inner.true_pose());
    }
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
}
