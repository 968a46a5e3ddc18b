//! The runner: executes a program's phases on a [`Vehicle`], one control period at a time,
//! and checks every step.

use crate::control::pid::{Switch, facing_yaw};
use crate::control::{Command, Estimator, Limits, Pose2, approach_speed, mpc, time_to_brake, wrap};
use crate::mission::{Mission, OnUnreachable};
use crate::planner::Heading;
use crate::program::{Crossing, Direction, Outcome, Phase, Program, Trip};

use super::SimConfig;
use super::report::{Failure, PhaseReport, Report, SampleReport, SampleStatus, Totals};
use super::safety;
use super::vehicle::Vehicle;

/// What the runner reports as it goes (for progress lines and the journal).
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    PhaseDone { time_s: f64, phase: PhaseReport },
    SampleDone { time_s: f64, sample: SampleReport },
}

/// Runs `program` on `vehicle` and reports what happened.
pub fn run<V: Vehicle>(
    mission: &Mission,
    program: &Program,
    config: &SimConfig,
    vehicle: &mut V,
    mut on_event: impl FnMut(&Event),
) -> Report {
    let mut r = Runner {
        mission,
        config,
        limits: Limits::of(&mission.robot),
        previous: Command::default(),
        estimator: Estimator::new(config.control.estimator_gain),
        facing_up: mission.start.heading == Heading::Up,
        lane_xte_sq: 0.0,
        lane_steps: 0,
        max_xte: 0.0,
        max_heading: 0.0,
        min_clearance: None,
        driven: 0.0,
        planned: 0.0,
        phases: Vec::new(),
        failures: Vec::new(),
    };
    let mut samples = Vec::new();
    let mut aborted = false;
    for step in &program.steps {
        let index = step.sample + 1;
        let label = step.label.clone();
        let status = match &step.outcome {
            Outcome::Planned(trip) => r.trip(vehicle, Some(index), trip, &mut on_event),
            Outcome::Skipped { why } => SampleStatus::Skipped { why: why.clone() },
            Outcome::Failed { why } => SampleStatus::Failed { why: why.clone() },
        };
        let failed = matches!(status, SampleStatus::Failed { .. });
        let sample = SampleReport { index, row: step.row, y_m: step.y_m, label, status };
        on_event(&Event::SampleDone { time_s: vehicle.time_s(), sample: sample.clone() });
        samples.push(sample);
        if failed
            && (mission.on_unreachable == OnUnreachable::Abort || program.aborted_at.is_some())
        {
            aborted = true;
            break;
        }
    }
    if !aborted && let Some(trip) = &program.finish {
        r.trip(vehicle, None, trip, &mut on_event);
    }
    let count = |f: fn(&SampleStatus) -> bool| samples.iter().filter(|s| f(&s.status)).count();
    let totals = Totals {
        ok: count(|s| matches!(s, SampleStatus::Ok { .. })),
        skipped: count(|s| matches!(s, SampleStatus::Skipped { .. })),
        failed: count(|s| matches!(s, SampleStatus::Failed { .. })),
        planned_m: r.planned,
        driven_m: r.driven,
        sim_time_s: vehicle.time_s(),
        max_cross_track_m: r.max_xte,
        rms_cross_track_m: (r.lane_xte_sq / r.lane_steps.max(1) as f64).sqrt(),
        max_heading_error_deg: r.max_heading.to_degrees(),
        min_clearance_m: r.min_clearance,
    };
    Report {
        mission: mission.name.clone(),
        field: mission.field.name().to_string(),
        seed: config.seed,
        samples,
        phases: r.phases,
        failures: r.failures,
        totals,
        aborted,
    }
}

struct Runner<'a> {
    mission: &'a Mission,
    config: &'a SimConfig,
    limits: Limits,
    previous: Command,
    estimator: Estimator,
    facing_up: bool,
    lane_xte_sq: f64,
    lane_steps: usize,
    max_xte: f64,
    max_heading: f64,
    min_clearance: Option<f64>,
    driven: f64,
    planned: f64,
    phases: Vec<PhaseReport>,
    failures: Vec<Failure>,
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
    problem_at: Option<(f64, Pose2)>,
}

impl Runner<'_> {
    /// Drives one trip; returns the sample's status (for the finish trip, the status is
    /// ignored).
    fn trip<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        sample: Option<usize>,
        trip: &Trip,
        on_event: &mut impl FnMut(&Event),
    ) -> SampleStatus {
        self.planned += trip.length_m;
        let mut first_problem: Option<String> = None;
        for (n, phase) in trip.phases.iter().enumerate() {
            let started = vehicle.time_s();
            let mut stats = PhaseStats::default();
            let status = match phase {
                Phase::FollowLane { lane, to_y, heading, direction, .. } => {
                    self.follow_lane(
                        vehicle,
                        *lane,
                        *to_y,
                        *heading == Heading::Up,
                        *direction == Direction::Forward,
                        &mut stats,
                    );
                    None
                }
                Phase::SwitchLane { at, y, from_lane, to_lane, heading, .. } => {
                    self.switch_lane(
                        vehicle,
                        *at,
                        *y,
                        *from_lane,
                        *to_lane,
                        *heading == Heading::Up,
                        &mut stats,
                    );
                    None
                }
                Phase::Sample { row, y, dwell_s, .. } => {
                    Some(self.sample(vehicle, trip, *row, *y, *dwell_s))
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
                self.failures.push(failure);
            }
            let end = vehicle.true_pose();
            let report = PhaseReport {
                sample,
                phase: phase_name(phase),
                controller: phase.controller(),
                planned_m: phase.length_m(),
                driven_m: stats.driven,
                time_s: vehicle.time_s() - started,
                max_cross_track_m: stats.max_xte,
                rms_cross_track_m: (stats.xte_sq / stats.steps.max(1) as f64).sqrt(),
                max_heading_error_deg: stats.max_heading.to_degrees(),
                min_clearance_m: stats.min_clearance,
                end_lateral_m: self.lateral_error(phase, end),
                end_heading_deg: self.heading_error(end).to_degrees(),
            };
            on_event(&Event::PhaseDone { time_s: vehicle.time_s(), phase: report.clone() });
            self.phases.push(report);
            if let Some(Err(why)) = status
                && first_problem.is_none()
            {
                let pose = vehicle.true_pose();
                self.failures.push(Failure {
                    time_s: vehicle.time_s(),
                    sample,
                    phase: name,
                    x_m: pose.x_m,
                    y_m: pose.y_m,
                    row: None,
                    why: why.clone(),
                });
                first_problem = Some(why);
            }
        }
        match first_problem {
            None => {
                let end = vehicle.true_pose();
                let lane_x = self.mission.field.lane_x_m(trip.end.lane);
                SampleStatus::Ok {
                    y_error_m: (end.y_m - trip.end.y).abs(),
                    lateral_error_m: (end.x_m - lane_x).abs(),
                }
            }
            Some(why) => SampleStatus::Failed { why },
        }
    }

    /// Lateral distance from the lane a phase ends in.
    fn lateral_error(&self, phase: &Phase, end: Pose2) -> f64 {
        let lane = match phase {
            Phase::FollowLane { lane, .. } => *lane,
            Phase::SwitchLane { to_lane, .. } => *to_lane,
            Phase::Sample { .. } => return 0.0,
        };
        (end.x_m - self.mission.field.lane_x_m(lane)).abs()
    }

    fn heading_error(&self, pose: Pose2) -> f64 {
        wrap(pose.yaw_rad - facing_yaw(self.facing_up)).abs()
    }

    /// The filtered pose estimate.
    fn estimate<V: Vehicle>(&mut self, vehicle: &mut V) -> Pose2 {
        let measured = vehicle.estimate();
        self.estimator.update(measured, self.previous, self.config.control.dt_s)
    }

    /// One control period: send, advance, measure and check.
    fn step<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        command: Command,
        stats: &mut PhaseStats,
        on_switch: bool,
    ) {
        let dt = self.config.control.dt_s;
        let before = vehicle.true_pose();
        vehicle.send(command);
        vehicle.advance(dt);
        self.previous = command;
        let pose = vehicle.true_pose();
        let moved = (pose.x_m - before.x_m).hypot(pose.y_m - before.y_m);
        stats.driven += moved;
        self.driven += moved;
        let field = &self.mission.field;
        let robot = &self.mission.robot;
        let check = safety::check(field, robot, pose);
        if let Some(c) = check.clearance_m {
            stats.min_clearance = Some(stats.min_clearance.map_or(c, |m: f64| m.min(c)));
            self.min_clearance = Some(self.min_clearance.map_or(c, |m: f64| m.min(c)));
        }
        if stats.problem.is_none() {
            if let Some(row) = check.violated_row {
                stats.problem =
                    Some((Some(row), format!("a wheel runs over the plants of row {row}")));
                stats.problem_at = Some((vehicle.time_s(), pose));
            } else if on_switch && !safety::inside_headland(field, robot, pose) {
                stats.problem = Some((None, "the robot leaves the headland".to_string()));
                stats.problem_at = Some((vehicle.time_s(), pose));
            }
        }
    }

    /// Brings the robot to rest within the limits.
    fn stop<V: Vehicle>(&mut self, vehicle: &mut V, stats: &mut PhaseStats, on_switch: bool) {
        while self.previous != Command::default() {
            let command =
                self.limits.clamp(self.previous, Command::default(), self.config.control.dt_s);
            self.step(vehicle, command, stats, on_switch);
        }
    }

    /// Steps a phase may take before it is called stuck.
    fn step_budget(&self, length_m: f64) -> usize {
        let slowest =
            self.mission.robot.reverse_speed_mps.min(self.mission.robot.speed_mps).max(0.01);
        ((5.0 * length_m / slowest + 120.0) / self.config.control.dt_s) as usize
    }

    fn follow_lane<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        lane: u32,
        to_y: f64,
        up: bool,
        forward: bool,
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let lane_x = self.mission.field.lane_x_m(lane);
        let face = facing_yaw(up);
        self.facing_up = up;
        let start = vehicle.true_pose();
        // Travel along +y when facing up and driving forward, or facing down and reversing.
        let travel = if up == forward { 1.0 } else { -1.0 };
        let sign = if forward { 1.0 } else { -1.0 };
        let top = if forward { self.limits.speed_mps } else { self.limits.reverse_speed_mps };
        let budget = self.step_budget((to_y - start.y_m).abs());
        for _ in 0..budget {
            let est = self.estimate(vehicle);
            let remaining = (to_y - est.y_m) * travel;
            if time_to_brake(remaining, self.previous.speed_mps, self.limits.accel_mps2, c.dt_s) {
                break;
            }
            let lateral = if up { lane_x - est.x_m } else { est.x_m - lane_x };
            let mut refs = Vec::with_capacity(c.mpc.horizon);
            let mut left = remaining;
            for _ in 0..c.mpc.horizon {
                let v = approach_speed(left, top, self.limits.accel_mps2, c.creep_mps);
                refs.push(sign * v);
                left -= v * c.dt_s;
            }
            let input = mpc::MpcInput {
                lateral_m: lateral,
                heading_rad: wrap(est.yaw_rad - face),
                previous: self.previous,
                speed_ref_mps: refs,
                forward,
            };
            let command = match mpc::solve(&c.mpc, &self.limits, c.dt_s, &input) {
                Ok(command) => command,
                Err(e) => {
                    if stats.problem.is_none() {
                        stats.problem = Some((None, e.to_string()));
                        stats.problem_at = Some((vehicle.time_s(), vehicle.true_pose()));
                    }
                    break;
                }
            };
            self.step(vehicle, command, stats, false);
            let truth = vehicle.true_pose();
            let xte = (truth.x_m - lane_x).abs();
            stats.xte_sq += xte * xte;
            stats.steps += 1;
            stats.max_xte = stats.max_xte.max(xte);
            stats.max_heading = stats.max_heading.max(wrap(truth.yaw_rad - face).abs());
        }
        self.stop(vehicle, stats, false);
        self.lane_xte_sq += stats.xte_sq;
        self.lane_steps += stats.steps;
        self.max_xte = self.max_xte.max(stats.max_xte);
        self.max_heading = self.max_heading.max(stats.max_heading);
    }

    #[allow(clippy::too_many_arguments)]
    fn switch_lane<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        at: Crossing,
        y: f64,
        from_lane: u32,
        to_lane: u32,
        up: bool,
        stats: &mut PhaseStats,
    ) {
        let c = self.config.control;
        let field = &self.mission.field;
        // Turning in place sweeps a circle of the footprint's half diagonal: all of it must
        // be clear of the rows before the turn.
        let robot = &self.mission.robot;
        let half_diagonal =
            (robot.length_m / 2.0).hypot((robot.track_m + robot.wheel_width_m) / 2.0);
        let clear = half_diagonal + c.headland_margin_m;
        let exit_y = match at {
            Crossing::Bottom => -clear,
            Crossing::Top => field.row_length_m() + clear,
            Crossing::Alley(alley_y) => alley_y,
        };
        let (from_x, to_x) = (field.lane_x_m(from_lane), field.lane_x_m(to_lane));
        let lateral = (to_x - from_x).abs() + 2.0 * (exit_y - y).abs();
        let mut switch = Switch::plan(&c, from_x, to_x, y, exit_y, self.facing_up, up);
        let budget = self.step_budget(lateral + 10.0);
        for _ in 0..budget {
            let est = self.estimate(vehicle);
            let Some(command) = switch.command(est, self.previous, &self.limits, &c) else { break };
            self.step(vehicle, command, stats, true);
        }
        if switch.stage().is_some() && stats.problem.is_none() {
            stats.problem = Some((None, "the row switch did not finish in time".to_string()));
            stats.problem_at = Some((vehicle.time_s(), vehicle.true_pose()));
        }
        self.stop(vehicle, stats, true);
        self.facing_up = up;
    }

    /// Checks that the robot stands at the sample with the row on the arm side, then dwells.
    fn sample<V: Vehicle>(
        &mut self,
        vehicle: &mut V,
        trip: &Trip,
        row: u32,
        y: f64,
        dwell_s: f64,
    ) -> Result<(), String> {
        let pose = vehicle.true_pose();
        let lane_x = self.mission.field.lane_x_m(trip.end.lane);
        let tol = self.config.sample_tol_m;
        let heading = wrap(pose.yaw_rad - facing_yaw(trip.end.heading == Heading::Up)).abs();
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
        } else if (pose.x_m - self.mission.field.row_x_m(row)).abs()
            > self.mission.robot.arm_reach_m
        {
            let d = (pose.x_m - self.mission.field.row_x_m(row)).abs();
            Err(format!(
                "row {row} is {d:.2} m away, beyond the arm's reach of {} m",
                self.mission.robot.arm_reach_m
            ))
        } else if heading > 10.0_f64.to_radians() {
            Err(format!(
                "stopped {:.1} deg askew; the row is not on the arm's side",
                heading.to_degrees()
            ))
        } else {
            Ok(())
        };
        vehicle.send(Command::default());
        vehicle.advance(dwell_s);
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
