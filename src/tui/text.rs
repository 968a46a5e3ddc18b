//! Text the UI shows: a replan candidate's change against the plan in use, signed numbers
//! and clock times, what the robot drives to, ordinals and word wrap.

use crate::live::{Candidate, Target};
use crate::units::{duration, metres};

/// `+671 m (+112%), ETA +21 min 25 s`: a candidate against the plan in use.
pub fn signed_change(c: &Candidate) -> String {
    let (dm, dt) = (c.length_m - c.current_m, c.eta_s - c.current_eta_s);
    format!(
        "{} ({}), ETA {}",
        signed(dm.round(), metres(dm.abs())),
        signed_percent(c.longer_by()),
        signed(dt.round(), duration(dt.abs()))
    )
}

/// `text` with the sign of `v` (`+` for nothing).
pub(super) fn signed(v: f64, text: String) -> String {
    format!("{}{text}", if v < 0.0 { "-" } else { "+" })
}

/// `+112%`, `-3%`, `+0%` (never `-0%`).
pub(super) fn signed_percent(fraction: f64) -> String {
    let percent = (100.0 * fraction).round();
    signed(percent, format!("{}%", percent.abs()))
}

/// `00:21:53`.
pub fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    format!("{:02}:{:02}:{:02}", s / 3600, (s % 3600) / 60, s % 60)
}

/// What the robot drives to, in words: `sample 3: row 30 at 120.0 m "north"`, `the finish`.
pub fn target_words(target: &Target) -> String {
    match target {
        Target::Sample { index, row, y_m, label } => {
            let label = label.as_ref().map(|l| format!(" \"{l}\"")).unwrap_or_default();
            format!("sample {index}: row {row} at {y_m:.1} m{label}")
        }
        Target::Finish => "the finish".to_string(),
    }
}

/// `1st`, `2nd`, `3rd`, `4th`, ..., `11th`, `21st`.
pub(super) fn ordinal(n: u32) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Word-wraps `text` to `width` columns; continuation lines start with `indent` spaces.
pub(super) fn wrap(text: &str, width: usize, indent: usize) -> Vec<String> {
    let width = width.max(indent + 8);
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let room = width - if lines.is_empty() { 0 } else { indent };
        let len = line.chars().count();
        let word_len = word.chars().count();
        if len > 0 && len + 1 + word_len > room {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
        // A word longer than a line is cut across lines.
        loop {
            let room = width - if lines.is_empty() { 0 } else { indent };
            if line.chars().count() <= room {
                break;
            }
            let head: String = line.chars().take(room).collect();
            line = line.chars().skip(room).collect();
            lines.push(head);
        }
    }
    lines.push(line);
    let pad = " ".repeat(indent);
    lines
        .into_iter()
        .enumerate()
        .map(|(i, l)| if i == 0 { l } else { format!("{pad}{l}") })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_words_and_indents() {
        assert_eq!(wrap("00:00:01 a b c", 40, 9), vec!["00:00:01 a b c"]);
        let lines = wrap("00:00:01 replanned (the operator skipped a sample): astar", 30, 9);
        assert_eq!(
            lines,
            vec![
                "00:00:01 replanned (the",
                "         operator skipped a",
                "         sample): astar"
            ]
        );
        assert!(wrap(&"x".repeat(100), 30, 9).iter().all(|l| l.chars().count() <= 30));
    }

    #[test]
    fn ordinals() {
        assert_eq!(
            [1, 2, 3, 4, 11, 12, 13, 21, 22].map(ordinal),
            ["1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd"]
        );
    }
}
