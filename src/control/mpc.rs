//! Lane following by model-predictive control, solved as a constrained QP by clarabel.
//!
//! The model is the unicycle linearised about the lane: with `e` the lateral offset to the
//! left of the facing direction, `psi` the heading error and `v` the signed speed,
//! `e' = v sin(psi) ~ v_ref psi` and `psi' = omega`. Over a horizon of `N` steps the decision
//! variables are the speeds `v_0..v_N-1` and yaw rates `omega_0..omega_N-1`; the states are
//! linear in them (condensed form). The cost weighs lateral and heading error, speed against
//! its reference, yaw rate, and the changes of speed and yaw rate; the constraints bound
//! speed (one sign: forward or reverse), yaw rate, acceleration and yaw acceleration. Every
//! control step solves the QP afresh and applies its first move.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use serde::Serialize;

use super::{Command, ControlConfig, Limits, approach_speed, time_to_brake, wrap};
use crate::robot::FieldPose;

/// MPC weights and horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MpcConfig {
    pub horizon: usize,
    pub q_lateral: f64,
    pub q_heading: f64,
    pub r_speed: f64,
    pub r_yaw_rate: f64,
    pub r_accel: f64,
    pub r_yaw_accel: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: 10,
            q_lateral: 20.0,
            q_heading: 2.0,
            r_speed: 1.0,
            r_yaw_rate: 0.05,
            r_accel: 0.2,
            r_yaw_accel: 0.2,
        }
    }
}

/// What the MPC sees at one control step.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcInput {
    /// Lateral offset to the left of the facing direction.
    pub lateral_m: f64,
    /// Heading error: yaw minus the lane's facing yaw, wrapped.
    pub heading_rad: f64,
    /// The command applied at the previous step.
    pub previous: Command,
    /// Reference speed for each step of the horizon (all of one sign).
    pub speed_ref_mps: Vec<f64>,
    /// `true` to drive forward (speeds >= 0), `false` to reverse (speeds <= 0).
    pub forward: bool,
}

/// The QP could not be solved; the caller should stop the robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the MPC's QP was not solved: {status}")]
pub struct MpcError {
    pub status: String,
}

/// Dense n x n matrix, row-major, for the small condensed problem.
struct Dense {
    n: usize,
    data: Vec<f64>,
}

impl Dense {
    fn zeros(n: usize) -> Dense {
        Dense { n, data: vec![0.0; n * n] }
    }
    fn add(&mut self, i: usize, j: usize, v: f64) {
        self.data[i * self.n + j] += v;
    }
    /// Adds `w * a aᵀ` for a sparse row `a` given as (index, value) pairs.
    fn add_outer(&mut self, a: &[(usize, f64)], w: f64) {
        for &(i, ai) in a {
            for &(j, aj) in a {
                self.add(i, j, w * ai * aj);
            }
        }
    }
    /// The upper triangle in compressed sparse columns, as clarabel wants P.
    fn upper_csc(&self) -> CscMatrix<f64> {
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for j in 0..self.n {
            for i in 0..=j {
                let v = self.data[i * self.n + j];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(self.n, self.n, colptr, rowval, nzval)
    }
}

/// Adds `weight * (a.x + c)^2` to the cost `x'Hx + 2g'x`.
fn square(h: &mut Dense, g: &mut [f64], a: &[(usize, f64)], c: f64, weight: f64) {
    h.add_outer(a, weight);
    for &(i, ai) in a {
        g[i] += weight * c * ai;
    }
}

/// Builds and solves the QP; returns the first command of the optimal sequence.
pub fn solve(
    config: &MpcConfig,
    limits: &Limits,
    dt_s: f64,
    input: &MpcInput,
) -> Result<Command, MpcError> {
    let n_steps = config.horizon.max(1);
    let vref: Vec<f64> = (0..n_steps)
        .map(|k| input.speed_ref_mps.get(k).or(input.speed_ref_mps.last()).copied().unwrap_or(0.0))
        .collect();
    let nv = 2 * n_steps;
    let v = |k: usize| k;
    let w = |k: usize| n_steps + k;
    let mut h = Dense::zeros(nv);
    let mut g = vec![0.0; nv];
    let prev = input.previous;
    for (k, &vk) in vref.iter().enumerate() {
        square(&mut h, &mut g, &[(v(k), 1.0)], -vk, config.r_speed);
        square(&mut h, &mut g, &[(w(k), 1.0)], 0.0, config.r_yaw_rate);
        if k == 0 {
            square(&mut h, &mut g, &[(v(0), 1.0)], -prev.speed_mps, config.r_accel);
            square(&mut h, &mut g, &[(w(0), 1.0)], -prev.yaw_rate_rps, config.r_yaw_accel);
        } else {
            square(&mut h, &mut g, &[(v(k), 1.0), (v(k - 1), -1.0)], 0.0, config.r_accel);
            square(&mut h, &mut g, &[(w(k), 1.0), (w(k - 1), -1.0)], 0.0, config.r_yaw_accel);
        }
    }
    // States after step k (k = 1..=N), linear in the yaw rates.
    for k in 1..=n_steps {
        let psi: Vec<(usize, f64)> = (0..k).map(|i| (w(i), dt_s)).collect();
        square(&mut h, &mut g, &psi, input.heading_rad, config.q_heading);
        let drift: f64 = vref[..k].iter().sum::<f64>() * dt_s * input.heading_rad;
        let lateral: Vec<(usize, f64)> = (0..k.saturating_sub(1))
            .map(|i| (w(i), dt_s * dt_s * vref[i + 1..k].iter().sum::<f64>()))
            .collect();
        square(&mut h, &mut g, &lateral, input.lateral_m + drift, config.q_lateral);
    }
    // clarabel minimises ½x'Px + q'x.
    h.data.iter_mut().for_each(|x| *x *= 2.0);
    let q: Vec<f64> = g.iter().map(|x| 2.0 * x).collect();

    // Inequalities A x <= b.
    let (v_lo, v_hi) =
        if input.forward { (0.0, limits.speed_mps) } else { (-limits.reverse_speed_mps, 0.0) };
    let (dv, dw) = (limits.accel_mps2 * dt_s, limits.yaw_accel_rps2 * dt_s);
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::with_capacity(8 * n_steps);
    for k in 0..n_steps {
        rows.push((vec![(v(k), 1.0)], v_hi));
        rows.push((vec![(v(k), -1.0)], -v_lo));
        rows.push((vec![(w(k), 1.0)], limits.yaw_rate_rps));
        rows.push((vec![(w(k), -1.0)], limits.yaw_rate_rps));
        if k == 0 {
            rows.push((vec![(v(0), 1.0)], prev.speed_mps + dv));
            rows.push((vec![(v(0), -1.0)], dv - prev.speed_mps));
            rows.push((vec![(w(0), 1.0)], prev.yaw_rate_rps + dw));
            rows.push((vec![(w(0), -1.0)], dw - prev.yaw_rate_rps));
        } else {
            rows.push((vec![(v(k), 1.0), (v(k - 1), -1.0)], dv));
            rows.push((vec![(v(k), -1.0), (v(k - 1), 1.0)], dv));
            rows.push((vec![(w(k), 1.0), (w(k - 1), -1.0)], dw));
            rows.push((vec![(w(k), -1.0), (w(k - 1), 1.0)], dw));
        }
    }
    let m = rows.len();
    let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nv];
    for (r, (entries, _)) in rows.iter().enumerate() {
        for &(c, value) in entries {
            columns[c].push((r, value));
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for col in &columns {
        for &(r, value) in col {
            rowval.push(r);
            nzval.push(value);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|(_, rhs)| *rhs).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(50)
        .build()
        .map_err(|e| MpcError { status: format!("{e:?}") })?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&h.upper_csc(), &q, &a, &b, &cones, settings)
        .map_err(|e| MpcError { status: format!("{e:?}") })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            // The interior-point solution sits a hair inside the bounds; clamp it onto them.
            let raw = Command { speed_mps: x[v(0)], yaw_rate_rps: x[w(0)] };
            Ok(limits.clamp(prev, raw, dt_s))
        }
        status => Err(MpcError { status: format!("{status:?}") }),
    }
}

/// Following one lane to a stop, by MPC: the lane, the way along it, and the speed horizon the
/// QP tracks (approach speeds that slow down into the stop), as [`super::pid::Switch`] is a row
/// switch. The caller brakes to rest when [`LaneFollower::command`] says the stop is near.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneFollower {
    lane_x_m: f64,
    to_y_m: f64,
    /// Facing up the rows (+y).
    up: bool,
    forward: bool,
}

impl LaneFollower {
    /// Following the lane at `lane_x_m` to `to_y_m`, facing up (`up`) or down, driving
    /// `forward` or in reverse.
    pub fn new(lane_x_m: f64, to_y_m: f64, up: bool, forward: bool) -> LaneFollower {
        LaneFollower { lane_x_m, to_y_m, up, forward }
    }

    /// The yaw the robot keeps along the lane.
    pub fn facing_yaw(&self) -> f64 {
        super::pid::facing_yaw(self.up)
    }

    /// The next command from the pose estimate `est`, or `None` when braking from the
    /// previous command's speed ends nearest the stop (the caller brings the robot to rest);
    /// an error when the QP was not solved (the caller stops the robot).
    pub fn command(
        &self,
        est: FieldPose,
        previous: Command,
        limits: &Limits,
        config: &ControlConfig,
    ) -> Option<Result<Command, MpcError>> {
        let dt_s = config.dt_s;
        // Travel along +y when facing up and driving forward, or facing down and reversing.
        let travel = if self.up == self.forward { 1.0 } else { -1.0 };
        let remaining_m = (self.to_y_m - est.y_m) * travel;
        if time_to_brake(remaining_m, previous.speed_mps, limits.accel_mps2, dt_s) {
            return None;
        }
        let lateral_m = if self.up { self.lane_x_m - est.x_m } else { est.x_m - self.lane_x_m };
        Some(solve(
            &config.mpc,
            limits,
            dt_s,
            &self.input(lateral_m, est, previous, remaining_m, limits, config),
        ))
    }

    /// The QP's input: the errors, and the speed reference over the horizon, each step the
    /// approach speed for what would be left of the lane after the steps before it.
    fn input(
        &self,
        lateral_m: f64,
        est: FieldPose,
        previous: Command,
        remaining_m: f64,
        limits: &Limits,
        config: &ControlConfig,
    ) -> MpcInput {
        let sign = if self.forward { 1.0 } else { -1.0 };
        let top_mps = if self.forward { limits.speed_mps } else { limits.reverse_speed_mps };
        let mut speed_ref_mps = Vec::with_capacity(config.mpc.horizon);
        let mut left_m = remaining_m;
        for _ in 0..config.mpc.horizon {
            let v_mps = approach_speed(left_m, top_mps, limits.accel_mps2, config.creep_mps);
            speed_ref_mps.push(sign * v_mps);
            left_m -= v_mps * config.dt_s;
        }
        MpcInput {
            lateral_m,
            heading_rad: wrap(est.yaw_rad - self.facing_yaw()),
            previous,
            speed_ref_mps,
            forward: self.forward,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    fn input(lateral_m: f64, heading_rad: f64, forward: bool) -> MpcInput {
        let v = if forward { 1.0 } else { -0.5 };
        MpcInput {
            lateral_m,
            heading_rad,
            previous: Command { speed_mps: v, yaw_rate_rps: 0.0 },
            speed_ref_mps: vec![v; 10],
            forward,
        }
    }

    #[test]
    fn steers_back_towards_the_lane() {
        let limits = Limits::of(&Robot::AMIGA);
        let config = MpcConfig::default();
        // 10 cm to the left of the lane, facing along it: turn right (negative yaw rate).
        let c = solve(&config, &limits, 0.1, &input(0.10, 0.0, true)).expect("solves");
        assert!(c.yaw_rate_rps < 0.0, "{c:?}");
        assert!(c.speed_mps > 0.0 && c.speed_mps <= limits.speed_mps);
        // Reversing, the same offset needs the other turn.
        let c = solve(&config, &limits, 0.1, &input(0.10, 0.0, false)).expect("solves");
        assert!(c.yaw_rate_rps > 0.0 && c.speed_mps < 0.0, "{c:?}");
        // On the line and aligned: nothing to correct.
        let c = solve(&config, &limits, 0.1, &input(0.0, 0.0, true)).expect("solves");
        assert!(c.yaw_rate_rps.abs() < 1e-4, "{c:?}");
    }

    #[test]
    fn respects_the_limits() {
        let limits = Limits::of(&Robot::AMIGA);
        let config = MpcConfig::default();
        for (e, psi) in [(2.0, 0.0), (-2.0, 0.8), (0.0, -1.2)] {
            let i = input(e, psi, true);
            let c = solve(&config, &limits, 0.1, &i).expect("solves");
            assert!(limits.admits(i.previous, c, 0.1), "{c:?}");
        }
    }

    #[test]
    fn a_lane_follower_brakes_into_its_stop() {
        let limits = Limits::of(&Robot::AMIGA);
        let config = ControlConfig::default();
        let up = FieldPose { x_m: 2.0, y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
        let cruising = Command { speed_mps: 1.0, yaw_rate_rps: 0.0 };
        // Facing up, forward to y = 20: far from the stop, it drives on at speed.
        let f = LaneFollower::new(2.0, 20.0, true, true);
        let c = f.command(up, cruising, &limits, &config).expect("drives").expect("solves");
        assert!(c.speed_mps > 0.9 && limits.admits(cruising, c, config.dt_s), "{c:?}");
        // 0.5 m short of it at 1 m/s (braking takes 1 m at 0.5 m/s2): time to brake.
        let near = FieldPose { y_m: 19.5, ..up };
        assert_eq!(f.command(near, cruising, &limits, &config), None);
        // Reversing down the rows from y = 10 to y = 20 travels +y too; its horizon is
        // reverse speeds, all of one sign.
        let down = FieldPose { yaw_rad: -std::f64::consts::FRAC_PI_2, ..up };
        let back = LaneFollower::new(2.0, 20.0, false, false);
        let input = back.input(0.0, down, Command::default(), 10.0, &limits, &config);
        assert_eq!(input.speed_ref_mps.len(), config.mpc.horizon);
        assert!(input.speed_ref_mps.iter().all(|v| *v < 0.0 && *v >= -limits.reverse_speed_mps));
        assert!(input.heading_rad.abs() < 1e-12 && !input.forward);
    }
}
