//! The heuristics: the open list's estimate of the metres still to drive from a pose to the
//! nearest goal pose.
//!
//! - [`Search::h`] is the larger of the lane graph's bound (`h_lanes`) and, guided on a field
//!   with obstacles, the coarse grid's obstacle-aware distance (`coarse.rs`): the larger of
//!   two lower bounds is one.
//! - `h_lanes`, guided: from a pose among the rows, the lane graph's optimum from its lane
//!   (`astar` is built on the field without its obstacles, so going around one only adds to
//!   the metres), plus, on a field without alleys, the way out past the turning margin and
//!   back in when the goal is not straight ahead; from open ground, the shortest way into a
//!   goal lane through a crossing (a row end, at least the turning margin beyond it, or an
//!   alley) and along it; never less than the straight line. Unguided: the straight line to
//!   the nearer goal pose.
//!
//! Admissible, as far as they go: they count metres only, never the rotation cost of turning
//! in place, so they stay below the search's costs (`run` allows one full turn's rotation
//! cost for that when it takes a completion). Two slacks are not covered: a pose within
//! `goal_tolerance_m` of a goal pose has arrived, so the distance to the goal pose itself can
//! exceed what is left by up to the tolerance square's diagonal; and the coarse distance is a
//! lower bound only up to how finely its cells are sampled (`coarse.rs`). They are not
//! consistent, and need not be: the search reopens a state whenever it reaches it cheaper.

use super::{Search, Target};
use crate::planner::{Destination, Heading, LanePose, Planner};
use crate::robot::FieldPose;

impl<'a> Search<'a> {
    /// The heuristic: a lower bound on the metres still to drive; the larger of the lane
    /// graph's and (where the field has obstacles) the coarse grid's.
    pub(super) fn h(&self, p: FieldPose, dest: Destination, targets: &[Target]) -> f64 {
        let lanes = self.h_lanes(p, dest, targets);
        match (self.coarse, self.options.guided) {
            (Some(c), true) => lanes.max(c.h(p.x_m, p.y_m)),
            _ => lanes,
        }
    }

    /// The lane graph's heuristic (or, unguided, the straight line).
    fn h_lanes(&self, p: FieldPose, dest: Destination, targets: &[Target]) -> f64 {
        let straight_m = targets
            .iter()
            .map(|t| (p.x_m - t.x_m).hypot(p.y_m - t.y_m))
            .fold(f64::INFINITY, f64::min);
        if !self.options.guided {
            return straight_m;
        }
        // To turn at all the robot's centre must be this far beyond a row end; alleys are
        // wide open, so a crossing there needs no margin.
        let margin_m = self.footprint.turn_margin_m();
        let bin = self.footprint.bin(p.yaw_rad);
        if self.among_rows(p) {
            let heading = if p.yaw_rad.sin() > 0.0 { Heading::Up } else { Heading::Down };
            let pose = LanePose { lane: self.lane_at(p.x_m), y_m: p.y_m, heading };
            let Ok(plan) = self.astar.plan_to(pose, dest) else {
                return straight_m;
            };
            let straight_in = targets.iter().any(|t| {
                t.lane == pose.lane
                    && self.footprint.bin(t.yaw_rad) == bin
                    && (plan.length_m - (t.y_m - p.y_m).abs()).abs() < 1e-9
            });
            // Without alleys, any other way out of the lane is over a row end: out beyond
            // the margin, and back in.
            let out_and_in_m =
                if straight_in || !self.field.alleys().is_empty() { 0.0 } else { 2.0 * margin_m };
            return (plan.length_m + out_and_in_m).max(straight_m);
        }
        // Open ground: into a goal lane at a crossing and along it. Over a row end, the last
        // turn is at least the margin beyond it; the lane's centre may be entered up to half a
        // spacing to its side (as far as the lane goes).
        let half_m = self.field.row_spacing_m() / 2.0;
        let length_m = self.field.row_length_m();
        let planted = &self.planted;
        let mut best = f64::INFINITY;
        for t in targets {
            let lateral_m = ((p.x_m - t.x_m).abs() - half_m).max(0.0);
            // In the goal lane's corridor facing the arm's way: maybe straight in.
            if self.lane_at(p.x_m) == t.lane && self.footprint.bin(t.yaw_rad) == bin {
                best = best.min((p.y_m - t.y_m).abs());
            }
            for &crossing_y_m in self.field.crossings_y_m() {
                let beyond_m = if crossing_y_m <= 0.0 {
                    -margin_m
                } else if crossing_y_m >= length_m {
                    length_m + margin_m
                } else {
                    crossing_y_m
                };
                // Through planted rows the robot only goes along them: lateral and along
                // add up; on one headland or in one alley, the straight line.
                let (lo_m, hi_m) = (p.y_m.min(beyond_m), p.y_m.max(beyond_m));
                let through_rows = planted.iter().any(|&(a, b)| a < hi_m && b > lo_m);
                let to_crossing_m = if through_rows {
                    lateral_m + (hi_m - lo_m)
                } else {
                    lateral_m.hypot(p.y_m - beyond_m)
                };
                best = best.min(to_crossing_m + (beyond_m - t.y_m).abs());
            }
        }
        // Both are lower bounds, so the larger is.
        best.max(straight_m)
    }
}
