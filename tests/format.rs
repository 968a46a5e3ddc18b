//! `furrow fmt` and `furrow convert`: the canonical layout is idempotent and keeps every
//! comment; the parser reads back what the formatter writes; a conversion round trip gives
//! an equal mission; a file with syntax errors is never rewritten.

use std::path::Path;

use furrow::mission::dsl;
use furrow::mission::{self, Source};
use proptest::prelude::*;

use crate::support::{furrow, stderr, stdout};

/// The statements of a parsed file, without spans (the formatter moves text around).
fn statements(text: &str) -> Vec<String> {
    let (file, errors) = dsl::parse(&Source::new("t.mission", text));
    assert!(errors.is_empty(), "{text}\n{errors:#?}");
    file.lines
        .iter()
        .filter_map(|l| l.statement.as_ref())
        .map(|s| dsl::statement_text(&s.value))
        .collect()
}

fn comments(text: &str) -> Vec<String> {
    let (file, _) = dsl::parse(&Source::new("t.mission", text));
    file.lines.iter().filter_map(|l| l.comment.clone()).map(|c| c.trim_end().to_string()).collect()
}

/// A random line of the mission language, written loosely: extra spaces, optional comment.
fn line() -> impl Strategy<Value = String> {
    let pad = || prop::sample::select(vec![" ", "  ", "\t", " \t "]);
    let n = || (0u32..300).prop_map(|x| x.to_string());
    let y = || (0u32..2070).prop_map(|x| format!("{}", f64::from(x) / 10.0));
    let stmt = prop_oneof![
        (pad(), n(), y()).prop_map(|(p, r, y)| format!("sample{p}row {r} at {y}{p}m")),
        (pad(), n(), n(), y())
            .prop_map(|(p, a, b, y)| format!("sample rows{p}{a}..{b} at {y} m as \"plot {a}\"")),
        (pad(), n(), y()).prop_map(|(p, l, y)| format!("start{p}at lane {l},{p}{y} m, heading up")),
        pad().prop_map(|p| format!("planner{p}astar")),
        pad().prop_map(|p| format!("order{p}as{p}listed")),
        pad().prop_map(|p| format!("order{p}fastest")),
        pad().prop_map(|p| format!("cost{p}length")),
        Just("on unreachable abort".to_string()),
        (pad(), 0u32..11).prop_map(|(p, n)| format!("on sample failure{p}retry {n}{p}then abort")),
        Just("finish at start".to_string()),
        (y(),).prop_map(|(y,)| format!("robot speed {y} m/s,turn 8 s")),
        (y(), y()).prop_map(|(a, b)| format!("sample at {a} N, {b} W using heuristic")),
        Just("mission \"m \\\"q\\\"\" on field \"paper-65\"".to_string()),
        Just(String::new()),
    ];
    let comment =
        prop::option::of(prop::sample::select(vec!["# note", "#x", "#   spaced  ", "# é ü"]));
    (pad(), stmt, comment).prop_map(|(p, s, c)| match c {
        Some(c) if s.is_empty() => c.to_string(),
        Some(c) => format!("{p}{s}{p}{c}"),
        None => format!("{p}{s}"),
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn formatting_is_idempotent_and_keeps_meaning_and_comments(lines in proptest::collection::vec(line(), 0..25)) {
        let text = lines.join("\n");
        let once = dsl::format_source(&Source::new("t.mission", text.clone())).expect("the lines parse");
        let twice = dsl::format_source(&Source::new("t.mission", once.clone())).expect("formatted text parses");
        prop_assert_eq!(&once, &twice);
        prop_assert_eq!(statements(&text), statements(&once));
        prop_assert_eq!(comments(&text), comments(&once));
    }
}

#[test]
fn shipped_missions_are_canonical() {
    let out = furrow(
        &[
            "fmt",
            "--check",
            "missions/demo.mission",
            "missions/paper-65.mission",
            "missions/iowa-corn.mission",
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}{}", stdout(&out), stderr(&out));
}

#[test]
fn fmt_rewrites_in_place_and_check_shows_a_diff() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("m.mission");
    std::fs::write(&path, "# keep me\nmission   \"m\" on field \"paper-65\"   # and me\n\n\nstart at lane 3,10 m, heading up\n").expect("written");
    let p = path.to_str().expect("utf-8");
    let check = furrow(&["fmt", "--check", p], "");
    assert_eq!(check.status.code(), Some(1));
    assert!(
        stdout(&check).contains("+mission \"m\" on field \"paper-65\"  # and me"),
        "{}",
        stdout(&check)
    );
    assert!(
        std::fs::read_to_string(&path).expect("read").contains("mission   \"m\""),
        "--check changes nothing"
    );
    let out = furrow(&["fmt", p], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        std::fs::read_to_string(&path).expect("read"),
        "# keep me\nmission \"m\" on field \"paper-65\"  # and me\n\nstart at lane 3, 10 m, heading up\n"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
}

#[test]
fn fmt_never_rewrites_a_file_it_cannot_parse() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("m.mission");
    let text = "mission \"m\" on field \"paper-65\"\nsample row twelve at 4 m\n  planner   astar\n";
    std::fs::write(&path, text).expect("written");
    let out = furrow(&["fmt", path.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("expected a whole number, found `twelve`"), "{}", stderr(&out));
    assert!(stderr(&out).contains("nothing was changed"));
    assert_eq!(std::fs::read_to_string(&path).expect("read"), text);
    let out = furrow(&["fmt", "missions/iowa-corn.yaml"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("YAML is left as written"));
}

#[test]
fn conversion_round_trips_to_an_equal_mission() {
    for (from, other_ext, to) in [
        ("missions/iowa-corn.yaml", "mission", "dsl"),
        ("missions/iowa-corn.mission", "yaml", "yaml"),
        ("missions/demo.mission", "yaml", "yaml"),
        ("missions/paper-65.mission", "yaml", "yaml"),
        ("missions/iowa-corn-gps.yaml", "mission", "dsl"),
        ("missions/iowa-corn-gps.mission", "yaml", "yaml"),
    ] {
        let original = mission::check_file(Path::new(from)).mission.expect("clean example");
        let out = furrow(&["convert", from, "--to", to], "");
        assert!(out.status.success(), "{}", stderr(&out));
        // Read the conversion as if it sat beside the original, so the field resolves alike.
        let converted = Path::new(from).with_extension(other_ext);
        let checked = mission::check(Source::new(converted, stdout(&out)));
        assert!(
            checked.diagnostics.is_empty(),
            "{from} -> {to}: {:#?}\n{}",
            checked.diagnostics,
            stdout(&out)
        );
        assert_eq!(checked.mission.expect("converted mission"), original, "{from} -> {to}");
    }
}

#[test]
fn convert_refuses_a_broken_file() {
    let out = furrow(&["convert", "tests/bad_missions/syntax_error.mission", "--to", "yaml"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(stdout(&out).is_empty());
}

#[test]
fn regression_convert_refuses_a_label_with_a_newline() {
    // YAML can hold a newline in a label; the mission language cannot, so convert refuses
    // it instead of writing a file that does not parse.
    let out = furrow(&["convert", "tests/bad_missions/control_characters.yaml", "--to", "dsl"], "");
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    assert!(stdout(&out).is_empty());
    assert!(stderr(&out).contains("control character U+000A"), "{}", stderr(&out));
}

#[test]
fn regression_signed_decimal_degrees_are_accepted() {
    let signed = "sample at 42.0204, -93.7739\nstart at -33.86, 151.2, heading 0 deg\n";
    let hemispheres = "sample at 42.0204 N, 93.7739 W\nstart at 33.86 S, 151.2 E, heading 0 deg\n";
    assert_eq!(statements(signed), statements(hemispheres));
    // The canonical layout keeps writing hemispheres.
    let formatted = dsl::format_source(&Source::new("t.mission", signed)).expect("parses");
    assert_eq!(formatted, hemispheres);
}
