//! `furrow run --vehicle robots/NAME.yaml`: the real robot a run drives. Reads the robot
//! file, connects to the robot, waits for it to answer a stop and for its filter to pass
//! the localisation gate, ties the field frame to the filter's world frame where the robot
//! stands (the start-pose calibration; a continued run keeps its journal's), for a
//! geo-referenced field with a GPS puts the robot where the GPS has it (and checks that is
//! the mission's start), and hands the run an [`AmigaVehicle`].

use std::path::Path;
use std::time::Duration;

use nalgebra::{Isometry2, Vector2};

use super::SessionError;
use crate::amiga::align::{Aligner, PLACEMENT_SIGMA_RAD};
use crate::amiga::config::{GpsConfig, RobotFile};
use crate::amiga::estimate::{mean_pose, world_pose};
use crate::amiga::link::{Endpoints, Link};
use crate::amiga::probe::{self, Service};
use crate::amiga::vehicle::{AmigaVehicle, Calibration, Gate, ready};
use crate::field::GeoReference;
use crate::live::{Begin, Drive};
use crate::mission::Mission;
use crate::planner::Heading;
use crate::program::{Replan, lane_pose_at};
use crate::robot::FieldPose;
use crate::sim::journal::{Alignment, Continued, VehicleLine};
use crate::sim::{SampleReport, SampleStatus, start_pose};

/// How long the robot has to answer and localise before a run: the filter needs a few
/// of its periods, a link that is coming up a few backoffs.
const READY_WITHIN: Duration = Duration::from_secs(10);

/// How long a new run reads the filter at rest before it ties the field frame to it.
const SETTLE: Duration = Duration::from_secs(1);

/// How many GPS fixes put the robot in the field before a run (a second or so of them).
const FIXES_BEFORE: u64 = 5;

/// The robot of `robot_file`, connected and localised, for a mission (a continued run
/// starting where the robot stands), and the journal's line for it.
pub struct Connected {
    pub drive: Drive,
    pub vehicle_line: VehicleLine,
}

/// Connects to the robot of `robot_file` for `mission`. A new run takes the field frame from
/// where the robot stands (the operator placed it at the mission's start); a run `continued`
/// from its journal keeps the journal's calibration and plans the samples not yet done from
/// where the robot stands now, which must be in a lane. With a GPS on a geo-referenced field,
/// the GPS's fixes then put the robot in the field (a new run's must be at the start) and the
/// vehicle refines the heading from them as it drives.
pub fn connect(
    robot_file: &Path,
    mission: &Mission,
    continued: Option<&Continued>,
    say: &mut dyn FnMut(&str),
) -> Result<Connected, SessionError> {
    let RobotFile { name, host, endpoints, gate, sampler, gps, .. } = checked(robot_file)?;
    let (link, in_world) = link_up(robot_file, &name, &host, endpoints, &gate, say)?;
    let gps = gps_for(mission, gps, robot_file, say);
    let start_limit_m = gps.as_ref().map_or(f64::INFINITY, |(_, c)| c.max_start_offset_m);
    let placed = placement(mission, continued, in_world);
    let (calibration, aligner, in_world) = match gps {
        None => (placed, None, in_world),
        Some((reference, config)) => {
            // With a GPS, the alignment starts from the placement's calibration.
            let field_from_world = placed.field_from_world;
            let aligner = Aligner::new(
                reference,
                config.setup.clone(),
                field_from_world,
                PLACEMENT_SIGMA_RAD,
            );
            let (aligner, in_world) = locate(&link, aligner, &config, &name)?;
            (Calibration { field_from_world: aligner.fit() }, Some(aligner), in_world)
        }
    };
    let alignment = if aligner.is_some() { Alignment::Gps } else { Alignment::Start };
    let here = calibration.to_field(in_world);
    let (begin, before) = match continued {
        None => {
            starts_here(mission, here, aligner.is_some(), start_limit_m, &name, say)?;
            (Begin::Start, 0)
        }
        Some(c) => continue_here(mission, c, here, &name, say)?,
    };
    if sampler.is_none() {
        say(&format!(
            "{} has no sample action: the robot stands for each sample's dwell",
            robot_file.display()
        ));
    }
    let t = calibration.field_from_world;
    let vehicle_line = VehicleLine {
        robot: name.clone(),
        x_m: t.translation.x,
        y_m: t.translation.y,
        yaw_rad: t.rotation.angle(),
        samples_before: before,
        alignment,
    };
    let vehicle = AmigaVehicle::new(&name, link, gate, calibration, here, sampler, aligner);
    let drive = Drive::Robot { name, vehicle: Box::new(vehicle), begin };
    Ok(Connected { drive, vehicle_line })
}

/// The link to the robot, up: its services checked at their ports, a stop answered, and its
/// filter past the localisation gate; with where the filter has the robot in its world.
fn link_up(
    robot_file: &Path,
    name: &str,
    host: &str,
    endpoints: Endpoints,
    gate: &Gate,
    say: &mut dyn FnMut(&str),
) -> Result<(Link, FieldPose), SessionError> {
    let gps_line = endpoints.gps.as_ref().map(|g| format!(" and {g} (GPS)")).unwrap_or_default();
    say(&format!(
        "REAL ROBOT {name}: connecting to {} (commands), {} (pose){gps_line}",
        endpoints.canbus, endpoints.filter
    ));
    services_at_their_ports(robot_file, &endpoints, name)?;
    let filter_endpoint = endpoints.filter.clone();
    let link = Link::start(endpoints)
        .map_err(|e| SessionError::Robot(format!("the link to {name} cannot start: {e}")))?;
    let estimate = ready(&link, gate, READY_WITHIN).map_err(|why| {
        SessionError::Robot(format!(
            "{name} at {host} is not ready to move after {} s: {why} ({}); nothing was sent to \
             it but stops (check its services and its GPS, then run again)",
            READY_WITHIN.as_secs(),
            what_answered(Service::Filter, &filter_endpoint)
        ))
    })?;
    let Some(first) = world_pose(&estimate) else {
        return Err(SessionError::Robot(format!("{name}'s filter sends no pose")));
    };
    // Where the robot stands, from a second of estimates at rest rather than one: the field
    // frame is tied to it, and one estimate's yaw noise (half a degree) is 5 cm across 6 m
    // of lane (measured on `furrow amiga-sim`: a sample's truth 3.6 to 8.4 cm off).
    std::thread::sleep(SETTLE);
    let poses: Vec<FieldPose> = link.estimates().iter().filter_map(world_pose).collect();
    Ok((link, mean_pose(&poses).unwrap_or(first)))
}

/// The GPS to align with: the robot file's, on a geo-referenced field; said why not when
/// only one of the two has what it needs.
fn gps_for(
    mission: &Mission,
    gps: Option<GpsConfig>,
    robot_file: &Path,
    say: &mut dyn FnMut(&str),
) -> Option<(GeoReference, GpsConfig)> {
    match (mission.field.geo(), gps) {
        (Some(reference), Some(config)) => Some((reference.clone(), config)),
        (Some(_), None) => {
            say(&format!(
                "note: the field is geo-referenced, but {} has no `gps` section: the field frame \
                 is taken from the start pose",
                robot_file.display()
            ));
            None
        }
        (None, Some(_)) => {
            say("note: the field has no geo-reference (crs, origin, row_azimuth_deg): the GPS is \
                 not used, the field frame is taken from the start pose");
            None
        }
        (None, None) => None,
    }
}

/// The placement's calibration: a new run's from where the robot stands (at the mission's
/// start), a continued run's from its journal.
fn placement(mission: &Mission, continued: Option<&Continued>, in_world: FieldPose) -> Calibration {
    match continued {
        None => Calibration::at_start(in_world, start_pose(mission)),
        Some(c) => {
            let v = &c.vehicle;
            Calibration { field_from_world: Isometry2::new(Vector2::new(v.x_m, v.y_m), v.yaw_rad) }
        }
    }
}

/// A new run's start: where the robot stands is the mission's start, taken as that (no
/// GPS), or checked by the GPS within `limit_m`.
fn starts_here(
    mission: &Mission,
    here: FieldPose,
    by_gps: bool,
    limit_m: f64,
    name: &str,
    say: &mut dyn FnMut(&str),
) -> Result<(), SessionError> {
    if by_gps {
        return placed_at_start(mission, here, start_pose(mission), limit_m, name, say);
    }
    say(&format!(
        "{name} is ready: the field frame is tied to where it stands, which must be the \
         mission's start (lane {}, {} m, heading {})",
        mission.start.lane,
        mission.start.y_m,
        heading(mission.start.heading)
    ));
    Ok(())
}

/// The robot file at `path`, read and checked, with what can be checked before connecting:
/// the sample program runs (found, executable) and the host has an address. Every failure
/// exits as the run's other errors before it starts do, naming the file.
fn checked(path: &Path) -> Result<RobotFile, SessionError> {
    let shown = path.display();
    let file = RobotFile::load(path).map_err(|e| SessionError::Robot(e.to_string()))?;
    if let Some(sampler) = &file.sampler {
        sampler.check().map_err(|why| SessionError::Robot(format!("{shown}: {why}")))?;
    }
    file.resolve().map_err(|why| {
        SessionError::Robot(format!("{shown}: {why}; nothing was sent to the robot"))
    })?;
    Ok(file)
}

/// How long a service has to say what it is.
const PROBE_WITHIN: Duration = Duration::from_secs(2);

/// Asks each port of the robot file what service answers there (farm-ng's `listUris`); a
/// port that another of the robot's services answers is refused, with what answered where.
fn services_at_their_ports(
    path: &Path,
    endpoints: &Endpoints,
    name: &str,
) -> Result<(), SessionError> {
    let mut ports =
        vec![(Service::Canbus, &endpoints.canbus), (Service::Filter, &endpoints.filter)];
    if let Some(gps) = &endpoints.gps {
        ports.push((Service::Gps, gps));
    }
    let answers: Vec<_> = ports
        .into_iter()
        .map(|(service, endpoint)| {
            (service, endpoint.as_str(), probe::list(endpoint, PROBE_WITHIN))
        })
        .collect();
    match probe::misplaced(&answers) {
        None => Ok(()),
        Some(why) => Err(SessionError::Robot(format!(
            "{}: the ports are not {name}'s services: {why}; nothing was sent to it (correct \
             the ports, then run again)",
            path.display()
        ))),
    }
}

/// What answers on `service`'s port, in words, for a robot that is not ready.
fn what_answered(service: Service, endpoint: &str) -> String {
    match probe::list(endpoint, PROBE_WITHIN) {
        Ok(listing) => format!("{} ({endpoint}) is {}", service.port_key(), listing.describe()),
        Err(e) => format!("{} ({endpoint}) does not say what it is: {e}", service.port_key()),
    }
}

/// A continued run's beginning: the samples not yet done (a failed one is tried again),
/// planned from `here`, which must be in a lane; and how many were done before.
fn continue_here(
    mission: &Mission,
    c: &Continued,
    here: FieldPose,
    name: &str,
    say: &mut dyn FnMut(&str),
) -> Result<(Begin, usize), SessionError> {
    let start = lane_pose_at(&mission.field, here).map_err(|why| {
        SessionError::Robot(format!(
            "{name} cannot continue the run from where it stands: {why}; drive it into a lane \
             (with the pendant), facing along it, and continue again"
        ))
    })?;
    // Sampled or skipped samples are done; a failed one is tried again.
    let done: Vec<SampleReport> = c
        .done
        .iter()
        .filter(|s| !matches!(s.status, SampleStatus::Failed { .. }))
        .filter(|s| (1..=mission.samples.len()).contains(&s.index))
        .cloned()
        .collect();
    let finished: Vec<usize> = done.iter().map(|s| s.index - 1).collect();
    let samples: Vec<usize> =
        (0..mission.samples.len()).filter(|i| !finished.contains(i)).collect();
    say(&format!(
        "continuing on {name} from where it stands (lane {}, {:.2} m, heading {}): {} of {} \
         samples were finished, the other {} are planned from here (failed ones are tried \
         again; the past is not driven again)",
        start.lane,
        start.y_m,
        heading(start.heading),
        done.len(),
        mission.samples.len(),
        samples.len()
    ));
    let before = done.len();
    let plan = Replan { start, samples, planner: None };
    Ok((Begin::After { plan, done }, before))
}

/// Waits, at most [`READY_WITHIN`], for [`FIXES_BEFORE`] GPS fixes good enough to put the
/// robot in the field; the alignment with them, and the robot's newest pose in the world.
fn locate(
    link: &Link,
    mut aligner: Aligner,
    config: &GpsConfig,
    name: &str,
) -> Result<(Aligner, FieldPose), SessionError> {
    let started = std::time::Instant::now();
    while aligner.state().fixes < FIXES_BEFORE {
        aligner.ingest(&link.estimates(), link.take_fixes()).map_err(|e| {
            SessionError::Robot(format!("{name} cannot be put in the field by its GPS: {e}"))
        })?;
        if started.elapsed() >= READY_WITHIN {
            let stats = link.stats();
            let why = if !stats.gps_up {
                "its GPS service does not answer".to_string()
            } else if stats.fixes_received == 0 {
                "its GPS service sends no fixes".to_string()
            } else {
                format!(
                    "{} of its {} fixes were good enough (valid, at most {} m of error): wait for \
                     an RTK fix",
                    aligner.state().fixes,
                    stats.fixes_received,
                    config.setup.max_sigma_m
                )
            };
            return Err(SessionError::Robot(format!(
                "{name} has no GPS position after {} s: {why}; nothing was sent to it but stops",
                READY_WITHIN.as_secs()
            )));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let in_world = link.estimate().as_ref().and_then(world_pose);
    let in_world =
        in_world.ok_or_else(|| SessionError::Robot(format!("{name}'s filter sends no pose")))?;
    Ok((aligner, in_world))
}

/// A new run's check on a GPS-aligned robot: that it stands at the mission's `start`
/// (within `limit_m`), as the placement the heading comes from says.
fn placed_at_start(
    mission: &Mission,
    here: FieldPose,
    start: FieldPose,
    limit_m: f64,
    name: &str,
    say: &mut dyn FnMut(&str),
) -> Result<(), SessionError> {
    let off_m = (here.x_m - start.x_m).hypot(here.y_m - start.y_m);
    let wanted = format!(
        "lane {}, {} m, heading {}",
        mission.start.lane,
        mission.start.y_m,
        heading(mission.start.heading)
    );
    if off_m > limit_m {
        let at = match lane_pose_at(&mission.field, here) {
            Ok(p) => format!("in lane {} at {:.2} m", p.lane, p.y_m),
            Err(_) => {
                format!("at x {:.2} m, y {:.2} m of the field, not in a lane", here.x_m, here.y_m)
            }
        };
        return Err(SessionError::Robot(format!(
            "the GPS puts {name} {at}, {off_m:.2} m from the mission's start ({wanted}; at most \
             {limit_m} m, the robot file's gps.max_start_offset_m): drive it to the start, \
             facing along the lane, and run again; nothing was sent to it but stops"
        )));
    }
    say(&format!(
        "{name} is ready: the GPS puts it {off_m:.2} m from the mission's start ({wanted}); its \
         heading is taken from the placement and refined from the GPS as it drives"
    ));
    Ok(())
}

fn heading(h: Heading) -> &'static str {
    if h == Heading::Up { "up" } else { "down" }
}
