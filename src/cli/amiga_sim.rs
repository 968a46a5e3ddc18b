//! `furrow amiga-sim`: farm-ng's services over a simulated Amiga, to rehearse `furrow run
//! --vehicle` without a robot. The canbus service takes `/twist` requests and the filter
//! service streams `/state`, as on the robot's brain ([`crate::amiga::fake::FakeAmiga`],
//! the one fake the tests drive too), with `furrow sim`'s vehicle model behind them, in a
//! world frame offset from the field's as a real filter's is, the robot standing at the
//! mission's start. Faults on demand come as lines on standard input.

use std::io::BufRead;
use std::net::{IpAddr, SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use nalgebra::{Isometry2, Vector2};
use rand::{Rng, SeedableRng};

use super::CliError;
use super::common::{check_file, say};
use crate::amiga::fake::{FakeAmiga, FakeOptions, FilterHealth};
use crate::control::Limits;
use crate::field::{self, Field};
use crate::planner::{Heading, LanePose};
use crate::robot::{FieldPose, Robot};
use crate::sim::{Noise, SimVehicle};

/// The arguments of `furrow amiga-sim`.
#[derive(clap::Args, Debug)]
pub struct AmigaSimArgs {
    /// A mission file: the robot stands at its start on its field, with its robot's limits.
    #[arg(required_unless_present = "field", conflicts_with_all = ["field", "start"])]
    mission: Option<PathBuf>,
    /// A field (a YAML file, a name in ./fields/ or a built-in field), with --start: the
    /// robot is the Amiga profile a mission starts from.
    #[arg(long, requires = "start")]
    field: Option<String>,
    /// Where the robot stands on --field, e.g. "lane=1,y=0,heading=up".
    #[arg(long, requires = "field")]
    start: Option<LanePose>,
    /// The address the services listen on.
    #[arg(long, default_value = "127.0.0.1")]
    host: IpAddr,
    /// The canbus service's port (/twist); 0 for any free one.
    #[arg(long, default_value_t = 6001)]
    canbus_port: u16,
    /// The filter service's port (/state); 0 for any free one.
    #[arg(long, default_value_t = 20001)]
    filter_port: u16,
    /// Seed of the vehicle's noise and of the world frame's offset.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The filter's world frame from the field's: "x,y,deg", the field's origin in the world
    /// and the turn between them (default: drawn from the seed, as an unknown one is).
    #[arg(long, value_parser = parse_offset, allow_hyphen_values = true)]
    world_offset: Option<(f64, f64, f64)>,
}

/// How long the robot goes on with a twist before it stops, as the README says the real
/// one is assumed to ([`FakeOptions::command_timeout`]).
const COMMAND_TIMEOUT: Duration = Duration::from_millis(500);

fn parse_offset(text: &str) -> Result<(f64, f64, f64), String> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{text}` is not x,y,deg (three numbers, e.g. -41,7.5,115)"))?;
    match parts[..] {
        [x, y, deg] if [x, y, deg].iter().all(|v| v.is_finite() && v.abs() <= 1e7) => {
            Ok((x, y, deg))
        }
        _ => Err(format!("`{text}` is not x,y,deg (three finite numbers, e.g. -41,7.5,115)")),
    }
}

/// `furrow amiga-sim`: serves until the input ends or the process is stopped.
pub fn amiga_sim(args: AmigaSimArgs) -> Result<(), CliError> {
    let (field, robot, start) = placed(&args)?;
    let (x_m, y_m, deg) = args.world_offset.unwrap_or_else(|| drawn_offset(args.seed));
    let world_from_field = Isometry2::new(Vector2::new(x_m, y_m), deg.to_radians());
    let in_field = FieldPose {
        x_m: field.lane_x_m(start.lane),
        y_m: start.y_m,
        yaw_rad: crate::control::pid::facing_yaw(start.heading == Heading::Up),
    };
    let in_world = world_from_field
        * Isometry2::new(Vector2::new(in_field.x_m, in_field.y_m), in_field.yaw_rad);
    let pose_in_world = FieldPose {
        x_m: in_world.translation.x,
        y_m: in_world.translation.y,
        yaw_rad: in_world.rotation.angle(),
    };
    let vehicle = SimVehicle::new(pose_in_world, Limits::of(&robot), Noise::default(), args.seed);
    let canbus = free(args.host, args.canbus_port, "--canbus-port")?;
    let filter = free(args.host, args.filter_port, "--filter-port")?;
    let options = FakeOptions { command_timeout: COMMAND_TIMEOUT, ..FakeOptions::default() };
    let mut fake = FakeAmiga::start_split(canbus, filter, vehicle, options).map_err(|e| {
        CliError::Run(format!("the simulated Amiga's services could not start: {e}"))
    })?;
    say(&format!(
        "amiga-sim: canbus service (/twist) at {}, filter service (/state) at {}",
        fake.endpoint(),
        fake.filter_endpoint()
    ));
    say(&format!(
        "amiga-sim: the robot stands at lane {}, {} m facing {} on {} (world x {:.2} m, y {:.2} m, yaw {:.1} deg); it stops {} ms after the last twist",
        start.lane,
        start.y_m,
        if start.heading == Heading::Up { "up" } else { "down" },
        field.name(),
        pose_in_world.x_m,
        pose_in_world.y_m,
        pose_in_world.yaw_rad.to_degrees(),
        COMMAND_TIMEOUT.as_millis()
    ));
    say(
        "amiga-sim: faults as lines on standard input: diverge S, sigma M, stall S, die, revive, status; the input's end stops it",
    );
    // The input on a thread of its own, so that timed faults end on time without a line.
    let (lines, input) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("furrow-amiga-sim-input".into())
        .spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let Ok(line) = line else { break };
                if lines.send(line).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| CliError::Run(format!("the input could not be read: {e}")))?;
    let mut timed = Timed::default();
    loop {
        let line = match input.recv_timeout(Duration::from_millis(100)) {
            Ok(line) => line,
            Err(RecvTimeoutError::Timeout) => {
                timed.expire(&fake);
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => break,
        };
        timed.expire(&fake);
        match fault(&line) {
            Ok(Some(f)) => {
                say(&format!("amiga-sim: {}", apply(&mut fake, f, &mut timed, &world_from_field)));
            }
            Ok(None) => {}
            Err(why) => say(&format!("amiga-sim: {why}")),
        }
    }
    Ok(())
}

/// The robot's true pose in the field and the twists it took.
fn status(fake: &FakeAmiga, world_from_field: &Isometry2<f64>) -> String {
    let (Some(p), Some((twist, n))) = (fake.true_pose(), fake.last_twist()) else {
        return "the robot cannot be read".into();
    };
    let in_field =
        world_from_field.inverse() * Isometry2::new(Vector2::new(p.x_m, p.y_m), p.yaw_rad);
    format!(
        "true pose in the field x {:.3} m, y {:.3} m, yaw {:.2} deg; {n} twists, the last {:.2} m/s, {:.3} rad/s",
        in_field.translation.x,
        in_field.translation.y,
        in_field.rotation.angle().to_degrees(),
        twist.linear_velocity_x,
        twist.angular_velocity
    )
}

/// The field, the robot and where it stands, from the mission or from --field and --start,
/// refused as `furrow check` or `furrow plan` would refuse them.
fn placed(args: &AmigaSimArgs) -> Result<(Field, Robot, LanePose), CliError> {
    if let Some(path) = &args.mission {
        let (_, mission) = check_file(path)?;
        return Ok((mission.field, mission.robot, mission.start));
    }
    let (Some(spec), Some(start)) = (&args.field, args.start) else {
        return Err(CliError::Usage("give a mission, or --field and --start".into()));
    };
    let field = field::resolve(spec)?;
    crate::planner::check_pose(&field, start, "start")
        .map_err(|e| CliError::Input(miette::miette!("--start: {e}")))?;
    Ok((field, super::common::ROBOT_WITHOUT_MISSION, start))
}

/// A world frame as a filter that started somewhere else has one: the field's origin within
/// 100 m of the world's, turned any way.
fn drawn_offset(seed: u64) -> (f64, f64, f64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0ff5e7);
    (
        rng.random_range(-100.0..100.0),
        rng.random_range(-100.0..100.0),
        rng.random_range(-180.0..180.0),
    )
}

/// `host:port`, checked free (port 0: any free one), or refused naming the port and who may
/// hold it.
fn free(host: IpAddr, port: u16, option: &str) -> Result<SocketAddr, CliError> {
    let addr = SocketAddr::new(host, port);
    match TcpListener::bind(addr) {
        Ok(_) => Ok(addr),
        Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => Err(CliError::Run(format!(
            "port {port} on {host} is in use: another amiga-sim, or a real Amiga's service on this machine (`ss -ltnp 'sport = :{port}'` names it); stop it, or choose another with {option}"
        ))),
        Err(e) => Err(CliError::Run(format!(
            "{addr} cannot be listened on: {e} (choose another with --host or {option})"
        ))),
    }
}

/// The input lines it takes.
const FAULTS: &str =
    "diverge S, sigma M, stall S, link S, push M, slip P, estop, clear, die, revive or status";

/// A fault asked for on the input.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// The filter not converged for this many seconds.
    Diverge(f64),
    /// The position sigma raised to this many metres (0.02: healthy again).
    Sigma(f64),
    /// No `/state` for this many seconds.
    Stall(f64),
    /// Twists unanswered, and undone, for this many seconds.
    Link(f64),
    /// The robot shoved this many metres to its left (negative: right).
    Push(f64),
    /// The wheels' slip from now on (0.02: as the simulator's).
    Slip(f64),
    /// The e-stop down: twists answered, the robot held at rest until `clear`.
    Estop,
    /// The e-stop released.
    Clear,
    /// The services exit (the robot stops, as without twists) until `revive`.
    Die,
    /// The services come back on the same ports, the robot where it stands.
    Revive,
    /// The robot's true pose and what it takes.
    Status,
}

/// The fault a line asks for (`None`: an empty line), or why it is not one.
fn fault(line: &str) -> Result<Option<Fault>, String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let number = |w: Option<&&str>, what: &str| {
        w.and_then(|w| w.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v >= 0.0 && *v <= 1e6)
            .ok_or_else(|| {
                format!(
                    "`{}` needs {what} (a number from 0 to 1000000)",
                    line.trim().escape_debug()
                )
            })
    };
    Ok(Some(match words.first().copied() {
        None => return Ok(None),
        Some("diverge") => Fault::Diverge(number(words.get(1), "seconds")?),
        Some("sigma") => Fault::Sigma(number(words.get(1), "metres")?),
        Some("stall") => Fault::Stall(number(words.get(1), "seconds")?),
        Some("link") => Fault::Link(number(words.get(1), "seconds")?),
        Some("push") => {
            let metres = words.get(1).and_then(|w| w.parse::<f64>().ok());
            Fault::Push(metres.filter(|m| m.is_finite() && m.abs() <= 10.0).ok_or_else(|| {
                format!(
                    "`{}` needs metres to the left (negative: right), at most 10",
                    line.trim().escape_debug()
                )
            })?)
        }
        Some("slip") => {
            let slip = number(words.get(1), "a share of the speed")?;
            if slip > 1.0 {
                return Err(format!("`{}`: a slip is a share, 0 to 1", line.trim().escape_debug()));
            }
            Fault::Slip(slip)
        }
        Some("estop") => Fault::Estop,
        Some("clear") => Fault::Clear,
        Some("die") => Fault::Die,
        Some("revive") => Fault::Revive,
        Some("status") => Fault::Status,
        Some(_) => {
            return Err(format!("`{}` is not a fault: {FAULTS}", line.trim().escape_debug()));
        }
    }))
}

/// The faults that end by themselves, and when.
#[derive(Debug, Default)]
struct Timed {
    converged_at: Option<Instant>,
    streaming_at: Option<Instant>,
    sigma_m: f64,
}

impl Timed {
    /// Ends the faults whose time is up.
    fn expire(&mut self, fake: &FakeAmiga) {
        let now = Instant::now();
        if self.converged_at.is_some_and(|at| at <= now) {
            self.converged_at = None;
            fake.set_health(self.health());
        }
        if self.streaming_at.is_some_and(|at| at <= now) {
            self.streaming_at = None;
            fake.set_streaming(true);
        }
    }

    fn health(&self) -> FilterHealth {
        let healthy = FilterHealth::default();
        FilterHealth {
            converged: self.converged_at.is_none(),
            sigma_m: if self.sigma_m > 0.0 { self.sigma_m } else { healthy.sigma_m },
        }
    }
}

/// Carries out `fault`; what it did, in words.
fn apply(
    fake: &mut FakeAmiga,
    fault: Fault,
    timed: &mut Timed,
    world_from_field: &Isometry2<f64>,
) -> String {
    let until = |s: f64| Instant::now() + Duration::from_secs_f64(s);
    match fault {
        Fault::Diverge(s) => {
            timed.converged_at = Some(until(s));
            fake.set_health(timed.health());
            format!("the filter is not converged for {s} s")
        }
        Fault::Sigma(m) => {
            timed.sigma_m = m;
            fake.set_health(timed.health());
            format!("the filter's position sigma is {m} m")
        }
        Fault::Stall(s) => {
            timed.streaming_at = Some(until(s));
            fake.set_streaming(false);
            format!("no /state for {s} s")
        }
        Fault::Link(s) => {
            fake.silence(Duration::from_secs_f64(s));
            format!("twists go unanswered for {s} s")
        }
        Fault::Push(m) => {
            fake.shove(m);
            format!(
                "the robot was shoved {} m to its {}",
                m.abs(),
                if m < 0.0 { "right" } else { "left" }
            )
        }
        Fault::Slip(p) => {
            fake.set_slip(p);
            format!("the wheels slip by {p} of their speed")
        }
        Fault::Estop => {
            fake.set_estop(true);
            "the e-stop is down: twists are answered, the robot stays at rest until `clear`".into()
        }
        Fault::Clear => {
            fake.set_estop(false);
            "the e-stop is released".into()
        }
        Fault::Die => {
            fake.kill();
            "the services exited; `revive` brings them back with the robot where it stands".into()
        }
        Fault::Revive => match fake.restart() {
            Ok(()) => "the services are back on the same ports".into(),
            Err(e) => format!("the services could not come back: {e}"),
        },
        Fault::Status => status(fake, world_from_field),
    }
}
