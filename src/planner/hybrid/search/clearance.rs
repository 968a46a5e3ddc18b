//! The grid queries: whether a pose is clear, whether it has arrived, where it stands (among
//! the rows, nearest which lane), its search state, and whether a straight drive is clear.
//!
//! [`Search::clear`] is the check every move and completion goes through: a pose whose
//! centre is among the rows must also be on a lane's centreline, and the footprint's answer
//! is memoised by grid cell and heading bin for the search's life (the first pose's answer
//! stands for every pose in its cell and bin). [`Search::straight_clear`] answers a drive
//! along a lane's centreline from the lane tables in O(1) where it can, and otherwise checks
//! a pose every grid cell.

use super::{Search, Target};
use crate::robot::FieldPose;

impl<'a> Search<'a> {
    /// The search state of `p`: its cell of `state_m` and its heading bin.
    pub(super) fn key(&self, p: FieldPose) -> (i64, i64, usize) {
        let state_m = self.options.state_m;
        (
            (p.x_m / state_m).round() as i64,
            (p.y_m / state_m).round() as i64,
            self.footprint.bin(p.yaw_rad),
        )
    }

    /// Whether `p` is clear on the grid and, with its centre among the rows, on a lane's
    /// centreline (the plan contract's drives follow it).
    pub(super) fn clear(&self, p: FieldPose) -> bool {
        let on_lane = || (p.x_m - self.field.lane_x_m(self.lane_at(p.x_m))).abs() < 1e-6;
        if self.inside_rows(p.y_m) && !on_lane() {
            return false;
        }
        let Some((col, row)) = self.grid.cell_at(p.x_m, p.y_m) else { return false };
        let key = (col, row, self.footprint.bin(p.yaw_rad));
        if let Some(&known) = self.memo.borrow().get(&key) {
            return known;
        }
        let clear = self.footprint.clear(self.grid, p.x_m, p.y_m, p.yaw_rad);
        self.memo.borrow_mut().insert(key, clear);
        clear
    }

    /// Whether `p` is at target `t`: at its lane centre and y within the goal tolerance, in
    /// the same heading bin.
    pub(super) fn at(&self, p: FieldPose, t: &Target) -> bool {
        let tol_m = self.options.goal_tolerance_m + 1e-9;
        (p.x_m - t.x_m).abs() <= tol_m
            && (p.y_m - t.y_m).abs() <= tol_m
            && self.footprint.bin(p.yaw_rad) == self.footprint.bin(t.yaw_rad)
    }

    /// Whether the robot at `p` stands among the rows (so faces along them).
    pub(super) fn among_rows(&self, p: FieldPose) -> bool {
        self.footprint.faces_along(self.footprint.bin(p.yaw_rad)) && self.inside_rows(p.y_m)
    }

    /// Whether `y_m` lies among the planted stretches (between the row ends, outside alleys).
    fn inside_rows(&self, y_m: f64) -> bool {
        y_m > 0.0
            && y_m < self.field.row_length_m()
            && !self.field.alleys().iter().any(|a| (y_m - a.y_m).abs() < a.width_m / 2.0)
    }

    /// The lane whose centre is nearest to `x_m`.
    pub(super) fn lane_at(&self, x_m: f64) -> u32 {
        let lanes = self.field.lanes();
        let j = (x_m / self.field.row_spacing_m() + 0.5).round();
        (j.max(f64::from(*lanes.start())) as u32).min(*lanes.end())
    }

    /// Whether every pose on the straight line from p to q (same yaw) is clear, checked
    /// every grid cell.
    pub(super) fn straight_clear(&self, p: FieldPose, q: FieldPose) -> bool {
        if let Some(table) = self.lanes
            && p.x_m == q.x_m
            && self.footprint.faces_along(self.footprint.bin(q.yaw_rad))
        {
            let lane = self.lane_at(p.x_m);
            let on_lane = (p.x_m - self.field.lane_x_m(lane)).abs() < 1e-6;
            let rows = (self.grid.cell_at(p.x_m, p.y_m), self.grid.cell_at(q.x_m, q.y_m));
            if on_lane
                && let (Some((_, r0)), Some((_, r1))) = rows
                && let Some(clear) = table.clear(lane, q.yaw_rad.sin() > 0.0, r0, r1)
            {
                return clear;
            }
        }
        let d_m = (q.x_m - p.x_m).hypot(q.y_m - p.y_m);
        let n = (d_m / self.grid.resolution_m()).ceil().max(1.0) as usize;
        (1..=n).all(|i| {
            let t = i as f64 / n as f64;
            self.clear(FieldPose {
                x_m: p.x_m + t * (q.x_m - p.x_m),
                y_m: p.y_m + t * (q.y_m - p.y_m),
                yaw_rad: q.yaw_rad,
            })
        })
    }
}
