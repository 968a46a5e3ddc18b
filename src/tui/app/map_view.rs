//! The app's map view: following the robot or showing the whole field, panning and
//! zooming, and the one log line a run of such keys leaves.

use super::{App, View};

impl App {
    /// The map's current centre: (lane units, metres).
    pub fn centre(&self) -> (f64, f64) {
        let m = &self.map;
        let whole = (f64::from(m.rows) / 2.0, m.row_length_m / 2.0);
        match (self.view, self.snapshot.pose) {
            (View::Follow, Some(pose)) => (f64::from(self.snapshot.lane), pose.y_m),
            (View::Free { x, y }, _) => (x, y),
            _ => whole,
        }
    }

    /// A change of the map's view: one line for a run of them (the last replaces the one
    /// before), so panning does not push the run's events out of the log.
    pub(super) fn note_view(&mut self, key: &str) {
        let view = match self.view {
            View::Follow => format!("map follows the robot, zoom {}x", self.zoom),
            View::Whole => "map shows the whole field".to_string(),
            View::Free { x, y } => {
                format!("map centred at lane {x:.1}, {y:.0} m, zoom {}x", self.zoom)
            }
        };
        let line = (self.snapshot.time_s, format!("key {key}: {view}"));
        match self.log.last_mut() {
            Some(last) if self.view_noted => *last = line,
            _ => {
                self.note(line.0, line.1);
                self.view_noted = true;
            }
        }
    }

    /// `f`: follow the robot, or show the whole field.
    pub(super) fn toggle_follow(&mut self, key: &str) {
        self.view = if self.view == View::Follow { View::Whole } else { View::Follow };
        self.note_view(key);
    }

    /// The arrows: the map's centre an eighth of the field (at the zoom) across (`dx`) or
    /// along (`dy`).
    pub(super) fn pan(&mut self, dx: i8, dy: i8, key: &str) {
        let (x, y) = self.centre();
        let zoom = if self.view == View::Whole { 1.0 } else { self.zoom };
        if self.view == View::Whole {
            self.zoom = 1.0;
        }
        let (step_x, step_y_m) =
            (f64::from(self.map.rows) / 8.0 / zoom, self.map.row_length_m / 8.0 / zoom);
        self.view = View::Free { x: x + f64::from(dx) * step_x, y: y + f64::from(dy) * step_y_m };
        self.note_view(key);
    }

    /// `z` / `Z`: twice or half the zoom, within 1x to 64x; from the whole field, zoomed
    /// from where it is centred.
    pub(super) fn zoom_by(&mut self, zoom_in: bool, key: &str) {
        if self.view == View::Whole {
            let (x, y) = self.centre();
            self.view = View::Free { x, y };
            self.zoom = 1.0;
        }
        let zoom = if zoom_in { (self.zoom * 2.0).min(64.0) } else { (self.zoom / 2.0).max(1.0) };
        if zoom == self.zoom {
            self.ignored(key, format!("the zoom is at its limit, {zoom}x"));
        } else {
            self.zoom = zoom;
            self.note_view(key);
        }
    }
}
