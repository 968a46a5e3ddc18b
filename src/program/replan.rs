//! The replan policy: what a replan compiles (the samples still to do, from where the robot
//! stands), which planner the operator's "next planner" is, and when a replan is refused.
//! The runner and the live preview both apply it.

use super::Program;
use crate::field::Field;
use crate::mission::Mission;
use crate::planner::{LanePose, PlannerKind};
use crate::robot::Robot;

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
}
