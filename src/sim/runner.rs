//! The runner: executes a program's phases on a [`Vehicle`], one control period at a time,
//! and checks every step.
//!
//! A [`Supervisor`] watches the run: it sees every [`Event`] and, at each control period (a
//! *tick*), may hand the runner [`Directive`]s: pause (the robot brakes to rest within its
//! limits and waits), resume, skip the current sample, replan the remaining samples with the
//! next planner, or detach (brake and end the run, to be resumed from the journal). Every
//! directive is reported back as an [`Event::Operator`] with its tick, so a journal can replay
//! an operated run exactly. A run without a supervisor ([`run`]) takes no directives.
//!
//! One file a job: [`protocol`] (events, directives, the supervisor), `directives`
//! (taking them, holding, skipping and replanning), `phases` (driving each kind of phase),
//! `measure` (what is measured, and the reports made of it); this file
//! is the loop over the program's steps and the control period every phase goes through.
//! The replan policy is the program's (`program::next_planner`, `program::fewer_samples`).

mod directives;
mod measure;
mod phases;
pub mod protocol;
mod trip;
pub mod watch;

use crate::control::pid::facing_yaw;
use crate::control::{Command, Estimator, Limits, wrap};
use crate::mission::{AfterRetries, Mission, OnUnreachable};
use crate::planner::{Heading, LanePose};
use crate::program::{self, Outcome, Phase, Program};
use crate::robot::{FieldPose, clearance};

use super::SimConfig;
use super::report::{Report, SampleReport, SampleStatus};
use super::vehicle::{LinkState, Vehicle};
use measure::{Measure, PhaseStats, Problem};
use protocol::{Listener, Pending};
use trip::TripEnd;
use watch::{Following, Observation, Watch};

pub use protocol::{Detach, Directive, Event, ReplanReport, Status, Supervisor, Taking};

/// Runs `program` on `vehicle` and reports what happened.
pub fn run<V: Vehicle + ?Sized>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    on_event: impl FnMut(&Event),
) -> Report {
    supervise(mission, program, config, vehicle, &mut Listener(on_event))
}

/// Runs `program` on `vehicle` under `supervisor` and reports what happened.
pub fn supervise<V: Vehicle + ?Sized, S: Supervisor>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    supervisor: &mut S,
) -> Report {
    supervise_after(mission, program, config, vehicle, supervisor, After::nothing(mission))
}

/// Where a run that continues another begins: the samples already `done`, and the pose the
/// robot stands at (`program` plans the others from there).
#[derive(Debug, Clone, PartialEq)]
pub struct After {
    pub done: Vec<SampleReport>,
    pub start: LanePose,
}

impl After {
    /// A run from the mission's start, nothing done.
    pub fn nothing(mission: &Mission) -> After {
        After { done: Vec::new(), start: mission.start }
    }
}

/// [`supervise`] for a run that continues one that finished the samples `after.done` (a real
/// robot's, continued from its journal): `program` plans the others from `after.start`
/// (where the robot stands now; the mission's own start stays its finish), and the report
/// holds all of them.
pub fn supervise_after<V: Vehicle + ?Sized, S: Supervisor>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    supervisor: &mut S,
    after: After,
) -> Report {
    let link = vehicle.link();
    let robot = link.as_ref().map(|l| l.robot.clone());
    let sampled_by = vehicle.sampled_by();
    let state = State::new(mission, program, config, after, link);
    let mut r = Runner { mission, config, vehicle, sup: supervisor, s: state };
    let abort = r.steps();
    if abort.is_none()
        && r.s.op.pending.detach.is_none()
        && let Some(trip) = r.s.cursor.program.finish.clone()
    {
        r.s.cursor.on_finish = true;
        r.trip(None, &trip);
    }
    let totals = r.s.measure.totals(&r.s.cursor.samples, r.vehicle.time_s());
    let s = r.s;
    Report {
        mission: mission.name.clone(),
        field: mission.field.name().to_string(),
        seed: config.seed,
        samples: s.cursor.samples,
        phases: s.measure.phases,
        failures: s.measure.failures,
        totals,
        aborted: abort.is_some(),
        abort_why: abort,
        detached: s.op.pending.detach,
        robot,
        sampled_by,
    }
}

/// The runner's state: the drive's, what is measured, where in the program the run is, and
/// what the operator asked.
struct State {
    drive: Drive,
    measure: Measure,
    cursor: Cursor,
    op: Operator,
    /// The vehicle's link state, as of the last tick.
    link: Option<LinkState>,
    /// A real robot's estimate, checked for jumps, freezes and poses no drive reaches.
    watch: Watch,
}

/// The controllers' side: the limits, the last command, the pose filter, the way the robot
/// faces along the rows.
struct Drive {
    limits: Limits,
    previous: Command,
    estimator: Estimator,
    facing_up: bool,
    /// The lane being followed, while a lane is.
    following: Option<Following>,
}

/// Where the run is in its program.
struct Cursor {
    /// Ticks so far: one per control period, and one at each sample's dwell.
    tick: u64,
    program: Program,
    /// `program.steps[next..]` are still to do.
    next: usize,
    on_finish: bool,
    phase: Option<usize>,
    phase_driven_m: f64,
    samples: Vec<SampleReport>,
    /// Where the robot stands, as a planner pose, when at rest between trips.
    at: LanePose,
    /// At a sample's dwell tick, the dwell still to come.
    dwell_ahead_s: f64,
}

/// What the operator asked, and the operator's choices in force.
#[derive(Default)]
struct Operator {
    pending: Pending,
    paused: bool,
    /// The planner an operator chose, replacing the mission's.
    planner: Option<crate::planner::PlannerKind>,
    /// The vehicle fault reported, until the operator resumes.
    fault: Option<String>,
    /// A skip or replan was asked while paused: once it is carried out, the run holds
    /// again (only a resume drives on).
    hold_after: bool,
    /// Directives (other than a new pace) and faults so far: a phase during which this
    /// grows was interrupted, its time more than its drive.
    disturbances: u64,
}

impl State {
    /// The state of a run of `program` that begins `after` what was done before, with the
    /// vehicle's `link` as it is now.
    fn new(
        mission: &Mission,
        program: &Program,
        config: &SimConfig,
        after: After,
        link: Option<LinkState>,
    ) -> State {
        let After { done, start } = after;
        State {
            drive: Drive {
                limits: Limits::of(&mission.robot),
                previous: Command::default(),
                estimator: Estimator::new(config.control.estimator_gain),
                facing_up: start.heading == Heading::Up,
                following: None,
            },
            measure: Measure::default(),
            cursor: Cursor {
                tick: 0,
                program: program.clone(),
                next: 0,
                on_finish: false,
                phase: None,
                phase_driven_m: 0.0,
                samples: done,
                at: start,
                dwell_ahead_s: 0.0,
            },
            op: Operator::default(),
            link,
            watch: Watch::default(),
        }
    }

    fn status<'s>(&'s self, vehicle: &(impl Vehicle + ?Sized)) -> Status<'s> {
        let (c, m) = (&self.cursor, &self.measure);
        Status {
            tick: c.tick,
            time_s: vehicle.time_s(),
            tick_end_s: vehicle.time_s() + c.dwell_ahead_s,
            pose: vehicle.true_pose(),
            paused: self.op.paused,
            program: &c.program,
            next: c.next,
            on_finish: c.on_finish,
            phase: c.phase,
            phase_driven_m: c.phase_driven_m,
            samples: &c.samples,
            planned_m: m.planned_m,
            driven_m: m.driven_m,
            cross_track_m: m.xte_now_m,
            heading_error_rad: wrap(vehicle.true_pose().yaw_rad - facing_yaw(self.drive.facing_up))
                .abs(),
            command: self.drive.previous,
            max_cross_track_m: m.max_xte_m(),
            min_clearance_m: m.min_clearance_m,
            fault: self.op.fault.as_deref(),
            link: self.link.as_ref(),
        }
    }
}

struct Runner<'a, V: ?Sized, S> {
    mission: &'a Mission,
    config: &'a SimConfig,
    vehicle: &'a mut V,
    sup: &'a mut S,
    s: State,
}

impl<V: Vehicle + ?Sized, S: Supervisor> Runner<'_, V, S> {
    fn emit(&mut self, event: Event) {
        let status = self.s.status(&*self.vehicle);
        self.sup.event(&event, &status);
    }

    /// One tick: takes the supervisor's directives.
    fn poll(&mut self) {
        self.s.cursor.tick += 1;
        self.s.link = self.vehicle.link();
        loop {
            let status = self.s.status(&*self.vehicle);
            let Some(directive) = self.sup.poll(&status) else { break };
            self.take(directive);
        }
    }

    /// The program's steps, in order, each sample's trip driven and its sample finished,
    /// until the last, a detach or an abort (why the mission's policy aborts the run).
    fn steps(&mut self) -> Option<&'static str> {
        loop {
            if self.s.op.pending.detach.is_some() {
                return None;
            }
            if self.s.op.pending.skip || self.s.op.pending.replan || self.s.op.pending.fit {
                self.redirect();
                // A skip or replan asked while paused leaves the run paused where it stands.
                if std::mem::take(&mut self.s.op.hold_after) && self.s.op.pending.detach.is_none() {
                    self.hold();
                }
                continue;
            }
            let step = self.s.cursor.program.steps.get(self.s.cursor.next).cloned()?;
            let index = step.sample + 1;
            let (status, taking, gave_up) = match &step.outcome {
                Outcome::Planned(trip) => match self.trip(Some(index), trip) {
                    TripEnd::Done(done) => (done.status, done.taking, done.gave_up),
                    TripEnd::Interrupted => continue,
                },
                Outcome::Skipped { why } => {
                    (SampleStatus::Skipped { why: why.clone() }, Taking::default(), false)
                }
                Outcome::Failed { why } => {
                    (SampleStatus::Failed { why: why.clone() }, Taking::default(), false)
                }
            };
            let failed = matches!(status, SampleStatus::Failed { .. });
            self.finish_sample(&step, status, taking);
            let mission = self.mission;
            if gave_up && mission.on_sample_failure.then == AfterRetries::Abort {
                return Some("a sample failed at its last attempt (on_sample_failure: then abort)");
            }
            if failed
                && (mission.on_unreachable == OnUnreachable::Abort
                    || self.s.cursor.program.aborted_at.is_some())
            {
                return Some("a sample failed (on_unreachable: abort)");
            }
        }
    }

    fn finish_sample(&mut self, step: &program::Step, status: SampleStatus, taking: Taking) {
        let sample = SampleReport {
            index: step.sample + 1,
            row: step.row,
            y_m: step.y_m,
            label: step.label.clone(),
            status,
        };
        self.s.cursor.samples.push(sample.clone());
        self.s.cursor.next += 1;
        let time_s = self.vehicle.time_s();
        let visit = self.s.cursor.samples.len();
        self.emit(Event::SampleDone { time_s, visit, sample, taking });
    }

    /// The filtered pose estimate.
    fn estimate(&mut self) -> FieldPose {
        let measured = self.vehicle.estimate();
        self.s.drive.estimator.update(measured, self.s.drive.previous, self.config.control.dt_s)
    }

    /// A vehicle fault, if there is one now: reported once (until the operator resumes) and
    /// turned into a pause. On a real robot (a vehicle with a link) an estimate the
    /// [`Watch`] cannot trust and the geofence are faults too: a wheel on the plants, or out
    /// of the headland in a row switch.
    fn faulted(&mut self, on_switch: bool) -> bool {
        let geofence = |vehicle: &V| {
            let pose = vehicle.true_pose();
            let (field, robot) = (&self.mission.field, &self.mission.robot);
            let row = clearance::check(field, robot, pose).violated_row;
            let breach = breach(field, robot, pose, row, on_switch)?;
            Some(format!("geofence: {}", breach.1))
        };
        let fault = match self.vehicle.fault() {
            Some(why) => Some(why),
            None if self.s.link.is_some() => self.implausible().or_else(|| geofence(self.vehicle)),
            None => None,
        };
        let Some(why) = fault else { return false };
        self.s.op.disturbances += 1;
        if self.s.op.fault.is_none() {
            self.s.op.fault = Some(why.clone());
            let (tick, time_s) = (self.s.cursor.tick, self.vehicle.time_s());
            let link = self.s.link.clone();
            self.emit(Event::Fault { tick, time_s, why, link });
        }
        self.s.op.pending.pause = true;
        true
    }

    /// Why a real robot's estimate cannot be trusted now, if it cannot (see [`watch`]).
    fn implausible(&mut self) -> Option<String> {
        let now = Observation {
            time_s: self.vehicle.time_s(),
            pose_in_field: self.vehicle.true_pose(),
            command: self.s.drive.previous,
            following: self.s.drive.following,
            velocity: self.vehicle.velocity(),
        };
        let why = self.s.watch.observe(now, &self.mission.field, &self.s.drive.limits)?;
        Some(format!("implausible estimate: {why}"))
    }

    /// One control period: send, advance, measure and check; then a tick. While the vehicle
    /// reports a fault, the command is only ever a braking one.
    fn step(&mut self, command: Command, stats: &mut PhaseStats, on_switch: bool) {
        let dt_s = self.config.control.dt_s;
        // A real robot (a vehicle with a link) is commanded to rest at once: its own drive
        // brakes, and a ramp of commands would carry it on over the plants or past a lost
        // link. The simulator has no faults.
        let command = match self.faulted(on_switch) {
            true if self.s.link.is_some() => Command::default(),
            true => self.s.drive.limits.clamp(self.s.drive.previous, Command::default(), dt_s),
            false => command,
        };
        let before = self.vehicle.true_pose();
        self.vehicle.send(command);
        self.vehicle.advance(dt_s);
        self.s.drive.previous = command;
        let pose = self.vehicle.true_pose();
        let moved = (pose.x_m - before.x_m).hypot(pose.y_m - before.y_m);
        stats.driven_m += moved;
        self.s.cursor.phase_driven_m += moved;
        let field = &self.mission.field;
        let robot = &self.mission.robot;
        let check = clearance::check(field, robot, pose);
        stats.clearance(check.clearance_m);
        self.s.measure.step(moved, check.clearance_m);
        // The geometry is checked until the phase's first problem: later ones follow from it.
        if !stats.has_problem()
            && let Some((row, why)) = breach(field, robot, pose, check.violated_row, on_switch)
        {
            stats.flag(Problem { row, why, time_s: self.vehicle.time_s(), pose });
        }
        self.poll();
    }

    /// Brings the robot to rest within the limits.
    fn stop(&mut self, stats: &mut PhaseStats, on_switch: bool) {
        while self.s.drive.previous != Command::default() {
            let command = self.s.drive.limits.clamp(
                self.s.drive.previous,
                Command::default(),
                self.config.control.dt_s,
            );
            self.step(command, stats, on_switch);
        }
    }
}

/// Whether the robot at `pose` breaks the field's geometry: a wheel on a row's plants (the
/// row `clearance::check` found violated), the robot out of the headland in a row switch, or
/// into a headland obstacle; the row, and why.
fn breach(
    field: &crate::field::Field,
    robot: &crate::robot::Robot,
    pose: FieldPose,
    violated_row: Option<u32>,
    on_switch: bool,
) -> Option<(Option<u32>, String)> {
    if let Some(row) = violated_row {
        Some((Some(row), format!("a wheel runs over the plants of row {row}")))
    } else if on_switch && !clearance::inside_headland(field, robot, pose) {
        Some((None, "the robot leaves the headland".to_string()))
    } else {
        clearance::obstacle_hit(field, robot, pose)
            .map(|o| (None, format!("the robot runs into the headland obstacle `{}`", o.name)))
    }
}

fn phase_name(phase: &Phase) -> &'static str {
    match phase {
        Phase::FollowLane { .. } => "FollowLane",
        Phase::SwitchLane { .. } => "SwitchLane",
        Phase::Sample { .. } => "Sample",
    }
}
