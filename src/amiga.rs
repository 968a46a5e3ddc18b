//! The farm-ng Amiga over its gRPC services: `furrow run MISSION --vehicle robots/NAME.yaml`
//! drives one through an [`vehicle::AmigaVehicle`], behind the same `Vehicle` trait as the
//! simulator, so nothing above `sim` knows which robot it drives.
//!
//! What the robot's side looks like (read from the farm-ng-core and farm-ng-amiga SDKs on
//! PyPI, 2.3.x, and the amiga-dev-kit examples): every service on the Amiga's brain (canbus,
//! filter, gps, ...) speaks one gRPC protocol, farm-ng-core's `EventService` (`listUris`,
//! `subscribe` as a server stream, `requestReply`). A message travels as an `Event` (its
//! URI, time stamps, payload length, sequence number) beside the protobuf payload; the URI's
//! query names the payload's type (`type=farm_ng.canbus.proto.Twist2d&pb=farm_ng/canbus/
//! canbus.proto`), which is how the SDK decodes it. Velocity commands are `Twist2d` requests
//! to the canbus service's `/twist` (port 6001 on the brain; the reply is an empty message
//! on `/reply/request/twist`); the pose estimate is the filter service's `/state` stream of
//! `FilterState` (port 20001; `uncertainty_diagonal` holds the standard deviations of x, y
//! and heading). The robot acts on twists only while its dashboard is in AUTO READY or AUTO
//! ACTIVE. farm-ng's examples stream twists at 20 to 50 Hz and warn that "the commanded
//! speed will persist"; what the robot does when twists stop arriving, and after how long,
//! is not documented: furrow never relies on it (see [`link`]'s watchdog and the README).
//!
//! One file a job: [`proto`] (the messages and stubs generated from `proto/` by build.rs),
//! `uri` (the URIs and event envelopes), [`link`] (the client: commands out, estimates in,
//! reconnecting, a stop on every way out), [`vehicle`] (the Amiga as a `Vehicle`: twists
//! out, the filter's estimate carried into the field frame by a start-pose calibration,
//! wall-clock time, the localisation gate and the link as faults), [`config`] (the robot
//! file), [`probe`] (what answers on the robot file's ports, by `listUris`, before anything
//! moves), [`sampler`] (the arm's program at each sample), [`align`] (a geo-referenced field's
//! alignment from the GPS service's `/pvt` fixes, port 50010 in farm-ng's examples),
//! [`fake`] (an in-process fake Amiga on loopback, a `SimVehicle` behind an EventService,
//! for tests).

pub mod align;
pub mod config;
pub mod estimate;
pub mod fake;
pub mod link;
pub mod probe;
pub mod sampler;
mod uri;
pub mod vehicle;

/// The generated messages and EventService stubs, one module per protobuf package.
#[allow(clippy::all, clippy::pedantic, missing_docs, non_camel_case_types)]
pub mod proto {
    pub mod farm_ng {
        pub mod core {
            pub mod proto {
                tonic::include_proto!("farm_ng.core.proto");
            }
        }
    }
    pub mod furrow {
        pub mod amiga {
            tonic::include_proto!("furrow.amiga");
        }
    }
    pub use farm_ng::core::proto as core;
    pub use furrow::amiga;
}
