//! The planners of a live run, timed call by call (the program module reads no clock), and
//! their tallies per planner for the UI.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::field::Field;
use crate::planner::{Cost, Destination, LanePose, Plan, PlanError, Planner, PlannerKind};
use crate::robot::Robot;

/// One planner's calls in a run: how many, how many planned, and their times.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanTally {
    pub planner: String,
    pub calls: usize,
    pub ok: usize,
    pub last_us: f64,
    pub mean_us: f64,
    pub max_us: f64,
}

/// Planning calls and their times, per planner, shared by the timed planners of a run.
#[derive(Debug, Clone, Default)]
pub(super) struct PlanStats {
    /// In the order the planners were first called.
    planners: Vec<(PlannerKind, Tally)>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    calls: usize,
    ok: usize,
    last_us: f64,
    total_us: f64,
    max_us: f64,
}

impl PlanStats {
    fn add(&mut self, kind: PlannerKind, ok: bool, us: f64) {
        let at = match self.planners.iter().position(|(k, _)| *k == kind) {
            Some(at) => at,
            None => {
                self.planners.push((kind, Tally::default()));
                self.planners.len() - 1
            }
        };
        let t = &mut self.planners[at].1;
        t.calls += 1;
        t.ok += usize::from(ok);
        t.last_us = us;
        t.total_us += us;
        t.max_us = t.max_us.max(us);
    }

    pub(super) fn tallies(&self) -> Vec<PlanTally> {
        self.planners
            .iter()
            .map(|(kind, t)| PlanTally {
                planner: kind.name().to_string(),
                calls: t.calls,
                ok: t.ok,
                last_us: t.last_us,
                mean_us: if t.calls == 0 { 0.0 } else { t.total_us / t.calls as f64 },
                max_us: t.max_us,
            })
            .collect()
    }
}

/// A planner that times every call (the program module reads no clock).
struct Timed {
    inner: Box<dyn Planner>,
    stats: Arc<Mutex<PlanStats>>,
}

impl Planner for Timed {
    fn kind(&self) -> PlannerKind {
        self.inner.kind()
    }

    fn cost(&self) -> Cost {
        self.inner.cost()
    }

    fn plan_to(&self, start: LanePose, dest: Destination) -> Result<Plan, PlanError> {
        let started = Instant::now();
        let result = self.inner.plan_to(start, dest);
        let us = started.elapsed().as_secs_f64() * 1e6;
        if let Ok(mut s) = self.stats.lock() {
            s.add(self.inner.kind(), result.is_ok(), us);
        }
        result
    }
}

pub(super) fn timed(
    stats: Arc<Mutex<PlanStats>>,
) -> impl Fn(PlannerKind, &Field, &Robot, Cost) -> Box<dyn Planner> {
    move |kind, field, robot, cost| {
        Box::new(Timed { inner: kind.build_for(field, robot, cost), stats: stats.clone() })
    }
}
