//! The crossings of the lane graph around a y: which crossing (row end or alley centre,
//! `Field::crossings_y_m`, ascending) is the last at or below it and which the first at or
//! above. Both lane graphs ask it, `astar`'s in metres and `time_graph`'s in seconds, of a
//! start's y and of a destination's.

/// Index of the last crossing `<= y_m` and of the first crossing `>= y_m` (the same one
/// where `y_m` is a crossing). `crossings_y_m` ascends from 0 and `y_m` lies in its range.
pub(super) fn bracket(crossings_y_m: &[f64], y_m: f64) -> (usize, usize) {
    let above = crossings_y_m.partition_point(|&c| c < y_m);
    if crossings_y_m.get(above) == Some(&y_m) { (above, above) } else { (above - 1, above) }
}
