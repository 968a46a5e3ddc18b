//! The supervisor of a live run: paces the runner to `speed` times real time (sleeping on the
//! command channel, so commands land at once), turns the operator's commands into
//! directives, journals every event, replays a resumed journal's directives at their ticks,
//! and publishes snapshots and log lines.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::preview::candidate;
use super::snapshot::{Seen, budget_left, snapshot};
use super::timing::{PlanStats, timed};
use super::{AfterReplay, Candidate, Finished, LiveOptions, RunCommand, Update};
use crate::mission::Mission;
use crate::program::{self, BudgetLeft, Program, Replan};
use crate::sim::journal::{Journal, JournalError, OperatorLine};
use crate::sim::{Detach, Directive, Event, Report, Status, Supervisor, event_line};

/// How often a paused run looks at a real robot's link again, to show it as it changes.
const LINK_REFRESH: Duration = Duration::from_millis(250);

/// The supervisor of a live run.
pub(super) struct Live<'m, W> {
    mission: &'m Mission,
    journal: Journal,
    journal_error: Option<JournalError>,
    /// The earlier run's directives, while its journal is replayed.
    script: VecDeque<OperatorLine>,
    /// The replay's end has been acted on (`after_replay`).
    replay_over: bool,
    /// The replay's last directive was a pause.
    paused_by_script: bool,
    /// The replay ended paused and nobody is there to resume it: resume at the next wait.
    resume_on_wait: bool,
    /// A journal error has detached the run.
    left_for_journal: bool,
    options: LiveOptions,
    inbox: Receiver<RunCommand>,
    /// Commands received while pacing, for the next tick.
    queued: VecDeque<RunCommand>,
    watch: W,
    stats: Arc<Mutex<PlanStats>>,
    /// Wall clock and run time at which the pace was last set.
    anchor: Option<(Instant, f64)>,
    /// The tick last paced.
    paced_tick: Option<u64>,
    published: Option<Instant>,
    /// The tick of the last stop shown paused, and the link shown then.
    paused_shown: Option<u64>,
    paused_link: Option<crate::sim::LinkState>,
    frame: Duration,
    seen: Seen,
    /// A replan candidate computed, for the next snapshot.
    candidate: Option<Box<Candidate>>,
    /// The projected finish has passed the budget and the operator was told, with the
    /// replans by then (until it is back within it).
    over_budget_told: Option<usize>,
}

impl<'m, W: FnMut(Update)> Live<'m, W> {
    /// Tells the watcher the run ended: its report, and whether the journal kept up.
    pub(super) fn finish(mut self, report: &Report) {
        // The records are completed even after a journal error: what they hold is kept.
        let finished = self.journal.finish_recording();
        let journal_error = self.journal_error.take().or(finished.err()).map(|e| e.to_string());
        let finished = Finished { report: report.clone(), journal_error };
        (self.watch)(Update::Finished(Box::new(finished)));
    }

    pub(super) fn new(
        mission: &'m Mission,
        journal: Journal,
        options: LiveOptions,
        inbox: Receiver<RunCommand>,
        watch: W,
        stats: Arc<Mutex<PlanStats>>,
    ) -> Self {
        let script = journal.script().into();
        let replay_over = !journal.replaying();
        Live {
            mission,
            journal,
            journal_error: None,
            script,
            replay_over,
            paused_by_script: false,
            resume_on_wait: false,
            left_for_journal: false,
            options,
            inbox,
            queued: VecDeque::new(),
            watch,
            stats,
            anchor: None,
            paced_tick: None,
            published: None,
            paused_shown: None,
            paused_link: None,
            frame: Duration::from_secs_f64(1.0 / options.fps.clamp(0.1, 1000.0)),
            seen: Seen::default(),
            candidate: None,
            over_budget_told: None,
        }
    }

    fn replaying(&self) -> bool {
        self.journal_error.is_none() && self.journal.replaying()
    }

    /// The directive for an operator's command, re-anchoring the pace where it changes.
    fn directive(&mut self, command: RunCommand) -> Directive {
        match command {
            RunCommand::Pause => Directive::Pause,
            RunCommand::Resume => Directive::Resume,
            RunCommand::SetSpeed(speed) => {
                self.options.speed = speed.max(0.0);
                self.anchor = None;
                Directive::Speed { speed }
            }
            RunCommand::SkipSample => Directive::Skip,
            RunCommand::ReplanNextPlanner => Directive::Replan,
            RunCommand::FitBudget => Directive::Fit,
            // `command`, `pace` and `wait` answer previews; no directive is taken for one.
            RunCommand::PreviewReplan => unreachable!("a preview is answered, not directed"),
            RunCommand::Detach(why) => Directive::Detach { why },
        }
    }

    /// Sleeps until the tick's end (a dwell's included) is due on the wall clock, taking
    /// commands meanwhile (the first one ends the sleep).
    fn pace(&mut self, status: &Status<'_>) {
        if self.options.speed <= 0.0 {
            return;
        }
        let (wall, run) = *self.anchor.get_or_insert((Instant::now(), status.time_s));
        let ahead_s = (status.tick_end_s - run).max(0.0) / self.options.speed;
        let due = wall + Duration::from_secs_f64(ahead_s);
        while self.queued.is_empty() {
            let now = Instant::now();
            if now >= due {
                break;
            }
            self.publish(status, false);
            match self.inbox.recv_timeout((due - now).min(self.frame)) {
                Ok(RunCommand::PreviewReplan) => self.preview(status),
                Ok(command) => self.queued.push_back(command),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
    }

    /// The replay is over: say so, and when it ended paused with no operator to ask, go on
    /// at the next wait.
    fn replay_ended(&mut self, status: &Status<'_>, paused: bool) {
        self.replay_over = true;
        let text = format!(
            "resumed: the journal was replayed ({} of {} samples finished{})",
            status.samples.len(),
            self.mission.samples.len(),
            if paused { "; it was left paused here" } else { "" }
        );
        (self.watch)(Update::Log(status.time_s, text));
        self.resume_on_wait = paused && self.options.after_replay == AfterReplay::Go;
    }

    /// Sends a snapshot, at most once a frame unless forced.
    fn publish(&mut self, status: &Status<'_>, force: bool) {
        if !force && self.published.is_some_and(|at| at.elapsed() < self.frame) {
            return;
        }
        self.published = Some(Instant::now());
        let stats = self.stats.lock().map(|s| s.clone()).unwrap_or_default();
        let mut snapshot = snapshot(self.mission, status, &stats, &self.seen);
        snapshot.candidate = self.candidate.take();
        self.tell_budget(status.time_s, snapshot.budget.as_ref());
        (self.watch)(Update::Snapshot(Box::new(snapshot)));
    }

    /// Says so at once when the finish the plan in use projects passes the budget (once,
    /// until it is back within it), and when a replan brings it back.
    fn tell_budget(&mut self, time_s: f64, budget: Option<&BudgetLeft>) {
        let Some(budget) = budget else { return };
        match self.over_budget_told {
            None if budget.over() => {
                self.over_budget_told = Some(self.seen.replans);
                let text = format!(
                    "OVER BUDGET: {}; p shows a replan and the samples to leave out to keep it",
                    budget.words()
                );
                (self.watch)(Update::Log(time_s, text));
            }
            // Back within it by a replan, or by 1 % (a finish on the budget's edge is not
            // told again and again).
            Some(replans)
                if !budget.over()
                    && (replans != self.seen.replans
                        || budget.projected() < budget.limit() * 0.99) =>
            {
                self.over_budget_told = None;
                let text = format!("within the budget again: {}", budget.words());
                (self.watch)(Update::Log(time_s, text));
            }
            _ => {}
        }
    }

    /// Answers a [`RunCommand::PreviewReplan`]: plans the candidate and sends it in a
    /// snapshot. The run, its journal and its replay know nothing of it.
    fn preview(&mut self, status: &Status<'_>) {
        let started = Instant::now();
        let mut candidate = candidate(self.mission, status, self.seen.replans);
        candidate.compute_ms = started.elapsed().as_secs_f64() * 1e3;
        self.candidate = Some(Box::new(candidate));
        self.publish(status, true);
    }

    /// What the journal or a recorder did: an error is logged once, and stops the run at
    /// the next tick (the robot brakes to rest; the journal resumes it).
    fn recorded<T>(&mut self, result: Result<T, JournalError>, status: &Status<'_>) -> Option<T> {
        match result {
            Ok(value) => Some(value),
            Err(e) => {
                if self.journal_error.is_none() {
                    let text = format!("journal: {e}; the run stops here");
                    (self.watch)(Update::Log(status.time_s, text));
                    self.journal_error = Some(e);
                }
                None
            }
        }
    }

    /// Why a journal error leaves the run: a record that could not be written (the run is
    /// resumed once it can be), else (the journal of another run) as a quit.
    fn left_for(&self) -> Detach {
        match &self.journal_error {
            Some(e) if e.is_write() => Detach::Unwritable,
            _ => Detach::Quit,
        }
    }

    /// The next operator command that is a directive, answering previews on the way.
    fn command(&mut self, status: &Status<'_>) -> Option<RunCommand> {
        loop {
            match self.queued.pop_front().or_else(|| self.inbox.try_recv().ok())? {
                RunCommand::PreviewReplan => self.preview(status),
                command => return Some(command),
            }
        }
    }
}

impl<W: FnMut(Update)> Supervisor for Live<'_, W> {
    fn event(&mut self, event: &Event, status: &Status<'_>) {
        self.seen.observe(status);
        if matches!(event, Event::Replanned { .. }) {
            self.seen.replans += 1;
        }
        let recorded = self.journal.record(event).and_then(|new| {
            self.journal.check()?;
            self.journal.observe(event, status)?;
            Ok(new)
        });
        let new = self.recorded(recorded, status).unwrap_or(false);
        let routine = matches!(event, Event::PhaseDone { .. });
        if new {
            let (time_s, mut text) = event_line(event, self.mission.samples.len());
            // Each sample's line says where the run stands against the budget.
            if matches!(event, Event::SampleDone { .. })
                && let Some(budget) = budget_left(self.mission, status)
            {
                text.push_str(&format!("; {}", budget.words()));
            }
            (self.watch)(if routine {
                Update::Progress(time_s, text)
            } else {
                Update::Log(time_s, text)
            });
        }
        self.publish(status, !routine);
    }

    fn poll(&mut self, status: &Status<'_>) -> Option<Directive> {
        self.seen.observe(status);
        let ticked = self.journal.tick(status);
        self.recorded(ticked, status);
        if self.replaying() {
            if self.script.front().is_some_and(|o| o.tick == status.tick && !o.held) {
                let directive = self.script.pop_front().map(|o| o.directive);
                self.paused_by_script = directive == Some(Directive::Pause);
                return directive;
            }
            self.publish(status, false);
            return None;
        }
        if self.journal_error.is_some() {
            // A journal that cannot be written (or belongs to another run) ends the run.
            let first = !self.left_for_journal;
            self.left_for_journal = true;
            return first.then_some(Directive::Detach { why: self.left_for() });
        }
        if !self.replay_over {
            self.replay_ended(status, self.paused_by_script);
            // A replay that ends on a pause is paused already.
            if self.options.after_replay == AfterReplay::Pause && !self.paused_by_script {
                return Some(Directive::Pause);
            }
        }
        // A sender that is gone (no UI) leaves the run to go on by itself.
        if let Some(command) = self.command(status) {
            return Some(self.directive(command));
        }
        // Paced once a tick: a command that came while pacing (through a sample's dwell too)
        // is taken at this tick, and the rest of the pace is not waited for (a quit during a
        // dwell leaves at once).
        if self.paced_tick != Some(status.tick) {
            self.paced_tick = Some(status.tick);
            self.pace(status);
        }
        if let Some(command) = self.command(status) {
            return Some(self.directive(command));
        }
        self.publish(status, false);
        None
    }

    fn wait(&mut self, status: &Status<'_>) -> Option<Directive> {
        self.seen.observe(status);
        if self.replaying()
            && let Some(line) = self.script.pop_front()
        {
            self.paused_by_script = line.directive == Directive::Pause;
            return Some(line.directive);
        }
        if self.journal_error.is_some() {
            return Some(Directive::Detach { why: self.left_for() });
        }
        if !self.replay_over {
            self.replay_ended(status, true);
        }
        if self.resume_on_wait {
            self.resume_on_wait = false;
            self.anchor = None;
            return Some(Directive::Resume);
        }
        // One snapshot per stop showing the run paused, and one whenever a real robot's link
        // or localisation changes meanwhile (the runner reads it again at every return).
        let link = status.link.cloned();
        if self.paused_shown != Some(status.tick) || self.paused_link != link {
            self.paused_shown = Some(status.tick);
            self.paused_link = link;
            self.publish(status, true);
        }
        let command = loop {
            let command = match self.queued.pop_front() {
                Some(command) => command,
                // A real robot's link is looked at again every `LINK_REFRESH`; the simulator
                // has none, and blocks: a paused run uses no processor time.
                None if status.link.is_some() => match self.inbox.recv_timeout(LINK_REFRESH) {
                    Ok(command) => command,
                    Err(RecvTimeoutError::Timeout) => return None,
                    Err(RecvTimeoutError::Disconnected) => RunCommand::Detach(Detach::Quit),
                },
                None => self.inbox.recv().unwrap_or(RunCommand::Detach(Detach::Quit)),
            };
            match command {
                RunCommand::PreviewReplan => self.preview(status),
                command => break command,
            }
        };
        let directive = self.directive(command);
        if !matches!(directive, Directive::Pause | Directive::Speed { .. }) {
            self.anchor = None;
        }
        Some(directive)
    }

    fn replan(&mut self, mission: &Mission, what: &Replan) -> Program {
        program::compile_with(mission, what, &timed(self.stats.clone()))
    }
}
