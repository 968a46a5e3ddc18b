//! What a dry run found: per sample, per phase and in total, and the recap `furrow sim`
//! prints, in the spirit of Ansible's PLAY RECAP.

use std::fmt::Write;

use serde::{Deserialize, Serialize};

use super::{Directive, Event};
use crate::timing::Piece;
use crate::units::{duration, metres};

/// Everything a run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub mission: String,
    pub field: String,
    pub seed: u64,
    pub samples: Vec<SampleReport>,
    pub phases: Vec<PhaseReport>,
    pub failures: Vec<Failure>,
    pub totals: Totals,
    /// The mission stopped early (`on_unreachable: abort`, or `on_sample_failure` ending in
    /// `then abort`); why, in `abort_why`.
    pub aborted: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub abort_why: Option<&'static str>,
    /// The run was left before its end (the operator quit, a hangup): its journal resumes it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detached: Option<super::Detach>,
    /// The real robot that was driven, as its link names it; `None`: the simulator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// What took the samples (`Vehicle::sampled_by`).
    pub sampled_by: &'static str,
}

/// One sample's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleReport {
    /// 1-based, as in the mission.
    pub index: usize,
    pub row: u32,
    pub y_m: f64,
    pub label: Option<String>,
    #[serde(flatten)]
    pub status: SampleStatus,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum SampleStatus {
    /// Reached and sampled; how far from the sample's y and the lane's centre the robot
    /// stopped.
    Ok {
        y_error_m: f64,
        lateral_error_m: f64,
    },
    Skipped {
        why: String,
    },
    Failed {
        why: String,
    },
}

/// One executed phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseReport {
    /// The sample (1-based) whose trip this phase belongs to; `None` for the finish.
    pub sample: Option<usize>,
    pub phase: &'static str,
    pub controller: &'static str,
    /// What was done, in the operator's words (`drove lane 3 to 12.0 m`).
    pub words: String,
    pub planned_m: f64,
    pub driven_m: f64,
    pub time_s: f64,
    pub max_cross_track_m: f64,
    pub rms_cross_track_m: f64,
    pub max_heading_error_deg: f64,
    pub min_clearance_m: Option<f64>,
    /// Distance from the centre of the lane the phase ends in, at its end.
    pub end_lateral_m: f64,
    /// Heading error against the phase's heading, at its end.
    pub end_heading_deg: f64,
    /// The program's estimate of the phase ([`crate::program::Phase::duration_s`]). Journals
    /// of furrow before `furrow calibrate` have none.
    pub planned_s: f64,
    /// The phase as the time model times it, as it was driven: `planned_s` is the model's
    /// time of these ([`crate::timing::TimeModel::pieces_s`]).
    pub pieces: Vec<Piece>,
    /// The phase's time holds more than driving it: an operator's directive or a fault came
    /// during it (a pause, a skip, a replan, leaving the run), or its sample was tried again.
    /// A fit of the time model leaves it out.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub interrupted: bool,
}

/// Where and why something went wrong.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    pub time_s: f64,
    /// The sample (1-based) concerned; `None` for the finish.
    pub sample: Option<usize>,
    pub phase: String,
    pub x_m: f64,
    pub y_m: f64,
    /// The row whose plants were touched, for a crop-safety failure.
    pub row: Option<u32>,
    pub why: String,
}

/// Sums over the run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Totals {
    pub ok: usize,
    pub skipped: usize,
    pub failed: usize,
    /// The plan as driven: the trips driven, an interrupted one as far as it went.
    pub planned_m: f64,
    /// What replans gave up of the trips they interrupted, and how many there were.
    pub abandoned_m: f64,
    pub replans: usize,
    pub driven_m: f64,
    pub sim_time_s: f64,
    pub max_cross_track_m: f64,
    pub rms_cross_track_m: f64,
    pub max_heading_error_deg: f64,
    pub min_clearance_m: Option<f64>,
}

/// A sample as a person reads about it: `sample 3` numbered in the order taken, with the
/// mission's index where it differs and the label: `sample 3 (mission #5, plot-101)`.
/// `of` is the count it is out of (`3/9`), where one is wanted.
pub fn sample_name(visit: usize, sample: &SampleReport, of: Option<usize>) -> String {
    named(visit, sample.index, sample.label.as_deref(), of)
}

/// [`sample_name`] of the sample the mission numbers `index`, labelled `label`.
fn named(visit: usize, index: usize, label: Option<&str>, of: Option<usize>) -> String {
    let of = of.map(|n| format!("/{n}")).unwrap_or_default();
    let tag = match (label, visit == index) {
        (None, true) => String::new(),
        (None, false) => format!(" (mission #{index})"),
        (Some(label), true) => format!(" ({label})"),
        (Some(label), false) => format!(" (mission #{index}, {label})"),
    };
    format!("sample {visit}{of}{tag}")
}

/// One line about an event, for progress output and the UI's log; `total` is the mission's
/// sample count. Returns the event's time and the text.
pub fn event_line(event: &Event, total: usize) -> (f64, String) {
    match event {
        Event::SampleDone { time_s, visit, sample, taking } => {
            let after = match taking.attempts {
                0 | 1 => String::new(),
                n => format!(" after {n} attempts"),
            };
            let what = match &sample.status {
                SampleStatus::Ok { y_error_m, .. } => {
                    format!("ok{after}, stopped {y_error_m:.3} m from it")
                }
                SampleStatus::Skipped { why } => format!("skipped: {why}"),
                SampleStatus::Failed { why } => format!("FAILED{after}: {why}"),
            };
            let at = format!("row {} at {} m", sample.row, sample.y_m);
            (*time_s, format!("{} {at}: {what}", sample_name(*visit, sample, Some(total))))
        }
        Event::SampleAttempt { time_s, visit, sample, label, attempt, of, why } => {
            let name = named(*visit, *sample, label.as_deref(), Some(total));
            (*time_s, format!("{name}: attempt {attempt} of {of} failed: {why}; trying again"))
        }
        Event::PhaseDone { time_s, phase } if phase.driven_m < 0.05 => {
            (*time_s, format!("{} for {}", phase.words, duration(phase.time_s)))
        }
        Event::PhaseDone { time_s, phase } => (
            *time_s,
            format!("{}: {} in {}", phase.words, metres(phase.driven_m), duration(phase.time_s)),
        ),
        Event::Operator { time_s, directive, .. } => {
            let what = match directive {
                Directive::Pause => "pause: the robot brakes to rest".to_string(),
                Directive::Resume => "resume".to_string(),
                Directive::Speed { speed } if *speed <= 0.0 => "speed: as fast as possible".into(),
                Directive::Speed { speed } => format!("speed {speed}x real time"),
                Directive::Skip => "skip the current sample".to_string(),
                Directive::Replan => "replan the remaining samples with the next planner".into(),
                Directive::Fit => "leave out what the budget cannot hold".into(),
                Directive::Detach { why } => format!("left the run: {}", why.name()),
            };
            (*time_s, format!("operator: {what}"))
        }
        Event::Replanned { time_s, replan } => {
            let what = format!(
                "replanned ({}): {} plans {} of {} samples, {}",
                replan.reason,
                replan.planner,
                replan.planned,
                replan.samples,
                metres(replan.length_m)
            );
            match &replan.refused {
                Some(why) => (*time_s, format!("{what}; {why}")),
                None => (*time_s, what),
            }
        }
        Event::Fault { time_s, why, .. } => {
            (*time_s, format!("fault: {why}; the robot is stopped and the run paused"))
        }
    }
}

/// The recap `furrow sim` prints after a run; `wall_s` is the run's wall-clock time.
pub fn render_recap(report: &Report, wall_s: Option<f64>) -> String {
    let t = &report.totals;
    let mut out = String::new();
    match &report.robot {
        Some(robot) => {
            let _ = writeln!(out, "\nRUN RECAP: REAL ROBOT {robot} {}", "*".repeat(40));
            let _ = writeln!(out, "mission {} on field {}", report.mission, report.field);
        }
        None => {
            let _ = writeln!(out, "\nSIM RECAP {}", "*".repeat(60));
            let _ = writeln!(
                out,
                "mission {} on field {}, seed {}",
                report.mission, report.field, report.seed
            );
        }
    }
    let _ = writeln!(
        out,
        "samples   ok={:<4} skipped={:<4} failed={}, taken by {}",
        t.ok, t.skipped, t.failed, report.sampled_by
    );
    let replans = match t.replans {
        0 => String::new(),
        n => format!(
            "; {n} replan{} gave up {} of the plan",
            if n == 1 { "" } else { "s" },
            metres(t.abandoned_m)
        ),
    };
    let _ = writeln!(
        out,
        "distance  planned {}, driven {} ({:+.1} m){replans}",
        metres(t.planned_m),
        metres(t.driven_m),
        t.driven_m - t.planned_m
    );
    if report.robot.is_some() {
        let _ = writeln!(out, "time      {} on the robot's clock", duration(t.sim_time_s));
    } else {
        let speed = wall_s
            .filter(|w| *w > 0.0)
            .map(|w| format!(" ({:.0}x real time)", t.sim_time_s / w))
            .unwrap_or_default();
        let _ = writeln!(out, "time      {} simulated{speed}", duration(t.sim_time_s));
    }
    let _ = writeln!(
        out,
        "tracking  cross-track max {:.3} m, rms {:.3} m; heading error max {:.1} deg",
        t.max_cross_track_m, t.rms_cross_track_m, t.max_heading_error_deg
    );
    let clearance = t.min_clearance_m.map_or("-".to_string(), |c| format!("{c:.3} m"));
    let _ = writeln!(out, "crops     min clearance {clearance}");
    if report.aborted {
        let why = report.abort_why.unwrap_or("a sample failed");
        let _ = writeln!(out, "the mission aborted: {why}");
    }
    if let Some(why) = report.detached {
        let _ = writeln!(
            out,
            "left      {} after {} of the mission's samples; the robot is at rest, and its journal resumes the run",
            why.name(),
            report.samples.len()
        );
    }
    // The samples are in the order taken: a sample's place there is its visit number.
    for (k, s) in report.samples.iter().enumerate() {
        if let SampleStatus::Skipped { why } = &s.status {
            let name = sample_name(k + 1, s, None);
            let _ = writeln!(out, "skipped   {name}: row {} at {} m: {why}", s.row, s.y_m);
        }
    }
    for f in &report.failures {
        let taken = |i: usize| report.samples.iter().position(|s| s.index == i);
        let what = f.sample.map_or("the finish".to_string(), |i| match taken(i) {
            Some(k) => sample_name(k + 1, &report.samples[k], None),
            None => format!("sample (mission #{i})"),
        });
        let _ = writeln!(
            out,
            "FAILED    {what}: at {}, {}, x {:.2} m, y {:.2} m: {}",
            duration(f.time_s),
            f.phase,
            f.x_m,
            f.y_m,
            f.why
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(index: usize, label: Option<&str>, status: SampleStatus) -> SampleReport {
        SampleReport { index, row: 4, y_m: 30.0, label: label.map(str::to_string), status }
    }

    #[test]
    fn samples_are_named_as_taken_with_the_missions_index_and_label() {
        let ok = SampleStatus::Ok { y_error_m: 0.0, lateral_error_m: 0.0 };
        assert_eq!(sample_name(2, &sample(2, None, ok.clone()), Some(9)), "sample 2/9");
        assert_eq!(
            sample_name(2, &sample(2, Some("plot-101"), ok.clone()), None),
            "sample 2 (plot-101)"
        );
        assert_eq!(sample_name(12, &sample(5, None, ok.clone()), None), "sample 12 (mission #5)");
        assert_eq!(
            sample_name(12, &sample(5, Some("plot-101"), ok), Some(15)),
            "sample 12/15 (mission #5, plot-101)"
        );
    }

    /// A report of `samples` with `totals`, on `robot` (`None`: the simulator).
    fn report(samples: Vec<SampleReport>, totals: Totals, robot: Option<&str>) -> Report {
        Report {
            mission: "m".into(),
            field: "f".into(),
            seed: 1,
            samples,
            phases: Vec::new(),
            failures: Vec::new(),
            totals,
            aborted: false,
            abort_why: None,
            detached: None,
            robot: robot.map(str::to_string),
            sampled_by: match robot {
                None => "the simulator's dwell",
                Some(_) => "a dwell (the robot file names no sample program)",
            },
        }
    }

    #[test]
    fn the_recap_names_skipped_samples_as_taken() {
        let skipped = SampleStatus::Skipped { why: "unreachable".into() };
        let totals = Totals { skipped: 1, ..Totals::default() };
        let report = report(vec![sample(3, Some("plot-101"), skipped)], totals, None);
        let recap = render_recap(&report, None);
        assert!(
            recap.contains("skipped   sample 1 (mission #3, plot-101): row 4 at 30 m: unreachable"),
            "{recap}"
        );
        assert!(recap.contains("SIM RECAP") && recap.contains("seed 1"), "{recap}");
        assert!(recap.contains("taken by the simulator's dwell"), "{recap}");
    }

    #[test]
    fn a_real_robot_runs_recap_says_robot_real_time_and_what_took_the_samples() {
        let totals = Totals { ok: 1, sim_time_s: 14.0, ..Totals::default() };
        let report = report(Vec::new(), totals, Some("amiga at 10.95.76.1"));
        let recap = render_recap(&report, Some(14.0));
        assert!(recap.contains("RUN RECAP: REAL ROBOT amiga at 10.95.76.1"), "{recap}");
        assert!(!recap.contains("SIM") && !recap.contains("seed"), "{recap}");
        assert!(!recap.contains("simulated") && !recap.contains("real time)"), "{recap}");
        assert!(recap.contains("14 s on the robot's clock"), "{recap}");
        assert!(recap.contains("taken by a dwell (the robot file names no sample program)"));
    }
}
