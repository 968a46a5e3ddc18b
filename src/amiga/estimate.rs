//! What furrow reads of the filter's state (`FilterState` on `/state`): the robot's pose in
//! the filter's world frame and its velocity. Both the vehicle and the GPS alignment read
//! the state through these, so there is one reading of each field.

use super::link::Estimate;
use crate::robot::FieldPose;
use crate::sim::BodyVelocity;

/// The robot's pose in the filter's world frame from its state: the pose's translation and
/// its rotation about z (the filter's `heading`).
pub fn world_pose(estimate: &Estimate) -> Option<FieldPose> {
    let t = estimate.state.pose.as_ref()?.a_from_b.as_ref()?.translation.as_ref()?;
    Some(FieldPose { x_m: t.x, y_m: t.y, yaw_rad: estimate.state.heading })
}

/// The robot's velocity as the filter reports it (`tangent_of_b_in_a`: the robot's velocity
/// in the world, in its own axes), if the state carries one.
pub fn body_velocity(estimate: &Estimate) -> Option<BodyVelocity> {
    let tangent = estimate.state.pose.as_ref()?.tangent_of_b_in_a.as_ref()?;
    let forward_mps = tangent.linear_velocity.as_ref()?.x;
    let yaw_rate_rps = tangent.angular_velocity.as_ref().map_or(0.0, |w| w.z);
    Some(BodyVelocity { forward_mps, yaw_rate_rps })
}

/// The mean of `poses` (the yaw's mean on the circle), if there are any: where a robot at
/// rest stands, from a filter whose every state is noisy.
pub fn mean_pose(poses: &[FieldPose]) -> Option<FieldPose> {
    if poses.is_empty() {
        return None;
    }
    let n = poses.len() as f64;
    let (mut x_m, mut y_m, mut sin, mut cos) = (0.0, 0.0, 0.0, 0.0);
    for p in poses {
        x_m += p.x_m;
        y_m += p.y_m;
        sin += p.yaw_rad.sin();
        cos += p.yaw_rad.cos();
    }
    Some(FieldPose { x_m: x_m / n, y_m: y_m / n, yaw_rad: sin.atan2(cos) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_pose_averages_the_yaw_on_the_circle() {
        let at =
            |x_m: f64, yaw_deg: f64| FieldPose { x_m, y_m: 2.0, yaw_rad: yaw_deg.to_radians() };
        let mean = mean_pose(&[at(1.0, 179.0), at(3.0, -179.0)]).expect("a mean");
        assert!((mean.x_m - 2.0).abs() < 1e-12 && (mean.y_m - 2.0).abs() < 1e-12);
        // Across the cut at 180 degrees, not 0.
        assert!((mean.yaw_rad.abs() - std::f64::consts::PI).abs() < 1e-9, "{mean:?}");
        assert_eq!(mean_pose(&[]), None);
    }
}
