//! `furrow run --vehicle robots/NAME.yaml`: the real robot a run drives. Reads the robot
//! file, connects to the robot, waits for it to answer a stop and for its filter to pass
//! the localisation gate, ties the field frame to the filter's world frame where the robot
//! stands (the start-pose calibration; a continued run keeps its journal's), and hands the
//! run an [`AmigaVehicle`].

use std::path::Path;
use std::time::Duration;

use nalgebra::{Isometry2, Vector2};

use super::CliError;
use super::common::say;
use crate::amiga::config::RobotFile;
use crate::amiga::link::Link;
use crate::amiga::vehicle::{AmigaVehicle, Calibration, ready, world_pose};
use crate::live::Begin;
use crate::mission::Mission;
use crate::planner::Heading;
use crate::program::{Replan, lane_pose_at};
use crate::sim::journal::{Continued, VehicleLine};
use crate::sim::{SampleReport, SampleStatus, start_pose};
use crate::tui::term::Drive;

/// How long the robot has to answer and localise before a run: the filter needs a few
/// of its periods, a link that is coming up a few backoffs.
const READY_WITHIN: Duration = Duration::from_secs(10);

/// The robot of `robot_file`, connected and localised, for `mission`; with the run's
/// mission (the same, or for a continued run starting where the robot stands), and the
/// journal's line for it.
pub struct Connected {
    pub drive: Drive,
    pub mission: Mission,
    pub vehicle_line: VehicleLine,
}

/// Connects to the robot of `robot_file` for `mission`. A new run takes the field frame from
/// where the robot stands (the operator placed it at the mission's start); a run `continued`
/// from its journal keeps the journal's calibration and plans the samples not yet done from
/// where the robot stands now, which must be in a lane.
pub fn connect(
    robot_file: &Path,
    mission: &Mission,
    continued: Option<&Continued>,
) -> Result<Connected, CliError> {
    let file = RobotFile::load(robot_file).map_err(|e| CliError::Input(miette::miette!("{e}")))?;
    let RobotFile { name, host, endpoints, gate, sampler } = file;
    say(&format!(
        "REAL ROBOT {name}: connecting to {} (commands) and {} (pose)",
        endpoints.canbus, endpoints.filter
    ));
    let link = Link::start(endpoints)
        .map_err(|e| CliError::Run(format!("the link to {name} cannot start: {e}")))?;
    let estimate = ready(&link, &gate, READY_WITHIN).map_err(|why| {
        CliError::Run(format!(
            "{name} at {host} is not ready to move after {} s: {why}; nothing was sent to it but \
             stops (check its services and its GPS, then run again)",
            READY_WITHIN.as_secs()
        ))
    })?;
    let Some(in_world) = world_pose(&estimate) else {
        return Err(CliError::Run(format!("{name}'s filter sends no pose")));
    };
    if mission.field.geo().is_some() {
        say("note: the field is geo-referenced, but the field frame is taken from the start \
             pose (GPS alignment is not built yet)");
    }
    let (calibration, mission, begin, before) = match continued {
        None => {
            let calibration = Calibration::at_start(in_world, start_pose(mission));
            say(&format!(
                "{name} is ready: the field frame is tied to where it stands, which must be the \
                 mission's start (lane {}, {} m, heading {})",
                mission.start.lane,
                mission.start.y_m,
                heading(mission.start.heading)
            ));
            (calibration, mission.clone(), Begin::Start, 0)
        }
        Some(c) => {
            let v = &c.vehicle;
            let field_from_world = Isometry2::new(Vector2::new(v.x_m, v.y_m), v.yaw_rad);
            let calibration = Calibration { field_from_world };
            let here = calibration.to_field(in_world);
            let start = lane_pose_at(&mission.field, here).map_err(|why| {
                CliError::Run(format!(
                    "{name} cannot continue the run from where it stands: {why}; drive it into a \
                     lane (with the pendant), facing along it, and continue again"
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
                "continuing on {name} from where it stands (lane {}, {:.2} m, heading {}): {} of \
                 {} samples were finished, the other {} are planned from here (failed ones are \
                 tried again; the past is not driven again)",
                start.lane,
                start.y_m,
                heading(start.heading),
                done.len(),
                mission.samples.len(),
                samples.len()
            ));
            let before = done.len();
            let plan = Replan { start, samples, planner: None };
            (calibration, mission.clone(), Begin::After { plan, done }, before)
        }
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
    };
    let here = calibration.to_field(in_world);
    let vehicle = AmigaVehicle::new(&name, link, gate, calibration, here, sampler);
    let drive = Drive::Robot { name, vehicle: Box::new(vehicle), begin };
    Ok(Connected { drive, mission, vehicle_line })
}

fn heading(h: Heading) -> &'static str {
    if h == Heading::Up { "up" } else { "down" }
}
