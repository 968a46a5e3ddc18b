//! Field files: every shipped one loads; every bad one gets an error naming the file, the
//! key and what is wrong, drawn by miette with the offending line (snapshots).

use furrow::field::Field;
use miette::{GraphicalReportHandler, GraphicalTheme};

use crate::support::ROOT;

/// Renders the error for `yaml` as the CLI shows it, without colour.
fn diagnostic(yaml: &str) -> String {
    let error = Field::from_yaml_str(yaml, "fields/bad.yaml").expect_err("the field is bad");
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut out, &error)
        .expect("renders");
    out
}

const HEAD: &str = "name: bad\nrows: 6\nrow_spacing_m: 0.76\nrow_length_m: 100.0\n";

#[test]
fn every_shipped_field_loads() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(format!("{ROOT}/fields")).expect("fields/ exists") {
        let path = entry.expect("entry").path();
        let field = Field::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        names.push(field.name().to_string());
    }
    names.sort();
    assert_eq!(names, ["demo-8", "iowa-corn", "paper-65", "yard-12"]);
    let paper =
        Field::load(std::path::Path::new(&format!("{ROOT}/fields/paper-65.yaml"))).expect("loads");
    assert_eq!((paper.rows(), paper.row_spacing_m(), paper.row_length_m()), (65, 2.38, 207.0));
    assert_eq!(paper.lanes(), 1..=64);
    let corn =
        Field::load(std::path::Path::new(&format!("{ROOT}/fields/iowa-corn.yaml"))).expect("loads");
    assert!(corn.outer_lanes() && !corn.alleys().is_empty() && !corn.blocked().is_empty());
    assert_eq!(corn.row_spacing_m(), 0.76);
    let yard = crate::support::shipped("yard-12");
    let names: Vec<&str> = yard.obstacles().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["trailer", "power pole"]);
}

#[test]
fn bad_obstacles() {
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}obstacles:\n  - {{ name: pole, x_m: [1.0, 1.3], y_m: [-2.0, -1.7] }}\n  - {{ name: trailer, x_m: [2.0, 4.0], y_m: [-3.0, 2.0] }}\n"
    )));
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}obstacles:\n  - {{ name: bow tie, polygon: [[0, -1], [1, -2], [1, -1], [0, -2]] }}\n"
    )));
}

#[test]
fn unknown_key() {
    insta::assert_snapshot!(diagnostic(&format!("{HEAD}outer_lane: false\n")));
    insta::assert_snapshot!(diagnostic(&format!("{HEAD}alleys: [{{ y_m: 5.0, widht_m: 1.0 }}]\n")));
}

#[test]
fn too_few_rows() {
    insta::assert_snapshot!(diagnostic(
        "name: bad\nrows: 0\nrow_spacing_m: 0.76\nrow_length_m: 100.0\n"
    ));
}

#[test]
fn non_positive_spacing_and_length() {
    insta::assert_snapshot!(diagnostic(
        "name: bad\nrows: 3\nrow_spacing_m: 0\nrow_length_m: 100.0\n"
    ));
    insta::assert_snapshot!(diagnostic("name: bad\nrows: 3\nrow_spacing_m: 1\nrow_length_m: -5\n"));
}

#[test]
fn alley_outside_the_rows() {
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}alleys:\n  - {{ y_m: 50.0, width_m: 2.0 }}\n  - {{ y_m: 99.5, width_m: 2.0 }}\n"
    )));
}

#[test]
fn overlapping_alleys() {
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}alleys: [ {{ y_m: 50.0, width_m: 4.0 }}, {{ y_m: 52.0, width_m: 2.0 }} ]\n"
    )));
}

#[test]
fn block_on_a_missing_lane() {
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}outer_lanes: false\nblocked:\n  - {{ lane: 2, from_y_m: 1.0, to_y_m: 5.0 }}\n  - {{ lane: 6, from_y_m: 1.0, to_y_m: 5.0 }}\n"
    )));
}

#[test]
fn block_outside_the_rows() {
    insta::assert_snapshot!(diagnostic(&format!(
        "{HEAD}blocked: [ {{ lane: 2, from_y_m: 90.0, to_y_m: 120.0 }} ]\n"
    )));
}

#[test]
fn yaml_syntax_and_types() {
    insta::assert_snapshot!(diagnostic("name: bad\nrows: [3\n"));
    insta::assert_snapshot!(diagnostic(
        "name: bad\nrows: six\nrow_spacing_m: 1\nrow_length_m: 1\n"
    ));
    insta::assert_snapshot!(diagnostic("name: bad\nrows: 3\n"));
}

#[test]
fn regression_huge_spacing_is_out_of_range() {
    // `row_spacing_m: 1e308` once answered `{"ok":true,"length_m":null}`.
    let text = diagnostic("name: bad\nrows: 3\nrow_spacing_m: 1e308\nrow_length_m: 100.0\n");
    assert!(text.contains("between 0.1 and 20"), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn regression_collinear_obstacle_is_refused() {
    let text = diagnostic(&format!(
        "{HEAD}obstacles:\n  - {{ name: line, polygon: [[0, -1], [1, -2], [2, -3]] }}\n"
    ));
    assert!(text.contains("it has no area"), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn regression_unknown_crs_is_refused() {
    let text = diagnostic(&format!(
        "{HEAD}crs: EPSG:99999999\norigin: {{ easting_m: 1.0, northing_m: 2.0 }}\nrow_azimuth_deg: 0.0\n"
    ));
    assert!(text.contains("not a CRS PROJ knows"), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn regression_geographic_crs_is_refused_with_the_utm_zone() {
    let text = diagnostic(&format!(
        "{HEAD}crs: EPSG:4326\norigin: {{ easting_m: -93.774, northing_m: 42.0203 }}\nrow_azimuth_deg: 0.0\n"
    ));
    assert!(text.contains("EPSG:32615 (UTM zone 15N)"), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn an_origin_in_degrees_is_converted_through_the_crs() {
    let iowa = crate::support::shipped("iowa-corn");
    let expected = iowa.geo().expect("geo-referenced");
    let yaml = std::fs::read_to_string(
        std::path::Path::new(crate::support::ROOT).join("fields/iowa-corn.yaml"),
    )
    .expect("shipped field");
    let degrees = yaml.replace(
        "origin: { easting_m: 435919.332, northing_m: 4652319.856 }",
        "origin: { lat: 42.0203, lon: -93.7740 }",
    );
    assert_ne!(degrees, yaml);
    let field = Field::from_yaml_str(&degrees, "degrees.yaml").expect("valid");
    let geo = field.geo().expect("geo-referenced");
    assert!((geo.origin_easting_m - expected.origin_easting_m).abs() <= 1e-3, "{geo:?}");
    assert!((geo.origin_northing_m - expected.origin_northing_m).abs() <= 1e-3, "{geo:?}");
    for (origin, what) in [
        ("{ lat: 42.0203, easting_m: 435919.3 }", "mixes easting/northing with lat/lon"),
        ("{ lat: 42.0203 }", "needs easting_m and northing_m, or lat and lon"),
        ("{ lat: 142.0, lon: -93.774 }", "`origin.lat` is 142"),
    ] {
        let text =
            diagnostic(&format!("{HEAD}crs: EPSG:32615\norigin: {origin}\nrow_azimuth_deg: 0.0\n"));
        assert!(text.contains(what), "{origin}: {text}");
    }
}

#[test]
fn regression_every_field_error_is_reported() {
    let text = diagnostic(
        "name: bad\nrows: 3\nrow_spacng_m: 1\nrow_length_m: 10\nwidht: 2\nalleys: [{ y: 5, width_m: 1 }]\n",
    );
    for what in ["`row_spacng_m`", "`widht`", "`y` in `alleys[0]`", "missing `row_spacing_m`"] {
        assert!(text.contains(what), "{what}: {text}");
    }
    insta::assert_snapshot!(text);
    let e =
        Field::from_yaml_str("name: bad\nrows: 0\nrow_spacing_m: 0\nrow_length_m: -5\n", "b.yaml")
            .expect_err("bad");
    let lines: Vec<Option<usize>> = e.all().map(|e| e.line()).collect();
    assert_eq!(lines, [Some(2), Some(3), Some(4)], "{e:?}");
}

#[test]
fn regression_bom_and_cr_line_endings_are_read() {
    let field = Field::from_yaml_str(
        "\u{feff}name: bom\rrows: 3\rrow_spacing_m: 1.0\rrow_length_m: 10.0\r",
        "fields/bom.yaml",
    )
    .expect("loads");
    assert_eq!((field.name(), field.rows()), ("bom", 3));
}

#[test]
fn a_web_mercator_field_is_refused_for_measurement() {
    // EPSG:3857's grid is 1/cos(latitude) of the ground: 1.3183 m a metre at 40.5 N.
    let geo = |crs: &str, lat: f64, lon: f64| {
        format!("{HEAD}crs: {crs}\norigin: {{ lat: {lat}, lon: {lon} }}\nrow_azimuth_deg: 0.0\n")
    };
    let text = diagnostic(&geo("EPSG:3857", 40.5, -87.0));
    assert!(text.contains("does not measure metres at the field"), "{text}");
    assert!(text.contains("1.3183 m of its grid"), "{text}");
    assert!(text.contains("EPSG:32616 (UTM zone 16N)"), "{text}");
    // The rule's edges: a grid within 0.1 % of the ground is used. UTM zone 15N (central
    // meridian 93 W) on the equator: 2.9 degrees off its meridian within, 3.2 beyond.
    assert!(Field::from_yaml_str(&geo("EPSG:32615", 0.0, -90.1), "in.yaml").is_ok());
    let text = diagnostic(&geo("EPSG:32615", 0.0, -89.8));
    assert!(text.contains("EPSG:32616 (UTM zone 16N)"), "{text}");
    // Web Mercator never measures: on the equator its north-south scale is still 1/(1-e^2)
    // (its sphere's formulas on the ellipsoid), 0.67 % off.
    let text = diagnostic(&geo("EPSG:3857", 0.0, -87.0));
    assert!(text.contains("1.0067 m of its grid"), "{text}");
}

#[test]
fn a_field_in_us_survey_feet_is_in_metres() {
    // Indiana East (EPSG:2966) counts US survey feet: the origin is in metres, and GPS
    // goes through the foot's 1200/3937 m to the field frame.
    let yaml = format!(
        "{HEAD}crs: EPSG:2966\norigin: {{ lat: 40.4996, lon: -86.9985 }}\nrow_azimuth_deg: 10.0\n"
    );
    let field = Field::from_yaml_str(&yaml, "feet.yaml").expect("valid");
    let reference = field.geo().expect("geo-referenced");
    // In feet the easting would be 2976325; in metres it is that times 0.3048006.
    assert!((reference.origin_easting_m - 907_190.0).abs() < 10.0, "{reference:?}");
    let geo = reference.geo().expect("PROJ sets up");
    let (lat, lon) = geo.wgs84_from_field(0.0, 100.0).expect("converts");
    let utm = furrow::field::GeoReference {
        crs: "EPSG:32616".into(),
        origin_easting_m: 0.0,
        origin_northing_m: 0.0,
        row_azimuth_deg: 0.0,
    }
    .geo()
    .expect("PROJ sets up");
    let (e0, n0) = utm.crs_from_wgs84(40.4996, -86.9985).expect("converts");
    let (e1, n1) = utm.crs_from_wgs84(lat, lon).expect("converts");
    // 100 m along the rows is 100 m on the ground (within both grids' scales, 0.05 %).
    let ground_m = (e1 - e0).hypot(n1 - n0) / 0.9996;
    assert!((ground_m - 100.0).abs() < 0.05, "{ground_m}");
}

#[test]
fn too_many_rows_names_the_real_limit() {
    let text = diagnostic("name: bad\nrows: 100001\nrow_spacing_m: 0.76\nrow_length_m: 100.0\n");
    assert!(text.contains("`rows` is 100001; a field has at most 100000 rows"), "{text}");
    assert!(!text.contains("4294967295"), "{text}");
    let most = "name: big\nrows: 100000\nrow_spacing_m: 0.76\nrow_length_m: 100.0\n";
    assert!(Field::from_yaml_str(most, "big.yaml").is_ok());
}

#[test]
fn a_spacing_out_of_range_in_centimetres_gets_a_units_hint() {
    // 7.6 is in range and warned about; 76 is out of range, and its error says why.
    let text = diagnostic("name: bad\nrows: 3\nrow_spacing_m: 76\nrow_length_m: 100.0\n");
    assert!(text.contains("76 cm is 0.76 m"), "{text}");
    assert!(text.contains("write metres"), "{text}");
    let text = diagnostic("name: bad\nrows: 3\nrow_spacing_m: 1e308\nrow_length_m: 100.0\n");
    assert!(text.contains("give the value in the unit its key names"), "{text}");
}

#[test]
fn an_unknown_key_prints_no_empty_error_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("cm.yaml");
    std::fs::write(&file, "name: t\nrows: 5\nrow_spacing_cm: 76\nrow_length_m: 60\n").expect("w");
    let out = crate::support::furrow(&["field", "show", file.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(3));
    let text = crate::support::stderr(&out);
    assert!(text.contains("unknown key `row_spacing_cm`"), "{text}");
    assert!(text.contains("is missing `row_spacing_m`"), "{text}");
    assert!(!text.lines().any(|l| l.trim() == "Error:"), "{text}");
}

#[test]
fn proj_s_own_log_does_not_reach_stderr() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("unknown.yaml");
    let yaml =
        format!("{HEAD}crs: EPSG:99999\norigin: {{ lat: 40.5, lon: -87.0 }}\nrow_azimuth_deg: 0\n");
    std::fs::write(&file, yaml).expect("written");
    let out = crate::support::furrow(&["field", "show", file.to_str().expect("utf-8")], "");
    assert_eq!(out.status.code(), Some(3));
    let text = crate::support::stderr(&out);
    // PROJ's words are in furrow's error, and its own line is gone.
    assert!(text.contains("is not a CRS PROJ knows: crs not found"), "{text}");
    assert!(!text.contains("proj_create"), "{text}");
}
