//! `furrow run --vehicle robots/NAME.yaml`: the real robot a run drives. Reads the robot
//! file, connects to the robot, waits for it to answer a stop and for its filter to pass
//! the localisation gate, ties the field frame to the filter's world frame where the robot
//! stands (the start-pose calibration), and hands the run an [`AmigaVehicle`].

use std::path::Path;
use std::time::Duration;

use super::CliError;
use super::common::say;
use crate::amiga::config::RobotFile;
use crate::amiga::link::Link;
use crate::amiga::vehicle::{AmigaVehicle, Calibration, ready, world_pose};
use crate::mission::Mission;
use crate::planner::Heading;
use crate::sim::start_pose;
use crate::tui::term::Drive;

/// How long the robot has to answer and localise before a run: the filter needs a few
/// of its periods, a link that is coming up a few backoffs.
const READY_WITHIN: Duration = Duration::from_secs(10);

/// The robot of `robot_file`, connected and localised, for `mission`; the operator places
/// it at the mission's start before running.
pub fn connect(robot_file: &Path, mission: &Mission) -> Result<Drive, CliError> {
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
    let in_field = start_pose(mission);
    if mission.field.geo().is_some() {
        say("note: the field is geo-referenced, but the field frame is taken from the start \
             pose (GPS alignment is not built yet): place the robot at the mission's start");
    }
    let calibration = Calibration::at_start(in_world, in_field);
    say(&format!(
        "{name} is ready: the field frame is tied to where it stands (lane {}, {} m, heading \
         {}); the robot must stand at the mission's start",
        mission.start.lane,
        mission.start.y_m,
        if mission.start.heading == Heading::Up { "up" } else { "down" }
    ));
    if sampler.is_none() {
        say(&format!(
            "{} has no sample action: the robot stands for each sample's dwell",
            robot_file.display()
        ));
    }
    let vehicle = AmigaVehicle::new(&name, link, gate, calibration, in_field, sampler);
    Ok(Drive::Robot { name, vehicle: Box::new(vehicle) })
}
