//! A fake Amiga on loopback for tests: one EventService serving the canbus service's `/twist`
//! requests and the filter service's `/state` stream, with a [`SimVehicle`] driven by the
//! newest twist in wall-clock time behind it. Like the robot it imitates, it stops when
//! commands stop arriving (after [`FakeOptions::command_timeout`]), and it can delay its
//! answers, fail its filter (not converged, large uncertainty) or go away and come back.
//! With a [`FakeGps`] it also serves the GPS service's `/pvt`: fixes of its antenna on a
//! geo-referenced field whose frame is not the filter's world frame.
//!
//! [`FakeAmiga::start_split`] serves the canbus and the filter as two services on two ports,
//! each as farm-ng-core's `EventService` behaves: `listUris` names the service
//! (`service_name=`), a subscription to a path it does not publish stays open and silent, and
//! a service without a request handler answers a request with an empty reply, doing nothing.

use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use prost::Message;
use tokio::sync::{broadcast, oneshot};
use tokio_stream::wrappers::{BroadcastStream, TcpListenerStream};
use tokio_stream::{Stream, StreamExt};
use tonic::{Request, Response, Status};

use nalgebra::{Isometry2, Vector2};

use super::proto::amiga::Twist2d;
use super::proto::core::event_service_server::{EventService, EventServiceServer};
use super::proto::core::{
    Event, ListUrisReply, ListUrisRequest, RequestReplyReply, RequestReplyRequest, SubscribeReply,
    SubscribeRequest,
};
use super::uri::{self, FILTER_STATE, GPS_FRAME, TWIST};
use crate::control::Command;
use crate::field::GeoReference;
use crate::robot::FieldPose;
use crate::sim::BodyVelocity;
use crate::sim::{SimVehicle, Vehicle};

mod publish;
use publish::{publish_fixes, state_reply};

/// How the fake behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FakeOptions {
    /// The simulation's step and the state stream's period.
    pub period: Duration,
    /// A twist older than this is no command: the robot stops.
    pub command_timeout: Duration,
    /// Added before every answer to a twist.
    pub latency: Duration,
    /// The canbus refuses every twist with this message (`None`: it takes them).
    pub refuse_with: Option<&'static str>,
}

impl Default for FakeOptions {
    fn default() -> Self {
        FakeOptions {
            period: Duration::from_millis(20),
            command_timeout: Duration::from_millis(500),
            latency: Duration::ZERO,
            refuse_with: None,
        }
    }
}

/// The fake's GPS: `field_from_world` ties the filter's world frame to the field of
/// `reference`; a fix of the antenna (`antenna_in_robot`, x forward, y left) comes every
/// `period` with `sigma_m` of noise, reported as its accuracy; `offset_m` is added to every
/// fix's field position from now on (a GPS that jumped).
#[derive(Debug, Clone, PartialEq)]
pub struct FakeGps {
    pub reference: GeoReference,
    pub field_from_world: Isometry2<f64>,
    pub antenna_in_robot: Vector2<f64>,
    pub period: Duration,
    pub sigma_m: f64,
    pub offset_m: Vector2<f64>,
}

/// What the filter reports, set by a test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterHealth {
    pub converged: bool,
    /// Standard deviation of the position, in x and y.
    pub sigma_m: f64,
}

/// What is wrong with the filter's pose, set by a test: the faults its health flags do not
/// show.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum EstimateFault {
    #[default]
    None,
    /// Every pose shifted by this much in the world frame from now on (a filter that jumped).
    Shift { dx_m: f64, dy_m: f64 },
    /// The pose of the moment repeated from now on, with fresh messages (a frozen filter).
    Freeze,
    /// The velocity reported as this forward speed whatever the robot does.
    Velocity { forward_mps: f64 },
}

impl Default for FilterHealth {
    fn default() -> Self {
        FilterHealth { converged: true, sigma_m: 0.02 }
    }
}

#[derive(Debug)]
struct Robot {
    vehicle: SimVehicle,
    twist: Twist2d,
    twist_at: Option<Instant>,
    twists: u64,
    health: FilterHealth,
    fault: EstimateFault,
    /// The pose a frozen filter repeats.
    frozen: Option<FieldPose>,
    /// Whether the filter publishes its state.
    streaming: bool,
    gps: Option<FakeGps>,
    /// The e-stop is down: twists are answered but the motors do nothing.
    estop: bool,
    /// Twists go unanswered (and undone) until then: a lost link.
    silent_until: Option<Instant>,
}

/// Which of the robot's services one port serves.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Roles {
    canbus: bool,
    filter: bool,
}

/// A running fake Amiga.
#[derive(Debug)]
pub struct FakeAmiga {
    runtime: Option<tokio::runtime::Runtime>,
    /// Where it listens, and what each port serves.
    listens: Vec<(SocketAddr, Roles)>,
    robot: Arc<Mutex<Robot>>,
    options: FakeOptions,
    shutdown: Vec<oneshot::Sender<()>>,
    /// Set to stop the GPS's thread.
    gps_stop: Arc<AtomicBool>,
}

impl FakeAmiga {
    /// Starts a fake with `vehicle` behind it on `addr` (`127.0.0.1:0` for any free port).
    pub fn start(
        addr: SocketAddr,
        vehicle: SimVehicle,
        options: FakeOptions,
    ) -> std::io::Result<FakeAmiga> {
        FakeAmiga::start_with(addr, vehicle, options, None)
    }

    /// [`FakeAmiga::start`] with a GPS (`None`: without).
    pub fn start_with(
        addr: SocketAddr,
        vehicle: SimVehicle,
        options: FakeOptions,
        gps: Option<FakeGps>,
    ) -> std::io::Result<FakeAmiga> {
        let both = Roles { canbus: true, filter: true };
        FakeAmiga::serving(vec![(addr, both)], vehicle, options, gps)
    }

    /// The canbus service on `canbus`, the filter on `filter`, as on the robot's brain.
    pub fn start_split(
        canbus: SocketAddr,
        filter: SocketAddr,
        vehicle: SimVehicle,
        options: FakeOptions,
    ) -> std::io::Result<FakeAmiga> {
        let listens = vec![
            (canbus, Roles { canbus: true, filter: false }),
            (filter, Roles { canbus: false, filter: true }),
        ];
        FakeAmiga::serving(listens, vehicle, options, None)
    }

    fn serving(
        listens: Vec<(SocketAddr, Roles)>,
        vehicle: SimVehicle,
        options: FakeOptions,
        gps: Option<FakeGps>,
    ) -> std::io::Result<FakeAmiga> {
        let robot = Robot {
            vehicle,
            twist: Twist2d::default(),
            twist_at: None,
            twists: 0,
            health: FilterHealth::default(),
            fault: EstimateFault::None,
            frozen: None,
            streaming: true,
            gps,
            estop: false,
            silent_until: None,
        };
        let mut fake = FakeAmiga {
            runtime: None,
            listens,
            robot: Arc::new(Mutex::new(robot)),
            options,
            shutdown: Vec::new(),
            gps_stop: Arc::new(AtomicBool::new(false)),
        };
        fake.serve()?;
        Ok(fake)
    }

    /// Where it listens: both services on one address ([`FakeAmiga::start`]), or the canbus
    /// service's ([`FakeAmiga::start_split`]).
    pub fn endpoint(&self) -> String {
        self.listens.first().map(|(a, _)| format!("http://{a}")).unwrap_or_default()
    }

    /// Where the filter service listens.
    pub fn filter_endpoint(&self) -> String {
        let filter = self.listens.iter().find(|(_, r)| r.filter);
        filter.map(|(a, _)| format!("http://{a}")).unwrap_or_default()
    }

    /// The robot's true pose now.
    pub fn true_pose(&self) -> Option<FieldPose> {
        self.robot.lock().ok().map(|r| r.vehicle.true_pose())
    }

    /// The newest twist it took, and how many it took.
    pub fn last_twist(&self) -> Option<(Twist2d, u64)> {
        self.robot.lock().ok().map(|r| (r.twist, r.twists))
    }

    /// What the filter reports from now on.
    pub fn set_health(&self, health: FilterHealth) {
        if let Ok(mut r) = self.robot.lock() {
            r.health = health;
        }
    }

    /// What is wrong with the filter's pose from now on.
    pub fn set_estimate_fault(&self, fault: EstimateFault) {
        if let Ok(mut r) = self.robot.lock() {
            r.fault = fault;
            r.frozen = None;
        }
    }

    /// Adds `offset_m` to every GPS fix's field position from now on.
    pub fn set_gps_offset(&self, offset_m: Vector2<f64>) {
        if let Ok(mut r) = self.robot.lock()
            && let Some(gps) = &mut r.gps
        {
            gps.offset_m = offset_m;
        }
    }

    /// Whether the filter publishes its state from now on (off: every estimate goes stale).
    pub fn set_streaming(&self, on: bool) {
        if let Ok(mut r) = self.robot.lock() {
            r.streaming = on;
        }
    }

    /// Whether the e-stop is down from now on: while it is, twists are answered and the
    /// robot stays at rest, as the dashboard's e-stop holds it.
    pub fn set_estop(&self, down: bool) {
        self.with_robot(|r| r.estop = down);
    }

    /// Leaves every twist unanswered, and undone, for `silence` from now.
    pub fn silence(&self, silence: Duration) {
        self.with_robot(|r| r.silent_until = Some(Instant::now() + silence));
    }

    /// Shoves the robot `left_m` to its left (negative: right).
    pub fn shove(&self, left_m: f64) {
        self.with_robot(|r| r.vehicle.shove(left_m));
    }

    /// The wheels' slip from now on ([`crate::sim::Noise::slip`]).
    pub fn set_slip(&self, slip: f64) {
        self.with_robot(|r| r.vehicle.set_slip(slip));
    }

    fn with_robot(&self, change: impl FnOnce(&mut Robot)) {
        if let Ok(mut r) = self.robot.lock() {
            change(&mut r);
        }
    }

    /// Goes away (the robot stops, as without commands) until [`FakeAmiga::restart`].
    pub fn kill(&mut self) {
        for stop in self.shutdown.drain(..) {
            let _ = stop.send(());
        }
        self.gps_stop.store(true, Ordering::Relaxed);
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_timeout(Duration::from_millis(200));
        }
        if let Ok(mut r) = self.robot.lock() {
            r.twist = Twist2d::default();
            r.twist_at = None;
        }
    }

    /// Comes back on the same address.
    pub fn restart(&mut self) -> std::io::Result<()> {
        self.kill();
        self.serve()
    }

    fn serve(&mut self) -> std::io::Result<()> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("furrow-fake-amiga")
            .enable_all()
            .build()?;
        let (states, _) = broadcast::channel(64);
        let (fixes, _) = broadcast::channel(64);
        for (addr, roles) in &mut self.listens {
            let listener = runtime.block_on(tokio::net::TcpListener::bind(*addr))?;
            *addr = listener.local_addr()?;
            let service = Service {
                robot: self.robot.clone(),
                states: states.clone(),
                fixes: fixes.clone(),
                options: self.options,
                roles: *roles,
            };
            let (stop, stopped) = oneshot::channel::<()>();
            runtime.spawn(async move {
                let _ = tonic::transport::Server::builder()
                    .add_service(EventServiceServer::new(service))
                    .serve_with_incoming_shutdown(TcpListenerStream::new(listener), async {
                        let _ = stopped.await;
                    })
                    .await;
            });
            self.shutdown.push(stop);
        }
        if self.robot.lock().is_ok_and(|r| r.gps.is_some()) {
            self.gps_stop = Arc::new(AtomicBool::new(false));
            let (robot, stop) = (self.robot.clone(), self.gps_stop.clone());
            std::thread::Builder::new()
                .name("furrow-fake-gps".into())
                .spawn(move || publish_fixes(&robot, &fixes, &stop))?;
        }
        let (robot, options) = (self.robot.clone(), self.options);
        runtime.spawn(async move { simulate(robot, states, options).await });
        self.runtime = Some(runtime);
        Ok(())
    }
}

impl Drop for FakeAmiga {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Steps the robot every period with the newest twist (none, once it is too old) and
/// publishes the filter's state.
async fn simulate(
    robot: Arc<Mutex<Robot>>,
    states: broadcast::Sender<SubscribeReply>,
    options: FakeOptions,
) {
    let mut tick = tokio::time::interval(options.period);
    let mut sequence = 0;
    loop {
        tick.tick().await;
        let reply = {
            let Ok(mut r) = robot.lock() else { return };
            let fresh =
                r.twist_at.is_some_and(|at| at.elapsed() <= options.command_timeout) && !r.estop;
            let command = if fresh {
                Command {
                    speed_mps: f64::from(r.twist.linear_velocity_x),
                    yaw_rate_rps: f64::from(r.twist.angular_velocity),
                }
            } else {
                Command::default()
            };
            r.vehicle.send(command);
            r.vehicle.advance(options.period.as_secs_f64());
            let mut pose = r.vehicle.estimate();
            let applied = r.vehicle.applied();
            let mut velocity =
                BodyVelocity { forward_mps: applied.speed_mps, yaw_rate_rps: applied.yaw_rate_rps };
            match r.fault {
                EstimateFault::None => {}
                EstimateFault::Shift { dx_m, dy_m } => {
                    pose.x_m += dx_m;
                    pose.y_m += dy_m;
                }
                EstimateFault::Freeze => {
                    pose = *r.frozen.get_or_insert(pose);
                    velocity = BodyVelocity::default();
                }
                EstimateFault::Velocity { forward_mps } => velocity.forward_mps = forward_mps,
            }
            r.streaming.then(|| state_reply(pose, velocity, r.health, sequence))
        };
        sequence += 1;
        // Nobody subscribed is no error.
        if let Some(reply) = reply {
            let _ = states.send(reply);
        }
    }
}

struct Service {
    robot: Arc<Mutex<Robot>>,
    states: broadcast::Sender<SubscribeReply>,
    fixes: broadcast::Sender<SubscribeReply>,
    options: FakeOptions,
    roles: Roles,
}

type States = Pin<Box<dyn Stream<Item = Result<SubscribeReply, Status>> + Send>>;

#[tonic::async_trait]
impl EventService for Service {
    async fn list_uris(
        &self,
        _: Request<ListUrisRequest>,
    ) -> Result<Response<ListUrisReply>, Status> {
        // What each of its services serves, named as farm-ng's services name themselves.
        let gps = self.roles.filter && self.robot.lock().is_ok_and(|r| r.gps.is_some());
        let uris = [
            self.roles.canbus.then(|| uri::uri("/twist", TWIST, "canbus")),
            self.roles.filter.then(|| uri::uri("/state", FILTER_STATE, "filter")),
            gps.then(|| uri::uri("/pvt", GPS_FRAME, "gps")),
        ];
        Ok(Response::new(ListUrisReply { uris: uris.into_iter().flatten().collect() }))
    }

    type subscribeStream = States;

    async fn subscribe(
        &self,
        request: Request<SubscribeRequest>,
    ) -> Result<Response<States>, Status> {
        let path = request.into_inner().uri.map(|u| u.path).unwrap_or_default();
        let gps = self.robot.lock().is_ok_and(|r| r.gps.is_some());
        let topic = match path.as_str() {
            "/state" if self.roles.filter => &self.states,
            "/pvt" if gps && self.roles.filter => &self.fixes,
            // A path it does not publish: open and silent, as an EventService keeps it for
            // when the path is published.
            _ => {
                return Ok(Response::new(Box::pin(tokio_stream::pending::<
                    Result<SubscribeReply, Status>,
                >())));
            }
        };
        // A subscriber too slow for the stream misses states, as on the robot.
        let stream = BroadcastStream::new(topic.subscribe()).filter_map(|r| r.ok().map(Ok));
        Ok(Response::new(Box::pin(stream)))
    }

    async fn request_reply(
        &self,
        request: Request<RequestReplyRequest>,
    ) -> Result<Response<RequestReplyReply>, Status> {
        let request = request.into_inner();
        let Some(event) = request.event else {
            return Err(Status::invalid_argument("a request without its event"));
        };
        let uri = event.uri.clone().unwrap_or_default();
        if !self.roles.canbus {
            // farm-ng-core's EventService without a request handler: an empty reply, from
            // this service, and nothing done.
            let reply_uri = super::proto::core::Uri {
                path: format!("/reply/request{}", uri.path),
                query:
                    "type=google.protobuf.Empty&pb=google/protobuf/empty.proto&service_name=filter"
                        .to_string(),
                ..uri
            };
            let event = Event { uri: Some(reply_uri), payload_length: 0, ..event };
            return Ok(Response::new(RequestReplyReply {
                event: Some(event),
                payload: Vec::new(),
            }));
        }
        if let Some(message) = self.options.refuse_with {
            return Err(Status::unavailable(message));
        }
        if uri.path != "/twist" || uri::payload_name(&uri) != Some(TWIST.name) {
            return Err(Status::not_found(format!("no request {} of {}", uri.path, uri.query)));
        }
        let Ok(twist) = Twist2d::decode(request.payload.as_slice()) else {
            // A malformed command stops the robot, as no command does, and is answered so.
            if let Ok(mut r) = self.robot.lock() {
                r.twist = Twist2d::default();
            }
            return Err(Status::invalid_argument("not a Twist2d: the robot is stopped"));
        };
        let silent_until = self.robot.lock().ok().and_then(|r| r.silent_until);
        if let Some(until) = silent_until.filter(|&u| u > Instant::now()) {
            tokio::time::sleep_until(until.into()).await;
            return Err(Status::unavailable("the link was lost"));
        }
        if !self.options.latency.is_zero() {
            tokio::time::sleep(self.options.latency).await;
        }
        if let Ok(mut r) = self.robot.lock() {
            r.twist = twist;
            r.twist_at = Some(Instant::now());
            r.twists += 1;
        }
        // The canbus service answers with an empty message (`google.protobuf.Empty`, no
        // bytes) on `/reply/request/twist`.
        let reply_uri = super::proto::core::Uri {
            path: "/reply/request/twist".to_string(),
            query: "type=google.protobuf.Empty&pb=google/protobuf/empty.proto&service_name=canbus"
                .to_string(),
            ..uri
        };
        let event = Event { uri: Some(reply_uri), payload_length: 0, ..event };
        Ok(Response::new(RequestReplyReply { event: Some(event), payload: Vec::new() }))
    }
}
