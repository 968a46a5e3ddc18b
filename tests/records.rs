//! The records a run leaves for the people around it: the sample log (CSV and GeoJSON) and
//! the sample-failure policy whose attempts it counts.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use furrow::mission::{self, Mission};
use furrow::program;
use furrow::sim::sample_log::{COLUMNS, Row};
use furrow::sim::{self, Event, SampleStatus, SimConfig, SimVehicle, Vehicle};

use crate::support::{furrow, stdout};

fn dsl_mission(text: &str) -> Mission {
    let c = mission::check(mission::Source::new(Path::new("missions/t.mission"), text.to_string()));
    c.mission.unwrap_or_else(|| panic!("{:#?}", c.diagnostics))
}

/// A simulated robot whose arm fails the first `fails[index]` times at a sample.
struct FlakyArm {
    inner: SimVehicle,
    fails: HashMap<usize, u32>,
    tried: Vec<usize>,
}

impl Vehicle for FlakyArm {
    fn estimate(&mut self) -> furrow::robot::FieldPose {
        self.inner.estimate()
    }
    fn true_pose(&self) -> furrow::robot::FieldPose {
        self.inner.true_pose()
    }
    fn send(&mut self, command: furrow::control::Command) {
        self.inner.send(command);
    }
    fn advance(&mut self, dt_s: f64) {
        self.inner.advance(dt_s);
    }
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn sample(&mut self, site: &sim::SampleSite<'_>, dwell_s: f64) -> Result<(), String> {
        self.tried.push(site.index);
        self.inner.sample(site, dwell_s)?;
        match self.fails.get_mut(&site.index) {
            Some(n) if *n > 0 => {
                *n -= 1;
                Err("the arm timed out".into())
            }
            _ => Ok(()),
        }
    }
}

const THREE: &str = "mission \"t\" on field \"demo-8\"\nstart at lane 1, 0 m, heading up\nsample row 1 at 5 m as \"a\"\nsample row 1 at 8 m as \"b\"\nsample row 1 at 11 m as \"c\"\n";

/// Runs `text` with an arm failing as `fails` says; the report, the events and the arm's
/// attempts (by mission index).
fn flaky(text: &str, fails: &[(usize, u32)]) -> (sim::Report, Vec<Event>, Vec<usize>) {
    let m = dsl_mission(text);
    let p = program::compile(&m);
    let config = SimConfig::default();
    let inner = SimVehicle::at_start(&m, config.noise, config.seed);
    let mut v = FlakyArm { inner, fails: fails.iter().copied().collect(), tried: Vec::new() };
    let mut events = Vec::new();
    let report = sim::run(&m, &p, &config, &mut v, |e| events.push(e.clone()));
    (report, events, v.tried)
}

fn attempts(events: &[Event]) -> Vec<(usize, u32, u32)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::SampleAttempt { sample, attempt, of, .. } => Some((*sample, *attempt, *of)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_failed_arm_is_retried_once_then_the_sample_is_left_by_default() {
    let (report, events, tried) = flaky(THREE, &[(1, 1), (2, 5)]);
    // a: failed once, taken at the second attempt; b: failed twice, left; c: taken.
    assert_eq!(tried, vec![1, 1, 2, 2, 3]);
    assert_eq!(attempts(&events), vec![(1, 1, 2), (2, 1, 2)]);
    let statuses: Vec<&str> = report
        .samples
        .iter()
        .map(|s| match s.status {
            SampleStatus::Ok { .. } => "ok",
            SampleStatus::Failed { .. } => "failed",
            SampleStatus::Skipped { .. } => "skipped",
        })
        .collect();
    assert_eq!(statuses, ["ok", "failed", "ok"]);
    assert!(!report.aborted);
    let took: Vec<u32> = events
        .iter()
        .filter_map(|e| match e {
            Event::SampleDone { taking, .. } => Some(taking.attempts),
            _ => None,
        })
        .collect();
    assert_eq!(took, [2, 2, 1]);
    // Every attempt is a line a person reads, the last with its count.
    let lines: Vec<String> = events.iter().map(|e| sim::event_line(e, 3).1).collect();
    assert!(
        lines
            .iter()
            .any(|l| l == "sample 1/3 (a): attempt 1 of 2 failed: the arm timed out; trying again"),
        "{lines:#?}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with(
            "sample 2/3 (b) row 1 at 8 m: FAILED after 2 attempts: the arm timed out"
        )),
        "{lines:#?}"
    );
}

#[test]
fn a_mission_may_retry_more_or_abort_after_its_last_attempt() {
    let text = format!("{THREE}on sample failure retry 3 then skip\n");
    let (report, events, _) = flaky(&text, &[(2, 3)]);
    assert_eq!(attempts(&events), vec![(2, 1, 4), (2, 2, 4), (2, 3, 4)]);
    assert!(report.samples.iter().all(|s| matches!(s.status, SampleStatus::Ok { .. })));

    let text = format!("{THREE}on sample failure retry 0 then abort\n");
    let (report, events, tried) = flaky(&text, &[(2, 1)]);
    assert!(attempts(&events).is_empty());
    assert_eq!(tried, vec![1, 2], "no sample after the abort");
    assert!(report.aborted);
    assert_eq!(report.samples.len(), 2);
    let recap = sim::render_recap(&report, None);
    assert!(recap.contains("the mission aborted: a sample failed at its last attempt"), "{recap}");
}

#[test]
fn a_stop_out_of_tolerance_drives_back_to_the_sample_before_trying_again() {
    let m = dsl_mission(THREE);
    let p = program::compile(&m);
    // A tolerance no stop keeps: each sample is approached again once, then left.
    let config = SimConfig { sample_tol_m: 0.0005, ..SimConfig::default() };
    let mut v = SimVehicle::at_start(&m, config.noise, config.seed);
    let mut events = Vec::new();
    let report = sim::run(&m, &p, &config, &mut v, |e| events.push(e.clone()));
    let why: Vec<&str> = events
        .iter()
        .filter_map(|e| match e {
            Event::SampleAttempt { why, .. } => Some(why.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(why.len(), 3, "{why:#?}");
    assert!(why.iter().all(|w| w.contains("from the sample's y") || w.contains("off lane")));
    assert!(report.failures.iter().all(|f| f.phase.contains("Sample")), "{:#?}", report.failures);
    assert_eq!(report.totals.failed, 3);
    // The re-approach stays in the lane: no crop-safety problem, and it ends near the sample.
    for s in &report.samples {
        let SampleStatus::Failed { why } = &s.status else { panic!("{s:?}") };
        let off: f64 = why
            .split_whitespace()
            .nth(1)
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{why}"));
        assert!(off < 0.05, "{why}");
    }
}

/// `furrow sim MISSION --journal DIR/NAME.journal.jsonl`; its sample log's rows.
fn sim_rows(mission: &str, dir: &Path, name: &str, extra: &[&str]) -> (Vec<Row>, String) {
    let journal = dir.join(format!("{name}.journal.jsonl"));
    let mut args = vec!["sim", mission, "--journal", journal.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    let out = furrow(&args, "");
    let text = stdout(&out);
    assert!(out.status.code().is_some_and(|c| c <= 2), "{text}{}", crate::support::stderr(&out));
    (read_rows(&dir.join(format!("{name}.samples.csv"))), text)
}

fn read_rows(path: &Path) -> Vec<Row> {
    let mut reader = csv::Reader::from_path(path).expect("the sample log");
    let header: Vec<String> =
        reader.headers().expect("a header").iter().map(str::to_string).collect();
    assert_eq!(header, COLUMNS);
    reader.deserialize().map(|r| r.expect("a row")).collect()
}

#[test]
fn a_simulated_run_logs_every_sample_with_its_gps_point_and_clock() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (rows, text) = sim_rows("missions/iowa-corn-gps.mission", dir.path(), "gps", &[]);
    assert!(
        text.contains(&format!("sample log: {}", dir.path().join("gps.samples.csv").display()))
    );
    let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["gps-3", "gps-1", "gps-2"], "taken nearest first");
    let m = crate::support::mission("missions/iowa-corn-gps.mission");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.visit, k + 1);
        assert_eq!((row.status.as_str(), row.why.as_str(), row.attempts), ("ok", "", 1));
        assert_eq!((row.clock.name(), row.arm_side.as_deref()), ("simulated", Some("left")));
        let sample = &m.samples[row.mission_index - 1];
        assert_eq!((row.row, row.y_m), (sample.row, sample.y_m));
        let error = row.stop_error_m.expect("stopped");
        let (dy, dx) = (row.y_error_m.expect("dy"), row.lateral_error_m.expect("dx"));
        assert!(error < 0.05 && (error - dy.hypot(dx)).abs() < 2e-4, "{row:?}");
        let planned_x = m.field.lane_x_m(row.lane.expect("a lane"));
        assert!((row.planned_x_m.expect("x") - planned_x).abs() < 1e-4);
        assert!((row.stop_x_m.expect("x") - planned_x).abs() - dx < 2e-4, "{row:?}");
    }
    // The times: the run's start plus the simulated time, in order.
    let journal = std::fs::read_to_string(dir.path().join("gps.journal.jsonl")).expect("journal");
    let header: serde_json::Value =
        serde_json::from_str(journal.lines().next().expect("a header")).expect("JSON");
    let started = header["started_utc"].as_str().expect("a start");
    let parse = |t: &str| {
        time::OffsetDateTime::parse(t, &time::format_description::well_known::Rfc3339)
            .expect("RFC 3339")
    };
    for row in &rows {
        let after = (parse(&row.time_utc) - parse(started)).as_seconds_f64();
        assert!((after - row.run_time_s).abs() < 0.002, "{row:?}");
    }
    // The GeoJSON: the same rows as points, at the mission's GPS points within 1 cm.
    let geojson = dir.path().join("gps.samples.geojson");
    let text = std::fs::read_to_string(&geojson).expect("GeoJSON");
    let parsed: geojson::GeoJson = text.parse().expect("GeoJSON the geojson crate reads");
    assert!(matches!(parsed, geojson::GeoJson::FeatureCollection(_)));
    let collection: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let features = collection["features"].as_array().expect("features");
    assert_eq!(features.len(), 3);
    for (feature, row) in features.iter().zip(&rows) {
        assert_eq!(feature["geometry"]["type"], "Point");
        let p = &feature["geometry"]["coordinates"];
        let (lon, lat) = (p[0].as_f64().expect("lon"), p[1].as_f64().expect("lat"));
        let gps = m.samples[row.mission_index - 1].gps.expect("given by GPS");
        let dn = (lat - gps.lat_deg) * 111_320.0;
        let de = (lon - gps.lon_deg) * 111_320.0 * gps.lat_deg.to_radians().cos();
        assert!(dn.hypot(de) < 0.01, "{row:?} at {p}");
        assert_eq!(feature["properties"]["label"], row.label.as_str());
        assert_eq!(feature["properties"]["visit"], row.visit);
    }
}

#[test]
fn a_skipped_sample_is_logged_with_why_and_without_a_stop() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (rows, _) = sim_rows("tests/bad_missions/skipped_sample.mission", dir.path(), "s", &[]);
    assert_eq!(rows.len(), 2);
    let skipped = rows.iter().find(|r| r.status == "skipped").expect("a skipped sample");
    assert!(!skipped.why.is_empty(), "{skipped:?}");
    assert_eq!((skipped.attempts, skipped.stop_x_m, skipped.lane), (0, None, None));
    assert_eq!(skipped.label, format!("sample-{}", skipped.mission_index));
    // No geo-reference: no lat/lon and no GeoJSON.
    assert!(rows.iter().all(|r| r.lat.is_none() && r.lon.is_none()));
    assert!(!dir.path().join("s.samples.geojson").exists());
}

/// Runs `mission` journaled as `m` in `dir`, then cuts its journal after its first sample
/// line, as a kill leaves it; returns the whole run's rows, the journal and the log's path.
fn run_cut_after_the_first_sample(mission: &str, dir: &Path) -> (Vec<Row>, PathBuf, PathBuf) {
    let (whole, _) = sim_rows(mission, dir, "m", &[]);
    let journal = dir.join("m.journal.jsonl");
    let text = std::fs::read_to_string(&journal).expect("journal");
    let first = text.find("{\"kind\":\"sample\"").expect("a sample line");
    let end = first + text[first..].find('\n').expect("a newline") + 1;
    std::fs::write(&journal, &text[..end]).expect("cut");
    (whole, journal, dir.join("m.samples.csv"))
}

/// A run cut after its first sample (the journal and the log cut as a kill leaves them:
/// `log_rows` rows kept, the last maybe torn) resumes into the log an uninterrupted run
/// writes, row for row.
fn resumed_log_matches(log_rows: usize, torn: bool) {
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = "missions/iowa-corn-gps.mission";
    let (whole, journal, csv_path) = run_cut_after_the_first_sample(mission, dir.path());
    let csv_text = std::fs::read_to_string(&csv_path).expect("log");
    let mut cut: String = csv_text.lines().take(1 + log_rows).map(|l| format!("{l}\n")).collect();
    if torn {
        let next = csv_text.lines().nth(1 + log_rows).expect("a row to tear");
        cut.push_str(&next[..next.len() / 2]);
    }
    std::fs::write(&csv_path, cut).expect("cut");
    let out = furrow(&["sim", mission, "--resume", journal.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(0), "{}", crate::support::stderr(&out));
    assert_eq!(read_rows(&csv_path), whole, "{log_rows} rows kept, torn: {torn}");
    let points = std::fs::read_to_string(dir.path().join("m.samples.geojson")).expect("GeoJSON");
    assert_eq!(points.matches("\"Point\"").count(), 3);
}

#[test]
fn a_resumed_run_continues_its_sample_log_without_duplicates() {
    resumed_log_matches(1, false);
    // Killed between the journal's sample line and its log row, or mid-row.
    resumed_log_matches(0, false);
    resumed_log_matches(0, true);
    // A log ahead of its journal (written by hand?) is cut back to the journal.
    resumed_log_matches(2, false);
}

#[test]
fn a_sample_log_is_never_overwritten_without_force() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("lab.csv");
    std::fs::write(&log, "the lab's own file\n").expect("write");
    let journal = dir.path().join("j.jsonl");
    let args = ["sim", "missions/demo.mission", "--journal", journal.to_str().expect("utf-8")];
    let mut with_log = args.to_vec();
    with_log.extend(["--samples", log.to_str().expect("utf-8")]);
    let out = furrow(&with_log, "");
    assert_eq!(out.status.code(), Some(4), "an output refused");
    assert!(crate::support::stderr(&out).contains("lab.csv exists; add --force"));
    assert!(!journal.exists(), "a refused run leaves no journal");
    assert_eq!(std::fs::read_to_string(&log).expect("kept"), "the lab's own file\n");
    with_log.push("--force");
    let out = furrow(&with_log, "");
    assert_eq!(out.status.code(), Some(0), "{}", crate::support::stderr(&out));
    assert_eq!(read_rows(&log).len(), 4);
}

#[test]
fn the_sample_log_names_its_mission_and_field_and_puts_the_stop_on_the_earth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (rows, _) = sim_rows("missions/iowa-corn-gps.mission", dir.path(), "gps", &[]);
    let m = crate::support::mission("missions/iowa-corn-gps.mission");
    let geo = m.field.geo().expect("geo-referenced");
    let azimuth = 1.5;
    for row in &rows {
        assert_eq!((row.mission.as_str(), row.field.as_str()), (m.name.as_str(), "iowa-corn"));
        // The stop's own place, not the plant's: its field position carried into WGS84.
        let (x, y) = (row.stop_x_m.expect("x"), row.stop_y_m.expect("y"));
        let (lat, lon) = geo.with_geo(|g| g.wgs84_from_field(x, y)).expect("geo").expect("lat");
        let (stop_lat, stop_lon) = (row.stop_lat.expect("lat"), row.stop_lon.expect("lon"));
        let dn = (stop_lat - lat) * 111_320.0;
        let de = (stop_lon - lon) * 111_320.0 * lat.to_radians().cos();
        assert!(dn.hypot(de) < 0.001, "{row:?}");
        assert_ne!((row.lat, row.lon), (row.stop_lat, row.stop_lon), "the plant is elsewhere");
        // Facing along the rows: the rows' azimuth up, its opposite down (within the grid's
        // convergence and the stop's own heading error).
        let bearing = row.stop_bearing_deg.expect("a bearing");
        assert!((0.0..360.0).contains(&bearing), "{bearing}");
        let along = if row.heading.as_deref() == Some("up") { azimuth } else { azimuth + 180.0 };
        let off = (bearing - along + 540.0).rem_euclid(360.0) - 180.0;
        assert!(off.abs() < 2.0, "{bearing} against {along}: {row:?}");
    }
    // Without a geo-reference, names but no place on the earth.
    let (plain, _) = sim_rows("missions/demo.mission", dir.path(), "demo", &[]);
    assert!(plain.iter().all(|r| r.field == "demo-8" && r.mission == "demo"));
    assert!(plain.iter().all(|r| r.stop_lat.is_none() && r.stop_bearing_deg.is_none()));
}

#[test]
fn a_sample_log_of_an_older_furrow_is_resumed_with_every_column() {
    // A log begun before the mission, field and stop-position columns: resumed, it is
    // rewritten with every column, its old row kept as it was (new columns empty).
    let dir = tempfile::tempdir().expect("tempdir");
    let mission = "missions/iowa-corn-gps.mission";
    let (whole, journal, csv_path) = run_cut_after_the_first_sample(mission, dir.path());
    let mut reader = csv::Reader::from_path(&csv_path).expect("log");
    let mut old = csv::Writer::from_writer(Vec::new());
    let older = COLUMNS.iter().position(|c| *c == "mission").expect("the new columns");
    old.write_record(&COLUMNS[..older]).expect("header");
    let first_row = reader.records().next().expect("a row").expect("a record");
    old.write_record(first_row.iter().take(older)).expect("row");
    std::fs::write(&csv_path, old.into_inner().expect("bytes")).expect("an older log");
    let out = furrow(&["sim", mission, "--resume", journal.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(0), "{}", crate::support::stderr(&out));
    let rows = read_rows(&csv_path);
    let mut expected = whole.clone();
    expected[0].mission.clear();
    expected[0].field.clear();
    (expected[0].stop_lat, expected[0].stop_lon, expected[0].stop_bearing_deg) = (None, None, None);
    assert_eq!(rows, expected);
}
