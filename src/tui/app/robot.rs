//! The app's real-robot states: made ready for a robot, and the keys before its first motion.

use super::{Action, App, Overlay, RunState};

impl App {
    /// The app for a run on the real robot `robot`: ready, asking before the first motion.
    pub fn on_robot(mut self, robot: &str) -> App {
        self.real_robot = Some(robot.to_string());
        self.state = RunState::Ready;
        self.overlay = Overlay::ConfirmDrive;
        self.speed = 1.0;
        self
    }

    /// A real robot not yet started: only `g` starts it (the terminal loop then starts the
    /// run), `q` leaves without a motion; the help can be read meanwhile.
    pub(super) fn before_start(&mut self, action: Action, key: &str) {
        match action {
            Action::Go => {
                let robot = self.real_robot.clone().unwrap_or_default();
                self.note_key(key, format!("the operator starts the real robot {robot}"));
                self.state = RunState::Running;
                self.overlay = Overlay::None;
                self.go = true;
            }
            Action::Quit | Action::Cancel if self.overlay == Overlay::ConfirmDrive => {
                self.quit = true;
            }
            Action::Help => self.overlay = Overlay::Help,
            Action::Cancel | Action::Quit => self.overlay = Overlay::ConfirmDrive,
            _ => self.ignored(key, "the robot has not started (g drives it, q quits)"),
        }
    }
}
