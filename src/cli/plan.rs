//! `furrow plan`: a mission's program (text, JSON, GeoJSON layers), or one query or a batch
//! of JSON-lines queries planned on a field; `--poses` adds hybrid-astar's pose path.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::CliError;
use super::common::{
    Force, ROBOT_WITHOUT_MISSION, inputs_of, open, output_error, output_failure, print_diagnostics,
    program_diagnostics, verdict, write_json_files,
};
use super::robot_timing::{RobotArg, check_for, compile_for, to_stderr};
use crate::batch::{self, Answer};
use crate::field::{self, Field};
use crate::files::Named;
use crate::mission::{Mission, Order};
use crate::planner::{Cost, Goal, LanePose, PlanError, PlannerKind, Query};
use crate::program;

/// The arguments of `furrow plan`.
#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// A mission file (.mission or .yaml): print the program it compiles to.
    #[arg(conflicts_with_all = ["field", "batch", "from", "to"], required_unless_present = "field")]
    mission: Option<PathBuf>,
    /// Field: a YAML file, a name in ./fields/, or a built-in field (paper-65, iowa-corn,
    /// demo-8, yard-12); queries on it are planned for the Amiga profile a mission starts
    /// from.
    #[arg(long)]
    field: Option<String>,
    /// Planner: heuristic, astar, dqn, dqn-paper or hybrid-astar.
    #[arg(long, default_value = "astar")]
    planner: PlannerKind,
    /// What a query's plan is best in: length (the paper's measure) or time (the Amiga's
    /// speeds and turn time; only astar plans for time). A mission says its own cost.
    #[arg(long, default_value = "length", conflicts_with = "mission")]
    cost: Cost,
    /// JSON-lines query file, or - for standard input; writes one JSON answer per line.
    #[arg(long, conflicts_with_all = ["from", "to"], required_unless_present_any = ["mission", "from"])]
    batch: Option<String>,
    /// Start pose, e.g. "lane=3,y=10.5,heading=up".
    #[arg(long, requires = "to")]
    from: Option<LanePose>,
    /// Sampling point, e.g. "row=12,y=45".
    #[arg(long, requires = "from")]
    to: Option<Goal>,
    /// Print JSON: the whole program, or the single query's answer.
    #[arg(long)]
    json: bool,
    /// With `--planner hybrid-astar` and one query: also print the search's pose path
    /// (x, y, yaw in the field frame), checked pose by pose with the exact footprint.
    #[arg(long, requires = "from")]
    poses: bool,
    /// Write the mission's start and samples as GeoJSON points (WGS84) to this file, its
    /// path as lines, one per trip, to NAME.path.geojson beside it, and the field's lines
    /// (rows, lanes, blocks) and areas (boundary, headlands, alleys, obstacles) to
    /// NAME.field.geojson and NAME.areas.geojson (one geometry type a file, as a shapefile
    /// needs); the field needs a geo-reference.
    #[arg(long, requires = "mission")]
    geojson: Option<PathBuf>,
    /// Write the mission's tour problem to this file as JSON: every sample's arm states, the
    /// costs between them in the mission's cost, and furrow's tour with its solve time (for
    /// benches/tour_peer.py, which gives the same matrix to PyVRP).
    #[arg(long, requires = "mission")]
    matrix: Option<PathBuf>,
    #[command(flatten)]
    robot: RobotArg,
    #[command(flatten)]
    force: Force,
}

/// A mission's program, one query with its pose path, or one query or a batch.
pub fn plan(args: PlanArgs) -> Result<(), CliError> {
    if args.robot.robot.is_some() && args.mission.is_none() {
        return Err(CliError::Usage(
            "--robot gives a mission's program the robot file's timing; queries on a --field plan for the Amiga profile".into(),
        ));
    }
    match args {
        PlanArgs {
            mission: Some(mission),
            json,
            geojson,
            matrix,
            robot: RobotArg { robot },
            force: Force { force },
            ..
        } => {
            let robot = robot.as_deref();
            if let Some(out) = matrix {
                // Each output a file of its own: the matrix is not one of the GeoJSON layers.
                let mut outputs = vec![Named::new("--matrix", &out)];
                if let Some(points) = geojson.as_deref().filter(|p| !crate::files::is_stream(p)) {
                    outputs.push(Named::new("--geojson", points));
                    let layers = layer_files(points);
                    outputs.extend(layers.iter().map(|l| Named::new("a --geojson layer", l)));
                }
                crate::files::check_distinct(&outputs, &[]).map_err(output_failure)?;
                write_matrix(&mission, robot, &out, force)?;
            }
            plan_mission(&mission, robot, json, geojson.as_deref().map(|g| (g, force)))
        }
        PlanArgs { field, planner, from, to, json, poses: true, .. } => {
            plan_poses(field.as_deref().unwrap_or_default(), planner, from.zip(to), json)
        }
        PlanArgs { field, planner, cost, batch, from, to, json, .. } => {
            let kinds = (planner, cost);
            plan_queries(field.as_deref().unwrap_or_default(), kinds, batch, from.zip(to), json)
        }
    }
}

/// The files of the layers beside `--geojson FILE`: `NAME.path.geojson`,
/// `NAME.field.geojson` and `NAME.areas.geojson`.
fn layer_files(points: &Path) -> [PathBuf; 3] {
    let stem = points.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    ["path", "field", "areas"].map(|layer| points.with_file_name(format!("{stem}.{layer}.geojson")))
}

/// The layers beside `--geojson FILE`, or none when it is a device or FIFO (a stream has no
/// folder to put them in: `/dev/null` must not get `/dev/null.path.geojson`), said so.
fn layers_beside(points: &Path) -> Option<[PathBuf; 3]> {
    if !crate::files::is_stream(points) {
        return Some(layer_files(points));
    }
    err_line!(
        "note: --geojson {} is not a file, so the layers that go beside one (NAME.path.geojson, NAME.field.geojson, NAME.areas.geojson: the path, the field's lines and its areas) were not written; give a file for them",
        points.display()
    );
    None
}

/// A mission's program, as text or JSON, and with `--geojson` its start, samples and path.
fn plan_mission(
    path: &Path,
    robot_file: Option<&Path>,
    json: bool,
    geojson: Option<(&Path, bool)>,
) -> Result<(), CliError> {
    let geojson = geojson.map(|(out, force)| (out, layers_beside(out), force));
    if let Some((out, layers, force)) = &geojson {
        for file in std::iter::once(*out).chain(layers.iter().flatten().map(PathBuf::as_path)) {
            crate::files::check_output(file, &[path], *force).map_err(output_failure)?;
        }
    }
    let (checked, mission, program) = compile_for(path, robot_file, &mut to_stderr)?;
    let inputs = inputs_of(path, &checked);
    if let Some((out, layer_files, force)) = &geojson {
        let unplanned = |e: &dyn std::fmt::Display| CliError::Unplanned(e.to_string());
        let layers = program::to_geojson(&program, &mission).map_err(|e| unplanned(&e))?;
        let field = crate::gis::field_layers(&mission.field).map_err(|e| unplanned(&e))?;
        let mut files = vec![(*out, &layers.points)];
        if let Some([lines, field_lines, areas]) = layer_files {
            files.push((lines.as_path(), &layers.path));
            files.push((field_lines.as_path(), &field.lines));
            files.push((areas.as_path(), &field.areas));
        }
        write_json_files(&files, &inputs, *force)?;
    }
    let extra = program_diagnostics(&mission, &program, &checked.map);
    print_diagnostics(&checked, &extra);
    let mut out = io::stdout().lock();
    if json {
        serde_json::to_writer_pretty(&mut out, &program)
            .map_err(|e| CliError::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    } else {
        out.write_all(program::render_text(&program, &mission).as_bytes()).map_err(output_error)?;
        if let Some(line) = against_other_orders(&mission, &program) {
            writeln!(out, "{line}").map_err(output_error)?;
        }
    }
    verdict(&checked, &extra)
}

/// The tour problem of the mission at `path` and furrow's tour of it, timed, as JSON to `out`.
fn write_matrix(
    path: &Path,
    robot_file: Option<&Path>,
    out: &Path,
    force: bool,
) -> Result<(), CliError> {
    use crate::planner::tour::{self, Matrix};
    crate::files::check_output(out, &[path], force).map_err(output_failure)?;
    // Only checked: the tour is solved once, here, where it is timed.
    // The robot file's notes are said once, by the program that follows.
    let (checked, mission) = check_for(path, robot_file, &mut |_| {})?;
    let problem = program::tour_problem(&mission, &program::Replan::all(&mission));
    let started = std::time::Instant::now();
    let matrix = Matrix::build(&mission.field, &mission.robot, mission.cost, &problem);
    let matrix_s = started.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let found = tour::solve(&matrix, &mission.tour, &|| false);
    let solve_s = started.elapsed().as_secs_f64();
    let json = serde_json::json!({
        "mission": mission.name,
        "cost": mission.cost,
        "unit": if mission.cost == Cost::Time { "s" } else { "m" },
        "matrix": matrix.export(),
        "furrow": {
            "nodes": found.nodes,
            "cost": found.cost,
            "proven_optimal": found.proven_optimal,
            "rounds": found.rounds,
            "matrix_s": matrix_s,
            "solve_s": solve_s,
        },
    });
    let text = serde_json::to_string(&json).map_err(|e| CliError::Output(e.to_string()))?;
    let inputs = inputs_of(path, &checked);
    crate::files::write_output(out, (text + "\n").as_bytes(), &inputs, force)
        .map_err(output_failure)
}

/// With `order fastest`: the tour against the same mission as listed and nearest-next, in
/// the mission's cost (`fastest order: 3 min 55 s, proven optimal; as listed 4 min 13 s;
/// nearest 4 min 38 s`).
fn against_other_orders(mission: &Mission, program: &program::Program) -> Option<String> {
    let tour = program.tour?;
    let total = |p: &program::Program| match mission.cost {
        Cost::Time => crate::units::duration(p.totals.duration_s),
        Cost::Length => crate::units::metres(p.totals.length_m),
    };
    let other = |order| program::compile(&Mission { order, ..mission.clone() });
    let how = if tour.proven_optimal {
        "proven optimal".to_string()
    } else {
        format!("the best of {} rounds of local search", tour.rounds)
    };
    let keeping = match mission.sequences.len() {
        0 => String::new(),
        1 => " (keeping its sequence; so does nearest)".to_string(),
        n => format!(" (keeping its {n} sequences; so does nearest)"),
    };
    Some(format!(
        "fastest order: {}, {how}{keeping}; as listed {}; nearest {}",
        total(program),
        total(&other(Order::AsListed)),
        total(&other(Order::Nearest))
    ))
}

/// Whether a batch input (`-` for standard input) is a regular file, read at full speed; a
/// pipe, FIFO or terminal is a caller that may wait for each answer.
fn regular_file(path: &str) -> bool {
    let metadata = if path == "-" {
        use std::os::fd::AsFd;
        io::stdin().as_fd().try_clone_to_owned().map(File::from).and_then(|f| f.metadata())
    } else {
        std::fs::metadata(path)
    };
    metadata.is_ok_and(|m| m.file_type().is_file())
}

/// One query (`--from`, `--to`) or a batch (`--batch`) on a field.
fn plan_queries(
    field: &str,
    (kind, cost): (PlannerKind, Cost),
    batch_path: Option<String>,
    single: Option<(LanePose, Goal)>,
    json: bool,
) -> Result<(), CliError> {
    let field = field::resolve(field)?;
    let planner = kind.build_for(&field, &ROBOT_WITHOUT_MISSION, cost);
    if let Some(path) = batch_path {
        let input = open(&path)?;
        let stdout = io::stdout().lock();
        let options = batch::BatchOptions { flush_each: !regular_file(&path) };
        batch::run(planner.as_ref(), input, io::BufWriter::new(stdout), options).map_err(|e| {
            if e.kind() == io::ErrorKind::InvalidData {
                CliError::Input(miette::miette!("cannot read {path}: {e}"))
            } else {
                output_error(e)
            }
        })?;
        return Ok(());
    }
    let Some((start, goal)) = single else {
        return Err(CliError::Input(miette::miette!(
            help = "for example: furrow plan --field paper-65 --from \"lane=3,y=10.5,heading=up\" --to \"row=12,y=45\"",
            "give either --batch FILE or both --from and --to"
        )));
    };
    let query = Query { start, goal };
    let (result, plan_us) = batch::timed_plan(planner.as_ref(), &query);
    let mut out = io::stdout().lock();
    match result {
        Ok(plan) if json => {
            let answer = Answer::planned(plan, plan_us);
            serde_json::to_writer(&mut out, &answer)
                .map_err(|e| CliError::Output(e.to_string()))?;
            writeln!(out).map_err(output_error)
        }
        Ok(plan) => {
            let text = render_query_plan(&field, (kind, planner.cost()), &query, &plan, plan_us);
            out.write_all(text.as_bytes()).map_err(output_error)
        }
        Err(e) => unplanned(e, json),
    }
}

/// A query that could not be planned: its answer printed when `json`, and the failure.
fn unplanned(e: PlanError, json: bool) -> Result<(), CliError> {
    if json {
        let mut out = io::stdout().lock();
        serde_json::to_writer(&mut out, &Answer::failed(&e))
            .map_err(|e| CliError::Output(e.to_string()))?;
        writeln!(out).map_err(output_error)?;
    }
    Err(CliError::Unplanned(e.to_string()))
}

/// The answer of `furrow plan --poses --json`: the query's answer, its pose path and the
/// search's size.
#[derive(Serialize)]
struct PosesAnswer {
    #[serde(flatten)]
    answer: Answer,
    poses: Vec<Waypoint>,
    expanded: usize,
}

/// One pose of a `--poses` path: the field frame, yaw in degrees in [0, 360).
#[derive(Serialize)]
struct Waypoint {
    x_m: f64,
    y_m: f64,
    yaw_deg: f64,
}

impl Waypoint {
    fn of(pose: &crate::robot::FieldPose) -> Waypoint {
        Waypoint {
            x_m: pose.x_m,
            y_m: pose.y_m,
            yaw_deg: pose.yaw_rad.to_degrees().rem_euclid(360.0),
        }
    }
}

/// `furrow plan --poses`: one hybrid-astar query, with its pose path.
fn plan_poses(
    field: &str,
    kind: PlannerKind,
    single: Option<(LanePose, Goal)>,
    json: bool,
) -> Result<(), CliError> {
    use crate::planner::hybrid::{Hybrid, poses};
    if kind != PlannerKind::HybridAstar {
        return Err(CliError::Input(miette::miette!(
            help = "add --planner hybrid-astar",
            "--poses needs the hybrid-astar planner: the `{kind}` planner plans on the lane graph, which has no poses"
        )));
    }
    let field = field::resolve(field)?;
    let Some((start, goal)) = single else {
        return Err(CliError::Input(miette::miette!("--poses needs --from and --to")));
    };
    let robot = ROBOT_WITHOUT_MISSION;
    let planner = Hybrid::new(&field, &robot);
    let query = Query { start, goal };
    // Timed here, not with `batch::timed_plan`: that calls `Planner::plan`, which returns
    // the plan alone, and the pose path comes only from `plan_found`.
    let started = std::time::Instant::now();
    let result = planner.plan_found(start, query.destination());
    // Whole nanoseconds, as `batch::timed_plan` gives them (`674.848`, not `674.8480000000001`).
    let plan_us = started.elapsed().as_nanos() as f64 / 1000.0;
    let (found, plan) = match result {
        Ok(found) => found,
        Err(e) => return unplanned(e, json),
    };
    // Never a path printed that the exact geometry has not passed, between its waypoints too.
    let dense = poses::densify(&found.poses, 0.02, 1f64.to_radians());
    poses::check(&field, &robot, &dense, 1e-6)
        .map_err(|why| CliError::Unplanned(format!("the path fails the pose check: {why}")))?;
    let waypoints: Vec<Waypoint> = found.poses.iter().map(Waypoint::of).collect();
    let mut out = io::stdout().lock();
    if json {
        let answer = PosesAnswer {
            answer: Answer::planned(plan, plan_us),
            poses: waypoints,
            expanded: found.expanded,
        };
        // Through a `Value`, whose map (serde_json without `preserve_order`) sorts the keys
        // at every level, legs included: the order this answer has always had, unlike the
        // single query's answer, whose keys come in `Answer`'s order.
        let answer = serde_json::to_value(answer).map_err(|e| CliError::Output(e.to_string()))?;
        serde_json::to_writer(&mut out, &answer).map_err(|e| CliError::Output(e.to_string()))?;
        return writeln!(out).map_err(output_error);
    }
    let mut text = render_query_plan(&field, (kind, Cost::Length), &query, &plan, plan_us);
    use std::fmt::Write as _;
    let _ = writeln!(
        text,
        "{} poses ({} nodes expanded; every pose clear by the exact footprint check), x m, y m, yaw deg:",
        waypoints.len(),
        found.expanded
    );
    for p in &waypoints {
        let _ = writeln!(text, "  {:8.3} {:8.3} {:6.1}", p.x_m, p.y_m, p.yaw_deg);
    }
    out.write_all(text.as_bytes()).map_err(output_error)
}

/// One planned query as text: the query, its length and planning time, and its legs.
fn render_query_plan(
    field: &Field,
    (kind, cost): (PlannerKind, Cost),
    q: &Query,
    plan: &crate::planner::Plan,
    plan_us: f64,
) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{kind} on {}: lane {} at {} m facing {} -> row {} at {} m",
        field.name(),
        q.start.lane,
        q.start.y_m,
        q.start.heading.name(),
        q.goal.row,
        q.goal.y_m
    );
    let time_s =
        plan.time_s(&crate::timing::TimeModel::of(&ROBOT_WITHOUT_MISSION), field, q.start.heading);
    let _ = writeln!(
        s,
        "length {:.2} m, time {time_s:.1} s (the Amiga's, as its controllers drive), planned for {} in \
         {plan_us:.1} us",
        plan.length_m, cost
    );
    let actions = plan.actions();
    for (i, leg) in plan.legs.iter().enumerate() {
        let action =
            actions.as_ref().map(|a| format!("  [{}, {}]", a[i][0], a[i][1])).unwrap_or_default();
        let _ = writeln!(s, "  {}. {leg}{action}", i + 1);
    }
    if plan.legs.is_empty() {
        let _ = writeln!(s, "  already there");
    }
    if actions.is_none() {
        let _ = writeln!(s, "  (no [orientation, move] encoding: the plan uses lane 0)");
    }
    s
}
