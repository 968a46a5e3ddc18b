//! A mission's budget against its program: whether the program keeps it and, when it does
//! not, which samples fit (in the program's order, each from the side it is planned from).

use super::{Outcome, Program, Replan};
use crate::mission::{Budget, Mission};
use crate::planner::tour::{self, Matrix, TourProblem};
use crate::planner::{Cost, LanePose};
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

/// A budget part way through a run: what is used of it and what the rest of the program
/// takes (seconds or metres, as the budget), so the finish it projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetLeft {
    pub budget: Budget,
    /// Used so far: the run's time, or the metres driven.
    pub used: f64,
    /// What the rest of the program in use takes.
    pub needed: f64,
}

impl BudgetLeft {
    /// `mission`'s budget, `used_s` seconds and `driven_m` metres into a run whose program
    /// in use takes `needed_s` and `needed_m` more; `None` without a budget.
    pub fn of(
        mission: &Mission,
        (used_s, driven_m): (f64, f64),
        (needed_s, needed_m): (f64, f64),
    ) -> Option<BudgetLeft> {
        let budget = mission.budget?;
        let needed = match budget {
            Budget::DurationS(_) => needed_s,
            Budget::LengthM(_) => needed_m,
        };
        Some(BudgetLeft { budget, used: used_of(budget, used_s, driven_m), needed })
    }

    /// The budget's limit, in seconds or metres.
    pub fn limit(&self) -> f64 {
        self.budget.limit()
    }

    /// Where the program in use finishes against the budget: its time (or length) at the
    /// finish.
    pub fn projected(&self) -> f64 {
        self.used + self.needed
    }

    /// The projected finish passes the budget.
    pub fn over(&self) -> bool {
        self.projected() > self.limit()
    }

    /// For a person: `budget 45 min: ETA 31 min 10 s, 13 min 50 s to spare`, or `budget
    /// 1,500 m: 1,712 m at the finish, 212 m over`.
    pub fn words(&self) -> String {
        let finish = match self.budget {
            Budget::DurationS(_) => format!("ETA {}", self.say(self.projected())),
            Budget::LengthM(_) => format!("{} at the finish", self.say(self.projected())),
        };
        format!("budget {}: {finish}, {}", self.say(self.limit()), self.margin())
    }

    /// What the projected finish leaves of the budget: `13 min 50 s to spare`, `212 m over`.
    pub fn margin(&self) -> String {
        let (limit, projected) = (self.limit(), self.projected());
        if self.over() {
            format!("{} over", self.say(projected - limit))
        } else {
            format!("{} to spare", self.say(limit - projected))
        }
    }

    fn say(&self, value: f64) -> String {
        in_units(self.budget, value)
    }
}

/// A time or a length, as `budget` is: `3 min 00 s`, `1,500 m`.
pub fn in_units(budget: Budget, value: f64) -> String {
    match budget {
        Budget::DurationS(_) => crate::units::duration(value),
        Budget::LengthM(_) => crate::units::metres(value),
    }
}

/// What a run has used of `budget`: its time `time_s`, or the metres `driven_m`.
pub fn used_of(budget: Budget, time_s: f64, driven_m: f64) -> f64 {
    match budget {
        Budget::DurationS(_) => time_s,
        Budget::LengthM(_) => driven_m,
    }
}

/// The rest of a run that keeps `mission`'s budget, `used` of it gone: of `rest` (the
/// samples `what` names, planned from `what.start`), the samples the budget cannot hold, as
/// [`over_budget_from`] picks them, and the others planned again by `compile` (the samples
/// no plan reaches stay in, to be reported as the program reports them). `None` when the
/// budget holds them all.
pub fn keep_budget(
    mission: &Mission,
    rest: &Program,
    what: &Replan,
    used: f64,
    compile: &mut dyn FnMut(&Replan) -> Program,
) -> Option<(Vec<usize>, Program)> {
    let over = over_budget_from(mission, rest, what.start, used)?;
    if over.left_out.is_empty() {
        return None;
    }
    let samples = what.samples.iter().copied().filter(|i| !over.left_out.contains(i)).collect();
    let kept = compile(&Replan { samples, ..what.clone() });
    Some((over.left_out, kept))
}

/// Whether `program` is over `mission`'s budget, and what fits: the planned samples, by
/// the fastest (or shortest) ways between them, the least useful left out first
/// ([`tour::fit`]).
pub fn over_budget(mission: &Mission, program: &Program) -> Option<OverBudget> {
    over_budget_from(mission, program, mission.start, 0.0)
}

/// [`over_budget`] part way through a run: `program` is the rest, planned from `start`,
/// with `used` of the budget (seconds of the run, or metres driven) gone; what fits is what
/// the rest of the budget holds, and `needed` is the finish the program projects.
pub fn over_budget_from(
    mission: &Mission,
    program: &Program,
    start: LanePose,
    used: f64,
) -> Option<OverBudget> {
    let budget = mission.budget?;
    let (rest, limit, cost, per_visit) = match budget {
        Budget::DurationS(s) => (program.totals.duration_s, s, Cost::Time, mission.robot.dwell_s),
        Budget::LengthM(m) => (program.totals.length_m, m, Cost::Length, 0.0),
    };
    let needed = used + rest;
    if needed <= limit {
        return None;
    }
    let limit = (limit - used).max(0.0);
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
        start,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_part_way_says_the_finish_against_it_and_the_margin() {
        let time = BudgetLeft { budget: Budget::DurationS(2700.0), used: 600.0, needed: 1270.0 };
        assert!(!time.over());
        assert_eq!(time.words(), "budget 45 min 00 s: ETA 31 min 10 s, 13 min 50 s to spare");
        let late = BudgetLeft { needed: 2220.0, ..time };
        assert!(late.over());
        assert_eq!(late.margin(), "2 min 00 s over");
        let length = BudgetLeft { budget: Budget::LengthM(1500.0), used: 700.0, needed: 1012.0 };
        assert_eq!(length.words(), "budget 1,500 m: 1,712 m at the finish, 212 m over");
        // Exactly on the budget is within it.
        assert!(!BudgetLeft { needed: 2100.0, ..time }.over());
    }
}
