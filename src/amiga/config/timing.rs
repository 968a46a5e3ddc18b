//! A robot file's `timing:` section: the robot's own timing settings, as `furrow calibrate
//! --write` fitted them, which a run on the robot plans, estimates and drives with instead
//! of the mission's (saying so); and the text edit that writes the section into a robot
//! file, keeping everything else the user wrote, comments included.

use serde::Deserialize;

/// The `timing:` section as written; every key optional.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTiming {
    speed_mps: Option<f64>,
    reverse_speed_mps: Option<f64>,
    accel_mps2: Option<f64>,
    yaw_rate_dps: Option<f64>,
    dwell_s: Option<f64>,
}

/// The keys of the `timing:` section, in the order a fit writes them.
pub const TIMING_KEYS: [&str; 5] =
    ["speed_mps", "reverse_speed_mps", "accel_mps2", "yaw_rate_dps", "dwell_s"];

/// A robot file's timing settings: `(key, value)` for each one it gives, in
/// [`TIMING_KEYS`]' order. Each is a positive number; whether it is one a mission may have
/// is the mission analysis's ranges, checked where the settings replace a mission's.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotTiming {
    pub settings: Vec<(&'static str, f64)>,
}

/// The section, checked: each value a positive number.
pub(super) fn checked(raw: &RawTiming) -> Result<RobotTiming, String> {
    let values =
        [raw.speed_mps, raw.reverse_speed_mps, raw.accel_mps2, raw.yaw_rate_dps, raw.dwell_s];
    let mut settings = Vec::new();
    for (key, value) in TIMING_KEYS.into_iter().zip(values) {
        let Some(value) = value else { continue };
        if !(value.is_finite() && value > 0.0) {
            return Err(format!(
                "timing.{key} is {value}; it must be a positive number (`furrow calibrate --write` fits it)"
            ));
        }
        settings.push((key, value));
    }
    Ok(RobotTiming { settings })
}

/// `text` (a robot file) with its top-level `timing:` section replaced by `section` (whole
/// lines, starting `timing:`), or `section` appended if it has none. The section runs from
/// its `timing:` line to the next line that starts in the first column (a key or a comment:
/// a comment there heads what follows), blank lines before that left where they are.
pub fn with_timing_section(text: &str, section: &str) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let is_start = |l: &str| l.starts_with("timing:") || l.starts_with("timing :");
    let Some(start) = lines.iter().position(|l| is_start(l)) else {
        let mut out = text.to_string();
        if !out.is_empty() && !out.ends_with('\n') {
            out.push('\n');
        }
        out.push_str(section);
        return out;
    };
    let first_column = |l: &str| !l.trim().is_empty() && !l.starts_with([' ', '\t']);
    let mut end = lines[start + 1..]
        .iter()
        .position(|l| first_column(l))
        .map_or(lines.len(), |n| start + 1 + n);
    while end > start + 1 && lines[end - 1].trim().is_empty() {
        end -= 1;
    }
    let mut out: String = lines[..start].concat();
    out.push_str(section);
    out.push_str(&lines[end..].concat());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SECTION: &str = "timing:\n  speed_mps: 0.8\n";

    #[test]
    fn a_section_is_appended_or_replaced_and_the_rest_kept_byte_for_byte() {
        let text = "# my robot\nname: north  # the north field's\namiga:\n  host: localhost\n";
        assert_eq!(with_timing_section(text, SECTION), format!("{text}{SECTION}"));
        let no_newline = "name: n";
        assert_eq!(with_timing_section(no_newline, SECTION), format!("name: n\n{SECTION}"));
        let old = "name: n\ntiming:  # fitted last spring\n  speed_mps: 1.2\n  # a note\n\n  dwell_s: 9\n\n# The arm\nsample:\n  timeout_s: 5\n";
        assert_eq!(
            with_timing_section(old, SECTION),
            format!("name: n\n{SECTION}\n# The arm\nsample:\n  timeout_s: 5\n")
        );
        let flow = "timing: {speed_mps: 2}\nname: n\n";
        assert_eq!(with_timing_section(flow, SECTION), format!("{SECTION}name: n\n"));
    }

    #[test]
    fn timing_values_must_be_positive_numbers() {
        let raw = RawTiming { speed_mps: Some(0.9), dwell_s: Some(-1.0), ..RawTiming::default() };
        let e = checked(&raw).expect_err("negative");
        assert!(e.contains("timing.dwell_s is -1"), "{e}");
        let raw = RawTiming { speed_mps: Some(0.9), ..RawTiming::default() };
        assert_eq!(checked(&raw).expect("fine").settings, vec![("speed_mps", 0.9)]);
    }
}
