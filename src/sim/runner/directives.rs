//! The operator's directives: taken at a tick, a pause held at rest, and a skip or replan
//! carried out where the robot stands (the replan policy is the program's).

use crate::program::{self, Outcome, Program, Replan};

use super::protocol::{Directive, Event, ReplanReport};
use super::{Runner, SampleStatus, Supervisor, Taking, Vehicle};

impl<V: Vehicle + ?Sized, S: Supervisor> Runner<'_, V, S> {
    /// Records a directive; the phases carry it out at their next safe point.
    pub(super) fn take(&mut self, directive: Directive) {
        let time_s = self.vehicle.time_s();
        let held = self.s.op.paused;
        self.emit(Event::Operator { tick: self.s.cursor.tick, time_s, held, directive });
        // A new pace changes no time of the run's own; anything else may stop or redirect it.
        if !matches!(directive, Directive::Speed { .. }) {
            self.s.op.disturbances += 1;
        }
        let pending = &mut self.s.op.pending;
        match directive {
            Directive::Pause => pending.pause = true,
            Directive::Resume | Directive::Speed { .. } => {}
            // On the way to the finish there is no sample left to skip or replan.
            Directive::Skip | Directive::Replan | Directive::Fit if self.s.cursor.on_finish => {}
            Directive::Skip => pending.skip = true,
            Directive::Replan => pending.replan = true,
            Directive::Fit => pending.fit = true,
            Directive::Detach { why } => pending.detach = Some(why),
        }
    }

    /// Waits, at rest, until the operator resumes or leaves. A skip or replan taken while
    /// paused is carried out at the next safe point and the run stays paused: only a resume
    /// drives on (`Operator::hold_after` says a hold must follow the redirect). While
    /// waiting, the vehicle's link is read again whenever the supervisor asks nothing, so
    /// the operator sees a link or a localisation that changes during the pause.
    pub(super) fn hold(&mut self) {
        self.s.op.paused = true;
        loop {
            self.s.link = self.vehicle.link();
            let status = self.s.status(&*self.vehicle);
            let Some(directive) = self.sup.wait(&status) else { continue };
            self.take(directive);
            match directive {
                Directive::Pause | Directive::Speed { .. } => {}
                // Nothing to skip or replan on the way to the finish: still paused.
                Directive::Skip | Directive::Replan | Directive::Fit if self.s.cursor.on_finish => {
                }
                // Still paused while it is carried out (what the operator is shown), and held
                // again after it.
                Directive::Skip | Directive::Replan | Directive::Fit => {
                    self.s.op.hold_after = true;
                    self.s.op.pending.pause = false;
                    return;
                }
                Directive::Resume => {
                    self.s.op.hold_after = false;
                    // A fault still there after the resume is reported again; the estimate
                    // is taken as it is now (the operator has seen the robot).
                    self.s.op.fault = None;
                    self.s.watch.reset();
                    break;
                }
                Directive::Detach { .. } => break,
            }
        }
        self.s.op.paused = false;
        self.s.op.pending.pause = false;
    }

    /// Holds until the operator resumes, however many skips or replans come meanwhile: for
    /// where a skip or replan cannot be carried out yet (inside a row switch).
    pub(super) fn hold_until_resumed(&mut self) {
        self.hold();
        while self.s.op.hold_after && self.s.op.pending.detach.is_none() {
            self.hold();
        }
    }

    /// Carries out a pending skip, replan or fit: the robot is at rest at `State::at`.
    pub(super) fn redirect(&mut self) {
        let pending = &mut self.s.op.pending;
        let (skip, replan, fit) = (pending.skip, pending.replan, pending.fit);
        (pending.skip, pending.replan, pending.fit) = (false, false, false);
        if skip && let Some(step) = self.s.cursor.program.steps.get(self.s.cursor.next).cloned() {
            self.finish_sample(
                &step,
                SampleStatus::Skipped { why: "skipped by the operator".into() },
                Taking::default(),
            );
        }
        let rest = &self.s.cursor.program.steps
            [self.s.cursor.next.min(self.s.cursor.program.steps.len())..];
        let mut samples: Vec<usize> = rest.iter().map(|s| s.sample).collect();
        samples.sort_unstable();
        let before = rest.iter().filter(|s| matches!(s.outcome, Outcome::Planned(_))).count();
        let current = self.s.op.planner.unwrap_or(self.s.cursor.program.planner);
        let (reason, asked) = if replan {
            (
                "the operator asked for the next planner",
                Some(program::next_planner(current, &self.mission.field, &self.mission.robot)),
            )
        } else if fit {
            ("the operator asked to keep the budget", self.s.op.planner)
        } else {
            ("the operator skipped a sample", self.s.op.planner)
        };
        let what = Replan { start: self.s.cursor.at, samples, planner: asked };
        let mut program = self.sup.replan(self.mission, &what);
        let mut refused = None;
        // The replan policy (`program::fewer_samples`): never a plan of fewer samples.
        if replan
            && let Some(fewer) = program::fewer_samples(&program, program.planner, current, before)
        {
            refused = Some(format!("{fewer}; keeping {current}"));
            program = self
                .sup
                .replan(self.mission, &Replan { planner: self.s.op.planner, ..what.clone() });
        } else if replan {
            self.s.op.planner = asked;
        }
        if fit {
            match self.leave_out_for_budget(&program, &what) {
                Some(kept) => program = kept,
                None => refused = Some("the plan keeps the budget; nothing left out".into()),
            }
        }
        let replan = ReplanReport {
            reason,
            asked: asked.unwrap_or(current),
            planner: self.s.op.planner.unwrap_or(program.planner),
            samples: program.totals.samples,
            planned: program.totals.planned,
            length_m: program.totals.length_m,
            refused,
        };
        self.s.cursor.program = program;
        self.s.cursor.next = 0;
        self.s.measure.replans += 1;
        let time_s = self.vehicle.time_s();
        self.emit(Event::Replanned { time_s, replan });
    }

    /// The rest of the run within the mission's budget ([`program::keep_budget`]): the
    /// samples of `planned` (the rest, planned from here as `what`) that what is left of it
    /// cannot hold are finished as skipped, and the others planned again; `None` when the
    /// budget holds them all.
    fn leave_out_for_budget(&mut self, planned: &Program, what: &Replan) -> Option<Program> {
        let budget = self.mission.budget?;
        let used = program::used_of(budget, self.vehicle.time_s(), self.s.measure.driven_m);
        let (mission, sup) = (self.mission, &mut self.sup);
        let (left_out, kept) =
            program::keep_budget(mission, planned, what, used, &mut |r| sup.replan(mission, r))?;
        let why =
            format!("left out to keep the budget of {}", program::in_units(budget, budget.limit()));
        for sample in left_out {
            if let Some(step) = planned.steps.iter().find(|s| s.sample == sample).cloned() {
                self.finish_sample(
                    &step,
                    SampleStatus::Skipped { why: why.clone() },
                    Taking::default(),
                );
            }
        }
        Some(kept)
    }
}
