//! `order fastest`: the mission's samples (those a compilation plans) as a tour problem for
//! [`crate::planner::tour`], and the tour's order and sides for the compilation.

use serde::Serialize;

use super::Replan;
use crate::mission::Mission;
use crate::planner::tour::{self, Matrix, TourProblem, TourSequence};
use crate::planner::{Goal, LanePose};

/// What the program says of its tour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TourReport {
    /// The tour's cost in the mission's cost (seconds or metres; dwell aside), the finish
    /// included.
    pub cost: f64,
    /// No order and sides are cheaper.
    pub proven_optimal: bool,
    /// Rounds of local search (0 when solved exactly).
    pub rounds: u64,
    /// Samples in the tour (the others, which no way reaches, are planned after it).
    pub samples: usize,
}

/// The order to plan `what`'s samples in (indices into the mission's samples) with the state
/// each is taken from (`None`: left out of the tour, planned to the sample as usual), and the
/// report.
pub(super) fn fastest(
    mission: &Mission,
    what: &Replan,
) -> (Vec<(usize, Option<LanePose>)>, TourReport) {
    let matrix =
        Matrix::build(&mission.field, &mission.robot, mission.cost, &problem(mission, what));
    let found = tour::solve(&matrix, &mission.tour, &|| false);
    let mut order: Vec<(usize, Option<LanePose>)> =
        found.visits.iter().map(|v| (what.samples[v.group], Some(v.state))).collect();
    let report = TourReport {
        cost: found.cost,
        proven_optimal: found.proven_optimal,
        rounds: found.rounds,
        samples: order.len(),
    };
    // The samples no way reaches, in the listed order: their plans say why.
    let toured: Vec<usize> = order.iter().map(|(i, _)| *i).collect();
    order.extend(what.samples.iter().filter(|i| !toured.contains(i)).map(|&i| (i, None)));
    (order, report)
}

/// `what`'s samples as a tour problem: from its start, each sample's arm states (group g is
/// `what.samples[g]`), to the mission's finish, keeping the mission's sequences over them
/// (a replan's samples done are out of them).
pub fn problem(mission: &Mission, what: &Replan) -> TourProblem {
    let groups: Vec<Vec<LanePose>> = what
        .samples
        .iter()
        .map(|&i| {
            let s = &mission.samples[i];
            Goal { row: s.row, y_m: s.y_m }
                .arm_lanes(&mission.field)
                .map(|(lane, heading)| LanePose { lane, y_m: s.y_m, heading })
                .collect()
        })
        .collect();
    let mut group_of = vec![None; mission.samples.len()];
    for (g, &i) in what.samples.iter().enumerate() {
        group_of[i] = Some(g);
    }
    let sequences = mission
        .sequences
        .iter()
        .map(|q| TourSequence {
            groups: q.samples.iter().filter_map(|&i| group_of[i]).collect(),
            first: q.first,
        })
        .filter(|q| !q.groups.is_empty())
        .collect();
    TourProblem { start: what.start, groups, finish: mission.finish_pose(), sequences }
}
