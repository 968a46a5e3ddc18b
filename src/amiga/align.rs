//! The field frame from GPS, for a geo-referenced field: each GPS fix of the antenna, carried
//! into the field frame by the field's geo-reference, is paired with where the filter had the
//! antenna in its world frame at that instant, and `field_from_world` is the rigid motion that
//! best fits every pair so far.
//!
//! Why pairs and not a formula: the filter fuses the same GPS, but the axes and origin of its
//! world frame are not documented (farm-ng's docs say only that it is "typically" at the RTK
//! base station), so furrow measures them rather than assume ENU or NWU. Standing still, the
//! pairs fix the translation to the GPS's centimetres but not the rotation; that starts from
//! the placement (the operator puts the robot at the mission's start facing along its lane,
//! as for a plain field) as a prior of [`PLACEMENT_SIGMA_RAD`], and the pairs take over as the
//! robot drives: after 20 m of lane a 2 cm fix noise leaves about 0.05 degrees, where a
//! placement by eye is good to a degree or two (17 cm to 35 cm of error 10 m away).
//!
//! The fit is a weighted 2-D Procrustes problem with that prior; its sums are kept as the
//! pairs come (O(1) a fix, nothing stored), and written here because nalgebra has no
//! Umeyama fit and the prior is not in any crate's.

use std::time::Instant;

use nalgebra::{Isometry2, Point2, Rotation2, Vector2};

use super::estimate::world_pose;
use super::link::{Estimate, Fix};
use crate::field::{GeoError, GeoReference};
use crate::robot::FieldPose;

/// How well a placement by eye sets the robot's heading: 2 degrees.
pub const PLACEMENT_SIGMA_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// A fix further than this from the current fit (once it rests on a few) is not the same
/// place as the filter's: it is left out, and many in a row are a fault.
const GATE_M: f64 = 0.3;
/// How many fixes in a row outside [`GATE_M`] make the GPS and the filter disagree.
const DISAGREE_AFTER: u32 = 10;
/// Fixes waiting for an estimate after them are kept up to this many, the oldest dropped
/// first (the filter stalled): 5 s of a 10 Hz receiver. A count, not the clock, so a busy
/// machine never drops a fix the next estimate would pair.
const PENDING_MOST: usize = 50;
/// The GPS's accuracy is never taken as better than this (a receiver's hAcc of 1 mm is not).
const SIGMA_FLOOR_M: f64 = 0.005;
/// A fix whose position, read in degrees or in radians, is further than this from the
/// field's origin is no fix of this field.
const NEAR_FIELD_M: f64 = 10_000.0;

/// What the alignment needs from the robot file.
#[derive(Debug, Clone, PartialEq)]
pub struct GpsSetup {
    /// The antenna's position in the robot frame (x forward, y left), metres.
    pub antenna_in_robot: Vector2<f64>,
    /// A fix with a larger horizontal standard deviation is not used.
    pub max_sigma_m: f64,
}

/// Why the alignment cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AlignError {
    #[error(
        "the GPS puts the robot at latitude {lat}, longitude {lon}, {km:.1} km from the field's \
         origin: check the field's geo-reference (crs, origin) and that this is its robot"
    )]
    FarFromField { lat: f64, lon: f64, km: f64 },
    #[error(transparent)]
    Geo(#[from] GeoError),
}

/// How the GPS service writes its angles: its proto says radians, its example's output is
/// degrees; the first fix near the field decides.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Angles {
    Degrees,
    Radians,
}

/// The running sums of the weighted pairs, about the first pair (so they stay small).
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    w: f64,
    a: Vector2<f64>,
    b: Vector2<f64>,
    dot: f64,
    cross: f64,
}

/// What the operator sees of the alignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignState {
    /// Fixes in the fit.
    pub fixes: u64,
    /// How far apart the fixes in the fit lie: the baseline the rotation rests on.
    pub baseline_m: f64,
    /// The last fix's distance from the fit, when it was taken.
    pub residual_m: Option<f64>,
    /// How far the fit has turned from the placement, degrees.
    pub turned_deg: f64,
}

/// The field's alignment to the filter's world frame, from GPS fixes.
#[derive(Debug, Clone)]
pub struct Aligner {
    reference: GeoReference,
    setup: GpsSetup,
    /// The rotation's prior (the placement) and its standard deviation.
    prior_rad: f64,
    prior_sigma_rad: f64,
    angles: Option<Angles>,
    /// The first pair: (antenna in world, antenna in field).
    origin: Option<(Point2<f64>, Point2<f64>)>,
    sums: Sums,
    fit: Isometry2<f64>,
    fixes: u64,
    pending: Vec<Fix>,
    rejected_in_a_row: u32,
    last_residual_m: Option<f64>,
    baseline_m: f64,
}

impl Aligner {
    /// An alignment of the field of `reference`, its rotation starting from `prior` (a
    /// calibration from the placement) with standard deviation `prior_sigma_rad`.
    pub fn new(
        reference: GeoReference,
        setup: GpsSetup,
        prior: Isometry2<f64>,
        prior_sigma_rad: f64,
    ) -> Aligner {
        Aligner {
            reference,
            setup,
            prior_rad: prior.rotation.angle(),
            prior_sigma_rad,
            angles: None,
            origin: None,
            sums: Sums::default(),
            fit: prior,
            fixes: 0,
            pending: Vec::new(),
            rejected_in_a_row: 0,
            last_residual_m: None,
            baseline_m: 0.0,
        }
    }

    /// `field_from_world` as the fixes so far have it (the prior before the first).
    pub fn fit(&self) -> Isometry2<f64> {
        self.fit
    }

    pub fn state(&self) -> AlignState {
        AlignState {
            fixes: self.fixes,
            baseline_m: self.baseline_m,
            residual_m: self.last_residual_m,
            turned_deg: (self.fit.rotation.angle() - self.prior_rad).to_degrees(),
        }
    }

    /// How far the GPS and the filter disagree, when the last [`DISAGREE_AFTER`] fixes all
    /// lay further than [`GATE_M`] from the fit.
    pub fn disagreement_m(&self) -> Option<f64> {
        (self.rejected_in_a_row >= DISAGREE_AFTER).then_some(self.last_residual_m).flatten()
    }

    /// Takes the new `fixes`, pairing each with the filter's `estimates` (oldest first)
    /// around the instant it arrived; a fix that came after the newest estimate waits for the
    /// next. Fixes too inaccurate, not valid, or without a converged estimate around them are
    /// left out.
    pub fn ingest(&mut self, estimates: &[Estimate], fixes: Vec<Fix>) -> Result<(), AlignError> {
        let max_sigma_m = self.setup.max_sigma_m;
        self.pending.extend(fixes.into_iter().filter(|f| usable(f, max_sigma_m)));
        let newest = estimates.last().map(|e| e.received);
        let pending = std::mem::take(&mut self.pending);
        for fix in pending {
            match antenna_in_world(estimates, fix.received, self.setup.antenna_in_robot) {
                Some(in_world) => self.take(&fix, in_world)?,
                None if newest.is_some_and(|n| n <= fix.received) => self.pending.push(fix),
                None => {}
            }
        }
        let over = self.pending.len().saturating_sub(PENDING_MOST);
        self.pending.drain(..over);
        Ok(())
    }

    /// One fix with the filter's antenna position at its instant.
    fn take(&mut self, fix: &Fix, a: Point2<f64>) -> Result<(), AlignError> {
        let b = self.in_field(fix)?;
        let sigma_m = f64::from(fix.frame.horizontal_accuracy).max(SIGMA_FLOOR_M);
        let residual_m = (self.fit * a - b).norm();
        if self.fixes >= DISAGREE_AFTER as u64 && residual_m > GATE_M {
            self.rejected_in_a_row += 1;
            self.last_residual_m = Some(residual_m);
            return Ok(());
        }
        self.rejected_in_a_row = 0;
        let (a0, b0) = *self.origin.get_or_insert((a, b));
        let (da, db) = (a - a0, b - b0);
        let w = 1.0 / (sigma_m * sigma_m);
        let s = &mut self.sums;
        s.w += w;
        s.a += w * da;
        s.b += w * db;
        s.dot += w * da.dot(&db);
        s.cross += w * (da.x * db.y - da.y * db.x);
        self.fixes += 1;
        self.baseline_m = self.baseline_m.max(da.norm());
        self.fit = self.solve(a0, b0);
        self.last_residual_m = Some((self.fit * a - b).norm());
        Ok(())
    }

    /// The fit of the sums: the rotation minimising the pairs' weighted squared distances
    /// plus the prior's, by Newton's method from the prior; then the translation that puts
    /// the pairs' weighted centres together.
    fn solve(&self, a0: Point2<f64>, b0: Point2<f64>) -> Isometry2<f64> {
        let s = &self.sums;
        let (abar, bbar) = (s.a / s.w, s.b / s.w);
        let c = s.dot - s.w * abar.dot(&bbar);
        let sn = s.cross - s.w * (abar.x * bbar.y - abar.y * bbar.x);
        let k = 1.0 / (self.prior_sigma_rad * self.prior_sigma_rad);
        let mut theta = self.prior_rad;
        for _ in 0..20 {
            let (sin, cos) = theta.sin_cos();
            let gradient = c * sin - sn * cos + k * (theta - self.prior_rad);
            let curvature = (c * cos + sn * sin + k).max(k);
            let step = (gradient / curvature).clamp(-0.1, 0.1);
            theta -= step;
            if step.abs() < 1e-12 {
                break;
            }
        }
        let rotation = Rotation2::new(theta);
        let a_centre = a0 + abar;
        let b_centre = b0 + bbar;
        let translation = b_centre - rotation * a_centre;
        Isometry2::new(translation, theta)
    }

    /// The fix's antenna position in the field frame.
    fn in_field(&mut self, fix: &Fix) -> Result<Point2<f64>, AlignError> {
        let (lat, lon) = (fix.frame.latitude, fix.frame.longitude);
        let to_field = |lat_deg: f64, lon_deg: f64| {
            self.reference.with_geo(|g| g.field_from_wgs84(lat_deg, lon_deg)).and_then(|r| r)
        };
        let angles = match self.angles {
            Some(angles) => angles,
            None => {
                // The reading that lands nearer the field's origin, if either is near it.
                let mut best: Option<(f64, Angles)> = None;
                for (angles, (la, lo)) in [
                    (Angles::Degrees, (lat, lon)),
                    (Angles::Radians, (lat.to_degrees(), lon.to_degrees())),
                ] {
                    if !((-90.0..=90.0).contains(&la) && (-180.0..=180.0).contains(&lo)) {
                        continue;
                    }
                    let Ok((x, y)) = to_field(la, lo) else { continue };
                    let d = x.hypot(y);
                    if d.is_finite() && best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, angles));
                    }
                }
                match best {
                    Some((d, angles)) if d <= NEAR_FIELD_M => {
                        self.angles = Some(angles);
                        angles
                    }
                    found => {
                        let km = found.map_or(f64::INFINITY, |(d, _)| d / 1000.0);
                        return Err(AlignError::FarFromField { lat, lon, km });
                    }
                }
            }
        };
        let (lat_deg, lon_deg) = match angles {
            Angles::Degrees => (lat, lon),
            Angles::Radians => (lat.to_degrees(), lon.to_degrees()),
        };
        let (x, y) = to_field(lat_deg, lon_deg)?;
        Ok(Point2::new(x, y))
    }
}

/// A fix to use: valid, finite and at least as accurate as asked.
fn usable(fix: &Fix, max_sigma_m: f64) -> bool {
    let f = &fix.frame;
    let valid = f.status.as_ref().is_some_and(|s| s.gnss_fix_ok);
    let sigma = f64::from(f.horizontal_accuracy);
    valid && f.latitude.is_finite() && f.longitude.is_finite() && sigma <= max_sigma_m
}

/// Where the filter had the antenna at `at`: between the two estimates around it, each
/// converged with a pose, the robot's pose interpolated (the shorter way round for the
/// heading) and the antenna carried from the robot frame.
fn antenna_in_world(
    estimates: &[Estimate],
    at: Instant,
    antenna_in_robot: Vector2<f64>,
) -> Option<Point2<f64>> {
    let after = estimates.iter().position(|e| e.received > at)?;
    let before = estimates.get(after.checked_sub(1)?)?;
    let after = &estimates[after];
    if !(before.state.has_converged && after.state.has_converged) {
        return None;
    }
    let (p0, p1) = (world_pose(before)?, world_pose(after)?);
    let span = after.received.duration_since(before.received).as_secs_f64();
    let u = if span > 0.0 { at.duration_since(before.received).as_secs_f64() / span } else { 0.0 };
    let turn = (p1.yaw_rad - p0.yaw_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    let robot = FieldPose {
        x_m: p0.x_m + u * (p1.x_m - p0.x_m),
        y_m: p0.y_m + u * (p1.y_m - p0.y_m),
        yaw_rad: p0.yaw_rad + u * turn,
    };
    if !(robot.x_m.is_finite() && robot.y_m.is_finite() && robot.yaw_rad.is_finite()) {
        return None;
    }
    let offset = Rotation2::new(robot.yaw_rad) * antenna_in_robot;
    Some(Point2::new(robot.x_m + offset.x, robot.y_m + offset.y))
}

#[cfg(test)]
#[path = "align_tests.rs"]
mod tests;
