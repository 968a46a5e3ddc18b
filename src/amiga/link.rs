//! The link to an Amiga: velocity commands out to the canbus service, the filter's state
//! estimates in, each over its own EventService connection, both reconnecting with backoff.
//!
//! The runner is synchronous and steps at the control rate; the link runs its gRPC calls on
//! a small tokio runtime of its own. [`Link::command`] never blocks: it replaces the command
//! to send, and the sender task sends the newest one (a slow link drops stale commands rather
//! than queueing them), and repeats it every 50 ms while it is fresh; a caller that sends
//! nothing for [`WATCHDOG`] (a stalled control loop) gets a zero twist sent for it.
//! [`Link::estimate`] is the newest state with the instant it arrived,
//! so the caller judges its age; [`Link::estimates`] the last few, and with a GPS service
//! named, [`Link::take_fixes`] the GPS fixes that came since the last call (for the field's
//! alignment, [`super::align`]). [`Link::stop`] (and dropping the link) sends a zero twist
//! and waits for it, bounded, before the connections close: the last command furrow sends
//! is always a stop.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use prost::Message;
use tokio::sync::watch;
use tonic::transport::{Channel, Endpoint};

use super::proto::amiga::{FilterState, GpsFrame, Twist2d};
use super::proto::core::event_service_client::EventServiceClient;
use super::proto::core::{SubscribeReply, SubscribeRequest};
use super::uri::{self, FILTER_STATE, GPS_FRAME, TWIST};
use crate::field::limits::printable;

/// Where the Amiga's services listen: `http://HOST:PORT` each.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoints {
    pub canbus: String,
    pub filter: String,
    /// The GPS service, for a geo-referenced field's alignment; `None`: not subscribed.
    pub gps: Option<String>,
}

/// A velocity command: forward speed (negative: reverse) and yaw rate, counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    pub speed_mps: f64,
    pub yaw_rate_rps: f64,
}

impl Twist {
    pub const ZERO: Twist = Twist { speed_mps: 0.0, yaw_rate_rps: 0.0 };

    fn message(self) -> Twist2d {
        // The wire carries f32: 0.1 mm/s and 0.006 deg/s resolution are far finer than the
        // drive's.
        Twist2d {
            linear_velocity_x: self.speed_mps as f32,
            linear_velocity_y: 0.0,
            angular_velocity: self.yaw_rate_rps as f32,
        }
    }
}

/// The newest state estimate and when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub state: FilterState,
    pub received: Instant,
}

/// A GPS fix and when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    pub frame: GpsFrame,
    pub received: Instant,
}

/// What the link has seen, for the operator and the journal.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkStats {
    /// Whether the last call on each connection succeeded.
    pub canbus_up: bool,
    pub filter_up: bool,
    pub twists_sent: u64,
    pub twists_failed: u64,
    /// The round trip of the last command that was answered.
    pub last_latency_ms: Option<f64>,
    pub states_received: u64,
    /// Whether the GPS stream is up (false without a GPS service named) and how many fixes
    /// came over it.
    pub gps_up: bool,
    pub fixes_received: u64,
    /// Connections made after the first, on either service.
    pub reconnects: u64,
    /// Stops the link sent because the caller had sent no command for [`WATCHDOG`].
    pub watchdog_stops: u64,
    pub last_error: Option<String>,
}

/// Why a command did not reach the robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinkError {
    #[error("cannot connect to {endpoint}: {message}")]
    Connect { endpoint: String, message: String },
    #[error("the canbus service refused the command: {0}")]
    Refused(String),
    #[error("no answer from the canbus service within {ms} ms")]
    Timeout { ms: u64 },
    #[error("the link is not running: {0}")]
    Runtime(String),
}

/// How often the newest command is sent again while it is fresh: farm-ng streams twists at
/// 20 to 50 Hz, faster than the runner's 10 Hz control rate.
const REPEAT: Duration = Duration::from_millis(50);
/// A command older than this is not repeated: a stop goes out instead, so a stalled control
/// loop stops the robot (three control periods).
pub const WATCHDOG: Duration = Duration::from_millis(300);
/// How long one command may take before it counts as lost.
const COMMAND_TIMEOUT: Duration = Duration::from_millis(200);
/// Backoff between connection attempts: from the first to the last, doubling.
const BACKOFF: (Duration, Duration) = (Duration::from_millis(50), Duration::from_secs(2));
/// This client's name in the URIs it sends.
const CLIENT: &str = "furrow";

/// How many of the newest estimates the link keeps (at the filter's 20 Hz or more, the last
/// second or so: enough to find the two around a GPS fix).
const RECENT_ESTIMATES: usize = 32;
/// How many fixes wait for [`Link::take_fixes`] at most (the oldest go first).
const PENDING_FIXES: usize = 64;

#[derive(Debug, Default)]
struct Shared {
    /// The newest estimates, oldest first.
    estimates: VecDeque<Estimate>,
    fixes: VecDeque<Fix>,
    stats: LinkStats,
}

type Client = EventServiceClient<Channel>;

/// A running link to one Amiga.
#[derive(Debug)]
pub struct Link {
    runtime: Option<tokio::runtime::Runtime>,
    commands: watch::Sender<Twist>,
    shared: Arc<Mutex<Shared>>,
    canbus: Arc<tokio::sync::Mutex<Option<Client>>>,
    endpoints: Endpoints,
    sequence: Arc<AtomicI64>,
}

impl Link {
    /// Starts the link: connects (and keeps reconnecting) to both services in the
    /// background. Fails only if its runtime cannot start.
    pub fn start(endpoints: Endpoints) -> Result<Link, LinkError> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("furrow-amiga-link")
            .enable_all()
            .build()
            .map_err(|e| LinkError::Runtime(e.to_string()))?;
        let (commands, mut pending) = watch::channel(Twist::ZERO);
        let shared = Arc::new(Mutex::new(Shared::default()));
        let canbus = Arc::new(tokio::sync::Mutex::new(None));
        let sequence = Arc::new(AtomicI64::new(0));
        // The sender: the newest command, as soon as the last one is answered.
        let sender = (shared.clone(), canbus.clone(), endpoints.canbus.clone(), sequence.clone());
        runtime.spawn(async move {
            let (shared, canbus, endpoint, sequence) = sender;
            let mut last = (Twist::ZERO, Instant::now());
            // While the last send failed: when to try again (a stop, once the command has
            // gone stale), backing off; so the first command a restored link carries is a
            // stop, unless the caller has sent a newer one.
            let (mut down, mut backoff) = (None::<Instant>, BACKOFF.0);
            loop {
                // A new command, or the period's end: the newest command again while fresh,
                // a stop once the caller has sent none for WATCHDOG (it stalled).
                let changed = tokio::time::timeout(REPEAT, pending.changed()).await;
                let twist = match changed {
                    Ok(Err(_)) => break,
                    Ok(Ok(())) => {
                        last = (*pending.borrow_and_update(), Instant::now());
                        last.0
                    }
                    Err(_) if down.is_some_and(|retry| Instant::now() < retry) => continue,
                    Err(_) if last.0 == Twist::ZERO && down.is_none() => continue,
                    Err(_) if last.0 == Twist::ZERO => Twist::ZERO,
                    Err(_) if last.1.elapsed() < WATCHDOG => last.0,
                    Err(_) => {
                        if let Ok(mut s) = shared.lock() {
                            s.stats.watchdog_stops += 1;
                        }
                        last.0 = Twist::ZERO;
                        Twist::ZERO
                    }
                };
                let sent = send(&canbus, &endpoint, &sequence, twist, COMMAND_TIMEOUT).await;
                if sent.is_ok() {
                    (down, backoff) = (None, BACKOFF.0);
                } else {
                    down = Some(Instant::now() + backoff);
                    backoff = (backoff * 2).min(BACKOFF.1);
                }
                record(&shared, sent);
            }
        });
        // The filter's state stream (and the GPS's), resubscribed whenever it ends.
        let follower = (shared.clone(), endpoints.filter.clone());
        runtime.spawn(async move { follow(follower.1, Topic::State, follower.0).await });
        if let Some(gps) = endpoints.gps.clone() {
            let follower = shared.clone();
            runtime.spawn(async move { follow(gps, Topic::Pvt, follower).await });
        }
        Ok(Link { runtime: Some(runtime), commands, shared, canbus, endpoints, sequence })
    }

    /// Replaces the command to send; never blocks.
    pub fn command(&self, twist: Twist) {
        self.commands.send_replace(twist);
    }

    /// Sends `twist` now and waits for its answer, at most `timeout`.
    pub fn command_now(&self, twist: Twist, timeout: Duration) -> Result<Duration, LinkError> {
        let Some(runtime) = &self.runtime else {
            return Err(LinkError::Runtime("stopped".to_string()));
        };
        let (canbus, endpoint) = (&self.canbus, &self.endpoints.canbus);
        let sent = runtime.block_on(send(canbus, endpoint, &self.sequence, twist, timeout));
        record(&self.shared, sent.clone());
        sent
    }

    /// The newest state estimate, if one has arrived.
    pub fn estimate(&self) -> Option<Estimate> {
        self.shared.lock().ok().and_then(|s| s.estimates.back().cloned())
    }

    /// The newest estimates, oldest first (the last second or so).
    pub fn estimates(&self) -> Vec<Estimate> {
        self.shared.lock().map(|s| s.estimates.iter().cloned().collect()).unwrap_or_default()
    }

    /// The GPS fixes that came since the last call, oldest first.
    pub fn take_fixes(&self) -> Vec<Fix> {
        self.shared.lock().map(|mut s| s.fixes.drain(..).collect()).unwrap_or_default()
    }

    pub fn stats(&self) -> LinkStats {
        self.shared.lock().map(|s| s.stats.clone()).unwrap_or_default()
    }

    /// Stops the robot and the link: a zero twist, sent and answered (or given up on after
    /// `COMMAND_TIMEOUT`, when the robot's own stop on missing commands has to act), then the
    /// connections close. Stopping twice is stopping once.
    pub fn stop(&mut self) -> Result<(), LinkError> {
        self.commands.send_replace(Twist::ZERO);
        let stopped = self.command_now(Twist::ZERO, COMMAND_TIMEOUT).map(|_| ());
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_timeout(Duration::from_millis(100));
        }
        stopped
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        if self.runtime.is_some() {
            let _ = self.stop();
        }
    }
}

/// Connects to `endpoint`, failing after the given time.
pub(super) async fn connect(endpoint: &str, within: Duration) -> Result<Client, LinkError> {
    let failed = |e: &dyn std::error::Error| LinkError::Connect {
        endpoint: endpoint.to_string(),
        message: causes(e),
    };
    let channel = Endpoint::from_shared(endpoint.to_string())
        .map_err(|e| failed(&e))?
        .connect_timeout(within)
        .tcp_nodelay(true);
    let channel = channel.connect().await.map_err(|e| failed(&e))?;
    Ok(EventServiceClient::new(channel))
}

/// `e` and its causes, printable: tonic's "transport error" alone does not say that the
/// connection was refused.
fn causes(e: &dyn std::error::Error) -> String {
    let mut words = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let cause_words = cause.to_string();
        if !words.contains(&cause_words) {
            words.push_str(": ");
            words.push_str(&cause_words);
        }
        source = cause.source();
    }
    printable(&words, 300)
}

/// One command to the canbus service, connecting first if need be.
async fn send(
    canbus: &tokio::sync::Mutex<Option<Client>>,
    endpoint: &str,
    sequence: &AtomicI64,
    twist: Twist,
    timeout: Duration,
) -> Result<Duration, LinkError> {
    // The time starts once the connection is ours: a stop waiting behind a command in flight
    // still gets its whole budget.
    let mut guard = canbus.lock().await;
    let started = Instant::now();
    let client = match guard.as_mut() {
        Some(client) => client,
        None => guard.insert(connect(endpoint, timeout).await?),
    };
    let n = sequence.fetch_add(1, Ordering::Relaxed);
    let request = uri::request("/twist", TWIST, CLIENT, twist.message().encode_to_vec(), n);
    let left = timeout.saturating_sub(started.elapsed());
    match tokio::time::timeout(left, client.request_reply(request)).await {
        Ok(Ok(_)) => Ok(started.elapsed()),
        Ok(Err(status)) => {
            // A dead connection is made afresh next time.
            *guard = None;
            Err(LinkError::Refused(printable(status.message(), 200)))
        }
        Err(_) => {
            *guard = None;
            Err(LinkError::Timeout { ms: timeout.as_millis() as u64 })
        }
    }
}

fn record(shared: &Mutex<Shared>, sent: Result<Duration, LinkError>) {
    let Ok(mut s) = shared.lock() else { return };
    let was_up = s.stats.canbus_up;
    match sent {
        Ok(latency) => {
            if !was_up && s.stats.twists_sent + s.stats.twists_failed > 0 {
                s.stats.reconnects += 1;
            }
            s.stats.canbus_up = true;
            s.stats.twists_sent += 1;
            s.stats.last_latency_ms = Some(latency.as_secs_f64() * 1e3);
        }
        Err(e) => {
            s.stats.canbus_up = false;
            s.stats.twists_failed += 1;
            s.stats.last_error = Some(e.to_string());
        }
    }
}

/// A stream the link follows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Topic {
    /// The filter's `/state`.
    State,
    /// The GPS service's `/pvt`.
    Pvt,
}

impl Topic {
    fn uri(self) -> super::proto::core::Uri {
        match self {
            Topic::State => uri::uri("/state", FILTER_STATE, CLIENT),
            Topic::Pvt => uri::uri("/pvt", GPS_FRAME, CLIENT),
        }
    }

    /// The payload type its messages carry.
    fn payload(self) -> uri::PayloadType {
        match self {
            Topic::State => FILTER_STATE,
            Topic::Pvt => GPS_FRAME,
        }
    }

    /// Keeps one message of this topic; one that does not decode, or whose event names
    /// another payload type (another service's stream of the same path: a message of one
    /// type may decode as another's, as garbage), is skipped, the latter said in the stats.
    fn keep(self, s: &mut Shared, reply: &SubscribeReply) {
        let named = reply.event.as_ref().and_then(|e| e.uri.as_ref()).and_then(uri::payload_name);
        if let Some(name) = named.filter(|n| *n != self.payload().name) {
            let path = reply.event.as_ref().and_then(|e| e.uri.as_ref()).map(|u| u.path.as_str());
            s.stats.last_error = Some(printable(
                &format!(
                    "{} carries {name}, not {}",
                    path.unwrap_or_default(),
                    self.payload().name
                ),
                300,
            ));
            return;
        }
        let payload = reply.payload.as_slice();
        let received = Instant::now();
        match self {
            Topic::State => {
                let Ok(state) = FilterState::decode(payload) else { return };
                if s.estimates.len() == RECENT_ESTIMATES {
                    s.estimates.pop_front();
                }
                s.estimates.push_back(Estimate { state, received });
                s.stats.states_received += 1;
            }
            Topic::Pvt => {
                let Ok(frame) = GpsFrame::decode(payload) else { return };
                if s.fixes.len() == PENDING_FIXES {
                    s.fixes.pop_front();
                }
                s.fixes.push_back(Fix { frame, received });
                s.stats.fixes_received += 1;
            }
        }
    }

    fn set_up(self, s: &mut Shared, up: bool) {
        match self {
            Topic::State => s.stats.filter_up = up,
            Topic::Pvt => s.stats.gps_up = up,
        }
    }
}

/// Subscribes to `topic` and keeps what comes, resubscribing with backoff whenever the
/// stream or the connection ends.
async fn follow(endpoint: String, topic: Topic, shared: Arc<Mutex<Shared>>) {
    let mut backoff = BACKOFF.0;
    let mut connected_before = false;
    loop {
        let stream = match connect(&endpoint, BACKOFF.1).await {
            Ok(mut client) => {
                let request = SubscribeRequest { uri: Some(topic.uri()), every_n: 1 };
                client.subscribe(request).await.map(|r| r.into_inner())
            }
            Err(e) => Err(tonic::Status::unavailable(e.to_string())),
        };
        match stream {
            Ok(mut stream) => {
                if let Ok(mut s) = shared.lock() {
                    if connected_before {
                        s.stats.reconnects += 1;
                    }
                    topic.set_up(&mut s, true);
                }
                connected_before = true;
                backoff = BACKOFF.0;
                loop {
                    match stream.message().await {
                        Ok(Some(reply)) => {
                            if let Ok(mut s) = shared.lock() {
                                topic.keep(&mut s, &reply);
                            }
                        }
                        Ok(None) => break,
                        Err(status) => {
                            if let Ok(mut s) = shared.lock() {
                                s.stats.last_error = Some(printable(status.message(), 200));
                            }
                            break;
                        }
                    }
                }
            }
            Err(status) => {
                if let Ok(mut s) = shared.lock() {
                    s.stats.last_error = Some(printable(status.message(), 300));
                }
            }
        }
        if let Ok(mut s) = shared.lock() {
            topic.set_up(&mut s, false);
        }
        tokio::time::sleep(backoff).await;
        backoff = (backoff * 2).min(BACKOFF.1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::amiga::proto::core::Event;

    fn reply(payload_type: uri::PayloadType, payload: Vec<u8>) -> SubscribeReply {
        let event = Event { uri: Some(uri::uri("/state", payload_type, "x")), ..Event::default() };
        SubscribeReply { event: Some(event), payload }
    }

    #[test]
    fn a_state_stream_of_another_message_type_is_not_taken_for_the_filters() {
        let mut s = Shared::default();
        // An empty payload decodes as any message: only the type the event names tells.
        Topic::State.keep(&mut s, &reply(TWIST, Vec::new()));
        assert!(s.estimates.is_empty());
        let why = s.stats.last_error.clone().expect("said");
        assert_eq!(
            why,
            "/state carries farm_ng.canbus.proto.Twist2d, not farm_ng.filter.proto.FilterState"
        );
        Topic::State.keep(&mut s, &reply(FILTER_STATE, Vec::new()));
        assert_eq!((s.estimates.len(), s.stats.states_received), (1, 1));
        // An event that names no type is decoded as the topic's, as the SDK would.
        let mut unnamed = reply(FILTER_STATE, Vec::new());
        unnamed.event = None;
        Topic::State.keep(&mut s, &unnamed);
        assert_eq!(s.estimates.len(), 2);
    }

    #[test]
    fn a_robots_error_text_is_kept_without_its_terminal_escapes() {
        let e = std::io::Error::other("\u{1b}[31mE-STOP\u{1b}[0m pressed\u{7}");
        assert_eq!(causes(&e), "E-STOP pressed\\u{7}");
    }
}
