//! The farm-ng Amiga over its gRPC services (work in progress, issue 15: no command drives a
//! robot through it yet, and the runner does not yet act on the link's or the filter's
//! health).
//!
//! What the robot's side looks like (read from the farm-ng-core and farm-ng-amiga SDKs on
//! PyPI, 2.3.x): every service on the Amiga's brain (canbus, filter, gps, ...) speaks one
//! gRPC protocol, farm-ng-core's `EventService` (`listUris`, `subscribe` as a server
//! stream, `requestReply`). A message travels as an `Event` (its URI, time stamps, payload
//! length, sequence number) beside the protobuf payload; the URI's query names the
//! payload's type (`type=farm_ng.canbus.proto.Twist2d&pb=farm_ng/canbus/canbus.proto`),
//! which is how the SDK decodes it. Velocity commands are `Twist2d` requests to the canbus
//! service's `/twist`; the pose estimate is the filter service's `/state` stream of
//! `FilterState`.
//!
//! One file a job: [`proto`] (the messages and stubs generated from `proto/` by build.rs),
//! `uri` (the URIs and event envelopes), [`link`] (the client: commands out, estimates in,
//! reconnecting), [`vehicle`] (the Amiga as a `Vehicle`: twists out, the filter's estimate
//! carried into the field frame by a start-pose calibration, wall-clock time), [`fake`] (an
//! in-process fake Amiga on loopback, a `SimVehicle` behind an EventService, for tests).

pub mod fake;
pub mod link;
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
