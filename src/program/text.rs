//! A program for a person, in the spirit of `terraform plan`: a header, one line per phase,
//! and a closing summary.

use std::fmt::Write;

use super::{Crossing, Direction, Outcome, Phase, Program, Trip};
use crate::mission::Mission;
use crate::units::{duration, metres};

/// A phase in a few words, for a status line: `follow lane 12 to 45.2 m, reverse`.
pub fn phase_brief(phase: &Phase) -> String {
    match phase {
        Phase::FollowLane { lane, to_y_m, direction, .. } => {
            let way = match direction {
                Direction::Forward => "forward",
                Direction::Reverse => "reverse",
            };
            format!("follow lane {lane} to {to_y_m:.1} m, {way}")
        }
        Phase::SwitchLane { at, from_lane, to_lane, .. } => {
            let place = place(at);
            if from_lane == to_lane {
                format!("turn around {place}")
            } else {
                format!("switch {place} to lane {to_lane}")
            }
        }
        Phase::Sample { row, y_m, .. } => format!("sample row {row} at {y_m:.1} m"),
    }
}

/// A phase done, in the operator's words: `drove lane 3 to 12.0 m`, `switched to lane 5 at
/// the top row end`, `turned around in the alley at 15 m`, `at the sample, row 3 at 12.0 m,`.
pub fn phase_done(phase: &Phase) -> String {
    match phase {
        Phase::FollowLane { lane, to_y_m, direction, .. } => match direction {
            Direction::Forward => format!("drove lane {lane} to {to_y_m:.1} m"),
            Direction::Reverse => format!("backed along lane {lane} to {to_y_m:.1} m"),
        },
        Phase::SwitchLane { at, from_lane, to_lane, .. } => {
            let place = place(at);
            if from_lane == to_lane {
                format!("turned around {place}")
            } else {
                format!("switched from lane {from_lane} to lane {to_lane} {place}")
            }
        }
        Phase::Sample { row, y_m, .. } => format!("at the sample, row {row} at {y_m:.1} m,"),
    }
}

/// A phase in a few words as the robot drives it, in `lane`, `facing` (already facing the
/// way the phase ends) or not: a row switch that ends facing the other way is, once the
/// robot is in the lane it switches to, a turn-around there (`turn around in the alley at 15
/// m in lane 4, to face up`), not a switch to the lane it is in.
pub fn phase_now(phase: &Phase, lane: u32, facing: bool) -> String {
    match phase {
        Phase::SwitchLane { at, from_lane, to_lane, heading, .. }
            if from_lane != to_lane && lane == *to_lane && !facing =>
        {
            format!("turn around {} in lane {to_lane}, to face {}", place(at), heading.name())
        }
        _ => phase_brief(phase),
    }
}

/// Where a row switch happens: `at the bottom row end`, `in the alley at 15 m`.
fn place(at: &Crossing) -> String {
    match at {
        Crossing::Bottom => "at the bottom row end".to_string(),
        Crossing::Top => "at the top row end".to_string(),
        Crossing::Alley(y) => format!("in the alley at {y} m"),
    }
}

fn phase_line(phase: &Phase) -> String {
    match phase {
        Phase::FollowLane { lane, from_y_m, to_y_m, heading, direction, length_m, duration_s } => {
            let way = match direction {
                Direction::Forward => "forward",
                Direction::Reverse => "reverse",
            };
            format!(
                "follow lane {lane} from {from_y_m} m to {to_y_m} m, facing {}, {way}  [MPC]  {length_m:.1} m, {}",
                heading.name(),
                duration(*duration_s)
            )
        }
        Phase::SwitchLane {
            at, from_lane, to_lane, heading, via, length_m, duration_s, ..
        } => {
            let place = place(at);
            let mut what = if from_lane == to_lane {
                format!("turn around {place} in lane {to_lane}")
            } else {
                format!("switch {place} from lane {from_lane} to lane {to_lane}")
            };
            if !via.is_empty() {
                what.push_str(&format!(" around a headland obstacle by {} corners", via.len()));
            }
            format!(
                "{what}, then face {}  [PID]  {length_m:.1} m, {}",
                heading.name(),
                duration(*duration_s)
            )
        }
        Phase::Sample { row, y_m, label, dwell_s, .. } => {
            let label = label.as_ref().map(|l| format!(" \"{l}\"")).unwrap_or_default();
            format!("sample row {row} at {y_m} m{label}  [arm]  {}", duration(*dwell_s))
        }
    }
}

/// A trip's headline (`HEAD: 24 m, est. 1 min 14 s`), then one line per phase.
fn trip_block(out: &mut String, head: &str, trip: &Trip) {
    let _ = writeln!(out, "{head}: {}, est. {}", metres(trip.length_m), duration(trip.duration_s));
    for phase in &trip.phases {
        let _ = writeln!(out, "      {}", phase_line(phase));
    }
}

/// What the program's plans are best in, in words: `astar` plans for the mission's cost,
/// every other planner for length.
fn cost_words(program: &Program) -> String {
    use crate::planner::{Cost, PlannerKind};
    match (program.cost, program.planner) {
        (Cost::Time, PlannerKind::Astar) => "cost time (the fastest plans)".to_string(),
        (Cost::Time, other) => format!("cost time ({other} plans for length; astar for time)"),
        (Cost::Length, _) => "cost length (the shortest plans)".to_string(),
    }
}

/// Renders a compiled program for a person.
pub fn render_text(program: &Program, mission: &Mission) -> String {
    let mut out = String::new();
    let f = &mission.field;
    let _ = writeln!(
        out,
        "mission {} on field {} ({} rows, {} m apart, {} m long), planner {}, {} samples, order {}, {}",
        program.mission,
        program.field,
        f.rows(),
        f.row_spacing_m(),
        f.row_length_m(),
        program.planner,
        program.totals.samples,
        match mission.order {
            crate::mission::Order::AsListed => "as listed",
            crate::mission::Order::Nearest => "nearest",
            crate::mission::Order::Fastest => "fastest",
        },
        cost_words(program)
    );
    let s = mission.start;
    let _ = writeln!(out, "start in lane {} at {} m facing {}\n", s.lane, s.y_m, s.heading.name());
    for (n, step) in program.steps.iter().enumerate() {
        let label = step.label.as_ref().map(|l| format!(" \"{l}\"")).unwrap_or_default();
        let gps = mission
            .samples
            .get(step.sample)
            .and_then(|s| s.gps)
            .map(|g| format!(", GPS point {:.2} m off the row", g.snap_m))
            .unwrap_or_default();
        let head = format!(
            "{:>4}. row {} at {} m{label} ({}{gps})",
            n + 1,
            step.row,
            step.y_m,
            step.planner
        );
        match &step.outcome {
            Outcome::Planned(trip) => trip_block(&mut out, &head, trip),
            Outcome::Skipped { why } => {
                let _ = writeln!(out, "{head}: skipped, {why}");
            }
            Outcome::Failed { why } => {
                let _ = writeln!(out, "{head}: cannot be planned, mission aborts: {why}");
            }
        }
    }
    match &program.finish {
        Some(trip) => trip_block(&mut out, "      finish", trip),
        None if program.aborted_at.is_none() && mission.finish != crate::mission::Finish::Stay => {
            let _ = writeln!(
                out,
                "      finish: cannot be planned; the robot stays at the last sample"
            );
        }
        None => {}
    }
    let _ = writeln!(out, "\n{}", summary(program, mission));
    out
}

/// The program in one line: `4 samples: 4 planned; 312 m; est. 6 min 03 s; budget 45 min,
/// 38 min 57 s left` (`furrow plan`'s last line, `furrow check`'s only one).
pub fn summary(program: &Program, mission: &Mission) -> String {
    let t = &program.totals;
    let mut parts = vec![format!("{} planned", t.planned)];
    let skipped: Vec<String> = program
        .steps
        .iter()
        .filter(|s| matches!(s.outcome, Outcome::Skipped { .. }))
        .map(|s| format!("row {} at {} m", s.row, s.y_m))
        .collect();
    if !skipped.is_empty() {
        let shown: Vec<&str> = skipped.iter().take(3).map(String::as_str).collect();
        let more = if skipped.len() > 3 { ", ..." } else { "" };
        parts.push(format!("{} skipped ({}{more})", skipped.len(), shown.join(", ")));
    }
    if t.failed > 0 {
        parts.push(format!("aborted at sample {}", program.aborted_at.map_or(0, |i| i + 1)));
    }
    let budget =
        super::budget::budget_words(mission, program).map(|b| format!("; {b}")).unwrap_or_default();
    format!(
        "{} samples: {}; {}; est. {}{budget}",
        t.samples,
        parts.join(", "),
        metres(t.length_m),
        duration(t.duration_s)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_turn_around_in_the_lane_switched_to_reads_turn_around() {
        // demo-8's switch from lane 5 to lane 4 in the alley, ending facing up.
        let switch = Phase::SwitchLane {
            at: Crossing::Alley(15.0),
            y_m: 15.0,
            from_lane: 5,
            to_lane: 4,
            heading: crate::planner::Heading::Up,
            via: Vec::new(),
            length_m: 0.76,
            duration_s: 9.0,
        };
        assert_eq!(phase_now(&switch, 5, false), "switch in the alley at 15 m to lane 4");
        assert_eq!(
            phase_now(&switch, 4, false),
            "turn around in the alley at 15 m in lane 4, to face up"
        );
        assert_eq!(phase_now(&switch, 4, true), "switch in the alley at 15 m to lane 4");
    }
}
