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
