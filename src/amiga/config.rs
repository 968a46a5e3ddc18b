//! A robot file (`robots/NAME.yaml`): where an Amiga's services listen, how good its
//! localisation must be to move, and what takes a sample. It names the machine, not the
//! mission: the same mission file runs on the simulator (no robot file) and on any robot.
//!
//! ```yaml
//! name: amiga-north
//! amiga:
//!   host: localhost        # furrow runs on the brain: its services are local
//!   canbus_port: 6001
//!   filter_port: 20001
//! localisation:            # optional: these are the defaults
//!   max_sigma_m: 0.05
//!   max_estimate_age_s: 0.3
//! sample:                  # optional: without it the robot stands for the dwell
//!   command: [arm/sample, --row, "{row}", --y, "{y_m}"]
//!   timeout_s: 60
//! gps:                     # optional: aligns a geo-referenced field from GPS fixes
//!   port: 50010
//!   antenna: { forward_m: 0.0, left_m: 0.0 }   # the antenna on the robot, as measured
//!   max_sigma_m: 0.03        # optional: these are the defaults
//!   max_start_offset_m: 0.3
//! timing:                  # optional: the robot's own timing, as `furrow calibrate --write`
//!   speed_mps: 0.93        # fits it; a run on this robot plans, estimates and drives with
//!   accel_mps2: 0.42       # these instead of the mission's, and says so (`timing.rs`)
//! ```

use std::net::{IpAddr, Ipv6Addr, SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use super::align::GpsSetup;
use super::link::Endpoints;
use super::sampler::Sampler;
use super::vehicle::Gate;
use crate::field::limits::{code_point, unprintable};
use crate::suggest::did_you_mean;

mod timing;
pub use timing::{RobotTiming, TIMING_KEYS, with_timing_section};

/// A robot file, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFile {
    /// The robot's name, shown in the UI and journaled.
    pub name: String,
    /// The brain's address, as written (`localhost`, `10.95.76.1`).
    pub host: String,
    pub endpoints: Endpoints,
    pub gate: Gate,
    /// The arm's action; `None`: the robot stands for the mission's dwell.
    pub sampler: Option<Sampler>,
    /// The GPS, for a geo-referenced field's alignment; `None`: the start-pose calibration.
    pub gps: Option<GpsConfig>,
    /// The robot's own timing settings (`timing:`), replacing the mission's; none: the
    /// mission's.
    pub timing: RobotTiming,
}

/// The robot file's `gps` section.
#[derive(Debug, Clone, PartialEq)]
pub struct GpsConfig {
    pub setup: GpsSetup,
    /// How far from the mission's start the GPS may find the robot before a new run.
    pub max_start_offset_m: f64,
}

/// Why a robot file cannot be used: the file, the place, and what to write instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotFileError {
    #[error("cannot read the robot file {path}: {message}")]
    Read { path: String, message: String },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: String,
    amiga: RawAmiga,
    #[serde(default)]
    localisation: Option<RawLocalisation>,
    #[serde(default)]
    sample: Option<RawSample>,
    #[serde(default)]
    gps: Option<RawGps>,
    #[serde(default)]
    timing: Option<timing::RawTiming>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGps {
    port: u16,
    antenna: RawAntenna,
    max_sigma_m: Option<f64>,
    max_start_offset_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAntenna {
    forward_m: f64,
    left_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAmiga {
    host: String,
    canbus_port: u16,
    filter_port: u16,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLocalisation {
    max_sigma_m: Option<f64>,
    max_estimate_age_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSample {
    command: Vec<String>,
    timeout_s: f64,
}

/// The largest robot file read: a robot file is a dozen lines.
const MAX_BYTES: u64 = 64 * 1024;

impl RobotFile {
    /// Reads and checks the robot file at `path`. A relative command (with a `/`, like
    /// `arm/sample`) is taken from the robot file's directory.
    pub fn load(path: &Path) -> Result<RobotFile, RobotFileError> {
        let shown = path.display().to_string();
        let read = |message: String| RobotFileError::Read { path: shown.clone(), message };
        let size = std::fs::metadata(path).map_err(|e| read(e.to_string()))?.len();
        if size > MAX_BYTES {
            return Err(read(format!("it is {size} bytes; a robot file is at most {MAX_BYTES}")));
        }
        let text = std::fs::read_to_string(path).map_err(|e| read(e.to_string()))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        RobotFile::parse(&text, &base)
            .map_err(|message| RobotFileError::Invalid { path: shown.clone(), message })
    }

    /// A robot file's text; `base` is the directory relative commands are taken from.
    pub fn parse(text: &str, base: &Path) -> Result<RobotFile, String> {
        let raw: Raw = serde_yaml::from_str(text).map_err(|e| with_suggestion(&e.to_string()))?;
        let name = raw.name.trim().to_string();
        if name.is_empty() || name.chars().count() > 100 {
            return Err("`name` must be 1 to 100 printable characters".into());
        }
        if let Some(c) = unprintable(&name) {
            return Err(format!(
                "`name` has the character {} (a control character or a bidirectional override, \
                 which would change what a terminal shows); write the name without it",
                code_point(c)
            ));
        }
        let host = raw.amiga.host.trim().to_string();
        let address = host_address(&host).map_err(|why| {
            format!(
                "amiga.host `{}` {why} (write `localhost` when furrow runs on the brain, or the \
                 brain's address, like 10.95.76.1)",
                host.escape_debug()
            )
        })?;
        // An address is kept bare (`::1`, not `[::1]`): it is resolved as it is.
        let host = address.map_or(host, |a| a.to_string());
        for (port, what) in
            [(raw.amiga.canbus_port, "canbus_port"), (raw.amiga.filter_port, "filter_port")]
        {
            if port == 0 {
                return Err(format!(
                    "amiga.{what} must be 1 to 65535 (the Amiga's canbus service is on 6001, its filter on 20001)"
                ));
            }
        }
        // An IPv6 address goes in brackets in a URL.
        let at = match address {
            Some(IpAddr::V6(v6)) => format!("[{v6}]"),
            _ => host.clone(),
        };
        let gps = raw.gps.as_ref().map(gps_config).transpose()?;
        let endpoints = Endpoints {
            canbus: format!("http://{at}:{}", raw.amiga.canbus_port),
            filter: format!("http://{at}:{}", raw.amiga.filter_port),
            gps: raw.gps.as_ref().map(|g| format!("http://{at}:{}", g.port)),
        };
        let mut gate = Gate::FIELD;
        if let Some(l) = raw.localisation {
            if let Some(sigma) = l.max_sigma_m {
                if !(sigma > 0.0 && sigma <= 1.0) {
                    return Err(format!(
                        "localisation.max_sigma_m is {sigma}; it must be more than 0 and at most 1 m (5 cm is the sample tolerance)"
                    ));
                }
                gate.max_sigma_m = sigma;
            }
            if let Some(age) = l.max_estimate_age_s {
                if !(0.05..=2.0).contains(&age) {
                    return Err(format!(
                        "localisation.max_estimate_age_s is {age}; it must be 0.05 to 2 s (the filter streams at 20 Hz or more)"
                    ));
                }
                gate.max_estimate_age = Duration::from_secs_f64(age);
            }
        }
        let sampler = match raw.sample {
            None => None,
            Some(s) => {
                if !(s.timeout_s >= 0.1 && s.timeout_s <= 3600.0) {
                    return Err(format!(
                        "sample.timeout_s is {}; it must be 0.1 to 3600 s",
                        s.timeout_s
                    ));
                }
                let Some(program) = s.command.first() else {
                    return Err("sample.command is empty; write the program and its arguments, like [arm/sample, \"{row}\", \"{y_m}\"]".into());
                };
                let program = if program.contains('/') && Path::new(program).is_relative() {
                    base.join(program)
                } else {
                    PathBuf::from(program)
                };
                let args = s.command[1..].to_vec();
                Some(Sampler::new(program, args, Duration::from_secs_f64(s.timeout_s))?)
            }
        };
        let timing = raw.timing.as_ref().map(timing::checked).transpose()?.unwrap_or_default();
        Ok(RobotFile { name, host, endpoints, gate, sampler, gps, timing })
    }

    /// The addresses of the robot's host, by the system's resolver (`/etc/hosts`, DNS): a
    /// name that does not resolve is said at once, named, rather than as a connection that
    /// keeps failing until the wait for the robot is up.
    pub fn resolve(&self) -> Result<Vec<SocketAddr>, String> {
        resolve_with(&self.host, |host| (host, 0).to_socket_addrs().map(Iterator::collect))
    }
}

/// [`RobotFile::resolve`] with the resolver `lookup`.
fn resolve_with(
    host: &str,
    lookup: impl Fn(&str) -> std::io::Result<Vec<SocketAddr>>,
) -> Result<Vec<SocketAddr>, String> {
    let found = |why: String| {
        format!(
            "amiga.host `{host}` has no address ({why}): check the name, or write the brain's \
             address (like 10.95.76.1; `localhost` when furrow runs on the brain)"
        )
    };
    match lookup(host) {
        Ok(addresses) if addresses.is_empty() => Err(found("the resolver found none".into())),
        Ok(addresses) => Ok(addresses),
        Err(e) => Err(found(e.to_string())),
    }
}

/// The `gps` section, checked.
fn gps_config(raw: &RawGps) -> Result<GpsConfig, String> {
    if raw.port == 0 {
        return Err("gps.port must be 1 to 65535 (the Amiga's gps service is on 50010)".into());
    }
    let RawAntenna { forward_m, left_m } = raw.antenna;
    if !(forward_m.abs() <= 5.0 && left_m.abs() <= 5.0) {
        return Err(format!(
            "gps.antenna is ({forward_m}, {left_m}) m from the robot's centre; each must be at \
             most 5 m (measure it as for the Filter app: forward and left of the centre)"
        ));
    }
    let max_sigma_m = raw.max_sigma_m.unwrap_or(0.03);
    if !(max_sigma_m > 0.0 && max_sigma_m <= 0.5) {
        return Err(format!(
            "gps.max_sigma_m is {max_sigma_m}; it must be more than 0 and at most 0.5 m (RTK \
             gives 0.01 to 0.02)"
        ));
    }
    let max_start_offset_m = raw.max_start_offset_m.unwrap_or(0.3);
    if !(max_start_offset_m > 0.0 && max_start_offset_m <= 5.0) {
        return Err(format!(
            "gps.max_start_offset_m is {max_start_offset_m}; it must be more than 0 and at \
             most 5 m"
        ));
    }
    let antenna_in_robot = nalgebra::Vector2::new(forward_m, left_m);
    Ok(GpsConfig { setup: GpsSetup { antenna_in_robot, max_sigma_m }, max_start_offset_m })
}

/// The keys of each section of a robot file, for did-you-mean.
const KEYS: [&[&str]; 7] = [
    &["name", "amiga", "localisation", "sample", "gps", "timing"],
    &TIMING_KEYS,
    &["host", "canbus_port", "filter_port"],
    &["max_sigma_m", "max_estimate_age_s"],
    &["command", "timeout_s"],
    &["port", "antenna", "max_sigma_m", "max_start_offset_m"],
    &["forward_m", "left_m"],
];

/// serde_yaml's `message`, with the nearest key for an unknown one: serde names the unknown
/// key and lists the section's keys (`unknown field `hots`, expected one of `host`, ...`).
fn with_suggestion(message: &str) -> String {
    let Some((_, rest)) = message.split_once("unknown field `") else {
        return message.to_string();
    };
    let unknown = rest.split('`').next().unwrap_or_default();
    let listed = |keys: &&[&str]| keys.iter().all(|k| rest.contains(&format!("`{k}`")));
    let Some(keys) = KEYS.into_iter().find(listed) else {
        return message.to_string();
    };
    match did_you_mean(unknown, keys) {
        Some(key) => format!("{message}; did you mean `{key}`?"),
        None => message.to_string(),
    }
}

/// The address `host` is, if it is one (an IPv6 one may be written in brackets), or `None`
/// for a host name; `Err` says why it is neither. A port is refused: the ports have their own
/// keys.
fn host_address(host: &str) -> Result<Option<IpAddr>, String> {
    if host.is_empty() {
        return Err("is empty".into());
    }
    if host.contains("://") {
        return Err("is a URL; write the host alone, like `localhost`".into());
    }
    let bare = host.strip_prefix('[').and_then(|h| h.strip_suffix(']'));
    if let Some(v6) = bare {
        return match v6.parse::<Ipv6Addr>() {
            Ok(a) => Ok(Some(IpAddr::V6(a))),
            Err(_) => Err("is not an IPv6 address in brackets".into()),
        };
    }
    if let Ok(a) = host.parse::<IpAddr>() {
        return Ok(Some(a));
    }
    if let Some((before, port)) = host.rsplit_once(':') {
        let port_like = !port.is_empty() && port.chars().all(|c| c.is_ascii_digit());
        let before = before.strip_prefix('[').and_then(|h| h.strip_suffix(']')).unwrap_or(before);
        if port_like && (host_name(before) || before.parse::<IpAddr>().is_ok()) {
            return Err(format!(
                "has a port (`:{port}`); write the host alone: the ports go in \
                 amiga.canbus_port and amiga.filter_port"
            ));
        }
        return Err("is not an IPv6 address".into());
    }
    if !host_name(host) {
        return Err("is not a host name (letters, digits and `-` in dot-separated labels of 1 to \
                    63 characters, none starting or ending with `-`) or an address"
            .into());
    }
    // All labels digits: meant as an IPv4 address, which it is not.
    if host.split('.').all(|l| l.chars().all(|c| c.is_ascii_digit())) {
        return Err("is not an IPv4 address (four numbers 0 to 255, like 10.95.76.1)".into());
    }
    Ok(None)
}

/// Whether `name` is a host name (RFC 1123): labels of 1 to 63 letters, digits and `-`, not
/// starting or ending with `-`, joined by dots (a trailing dot allowed), 253 characters at most.
fn host_name(name: &str) -> bool {
    let name = name.strip_suffix('.').unwrap_or(name);
    let label = |l: &str| {
        (1..=63).contains(&l.len())
            && l.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
            && !l.starts_with('-')
            && !l.ends_with('-')
    };
    !name.is_empty() && name.len() <= 253 && name.split('.').all(label)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str =
        "name: north\namiga:\n  host: localhost\n  canbus_port: 6001\n  filter_port: 20001\n";

    #[test]
    fn a_robot_file_gives_the_endpoints_and_the_default_gate() {
        let file = RobotFile::parse(GOOD, Path::new("robots")).expect("valid");
        assert_eq!(file.endpoints.canbus, "http://localhost:6001");
        assert_eq!(file.endpoints.filter, "http://localhost:20001");
        assert_eq!(file.gate, Gate::FIELD);
        assert!(file.sampler.is_none() && file.gps.is_none() && file.endpoints.gps.is_none());
    }

    #[test]
    fn a_gps_section_names_the_service_and_the_antenna() {
        let text =
            format!("{GOOD}gps:\n  port: 50010\n  antenna: {{forward_m: -0.4, left_m: 0.25}}\n");
        let file = RobotFile::parse(&text, Path::new("robots")).expect("valid");
        assert_eq!(file.endpoints.gps.as_deref(), Some("http://localhost:50010"));
        let gps = file.gps.expect("a gps section");
        assert_eq!(gps.setup.antenna_in_robot, nalgebra::Vector2::new(-0.4, 0.25));
        assert_eq!((gps.setup.max_sigma_m, gps.max_start_offset_m), (0.03, 0.3));
    }

    #[test]
    fn the_shipped_robot_file_reads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/amiga.yaml");
        let file = RobotFile::load(&path).expect("robots/amiga.yaml is valid");
        assert_eq!((file.name.as_str(), file.host.as_str()), ("amiga", "localhost"));
        assert_eq!(file.endpoints.filter, "http://localhost:20001");
    }

    #[test]
    fn a_relative_command_is_taken_from_the_robot_files_directory() {
        let text = format!("{GOOD}sample:\n  command: [arm/sample, \"{{row}}\"]\n  timeout_s: 5\n");
        let file = RobotFile::parse(&text, Path::new("robots")).expect("valid");
        let sampler = file.sampler.expect("a sampler");
        assert_eq!(sampler.program(), Path::new("robots/arm/sample"));
    }

    #[test]
    fn bad_robot_files_are_refused_with_the_place_and_the_fix() {
        let cases = [
            (GOOD.replace("host", "hots"), "unknown field `hots`"),
            (GOOD.replace("localhost", "a b"), "is not a host name"),
            (GOOD.replace("6001", "0"), "canbus_port must be 1 to 65535"),
            (GOOD.replace("6001", "70000"), "canbus_port"),
            (format!("{GOOD}localisation:\n  max_sigma_m: -1\n"), "max_sigma_m is -1"),
            (
                format!("{GOOD}localisation:\n  max_estimate_age_s: .nan\n"),
                "max_estimate_age_s is NaN",
            ),
            (format!("{GOOD}sample:\n  command: []\n  timeout_s: 5\n"), "sample.command is empty"),
            (format!("{GOOD}sample:\n  command: [x]\n  timeout_s: 0\n"), "timeout_s is 0"),
            ("name: \"\"\namiga: {host: a, canbus_port: 1, filter_port: 2}\n".into(), "`name`"),
            (format!("{GOOD}gps:\n  port: 50010\n"), "missing field `antenna`"),
            (format!("{GOOD}gps: {{port: 0, antenna: {{forward_m: 0, left_m: 0}}}}\n"), "gps.port"),
            (
                format!("{GOOD}gps: {{port: 1, antenna: {{forward_m: .nan, left_m: 0}}}}\n"),
                "gps.antenna is (NaN, 0)",
            ),
            (
                format!(
                    "{GOOD}gps: {{port: 1, antenna: {{forward_m: 0, left_m: 0}}, max_sigma_m: 2}}\n"
                ),
                "gps.max_sigma_m is 2",
            ),
        ];
        for (text, expected) in cases {
            let e = RobotFile::parse(&text, Path::new(".")).expect_err(&text);
            assert!(e.contains(expected), "{text:?}: {e}");
        }
    }

    /// A robot file with `host` (quoted for YAML, unless it is already).
    fn host(host: &str) -> Result<RobotFile, String> {
        let quoted = if host.starts_with('"') { host.to_string() } else { format!("'{host}'") };
        RobotFile::parse(&GOOD.replace("localhost", &quoted), Path::new("."))
    }

    #[test]
    fn a_host_with_a_port_or_that_is_no_name_is_refused() {
        for (written, expected) in [
            ("127.0.0.1:9999", "has a port (`:9999`)"),
            ("localhost:6001", "has a port (`:6001`)"),
            ("\"[::1]:6001\"", "has a port (`:6001`)"),
            ("...", "is not a host name"),
            ("-", "is not a host name"),
            ("brain-", "is not a host name"),
            ("a..b", "is not a host name"),
            (":::::", "is not an IPv6 address"),
            ("\"[10.0.0.1]\"", "is not an IPv6 address in brackets"),
            ("999.1.1.1", "is not an IPv4 address"),
            ("10.95.76", "is not an IPv4 address"),
            ("http://brain", "is a URL"),
            ("\"\"", "is empty"),
        ] {
            let e = host(written).expect_err(written);
            assert!(e.contains(expected) && e.contains("amiga.host"), "{written}: {e}");
        }
        let long_label = "a".repeat(64);
        assert!(host(&long_label).is_err());
        assert!(host(&"a".repeat(63)).is_ok());
        for (written, canbus) in [
            ("localhost", "http://localhost:6001"),
            ("10.95.76.1", "http://10.95.76.1:6001"),
            ("amiga-north.local", "http://amiga-north.local:6001"),
            ("brain.", "http://brain.:6001"),
            ("::1", "http://[::1]:6001"),
            ("\"[::1]\"", "http://[::1]:6001"),
            ("fe80::1", "http://[fe80::1]:6001"),
        ] {
            let file = host(written).unwrap_or_else(|e| panic!("{written}: {e}"));
            assert_eq!(file.endpoints.canbus, canbus);
        }
    }

    #[test]
    fn a_key_typo_gets_a_did_you_mean() {
        let cases = [
            (GOOD.replace("host", "hots"), "did you mean `host`?"),
            (GOOD.replace("filter_port", "filter_prot"), "did you mean `filter_port`?"),
            (format!("{GOOD}localisaton:\n  max_sigma_m: 0.05\n"), "did you mean `localisation`?"),
            (format!("{GOOD}sample:\n  comand: [x]\n  timeout_s: 5\n"), "did you mean `command`?"),
            (
                format!("{GOOD}gps: {{port: 1, antenna: {{forwrd_m: 0, left_m: 0}}}}\n"),
                "did you mean `forward_m`?",
            ),
        ];
        for (text, expected) in cases {
            let e = RobotFile::parse(&text, Path::new(".")).expect_err(&text);
            assert!(e.contains(expected) && e.contains("line"), "{text:?}: {e}");
        }
        // Nothing near: serde's list of the keys, no guess.
        let e = RobotFile::parse(&format!("{GOOD}zzzzzz: 1\n"), Path::new(".")).expect_err("bad");
        assert!(e.contains("unknown field `zzzzzz`") && !e.contains("did you mean"), "{e}");
    }

    #[test]
    fn a_robot_name_with_a_bidi_override_or_a_control_character_is_refused() {
        for name in ["\"amiga\\u202Eevil\"", "\"amiga\\e[31m\"", "\"a\\u2066b\""] {
            let text = GOOD.replace("name: north", &format!("name: {name}"));
            let e = RobotFile::parse(&text, Path::new(".")).expect_err(name);
            assert!(e.contains("`name` has the character U+"), "{name}: {e}");
        }
        let text = GOOD.replace("name: north", "name: amiga-nord-é");
        assert_eq!(RobotFile::parse(&text, Path::new(".")).expect("valid").name, "amiga-nord-é");
        let long = GOOD.replace("north", &"é".repeat(100));
        assert!(RobotFile::parse(&long, Path::new(".")).is_ok(), "100 characters, 200 bytes");
    }

    #[test]
    fn an_unresolvable_host_is_named_at_once() {
        let refused = resolve_with("brain.invalid", |_| {
            Err(std::io::Error::other("failed to lookup address information"))
        });
        let e = refused.expect_err("no address");
        assert!(e.contains("amiga.host `brain.invalid` has no address"), "{e}");
        assert!(e.contains("failed to lookup"), "{e}");
        assert!(resolve_with("brain", |_| Ok(Vec::new())).is_err());
        // The system's resolver, on names it answers without a network.
        for written in ["localhost", "127.0.0.1", "::1"] {
            let file = host(written).expect("valid");
            let found = file.resolve().unwrap_or_else(|e| panic!("{written}: {e}"));
            assert!(found.iter().all(|a| a.ip().is_loopback()), "{found:?}");
        }
    }
}
