//! The interpreter: a checked [`Mission`] compiled into a [`Program`] the robot executes.
//!
//! For each sample, in the mission's order, the interpreter calls the sample's planner from
//! where the previous step ended, and turns the plan into controller phases: lane following
//! (MPC), lane switching at a row end or alley (PID: exit, turn, straight, turn, enter) and
//! sampling. Each phase carries its length and an estimated duration from the robot profile.
//!
//! Architecture invariant: this is the only module that sees both missions and planners. It
//! does no I/O and reads no clock, so a program is a pure function of its mission.

mod budget;
mod geojson;
mod replan;
mod sequence;
pub mod text;
mod tour;

use serde::Serialize;

use crate::field::Field;
pub use budget::{
    BudgetLeft, OverBudget, in_units, keep_budget, near_budget, over_budget, over_budget_from,
    used_of,
};
pub use geojson::{GeoJsonError, to_geojson, trip_points};
pub use replan::{FewerSamples, Replan, fewer_samples, lane_pose_at, next_planner};
pub use text::render_text;
pub use tour::{TourReport, problem as tour_problem};

use crate::mission::{Mission, OnUnreachable, Order, Sample};
use crate::planner::{
    Corner, Cost, Destination, Goal, Heading, LanePose, Leg, Plan, PlanError, Planner, PlannerKind,
};
use crate::robot::Robot;
use crate::timing::TimeModel;

/// A compiled mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Program {
    pub mission: String,
    pub field: String,
    pub planner: PlannerKind,
    /// What the plans are best in (the mission's cost; only `astar` plans for time).
    pub cost: Cost,
    pub steps: Vec<Step>,
    /// The trip after the last sample, when the mission's finish asks for one.
    pub finish: Option<Trip>,
    /// With `order fastest`: the tour the steps follow.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tour: Option<TourReport>,
    /// Set when a sample could not be planned and the mission says `abort`: the index (into
    /// [`Mission::samples`]) of that sample. The program holds the steps before it.
    pub aborted_at: Option<usize>,
    pub totals: Totals,
}

/// One sample's step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// Index into [`Mission::samples`].
    pub sample: usize,
    pub row: u32,
    pub y_m: f64,
    pub label: Option<String>,
    pub planner: PlannerKind,
    #[serde(flatten)]
    pub outcome: Outcome,
}

/// What became of a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "lowercase")]
pub enum Outcome {
    Planned(Trip),
    Skipped { why: String },
    Failed { why: String },
}

/// A planned trip: the planner's plan and the phases that drive it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trip {
    pub plan: Plan,
    pub phases: Vec<Phase>,
    /// Where the robot stands at the end.
    pub end: LanePose,
    pub length_m: f64,
    pub duration_s: f64,
}

/// Direction of travel along a lane relative to the robot's heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Forward,
    Reverse,
}

/// Where a lane switch happens.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", content = "y_m", rename_all = "lowercase")]
pub enum Crossing {
    Bottom,
    Top,
    Alley(f64),
}

/// A controller phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "phase")]
pub enum Phase {
    /// Follow one lane's centreline, tracked by MPC.
    FollowLane {
        lane: u32,
        #[serde(rename = "from_y")]
        from_y_m: f64,
        #[serde(rename = "to_y")]
        to_y_m: f64,
        heading: Heading,
        direction: Direction,
        length_m: f64,
        duration_s: f64,
    },
    /// Exit the row, turn, drive straight along the headland or alley, turn, enter: by PID.
    /// A turn-around in place when `from_lane == to_lane`. With `via` corners, around a
    /// headland obstacle: out to the first corner, turn, straight to the next, and so on, in.
    SwitchLane {
        at: Crossing,
        /// The y of the crossing.
        #[serde(rename = "y")]
        y_m: f64,
        from_lane: u32,
        to_lane: u32,
        heading: Heading,
        #[serde(skip_serializing_if = "Vec::is_empty")]
        via: Vec<Corner>,
        length_m: f64,
        duration_s: f64,
    },
    /// Stop and sample.
    Sample {
        row: u32,
        #[serde(rename = "y")]
        y_m: f64,
        label: Option<String>,
        dwell_s: f64,
        length_m: f64,
        duration_s: f64,
    },
}

impl Phase {
    pub fn length_m(&self) -> f64 {
        match self {
            Phase::FollowLane { length_m, .. }
            | Phase::SwitchLane { length_m, .. }
            | Phase::Sample { length_m, .. } => *length_m,
        }
    }

    pub fn duration_s(&self) -> f64 {
        match self {
            Phase::FollowLane { duration_s, .. }
            | Phase::SwitchLane { duration_s, .. }
            | Phase::Sample { duration_s, .. } => *duration_s,
        }
    }

    /// The controller that executes this phase.
    pub fn controller(&self) -> &'static str {
        match self {
            Phase::FollowLane { .. } => "MPC",
            Phase::SwitchLane { .. } => "PID",
            Phase::Sample { .. } => "arm",
        }
    }
}

/// Sums over the program.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Totals {
    pub samples: usize,
    pub planned: usize,
    pub skipped: usize,
    pub failed: usize,
    pub length_m: f64,
    pub duration_s: f64,
}

/// Builds a planner of a kind for a field, the mission's robot and its cost:
/// [`PlannerKind::build_for`], or a wrapper of it (the live run wraps planners to time them;
/// this module reads no clock itself).
pub type BuildPlanner<'b> = &'b dyn Fn(PlannerKind, &Field, &Robot, Cost) -> Box<dyn Planner>;

/// The planners a compilation uses, built once for its field.
struct Planners {
    built: Vec<(PlannerKind, Box<dyn Planner>)>,
    /// Replaces every planner the mission names (a replan with another planner).
    only: Option<PlannerKind>,
    /// The mission robot's time model, worked out once for the compilation.
    model: TimeModel,
}

impl Planners {
    fn new(mission: &Mission, only: Option<PlannerKind>, build: BuildPlanner<'_>) -> Planners {
        let mut kinds: Vec<PlannerKind> = match only {
            Some(kind) => vec![kind],
            None => std::iter::once(mission.planner)
                .chain(mission.samples.iter().filter_map(|s| s.planner))
                .collect(),
        };
        kinds.sort();
        kinds.dedup();
        let built =
            kinds.into_iter().map(|k| (k, build(k, &mission.field, &mission.robot, mission.cost)));
        Planners { built: built.collect(), only, model: TimeModel::of(&mission.robot) }
    }

    /// The kind that plans `sample` (`None`: the finish trip).
    fn kind(&self, mission: &Mission, sample: Option<&Sample>) -> PlannerKind {
        self.only.or(sample.and_then(|s| s.planner)).unwrap_or(mission.planner)
    }

    fn get(&self, kind: PlannerKind) -> &dyn Planner {
        // Every kind the compilation uses was built in `new`.
        self.built
            .iter()
            .find(|(k, _)| *k == kind)
            .map(|(_, p)| p.as_ref())
            .expect("Planners::new builds every planner the mission names")
    }
}

/// Compiles a mission into a program.
pub fn compile(mission: &Mission) -> Program {
    compile_part(mission, &Replan::all(mission))
}

/// Compiles what `what` names of a mission (a replan), with the planners as they are built.
pub fn compile_part(mission: &Mission, what: &Replan) -> Program {
    compile_with(mission, what, &|kind, field, robot, cost| kind.build_for(field, robot, cost))
}

/// Compiles what `what` names of a mission, with planners from `build`.
pub fn compile_with(mission: &Mission, what: &Replan, build: BuildPlanner<'_>) -> Program {
    let planners = Planners::new(mission, what.planner, build);
    let mut at = what.start;
    let mut steps = Vec::with_capacity(what.samples.len());
    let mut aborted_at = None;
    // `order fastest`: the tour's order, and the state each sample is taken from.
    let (toured, tour) = match mission.order {
        Order::Fastest => {
            let (order, report) = tour::fastest(mission, what);
            (Some(order), Some(report))
        }
        Order::AsListed | Order::Nearest => (None, None),
    };
    let mut states: Vec<Option<LanePose>> = vec![None; mission.samples.len()];
    // A deque: taking the first sample is O(1), so a listed mission compiles in linear time
    // (a Vec's remove(0) made 100,000 samples take a second of memmove).
    let mut remaining: std::collections::VecDeque<usize> = match &toured {
        Some(order) => order
            .iter()
            .map(|&(i, state)| {
                states[i] = state;
                i
            })
            .collect(),
        None => what.samples.iter().copied().collect(),
    };
    let mut waiting = sequence::Waiting::new(mission, &what.samples);
    while let Some(&first) = remaining.front() {
        let sample = &mission.samples[first];
        let (pick, result) = match mission.order {
            Order::AsListed => (0, plan_sample(&planners, mission, at, sample)),
            Order::Nearest => {
                let ready = |i: usize| waiting.ready(i);
                nearest(&planners, mission, at, remaining.make_contiguous(), &ready)
            }
            Order::Fastest => (0, plan_state(&planners, mission, at, sample, states[first])),
        };
        let Some(index) = remaining.remove(pick) else { break };
        waiting.done(index);
        let sample = &mission.samples[index];
        let planner = planners.kind(mission, Some(sample));
        let outcome = match result {
            Ok(plan) => {
                let trip = trip(&mission.field, &planners.model, at, plan, Some(sample));
                at = trip.end;
                Outcome::Planned(trip)
            }
            Err(e) if mission.on_unreachable == OnUnreachable::Skip => {
                Outcome::Skipped { why: e.to_string() }
            }
            Err(e) => {
                aborted_at = Some(index);
                Outcome::Failed { why: e.to_string() }
            }
        };
        steps.push(Step {
            sample: index,
            row: sample.row,
            y_m: sample.y_m,
            label: sample.label.clone(),
            planner,
            outcome,
        });
        if aborted_at.is_some() {
            break;
        }
    }
    let finish = match aborted_at {
        Some(_) => None,
        None => mission.finish_pose().and_then(|to| finish_trip(&planners, mission, at, to)),
    };
    let mut totals = Totals { samples: what.samples.len(), ..Totals::default() };
    for step in &steps {
        match &step.outcome {
            Outcome::Planned(t) => {
                totals.planned += 1;
                totals.length_m += t.length_m;
                totals.duration_s += t.duration_s;
            }
            Outcome::Skipped { .. } => totals.skipped += 1,
            Outcome::Failed { .. } => totals.failed += 1,
        }
    }
    if let Some(t) = &finish {
        totals.length_m += t.length_m;
        totals.duration_s += t.duration_s;
    }
    Program {
        mission: mission.name.clone(),
        field: mission.field.name().to_string(),
        planner: what.planner.unwrap_or(mission.planner),
        cost: mission.cost,
        steps,
        finish,
        tour,
        aborted_at,
        totals,
    }
}

fn plan_sample(
    planners: &Planners,
    mission: &Mission,
    at: LanePose,
    sample: &Sample,
) -> Result<Plan, PlanError> {
    let planner = planners.get(planners.kind(mission, Some(sample)));
    planner.plan_to(at, Destination::Sample(Goal { row: sample.row, y_m: sample.y_m }))
}

/// A plan to `sample` from the arm state the tour chose for it (the sample's own way when
/// its planner cannot plan to that state, or the tour left it out).
fn plan_state(
    planners: &Planners,
    mission: &Mission,
    at: LanePose,
    sample: &Sample,
    state: Option<LanePose>,
) -> Result<Plan, PlanError> {
    if let Some(state) = state {
        let planner = planners.get(planners.kind(mission, Some(sample)));
        if let Ok(plan) = planner.plan_to(at, Destination::Pose(state)) {
            return Ok(plan);
        }
    }
    plan_sample(planners, mission, at, sample)
}

/// The trip home (or to the finish pose). A finish the planner cannot reach is left out; the
/// analyzer has checked the pose, so this happens only behind blocks the planner cannot pass.
fn finish_trip(planners: &Planners, mission: &Mission, at: LanePose, to: LanePose) -> Option<Trip> {
    let plan =
        planners.get(planners.kind(mission, None)).plan_to(at, Destination::Pose(to)).ok()?;
    Some(trip(&mission.field, &planners.model, at, plan, None))
}

/// Greedy nearest-next: of the remaining samples, the one with the cheapest plan from `at`
/// in the mission's cost. Samples are tried in order of a lower bound on their cost (lateral
/// plus vertical distance to the nearer goal lane; over the forward speed, in time), and the
/// search stops once the bound exceeds the best plan found, so most steps plan only a few
/// samples. Ties go to the sample listed first. Only samples `ready` says may come next are
/// taken (the mission's sequences). Returns the position in `remaining`.
fn nearest(
    planners: &Planners,
    mission: &Mission,
    at: LanePose,
    remaining: &[usize],
    ready: &dyn Fn(usize) -> bool,
) -> (usize, Result<Plan, PlanError>) {
    let field = &mission.field;
    let per_metre = match mission.cost {
        Cost::Length => 1.0,
        Cost::Time => 1.0 / mission.robot.speed_mps.max(mission.robot.reverse_speed_mps),
    };
    let mut order: Vec<(f64, usize)> = remaining
        .iter()
        .enumerate()
        .filter(|&(_, &i)| ready(i))
        .map(|(pos, &i)| (lower_bound(field, at, &mission.samples[i]) * per_metre, pos))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(usize, f64, Plan)> = None;
    let mut first_error = None;
    for (bound, pos) in order {
        // Equal bounds go on: a tie goes to the sample listed first.
        if best.as_ref().is_some_and(|(_, cost, _)| bound > *cost) {
            break;
        }
        match plan_sample(planners, mission, at, &mission.samples[remaining[pos]]) {
            Ok(plan) => {
                let cost = plan_cost(mission, &planners.model, at, &plan);
                if best
                    .as_ref()
                    .is_none_or(|(best_pos, b, _)| cost < *b || (cost == *b && pos < *best_pos))
                {
                    best = Some((pos, cost, plan));
                }
            }
            Err(e) => {
                first_error.get_or_insert((pos, e));
            }
        }
    }
    match (best, first_error) {
        (Some((pos, _, plan)), _) => (pos, Ok(plan)),
        (None, Some((pos, e))) => (pos, Err(e)),
        // No sample is ready (the analyzer's sequences leave one always): the first listed.
        (None, None) => (0, plan_sample(planners, mission, at, &mission.samples[remaining[0]])),
    }
}

/// A plan's cost in the mission's terms: its metres, or the seconds the program estimates
/// for it from `at` by `model`, the mission robot's (the sample's dwell aside).
pub fn plan_cost(mission: &Mission, model: &TimeModel, at: LanePose, plan: &Plan) -> f64 {
    match mission.cost {
        Cost::Length => plan.length_m,
        Cost::Time => plan.time_s(model, &mission.field, at.heading),
    }
}

/// A lower bound on the length of any plan from `at` to `sample`.
pub fn lower_bound(field: &Field, at: LanePose, sample: &Sample) -> f64 {
    Goal { row: sample.row, y_m: sample.y_m }
        .arm_lanes(field)
        .map(|(lane, _)| {
            f64::from(lane.abs_diff(at.lane)) * field.row_spacing_m() + (at.y_m - sample.y_m).abs()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Turns a plan into phases with lengths and estimated durations (the time model's).
fn trip(
    field: &Field,
    model: &TimeModel,
    from: LanePose,
    plan: Plan,
    sample: Option<&Sample>,
) -> Trip {
    let mut phases = Vec::with_capacity(plan.legs.len() + 1);
    let mut end = from;
    for leg in &plan.legs {
        match *leg {
            Leg::Drive { lane, from_y_m, to_y_m, heading } => {
                let forward = leg.action()[1] == 0;
                let length_m = (to_y_m - from_y_m).abs();
                let direction = if forward { Direction::Forward } else { Direction::Reverse };
                phases.push(Phase::FollowLane {
                    lane,
                    from_y_m,
                    to_y_m,
                    heading,
                    direction,
                    length_m,
                    duration_s: leg.time_s(model, field, end.heading),
                });
                end = LanePose { lane, y_m: to_y_m, heading };
            }
            Leg::Cross { y_m, from_lane, to_lane, heading, ref via } => {
                let at = if y_m == 0.0 {
                    Crossing::Bottom
                } else if y_m == field.row_length_m() {
                    Crossing::Top
                } else {
                    Crossing::Alley(y_m)
                };
                let length_m = leg.length_m(field.row_spacing_m());
                let duration_s = leg.time_s(model, field, end.heading);
                phases.push(Phase::SwitchLane {
                    at,
                    y_m,
                    from_lane,
                    to_lane,
                    heading,
                    via: via.clone(),
                    length_m,
                    duration_s,
                });
                end = LanePose { lane: to_lane, y_m, heading };
            }
        }
    }
    if let Some(s) = sample {
        phases.push(Phase::Sample {
            row: s.row,
            y_m: s.y_m,
            label: s.label.clone(),
            dwell_s: model.dwell_s(),
            length_m: 0.0,
            duration_s: model.dwell_s(),
        });
    }
    let duration_s = phases.iter().map(Phase::duration_s).sum();
    Trip { length_m: plan.length_m, plan, phases, end, duration_s }
}
