//! Which row switches the headland obstacles leave possible, for the lane-graph planners.
//!
//! The lane-graph planners (`heuristic` and `astar`; `dqn` refuses fields with obstacles)
//! switch rows with the paper's fixed manoeuvre, the one `sim::runner` drives by PID: exit the row until the whole
//! footprint is past the row end by the headland margin, turn in place, drive along the
//! headland, turn, enter. At a row end that manoeuvre sweeps the band from the row end to
//! `2·r + margin` beyond it (`r` the footprint's half diagonal, the radius a turn in place
//! sweeps), over the lanes it joins widened by `r` on each side. An obstacle whose part inside
//! that band overlaps it obstructs the switch; a lane whose own end it overlaps is *sealed*:
//! no switch and no turn-around there at all, though the robot may still drive to the row
//! end (unless the obstacle is nearer than half its length, below) and back. Going around an obstacle deeper in the headland is what the lane graph cannot
//! express; `hybrid-astar` plans it.
//!
//! Per row end the lanes fall into *classes*: runs of lanes that can switch to one another,
//! and sealed lanes, each a class of its own. Without obstacles a row end is one class.
//!
//! An obstacle closer to a row end than half the robot's length, in front of a lane, also
//! keeps the robot's centre that far from the row end in that lane: the lane graph sees it as
//! a blocked stretch of the lane ([`lane_graph_field`]).

use ::geo::{BooleanOps, BoundingRect, Rect};

use crate::field::{Block, Field};
use crate::robot::Robot;

/// A run of lanes `first..=last` at one row end: switchable among themselves, or one sealed
/// lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Class {
    pub first: u32,
    pub last: u32,
    pub sealed: bool,
}

/// The classes of both row ends.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Headlands {
    /// Bottom (`y = 0`) and top (`y = L`) row ends, each ascending by lane.
    ends: [Vec<Class>; 2],
    /// Every lane, one open class: an alley centre.
    alley: [Class; 1],
    /// The obstacle names per row end that obstruct anything, for messages.
    names: [Vec<String>; 2],
}

/// `field` as the lane graph sees it for `robot`: where the robot standing at a row end would
/// reach into an obstacle, the end of that lane is blocked, as far as it would reach.
pub(crate) fn lane_graph_field(field: &Field, robot: &Robot) -> Field {
    if field.obstacles().is_empty() {
        return field.clone();
    }
    let half_len_m = robot.length_m / 2.0;
    let half_w_m = (robot.track_m + robot.wheel_width_m) / 2.0;
    let length_m = field.row_length_m();
    let mut blocks = Vec::new();
    for lane in field.lanes() {
        let x_m = field.lane_x_m(lane);
        for top in [false, true] {
            // The footprint standing at the row end, facing along the lane.
            let (y0, y1) = if top { (length_m, length_m + half_len_m) } else { (-half_len_m, 0.0) };
            let standing = Rect::new((x_m - half_w_m, y0), (x_m + half_w_m, y1)).to_polygon();
            let reach_m =
                field
                    .obstacles()
                    .iter()
                    .filter_map(|o| o.polygon.intersection(&standing).bounding_rect())
                    .filter(|b| b.width() > 0.0 && b.height() > 0.0)
                    .map(|b| {
                        if top { length_m + half_len_m - b.min().y } else { b.max().y + half_len_m }
                    })
                    .fold(0.0f64, f64::max)
                    .min(length_m);
            if reach_m > 0.0 {
                let (from_y_m, to_y_m) =
                    if top { (length_m - reach_m, length_m) } else { (0.0, reach_m) };
                blocks.push(Block { lane, from_y_m, to_y_m });
            }
        }
    }
    field.with_blocks(blocks)
}

impl Headlands {
    pub(crate) fn new(field: &Field, robot: &Robot) -> Headlands {
        let lanes = field.lanes();
        let all = vec![Class { first: *lanes.start(), last: *lanes.end(), sealed: false }];
        let alley = [all[0]];
        let mut ends = [all.clone(), all];
        let mut names = [Vec::new(), Vec::new()];
        if field.obstacles().is_empty() {
            return Headlands { ends, alley, names };
        }
        let radius_m = robot.turn_radius_m();
        let depth_m = robot.switch_depth_m();
        let length_m = field.row_length_m();
        let (x_lo_m, x_hi_m) =
            (field.lane_x_m(*lanes.start()) - 1e3, field.lane_x_m(*lanes.end()) + 1e3);
        for (end, (y0, y1)) in
            [(-depth_m, 0.0), (length_m, length_m + depth_m)].into_iter().enumerate()
        {
            let band = Rect::new((x_lo_m, y0), (x_hi_m, y1)).to_polygon();
            // x-extents of each obstacle's part inside the band, widened by the turn radius.
            let mut closed: Vec<(f64, f64)> = Vec::new();
            for o in field.obstacles() {
                if let Some(r_box) = o.polygon.intersection(&band).bounding_rect() {
                    // Touching the band's edge only is no overlap.
                    if r_box.height() > 0.0 {
                        closed.push((r_box.min().x - radius_m, r_box.max().x + radius_m));
                        names[end].push(o.name.clone());
                    }
                }
            }
            if closed.is_empty() {
                continue;
            }
            let shut = |x_m: f64| closed.iter().any(|&(a, b)| a <= x_m && x_m <= b);
            // The obstacle between two adjacent lanes, if any, splits them apart.
            let split = |xa: f64, xb: f64| closed.iter().any(|&(a, b)| a <= xb && b >= xa);
            let mut classes: Vec<Class> = Vec::new();
            for lane in lanes.clone() {
                let x_m = field.lane_x_m(lane);
                let sealed = shut(x_m);
                match classes.last_mut() {
                    Some(c) if !sealed && !c.sealed && !split(field.lane_x_m(c.last), x_m) => {
                        c.last = lane
                    }
                    _ => classes.push(Class { first: lane, last: lane, sealed }),
                }
            }
            ends[end] = classes;
        }
        Headlands { ends, alley, names }
    }

    /// Whether no obstacle obstructs any row switch.
    pub(crate) fn is_open(&self) -> bool {
        self.ends.iter().all(|c| c.len() == 1 && !c[0].sealed)
    }

    /// The row end at crossing `y_m` (0: bottom, 1: top), or `None` for an alley centre, where
    /// nothing obstructs.
    fn end(field: &Field, y_m: f64) -> Option<usize> {
        if y_m == 0.0 {
            Some(0)
        } else if y_m == field.row_length_m() {
            Some(1)
        } else {
            None
        }
    }

    /// The classes at crossing `y_m`; an alley centre is one open class.
    pub(crate) fn classes(&self, field: &Field, y_m: f64) -> &[Class] {
        match Self::end(field, y_m) {
            Some(end) => &self.ends[end],
            None => &self.alley,
        }
    }

    /// The class of `lane` at crossing `y_m`.
    pub(crate) fn class_of(&self, field: &Field, y_m: f64, lane: u32) -> Class {
        let classes = self.classes(field, y_m);
        let at = classes.partition_point(|c| c.last < lane);
        // Every lane of the field is in one class; a lane that is not is sealed.
        classes.get(at).copied().unwrap_or(Class { first: lane, last: lane, sealed: true })
    }

    /// Whether the row switch at crossing `y_m` from lane `a` to lane `b` (a turn-around when
    /// `a == b`) is free of obstacles.
    pub(crate) fn can_switch(&self, field: &Field, y_m: f64, a: u32, b: u32) -> bool {
        let c = self.class_of(field, y_m, a);
        !c.sealed && (c.first..=c.last).contains(&b)
    }

    /// The obstacles that obstruct switches at crossing `y_m`, comma-separated.
    pub(crate) fn names_at(&self, field: &Field, y_m: f64) -> String {
        Self::end(field, y_m).map(|end| self.names[end].join(", ")).unwrap_or_default()
    }
}
