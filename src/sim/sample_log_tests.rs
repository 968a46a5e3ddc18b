//! The sample log's naming, clock, times and arm side.

use super::*;
use time::format_description::well_known::Rfc3339;

#[test]
fn every_time_in_the_log_has_the_same_precision() {
    let start = OffsetDateTime::parse("2026-06-01T12:00:00Z", &Rfc3339).expect("a time");
    let times = [
        start,
        start + time::Duration::milliseconds(41_300),
        start + time::Duration::nanoseconds(1_999_999_999),
        OffsetDateTime::parse("2026-06-01T14:00:00.5+02:00", &Rfc3339).expect("a time"),
    ];
    let written: Vec<String> = times.iter().map(|t| utc_millis(*t)).collect();
    assert_eq!(
        written,
        [
            "2026-06-01T12:00:00.000Z",
            "2026-06-01T12:00:41.300Z",
            "2026-06-01T12:00:01.999Z",
            "2026-06-01T12:00:00.500Z",
        ]
    );
    for (t, w) in times.iter().zip(&written) {
        let read = OffsetDateTime::parse(w, &Rfc3339).expect("RFC 3339 reads it");
        assert!((*t - read).abs() < time::Duration::milliseconds(1), "{w}");
    }
}

#[test]
fn a_log_is_named_after_its_journal() {
    let beside = |j: &str| LogPaths::beside(Path::new(j)).csv.display().to_string();
    assert_eq!(beside("runs/m.journal.jsonl"), "runs/m.samples.csv");
    assert_eq!(beside("runs/m.journal.2.jsonl"), "runs/m.samples.2.csv");
    assert_eq!(beside("x.jsonl"), "x.samples.csv");
    assert_eq!(LogPaths::beside(Path::new("a/b.jsonl")).geojson, Path::new("a/b.samples.geojson"));
}

#[test]
fn a_sample_log_named_geojson_keeps_its_geojson_apart() {
    let geojson = |csv: &str| LogPaths::at(Path::new(csv)).geojson.display().to_string();
    assert_eq!(geojson("out/lab.csv"), "out/lab.geojson");
    assert_eq!(geojson("out/lab.geojson"), "out/lab.geojson.geojson");
    assert_eq!(geojson("lab.txt"), "lab.txt.geojson");
    assert_eq!(geojson("lab"), "lab.geojson");
    assert_eq!(geojson(".csv"), ".csv.geojson");
    assert_eq!(geojson("lab.csv.csv"), "lab.csv.geojson");
    for name in ["a.csv", "a.geojson", "a", ".csv", "a.csv.geojson", ".geojson", "a."] {
        assert_ne!(LogPaths::at(Path::new(name)).geojson, Path::new(name), "{name}");
    }
}

#[test]
fn the_arm_side_is_the_rows_side_of_the_robot() {
    let up = FieldPose { x_m: 1.0, y_m: 0.0, yaw_rad: std::f64::consts::FRAC_PI_2 };
    assert_eq!(side(up, 0.5, 0.0), "left");
    assert_eq!(side(up, 1.5, 0.0), "right");
    let down = FieldPose { yaw_rad: -std::f64::consts::FRAC_PI_2, ..up };
    assert_eq!(side(down, 1.5, 0.0), "left");
}

#[test]
fn a_simulated_clock_counts_from_the_runs_start() {
    let clock = Clock::simulated(Some("2026-06-01T12:00:00Z"));
    let Clock::Simulated { started } = clock else { panic!("simulated") };
    let at = started + time::Duration::milliseconds(90_500);
    assert_eq!(at.format(&Rfc3339).expect("formats"), "2026-06-01T12:01:30.5Z");
    assert_eq!(Clock::simulated(Some("not a time")), Clock::simulated(None));
}
