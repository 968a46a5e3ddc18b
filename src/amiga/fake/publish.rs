//! What the fake Amiga publishes: the filter's state on `/state` and the GPS's fixes on
//! `/pvt`, as farm-ng's services encode them.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{Isometry2, Rotation2, Vector2};
use prost::Message;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use tokio::sync::broadcast;

use super::super::proto::amiga::{FilterState, GpsFrame, GpsFrameStatus};
use super::super::proto::core::{
    Event, Isometry3F64, Isometry3F64Tangent, Pose, QuaternionF64, Rotation3F64, SubscribeReply,
    Vec3F64, VecXf64,
};
use super::super::uri::{self, FILTER_STATE, GPS_FRAME};
use super::{FilterHealth, Robot};
use crate::robot::FieldPose;
use crate::sim::{BodyVelocity, Vehicle};

/// The GPS's thread (PROJ's objects stay on one thread): a fix of the antenna every period
/// until `stop`.
pub(super) fn publish_fixes(
    robot: &Mutex<Robot>,
    fixes: &broadcast::Sender<SubscribeReply>,
    stop: &AtomicBool,
) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut sequence = 0;
    while !stop.load(Ordering::Relaxed) {
        let Some((gps, in_world)) =
            robot.lock().ok().and_then(|r| r.gps.clone().map(|g| (g, r.vehicle.true_pose())))
        else {
            return;
        };
        let robot_in_field = gps.field_from_world
            * Isometry2::new(Vector2::new(in_world.x_m, in_world.y_m), in_world.yaw_rad);
        let normal = Normal::new(0.0, gps.sigma_m.max(1e-9)).expect("a finite sigma");
        let noise = Vector2::new(normal.sample(&mut rng), normal.sample(&mut rng));
        let antenna = robot_in_field.translation.vector
            + Rotation2::new(robot_in_field.rotation.angle()) * gps.antenna_in_robot
            + noise
            + gps.offset_m;
        let fix = gps.reference.with_geo(|g| g.wgs84_from_field(antenna.x, antenna.y));
        if let Ok(Ok((latitude, longitude))) = fix {
            let frame = GpsFrame {
                latitude,
                longitude,
                horizontal_accuracy: gps.sigma_m as f32,
                position_mode: 3,
                status: Some(GpsFrameStatus {
                    gnss_fix_ok: true,
                    diff_soln: true,
                    ..Default::default()
                }),
                ..Default::default()
            };
            let payload = frame.encode_to_vec();
            let event = Event {
                uri: Some(uri::uri("/pvt", GPS_FRAME, "gps")),
                timestamps: vec![uri::stamp("service/send")],
                payload_length: payload.len() as i64,
                sequence,
            };
            let _ = fixes.send(SubscribeReply { event: Some(event), payload });
            sequence += 1;
        }
        std::thread::sleep(gps.period);
    }
}

/// The filter's state for `pose` and `velocity` (the field frame as the filter's world
/// frame).
pub(super) fn state_reply(
    pose: FieldPose,
    velocity: BodyVelocity,
    health: FilterHealth,
    sequence: i64,
) -> SubscribeReply {
    let half = pose.yaw_rad / 2.0;
    let a_from_b = Isometry3F64 {
        rotation: Some(Rotation3F64 {
            unit_quaternion: Some(QuaternionF64 {
                imag: Some(Vec3F64 { x: 0.0, y: 0.0, z: half.sin() }),
                real: half.cos(),
            }),
        }),
        translation: Some(Vec3F64 { x: pose.x_m, y: pose.y_m, z: 0.0 }),
    };
    let state = FilterState {
        pose: Some(Pose {
            a_from_b: Some(a_from_b),
            frame_a: "world".to_string(),
            frame_b: "robot".to_string(),
            tangent_of_b_in_a: Some(Isometry3F64Tangent {
                linear_velocity: Some(Vec3F64 { x: velocity.forward_mps, y: 0.0, z: 0.0 }),
                angular_velocity: Some(Vec3F64 { x: 0.0, y: 0.0, z: velocity.yaw_rate_rps }),
            }),
        }),
        has_converged: health.converged,
        is_calibrated: true,
        uncertainty_diagonal: Some(VecXf64 { data: vec![health.sigma_m, health.sigma_m, 0.01] }),
        innovation: None,
        heading: pose.yaw_rad,
        divergence_criteria: Vec::new(),
    };
    let payload = state.encode_to_vec();
    let event = Event {
        uri: Some(uri::uri("/state", FILTER_STATE, "filter")),
        timestamps: vec![uri::stamp("service/send")],
        payload_length: payload.len() as i64,
        sequence,
    };
    SubscribeReply { event: Some(event), payload }
}
