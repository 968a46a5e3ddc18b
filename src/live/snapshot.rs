//! What a snapshot shows of a run: the phase in words, what is left of the plan, the path
//! ahead and the robot's trail on the map (in lane units across, metres along).

use std::f64::consts::FRAC_PI_2;

use super::timing::PlanStats;
use super::{Mark, Snapshot, Target};
use crate::control::wrap;
use crate::field::Field;
use crate::mission::Mission;
use crate::planner::{Heading, Leg};
use crate::program::{BudgetLeft, Outcome, Phase, Trip};
use crate::robot::FieldPose;
use crate::sim::Status;

/// What the supervisor has seen of the run, tick by tick, beyond what a [`Status`] holds.
#[derive(Debug, Default)]
pub(super) struct Seen {
    /// The largest cross-track error at any tick (every "now" a snapshot can show).
    pub cross_track_max_m: f64,
    /// The robot's track so far, in the field frame (see [`extend_trail`]).
    pub trail: Vec<(f64, f64)>,
    pub replans: usize,
}

impl Seen {
    pub(super) fn observe(&mut self, status: &Status<'_>) {
        self.cross_track_max_m =
            self.cross_track_max_m.max(status.cross_track_m).max(status.max_cross_track_m);
        extend_trail(&mut self.trail, (status.pose.x_m, status.pose.y_m));
    }
}

/// The lane whose centre is nearest to `x_m`.
pub(super) fn lane_at(field: &Field, x_m: f64) -> u32 {
    let lanes = field.lanes();
    let nearest = (x_m / field.row_spacing_m() + 0.5).round().max(0.0) as u32;
    nearest.clamp(*lanes.start(), *lanes.end())
}

/// The map's x of a lane (lanes at whole numbers).
pub(super) fn map_x(lane: u32) -> f64 {
    f64::from(lane)
}

/// The map's x of a point `x_m` across the field (lane j's centre at j).
fn map_x_of(field: &Field, x_m: f64) -> f64 {
    x_m / field.row_spacing_m() + 0.5
}

/// Corners of a trip's path on the map, from leg `from` on, on a field of rows `spacing_m`
/// apart (a switch around an obstacle by its corners). With `under_way`, leg `from` is
/// being driven: its start is behind the robot and left out.
pub(super) fn path_of(
    trip: &Trip,
    from: usize,
    under_way: bool,
    spacing_m: f64,
    out: &mut Vec<(f64, f64)>,
) {
    for (n, leg) in trip.plan.legs.iter().enumerate().skip(from) {
        let current = under_way && n == from;
        match leg {
            Leg::Drive { lane, from_y_m, to_y_m, .. } => {
                if !current {
                    out.push((map_x(*lane), *from_y_m));
                }
                out.push((map_x(*lane), *to_y_m));
            }
            Leg::Cross { y_m, from_lane, to_lane, via, .. } => {
                if !current {
                    out.push((map_x(*from_lane), *y_m));
                }
                out.extend(via.iter().map(|c| (c.x_m / spacing_m + 0.5, c.y_m)));
                out.push((map_x(*to_lane), *y_m));
            }
        }
    }
}

/// The trips after the current one: the remaining steps' and the finish.
fn later_trips<'s>(status: &'s Status<'_>) -> impl Iterator<Item = &'s Trip> + Clone {
    let program = status.program;
    let upcoming = program.steps.get(status.next + 1..).unwrap_or_default();
    upcoming
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Planned(trip) => Some(trip),
            _ => None,
        })
        .chain(if status.on_finish { None } else { program.finish.as_ref() })
}

/// What is left of the current phase, as a fraction (1 before it starts).
pub(super) fn phase_left(status: &Status<'_>, phase: &Phase) -> f64 {
    if status.phase.is_some() {
        1.0 - (status.phase_driven_m / phase.length_m().max(1e-9)).min(1.0)
    } else {
        1.0
    }
}

/// Metres and seconds left of the program in use: the rest of this phase, the rest of this
/// trip, the trips after it.
pub(super) fn remaining(status: &Status<'_>) -> (f64, f64) {
    let phase_at = status.phase.unwrap_or(0);
    let (mut metres, mut seconds) = (0.0, 0.0);
    if let Some(trip) = status.trip() {
        for (n, phase) in trip.phases.iter().enumerate().skip(phase_at) {
            let left = if n == phase_at { phase_left(status, phase) } else { 1.0 };
            metres += phase.length_m() * left;
            seconds += phase.duration_s() * left;
        }
    }
    for t in later_trips(status) {
        metres += t.length_m;
        seconds += t.duration_s;
    }
    (metres, seconds)
}

/// The mission's budget at `status`, against what is left of the program in use.
pub(super) fn budget_left(mission: &Mission, status: &Status<'_>) -> Option<BudgetLeft> {
    let (metres, seconds) = remaining(status);
    BudgetLeft::of(mission, (status.time_s, status.driven_m), (seconds, metres))
}

/// The robot's track so far: corners in the field frame, kept few. A move goes on the
/// last segment when it stays within a few centimetres of its line and keeps its way;
/// moves of less than that (a turn in place) wait until they add up.
pub(super) fn extend_trail(trail: &mut Vec<(f64, f64)>, p: (f64, f64)) {
    const TOLERANCE_M: f64 = 0.05;
    const MOST: usize = 4096;
    let Some(&b) = trail.last() else {
        trail.push(p);
        return;
    };
    let (bp, bp_m) = ((p.0 - b.0, p.1 - b.1), (p.0 - b.0).hypot(p.1 - b.1));
    if bp_m < TOLERANCE_M {
        return;
    }
    if let Some(&a) = trail.len().checked_sub(2).and_then(|i| trail.get(i)) {
        let ab = (b.0 - a.0, b.1 - a.1);
        let ab_m = ab.0.hypot(ab.1).max(1e-9);
        // p's distance from the line a-b, and the cosine between a-b and b-p.
        let off = (ab.0 * (p.1 - a.1) - ab.1 * (p.0 - a.0)).abs() / ab_m;
        let along = (ab.0 * bp.0 + ab.1 * bp.1) / (ab_m * bp_m);
        if off < TOLERANCE_M && along > 0.99 {
            if let Some(last) = trail.last_mut() {
                *last = p;
            }
            return;
        }
    }
    if trail.len() >= MOST {
        trail.drain(..MOST / 4);
    }
    trail.push(p);
}

/// What a status looks like to the UI.
pub(super) fn snapshot(
    mission: &Mission,
    status: &Status<'_>,
    plans: &PlanStats,
    seen: &Seen,
) -> Snapshot {
    let field = &mission.field;
    let pose = status.pose;
    let trip = status.trip();
    let program = status.program;
    let phase_at = status.phase.unwrap_or(0);
    let current: Option<&Phase> = trip.and_then(|t| t.phases.get(phase_at));
    let (remaining_m, remaining_s) = remaining(status);
    let mut next_phases: Vec<Phase> =
        trip.map(|t| t.phases.iter().skip(phase_at + 1).cloned().collect()).unwrap_or_default();
    for t in later_trips(status) {
        if next_phases.len() >= 3 {
            break;
        }
        next_phases.extend(t.phases.iter().cloned());
    }
    next_phases.truncate(3);
    let mut path = vec![(map_x(lane_at(field, pose.x_m)), pose.y_m)];
    if let Some(trip) = trip {
        path_of(trip, phase_at, status.phase.is_some(), field.row_spacing_m(), &mut path);
    }
    for t in later_trips(status).take(2) {
        path_of(t, 0, false, field.row_spacing_m(), &mut path);
    }
    let mut trail: Vec<(f64, f64)> =
        seen.trail.iter().map(|&(x, y)| (map_x_of(field, x), y)).collect();
    trail.push((map_x_of(field, pose.x_m), pose.y_m));
    let mut marks = vec![Mark::Pending; mission.samples.len()];
    let (mut ok, mut skipped, mut failed) = (0, 0, 0);
    for s in status.samples {
        let mark = Mark::of(&s.status);
        match mark {
            Mark::Done => ok += 1,
            Mark::Skipped => skipped += 1,
            _ => failed += 1,
        }
        if let Some(m) = marks.get_mut(s.index - 1) {
            *m = mark;
        }
    }
    let step = if status.on_finish { None } else { program.steps.get(status.next) };
    if let Some(mark) = step.and_then(|s| marks.get_mut(s.sample)) {
        *mark = Mark::Current;
    }
    let target = match step {
        Some(s) => Some(Target::Sample {
            index: s.sample + 1,
            row: s.row,
            y_m: s.y_m,
            label: s.label.clone(),
        }),
        None if status.on_finish => Some(Target::Finish),
        None => None,
    };
    let lane = lane_at(field, pose.x_m);
    let following = matches!(current, Some(Phase::FollowLane { .. })) && status.phase.is_some();
    Snapshot {
        time_s: status.time_s,
        eta_s: trip.map(|_| status.time_s + remaining_s),
        paused: status.paused,
        planner: program.planner.to_string(),
        pose: Some(pose),
        lane,
        lanes: *field.lanes().end(),
        row_length_m: field.row_length_m(),
        heading_up: pose.yaw_rad.sin() >= 0.0,
        phase: current.cloned(),
        facing_phase_end: current.is_none_or(|p| facing_end(p, pose)),
        target,
        action: trip.zip(status.phase).and_then(|(t, n)| t.plan.legs.get(n)).map(Leg::action),
        next_phases,
        samples_ok: ok,
        samples_skipped: skipped,
        samples_failed: failed,
        samples_total: mission.samples.len(),
        plans: plans.tallies(),
        replans: seen.replans,
        planned_m: status.planned_m,
        driven_m: status.driven_m,
        remaining_m,
        budget: budget_left(mission, status),
        cross_track_m: following.then_some(status.cross_track_m),
        cross_track_max_m: seen.cross_track_max_m.max(status.max_cross_track_m),
        min_clearance_m: status.min_clearance_m,
        marks,
        path,
        trail,
        candidate: None,
        fault: status.fault.map(str::to_string),
        link: status.link.cloned(),
    }
}

/// Whether the robot at `pose` already faces the way `phase` ends (within 10 degrees); only
/// a row switch can end facing the other way (the UI words it with `program::text::phase_now`).
fn facing_end(phase: &Phase, pose: FieldPose) -> bool {
    match phase {
        Phase::SwitchLane { heading, .. } => {
            let yaw = if *heading == Heading::Up { FRAC_PI_2 } else { -FRAC_PI_2 };
            wrap(pose.yaw_rad - yaw).abs() < 10f64.to_radians()
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{self, Program};

    fn demo() -> (Mission, Program) {
        let checked = crate::mission::check_file(std::path::Path::new("missions/demo.mission"));
        let mission = checked.mission.expect("the demo mission checks");
        // Planned for length: the switch below is the shortest plan's.
        let mission = Mission { cost: crate::planner::Cost::Length, ..mission };
        let program = program::compile(&mission);
        (mission, program)
    }

    /// A status at `pose` in phase `phase` of step `next`.
    fn status<'p>(program: &'p Program, next: usize, phase: usize, pose: FieldPose) -> Status<'p> {
        Status {
            tick: 1,
            time_s: 100.0,
            tick_end_s: 100.0,
            pose,
            paused: false,
            program,
            next,
            on_finish: false,
            phase: Some(phase),
            phase_driven_m: 0.4,
            samples: &[],
            planned_m: 0.0,
            driven_m: 0.0,
            cross_track_m: 0.0,
            heading_error_rad: 0.0,
            command: Default::default(),
            max_cross_track_m: 0.0,
            min_clearance_m: None,
            fault: None,
            link: None,
        }
    }

    #[test]
    fn the_turn_around_in_the_lane_switched_to_reads_turn_around() {
        // demo-8 with astar: the switch in the alley at 15 m from lane 5 to lane 4 that ends
        // facing up (the robot came down lane 5): in lane 4, the robot turns around there.
        let (mission, program) = demo();
        let at = program.steps.iter().enumerate().find_map(|(i, step)| match &step.outcome {
            Outcome::Planned(trip) => trip
                .phases
                .iter()
                .position(|p| {
                    matches!(
                        p,
                        Phase::SwitchLane { from_lane: 5, to_lane: 4, heading: Heading::Up, .. }
                    )
                })
                .map(|n| (i, n)),
            _ => None,
        });
        let (next, phase) = at.expect("the demo's switch from lane 5 to lane 4");
        let field = &mission.field;
        let pose =
            |lane: u32, yaw_rad: f64| FieldPose { x_m: field.lane_x_m(lane), y_m: 15.0, yaw_rad };
        let shown = |pose: FieldPose| {
            let s = snapshot(
                &mission,
                &status(&program, next, phase, pose),
                &PlanStats::default(),
                &Seen::default(),
            );
            // As the UI words it.
            crate::program::text::phase_now(&s.phase.expect("a phase"), s.lane, s.facing_phase_end)
        };
        // Leaving lane 5, facing across: a switch; in lane 4, still turning: a turn-around;
        // facing up in lane 4: the switch's end.
        assert_eq!(shown(pose(5, std::f64::consts::PI)), "switch in the alley at 15 m to lane 4");
        assert_eq!(
            shown(pose(4, std::f64::consts::PI)),
            "turn around in the alley at 15 m in lane 4, to face up"
        );
        assert_eq!(shown(pose(4, FRAC_PI_2)), "switch in the alley at 15 m to lane 4");
    }

    #[test]
    fn the_trail_keeps_corners_only() {
        let mut trail = Vec::new();
        for i in 0..=100 {
            extend_trail(&mut trail, (1.0, f64::from(i) * 0.1));
        }
        for i in 1..=50 {
            extend_trail(&mut trail, (1.0 + f64::from(i) * 0.02, 10.0));
        }
        for i in 1..=100 {
            extend_trail(&mut trail, (2.0, 10.0 - f64::from(i) * 0.1));
        }
        // Up, across (a small step at a time), down: four corners, give or take one at the
        // turn, each within the tolerance.
        assert!(trail.len() <= 5, "{trail:?}");
        let near = |q: (f64, f64)| trail.iter().any(|t| (t.0 - q.0).hypot(t.1 - q.1) <= 0.05);
        assert!(
            [(1.0, 0.0), (1.0, 10.0), (2.0, 10.0), (2.0, 0.0)].into_iter().all(near),
            "{trail:?}"
        );
        assert_eq!((trail[0], trail[trail.len() - 1]), ((1.0, 0.0), (2.0, 0.0)));
        // A sideways creep off a long segment is a corner, not a turn of the segment.
        let mut trail = vec![(0.0, 0.0), (0.0, 60.0)];
        for i in 1..=100 {
            extend_trail(&mut trail, (f64::from(i) * 0.01, 60.0 + f64::from(i) * 1e-4));
        }
        assert_eq!(trail[1], (0.0, 60.0), "{trail:?}");
    }

    #[test]
    fn the_path_ahead_starts_at_the_robot_not_behind_it() {
        // Part way along a lane, the path is the robot, then the rest of that lane: not the
        // lane's start, which is behind.
        let (mission, program) = demo();
        let (next, phase, lane, from_y, to_y) = program
            .steps
            .iter()
            .enumerate()
            .find_map(|(i, step)| match &step.outcome {
                Outcome::Planned(trip) => {
                    trip.phases.iter().enumerate().find_map(|(n, p)| match p {
                        Phase::FollowLane { lane, from_y_m: from_y, to_y_m: to_y, .. }
                            if (to_y - from_y).abs() > 5.0 =>
                        {
                            Some((i, n, *lane, *from_y, *to_y))
                        }
                        _ => None,
                    })
                }
                _ => None,
            })
            .expect("a lane phase");
        let y = (from_y + to_y) / 2.0;
        let pose = FieldPose { x_m: mission.field.lane_x_m(lane), y_m: y, yaw_rad: FRAC_PI_2 };
        let s = snapshot(
            &mission,
            &status(&program, next, phase, pose),
            &PlanStats::default(),
            &Seen::default(),
        );
        assert_eq!(&s.path[..2], &[(f64::from(lane), y), (f64::from(lane), to_y)]);
        assert_eq!(s.cross_track_m, Some(0.0), "a lane is followed");
    }
}
