//! Missions end to end: the example missions compile and every plan of their programs passes
//! the validator; YAML and DSL say the same thing; broken missions get the diagnostics in
//! the snapshots; `nearest` matches brute force; no input makes the parsers panic.

use std::path::{Path, PathBuf};

use furrow::mission::{self, Checked, Mission, Order, Sample, Source};
use furrow::planner::{Destination, Goal, Heading, LanePose, validate_to};
use furrow::program::{self, Outcome, Program};
use proptest::prelude::*;

use crate::support::{ROOT, furrow, shipped, stderr};

/// A mission file's path relative to the repository root (the tests' working directory),
/// so that diagnostics and snapshots name it the same way on every machine.
fn relative(path: &Path) -> PathBuf {
    path.strip_prefix(ROOT).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

fn checked(path: &str) -> Checked {
    mission::check_file(Path::new(path))
}

fn mission(path: &str) -> Mission {
    let c = checked(path);
    c.mission.unwrap_or_else(|| panic!("{path} has errors: {:#?}", c.diagnostics))
}

/// Every planned trip of `program` replays on the field, each from where the last ended.
fn assert_valid(mission: &Mission, program: &Program) {
    let mut at = mission.start;
    for step in &program.steps {
        if let Outcome::Planned(trip) = &step.outcome {
            let dest = Destination::Sample(Goal { row: step.row, y_m: step.y_m });
            let length = validate_to(&mission.field, &mission.robot, at, dest, &trip.plan)
                .unwrap_or_else(|v| panic!("{}: sample {}: {v}", mission.name, step.sample + 1));
            assert!((length - trip.length_m).abs() < 1e-6);
            let phases: f64 = trip.phases.iter().map(|p| p.length_m()).sum();
            assert!((phases - trip.length_m).abs() < 1e-6, "phases add up to the plan");
            at = trip.end;
        }
    }
    if let Some(trip) = &program.finish {
        let home = match mission.finish {
            mission::Finish::Start => mission.start,
            mission::Finish::Pose(p) => p,
            mission::Finish::Stay => panic!("a finish trip for `finish stay`"),
        };
        validate_to(&mission.field, &mission.robot, at, Destination::Pose(home), &trip.plan)
            .expect("the finish trip replays");
    }
}

#[test]
fn example_missions_compile_and_validate() {
    let mut seen = 0;
    for path in crate::support::example_missions() {
        let path = relative(&path);
        let c = mission::check_file(&path);
        assert!(c.diagnostics.is_empty(), "{}: {:#?}", path.display(), c.diagnostics);
        let m = c.mission.expect("a clean mission");
        let p = program::compile(&m);
        assert_eq!(p.totals.planned, m.samples.len(), "{}: every sample planned", path.display());
        assert_valid(&m, &p);
        seen += 1;
    }
    assert!(seen >= 4, "at least four example missions");
}

#[test]
fn yaml_and_dsl_say_the_same() {
    let yaml = mission("missions/iowa-corn.yaml");
    let dsl = mission("missions/iowa-corn.mission");
    assert_eq!(yaml, dsl);
    assert_eq!(yaml.samples.len(), 9, "the range 40..44 is five samples");
    assert_eq!(yaml.samples[2].planner, Some(furrow::planner::PlannerKind::Heuristic));
}

#[test]
fn broken_missions_get_clear_diagnostics() {
    // One file per problem; the snapshot is what `furrow check` tells the operator.
    insta::glob!("bad_missions/*.{mission,yaml}", |path| {
        let path = relative(path);
        let out = furrow(&["check", path.to_str().expect("utf-8")], "");
        let code = out.status.code().expect("exit code");
        assert!(
            code == 1 || code == 2,
            "{}: a broken mission exits 1 or 2, not {code}",
            path.display()
        );
        let text = stderr(&out);
        assert!(
            text.contains(&format!("[{}:", path.display())),
            "{}: names the file and place",
            path.display()
        );
        insta::assert_snapshot!(format!("exit {code}\n{text}"));
    });
}

#[test]
fn check_exit_codes() {
    let clean = furrow(&["check", "missions/demo.mission", "missions/iowa-corn.yaml"], "");
    assert_eq!(clean.status.code(), Some(0), "{}", stderr(&clean));
    assert!(stderr(&clean).is_empty());
    let warned = furrow(&["check", "tests/bad_missions/skipped_sample.mission"], "");
    assert_eq!(warned.status.code(), Some(2));
    let broken =
        furrow(&["check", "missions/demo.mission", "tests/bad_missions/many_errors.mission"], "");
    assert_eq!(broken.status.code(), Some(1));
    assert!(stderr(&broken).contains("error: tests/bad_missions/many_errors.mission: 9 errors"));
    let missing = furrow(&["check", "no/such.mission"], "");
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("cannot read the mission"));
}

#[test]
fn plan_prints_the_program() {
    let out = furrow(&["plan", "missions/demo.mission"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = crate::support::stdout(&out);
    assert!(text.starts_with("mission demo on field demo-8"), "{text}");
    assert!(
        text.contains("[MPC]")
            && text.contains("[PID]")
            && text.contains("sample row 3 at 12 m \"plot-1\"")
    );
    assert!(
        text.trim_end().lines().last().expect("summary").starts_with("4 samples: 4 planned;"),
        "{text}"
    );
    let out = furrow(&["plan", "missions/iowa-corn.yaml", "--json"], "");
    let program: serde_json::Value =
        serde_json::from_str(&crate::support::stdout(&out)).expect("JSON program");
    assert_eq!(program["totals"]["planned"], 9);
    assert_eq!(program["steps"][0]["outcome"], "planned");
    assert_eq!(program["steps"][0]["phases"][0]["phase"], "SwitchLane");
    assert_eq!(program["steps"][0]["phases"][0]["at"]["kind"], "bottom");
    let out = furrow(&["plan", "tests/bad_missions/skipped_sample.mission"], "");
    assert_eq!(out.status.code(), Some(2));
    let text = crate::support::stdout(&out);
    assert!(text.contains("2 samples: 1 planned, 1 skipped (row 4 at 45 m)"), "{text}");
}

/// The greedy order by brute force: at every step plan every remaining sample and take the
/// cheapest in the mission's cost, ties to the one listed first.
fn brute_force_nearest(mission: &Mission) -> Vec<usize> {
    let planner = mission.planner.build_for(&mission.field, &mission.robot, mission.cost);
    let model = furrow::timing::TimeModel::of(&mission.robot);
    let mut at = mission.start;
    let mut remaining: Vec<usize> = (0..mission.samples.len()).collect();
    let mut order = Vec::new();
    while !remaining.is_empty() {
        let mut best: Option<(usize, f64, LanePose)> = None;
        for (pos, &i) in remaining.iter().enumerate() {
            let s = &mission.samples[i];
            let planned = planner.plan_to(at, Destination::Sample(Goal { row: s.row, y_m: s.y_m }));
            if let Ok(plan) = planned {
                let cost = furrow::program::plan_cost(mission, &model, at, &plan);
                if best.is_none_or(|(_, c, _)| cost < c) {
                    best = Some((pos, cost, plan_end(at, &plan)));
                }
            }
        }
        let Some((pos, _, end)) = best else { break };
        order.push(remaining.remove(pos));
        at = end;
    }
    order
}

fn plan_end(start: LanePose, plan: &furrow::planner::Plan) -> LanePose {
    plan.legs.iter().fold(start, |_, leg| match *leg {
        furrow::planner::Leg::Drive { lane, to_y_m: to_y, heading, .. } => {
            LanePose { lane, y_m: to_y, heading }
        }
        furrow::planner::Leg::Cross { y_m: y, to_lane, heading, .. } => {
            LanePose { lane: to_lane, y_m: y, heading }
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn nearest_order_matches_brute_force(
        samples in proptest::collection::vec((1u32..=48, 0u32..=36), 1..9),
        lane in 0u32..=48,
        up in any::<bool>(),
    ) {
        let field = shipped("iowa-corn");
        let mut m = mission("missions/iowa-corn.yaml");
        m.order = Order::Nearest;
        m.start = LanePose { lane, y_m: 0.0, heading: if up { Heading::Up } else { Heading::Down } };
        m.samples = samples
            .into_iter()
            .map(|(row, y)| Sample { row, y_m: f64::from(y) * 5.0, label: None, planner: None, gps: None })
            .filter(|s| furrow::planner::Goal { row: s.row, y_m: s.y_m }.arm_lanes(&field).any(|(l, _)| field.block_at(l, s.y_m).is_none()))
            .collect();
        let program = program::compile(&m);
        let order: Vec<usize> = program.steps.iter().map(|s| s.sample).collect();
        prop_assert_eq!(order, brute_force_nearest(&m));
        assert_valid(&m, &program);
    }

    #[test]
    fn no_bytes_make_the_parsers_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        for name in ["fuzz.mission", "fuzz.yaml"] {
            let c = mission::check(Source::new(name, text.clone()));
            if let Some(m) = c.mission {
                program::compile(&m);
            }
        }
    }

    #[test]
    fn no_token_soup_makes_the_parsers_panic(tokens in proptest::collection::vec(token(), 0..60)) {
        let text = tokens.concat();
        for name in ["soup.mission", "soup.yaml"] {
            let c = mission::check(Source::new(name, text.clone()));
            let _ = mission::render(&c.source, &c.diagnostics, false, Some(80));
            if let Some(m) = c.mission {
                program::compile(&m);
            }
        }
    }
}

/// Words, numbers and punctuation of both syntaxes, so that the soup often gets deep into
/// the grammar before it breaks.
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "mission",
            "on",
            "field",
            "\"paper-65\"",
            "\"demo-8\"",
            "planner",
            "astar",
            "heuristic",
            "robot",
            "speed",
            "turn",
            "m/s",
            "s",
            "m",
            "deg",
            "start",
            "at",
            "lane",
            "heading",
            "up",
            "down",
            "order",
            "as",
            "listed",
            "nearest",
            "unreachable",
            "skip",
            "abort",
            "finish",
            "stay",
            "sample",
            "row",
            "rows",
            "..",
            "using",
            "N",
            "W",
            ",",
            "\n",
            " ",
            "#",
            "\"",
            ":",
            "{",
            "}",
            "[",
            "]",
            "- ",
            "mission:",
            "field:",
            "start:",
            "samples:",
            "row:",
            "y_m:",
            "lane:",
            "rows:",
            "lat:",
            "lon:",
            "\t",
            "é",
            "&a",
            "*a",
            "!tag",
        ])
        .prop_map(String::from),
        (-100i64..300).prop_map(|n| n.to_string()),
        (-1e3f64..1e3).prop_map(|x| format!("{x:.2}")),
    ]
}

#[test]
fn gps_positions_snap_to_lanes_and_rows() {
    let yaml = mission("missions/iowa-corn-gps.yaml");
    assert_eq!(yaml, mission("missions/iowa-corn-gps.mission"), "both syntaxes say the same");
    assert_eq!(yaml.start, LanePose { lane: 4, y_m: 0.0, heading: Heading::Up });
    let got: Vec<(u32, f64, f64)> =
        yaml.samples.iter().map(|s| (s.row, s.y_m, s.gps.expect("a GPS sample").snap_m)).collect();
    // The survey points were placed 3 cm east of row 12, 5 cm west of row 30, on row 21.
    for ((row, y, snap), (want_row, want_y, want_snap)) in
        got.into_iter().zip([(12, 45.2, 0.03), (30, 120.0, 0.05), (21, 12.0, 0.0)])
    {
        assert_eq!((row, y), (want_row, want_y));
        assert!((snap - want_snap).abs() < 1e-3, "row {row}: snapped {snap} m");
    }
}

#[test]
fn geojson_puts_the_path_on_the_earth() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("path.geojson");
    let out = furrow(
        &["plan", "missions/iowa-corn-gps.yaml", "--geojson", file.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let read = |path: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).expect("written")).expect("JSON")
    };
    let points = read(&file);
    assert_eq!(points["type"], "FeatureCollection");
    let features = points["features"].as_array().expect("features");
    assert_eq!(features.len(), 1 + 3, "start and three samples");
    // plan_geojson_sample_points_carry_their_visit_number: the order the robot takes them,
    // beside the mission's index.
    let program = furrow::program::compile(&crate::support::mission("missions/iowa-corn-gps.yaml"));
    for (k, (feature, step)) in features[1..].iter().zip(&program.steps).enumerate() {
        assert_eq!(feature["properties"]["visit"], k + 1, "{feature}");
        assert_eq!(feature["properties"]["index"], step.sample + 1, "{feature}");
    }
    // The start is where the mission's GPS start was (to the millimetre it was rounded to).
    let start = &features[0]["geometry"]["coordinates"];
    assert!((start[0].as_f64().expect("lon") + 93.77396788).abs() < 1e-7, "{start}");
    assert!((start[1].as_f64().expect("lat") - 42.02029959).abs() < 1e-7, "{start}");
    let path = read(&dir.path().join("path.path.geojson"));
    let trips = path["features"].as_array().expect("features");
    assert!(!trips.is_empty());
    // Every corner of the path is in the field (within 200 m of its origin).
    for trip in trips {
        assert_eq!(trip["geometry"]["type"], "LineString");
        for corner in trip["geometry"]["coordinates"].as_array().expect("coordinates") {
            assert!((corner[1].as_f64().expect("lat") - 42.0203).abs() < 0.002, "{corner}");
        }
    }
    let none = dir.path().join("none.geojson");
    let no_geo =
        furrow(&["plan", "missions/demo.mission", "--geojson", none.to_str().expect("utf-8")], "");
    assert_eq!(no_geo.status.code(), Some(1));
    assert!(stderr(&no_geo).contains("field demo-8 has no geo-reference"));
}

#[test]
fn regression_geojson_mixes_geometry_types_and_has_float_noise() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("m.geojson");
    let out = furrow(
        &["plan", "missions/iowa-corn-gps.yaml", "--geojson", file.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    for (name, kind) in [("m.geojson", "Point"), ("m.path.geojson", "LineString")] {
        let text = std::fs::read_to_string(dir.path().join(name)).expect("written");
        let value: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        for f in value["features"].as_array().expect("features") {
            assert_eq!(f["geometry"]["type"], kind, "{name}: one geometry type a file");
            for (key, v) in f["properties"].as_object().expect("properties") {
                if let Some(x) = v.as_f64() {
                    assert_eq!((x * 1e3).round() / 1e3, x, "{name}: {key} = {x} is not rounded");
                }
            }
        }
    }
    // Written again only with --force.
    let again = furrow(
        &["plan", "missions/iowa-corn-gps.yaml", "--geojson", file.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(again.status.code(), Some(4), "{}", stderr(&again));
    assert!(stderr(&again).contains("--force"));
}

/// `furrow check FILE` of a catalogue file: its exit code and what it printed.
fn check_output(file: &str) -> (i32, String) {
    let out = furrow(&["check", &format!("tests/bad_missions/{file}")], "");
    (out.status.code().expect("exit code"), stderr(&out))
}

#[test]
fn regression_robot_numbers_out_of_range_are_errors() {
    let (code, text) = check_output("robot_out_of_range.yaml");
    assert_eq!(code, 1, "{text}");
    for key in ["`track_m` is 1e12;", "`length_m`", "`speed_mps` is 1e-300;", "`yaw_rate_dps`"] {
        assert!(text.contains(key), "{key}: {text}");
    }
    assert!(text.contains("a field robot's track is 0.3 to 5 m"), "{text}");
    let (code, text) = check_output("robot_wheels_overlap.mission");
    assert_eq!(code, 1);
    assert!(text.contains("wider than the track"), "{text}");
}

#[test]
fn regression_bom_is_accepted() {
    for (name, text) in [
        (
            "bom.yaml",
            "\u{feff}mission: bom\nfield: demo-8\nstart: { lane: 1, y_m: 0.0, heading: up }\nsamples:\n  - { row: 3, y_m: 12.0 }\n",
        ),
        (
            "bom.mission",
            "\u{feff}mission \"bom\" on field \"demo-8\"\nstart at lane 1, 0 m, heading up\nsample row 3 at 12 m\n",
        ),
    ] {
        let c = mission::check(Source::new(name, text));
        assert!(c.diagnostics.is_empty(), "{name}: {:#?}", c.diagnostics);
        assert_eq!(c.mission.expect("clean").name, "bom");
    }
    let field = "\u{feff}name: bom\nrows: 3\nrow_spacing_m: 1.0\nrow_length_m: 10.0\n";
    assert!(furrow::field::Field::from_yaml_str(field, "bom.yaml").is_ok());
}

#[test]
fn regression_nul_byte_is_not_a_missing_start() {
    let (code, text) = check_output("nul_byte.mission");
    assert_eq!(code, 1);
    assert!(!text.contains("does not say where the robot starts"), "{text}");
    assert!(text.contains("`\\u{0}at`"), "the NUL is shown escaped: {text}");
}

#[test]
fn regression_sample_with_row_and_gps_is_not_missing_row() {
    let (_, text) = check_output("sample_row_and_gps.yaml");
    assert!(!text.contains("missing `row`"), "{text}");
    assert!(text.contains("gives both `row` and `lat` and `lon`"), "{text}");
    assert!(text.contains("missing `lon`"), "{text}");
}

#[test]
fn regression_second_mission_line_does_not_win() {
    let (code, text) = check_output("second_mission_line.mission");
    assert_eq!(code, 1);
    assert!(text.contains("the `mission` line is given twice"), "{text}");
    let text = "mission \"first\" on field \"demo-8\"\nmission \"second\" on field \"paper-65\"\n";
    let (raw, _) = mission::parse(&Source::new("t.mission", text));
    assert_eq!(raw.expect("raw").name.expect("a name").value, "first");
}

#[test]
fn regression_second_yaml_document_is_an_error() {
    let (code, text) = check_output("second_document.yaml");
    assert_eq!(code, 1);
    assert!(text.contains("second YAML document") && text.contains(":7:1]"), "{text}");
}

#[test]
fn regression_cr_line_endings_count_lines() {
    let (code, text) = check_output("cr_line_endings.mission");
    assert_eq!(code, 1);
    assert!(text.contains("cr_line_endings.mission:4:"), "{text}");
}

#[test]
fn regression_samples_null_says_empty() {
    let (_, text) = check_output("samples_null.yaml");
    assert!(!text.contains("not ``"), "{text}");
    assert!(text.contains("should be a list of samples, but nothing is given"), "{text}");
}

#[test]
fn regression_field_not_a_field_file_is_not_quoted() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("secret"), "root:x:0:0:root:/root:/bin/bash\nhunter2\n")
        .expect("written");
    let mission = dir.path().join("m.yaml");
    std::fs::write(
        &mission,
        "mission: m\nfield: ./secret\nstart: { lane: 1, y_m: 0.0, heading: up }\nsamples: []\n",
    )
    .expect("written");
    let out = furrow(&["check", mission.to_str().expect("utf-8")], "");
    let text = stderr(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(text.contains("is not a field file"), "{text}");
    assert!(!text.contains("root:x") && !text.contains("hunter2"), "{text}");
    let out = furrow(&["plan", "--field", dir.path().join("secret").to_str().expect("utf-8")], "");
    assert!(!stderr(&out).contains("hunter2"), "{}", stderr(&out));
}

#[test]
fn regression_field_errors_through_check_name_the_field_file_line() {
    let (code, text) = check_output("field_unknown_keys.mission");
    assert_eq!(code, 1);
    assert!(text.contains("fields/typo.yaml is broken at line 4"), "{text}");
    assert!(text.contains("did you mean `row_spacing_m`?"), "{text}");
    assert!(text.contains("`colour`"), "every unknown key: {text}");
    let (_, text) = check_output("field_bad_values.mission");
    for what in
        ["`row_spacing_m` is 1e308", "`row_length_m` is -100", "`headland_m` is 0", "EPSG:99999999"]
    {
        assert!(text.contains(what), "{what}: {text}");
    }
}

#[test]
fn regression_geographic_crs_is_refused() {
    let (code, text) = check_output("field_geographic_crs.mission");
    assert_eq!(code, 1);
    assert!(text.contains("not a projected CRS"), "{text}");
    assert!(text.contains("EPSG:32615 (UTM zone 15N)"), "{text}");
}

#[test]
fn regression_gps_far_from_the_field_says_so() {
    let (code, text) = check_output("gps_far_from_field.yaml");
    assert_eq!(code, 1);
    assert!(text.contains("m outside the field"), "{text}");
    assert!(!text.contains("299.99955"), "{text}");
}

#[test]
fn regression_missing_field_lists_every_shipped_field_once() {
    let (_, text) = check_output("field_name_near_miss.yaml");
    assert!(text.contains("did you mean \"yard-12\"?"), "{text}");
    assert!(text.contains("(paper-65, iowa-corn, demo-8, yard-12)"), "{text}");
    let help = text.lines().find(|l| l.contains("looked for")).expect("help");
    assert_eq!(help.matches("tests/bad_missions/fields/yard-13.yaml").count(), 1, "{help}");
    let c = mission::check(Source::new(
        "m.yaml",
        "mission: m\nfield: nowhere\nstart: { lane: 1, y_m: 0.0, heading: up }\n",
    ));
    let help = c.diagnostics[0].kind.help().expect("help");
    assert_eq!(help.matches("fields/nowhere.yaml").count(), 2, "here and one folder up: {help}");
}

#[test]
fn regression_control_characters_are_refused_and_never_printed() {
    for file in ["control_characters.yaml", "control_characters.mission"] {
        let (code, text) = check_output(file);
        assert_eq!(code, 1, "{file}: {text}");
        assert!(text.contains("control character U+"), "{file}: {text}");
    }
    let out = furrow(&["plan", "tests/bad_missions/control_characters.yaml"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(!out.stdout.contains(&0x1b) && !out.stdout.contains(&0x07));
}

#[test]
fn a_gps_point_in_the_wrong_hemisphere_is_hinted_at_where_flipping_lands_it_in_the_field() {
    // Once "10680700 m outside the field" with no hint, and a false "no sample is
    // labelled" for the sequence naming it.
    let iowa = shipped("iowa-corn");
    let geo = iowa.geo().expect("geo-referenced").geo().expect("PROJ sets up");
    let (length, headland) = (iowa.row_length_m(), iowa.headland_m());
    let check = |y_m: f64| {
        let (lat, lon) = geo.wgs84_from_field(3.0 * 0.76, y_m).expect("converts");
        // The longitude typed east: its sign flipped.
        let text = format!(
            "mission \"m\" on field \"iowa-corn\"\nstart at lane 4, 0 m, heading up\nsample at {lat:.9} N, {:.9} E as \"gps-7\"\nsequence \"gps-7\"\n",
            -lon
        );
        let c = mission::check(Source::new("m.mission", text));
        let kinds: Vec<_> = c.diagnostics.iter().map(|d| d.kind.clone()).collect();
        assert_eq!(kinds.len(), 1, "{kinds:#?}");
        let help = kinds[0].help().expect("help");
        assert!(kinds[0].to_string().contains("m outside the field"), "{}", kinds[0]);
        help.contains("is a sign or a hemisphere (N/S, E/W) flipped?")
    };
    // The rule's edges: flipped onto the rows or the headland is hinted; beyond it, not.
    assert!(check(length / 2.0));
    assert!(check(length + headland - 0.5));
    assert!(!check(length + headland + 0.5));
}
