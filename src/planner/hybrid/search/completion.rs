//! The analytic completions ("shots"): from an expanded pose, a whole way to a goal pose
//! built directly and checked pose by pose, instead of searched for.
//!
//! - [`Search::shot`]: one row change the lane graph's way (straight out of the rows to a
//!   turning point past a row end, in an alley or deeper into a headland, turn to face
//!   across, straight to the goal lane's centre, turn to face the arm's way, straight in), or
//!   straight to the goal when no turn is needed; the candidates are tried shortest first.
//! - [`Search::route_shot`]: the obstacle-aware lane graph's (`routes`) whole plan from the
//!   pose's lane, each row switch driven the way `shot` drives one: for goals an obstacle
//!   leaves no single switch to.
//!
//! Both give `Some((poses, metres, cost))` only for a completion that is clear at every pose
//! and costs less than `below`: the poses after `p` (not `p` itself) up to a goal pose, the
//! metres they drive, and the cost as the search counts it (the metres plus `rotation_cost_m`
//! per bin turned in place); `None` otherwise. `run` keeps the cheapest and takes it once it
//! is within [`Options::bound`](super::Options::bound) of the open list's least f, plus
//! `turn_allowance_m`.

use std::f64::consts::TAU;

use super::{Search, Target, yaw_of};
use crate::planner::{Destination, Heading, LanePose, Planner};
use crate::robot::FieldPose;

impl<'a> Search<'a> {
    /// The rotation cost of one full turn in place, which the heuristics leave out.
    pub(super) fn turn_allowance_m(&self) -> f64 {
        self.footprint.bins() as f64 * self.options.rotation_cost_m
    }

    /// The analytic expansion: from `p`, the lane graph's kind of row change done directly,
    /// if every pose on it is clear: (from among the rows, straight out past the turning
    /// margin at either end or alley), turn to face across the rows, straight to a goal
    /// lane's centre, turn to face the arm's way, straight in to the goal. The shortest clear
    /// one, as the poses after `p` and the metres they drive.
    pub(super) fn shot(
        &self,
        p: FieldPose,
        targets: &[Target],
        below: f64,
    ) -> Option<(Vec<FieldPose>, f64, f64)> {
        let margin_m = self.exit_margin_m();
        let length_m = self.field.row_length_m();
        // Where the turns may happen: here, if the robot may turn here; else out of the rows.
        let mut turn_at: Vec<f64> = Vec::new();
        if self.among_rows(p) || self.along_a_lane(p) {
            turn_at.push(-margin_m);
            turn_at.push(length_m + margin_m);
            turn_at.extend(self.field.alleys().iter().map(|a| a.y_m));
            if self.grid.has_obstacles() {
                // Deeper into the headland, behind an obstacle, half a metre at a time.
                let deepest_m = self.field.headland_m() - self.footprint.reach_m();
                let mut depth_m = margin_m + 0.5;
                while depth_m <= deepest_m {
                    turn_at.push(-depth_m);
                    turn_at.push(length_m + depth_m);
                    depth_m += 0.5;
                }
            }
        }
        // Here: where it may turn, or (among the rows) straight in when no turn is needed.
        turn_at.push(p.y_m);
        // Each candidate's length is known before any check, and the checks are most of a
        // plan's time: check the shortest first and stop at the first clear one (the sort is
        // stable, so ties keep this order).
        let along = p.yaw_rad.cos().abs() <= 1e-6;
        let mut candidates: Vec<(f64, f64, &Target)> = turn_at
            .iter()
            .flat_map(|&y_m| targets.iter().map(move |t| (y_m, t)))
            // Getting to another y is a straight drive, so only when facing along the rows.
            .filter(|&(y_m, _)| along || (y_m - p.y_m).abs() <= 1e-9)
            .map(|(y_m, t)| {
                ((y_m - p.y_m).abs() + (t.x_m - p.x_m).abs() + (t.y_m - y_m).abs(), y_m, t)
            })
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        candidates.into_iter().take_while(|c| c.0 < below).find_map(|(metres, y_m, t)| {
            let poses = self.shot_poses(p, y_m, t)?;
            let cost = metres + self.rotation_cost(p, &poses);
            (cost < below).then_some((poses, metres, cost))
        })
    }

    /// The lane graph's own plan from `p` (in a lane), with its row switches as the robot
    /// drives them, if every pose is clear: a completion that may switch rows more than
    /// once, where an obstacle leaves no single switch to the goal. `routes` plans around
    /// the row switches the obstacles obstruct.
    pub(super) fn route_shot(
        &self,
        p: FieldPose,
        dest: Destination,
        below: f64,
    ) -> Option<(Vec<FieldPose>, f64, f64)> {
        let routes = self.routes?;
        if !(self.among_rows(p) || self.along_a_lane(p)) {
            return None;
        }
        let length_m = self.field.row_length_m();
        let heading = if p.yaw_rad.sin() > 0.0 { Heading::Up } else { Heading::Down };
        // From the headland, back to the nearer row end first.
        let y0_m = p.y_m.clamp(0.0, length_m);
        let plan = routes
            .plan_to(LanePose { lane: self.lane_at(p.x_m), y_m: y0_m, heading }, dest)
            .ok()?;
        if plan.length_m + (p.y_m - y0_m).abs() >= below {
            return None;
        }
        let margin_m = self.exit_margin_m();
        let mut poses = Vec::new();
        let mut at = p;
        let mut metres = 0.0;
        // Straight along the lane to `y_m`, if clear.
        let drive = |at: FieldPose, y_m: f64| {
            let q = FieldPose { y_m, ..at };
            self.straight_clear(at, q).then_some(q)
        };
        let mut legs =
            vec![crate::planner::Leg::Drive { lane: 0, from_y_m: p.y_m, to_y_m: y0_m, heading }];
        legs.extend(plan.legs.iter().cloned());
        for leg in &legs {
            match *leg {
                crate::planner::Leg::Drive { to_y_m, .. } => {
                    if (to_y_m - at.y_m).abs() > 1e-9 {
                        let q = drive(at, to_y_m)?;
                        metres += (to_y_m - at.y_m).abs();
                        poses.push(q);
                        at = q;
                    }
                }
                crate::planner::Leg::Cross { y_m, to_lane, heading, .. } => {
                    let turn_y_m = if y_m <= 0.0 {
                        -margin_m
                    } else if y_m >= length_m {
                        length_m + margin_m
                    } else {
                        y_m
                    };
                    let t = Target {
                        lane: to_lane,
                        x_m: self.field.lane_x_m(to_lane),
                        y_m,
                        yaw_rad: yaw_of(heading),
                    };
                    let way = self.shot_poses(at, turn_y_m, &t)?;
                    metres += 2.0 * (turn_y_m - y_m).abs() + (t.x_m - at.x_m).abs();
                    at = *way.last()?;
                    poses.extend(way);
                }
            }
        }
        let cost = metres + self.rotation_cost(p, &poses);
        (cost < below).then_some((poses, metres, cost))
    }

    /// One row change of [`Search::shot`]: the poses after `p`, if every one is clear.
    fn shot_poses(&self, p: FieldPose, y_turn_m: f64, t: &Target) -> Option<Vec<FieldPose>> {
        let mut poses = Vec::new();
        let mut at = p;
        // Straight along the current heading (or its reverse) to the turning y.
        if (y_turn_m - at.y_m).abs() > 1e-9 {
            let q = FieldPose { y_m: y_turn_m, ..at };
            self.straight_clear(at, q).then_some(())?;
            poses.push(q);
            at = q;
        }
        if (t.x_m - at.x_m).abs() > 1e-9 {
            let across_rad = if t.x_m > at.x_m { 0.0 } else { std::f64::consts::PI };
            self.rotate_clear(at, across_rad, &mut poses).then_some(())?;
            at = FieldPose { yaw_rad: across_rad, ..at };
            let q = FieldPose { x_m: t.x_m, ..at };
            self.straight_clear(at, q).then_some(())?;
            poses.push(q);
            at = q;
        }
        self.rotate_clear(at, t.yaw_rad, &mut poses).then_some(())?;
        at = FieldPose { yaw_rad: t.yaw_rad.rem_euclid(TAU), ..at };
        let q = FieldPose { y_m: t.y_m, ..at };
        self.straight_clear(at, q).then_some(())?;
        poses.push(q);
        Some(poses)
    }

    /// The rotation cost of the turns in place along `poses` after `p`, as the search
    /// counts it (per bin turned).
    fn rotation_cost(&self, p: FieldPose, poses: &[FieldPose]) -> f64 {
        let bin = TAU / self.footprint.bins() as f64;
        let mut turned = 0.0;
        let mut at = p;
        for q in poses {
            if (q.x_m - at.x_m).hypot(q.y_m - at.y_m) < 1e-12 {
                turned += ((q.yaw_rad - at.yaw_rad).rem_euclid(TAU))
                    .min((at.yaw_rad - q.yaw_rad).rem_euclid(TAU))
                    / bin;
            }
            at = *q;
        }
        turned.round() * self.options.rotation_cost_m
    }

    /// Turns in place from `p` to `yaw` the shorter way, pushing the pose at each bin, if
    /// every one is clear.
    pub(super) fn rotate_clear(
        &self,
        p: FieldPose,
        yaw_rad: f64,
        poses: &mut Vec<FieldPose>,
    ) -> bool {
        let bins = self.footprint.bins();
        let step_rad = TAU / bins as f64;
        let (from, to) = (self.footprint.bin(p.yaw_rad), self.footprint.bin(yaw_rad));
        let ccw = (to + bins - from) % bins;
        let (side, turns) = if ccw <= bins / 2 { (1.0, ccw) } else { (-1.0, bins - ccw) };
        for k in 1..=turns {
            let q = FieldPose {
                yaw_rad: (p.yaw_rad + side * k as f64 * step_rad).rem_euclid(TAU),
                ..p
            };
            if !self.clear(q) {
                return false;
            }
            poses.push(q);
        }
        true
    }
}
