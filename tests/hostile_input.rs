//! Hostile-size input to missions and fields (issue 13): very long lines, very many samples
//! and errors, deep nesting, huge polygons, endless files. Each gets an answer, never a
//! panic, and the work grows with the input, not with its square (the figures are in
//! `benches/missions.rs`; these tests check the answers at sizes that used to take seconds).

use std::fmt::Write as _;
use std::path::Path;

use furrow::field::{Field, FieldErrorKind};
use furrow::mission::{self, MissionErrorKind, Source};
use miette::{GraphicalReportHandler, GraphicalTheme};

use crate::support::{furrow, stderr};

const FIELD: &str = "name: f\nrows: 6\nrow_spacing_m: 0.76\nrow_length_m: 100.0\n";

/// What `furrow check` prints for a mission's text (without colour, unwrapped).
fn rendered(path: &str, text: &str) -> String {
    let checked = mission::check(Source::new(path, text));
    mission::render(&checked.source, &checked.diagnostics, false, None)
}

/// A field error as the CLI draws it.
fn field_diagnostic(yaml: &str) -> (FieldErrorKind, String) {
    let error = Field::from_yaml_str(yaml, "fields/big.yaml").expect_err("the field is bad");
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, &error)
        .expect("renders");
    (error.kind, out)
}

#[test]
fn regression_miette_panics_past_column_65535() {
    // A 65,536-character key, in YAML (yaml-rust2 takes keys of at most 1,024 characters,
    // and says so where the key ends).
    let key = "k".repeat(65_536);
    let out = rendered("m.yaml", &format!("mission: m\nfield: demo-8\n{key}: 1\n"));
    assert!(out.contains("[m.yaml:3:65537]") && out.contains("not valid YAML"), "{out:.300}");
    assert!(out.lines().all(|l| l.len() < 1000), "the snippet is cut around the key");
    // An error after 65,536 spaces, in the mission language.
    let spaces = " ".repeat(65_536);
    let text = format!("mission \"m\" on field \"demo-8\"\n{spaces}bogus\n");
    let out = rendered("m.mission", &text);
    assert!(out.contains("[m.mission:2:65537]") && out.contains("bogus"), "{out}");
    assert!(out.contains('…'), "the cut is marked: {out}");
    // The same in field files: an unknown key and a bad value far to the right.
    let (kind, out) = field_diagnostic(&format!("{FIELD}{key}: 1\n"));
    assert!(matches!(kind, FieldErrorKind::Yaml { .. }), "{kind:?}");
    assert!(
        out.contains("[fields/big.yaml:5:65537]") && out.contains("expected ':'"),
        "{out:.300}"
    );
    let text = format!("name: f\nrows: {spaces}six\nrow_spacing_m: 0.76\nrow_length_m: 1\n");
    let (kind, out) = field_diagnostic(&text);
    assert!(matches!(kind, FieldErrorKind::Yaml { .. }), "{kind:?}");
    assert!(out.contains("[fields/big.yaml:2:65543]") && out.contains("six"), "{out}");
}

#[test]
fn regression_miette_panics_past_column_65535_in_the_cli() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("wide.yaml");
    let key = "k".repeat(70_000);
    std::fs::write(&path, format!("mission: m\nfield: demo-8\n{key}: 1\n")).expect("written");
    let out = furrow(&["check", path.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(1), "{:.500}", stderr(&out));
    assert!(stderr(&out).contains("wide.yaml:3:70001]"), "{:.500}", stderr(&out));
}

/// `n` distinct samples on demo-8 (rows 1..=8, rows 40 m long), in both syntaxes.
fn many_samples(n: usize) -> (String, String) {
    let mut dsl =
        String::from("mission \"many\" on field \"demo-8\"\nstart at lane 1, 0 m, heading up\n");
    let mut yaml = String::from(
        "mission: many\nfield: demo-8\nstart: { lane: 1, y_m: 0.0, heading: up }\nsamples:\n",
    );
    for i in 0..n {
        let (row, y_mm) = (i % 8 + 1, i / 8);
        let y = format!("{}.{:03}", y_mm / 1000, y_mm % 1000);
        writeln!(dsl, "sample row {row} at {y} m").expect("string");
        writeln!(yaml, "  - {{ row: {row}, y_m: {y} }}").expect("string");
    }
    (dsl, yaml)
}

#[test]
fn regression_yaml_span_lookup_rescans_the_file_per_node() {
    // 20,000 samples took 30 s in YAML (a scan of the file per node); both syntaxes now
    // say the same, and the spans still point where they should.
    let (dsl, mut yaml) = many_samples(20_000);
    let a = mission::check(Source::new("m.mission", dsl)).mission.expect("clean DSL");
    let b = mission::check(Source::new("m.yaml", yaml.clone())).mission.expect("clean YAML");
    assert_eq!(a.samples.len(), 20_000);
    assert_eq!(a, b);
    yaml.push_str("  - { row: 1, y_m: 0.000, label: \"é twice\" }\n");
    let checked = mission::check(Source::new("m.yaml", yaml.clone()));
    let [d] = checked.diagnostics.as_slice() else { panic!("{:?}", checked.diagnostics) };
    assert_eq!(
        d.kind,
        MissionErrorKind::DuplicateSample { row: 1, y_m: 0.0, first_line: 5 },
        "the first sample of the list is on line 5"
    );
    assert_eq!(d.span.offset, yaml.rfind("{ row: 1, y_m: 0.000, label").expect("there"));
    assert_eq!(checked.source.line_col(d.span.offset), (20_005, 5));
}

#[test]
fn regression_duplicate_sample_search_is_quadratic() {
    // Every sample given twice: each second one is found, and its first named by line.
    let (dsl, _) = many_samples(20_000);
    let body: String = dsl.lines().skip(2).map(|l| format!("{l}\n")).collect();
    let text = format!("{dsl}{body}");
    let checked = mission::check(Source::new("m.mission", text));
    assert_eq!(checked.diagnostics.len(), 20_000);
    for (i, d) in checked.diagnostics.iter().enumerate() {
        let MissionErrorKind::DuplicateSample { first_line, .. } = d.kind else { panic!("{d:?}") };
        assert_eq!(first_line, i + 3);
    }
    // -0 m and 0 m are the same place.
    let text = "mission \"m\" on field \"demo-8\"\nsample row 2 at 0 m\nsample row 2 at -0 m\n";
    let checked = mission::check(Source::new("m.mission", text));
    assert!(
        checked
            .diagnostics
            .iter()
            .any(|d| matches!(d.kind, MissionErrorKind::DuplicateSample { .. })),
        "{:?}",
        checked.diagnostics
    );
}

#[test]
fn regression_each_rendered_error_rescans_the_source() {
    // 20,000 bad lines: each diagnostic is drawn from a window of the file, with its own
    // line number.
    let mut text = String::from("mission \"m\" on field \"demo-8\"\n");
    for _ in 0..20_000 {
        text.push_str("sampel row 3 at 4 m\n");
    }
    let out = rendered("bad.mission", &text);
    // And one more: the mission says nothing of where to start.
    assert_eq!(out.matches("[bad.mission:").count(), 20_001);
    assert!(out.contains("[bad.mission:2:1]") && out.contains("[bad.mission:20001:1]"));
    assert!(out.contains("20001 │ sampel row 3 at 4 m"), "the line is shown");
}

#[test]
fn regression_check_dev_zero_reads_without_bound() {
    let checked = mission::check_file(Path::new("/dev/zero"));
    let [d] = checked.diagnostics.as_slice() else { panic!("{:?}", checked.diagnostics) };
    assert_eq!(d.kind, MissionErrorKind::TooLarge { limit_bytes: 64 * 1024 * 1024 });
    let out = furrow(&["check", "/dev/zero"], "");
    assert_eq!(out.status.code(), Some(1));
    let text = stderr(&out);
    assert!(text.contains("/dev/zero") && text.contains("larger than 64 MB"), "{text}");
    assert!(text.contains("split the mission"), "says the fix: {text}");
    // A regular file over the limit is refused from its size, unread.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("huge.yaml");
    let file = std::fs::File::create(&path).expect("created");
    file.set_len(64 * 1024 * 1024 + 1).expect("sparse file");
    let checked = mission::check_file(&path);
    assert!(matches!(checked.diagnostics[0].kind, MissionErrorKind::TooLarge { .. }));
    let e = Field::load(&path).expect_err("too large");
    assert!(matches!(e.kind, FieldErrorKind::TooLarge { .. }), "{e:?}");
    assert!(e.to_string().contains("huge.yaml") && e.to_string().contains("64 MB"), "{e}");
    let e = Field::load(Path::new("/dev/zero")).expect_err("too large");
    assert!(matches!(e.kind, FieldErrorKind::TooLarge { .. }), "{e:?}");
}

#[test]
fn regression_deep_nested_field_takes_quadratic_time() {
    let text = format!("{FIELD}alleys: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    let (kind, out) = field_diagnostic(&text);
    assert_eq!(kind, FieldErrorKind::TooDeep { max_depth: 128 });
    assert!(out.contains("[fields/big.yaml:5:137]"), "{out}");
    // Missions: yaml-rust2 stops at 256 levels; the answer is an error, not a crash.
    let text = format!(
        "mission: m\nfield: demo-8\nsamples: {}{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let out = rendered("deep.yaml", &text);
    assert!(out.contains("not valid YAML") && out.contains("[deep.yaml:3:"), "{out:.500}");
}

#[test]
fn regression_obstacle_of_100000_corners_takes_quadratic_time() {
    let corners = |n: usize| {
        let c: Vec<String> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                format!("[{:.9}, {:.9}]", 2.0 + a.cos(), -3.0 + 0.5 * a.sin())
            })
            .collect();
        format!("{FIELD}obstacles:\n  - name: pond\n    polygon: [{}]\n", c.join(", "))
    };
    let field = Field::from_yaml_str(&corners(10_000), "fields/big.yaml").expect("simple");
    assert_eq!(field.obstacles()[0].polygon.exterior().0.len(), 10_001);
    let (kind, out) = field_diagnostic(&corners(100_000));
    assert!(matches!(kind, FieldErrorKind::ObstacleCorners { corners: 100_000, max: 10_000, .. }));
    assert!(out.contains("simplify the outline"), "{out}");
}
