//! `furrow calibrate`: the robot's timing settings fitted to what its runs took. Each clean
//! phase of a journal holds its pieces (the time model's decomposition of it as driven:
//! lanes, a switch's lines and turns, a dwell) and the time it took; the fit finds the
//! settings (`speed_mps`, `reverse_speed_mps`, `accel_mps2`, `yaw_rate_dps`, `dwell_s`)
//! whose time model ([`TimeModel::pieces_s`]) best explains those times, by nonlinear least
//! squares (Levenberg-Marquardt, the `levenberg-marquardt` crate on furrow's nalgebra).
//!
//! The model is the controllers' own laws run tick by tick, so a phase's time moves in steps
//! of a control period as a setting changes: the Jacobian is taken by central differences
//! with a relative step ([`STEP`]) wide enough to span several periods of a typical piece,
//! where an infinitesimal one would see a flat step or a cliff. A setting no phase informs
//! (no reversing, no turn, no sample) is kept as it was, and said so.
//!
//! `journal.rs` reads what a fit needs of a journal (and refuses what it cannot use, by
//! name); this file fits. Architecture invariant: `calibrate` knows the time model, the
//! robot and the journal's types; it prints nothing and writes no file (the CLI does both).

mod journal;

use std::ops::RangeInclusive;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use crate::robot::Robot;
use crate::sim::journal::Timing;
use crate::timing::{Piece, TimeModel};

pub use journal::{CalibrateError, Journaled, read_journal, same_vehicle};

/// The relative step of the finite-difference Jacobian: 5 % of a setting moves a 90-degree
/// turn at 30 deg/s by 0.15 s and a 10 m lane at 1 m/s by 0.5 s, more than the 0.1 s
/// control period the model's times step by.
pub const STEP: f64 = 0.05;

/// A clean phase: what the model times, and what it took.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    pub pieces: Vec<Piece>,
    pub time_s: f64,
}

/// The timing settings a fit may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    SpeedMps,
    ReverseSpeedMps,
    AccelMps2,
    YawRateDps,
    DwellS,
}

impl Setting {
    pub const ALL: [Setting; 5] = [
        Setting::SpeedMps,
        Setting::ReverseSpeedMps,
        Setting::AccelMps2,
        Setting::YawRateDps,
        Setting::DwellS,
    ];

    /// The key a mission's `robot:` block and a robot file's `timing:` section give it.
    pub fn key(self) -> &'static str {
        match self {
            Setting::SpeedMps => "speed_mps",
            Setting::ReverseSpeedMps => "reverse_speed_mps",
            Setting::AccelMps2 => "accel_mps2",
            Setting::YawRateDps => "yaw_rate_dps",
            Setting::DwellS => "dwell_s",
        }
    }

    /// What it is, for a person: `speed`, `reverse speed`.
    pub fn name(self) -> &'static str {
        match self {
            Setting::SpeedMps => "speed",
            Setting::ReverseSpeedMps => "reverse speed",
            Setting::AccelMps2 => "acceleration",
            Setting::YawRateDps => "yaw rate",
            Setting::DwellS => "dwell",
        }
    }

    /// Its unit, for a person.
    pub fn unit(self) -> &'static str {
        match self {
            Setting::SpeedMps | Setting::ReverseSpeedMps => "m/s",
            Setting::AccelMps2 => "m/s2",
            Setting::YawRateDps => "deg/s",
            Setting::DwellS => "s",
        }
    }

    pub fn get(self, timing: &Timing) -> f64 {
        match self {
            Setting::SpeedMps => timing.speed_mps,
            Setting::ReverseSpeedMps => timing.reverse_speed_mps,
            Setting::AccelMps2 => timing.accel_mps2,
            Setting::YawRateDps => timing.yaw_rate_dps,
            Setting::DwellS => timing.dwell_s,
        }
    }

    pub fn set(self, timing: &mut Timing, value: f64) {
        let slot = match self {
            Setting::SpeedMps => &mut timing.speed_mps,
            Setting::ReverseSpeedMps => &mut timing.reverse_speed_mps,
            Setting::AccelMps2 => &mut timing.accel_mps2,
            Setting::YawRateDps => &mut timing.yaw_rate_dps,
            Setting::DwellS => &mut timing.dwell_s,
        };
        *slot = value;
    }

    /// Whether the time of `piece` depends on this setting (so a phase with it informs it).
    fn informed_by(self, piece: &Piece) -> bool {
        match (self, *piece) {
            (Setting::SpeedMps, Piece::Lane { forward, .. } | Piece::Line { forward, .. }) => {
                forward
            }
            (Setting::ReverseSpeedMps, p) => p.reversing(),
            (Setting::AccelMps2, Piece::Lane { .. } | Piece::Line { .. }) => true,
            (Setting::YawRateDps, Piece::Turn { turn_deg }) => turn_deg.abs() > 1.0,
            (Setting::DwellS, Piece::Dwell { .. }) => true,
            _ => false,
        }
    }

    /// Why no phase informs it, for a person.
    fn uninformed(self) -> &'static str {
        match self {
            Setting::SpeedMps => "no phase drives forward",
            Setting::ReverseSpeedMps => "no phase reverses",
            Setting::AccelMps2 => "no phase drives",
            Setting::YawRateDps => "no phase turns",
            Setting::DwellS => "no phase samples",
        }
    }
}

/// One setting's fit: before and after, and its spread (a standard error), or why it was
/// kept.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    pub setting: Setting,
    pub before: f64,
    pub after: f64,
    pub outcome: Outcome,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Fitted, with its standard error (`None`: the phases cannot tell it from the others).
    Fitted { spread: Option<f64> },
    /// Fitted past what the mission analysis accepts of the setting: not written.
    OutOfRange { range: RangeInclusive<f64>, why: &'static str },
    /// Kept as it was: no phase informs it.
    Kept { why: &'static str },
}

/// The estimate against the runs: totals and the phases' root mean square error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateError {
    pub estimate_s: f64,
    pub actual_s: f64,
    pub rms_s: f64,
}

impl EstimateError {
    /// The total estimate's error, in percent of the total actual time.
    pub fn total_percent(&self) -> f64 {
        100.0 * (self.estimate_s - self.actual_s) / self.actual_s.max(1e-9)
    }
}

/// What a fit found.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub settings: Vec<Fitted>,
    /// The robot after: the fitted settings where in range, the others as before.
    pub after: Timing,
    pub error_before: EstimateError,
    pub error_after: EstimateError,
    /// The clean phases fitted.
    pub phases: usize,
}

/// The range the mission analysis accepts of a setting, and why.
pub type Ranges<'r> = &'r dyn Fn(Setting) -> (RangeInclusive<f64>, &'static str);

/// Fits `before`'s timing settings to `phases`; a fitted value stays within `ranges` while
/// fitting (so no candidate makes a model that takes minutes), and one that ends at a range's
/// end is reported out of range, not taken. Refuses fewer phases than settings to fit.
pub fn fit(phases: &[Observed], before: &Robot, ranges: Ranges<'_>) -> Result<Fit, CalibrateError> {
    // A start outside the ranges (a hostile journal's header) starts from inside them.
    let mut start = Timing::of(before);
    for s in Setting::ALL {
        let (range, _) = ranges(s);
        let value = s.get(&start).clamp(*range.start(), *range.end());
        s.set(&mut start, value);
    }
    let free: Vec<Setting> = Setting::ALL
        .into_iter()
        .filter(|s| phases.iter().any(|p| p.pieces.iter().any(|piece| s.informed_by(piece))))
        .collect();
    if free.is_empty() || phases.len() < free.len() {
        return Err(CalibrateError::TooFew { clean: phases.len(), needed: free.len().max(1) });
    }
    let problem = Problem { phases, robot: *before, start, free: free.clone(), ranges, x: vec![] };
    let x0 = DVector::from_element(free.len(), 1.0);
    let mut problem = problem;
    problem.set_params(&x0);
    let (problem, report) = LevenbergMarquardt::new().with_patience(200).minimize(problem);
    let fitted_timing = problem.timing();
    if !report.objective_function.is_finite() {
        return Err(CalibrateError::NoFit { why: format!("{:?}", report.termination) });
    }
    let spreads = spreads(&problem);
    let mut after = start;
    let mut settings = Vec::new();
    for s in Setting::ALL {
        let before_value = s.get(&start);
        let Some(i) = free.iter().position(|f| *f == s) else {
            let outcome = Outcome::Kept { why: s.uninformed() };
            settings.push(Fitted {
                setting: s,
                before: before_value,
                after: before_value,
                outcome,
            });
            continue;
        };
        let value = s.get(&fitted_timing);
        let (range, why) = ranges(s);
        let at_end = value <= *range.start() * (1.0 + 1e-6) || value >= *range.end() * (1.0 - 1e-6);
        let outcome = if at_end {
            Outcome::OutOfRange { range, why }
        } else {
            s.set(&mut after, value);
            Outcome::Fitted { spread: spreads[i] }
        };
        settings.push(Fitted { setting: s, before: before_value, after: value, outcome });
    }
    Ok(Fit {
        settings,
        after,
        error_before: estimate_error(phases, &start.on(before)),
        error_after: estimate_error(phases, &after.on(before)),
        phases: phases.len(),
    })
}

/// The model of `robot` against `phases`.
pub fn estimate_error(phases: &[Observed], robot: &Robot) -> EstimateError {
    let model = TimeModel::of(robot);
    let (mut estimate_s, mut actual_s, mut sq) = (0.0, 0.0, 0.0);
    for p in phases {
        let model_s = model.pieces_s(&p.pieces);
        estimate_s += model_s;
        actual_s += p.time_s;
        sq += (model_s - p.time_s).powi(2);
    }
    EstimateError { estimate_s, actual_s, rms_s: (sq / phases.len().max(1) as f64).sqrt() }
}

/// The fit as a least-squares problem: the free settings as shares of where they started
/// (so all are near 1 and one relative step suits them all), clamped into their ranges.
struct Problem<'p> {
    phases: &'p [Observed],
    robot: Robot,
    start: Timing,
    free: Vec<Setting>,
    ranges: Ranges<'p>,
    /// The free settings' shares of their start, as clamped.
    x: Vec<f64>,
}

impl Problem<'_> {
    /// The timing at shares `x` of the start, each clamped into its range.
    fn timing_at(&self, x: &[f64]) -> Timing {
        let mut timing = self.start;
        for (s, share) in self.free.iter().zip(x) {
            let (range, _) = (self.ranges)(*s);
            let value = (s.get(&self.start) * share).clamp(*range.start(), *range.end());
            s.set(&mut timing, value);
        }
        timing
    }

    fn timing(&self) -> Timing {
        self.timing_at(&self.x)
    }

    /// Model time minus actual time, phase by phase, at shares `x`.
    fn residuals_at(&self, x: &[f64]) -> Option<DVector<f64>> {
        let model = TimeModel::of(&self.timing_at(x).on(&self.robot));
        let r = DVector::from_iterator(
            self.phases.len(),
            self.phases.iter().map(|p| model.pieces_s(&p.pieces) - p.time_s),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    /// The Jacobian by central differences of [`STEP`] in each share.
    fn jacobian_at(&self, x: &[f64]) -> Option<DMatrix<f64>> {
        let mut j = DMatrix::zeros(self.phases.len(), x.len());
        for k in 0..x.len() {
            let (mut up, mut down) = (x.to_vec(), x.to_vec());
            up[k] += STEP;
            down[k] -= STEP;
            let column = (self.residuals_at(&up)? - self.residuals_at(&down)?) / (2.0 * STEP);
            j.set_column(k, &column);
        }
        Some(j)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        // Kept as the clamped shares: a step past a range's end stays at the end.
        let timing = {
            let shares: Vec<f64> = x.iter().copied().collect();
            self.timing_at(&shares)
        };
        self.x = self.free.iter().map(|s| s.get(&timing) / s.get(&self.start)).collect();
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_vec(self.x.clone())
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.x)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobian_at(&self.x)
    }
}

/// Each free setting's standard error, in its own unit, from the fit's covariance
/// s²(JᵀJ)⁻¹ (s² the residuals' variance over the degrees of freedom left); `None` where
/// JᵀJ cannot be inverted (the phases cannot tell the setting from the others).
fn spreads(problem: &Problem<'_>) -> Vec<Option<f64>> {
    let n = problem.free.len();
    let (Some(r), Some(j)) = (problem.residuals(), problem.jacobian()) else {
        return vec![None; n];
    };
    let dof = r.len().saturating_sub(n).max(1) as f64;
    let s2 = r.norm_squared() / dof;
    let Some(inverse) = (j.transpose() * &j).try_inverse() else {
        return vec![None; n];
    };
    (0..n)
        .map(|k| {
            let variance = s2 * inverse[(k, k)];
            let unit = problem.free[k].get(&problem.start);
            (variance.is_finite() && variance >= 0.0).then(|| variance.sqrt() * unit)
        })
        .collect()
}

#[cfg(test)]
mod tests;
