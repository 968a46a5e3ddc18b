//! What answers on a robot file's ports, asked before anything moves: every farm-ng
//! service is an `EventService`, whose `listUris` returns the URIs it has published, each
//! with the payload's type and the service's name in its query (`type=...&pb=...&
//! service_name=filter`, as farm-ng-core's `EventServiceGrpc` writes them). So a robot file
//! whose `canbus_port` and `filter_port` are swapped is found at once and said with what
//! answered where, instead of a filter stream that never sends a state (an `EventService`
//! keeps a subscription to a path it does not publish open and silent) and a canbus "service"
//! that answers every twist with an empty reply and moves nothing.
//!
//! Every text a robot sends is made printable ([`printable`]) before it is kept.

use std::time::Duration;

use super::link::connect;
use super::proto::core::{ListUrisRequest, Uri};
use super::uri::{FILTER_STATE, GPS_FRAME, PayloadType};
use crate::field::limits::printable;

/// A service a robot file names a port for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Service {
    Canbus,
    Filter,
    Gps,
}

impl Service {
    const ALL: [Service; 3] = [Service::Canbus, Service::Filter, Service::Gps];

    /// Its name on the Amiga (`service_name=` in its URIs).
    pub fn name(self) -> &'static str {
        match self {
            Service::Canbus => "canbus",
            Service::Filter => "filter",
            Service::Gps => "gps",
        }
    }

    /// The robot file's key for its port.
    pub fn port_key(self) -> &'static str {
        match self {
            Service::Canbus => "amiga.canbus_port",
            Service::Filter => "amiga.filter_port",
            Service::Gps => "gps.port",
        }
    }

    /// The stream furrow follows on it, and the payload's type there.
    fn stream(self) -> Option<(&'static str, PayloadType)> {
        match self {
            Service::Canbus => None,
            Service::Filter => Some(("/state", FILTER_STATE)),
            Service::Gps => Some(("/pvt", GPS_FRAME)),
        }
    }
}

/// What a service said it publishes: its names and its topics (path, payload type).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Listing {
    pub services: Vec<String>,
    pub topics: Vec<(String, Option<String>)>,
}

impl Listing {
    /// The listing of `uris`, their texts made printable.
    pub fn of(uris: &[Uri]) -> Listing {
        let mut listing = Listing::default();
        for uri in uris {
            let field = |key: &str| {
                uri.query.split('&').find_map(|kv| kv.strip_prefix(key)).map(|v| printable(v, 80))
            };
            if let Some(name) = field("service_name=")
                && !listing.services.contains(&name)
            {
                listing.services.push(name);
            }
            let topic = (printable(&uri.path, 80), field("type="));
            if !listing.topics.contains(&topic) {
                listing.topics.push(topic);
            }
        }
        listing
    }

    /// In words: `the `canbus` service (it publishes /health, /state as farm_ng...)`.
    pub fn describe(&self) -> String {
        let who = match self.services.as_slice() {
            [] => "a service that gives no name".to_string(),
            names => {
                let names: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
                format!("the {} service", names.join(" and "))
            }
        };
        if self.topics.is_empty() {
            return format!("{who} (it has published nothing yet)");
        }
        let topics: Vec<String> = self
            .topics
            .iter()
            .take(8)
            .map(|(path, payload)| match payload {
                Some(t) => format!("{path} as {t}"),
                None => path.clone(),
            })
            .collect();
        let more = if self.topics.len() > 8 { ", ..." } else { "" };
        format!("{who} (it publishes {}{more})", topics.join(", "))
    }

    /// Why this is not `expected`, if what it said shows that: it names another of the
    /// robot's services and not this one, or it publishes `expected`'s stream with another
    /// payload type. A listing that names no known service says nothing.
    pub fn not(&self, expected: Service) -> Option<String> {
        let named = |s: Service| self.services.iter().any(|n| n == s.name());
        if !named(expected)
            && let Some(other) = Service::ALL.into_iter().find(|&s| s != expected && named(s))
        {
            return Some(format!("answered as the `{}` service", other.name()));
        }
        let (path, payload) = expected.stream()?;
        let wrong = self.topics.iter().find_map(|(p, t)| {
            (p == path).then_some(t.as_deref()).flatten().filter(|t| *t != payload.name)
        });
        wrong.map(|t| {
            format!(
                "answered, but its {path} is {t}, not the {} service's {}",
                expected.name(),
                payload.name
            )
        })
    }
}

/// Asks the service at `endpoint` for its URIs, within `within`; `Err` says why it did not
/// answer.
pub fn list(endpoint: &str, within: Duration) -> Result<Listing, String> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("cannot ask it: {e}"))?;
    runtime.block_on(async {
        let mut client = connect(endpoint, within).await.map_err(|e| e.to_string())?;
        let asked = tokio::time::timeout(within, client.list_uris(ListUrisRequest {})).await;
        match asked {
            Ok(Ok(reply)) => Ok(Listing::of(&reply.into_inner().uris)),
            Ok(Err(status)) => {
                Err(format!("it refused listUris: {}", printable(status.message(), 200)))
            }
            Err(_) => Err(format!("no answer to listUris within {} s", within.as_secs_f64())),
        }
    })
}

/// The robot file's ports that are not its services, from what each answered (`Err`: no
/// answer, which says nothing here: the wait for the robot reports it): one line saying
/// what answered where, `None` when nothing is wrong.
pub fn misplaced(answers: &[(Service, &str, Result<Listing, String>)]) -> Option<String> {
    let mut wrong = Vec::new();
    for (service, endpoint, answer) in answers {
        if let Ok(listing) = answer
            && let Some(why) = listing.not(*service)
        {
            let port = service.port_key();
            wrong.push(format!("{port} ({endpoint}) {why}: {}", listing.describe()));
        }
    }
    if wrong.is_empty() {
        return None;
    }
    let answered_as = |port: Service, as_: Service| {
        answers.iter().any(|(s, _, a)| {
            *s == port && a.as_ref().is_ok_and(|l| l.services.iter().any(|n| n == as_.name()))
        })
    };
    let mut line = wrong.join("; ");
    if answered_as(Service::Canbus, Service::Filter)
        && answered_as(Service::Filter, Service::Canbus)
    {
        line.push_str("; amiga.canbus_port and amiga.filter_port look swapped");
    }
    Some(line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amiga::uri::{TWIST, uri};

    fn listing(uris: &[(&str, PayloadType, &str)]) -> Listing {
        let uris: Vec<Uri> = uris.iter().map(|(p, t, s)| uri(p, *t, s)).collect();
        Listing::of(&uris)
    }

    #[test]
    fn swapped_ports_are_named_by_the_services_that_answered() {
        let canbus = listing(&[("/twist", TWIST, "canbus")]);
        let filter = listing(&[("/state", FILTER_STATE, "filter")]);
        let (c, f) = ("http://h:6001", "http://h:20001");
        assert_eq!(
            misplaced(&[
                (Service::Canbus, c, Ok(canbus.clone())),
                (Service::Filter, f, Ok(filter.clone()))
            ]),
            None
        );
        let swapped = misplaced(&[
            (Service::Canbus, c, Ok(filter.clone())),
            (Service::Filter, f, Ok(canbus.clone())),
        ])
        .expect("swapped");
        assert!(swapped.contains("amiga.canbus_port (http://h:6001) answered as the `filter` service: the `filter` service (it publishes /state as farm_ng.filter.proto.FilterState)"), "{swapped}");
        assert!(
            swapped.contains("amiga.filter_port (http://h:20001) answered as the `canbus` service"),
            "{swapped}"
        );
        assert!(swapped.ends_with("look swapped"), "{swapped}");
        // Only the filter's port wrong: said, not called a swap.
        let one = misplaced(&[
            (Service::Canbus, c, Ok(canbus.clone())),
            (Service::Filter, f, Ok(canbus)),
        ]);
        assert!(
            one.as_deref()
                .is_some_and(|l| l.starts_with("amiga.filter_port") && !l.contains("swapped")),
            "{one:?}"
        );
        // No answer, or an unnamed service, says nothing.
        let refused = Err("connection refused".to_string());
        assert_eq!(
            misplaced(&[
                (Service::Canbus, c, refused),
                (Service::Filter, f, Ok(Listing::default()))
            ]),
            None
        );
    }

    #[test]
    fn a_filter_port_whose_state_is_another_message_is_named() {
        let tpdo = PayloadType {
            name: "farm_ng.canbus.proto.AmigaTpdo1",
            file: "farm_ng/canbus/canbus.proto",
        };
        let other = listing(&[("/state", tpdo, "motors")]);
        let why = other.not(Service::Filter).expect("not the filter");
        assert_eq!(
            why,
            "answered, but its /state is farm_ng.canbus.proto.AmigaTpdo1, not the filter service's farm_ng.filter.proto.FilterState"
        );
        // Both services on one port (furrow's fake): each finds its own.
        let both = listing(&[("/twist", TWIST, "canbus"), ("/state", FILTER_STATE, "filter")]);
        assert_eq!((both.not(Service::Canbus), both.not(Service::Filter)), (None, None));
        let gps = listing(&[("/pvt", GPS_FRAME, "gps")]);
        assert_eq!(gps.not(Service::Canbus).as_deref(), Some("answered as the `gps` service"));
    }

    #[test]
    fn a_services_words_are_printed_without_their_escapes() {
        let mut u = uri("/state\u{1b}[2J", FILTER_STATE, "fil\u{202e}ter");
        u.query.push('\u{7}');
        let l = Listing::of(&[u]);
        let text = l.describe();
        assert!(
            !text.contains('\u{1b}') && !text.contains('\u{202e}') && !text.contains('\u{7}'),
            "{text}"
        );
        assert!(text.contains("/state"), "{text}");
    }
}
