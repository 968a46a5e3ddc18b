//! The Amiga as a [`Vehicle`]: the runner's commands go out as twists, its pose is the
//! filter's estimate carried into the field frame, and its time is the wall clock (a real
//! robot does not wait for the program), stepped at the control rate.
//!
//! The field frame is tied to the filter's world frame by a calibration: for a plain field,
//! the operator places the robot at the mission's start pose and furrow takes the transform
//! from where the filter says the robot is then ([`Calibration::at_start`]); for a
//! geo-referenced field with a GPS, an [`Aligner`] refines that from every fix as the robot
//! drives (a fix that disagrees with the filter for a second is a fault).

use std::time::{Duration, Instant};

use nalgebra::{Isometry2, Vector2};

use super::align::{AlignError, Aligner};
use super::estimate::{body_velocity, world_pose};
use super::link::{Estimate, Link, LinkStats, Twist};
use super::sampler::Sampler;
use crate::control::Command;
use crate::robot::FieldPose;
use crate::sim::{BodyVelocity, GpsState, LinkState, SampleSite, Vehicle};

/// The field frame from the filter's world frame: `pose_in_field = field_from_world *
/// pose_in_world`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    pub field_from_world: Isometry2<f64>,
}

impl Calibration {
    /// The calibration that puts the robot, which the filter sees at `in_world`, at the
    /// mission's start `in_field`.
    pub fn at_start(in_world: FieldPose, in_field: FieldPose) -> Calibration {
        let field_from_robot = isometry(in_field);
        let world_from_robot = isometry(in_world);
        Calibration { field_from_world: field_from_robot * world_from_robot.inverse() }
    }

    /// A pose in the filter's world frame, in the field frame.
    pub fn to_field(&self, in_world: FieldPose) -> FieldPose {
        let field = self.field_from_world * isometry(in_world);
        FieldPose {
            x_m: field.translation.x,
            y_m: field.translation.y,
            yaw_rad: field.rotation.angle(),
        }
    }
}

fn isometry(p: FieldPose) -> Isometry2<f64> {
    Isometry2::new(Vector2::new(p.x_m, p.y_m), p.yaw_rad)
}

/// When the robot's pose is good enough to move on: the localisation gate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// An estimate older than this is stale (the filter streams at 20 Hz or more).
    pub max_estimate_age: Duration,
    /// The largest standard deviation of the position, in x or y.
    pub max_sigma_m: f64,
}

impl Gate {
    /// 0.3 s and 5 cm: a stale estimate is three control periods old; 5 cm is the sample
    /// tolerance, and RTK gives 2 cm.
    pub const FIELD: Gate =
        Gate { max_estimate_age: Duration::from_millis(300), max_sigma_m: 0.05 };

    /// Why `estimate` (received as it says) is not good enough to move on, if it is not.
    pub fn refuses(&self, estimate: Option<&Estimate>) -> Option<String> {
        let Some(e) = estimate else {
            return Some("no estimate from the filter yet".to_string());
        };
        let age = e.received.elapsed();
        if age > self.max_estimate_age {
            return Some(format!(
                "the filter's estimate is {:.2} s old (more than {:.2} s)",
                age.as_secs_f64(),
                self.max_estimate_age.as_secs_f64()
            ));
        }
        if !e.state.has_converged {
            return Some("the filter has not converged".to_string());
        }
        // A state without a usable pose would leave the robot driven on an old one.
        let pose_ok = world_pose(e)
            .is_some_and(|p| p.x_m.is_finite() && p.y_m.is_finite() && p.yaw_rad.is_finite());
        if !pose_ok {
            return Some("the filter's state has no usable pose".to_string());
        }
        let sigma_m = sigma_m(e);
        // A missing, short or NaN uncertainty is no certainty.
        if sigma_m.is_nan() || sigma_m > self.max_sigma_m {
            return Some(format!(
                "the position uncertainty is {sigma_m:.3} m (more than {} m)",
                self.max_sigma_m
            ));
        }
        None
    }
}

/// The larger standard deviation of the position (x or y) in a state; infinite without both,
/// NaN if either is not a number (`f64::max` would pass over a NaN).
fn sigma_m(e: &Estimate) -> f64 {
    let sigma = e.state.uncertainty_diagonal.as_ref().map(|u| &u.data);
    match sigma.and_then(|d| d.get(0..2)) {
        Some(&[x, y]) if x.is_nan() || y.is_nan() => f64::NAN,
        Some(&[x, y]) => x.abs().max(y.abs()),
        _ => f64::INFINITY,
    }
}

/// Waits, at most `within`, until the robot behind `link` answers a stop and its filter's
/// estimate passes `gate`: the check before a run. The estimate it waited for, or what was
/// still missing when the time was up.
pub fn ready(link: &Link, gate: &Gate, within: Duration) -> Result<Estimate, String> {
    let started = Instant::now();
    let mut stopped = Err("no answer yet".to_string());
    loop {
        if stopped.is_err() {
            stopped = link
                .command_now(Twist::ZERO, Duration::from_millis(300))
                .map_err(|e| e.to_string());
        }
        let refused = gate.refuses(link.estimate().as_ref());
        match (&stopped, refused) {
            (Ok(_), None) => {
                if let Some(estimate) = link.estimate() {
                    return Ok(estimate);
                }
            }
            (Err(e), _) if started.elapsed() >= within => {
                return Err(format!("the canbus service does not answer: {e}"));
            }
            (_, Some(why)) if started.elapsed() >= within => return Err(why),
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// An Amiga driven through a [`Link`].
#[derive(Debug)]
pub struct AmigaVehicle {
    link: Link,
    gate: Gate,
    calibration: Calibration,
    /// The GPS alignment that refines `calibration`, and why it stopped, if it did.
    aligner: Option<Aligner>,
    align_error: Option<AlignError>,
    /// The robot's name, for the operator.
    name: String,
    sampler: Option<Sampler>,
    started: Instant,
    /// The wall-clock instant the next control period ends.
    next_tick: Instant,
    /// The last pose known, for when no newer estimate has come.
    last: FieldPose,
    /// The command rate: since when, how many twists had been sent then, and the last rate.
    rate: (Instant, u64, f64),
}

impl AmigaVehicle {
    /// The robot `name` behind `link`, its poses carried into the field by `calibration`,
    /// standing (as far as is known before its first estimate) at `start`, moving only while
    /// `gate` passes its estimate; `sampler` takes its samples (`None`: it stands for the
    /// dwell); `aligner`, for a geo-referenced field with a GPS, refines the calibration.
    pub fn new(
        name: &str,
        link: Link,
        gate: Gate,
        calibration: Calibration,
        start: FieldPose,
        sampler: Option<Sampler>,
        aligner: Option<Aligner>,
    ) -> AmigaVehicle {
        let now = Instant::now();
        let sent = link.stats().twists_sent;
        AmigaVehicle {
            link,
            gate,
            calibration,
            aligner,
            align_error: None,
            name: name.to_string(),
            sampler,
            started: now,
            next_tick: now,
            last: start,
            rate: (now, sent, 0.0),
        }
    }

    /// The link's statistics (connections, commands, latency).
    pub fn link_stats(&self) -> LinkStats {
        self.link.stats()
    }

    /// How old the newest estimate is, if one has come.
    pub fn estimate_age(&self) -> Option<Duration> {
        self.link.estimate().map(|e| e.received.elapsed())
    }

    /// The calibration as it stands (refined by GPS, with one).
    pub fn calibration(&self) -> Calibration {
        self.calibration
    }

    /// Takes the GPS fixes that came, refining the calibration.
    fn align(&mut self) {
        let Some(aligner) = &mut self.aligner else { return };
        if self.align_error.is_some() {
            return;
        }
        match aligner.ingest(&self.link.estimates(), self.link.take_fixes()) {
            Ok(()) => self.calibration.field_from_world = aligner.fit(),
            Err(e) => self.align_error = Some(e),
        }
    }

    /// The newest estimate in the field frame, if one has come.
    fn field_pose(&self) -> Option<FieldPose> {
        self.link.estimate().as_ref().and_then(world_pose).map(|w| self.calibration.to_field(w))
    }
}

impl Vehicle for AmigaVehicle {
    fn estimate(&mut self) -> FieldPose {
        self.align();
        if let Some(pose) = self.field_pose() {
            self.last = pose;
        }
        self.last
    }

    /// A real robot knows no truth: the checks read the same estimate.
    fn true_pose(&self) -> FieldPose {
        self.field_pose().unwrap_or(self.last)
    }

    fn send(&mut self, command: Command) {
        self.link
            .command(Twist { speed_mps: command.speed_mps, yaw_rate_rps: command.yaw_rate_rps });
    }

    /// Waits for the end of the control period (or of a dwell) on the wall clock; a period
    /// that ran over is not made up for by a shorter next one.
    fn advance(&mut self, dt_s: f64) {
        let dt = Duration::from_secs_f64(dt_s.max(0.0));
        self.next_tick = (self.next_tick + dt).max(Instant::now());
        std::thread::sleep(self.next_tick.saturating_duration_since(Instant::now()));
        let (since, sent, _) = self.rate;
        let window = since.elapsed().as_secs_f64();
        if window >= 1.0 {
            let now_sent = self.link.stats().twists_sent;
            self.rate = (Instant::now(), now_sent, now_sent.saturating_sub(sent) as f64 / window);
        }
    }

    fn time_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The command link, then the localisation gate on the newest estimate.
    fn fault(&mut self) -> Option<String> {
        let stats = self.link.stats();
        // Down once a command has been tried: before the first, nothing has been lost.
        if !stats.canbus_up && stats.twists_sent + stats.twists_failed > 0 {
            let why = stats.last_error.as_deref().unwrap_or("no answer");
            return Some(format!("the link to the canbus service is down ({why})"));
        }
        if let Some(e) = &self.align_error {
            return Some(format!("the GPS alignment stopped: {e}"));
        }
        if let Some(off_m) = self.aligner.as_ref().and_then(Aligner::disagreement_m) {
            return Some(format!(
                "the GPS and the filter disagree by {off_m:.2} m (a second of fixes in a row): \
                 check the GPS's RTK fix and the filter"
            ));
        }
        self.gate.refuses(self.link.estimate().as_ref())
    }

    fn sampled_by(&self) -> &'static str {
        match self.sampler {
            Some(_) => "the robot file's sample program",
            None => "a dwell (the robot file names no sample program)",
        }
    }

    fn velocity(&self) -> Option<BodyVelocity> {
        self.link.estimate().as_ref().and_then(body_velocity)
    }

    fn link(&self) -> Option<LinkState> {
        let stats = self.link.stats();
        let estimate = self.link.estimate();
        Some(LinkState {
            robot: self.name.clone(),
            connected: stats.canbus_up && stats.filter_up,
            command_rate_hz: self.rate.2,
            latency_ms: stats.last_latency_ms,
            estimate_age_s: estimate.as_ref().map(|e| e.received.elapsed().as_secs_f64()),
            converged: estimate.as_ref().is_some_and(|e| e.state.has_converged),
            sigma_m: estimate.as_ref().map(sigma_m).filter(|s| s.is_finite()),
            reconnects: stats.reconnects,
            gps: self.aligner.as_ref().map(|a| {
                let s = a.state();
                GpsState {
                    fixes: s.fixes,
                    baseline_m: s.baseline_m,
                    residual_m: s.residual_m,
                    turned_deg: s.turned_deg,
                }
            }),
        })
    }

    /// The robot file's sample program, with the robot held at rest (the link repeats the
    /// zero twist); without one, the dwell.
    fn sample(&mut self, site: &SampleSite<'_>, dwell_s: f64) -> Result<(), String> {
        self.send(Command::default());
        match &self.sampler {
            Some(sampler) => {
                let taken = sampler.take(site);
                // The control periods restart from now: the sample took what it took.
                self.next_tick = Instant::now();
                taken
            }
            None => {
                self.advance(dwell_s);
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amiga::proto::amiga::FilterState;
    use crate::amiga::proto::core::{Isometry3F64, Pose, Vec3F64, VecXf64};

    fn estimate(sigma: Vec<f64>, x_m: f64) -> Estimate {
        let translation = Some(Vec3F64 { x: x_m, y: 2.0, z: 0.0 });
        let a_from_b = Some(Isometry3F64 { translation, ..Default::default() });
        let state = FilterState {
            pose: Some(Pose { a_from_b, ..Default::default() }),
            has_converged: true,
            uncertainty_diagonal: Some(VecXf64 { data: sigma }),
            ..Default::default()
        };
        Estimate { state, received: Instant::now() }
    }

    #[test]
    fn the_gate_refuses_a_nan_short_or_missing_uncertainty_and_a_pose_that_is_not_one() {
        let gate = Gate::FIELD;
        assert_eq!(gate.refuses(Some(&estimate(vec![0.02, 0.03, 0.01], 1.0))), None);
        for sigma in [vec![f64::NAN, 0.01, 0.0], vec![0.01, f64::NAN], vec![0.01], vec![]] {
            let why = gate.refuses(Some(&estimate(sigma.clone(), 1.0)));
            assert!(why.is_some_and(|w| w.contains("uncertainty")), "{sigma:?}");
        }
        let why = gate.refuses(Some(&estimate(vec![0.01, 0.01], f64::NAN)));
        assert!(why.is_some_and(|w| w.contains("no usable pose")));
        let mut no_pose = estimate(vec![0.01, 0.01], 1.0);
        no_pose.state.pose = None;
        assert!(gate.refuses(Some(&no_pose)).is_some_and(|w| w.contains("no usable pose")));
    }

    #[test]
    fn the_start_calibration_puts_the_robot_at_the_start_and_keeps_its_motion_rigid() {
        let in_world = FieldPose { x_m: 512.3, y_m: -88.1, yaw_rad: 0.4 };
        let in_field = FieldPose { x_m: 2.28, y_m: 10.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
        let c = Calibration::at_start(in_world, in_field);
        let at = c.to_field(in_world);
        assert!((at.x_m - 2.28).abs() < 1e-9 && (at.y_m - 10.0).abs() < 1e-9);
        assert!((at.yaw_rad - in_field.yaw_rad).abs() < 1e-9);
        // One metre ahead in the world (along its heading 0.4) is one metre up the lane.
        let ahead =
            FieldPose { x_m: 512.3 + 0.4f64.cos(), y_m: -88.1 + 0.4f64.sin(), yaw_rad: 0.4 };
        let up = c.to_field(ahead);
        assert!((up.x_m - 2.28).abs() < 1e-9 && (up.y_m - 11.0).abs() < 1e-9, "{up:?}");
    }
}
