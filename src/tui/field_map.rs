//! The map's picture of the field: [`FieldMap`], the rows, lanes, alleys, blocks, obstacles
//! and samples of a mission's field in the map's units.

use crate::mission::Mission;

/// The field as the map draws it: across the rows in lane units (lane j at x = j, row k at
/// x = k - 1/2), along them in metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FieldMap {
    pub rows: u32,
    pub first_lane: u32,
    pub last_lane: u32,
    pub row_length_m: f64,
    pub headland_m: f64,
    /// Alleys: (y of the centre, width).
    pub alleys: Vec<(f64, f64)>,
    /// Blocked stretches: (lane, from y, to y).
    pub blocks: Vec<(u32, f64, f64)>,
    /// Headland obstacles: each outline's corners, in map units (lanes across, metres along).
    pub obstacles: Vec<Vec<(f64, f64)>>,
    /// The mission's samples: (row, y), in the mission's order.
    pub samples: Vec<(u32, f64)>,
}

impl FieldMap {
    pub fn of(mission: &Mission) -> FieldMap {
        let field = &mission.field;
        FieldMap {
            rows: field.rows(),
            first_lane: *field.lanes().start(),
            last_lane: *field.lanes().end(),
            row_length_m: field.row_length_m(),
            headland_m: field.headland_m(),
            alleys: field.alleys().iter().map(|a| (a.y_m, a.width_m)).collect(),
            blocks: field.blocked().iter().map(|b| (b.lane, b.from_y_m, b.to_y_m)).collect(),
            obstacles: field
                .obstacles()
                .iter()
                .map(|o| {
                    let s = field.row_spacing_m();
                    o.polygon.exterior().coords().map(|c| (c.x / s + 0.5, c.y)).collect()
                })
                .collect(),
            samples: mission.samples.iter().map(|s| (s.row, s.y_m)).collect(),
        }
    }
}
