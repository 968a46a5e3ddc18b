//! The runner: executes a program's phases on a [`Vehicle`], one control period at a time,
//! and checks every step.
//!
//! A [`Supervisor`] watches the run: it sees every [`Event`] and, at each control period (a
//! *tick*), may hand the runner [`Directive`]s: pause (the robot brakes to rest within its
//! limits and waits), resume, skip the current sample, replan the remaining samples with the
//! next planner, or detach (brake and end the run, to be resumed from the journal). Every
//! directive is reported back as an [`Event::Operator`] with its tick, so a journal can replay
//! an operated run exactly. A run without a supervisor ([`run`]) takes no directives.

use serde::{Deserialize, Serialize};

use crate::control::pid::{Switch, facing_yaw};
use crate::control::{Command, Estimator, Limits, approach_speed, mpc, time_to_brake, wrap};
use crate::mission::{Mission, OnUnreachable};
use crate::planner::{Corner, Heading, PlannerKind, Pose, corners_length_m};
use crate::program::{self, Crossing, Direction, Outcome, Phase, Program, Replan, Trip};
use crate::robot::{FieldPose, Robot, clearance};

use super::SimConfig;
use super::report::{Failure, PhaseReport, Report, SampleReport, SampleStatus, Totals};

use super::vehicle::Vehicle;

/// What the runner reports as it goes (for progress lines, the journal and the UI).
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    PhaseDone {
        time_s: f64,
        phase: PhaseReport,
    },
    SampleDone {
        time_s: f64,
        sample: SampleReport,
    },
    /// A directive the runner took, at the tick it took it; `held`: while paused (from
    /// [`Supervisor::wait`], not [`Supervisor::poll`]).
    Operator {
        tick: u64,
        time_s: f64,
        held: bool,
        directive: Directive,
    },
    /// The remaining samples were planned again.
    Replanned {
        time_s: f64,
        replan: ReplanReport,
    },
}

/// What a supervisor may ask of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "lowercase")]
pub enum Directive {
    /// Brake to rest and wait for `Resume` (or `Skip`, `Replan`, `Detach`).
    Pause,
    Resume,
    /// The pace of the run changed; recorded only (pacing is the supervisor's business).
    Speed {
        speed: f64,
    },
    /// Give up the current sample and plan the rest from where the robot stops.
    Skip,
    /// Plan the remaining samples again with the next planner, from where the robot stops.
    Replan,
    /// Brake to rest and end the run here; its journal can resume it.
    Detach {
        why: Detach,
    },
}

/// Why a run was left before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Detach {
    /// The operator quit.
    Quit,
    /// The terminal went away (SIGHUP: a dropped SSH connection).
    Hangup,
    /// The process was asked to terminate (SIGTERM).
    Terminate,
}

impl Detach {
    pub fn name(self) -> &'static str {
        match self {
            Detach::Quit => "the operator quit",
            Detach::Hangup => "the terminal hung up",
            Detach::Terminate => "furrow was terminated",
        }
    }
}

/// The outcome of a replan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanReport {
    /// Why: the operator skipped a sample (same planner) or asked for the next planner.
    pub reason: &'static str,
    /// The planner asked for.
    pub asked: PlannerKind,
    /// The planner now in use: `asked`, unless it reached fewer samples than the one before.
    pub planner: PlannerKind,
    pub samples: usize,
    pub planned: usize,
    pub length_m: f64,
    /// Why `asked` was not taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

/// Where a run is, for a supervisor.
#[derive(Debug, Clone, Copy)]
pub struct Status<'a> {
    /// Ticks so far: one per control period, and one at each sample's dwell.
    pub tick: u64,
    pub time_s: f64,
    pub pose: FieldPose,
    pub paused: bool,
    /// The program being driven; `program.steps[next..]` are still to do.
    pub program: &'a Program,
    pub next: usize,
    /// Driving the finish trip (after the last sample).
    pub on_finish: bool,
    /// The phase being driven, within the current trip.
    pub phase: Option<usize>,
    pub phase_driven_m: f64,
    /// The samples finished so far, in the order they finished.
    pub samples: &'a [SampleReport],
    pub planned_m: f64,
    pub driven_m: f64,
    pub cross_track_m: f64,
    pub max_cross_track_m: f64,
    pub min_clearance_m: Option<f64>,
}

impl Status<'_> {
    /// The trip being driven (or about to be).
    pub fn trip(&self) -> Option<&Trip> {
        if self.on_finish {
            return self.program.finish.as_ref();
        }
        match &self.program.steps.get(self.next)?.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        }
    }
}

/// Watches a run and directs it.
pub trait Supervisor {
    /// Every event, as it happens.
    fn event(&mut self, event: &Event, status: &Status<'_>);
    /// At every tick: the directives to take now, one per call, until `None`.
    fn poll(&mut self, status: &Status<'_>) -> Option<Directive>;
    /// While paused, with the robot at rest: blocks until the next directive.
    fn wait(&mut self, status: &Status<'_>) -> Directive;
    /// Compiles a replan (a supervisor may wrap the planners, to time them).
    fn replan(&mut self, mission: &Mission, what: &Replan) -> Program {
        program::compile_with(mission, what, &|kind, field, robot| kind.build(field, robot))
    }
}

/// A supervisor that only listens.
struct Listener<F>(F);

impl<F: FnMut(&Event)> Supervisor for Listener<F> {
    fn event(&mut self, event: &Event, _: &Status<'_>) {
        (self.0)(event);
    }
    fn poll(&mut self, _: &Status<'_>) -> Option<Directive> {
        None
    }
    fn wait(&mut self, _: &Status<'_>) -> Directive {
        // Never paused: `poll` gives no directives.
        Directive::Resume
    }
}

/// Runs `program` on `vehicle` and reports what happened.
pub fn run<V: Vehicle>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    on_event: impl FnMut(&Event),
) -> Report {
    supervise(mission, program, config, vehicle, &mut Listener(on_event))
}

/// Runs `program` on `vehicle` under `supervisor` and reports what happened.
pub fn supervise<V: Vehicle, S: Supervisor>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    supervisor: &mut S,
) -> Report {
    let mut r = Runner {
        mission,
        config,
        vehicle,
        sup: supervisor,
        s: State {
            limits: Limits::of(&mission.robot),
            previous: Command::default(),
            estimator: Estimator::new(config.control.estimator_gain),
            facing_up: mission.start.heading == Heading::Up,
            lane_xte_sq: 0.0,
            lane_steps: 0,
            xte_now: 0.0,
            max_xte: 0.0,
            max_heading: 0.0,
            min_clearance: None,
            driven: 0.0,
            planned: 0.0,
            phases: Vec::new(),
            failures: Vec::new(),
            tick: 0,
            program: program.clone(),
            next: 0,
            on_finish: false,
            phase: None,
            phase_driven: 0.0,
            samples: Vec::new(),
            at: mission.start,
            pending: Pending::default(),
            paused: false,
            planner: None,
        },
    };
    let mut aborted = false;
    loop {
        if r.s.pending.detach.is_some() {
            break;
        }
        if r.s.pending.skip || r.s.pending.replan {
            r.redirect();
            continue;
        }
        let Some(step) = r.s.program.steps.get(r.s.next).cloned() else { break };
        let index = step.sample + 1;
        let status = match &step.outcome {
            Outcome::Planned(trip) => match r.trip(Some(index), trip) {
                TripEnd::Done(status) => status,
                TripEnd::Interrupted => continue,
            },
            Outcome::Skipped { why } => SampleStatus::Skipped { why: why.clone() },
            Outcome::Failed { why } => SampleStatus::Failed { why: why.clone() },
        };
        let failed = matches!(status, SampleStatus::Failed { .. });
        r.finish_sample(&step, status);
        if failed
            && (mission.on_unreachable == OnUnreachable::Abort || r.s.program.aborted_at.is_some())
        {
            aborted = true;
            break;
        }
    }
    if !aborted
        && r.s.pending.detach.is_none()
        && let Some(trip) = r.s.program.finish.clone()
    {
        r.s.on_finish = true;
        r.trip(None, &trip);
    }
    let s = r.s;
    let count = |f: fn(&SampleStatus) -> bool| s.samples.iter().filter(|x| f(&x.status)).count();
    let totals = Totals {
        ok: count(|s| matches!(s, SampleStatus::Ok { .. })),
        skipped: count(|s| matches!(s, SampleStatus::Skipped { .. })),
        failed: count(|s| matches!(s, SampleStatus::Failed { .. })),
        planned_m: s.planned,
        driven_m: s.driven,
        sim_time_s: r.vehicle.time_s(),
        max_cross_track_m: s.max_xte,
        rms_cross_track_m: (s.lane_xte_sq / s.lane_steps.max(1) as f64).sqrt(),
        max_heading_error_deg: s.max_heading.to_degrees(),
        min_clearance_m: s.min_clearance,
    };
    Report {
        mission: mission.name.clone(),
        field: mission.field.name().to_string(),
        seed: config.seed,
        samples: s.samples,
        phases: s.phases,
        failures: s.failures,
        totals,
        aborted,
        detached: s.pending.detach,
    }
}

/// The planner after `kind`, in [`PlannerKind::ALL`]'s order, wrapping round, passing over
/// planners that cannot plan on `field` for `robot` at all (the DQN planners on a field with
/// alleys).
pub fn next_planner(kind: PlannerKind, field: &crate::field::Field, robot: &Robot) -> PlannerKind {
    let all = PlannerKind::ALL;
    let at = all.iter().position(|k| *k == kind).unwrap_or(0);
    (1..=all.len())
        .map(|k| all[(at + k) % all.len()])
        .find(|k| k.unfit(field, robot).is_none())
        .unwrap_or(kind)
}

/// Directives taken and not yet carried out.
#[derive(Debug, Default, Clone, Copy)]
struct Pending {
    pause: bool,
    skip: bool,
    replan: bool,
    detach: Option<Detach>,
}

impl Pending {
    /// The current trip must end where the robot stops.
    fn leaves_trip(&self) -> bool {
        self.skip || self.replan || self.detach.is_some()
    }
}

enum TripEnd {
    Done(SampleStatus),
    /// Left for a pending skip, replan or detach; the robot is at rest at `State::at`.
    Interrupted,
}

/// The runner's state and measurements (everything a [`Status`] reads).
struct State {
    limits: Limits,
    previous: Command,
    estimator: Estimator,
    facing_up: bool,
    lane_xte_sq: f64,
    lane_steps: usize,
    xte_now: f64,
    max_xte: f64,
    max_heading: f64,
    min_clearance: Option<f64>,
    driven: f64,
    /// The planned lengths of the trips begun (an interrupted trip counts whole).
    planned: f64,
    phases: Vec<PhaseReport>,
    failures: Vec<Failure>,
    tick: u64,
    program: Program,
    next: usize,
    on_finish: bool,
    phase: Option<usize>,
    phase_driven: f64,
    samples: Vec<SampleReport>,
    /// Where the robot stands, as a planner pose, when at rest between trips.
    at: Pose,
    pending: Pending,
    paused: bool,
    /// The planner an operator chose, replacing the mission's.
    planner: Option<PlannerKind>,
}

impl State {
    fn status<'s>(&'s self, vehicle: &impl Vehicle) -> Status<'s> {
        Status {
            tick: self.tick,
            time_s: vehicle.time_s(),
            pose: vehicle.true_pose(),
            paused: self.paused,
            program: &self.program,
            next: self.next,
            on_finish: self.on_finish,
            phase: self.phase,
            phase_driven_m: self.phase_driven,
            samples: &self.samples,
            planned_m: self.planned,
            driven_m: self.driven,
            cross_track_m: self.xte_now,
            max_cross_track_m: self.max_xte,
            min_clearance_m: self.min_clearance,
        }
    }
}

struct Runner<'a, V, S> {
    mission: &'a Mission,
    config: &'a SimConfig,
    vehicle: &'a mut V,
    sup: &'a mut S,
    s: State,
}

/// Measurements of one phase while it runs.
#[derive(Default)]
struct PhaseStats {
    driven: f64,
    xte_sq: f64,
    steps: usize,
    max_xte: f64,
    max_heading: f64,
    min_clearance: Option<f64>,
    /// The first problem of the phase: (row touched, why).
    problem: Option<(Option<u32>, String)>,
    problem_at: Option<(f64, FieldPose)>,
}

impl<V: Vehicle, S: Supervisor> Runner<'_, V, S> {
    fn emit(&mut self, event: Event) {
        let status = self.s.status(&*self.vehicle);
        self.sup.event(&event, &status);
    }

    /// One tick: takes the supervisor's directives.
    fn poll(&mut self) {
        self.s.tick += 1;
        loop {
            let status = self.s.status(&*self.vehicle);
            let Some(directive) = self.sup.poll(&status) else { break };
            self.take(directive);
        }
    }

    /// Records a directive; the phases carry it out at their next safe point.
    fn take(&mut self, directive: Directive) {
        let time_s = self.vehicle.time_s();
        let held = self.s.paused;
        self.emit(Event::Operator { tick: self.s.tick, time_s, held, directive });
        let pending = &mut self.s.pending;
        match directive {
            Directive::Pause => pending.pause = true,
            Directive::Resume | Directive::Speed { .. } => {}
            // On the way to the finish there is no sample left to skip or replan.
            Directive::Skip | Directive::Replan if self.s.on_finish => {}
            Directive::Skip => pending.skip = true,
            Directive::Replan => pending.replan = true,
            Directive::Detach { why } => pending.detach = Some(why),
        }
    }

    /// Waits, at rest, for the supervisor to resume (or skip, replan, detach).
    fn hold(&mut self) {
        self.s.paused = true;
        loop {
            let status = self.s.status(&*self.vehicle);
            let directive = self.sup.wait(&status);
            self.take(directive);
            if !matches!(directive, Directive::Pause | Directive::Speed { .. }) {
                break;
            }
        }
        self.s.paused = false;
        self.s.pending.pause = false;
    }

    fn finish_sample(&mut self, step: &program::Step, status: SampleStatus) {
        let sample = SampleReport {
            index: step.sample + 1,
            row: step.row,
            y_m: step.y_m,
            label: step.label.clone(),
            status,
        };
        self.s.samples.push(sample.clone());
        self.s.next += 1;
        let time_s = self.vehicle.time_s();
        self.emit(Event::SampleDone { time_s, sample });
    }

    /// Carries out a pending skip or replan: the robot is at rest at `State::at`.
    fn redirect(&mut self) {
        let (skip, replan) = (self.s.pending.skip, self.s.pending.replan);
        self.s.pending.skip = false;
        self.s.pending.replan = false;
        if skip && let Some(step) = self.s.program.steps.get(self.s.next).cloned() {
            self.finish_sample(
                &step,
                SampleStatus::Skipped { why: "skipped by the operator".into() },
            );
        }
        let rest = &self.s.program.steps[self.s.next.min(self.s.program.steps.len())..];
        let mut samples: Vec<usize> = rest.iter().map(|s| s.sample).collect();
        samples.sort_unstable();
        let before = rest.iter().filter(|s| matches!(s.outcome, Outcome::Planned(_))).count();
        let current = self.s.planner.unwrap_or(self.s.program.planner);
        let (reason, asked) = if replan {
            (
                "the operator asked for the next planner",
                Some(next_planner(current, &self.mission.field, &self.mission.robot)),
            )
        } else {
            ("the operator skipped a sample", self.s.planner)
        };
        let what = Replan { start: self.s.at, samples, planner: asked };
        let mut program = self.sup.replan(self.mission, &what);
        let mut refused = None;
        if replan && program.totals.planned < before {
            refused = Some(format!(
                "{} plans only {} of the {} samples {current} planned; keeping {current}",
                program.planner, program.totals.planned, before
            ));
            program = self.sup.replan(self.mission, &Replan { planner: self.s.planner, ..what });
        } else if replan {
            self.s.planner = asked;
        }
        let replan = ReplanReport {
            reason,
            asked: asked.unwrap_or(current),
            planner: self.s.planner.unwrap_or(program.planner),
            samples: program.totals.samples,
            planned: program.totals.planned,
            length_m: program.totals.length_m,
            refused,
        };
        self.s.program = program;
        self.s.next = 0;
        let time_s = self.vehicle.time_s();
        self.emit(Event::Replanned { time_s, replan });
    }

    /// Drives one trip; returns the sample's status (for the finish trip, the status is
    /// ignored), or that a directive cut it short.
    fn trip(&mut self, sample: Option<usize>, trip: &Trip) -> TripEnd {
        self.s.planned += trip.length_m;
        let mut first_problem: Option<String> = None;
        for (n, phase) in trip.phases.iter().enumerate() {
            self.s.phase = Some(n);
            self.s.phase_driven = 0.0;
            let started = self.vehicle.time_s();
            let mut stats = PhaseStats::default();
            let status = match phase {
                Phase::FollowLane { lane, to_y, heading, direction, .. } => {
                    self.follow_lane(
                        *lane,
                        *to_y,
                        *heading == Heading::Up,
                        *direction == Direction::Forward,
                        &mut stats,
                    );
                    None
                }
                Phase::SwitchLane { at, y, from_lane, to_lane, heading, via, .. } => {
                    self.switch_lane(
                        *at,
                        *y,
                        (*from_lane, *to_lane),
                        *heading == Heading::Up,
                        via,
                        &mut stats,
                    );
                    None
                }
                Phase::Sample { row, y, dwell_s, .. } => {
                    Some(self.sample(trip, *row, *y, *dwell_s))
                }
            };
            let name = format!("phase {} ({})", n + 1, phase_name(phase));
            // Only the first problem of a trip is reported: later ones follow from it.
            if let (Some((row, why)), Some((time_s, pose))) =
                (stats.problem.take(), stats.problem_at)
                && first_problem.is_none()
            {
                let failure = Failure {
                    time_s,
                    sample,
                    phase: name.clone(),
                    x_m: pose.x_m,
                    y_m: pose.y_m,
                    row,
                    why: why.clone(),
                };
                first_problem = Some(why);
                self.s.failures.push(failure);
            }
            let end = self.vehicle.true_pose();
            let report = PhaseReport {
                sample,
                phase: phase_name(phase),
                controller: phase.controller(),
                planned_m: phase.length_m(),
                driven_m: stats.driven,
                time_s: self.vehicle.time_s() - started,
                max_cross_track_m: stats.max_xte,
                rms_cross_track_m: (stats.xte_sq / stats.steps.max(1) as f64).sqrt(),
                max_heading_error_deg: stats.max_heading.to_degrees(),
                min_clearance_m: stats.min_clearance,
                end_lateral_m: self.lateral_error(phase, end),
                end_heading_deg: self.heading_error(end).to_degrees(),
            };
            self.s.phases.push(report.clone());
            let time_s = self.vehicle.time_s();
            self.emit(Event::PhaseDone { time_s, phase: report });
            if let Some(Err(why)) = status
                && first_problem.is_none()
            {
                let pose = self.vehicle.true_pose();
                self.s.failures.push(Failure {
                    time_s: self.vehicle.time_s(),
                    sample,
                    phase: name,
                    x_m: pose.x_m,
                    y_m: pose.y_m,
                    row: None,
                    why: why.clone(),
                });
                first_problem = Some(why);
            }
            if self.s.pending.pause && self.s.pending.detach.is_none() {
                self.hold();
            }
            // A directive ends the trip where the robot stands, unless the trip is done.
            if self.s.pending.leaves_trip() && n + 1 < trip.phases.len() {
                self.s.at = match *phase {
                    Phase::FollowLane { lane, heading, .. } => {
                        let y = end.y_m.clamp(0.0, self.mission.field.row_length_m());
                        Pose { lane, y, heading }
                    }
                    Phase::SwitchLane { to_lane, y, heading, .. } => {
                        Pose { lane: to_lane, y, heading }
                    }
                    Phase::Sample { .. } => trip.end,
                };
                self.s.phase = None;
                return TripEnd::Interrupted;
            }
        }
        self.s.phase = None;
        self.s.at = trip.end;
        TripEnd::Done(match first_problem {
            None => {
                let end = self.vehicle.true_pose();
                let lane_x = self.mission.field.lane_x_m(trip.end.lane);
                SampleStatus::Ok {
                    y_error_m: (end.y_m - trip.end.y).abs(),
                    lateral_error_m: (end.x_m - lane_x).abs(),
                }
            }
            Some(why) => SampleStatus::Failed { why },
        })
    }

    /// Lateral distance from the lane a phase ends in.
    fn lateral_error(&self, phase: &Phase, end: FieldPose) -> f64 {
        let lane = match phase {
            Phase::FollowLane { lane, .. } => *lane,
            Phase::SwitchLane { to_lane, .. } => *to_lane,
            Phase::Sample { .. } => return 0.0,
        };
        (end.x_m - self.mission.field.lane_x_m(lane)).abs()
    }

    fn heading_error(&self, pose: FieldPose) -> f64 {
        wrap(pose.yaw_rad - facing_yaw(self.s.facing_up)).abs()
    }

    /// The filtered pose estimate.
    fn estimate(&mut self) -> FieldPose {
        let measured = self.vehicle.estimate();
        self.s.estimator.update(measured, self.s.previous, self.config.control.dt_s)
    }

    /// One control period: send, advance, measure and check; then a tick.
    fn step(&mut self, command: Command, stats: &mut PhaseStats, on_switch: bool) {
        let dt = self.config.control.dt_s;
        let before = self.vehicle.true_pose();
        self.vehicle.send(command);
        self.vehicle.advance(dt);
        self.s.previous = command;
        let pose = self.vehicle.true_pose();
        let moved = (pose.x_m - before.x_m).hypot(pose.y_m - before.y_m);
        stats.driven += moved;
        self.s.driven += moved;
        self.s.phase_driven += moved;
        let field = &self.mission.field;
        let robot = &self.mission.robot;
        let check = clearance::check(field, robot, pose);
        if let Some(c) = check.clearance_m {
            stats.min_clearance = Some(stats.min_clearance.map_or(c, |m: f64| m.min(c)));
            self.s.min_clearance = Some(self.s.min_clearance.map_or(c, |m: f64| m.min(c)));
        }
        if stats.problem.is_none() {
            if let Some(row) = check.violated_row {
                stats.problem =
                    Some((Some(row), format!("a wheel runs over the plants of row {row}")));
                stats.problem_at = Some((self.vehicle.time_s(), pose));
            } else if on_switch && !clearance::inside_headland(field, robot, pose) {
                stats.problem = Some((None, "the robot leaves the headland".to_string()));
                stats.problem_at = Some((self.vehicle.time_s(), pose));
            } else if let Some(o) = clearance::obstacle_hit(field, robot, pose) {
                stats.problem =
                    Some((None, format!("the robot runs into the headland obstacle `{}`", o.name)));
                stats.problem_at = Some((self.vehicle.time_s(), pose));
            }
        }
        self.poll();
    }

    /// Brings the robot to rest within the limits.
    fn stop(&mut self, stats: &mut PhaseStats, on_switch: bool) {
        while self.s.previous != Command::default() {
            let command =
                self.s.limits.clamp(self.s.previous, Command::default(), self.config.control.dt_s);
            self.step(command, stats, on_switch);
        }
    }

    /// Steps a phase may take before it is called stuck.
    fn step_budget(&self, length_m: f64) -> usize {
        let slowest =
            self.mission.robot.reverse_speed_mps.min(self.mission.robot.speed_mps).max(0.01);
        ((5.0 * length_m / slowest + 120.0) / self.config.control.dt_s) as usize
    }

    fn follow_lane(
        &mut self,
        lane: u32,
        to_y: f64,
        up: bool,
        forward: bool,
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let lane_x = self.mission.field.lane_x_m(lane);
        let face = facing_yaw(up);
        self.s.facing_up = up;
        let start = self.vehicle.true_pose();
        // Travel along +y when facing up and driving forward, or facing down and reversing.
        let travel = if up == forward { 1.0 } else { -1.0 };
        let sign = if forward { 1.0 } else { -1.0 };
        let top = if forward { self.s.limits.speed_mps } else { self.s.limits.reverse_speed_mps };
        let mut budget = self.step_budget((to_y - start.y_m).abs());
        loop {
            let mut arrived = true;
            while budget > 0 {
                budget -= 1;
                let est = self.estimate();
                let remaining = (to_y - est.y_m) * travel;
                let (speed, accel) = (self.s.previous.speed_mps, self.s.limits.accel_mps2);
                if time_to_brake(remaining, speed, accel, c.dt_s) {
                    break;
                }
                let lateral = if up { lane_x - est.x_m } else { est.x_m - lane_x };
                let mut refs = Vec::with_capacity(c.mpc.horizon);
                let mut left = remaining;
                for _ in 0..c.mpc.horizon {
                    let v = approach_speed(left, top, accel, c.creep_mps);
                    refs.push(sign * v);
                    left -= v * c.dt_s;
                }
                let input = mpc::MpcInput {
                    lateral_m: lateral,
                    heading_rad: wrap(est.yaw_rad - face),
                    previous: self.s.previous,
                    speed_ref_mps: refs,
                    forward,
                };
                let command = match mpc::solve(&c.mpc, &self.s.limits, c.dt_s, &input) {
                    Ok(command) => command,
                    Err(e) => {
                        if stats.problem.is_none() {
                            stats.problem = Some((None, e.to_string()));
                            stats.problem_at =
                                Some((self.vehicle.time_s(), self.vehicle.true_pose()));
                        }
                        break;
                    }
                };
                self.step(command, stats, false);
                let truth = self.vehicle.true_pose();
                let xte = (truth.x_m - lane_x).abs();
                self.s.xte_now = xte;
                stats.xte_sq += xte * xte;
                stats.steps += 1;
                stats.max_xte = stats.max_xte.max(xte);
                stats.max_heading = stats.max_heading.max(wrap(truth.yaw_rad - face).abs());
                let p = self.s.pending;
                if p.pause || p.leaves_trip() {
                    arrived = false;
                    break;
                }
            }
            self.stop(stats, false);
            let p = self.s.pending;
            if arrived || p.leaves_trip() {
                break;
            }
            // Paused in the lane: wait, then drive on (or leave the trip).
            self.hold();
            if self.s.pending.leaves_trip() {
                break;
            }
        }
        self.s.lane_xte_sq += stats.xte_sq;
        self.s.lane_steps += stats.steps;
        self.s.max_xte = self.s.max_xte.max(stats.max_xte);
        self.s.max_heading = self.s.max_heading.max(stats.max_heading);
    }

    fn switch_lane(
        &mut self,
        at: Crossing,
        y: f64,
        (from_lane, to_lane): (u32, u32),
        up: bool,
        via: &[Corner],
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let field = &self.mission.field;
        // Turning in place sweeps a circle of the footprint's half diagonal: all of it must
        // be clear of the rows before the turn.
        let robot = &self.mission.robot;
        let clear = robot.switch_exit_m();
        let exit_y = match at {
            Crossing::Bottom => -clear,
            Crossing::Top => field.row_length_m() + clear,
            Crossing::Alley(alley_y) => alley_y,
        };
        let (from_x, to_x) = (field.lane_x_m(from_lane), field.lane_x_m(to_lane));
        let (lateral, mut switch) = if via.is_empty() {
            let lateral = (to_x - from_x).abs() + 2.0 * (exit_y - y).abs();
            (lateral, Switch::plan(&c, from_x, to_x, y, exit_y, self.s.facing_up, up))
        } else {
            let corners: Vec<(f64, f64, f64)> =
                via.iter().map(|k| (k.x_m, k.y_m, k.yaw_deg.to_radians())).collect();
            let lateral = corners_length_m((from_x, y), via, (to_x, y));
            (lateral, Switch::by_corners(&c, from_x, to_x, y, self.s.facing_up, &corners))
        };
        let budget = self.step_budget(lateral + 10.0);
        for _ in 0..budget {
            let est = self.estimate();
            let Some(command) = switch.command(est, self.s.previous, &self.s.limits, &c) else {
                break;
            };
            self.step(command, stats, true);
            // A row switch is finished before a skip or replan (the planners start in a
            // lane); a pause or a detach stops it where it is.
            if self.s.pending.pause || self.s.pending.detach.is_some() {
                self.stop(stats, true);
                if self.s.pending.detach.is_some() {
                    return;
                }
                self.hold();
                if self.s.pending.detach.is_some() {
                    return;
                }
            }
        }
        if switch.stage().is_some() && stats.problem.is_none() {
            stats.problem = Some((None, "the row switch did not finish in time".to_string()));
            stats.problem_at = Some((self.vehicle.time_s(), self.vehicle.true_pose()));
        }
        self.stop(stats, true);
        self.s.facing_up = up;
    }

    /// Checks that the robot stands at the sample with the row on the arm side, then dwells.
    fn sample(&mut self, trip: &Trip, row: u32, y: f64, dwell_s: f64) -> Result<(), String> {
        let pose = self.vehicle.true_pose();
        let field = &self.mission.field;
        let lane_x = field.lane_x_m(trip.end.lane);
        let tol = self.config.sample_tol_m;
        let heading = wrap(pose.yaw_rad - facing_yaw(trip.end.heading == Heading::Up)).abs();
        let reach = self.mission.robot.arm_reach_m;
        let result = if (pose.y_m - y).abs() > tol {
            Err(format!(
                "stopped {:.3} m from the sample's y (tolerance {tol} m)",
                (pose.y_m - y).abs()
            ))
        } else if (pose.x_m - lane_x).abs() > tol {
            Err(format!(
                "stopped {:.3} m off lane {}'s centre (tolerance {tol} m)",
                (pose.x_m - lane_x).abs(),
                trip.end.lane
            ))
        } else if (pose.x_m - field.row_x_m(row)).abs() > reach {
            let d = (pose.x_m - field.row_x_m(row)).abs();
            Err(format!("row {row} is {d:.2} m away, beyond the arm's reach of {reach} m"))
        } else if heading > 10.0_f64.to_radians() {
            Err(format!(
                "stopped {:.1} deg askew; the row is not on the arm's side",
                heading.to_degrees()
            ))
        } else {
            Ok(())
        };
        // A tick at the dwell, so a supervisor sees (and paces) the sampling.
        self.poll();
        self.vehicle.send(Command::default());
        self.vehicle.advance(dwell_s);
        result
    }
}

fn phase_name(phase: &Phase) -> &'static str {
    match phase {
        Phase::FollowLane { .. } => "FollowLane",
        Phase::SwitchLane { .. } => "SwitchLane",
        Phase::Sample { .. } => "Sample",
    }
}
