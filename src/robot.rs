//! The robot: its profile (size, speeds, limits), the pose it has in the field frame, and the
//! geometry every layer above reads from them: how far a row switch reaches beyond the row
//! end ([`Robot::switch_depth_m`], the one definition the planners, the validator and the
//! runner share) and, in [`clearance`], its footprint against plants and obstacles.
//!
//! Architecture invariant: `robot` knows only `field`.

pub mod clearance;

use serde::Serialize;

/// The robot profile. [`Robot::AMIGA`] describes a farm-ng Amiga set up for stalk sampling,
/// the profile a mission starts from; set a mission's `robot` from your robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    pub speed_mps: f64,
    pub reverse_speed_mps: f64,
    /// Time standing at a sample.
    pub dwell_s: f64,
    /// Distance between the centres of the left and right wheels.
    pub track_m: f64,
    pub wheel_width_m: f64,
    /// Ground clearance under the chassis.
    pub clearance_m: f64,
    /// Length of the footprint along the heading.
    pub length_m: f64,
    /// How far from the robot's centreline, to its left, the arm reaches.
    pub arm_reach_m: f64,
    /// Largest speed change per second, forward or reverse.
    pub accel_mps2: f64,
    /// Largest turn rate.
    pub yaw_rate_dps: f64,
    /// How far beyond the row end the whole turning footprint stays before a row switch
    /// turns on the headland.
    pub headland_margin_m: f64,
}

impl Robot {
    /// A farm-ng Amiga set up for stalk sampling: what a mission's unset robot settings are,
    /// and the robot of the commands that plan without a mission.
    pub const AMIGA: Robot = Robot {
        speed_mps: 1.0,
        reverse_speed_mps: 0.5,
        dwell_s: 30.0,
        track_m: 1.5,
        wheel_width_m: 0.15,
        clearance_m: 0.75,
        length_m: 1.4,
        arm_reach_m: 1.6,
        accel_mps2: 0.5,
        yaw_rate_dps: 30.0,
        headland_margin_m: 0.3,
    };

    /// The radius of the circle the footprint sweeps turning in place: its half diagonal.
    pub fn turn_radius_m(&self) -> f64 {
        (self.length_m / 2.0).hypot((self.track_m + self.wheel_width_m) / 2.0)
    }

    /// How far beyond the row end the robot's centre goes before a row switch turns: the
    /// turn circle and the margin clear of the rows.
    pub fn switch_exit_m(&self) -> f64 {
        self.turn_radius_m() + self.headland_margin_m
    }

    /// How far beyond the row end a row switch reaches: the turn circle's radius twice, plus
    /// the margin. The one definition the planners, the validator and the runner share.
    pub fn switch_depth_m(&self) -> f64 {
        self.switch_exit_m() + self.turn_radius_m()
    }
}

/// A pose in the field frame: x across the rows, y along them, yaw counter-clockwise from +x
/// (facing up the rows is yaw = +90 deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldPose {
    pub x_m: f64,
    pub y_m: f64,
    /// Counter-clockwise from +x.
    pub yaw_rad: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_switch_reaches_two_turn_radii_and_the_margin() {
        let robot = Robot { headland_margin_m: 0.7, ..Robot::AMIGA };
        let r = robot.turn_radius_m();
        assert!((robot.switch_exit_m() - (r + 0.7)).abs() < 1e-12);
        assert!((robot.switch_depth_m() - (2.0 * r + 0.7)).abs() < 1e-12);
    }
}
