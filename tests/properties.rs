//! Property tests on random fields with alleys, blocks and headland obstacles, against an
//! oracle: Dijkstra over an explicit graph of every (lane, y, heading) at every interesting y,
//! written here and sharing nothing with the planners.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use furrow::field::{Field, RawAlley, RawBlock, RawField, RawObstacle};
use furrow::planner::{
    Destination, Goal, Heading, LanePose, PlanError, PlannerKind, Query, validate_to,
};
use furrow::robot::Robot;
use ordered_float::OrderedFloat;
use proptest::prelude::*;

use crate::support::plan;

/// Every blocked stretch the lane graph must keep to, as `(lane, from, to)`: the field's, and
/// where the default robot standing at a row end (reaching half its length beyond its centre,
/// and its width to either side) would overlap an obstacle, the end of that lane as far as the
/// overlap goes. The obstacles here are rectangles, so their bounds are their shapes.
pub(crate) fn blocks(field: &Field) -> Vec<(u32, f64, f64)> {
    let robot = Robot::AMIGA;
    let (half_len, half_w) = (robot.length_m / 2.0, (robot.track_m + robot.wheel_width_m) / 2.0);
    let length = field.row_length_m();
    let mut out: Vec<(u32, f64, f64)> =
        field.blocked().iter().map(|b| (b.lane, b.from_y_m, b.to_y_m)).collect();
    for lane in field.lanes() {
        let x = field.lane_x_m(lane);
        let (mut bottom, mut top) = (0.0f64, 0.0f64);
        for o in field.obstacles() {
            let ((ox0, oy0), (ox1, oy1)) = o.bounds();
            if ox0 >= x + half_w || ox1 <= x - half_w {
                continue;
            }
            if oy1 > -half_len && oy0 < 0.0 {
                bottom = bottom.max(oy1.min(0.0) + half_len);
            }
            if oy0 < length + half_len && oy1 > length {
                top = top.max(length + half_len - oy0.max(length));
            }
        }
        if bottom > 0.0 {
            out.push((lane, 0.0, bottom.min(length)));
        }
        if top > 0.0 {
            out.push((lane, (length - top).max(0.0), length));
        }
    }
    out
}

/// What both brute-force oracles stand on (length here, time in tests/fastest.rs): the
/// crossings (row ends and alleys), every y a plan may stop, cross or meet a block at, the
/// lanes and the blocks.
pub(crate) struct Grid {
    pub crossings: Vec<f64>,
    pub ys: Vec<f64>,
    pub lanes: Vec<u32>,
    pub blocks: Vec<(u32, f64, f64)>,
}

/// The oracles' grid of `field` for a plan from `start_y_m` to `dest_y_m`.
pub(crate) fn grid(field: &Field, start_y_m: f64, dest_y_m: f64) -> Grid {
    let length = field.row_length_m();
    let crossings: Vec<f64> =
        [0.0, length].into_iter().chain(field.alleys().iter().map(|a| a.y_m)).collect();
    let mut ys: Vec<f64> = crossings.clone();
    ys.extend([start_y_m, dest_y_m]);
    let blocks = blocks(field);
    ys.extend(blocks.iter().flat_map(|&(_, a, b)| [a, b]));
    ys.sort_by(f64::total_cmp);
    ys.dedup();
    Grid { crossings, ys, lanes: field.lanes().collect(), blocks }
}

/// Whether a row switch at `y` between lanes `a` and `b` is clear of the headland obstacles.
/// The lane-graph row switch at a row end sweeps from the row end to twice the turn radius
/// plus the 0.3 m headland margin beyond it, over the lanes it joins widened by the turn
/// radius; the obstacles here are rectangles, so their bounds are their shapes. Switching
/// lane by lane sweeps the same union as one switch. An alley's switch is always clear.
pub(crate) fn switch_clear(field: &Field, y: f64, a: u32, b: u32) -> bool {
    let length = field.row_length_m();
    if y != 0.0 && y != length {
        return true;
    }
    let r = Robot::AMIGA.turn_radius_m();
    let depth = 2.0 * r + 0.3;
    let (band_lo, band_hi) = if y == 0.0 { (-depth, 0.0) } else { (length, length + depth) };
    let (x_lo, x_hi) = (field.lane_x_m(a.min(b)) - r, field.lane_x_m(a.max(b)) + r);
    !field.obstacles().iter().any(|o| {
        let ((ox0, oy0), (ox1, oy1)) = o.bounds();
        ox0 < x_hi && ox1 > x_lo && oy0 < band_hi && oy1 > band_lo
    })
}

/// The shortest plan length by brute force, or `None` when the goal cannot be reached.
fn oracle(field: &Field, q: &Query) -> Option<f64> {
    oracle_to(field, q.start, Destination::Sample(q.goal))
}

/// As [`oracle`], to any destination.
fn oracle_to(field: &Field, start: LanePose, dest: Destination) -> Option<f64> {
    let length = field.row_length_m();
    let Grid { crossings, ys, lanes, blocks } = grid(field, start.y_m, dest.y());
    let (nl, ny) = (lanes.len(), ys.len());
    let clear = |y: f64, a: u32, b: u32| switch_clear(field, y, a, b);
    let row_end = |y: f64| y == 0.0 || y == length;
    let id = |li: usize, yi: usize, h: usize| (li * ny + yi) * 2 + h;
    let mut edges: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nl * ny * 2];
    for (li, &lane) in lanes.iter().enumerate() {
        for yi in 0..ny {
            for h in 0..2 {
                let from = id(li, yi, h);
                if yi + 1 < ny {
                    let (a, b) = (ys[yi], ys[yi + 1]);
                    let open = !blocks.iter().any(|&(l, from, to)| l == lane && a < to && b > from);
                    if open {
                        edges[from].push((id(li, yi + 1, h), b - a));
                        edges[id(li, yi + 1, h)].push((from, b - a));
                    }
                }
                let y = ys[yi];
                if crossings.contains(&y) {
                    if !row_end(y) || clear(y, lane, lane) {
                        edges[from].push((id(li, yi, 1 - h), 0.0));
                    }
                    if li + 1 < nl && (!row_end(y) || clear(y, lane, lanes[li + 1])) {
                        for h2 in 0..2 {
                            edges[from].push((id(li + 1, yi, h2), field.row_spacing_m()));
                            edges[id(li + 1, yi, h2)].push((from, field.row_spacing_m()));
                        }
                    }
                }
            }
        }
    }
    let lane_index = |lane: u32| lanes.iter().position(|&l| l == lane);
    let y_index = |y: f64| ys.iter().position(|&v| v == y).expect("y is in the grid");
    let h_index = |h: Heading| usize::from(h == Heading::Down);
    let start = id(lane_index(start.lane)?, y_index(start.y_m), h_index(start.heading));
    let goal_y = y_index(dest.y());
    let mut goals = Vec::new();
    match dest {
        Destination::Sample(goal) => {
            if let Some(li) = lane_index(goal.row) {
                goals.push(id(li, goal_y, 0));
            }
            if let Some(li) = goal.row.checked_sub(1).and_then(lane_index) {
                goals.push(id(li, goal_y, 1));
            }
        }
        Destination::Pose(pose) => {
            goals.extend(lane_index(pose.lane).map(|li| id(li, goal_y, h_index(pose.heading))));
        }
    }
    shortest(&edges, start, &goals)
}

/// Dijkstra over `edges` (node to `(next, cost)`): the least cost from `from` to any of
/// `goals`, or `None` when none can be reached.
pub(crate) fn shortest(edges: &[Vec<(usize, f64)>], from: usize, goals: &[usize]) -> Option<f64> {
    let mut dist = vec![f64::INFINITY; edges.len()];
    let mut heap = BinaryHeap::new();
    dist[from] = 0.0;
    heap.push(Reverse((OrderedFloat(0.0), from)));
    while let Some(Reverse((OrderedFloat(d), node))) = heap.pop() {
        if d > dist[node] {
            continue;
        }
        if goals.contains(&node) {
            return Some(d);
        }
        for &(next, cost) in &edges[node] {
            if d + cost < dist[next] {
                dist[next] = d + cost;
                heap.push(Reverse((OrderedFloat(d + cost), next)));
            }
        }
    }
    None
}

/// A random field: 2-12 rows, up to 3 alleys, up to 6 blocks, up to 2 rectangular headland
/// obstacles; lengths on a 1 m grid so that ties between routes (the hard cases) are common.
pub(crate) fn fields() -> impl Strategy<Value = Field> {
    fields_with_alleys(1.0)
}

/// As [`fields`], with alleys `alley_width_m` wide (a robot turns in place in an alley as
/// wide as its turning circle).
pub(crate) fn fields_with_alleys(alley_width_m: f64) -> impl Strategy<Value = Field> {
    (
        2u32..12,
        1u32..4,
        10u32..60,
        any::<bool>(),
        proptest::collection::vec(0.0f64..1.0, 0..3),
        proptest::collection::vec((0u32..13, 0u32..60, 1u32..15), 0..6),
        proptest::collection::vec((any::<bool>(), -0.2f64..1.2, 0.1f64..3.0, 0.0f64..4.0), 0..3),
    )
        .prop_filter_map(
            "valid field",
            move |(rows, spacing, length, outer, alleys, blocks, obstacles)| {
                let length = f64::from(length);
                let mut alley_ys: Vec<f64> =
                    alleys.iter().map(|t| (1.0 + t * (length - 2.0)).round()).collect();
                alley_ys.sort_by(f64::total_cmp);
                alley_ys.dedup_by(|a, b| (*a - *b).abs() < 2.0);
                let first = if outer { 0 } else { 1 };
                let last = if outer { rows } else { rows - 1 };
                let raw = RawField {
                    outer_lanes: Some(outer),
                    alleys: alley_ys
                        .into_iter()
                        .filter(|y| *y >= 1.0 && *y <= length - 1.0)
                        .map(|y_m| RawAlley { y_m, width_m: alley_width_m })
                        .collect(),
                    blocked: blocks
                        .into_iter()
                        .map(|(lane, from, len)| {
                            let from = f64::from(from).min(length - 1.0);
                            RawBlock {
                                lane: i64::from(first + lane % (last - first + 1)),
                                from_y_m: from,
                                to_y_m: (from + f64::from(len)).min(length),
                            }
                        })
                        .collect(),
                    obstacles: obstacles
                        .into_iter()
                        .map(|(top, x, width, depth)| {
                            let x_m = x * f64::from(rows * spacing) * 0.5;
                            let y = if top { length + depth } else { -depth };
                            RawObstacle {
                                name: None,
                                x_m: Some([x_m, x_m + width]),
                                y_m: Some(
                                    [y - 0.5, y + 0.5]
                                        .map(|v| if top { v.max(length) } else { v.min(0.0) }),
                                ),
                                polygon: None,
                            }
                        })
                        .collect(),
                    ..RawField::plain("random", i64::from(rows), f64::from(spacing) * 0.5, length)
                };
                Field::from_raw(raw).ok()
            },
        )
}

/// A y: often a crossing or block end (the edge cases), otherwise anywhere on a 0.5 m grid.
fn y_on(field: &Field, pick: (u8, f64)) -> f64 {
    let length = field.row_length_m();
    let special: Vec<f64> = field
        .crossings_y_m()
        .iter()
        .copied()
        .chain(field.blocked().iter().flat_map(|b| [b.from_y_m, b.to_y_m]))
        .collect();
    match pick.0 % 3 {
        0 => special[(pick.1 * special.len() as f64) as usize % special.len()],
        _ => (pick.1 * length * 2.0).round() / 2.0,
    }
}

pub(crate) fn cases() -> impl Strategy<Value = (Field, Query)> {
    fields().prop_flat_map(|field| {
        let lanes = field.lanes();
        let rows = field.rows();
        let pick = (any::<u8>(), 0.0f64..1.0);
        (Just(field), lanes, pick.clone(), any::<bool>(), 1..=rows, pick).prop_filter_map(
            "start outside blocks",
            |(field, lane, sy, up, row, gy)| {
                let heading = if up { Heading::Up } else { Heading::Down };
                let q = Query {
                    start: LanePose { lane, y_m: y_on(&field, sy), heading },
                    goal: Goal { row, y_m: y_on(&field, gy) },
                };
                // Not standing inside a block, the field's or an obstacle's.
                let inside = |lane: u32, y: f64| {
                    blocks(&field).iter().any(|&(l, a, b)| l == lane && a < y && y < b)
                };
                let goal_free = Goal { row, y_m: q.goal.y_m }
                    .arm_lanes(&field)
                    .any(|(lane, _)| !inside(lane, q.goal.y_m));
                let ok = q.check(&field).is_ok() && !inside(lane, q.start.y_m) && goal_free;
                ok.then_some((field, q))
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn astar_is_valid_and_optimal((field, q) in cases()) {
        let best = oracle(&field, &q);
        match plan(PlannerKind::Astar, &field, &q) {
            Ok(p) => {
                let best = best.expect("astar found a plan, so the oracle must");
                prop_assert!((p.length_m - best).abs() < 1e-6, "astar {} vs oracle {best}", p.length_m);
            }
            Err(e) => {
                prop_assert!(matches!(e, PlanError::Unreachable { .. }), "{e}");
                prop_assert_eq!(best, None);
            }
        }
    }

    #[test]
    fn heuristic_is_valid_and_never_shorter_than_astar((field, q) in cases()) {
        let heuristic = plan(PlannerKind::Heuristic, &field, &q);
        let astar = plan(PlannerKind::Astar, &field, &q);
        match (&heuristic, &astar) {
            (Ok(h), Ok(a)) => prop_assert!(a.length_m <= h.length_m + 1e-9),
            (Ok(_), Err(e)) => prop_assert!(false, "heuristic planned what astar calls {e}"),
            (Err(e), _) => prop_assert!(matches!(e, PlanError::NeedsAstar { .. } | PlanError::Unreachable { .. }), "{e}"),
        }
        let plain = field.alleys().is_empty() && field.blocked().is_empty() && field.obstacles().is_empty();
        if plain {
            let (h, a) = (heuristic.expect("plain field"), astar.expect("plain field"));
            prop_assert!((h.length_m - a.length_m).abs() < 1e-9, "heuristic {} vs astar {}", h.length_m, a.length_m);
        }
    }

    #[test]
    fn dqn_plans_are_valid_or_typed_errors((field, q) in cases()) {
        // Small random fields, with and without outer lanes, alleys and blocks: a plan the
        // validator accepts (support::plan checks) and no shorter than the optimum, or an
        // error saying why; never a panic.
        let best = oracle(&field, &q);
        for kind in [PlannerKind::Dqn, PlannerKind::DqnPaper] {
            match plan(kind, &field, &q) {
                Ok(p) => prop_assert!(p.length_m >= best.expect("a plan exists") - 1e-6),
                Err(e) => prop_assert!(
                    matches!(e, PlanError::Policy { .. } | PlanError::Unreachable { .. }),
                    "{kind}: {e}"
                ),
            }
        }
    }

    #[test]
    fn plans_to_a_pose_are_valid_and_optimal((field, q) in cases(), up in any::<bool>()) {
        // The goal's row as a lane (clamped onto the field), as a mission's finish pose.
        let lanes = field.lanes();
        let lane = q.goal.row.clamp(*lanes.start(), *lanes.end());
        let heading = if up { Heading::Up } else { Heading::Down };
        let dest = Destination::Pose(LanePose { lane, y_m: q.goal.y_m, heading });
        prop_assume!(dest.check(&field).is_ok());
        prop_assume!(!blocks(&field).iter().any(|&(l, a, b)| l == lane && a < q.goal.y_m && q.goal.y_m < b));
        let best = oracle_to(&field, q.start, dest);
        // Hybrid A* is tested on its own: the default robot does not fit these fields' narrow
        // spacings.
        for kind in PlannerKind::ALL.into_iter().filter(|k| *k != PlannerKind::HybridAstar) {
            match kind.build(&field, &Robot::AMIGA).plan_to(q.start, dest) {
                Ok(p) => {
                    let length = validate_to(&field, &Robot::AMIGA, q.start, dest, &p).map_err(|v| TestCaseError::fail(format!("{kind}: {v}")))?;
                    let best = best.expect("a plan exists, so the oracle finds one");
                    prop_assert!(length >= best - 1e-6);
                    if kind == PlannerKind::Astar {
                        prop_assert!((length - best).abs() < 1e-6, "astar {length} vs oracle {best}");
                    }
                }
                Err(PlanError::Unreachable { .. }) => prop_assert_eq!(best, None),
                Err(e) => prop_assert!(kind == PlannerKind::Heuristic && matches!(e, PlanError::NeedsAstar { .. }), "{kind}: {e}"),
            }
        }
    }

    #[test]
    fn heuristic_equals_astar_on_plain_fields(
        rows in 2u32..70, outer in any::<bool>(), spacing in 0.5f64..3.0, length in 5.0f64..300.0,
        s in (0.0f64..1.0, 0.0f64..1.0, any::<bool>()), g in (0.0f64..1.0, 0.0f64..1.0),
    ) {
        let field = Field::from_raw(RawField {
            outer_lanes: Some(outer),
            ..RawField::plain("plain", i64::from(rows), spacing, length)
        }).expect("valid");
        let lanes = field.lanes();
        let lane = lanes.start() + ((s.0 * f64::from(field.lane_count())) as u32).min(field.lane_count() - 1);
        let row = 1 + ((g.0 * f64::from(rows)) as u32).min(rows - 1);
        let heading = if s.2 { Heading::Up } else { Heading::Down };
        let q = Query { start: LanePose { lane, y_m: s.1 * length, heading }, goal: Goal { row, y_m: g.1 * length } };
        let h = plan(PlannerKind::Heuristic, &field, &q).expect("heuristic plans plain fields");
        let a = plan(PlannerKind::Astar, &field, &q).expect("astar plans plain fields");
        prop_assert!((h.length_m - a.length_m).abs() < 1e-9);
        let best = oracle(&field, &q).expect("every goal is reachable on a plain field");
        prop_assert!((h.length_m - best).abs() < 1e-6, "heuristic {} vs oracle {best}", h.length_m);
    }
}
