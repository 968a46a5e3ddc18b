//! A mission's budget against its program: whether the program keeps it and, when it does
//! not, which samples fit (in the program's order, each from the side it is planned from).

use super::{Outcome, Program};
use crate::mission::{Budget, Mission};
use crate::planner::Cost;
use crate::planner::tour::{self, Matrix, TourProblem};
use crate::timing::ESTIMATE_TOLERANCE;

/// A program over its mission's budget.
#[derive(Debug, Clone, PartialEq)]
pub struct OverBudget {
    /// What the program takes (seconds or metres, as the budget) and the budget.
    pub needed: f64,
    pub budget: Budget,
    /// The samples (indices into the mission's) that fit, in the program's order, and
    /// those left out.
    pub fit: Vec<usize>,
    pub left_out: Vec<usize>,
}

/// The mission's budget and what `program` leaves of it, for a person: `budget 45 min, 13 min
/// 50 s left` or `budget 1,500 m, 212 m over`; `None` without a budget.
pub fn budget_words(mission: &Mission, program: &Program) -> Option<String> {
    let (limit, needed, say): (f64, f64, fn(f64) -> String) = match mission.budget? {
        Budget::DurationS(s) => (s, program.totals.duration_s, crate::units::duration),
        Budget::LengthM(m) => (m, program.totals.length_m, crate::units::metres),
    };
    let left = if needed <= limit {
        format!("{} left", say(limit - needed))
    } else {
        format!("{} over", say(needed - limit))
    };
    Some(format!("budget {}, {left}", say(limit)))
}

/// Whether `program` keeps `mission`'s time budget by less than the estimate's own
/// tolerance ([`ESTIMATE_TOLERANCE`]): what it takes and the budget, in seconds. A budget in
/// metres is exact, and one the program is over is [`over_budget`]'s.
pub fn near_budget(mission: &Mission, program: &Program) -> Option<(f64, f64)> {
    let Some(Budget::DurationS(limit_s)) = mission.budget else { return None };
    let needed_s = program.totals.duration_s;
    (needed_s <= limit_s && needed_s > limit_s * (1.0 - ESTIMATE_TOLERANCE))
        .then_some((needed_s, limit_s))
}

/// Whether `program` is over `mission`'s budget, and what fits: the planned samples, by
/// the fastest (or shortest) ways between them, the least useful left out first
/// ([`tour::fit`]).
pub fn over_budget(mission: &Mission, program: &Program) -> Option<OverBudget> {
    let budget = mission.budget?;
    let (needed, limit, cost, per_visit) = match budget {
        Budget::DurationS(s) => (program.totals.duration_s, s, Cost::Time, mission.robot.dwell_s),
        Budget::LengthM(m) => (program.totals.length_m, m, Cost::Length, 0.0),
    };
    if needed <= limit {
        return None;
    }
    let planned: Vec<(usize, crate::planner::LanePose)> = program
        .steps
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some((s.sample, trip.end)),
            _ => None,
        })
        .collect();
    if planned.len() > tour::MOST_SAMPLES {
        // Too many for a matrix: the longest first stretch of the program that fits.
        let mut so_far = 0.0;
        let cost_of = |t: &super::Trip| match budget {
            Budget::DurationS(_) => t.duration_s,
            Budget::LengthM(_) => t.length_m,
        };
        let trips = program.steps.iter().filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(cost_of(trip)),
            _ => None,
        });
        let keep = trips.take_while(|c| {
            so_far += c;
            so_far <= limit
        });
        let fit: Vec<usize> = planned.iter().zip(keep).map(|(&(i, _), _)| i).collect();
        let left_out = planned[fit.len()..].iter().map(|&(i, _)| i).collect();
        return Some(OverBudget { needed, budget, fit, left_out });
    }
    let problem = TourProblem {
        start: mission.start,
        groups: planned.iter().map(|&(_, end)| vec![end]).collect(),
        finish: mission.finish_pose(),
        sequences: Vec::new(),
    };
    let matrix = Matrix::build(&mission.field, &mission.robot, cost, &problem);
    let kept = tour::fit(&matrix, limit, per_visit);
    let fit: Vec<usize> = kept.iter().map(|&g| planned[g].0).collect();
    let mut kept = vec![false; mission.samples.len()];
    for &i in &fit {
        kept[i] = true;
    }
    let left_out = planned.iter().map(|&(i, _)| i).filter(|&i| !kept[i]).collect();
    Some(OverBudget { needed, budget, fit, left_out })
}
