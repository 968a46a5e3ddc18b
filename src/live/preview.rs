//! A replan candidate, computed to be shown and never applied: what the next planner would
//! plan from where the runner would start the replan, against what is left of the plan in
//! use, under the runner's own replan policy.

use super::snapshot::{budget_left, lane_at, map_x, path_of, phase_left, remaining};
use crate::mission::Mission;
use crate::planner::{Heading, LanePose, Leg};
use crate::program::{self, BudgetLeft, Outcome, Phase, Replan};
use crate::sim::Status;

/// A replan computed to be shown, not applied (the `p` key's first press): what the next
/// planner would plan from where the robot is, against what is left of the plan in use.
/// Computing it changes nothing in the run, its journal or its replay.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Candidate {
    /// The planner in use, and the one a replan asks for.
    pub current: String,
    pub planner: String,
    /// When it was computed; the replans by then and the samples finished before it starts
    /// (a replan since, or another sample finished, makes it stale).
    pub time_s: f64,
    pub replans: usize,
    pub finished: usize,
    /// The samples a replan plans again, and how many of them each plan reaches.
    pub samples: usize,
    pub current_planned: usize,
    pub planned: usize,
    /// Metres and ETA: what is left of the plan in use, and the candidate's from here.
    pub current_m: f64,
    pub current_eta_s: f64,
    pub length_m: f64,
    pub eta_s: f64,
    /// Why a replan would not take it (it reaches fewer samples; nothing is left to plan).
    pub refused: Option<String>,
    /// Wall time the candidate took to plan.
    pub compute_ms: f64,
    /// Its path on the map, as [`Snapshot::path`].
    pub path: Vec<(f64, f64)>,
    /// When the plan in use passes the mission's budget: the plan that keeps it.
    pub fit: Option<Fit>,
}

/// The plan that keeps the budget, with the planner in use: the samples left out (as
/// `furrow check` picks them, [`program::over_budget_from`]) and what the rest takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The samples left out: the mission's number (from 1) and label.
    pub left_out: Vec<(usize, Option<String>)>,
    pub planned: usize,
    pub length_m: f64,
    pub eta_s: f64,
    /// The budget against this plan's finish.
    pub budget: BudgetLeft,
}

impl Candidate {
    /// How much longer than what is left of the plan in use, as a fraction (0.25: 25%).
    pub fn longer_by(&self) -> f64 {
        (self.length_m - self.current_m) / self.current_m.max(1.0)
    }
}

/// What a replan with the next planner would give now (see [`Candidate`]): from where the
/// runner would start it (the robot's place in a lane; the end of a row switch, which is
/// finished first; the end of the trip at its sample) over the samples it would plan.
pub(super) fn candidate(mission: &Mission, status: &Status<'_>, replans: usize) -> Candidate {
    let program = status.program;
    let field = &mission.field;
    let current = program.planner;
    let asked = program::next_planner(current, field, &mission.robot);
    let (current_m, current_s) = remaining(status);
    let mut c = Candidate {
        current: current.to_string(),
        planner: asked.to_string(),
        time_s: status.time_s,
        replans,
        finished: status.samples.len(),
        current_m,
        current_eta_s: status.time_s + current_s,
        ..Candidate::default()
    };
    let trip = status.trip();
    let phase = trip.zip(status.phase).and_then(|(t, n)| Some((t, n, t.phases.get(n)?)));
    let pose = status.pose;
    let here = LanePose {
        lane: lane_at(field, pose.x_m),
        y_m: pose.y_m.clamp(0.0, field.row_length_m()),
        heading: if pose.yaw_rad.sin() >= 0.0 { Heading::Up } else { Heading::Down },
    };
    // Where the replan starts, the first step it plans again, and what is driven before it.
    let (start, first, lead_m, lead_s, mut path) = match phase {
        Some((_, _, Phase::FollowLane { lane, heading, .. })) => {
            let start = LanePose { lane: *lane, y_m: here.y_m, heading: *heading };
            (start, status.next, 0.0, 0.0, vec![(map_x(*lane), pose.y_m)])
        }
        Some((trip, n, p @ Phase::SwitchLane { to_lane, y_m: y, heading, .. })) => {
            let left = phase_left(status, p);
            let mut path = vec![(map_x(here.lane), pose.y_m)];
            path_of(trip, n, true, field.row_spacing_m(), &mut path);
            path.truncate(path.len().min(2 + trip.plan.legs.get(n).map_or(0, via_len)));
            let start = LanePose { lane: *to_lane, y_m: *y, heading: *heading };
            (start, status.next, p.length_m() * left, p.duration_s() * left, path)
        }
        Some((trip, n, p @ Phase::Sample { .. })) if n + 1 == trip.phases.len() => {
            // The sample being taken is finished before the replan.
            c.finished += 1;
            let left = phase_left(status, p);
            let path = vec![(map_x(trip.end.lane), trip.end.y_m)];
            (trip.end, status.next + 1, 0.0, p.duration_s() * left, path)
        }
        _ => (here, status.next, 0.0, 0.0, vec![(map_x(here.lane), pose.y_m)]),
    };
    let rest =
        if status.on_finish { &[][..] } else { program.steps.get(first..).unwrap_or_default() };
    let mut samples: Vec<usize> = rest.iter().map(|s| s.sample).collect();
    samples.sort_unstable();
    c.samples = samples.len();
    c.current_planned = rest.iter().filter(|s| matches!(s.outcome, Outcome::Planned(_))).count();
    if samples.is_empty() {
        c.refused = Some("no sample is left to replan".to_string());
        return c;
    }
    if budget_left(mission, status).is_some_and(|b| b.over()) {
        let lead = (status.time_s + lead_s, status.driven_m + lead_m);
        let what = Replan { start, samples: samples.clone(), planner: Some(current) };
        c.fit = fit(mission, &what, lead).map(|f| Fit { length_m: lead_m + f.length_m, ..f });
    }
    if asked == current {
        c.refused = Some(format!("no other planner can plan on field {}", field.name()));
        return c;
    }
    let what = Replan { start, samples, planner: Some(asked) };
    let planned = program::compile_part(mission, &what);
    let t = &planned.totals;
    c.planned = t.planned;
    c.length_m = lead_m + t.length_m;
    c.eta_s = status.time_s + lead_s + t.duration_s;
    for step in &planned.steps {
        if let Outcome::Planned(trip) = &step.outcome {
            path_of(trip, 0, false, field.row_spacing_m(), &mut path);
        }
    }
    if let Some(finish) = &planned.finish {
        path_of(finish, 0, false, field.row_spacing_m(), &mut path);
    }
    c.path = path;
    // The runner's policy: a replan that plans fewer samples is refused.
    if let Some(fewer) = program::fewer_samples(&planned, asked, current, c.current_planned) {
        c.refused = Some(format!("{fewer}; a replan keeps {current}"));
    }
    c
}

fn via_len(leg: &Leg) -> usize {
    match leg {
        Leg::Cross { via, .. } => via.len(),
        Leg::Drive { .. } => 0,
    }
}

/// The plan that keeps the budget from `what.start`, reached with `(seconds, metres)` of the
/// run gone ([`program::keep_budget`], what the runner's [`crate::sim::Directive::Fit`]
/// plans there). `None` when the rest fits as it is.
fn fit(mission: &Mission, what: &Replan, (time_s, driven_m): (f64, f64)) -> Option<Fit> {
    let rest = program::compile_part(mission, what);
    let used = program::used_of(mission.budget?, time_s, driven_m);
    let (left_out, kept) = program::keep_budget(mission, &rest, what, used, &mut |r| {
        program::compile_part(mission, r)
    })?;
    let t = &kept.totals;
    let budget = BudgetLeft::of(mission, (time_s, driven_m), (t.duration_s, t.length_m))?;
    let left_out = left_out
        .iter()
        .map(|&i| (i + 1, mission.samples.get(i).and_then(|s| s.label.clone())))
        .collect();
    let eta_s = time_s + t.duration_s;
    Some(Fit { left_out, planned: t.planned, length_m: t.length_m, eta_s, budget })
}
