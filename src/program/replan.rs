//! The replan policy: what a replan compiles (the samples still to do, from where the robot
//! stands), which planner the operator's "next planner" is, and when a replan is refused.
//! The runner and the live preview both apply it.

use super::Program;
use crate::field::Field;
use crate::mission::Mission;
use std::f64::consts::FRAC_PI_2;

use crate::planner::{Heading, LanePose, PlannerKind};
use crate::robot::{FieldPose, Robot};

/// What to compile: by default the whole mission from its start; a live run replans the
/// samples still to do from where the robot stands, possibly with another planner.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    pub start: LanePose,
    /// Indices into [`Mission::samples`], in the mission's order.
    pub samples: Vec<usize>,
    /// Plan every sample (and the finish) with this planner instead of the mission's.
    pub planner: Option<PlannerKind>,
}

impl Replan {
    /// The whole mission.
    pub fn all(mission: &Mission) -> Replan {
        Replan {
            start: mission.start,
            samples: (0..mission.samples.len()).collect(),
            planner: None,
        }
    }
}

/// How far from a lane's centre line, and how far from facing along it, a robot may stand
/// to be planned from that lane.
const IN_LANE_M: f64 = 0.25;
const ALONG_LANE_DEG: f64 = 15.0;

/// The planner pose of a robot standing at `pose_in_field`: in a lane (within 25 cm of its
/// centre line), inside the rows' length, facing along it (within 15 degrees); else why not
/// (a robot continued from a journal must stand where a plan can start).
pub fn lane_pose_at(field: &Field, pose_in_field: FieldPose) -> Result<LanePose, String> {
    let FieldPose { x_m, y_m, yaw_rad } = pose_in_field;
    let lane = field
        .lanes()
        .min_by(|a, b| {
            (field.lane_x_m(*a) - x_m).abs().total_cmp(&(field.lane_x_m(*b) - x_m).abs())
        })
        .unwrap_or(0);
    let off_m = (field.lane_x_m(lane) - x_m).abs();
    if !off_m.is_finite() || off_m > IN_LANE_M {
        return Err(format!(
            "it stands {off_m:.2} m off the centre of lane {lane}, the nearest (at most {IN_LANE_M} m)"
        ));
    }
    if !(0.0..=field.row_length_m()).contains(&y_m) {
        return Err(format!(
            "it stands at y {y_m:.2} m, beyond the rows (0 to {} m)",
            field.row_length_m()
        ));
    }
    let up = yaw_rad.sin() >= 0.0;
    let off_rad = yaw_rad - if up { FRAC_PI_2 } else { -FRAC_PI_2 };
    let along_deg = off_rad.sin().atan2(off_rad.cos()).abs().to_degrees();
    if along_deg > ALONG_LANE_DEG {
        return Err(format!(
            "it faces {along_deg:.0} degrees off the lane (at most {ALONG_LANE_DEG})"
        ));
    }
    let heading = if up { Heading::Up } else { Heading::Down };
    Ok(LanePose { lane, y_m, heading })
}

/// The planner after `kind`, in [`PlannerKind::ALL`]'s order, wrapping round, passing over
/// planners that cannot plan on `field` for `robot` at all (the DQN planners on a field with
/// alleys).
pub fn next_planner(kind: PlannerKind, field: &Field, robot: &Robot) -> PlannerKind {
    let all = PlannerKind::ALL;
    let at = all.iter().position(|k| *k == kind).unwrap_or(0);
    (1..=all.len())
        .map(|k| all[(at + k) % all.len()])
        .find(|k| k.unfit(field, robot).is_none())
        .unwrap_or(kind)
}

/// Why a replan is refused: the planner asked for plans fewer of the samples left than the
/// planner in use did, so the run keeps the planner in use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{asked} plans only {planned} of the {before} samples {current} planned")]
pub struct FewerSamples {
    pub asked: PlannerKind,
    pub planned: usize,
    pub current: PlannerKind,
    pub before: usize,
}

/// The policy: a `candidate` compiled with `asked` is refused when it plans fewer samples
/// than the `before` that `current` planned of the same samples.
pub fn fewer_samples(
    candidate: &Program,
    asked: PlannerKind,
    current: PlannerKind,
    before: usize,
) -> Option<FewerSamples> {
    let planned = candidate.totals.planned;
    (planned < before).then_some(FewerSamples { asked, planned, current, before })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Field, builtin};

    fn field(name: &str) -> Field {
        Field::from_yaml_str(builtin::yaml(name).expect("shipped"), name).expect("valid")
    }

    #[test]
    fn the_next_planner_wraps_and_passes_over_unfit_ones() {
        let robot = Robot::AMIGA;
        let paper = field("paper-65");
        assert_eq!(next_planner(PlannerKind::Heuristic, &paper, &robot), PlannerKind::Astar);
        assert_eq!(next_planner(PlannerKind::HybridAstar, &paper, &robot), PlannerKind::Heuristic);
        // The DQN planners know no headland obstacles: on the yard, astar's next is hybrid.
        let yard = field("yard-12");
        assert_eq!(next_planner(PlannerKind::Astar, &yard, &robot), PlannerKind::HybridAstar);
    }

    #[test]
    fn a_robot_in_a_lane_is_planned_from_it_and_one_elsewhere_is_told_why_not() {
        let field = field("demo-8");
        let x = field.lane_x_m(3);
        let at = |x_m, y_m, yaw_deg: f64| {
            lane_pose_at(&field, FieldPose { x_m, y_m, yaw_rad: yaw_deg.to_radians() })
        };
        assert_eq!(
            at(x + 0.1, 12.0, 95.0),
            Ok(LanePose { lane: 3, y_m: 12.0, heading: Heading::Up })
        );
        assert_eq!(at(x, 12.0, -88.0).map(|p| p.heading), Ok(Heading::Down));
        assert!(at(x + 0.38, 12.0, 90.0).expect_err("on a row").contains("off the centre of lane"));
        assert!(at(x, -1.0, 90.0).expect_err("headland").contains("beyond the rows"));
        assert!(at(x, 12.0, 45.0).expect_err("askew").contains("45 degrees off"));
        assert!(at(f64::NAN, 12.0, 90.0).is_err());
    }
}
