//! The URIs and event envelopes farm-ng's services expect: a `protobuf` URI whose path is the
//! topic and whose query names the payload's type the way the SDK reads it (`type=` the full
//! message name, `pb=` its proto file, which the Python SDK turns into the module it decodes
//! with), and an `Event` with the sequence number and time stamps.

use std::time::{SystemTime, UNIX_EPOCH};

use super::proto::core::{Event, RequestReplyRequest, Timestamp, Uri};

/// A payload type as farm-ng names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PayloadType {
    /// The full message name: `farm_ng.canbus.proto.Twist2d`.
    pub name: &'static str,
    /// The proto file the SDK defines it in: `farm_ng/canbus/canbus.proto`.
    pub file: &'static str,
}

/// The canbus service's velocity command.
pub const TWIST: PayloadType =
    PayloadType { name: "farm_ng.canbus.proto.Twist2d", file: "farm_ng/canbus/canbus.proto" };

/// The filter service's state estimate.
pub const FILTER_STATE: PayloadType =
    PayloadType { name: "farm_ng.filter.proto.FilterState", file: "farm_ng/filter/filter.proto" };

/// The GPS service's position fix (`/pvt`).
pub const GPS_FRAME: PayloadType =
    PayloadType { name: "farm_ng.gps.proto.GpsFrame", file: "farm_ng/gps/gps.proto" };

/// The URI of `path` (`/twist`) carrying `payload`, sent by the client named `client`.
pub fn uri(path: &str, payload: PayloadType, client: &str) -> Uri {
    Uri {
        scheme: "protobuf".to_string(),
        authority: "furrow".to_string(),
        path: path.to_string(),
        query: format!("type={}&pb={}&service_name={client}", payload.name, payload.file),
    }
}

/// The payload type a URI's query names, if it names one: `type=...`.
pub fn payload_name(uri: &Uri) -> Option<&str> {
    uri.query.split('&').find_map(|kv| kv.strip_prefix("type="))
}

/// Seconds since the Unix epoch, as the `system` clock's stamps are.
fn system_now_s() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// A stamp on the system clock with what it marks (`client/send`).
pub fn stamp(semantics: &str) -> Timestamp {
    Timestamp {
        stamp: system_now_s(),
        clock_name: "system".to_string(),
        semantics: semantics.to_string(),
    }
}

/// A request to `path` with `payload` (encoded), the `sequence`-th from this client.
pub fn request(
    path: &str,
    payload: PayloadType,
    client: &str,
    bytes: Vec<u8>,
    sequence: i64,
) -> RequestReplyRequest {
    let event = Event {
        uri: Some(uri(path, payload, client)),
        timestamps: vec![stamp("client/send")],
        payload_length: bytes.len() as i64,
        sequence,
    };
    RequestReplyRequest { event: Some(event), payload: bytes }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_twist_request_names_its_type_as_the_sdk_reads_it() {
        let r = request("/twist", TWIST, "furrow", vec![1, 2, 3], 7);
        let event = r.event.expect("an event");
        let uri = event.uri.expect("a uri");
        assert_eq!((uri.scheme.as_str(), uri.path.as_str()), ("protobuf", "/twist"));
        assert_eq!(
            uri.query,
            "type=farm_ng.canbus.proto.Twist2d&pb=farm_ng/canbus/canbus.proto&service_name=furrow"
        );
        assert_eq!(payload_name(&uri), Some("farm_ng.canbus.proto.Twist2d"));
        assert_eq!((event.payload_length, event.sequence), (3, 7));
        assert_eq!(event.timestamps[0].semantics, "client/send");
    }
}
