//! The messages written at the control rate, as typed structs in the shape of Foxglove's
//! schemas, serialized straight into one reused buffer: no `serde_json::Value` tree is built
//! for each of the hundreds of thousands a long run writes (`furrow export` of a 4 h 47 min
//! run's trace, reading included, takes 0.62 s; see the README).

use serde::Serialize;

/// A Foxglove time.
#[derive(Serialize, Clone, Copy)]
pub struct Time {
    pub sec: u64,
    pub nsec: u64,
}

impl Time {
    pub fn of_ns(ns: u64) -> Time {
        Time { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 }
    }
}

#[derive(Serialize, Clone, Copy)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Serialize, Clone, Copy)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Serialize)]
pub struct PoseValue {
    pub position: Vector3,
    pub orientation: Quaternion,
}

/// `foxglove.PoseInFrame`.
#[derive(Serialize)]
pub struct PoseInFrame<'a> {
    pub timestamp: Time,
    pub frame_id: &'a str,
    pub pose: PoseValue,
}

/// `foxglove.FrameTransform`.
#[derive(Serialize)]
pub struct FrameTransform<'a> {
    pub timestamp: Time,
    pub parent_frame_id: &'a str,
    pub child_frame_id: &'a str,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `furrow.Control`.
#[derive(Serialize)]
pub struct Control {
    pub timestamp: Time,
    pub speed_mps: f64,
    pub yaw_rate_rps: f64,
    pub cross_track_m: f64,
    pub heading_error_rad: f64,
}

/// `foxglove.LocationFix`.
#[derive(Serialize)]
pub struct LocationFix<'a> {
    pub timestamp: Time,
    pub frame_id: &'a str,
    pub latitude: f64,
    pub longitude: f64,
    pub altitude: f64,
    pub position_covariance: [f64; 9],
    pub position_covariance_type: u8,
}
