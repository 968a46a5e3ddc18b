//! Move generation: the primitives the search expands a pose by.
//!
//! [`Search::successors`] gives every move from a pose as `(pose, metres driven, bins turned
//! in place)`, each with every pose along it clear: among the rows only the moves along the
//! lane (`lane_moves`: straight steps and, guided, straight to a goal pose, a row end's
//! turning point or an alley); on open ground straight steps forward and in reverse, arcs
//! (with [`Options::arcs`](super::Options::arcs)), one-bin rotations in place, lining up with
//! the nearest lane centres (`line_up`) and, guided, turns in place to face along or across
//! the rows (`turn_to_cardinals`), plus the moves along the lane when facing along one at its
//! centre. The order of the moves is part of the search's result: the open list breaks ties
//! on f to the later node.

use std::f64::consts::TAU;

use super::{Search, Target, yaw_of};
use crate::planner::Heading;
use crate::robot::FieldPose;

impl<'a> Search<'a> {
    /// The moves from `p`, with the metres each drives and the bins it turns in place,
    /// every pose along them clear.
    pub(super) fn successors(
        &self,
        p: FieldPose,
        targets: &[Target],
    ) -> Vec<(FieldPose, f64, f64)> {
        let o = self.options;
        let mut out = Vec::new();
        if self.among_rows(p) || (self.options.guided && self.along_a_lane(p)) {
            self.lane_moves(p, targets, &mut out);
            if self.among_rows(p) {
                return out;
            }
        }
        let bin = TAU / self.footprint.bins() as f64;
        for dir in [1.0, -1.0] {
            // Straight.
            if let Some(q) = self.sweep(p, dir * o.step_m, 0.0) {
                out.push((q, o.step_m, 0.0));
            }
            // Arcs to either side.
            for side in [1.0, -1.0].into_iter().filter(|_| o.arcs) {
                let turn = side * o.arc_bins as f64 * bin;
                if let Some(q) = self.sweep(p, dir * o.step_m, turn) {
                    out.push((q, o.step_m, 0.0));
                }
            }
        }
        for side in [1.0, -1.0] {
            let q = FieldPose { yaw_rad: (p.yaw_rad + side * bin).rem_euclid(TAU), ..p };
            if self.clear(q) {
                out.push((q, 0.0, 1.0));
            }
        }
        // Lining up with a lane is a move of both searches: the rows are entered on a lane's
        // centreline only.
        self.line_up(p, &mut out);
        if o.guided {
            self.turn_to_cardinals(p, &mut out);
        }
        out
    }

    /// Along the lane: straight steps, and (guided) straight to the goal or out of the rows.
    fn lane_moves(&self, p: FieldPose, targets: &[Target], out: &mut Vec<(FieldPose, f64, f64)>) {
        let o = self.options;
        let up = p.yaw_rad.sin() > 0.0;
        let yaw_rad = yaw_of(if up { Heading::Up } else { Heading::Down });
        let mut ends: Vec<f64> = vec![p.y_m + o.step_m, p.y_m - o.step_m];
        if o.guided {
            // Out of the rows far enough to turn: the footprint's reach beyond the row end
            // or alley edge.
            let reach_m = self.exit_margin_m();
            let length_m = self.field.row_length_m();
            ends.push(-reach_m);
            ends.push(length_m + reach_m);
            for a in self.field.alleys() {
                ends.push(a.y_m);
            }
            for t in targets {
                if (t.x_m - p.x_m).abs() < 1e-6
                    && self.footprint.bin(t.yaw_rad) == self.footprint.bin(yaw_rad)
                {
                    ends.push(t.y_m);
                }
            }
        }
        for y_m in ends {
            let dy_m = y_m - p.y_m;
            if dy_m.abs() < 1e-9 {
                continue;
            }
            let q = FieldPose { x_m: p.x_m, y_m, yaw_rad };
            if self.straight_clear(p, q) {
                out.push((q, dy_m.abs(), 0.0));
            }
        }
    }

    /// How far beyond a row end the robot's centre goes before it turns, so that it may
    /// face any way there: the masks' reach, rounded up to a state cell.
    pub(super) fn exit_margin_m(&self) -> f64 {
        let state_m = self.options.state_m;
        (self.footprint.clear_of_rows_m() / state_m).ceil() * state_m
    }

    /// Whether p faces along the rows at a lane centre (on open ground, about to enter).
    pub(super) fn along_a_lane(&self, p: FieldPose) -> bool {
        let x_m = self.field.lane_x_m(self.lane_at(p.x_m));
        self.footprint.faces_along(self.footprint.bin(p.yaw_rad)) && (p.x_m - x_m).abs() < 1e-6
    }

    /// On open ground facing across the rows: straight to the nearest lane centre on either
    /// side.
    fn line_up(&self, p: FieldPose, out: &mut Vec<(FieldPose, f64, f64)>) {
        let bin = self.footprint.bin(p.yaw_rad);
        let across = [self.footprint.bin(0.0), self.footprint.bin(std::f64::consts::PI)];
        if !across.contains(&bin) {
            return;
        }
        let spacing_m = self.field.row_spacing_m();
        let lanes = self.field.lanes();
        let j = p.x_m / spacing_m + 0.5;
        for lane in [j.floor(), j.ceil(), j.floor() - 1.0, j.ceil() + 1.0] {
            if lane < f64::from(*lanes.start()) || lane > f64::from(*lanes.end()) {
                continue;
            }
            let x_m = self.field.lane_x_m(lane as u32);
            let dx_m = x_m - p.x_m;
            if dx_m.abs() < 1e-9 {
                continue;
            }
            let q = FieldPose { x_m, ..p };
            if self.straight_clear(p, q) {
                out.push((q, dx_m.abs(), 0.0));
            }
        }
    }

    /// In place to each of the four headings along and across the rows, every bin on the
    /// way clear (the turns a row change is made of, in one move instead of one bin each).
    fn turn_to_cardinals(&self, p: FieldPose, out: &mut Vec<(FieldPose, f64, f64)>) {
        let quarter = self.footprint.bins() / 4;
        let step_rad = TAU / self.footprint.bins() as f64;
        for k in 0..4 {
            let mut on_the_way = Vec::new();
            let clear = self.rotate_clear(p, (k * quarter) as f64 * step_rad, &mut on_the_way);
            // Itself, or the one-bin rotations the caller already made, are not new moves.
            if clear && let Some(&q) = on_the_way.last().filter(|_| on_the_way.len() > 1) {
                let yaw_rad = (k * quarter) as f64 * step_rad;
                out.push((FieldPose { yaw_rad, ..q }, 0.0, on_the_way.len() as f64));
            }
        }
    }

    /// The pose after driving `distance` (negative: reverse) while turning by `turn` (0:
    /// straight), if every pose on the way is clear.
    fn sweep(&self, p: FieldPose, distance: f64, turn: f64) -> Option<FieldPose> {
        let n = (distance.abs() / self.grid.resolution_m()).ceil().max(1.0) as usize;
        let mut q = p;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            q = advance(p, distance * t, turn * t);
            if !self.clear(q) {
                return None;
            }
        }
        Some(FieldPose { yaw_rad: q.yaw_rad.rem_euclid(TAU), ..q })
    }
}

/// The pose after driving `distance` along an arc that turns by `turn` (a straight line when
/// `turn` is 0).
pub(super) fn advance(p: FieldPose, distance: f64, turn: f64) -> FieldPose {
    if turn.abs() < 1e-12 {
        return FieldPose {
            x_m: p.x_m + distance * p.yaw_rad.cos(),
            y_m: p.y_m + distance * p.yaw_rad.sin(),
            ..p
        };
    }
    // Radius distance / turn; the chord from the arc's geometry.
    let radius_m = distance / turn;
    let yaw_rad = p.yaw_rad + turn;
    FieldPose {
        x_m: p.x_m + radius_m * (yaw_rad.sin() - p.yaw_rad.sin()),
        y_m: p.y_m - radius_m * (yaw_rad.cos() - p.yaw_rad.cos()),
        yaw_rad,
    }
}
