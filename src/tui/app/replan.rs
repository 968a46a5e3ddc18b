//! The app's replan with the next planner (the `p` key): a candidate asked for, shown
//! against the plan in use, dropped once the run has gone past it, applied or kept.

use super::{App, Candidate, Overlay, REPLAN_LONGER_LIMIT, ReplanStep, RunCommand, RunState};
use crate::tui::text::{signed, signed_percent};
use crate::units::{duration, metres};

impl App {
    /// A replan candidate came from the run: show it, if it is still wanted.
    pub(super) fn candidate_came(&mut self, candidate: Box<Candidate>) {
        // Asked for and then closed with Esc: not wanted any more.
        if !matches!(self.replan, ReplanStep::Asked | ReplanStep::Shown(_)) {
            return;
        }
        let c = &candidate;
        let text = match &c.refused {
            Some(why) => format!("replan candidate: {why}"),
            None => {
                let dt_s = c.eta_s - c.current_eta_s;
                format!(
                    "replan candidate: {} {} against {} {} ({}, ETA {}); {}",
                    c.planner,
                    metres(c.length_m),
                    c.current,
                    metres(c.current_m),
                    signed_percent(c.longer_by()),
                    signed(dt_s.round(), duration(dt_s.abs())),
                    if c.much_longer() {
                        format!("much longer: y applies it, Esc keeps {}", c.current)
                    } else {
                        format!("p applies it, Esc keeps {}", c.current)
                    }
                )
            }
        };
        self.note(self.snapshot.time_s, text);
        self.replan = ReplanStep::Shown(candidate);
    }

    /// Drops a candidate the run has gone past (a replan or a finished sample since), and
    /// ends an applied replan once the run has carried it out.
    pub(super) fn replan_still_holds(&mut self) {
        let s = &self.snapshot;
        let why = match &self.replan {
            ReplanStep::Shown(c) if s.replans != c.replans => Some("the run replanned since"),
            ReplanStep::Shown(c) if s.samples_finished() > c.finished => {
                Some("a sample finished since")
            }
            ReplanStep::Applying { replans, .. } if s.replans > *replans => {
                self.replan = ReplanStep::Idle;
                None
            }
            _ => None,
        };
        if let Some(why) = why {
            self.note(s.time_s, format!("replan candidate dropped: {why}; p plans a new one"));
            self.replan = ReplanStep::Idle;
            if self.overlay == Overlay::Replan {
                self.overlay = Overlay::None;
            }
        }
    }

    /// `p`: ask for a candidate; with one shown, apply it.
    pub(super) fn replan_key(&mut self, key: &str, confirmed: bool) -> Vec<RunCommand> {
        // A candidate hidden behind another overlay is shown again, not applied unseen.
        if matches!(self.replan, ReplanStep::Shown(_)) && self.overlay != Overlay::Replan {
            self.overlay = Overlay::Replan;
            self.note_key(key, "the replan candidate again (p applies it, Esc closes it)");
            return Vec::new();
        }
        match &self.replan {
            ReplanStep::Idle => {
                self.replan = ReplanStep::Asked;
                self.overlay = Overlay::Replan;
                self.note_key(key, "replan preview with the next planner (nothing changes yet)");
                vec![RunCommand::PreviewReplan]
            }
            ReplanStep::Asked => {
                self.overlay = Overlay::Replan;
                self.ignored(key, "the replan candidate is still being planned");
                Vec::new()
            }
            ReplanStep::Shown(c) if c.refused.is_some() => {
                let why = c.refused.clone().unwrap_or_default();
                self.ignored(key, format!("nothing to apply: {why}"));
                Vec::new()
            }
            ReplanStep::Shown(c) if c.much_longer() && !confirmed => {
                let text = format!(
                    "{}'s plan is {}% longer than what is left of {}'s (the limit is {:.0}%); y applies it anyway, Esc keeps {}",
                    c.planner,
                    (100.0 * c.longer_by()).round(),
                    c.current,
                    100.0 * REPLAN_LONGER_LIMIT,
                    c.current
                );
                self.ignored(key, text);
                Vec::new()
            }
            ReplanStep::Shown(c) => {
                let (planner, current) = (c.planner.clone(), c.current.clone());
                let how = if self.state == RunState::Paused {
                    "carried out at rest; the run stays paused until space"
                } else {
                    "the robot stops first"
                };
                self.note_key(key, format!("replan with {planner} instead of {current} ({how})"));
                self.replan = ReplanStep::Applying { planner, replans: self.snapshot.replans };
                self.overlay = Overlay::None;
                vec![RunCommand::ReplanNextPlanner]
            }
            ReplanStep::Applying { planner, .. } => {
                let text = format!("the replan with {planner} is under way");
                self.ignored(key, text);
                Vec::new()
            }
        }
    }

    /// `b` with the replan box open: take the plan that keeps the budget, if it shows one.
    pub(super) fn fit_key(&mut self, key: &str) -> Vec<RunCommand> {
        let fit = match &self.replan {
            ReplanStep::Shown(c) if self.overlay == Overlay::Replan => c.fit.as_ref(),
            _ => None,
        };
        let Some(fit) = fit else {
            self.ignored(key, "the replan box (p) shows no plan that keeps the budget");
            return Vec::new();
        };
        let samples: Vec<String> = fit.left_out.iter().map(|(i, _)| i.to_string()).collect();
        let how = if self.state == RunState::Paused {
            "carried out at rest; the run stays paused until space"
        } else {
            "the robot stops first"
        };
        let text = format!("keep the budget: leave out samples {} ({how})", samples.join(", "));
        self.note_key(key, text);
        self.replan = ReplanStep::Applying {
            planner: self.snapshot.planner.clone(),
            replans: self.snapshot.replans,
        };
        self.overlay = Overlay::None;
        vec![RunCommand::FitBudget]
    }

    /// Esc or `n` with the replan box open: the plan in use stays.
    pub(super) fn keep_plan(&mut self, key: &str) {
        let what = match &self.replan {
            ReplanStep::Asked => "the replan candidate is not wanted any more",
            _ => "the replan candidate was not applied",
        };
        self.note_key(key, format!("{what}; {} stays", self.snapshot.planner));
        self.replan = ReplanStep::Idle;
        self.overlay = Overlay::None;
    }
}
