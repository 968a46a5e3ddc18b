//! `furrow field import` and `field show`: fields from GIS files GDAL made
//! (tests/fixtures/gis, their true values in its README), the refusals, the round trip
//! through `field show --geojson`, and the structure of the GeoJSON furrow writes (what
//! `ogrinfo` would say of it: one geometry type a layer, WGS84 longitude/latitude, closed
//! counter-clockwise rings, rounded attributes).

use std::path::{Path, PathBuf};

use furrow::field::Field;
use serde_json::Value;

use crate::support::{ROOT, furrow, shipped, stderr, stdout};

const FIXTURES: &str = "tests/fixtures/gis";
/// Row 1's bottom end of every fixture field, in EPSG:32616.
pub(crate) const ORIGIN: (f64, f64) = (500_123.456, 4_483_210.987);

pub(crate) fn fixture(name: &str) -> String {
    format!("{FIXTURES}/{name}")
}

/// Imports `files` into `dir/out.yaml` with `extra` arguments; the output and the field.
pub(crate) fn import(
    dir: &Path,
    files: &[&str],
    extra: &[&str],
) -> (std::process::Output, Option<Field>) {
    let out = dir.join("out.yaml");
    let mut args = vec!["field", "import"];
    args.extend_from_slice(files);
    args.extend_from_slice(&["-o", out.to_str().expect("utf-8")]);
    args.extend_from_slice(extra);
    let output = furrow(&args, "");
    let field = out.exists().then(|| Field::load(&out).expect("the written field loads"));
    (output, field)
}

pub(crate) fn origin_of(field: &Field) -> (f64, f64) {
    let geo = field.geo().expect("geo-referenced");
    (geo.origin_easting_m, geo.origin_northing_m)
}

pub(crate) fn near(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn the_rotated_field_imports_from_every_format_gdal_made() {
    let dir = tempfile::tempdir().expect("temp dir");
    for file in
        ["rotated.utm.geojson", "rotated.shp", "rotated.geojson", "rotated.kml", "rotated.kmz"]
    {
        let (out, field) = import(dir.path(), &[&fixture(file)], &["--force"]);
        assert_eq!(out.status.code(), Some(0), "{file}: {}", stderr(&out));
        let field = field.expect("written");
        assert_eq!(field.rows(), 24, "{file}");
        assert!(near(field.row_spacing_m(), 0.76, 1e-3), "{file}: {}", field.row_spacing_m());
        assert!(near(field.row_length_m(), 150.0, 0.02), "{file}: {}", field.row_length_m());
        let geo = field.geo().expect("geo-referenced");
        assert_eq!(geo.crs, "EPSG:32616", "{file}");
        assert!(near(geo.row_azimuth_deg, 123.4, 0.01), "{file}: {}", geo.row_azimuth_deg);
        let (e, n) = origin_of(&field);
        assert!(near(e, ORIGIN.0, 0.02) && near(n, ORIGIN.1, 0.02), "{file}: ({e}, {n})");
        let text = stdout(&out);
        assert!(text.contains("24 rows from 24 lines"), "{file}: {text}");
        assert!(text.contains("straightness: a vertex at most"), "{file}: {text}");
        // The report heads the written file as comments.
        let written = std::fs::read_to_string(dir.path().join("out.yaml")).expect("written");
        assert!(written.starts_with("# Made by `furrow field import` from"), "{written}");
        assert!(written.contains("# spacing 0.76"), "{written}");
    }
}

#[test]
fn a_geographic_field_goes_into_the_utm_zone_of_its_centre_and_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, _) = import(dir.path(), &[&fixture("rotated.geojson")], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stdout(&out)
            .contains("the field's CRS: EPSG:32616 (UTM zone 16N, the zone of the field's centre"),
        "{}",
        stdout(&out)
    );
    // The shapefile's ESRI WKT has no EPSG code: it is recognised as UTM 16N.
    let (out, _) = import(dir.path(), &[&fixture("rotated.shp")], &["--force"]);
    assert!(stdout(&out).contains("EPSG:32616 (the data's CRS, UTM zone 16N)"), "{}", stdout(&out));
}

#[test]
fn gaps_in_every_row_become_an_alley() {
    let dir = tempfile::tempdir().expect("temp dir");
    for file in ["alley.geojson", "alley.kml"] {
        let (out, field) = import(dir.path(), &[&fixture(file)], &["--force"]);
        assert_eq!(out.status.code(), Some(0), "{file}: {}", stderr(&out));
        let field = field.expect("written");
        assert_eq!(field.rows(), 16);
        assert_eq!(field.alleys().len(), 1, "{file}");
        let alley = field.alleys()[0];
        assert!(near(alley.y_m, 61.5, 0.02), "{file}: {alley:?}");
        assert!(near(alley.width_m, 3.0, 0.04), "{file}: {alley:?}");
        assert!(stdout(&out).contains("(from the gaps)"), "{}", stdout(&out));
        assert!(near(field.geo().expect("geo").row_azimuth_deg, 12.0, 0.01));
    }
}

#[test]
fn a_boundary_and_a_keep_out_are_recognised_by_their_geometry() {
    let dir = tempfile::tempdir().expect("temp dir");
    let files = [fixture("pond-rows.shp"), fixture("pond-areas.shp")];
    let (out, field) = import(dir.path(), &[&files[0], &files[1]], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let field = field.expect("written");
    assert_eq!(field.rows(), 12);
    // No `row` numbers: the azimuth is taken in -45..135, so 300 becomes 120 and the rows
    // are numbered from the other edge; the bottom headland is the data's top one.
    let geo = field.geo().expect("geo");
    assert!(near(geo.row_azimuth_deg, 120.0, 0.01), "{}", geo.row_azimuth_deg);
    assert!(near(field.headland_m(), 7.5, 0.03), "{}", field.headland_m());
    let text = stdout(&out);
    assert!(
        text.contains("headland 7.") && text.contains("from the boundary (bottom 7."),
        "{text}"
    );
    assert_eq!(field.obstacles().len(), 1);
    let pond = &field.obstacles()[0];
    assert_eq!(pond.name, "pond");
    let ((x0, y0), (x1, y1)) = pond.bounds();
    let l = field.row_length_m();
    assert!(near(y0, l + 3.0, 0.03) && near(y1, l + 6.0, 0.03), "{:?}", pond.bounds());
    // x 2..4 from the data's row 1 is 7..9 from the other edge row (11 m across).
    assert!(near(x0, 7.0, 0.03) && near(x1, 9.0, 0.03), "{:?}", pond.bounds());
}

/// The exit code and stderr of an import that must be refused; nothing is written.
pub(crate) fn refused(files: &[&str], extra: &[&str]) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, field) = import(dir.path(), files, extra);
    assert_eq!(out.status.code(), Some(3), "{files:?}: {}{}", stdout(&out), stderr(&out));
    assert!(field.is_none(), "{files:?}: a refused import writes nothing");
    stderr(&out)
}

#[test]
fn curved_uneven_and_swapped_data_are_refused_with_the_place_and_the_fix() {
    for file in ["curved.geojson", "curved.kml"] {
        let text = refused(&[&fixture(file)], &[]);
        assert!(text.contains("row 5 is curved: a vertex of"), "{text}");
        assert!(text.contains("from the row's straight line (tolerance 0.05 m)"), "{text}");
        assert!(text.contains("--max-deviation-m"), "{text}");
    }
    let text = refused(&[&fixture("uneven.shp")], &[]);
    assert!(text.contains("uneven spacing: rows 6 and 7"), "{text}");
    assert!(text.contains("the median spacing is 0.760 m"), "{text}");
    assert!(text.contains("a missing row"), "{text}");
    let text = refused(&[&fixture("swapped.geojson")], &[]);
    assert!(text.contains("look like latitude and longitude swapped"), "{text}");
    assert!(text.contains("swapped.geojson, feature 1"), "{text}");
    // A looser tolerance takes the curved row.
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, _) = import(
        dir.path(),
        &[&fixture("curved.geojson")],
        &["--max-deviation-m", "0.4", "--max-angle-deg", "1", "--max-spacing-spread", "0.5"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn a_shapefile_without_prj_needs_crs_and_a_wrong_prj_is_caught() {
    let dir = tempfile::tempdir().expect("temp dir");
    for ext in ["shp", "shx", "dbf"] {
        std::fs::copy(
            Path::new(ROOT).join(fixture(&format!("rotated.{ext}"))),
            dir.path().join(format!("r.{ext}")),
        )
        .expect("copied");
    }
    let shp = dir.path().join("r.shp");
    let shp = shp.to_str().expect("utf-8");
    let text = refused(&[shp], &[]);
    assert!(text.contains("has no .prj beside it"), "{text}");
    assert!(text.contains("--crs EPSG:32616"), "{text}");
    let (out, field) = import(dir.path(), &[shp], &["--crs", "EPSG:32616"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(field.expect("written").rows(), 24);
    // Metres under a geographic CRS.
    let text = refused(&[shp], &["--crs", "EPSG:4326"]);
    assert!(text.contains("are not degrees, but the CRS (EPSG:4326) is geographic"), "{text}");
    // A file that states its CRS keeps it.
    let text = refused(&[&fixture("rotated.geojson")], &["--crs", "EPSG:32616"]);
    assert!(
        text.contains("says its CRS is WGS84 longitude/latitude, but --crs says EPSG:32616"),
        "{text}"
    );
}

/// A GeoJSON FeatureCollection of `features` in a temporary file.
fn geojson_file(dir: &Path, name: &str, features: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, format!(r#"{{"type":"FeatureCollection","features":[{features}]}}"#))
        .expect("written");
    path
}

fn line(coordinates: &str) -> String {
    format!(
        r#"{{"type":"Feature","properties":{{}},"geometry":{{"type":"LineString","coordinates":{coordinates}}}}}"#
    )
}

#[test]
fn crossing_lines_points_empty_and_unknown_files_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = |x: f64, y: f64| format!("[{:.8},{:.8}]", -87.0 + x * 1.2e-5, 40.5 + y * 9e-6);
    let rows: Vec<String> =
        (0..4).map(|k| line(&format!("[{},{}]", p(k as f64, 0.0), p(k as f64, 50.0)))).collect();
    let mut crossing = rows.clone();
    crossing.push(line(&format!("[{},{}]", p(0.5, 0.0), p(2.5, 50.0))));
    let file = geojson_file(dir.path(), "x.geojson", &crossing.join(","));
    let text = refused(&[file.to_str().expect("utf-8")], &[]);
    assert!(text.contains("cross"), "{text}");
    let mut points = rows.clone();
    points.push(r#"{"type":"Feature","properties":{"name":"s1"},"geometry":{"type":"Point","coordinates":[-87,40.5]}}"#.into());
    let file = geojson_file(dir.path(), "p.geojson", &points.join(","));
    let text = refused(&[file.to_str().expect("utf-8")], &[]);
    assert!(
        text.contains("p.geojson, feature 5 (\"s1\"): points are not part of a field"),
        "{text}"
    );
    let mut doubled = rows.clone();
    doubled.push(line(&format!("[{},{}]", p(2.0, 10.0), p(2.0, 40.0))));
    let file = geojson_file(dir.path(), "d.geojson", &doubled.join(","));
    let text = refused(&[file.to_str().expect("utf-8")], &[]);
    assert!(text.contains("lie on the same stretch of row 3"), "{text}");
    assert!(text.contains("digitised twice"), "{text}");
    // A row 3 m short is named in the report, not refused.
    let mut short = rows.clone();
    short[1] = line(&format!("[{},{}]", p(1.0, 0.0), p(1.0, 47.0)));
    let file = geojson_file(dir.path(), "s.geojson", &short.join(","));
    let (out, field) = import(dir.path(), &[file.to_str().expect("utf-8")], &["--force"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(field.expect("written").rows(), 4);
    assert!(
        stdout(&out).contains("warning: row 2 ends early (short): at y 46.9"),
        "{}",
        stdout(&out)
    );
    let file = geojson_file(dir.path(), "e.geojson", "");
    assert!(refused(&[file.to_str().expect("utf-8")], &[]).contains("no features in"));
    let file = dir.path().join("rows.txt");
    std::fs::write(&file, "1,2").expect("written");
    assert!(
        refused(&[file.to_str().expect("utf-8")], &[]).contains("is not a file furrow imports")
    );
    let file = geojson_file(dir.path(), "bad.geojson", "{");
    assert!(refused(&[file.to_str().expect("utf-8")], &[]).contains("is not valid GeoJSON"));
}

#[test]
fn an_existing_field_file_is_kept_without_force() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out.yaml");
    std::fs::write(&out, "# mine\n").expect("written");
    let run = furrow(
        &["field", "import", &fixture("rotated.geojson"), "-o", out.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(run.status.code(), Some(4), "{}", stderr(&run));
    assert!(stderr(&run).contains("--force"), "{}", stderr(&run));
    assert_eq!(std::fs::read_to_string(&out).expect("kept"), "# mine\n");
    let (run, field) = import(dir.path(), &[&fixture("rotated.geojson")], &["--force"]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    assert_eq!(field.expect("replaced").rows(), 24);
}

/// `field show NAME --geojson dir/f.geojson`: the two layers, parsed.
fn show(dir: &Path, field: &str) -> (Value, Value) {
    let lines = dir.join("f.geojson");
    let out = furrow(
        &["field", "show", field, "--geojson", lines.to_str().expect("utf-8"), "--force"],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let read = |p: &Path| -> Value {
        serde_json::from_str(&std::fs::read_to_string(p).expect("written")).expect("JSON")
    };
    (read(&lines), read(&dir.join("f.areas.geojson")))
}

#[test]
fn field_show_then_import_gives_the_same_field_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let original = shipped("iowa-corn");
    show(dir.path(), "iowa-corn");
    let lines = dir.path().join("f.geojson");
    let areas = dir.path().join("f.areas.geojson");
    let (out, back) =
        import(dir.path(), &[lines.to_str().expect("utf-8"), areas.to_str().expect("utf-8")], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_same_field(&original, &back.expect("written"));
    assert!(stdout(&out).contains("ignored 49 lane feature(s)"), "{}", stdout(&out));
}

/// The same field: geo-reference to 1 mm and 0.001 deg, and everything else.
fn assert_same_field(original: &Field, back: &Field) {
    let (a, b) = (original.geo().expect("geo"), back.geo().expect("geo"));
    assert_eq!(a.crs, b.crs);
    assert!(near(a.origin_easting_m, b.origin_easting_m, 1e-3), "{a:?} {b:?}");
    assert!(near(a.origin_northing_m, b.origin_northing_m, 1e-3), "{a:?} {b:?}");
    assert!(near(a.row_azimuth_deg, b.row_azimuth_deg, 1e-3), "{a:?} {b:?}");
    assert!(near(original.row_spacing_m(), back.row_spacing_m(), 1e-3));
    assert_eq!(back.name(), original.name());
    assert_eq!(back.rows(), original.rows());
    assert_eq!(back.alleys(), original.alleys());
    assert_eq!(back.blocked(), original.blocked());
    assert_eq!(back.headland_m(), original.headland_m());
    assert_eq!(back.row_width_m(), original.row_width_m());
    assert_eq!(back.outer_lanes(), original.outer_lanes());
}

#[test]
fn furrows_export_converted_to_shapefiles_by_gdal_imports_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let files = [fixture("iowa-export.shp"), fixture("iowa-export.areas.shp")];
    let (out, back) = import(dir.path(), &[&files[0], &files[1]], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_same_field(&shipped("iowa-corn"), &back.expect("written"));
}

#[test]
fn exported_geojson_has_the_structure_gis_tools_expect() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (lines, areas) = show(dir.path(), "iowa-corn");
    for (layer, kind, kinds) in [
        (&lines, "LineString", &["row", "lane", "blocked"][..]),
        (&areas, "Polygon", &["boundary", "headland", "alley"][..]),
    ] {
        assert_eq!(layer["type"], "FeatureCollection");
        let features = layer["features"].as_array().expect("features");
        for f in features {
            assert_eq!(f["geometry"]["type"], kind, "one geometry type a layer");
            let props = f["properties"].as_object().expect("properties");
            assert!(kinds.contains(&props["kind"].as_str().expect("kind")), "{props:?}");
            assert!(props["name"].is_string(), "{props:?}");
            for (key, v) in props {
                if let Some(x) = v.as_f64() {
                    assert_eq!((x * 1e3).round() / 1e3, x, "{key} = {x} is not rounded");
                }
            }
            let rings: Vec<&Value> = if kind == "Polygon" {
                f["geometry"]["coordinates"].as_array().expect("rings").iter().collect()
            } else {
                vec![&f["geometry"]["coordinates"]]
            };
            for ring in rings {
                let points: Vec<(f64, f64)> = ring
                    .as_array()
                    .expect("positions")
                    .iter()
                    .map(|p| (p[0].as_f64().expect("lon"), p[1].as_f64().expect("lat")))
                    .collect();
                // WGS84 longitude first, near the field's origin (42.0203 N, 93.7740 W).
                for (lon, lat) in &points {
                    assert!(
                        near(*lon, -93.774, 0.01) && near(*lat, 42.0203, 0.01),
                        "({lon}, {lat})"
                    );
                }
                if kind == "Polygon" {
                    assert_eq!(points.first(), points.last(), "a closed ring");
                    let area2: f64 =
                        points.windows(2).map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1).sum();
                    assert!(area2 > 0.0, "counter-clockwise (RFC 7946)");
                }
            }
        }
        let count = |k: &str| features.iter().filter(|f| f["properties"]["kind"] == k).count();
        for k in kinds {
            assert!(count(k) > 0, "{k}");
        }
    }
    let rows = lines["features"]
        .as_array()
        .expect("features")
        .iter()
        .filter(|f| f["properties"]["kind"] == "row")
        .count();
    assert_eq!(rows, 48 * 3, "each row's three planted stretches between the two alleys");
    // A field without a geo-reference has no place on the earth.
    let out = furrow(
        &[
            "field",
            "show",
            "demo-8",
            "--geojson",
            dir.path().join("d.geojson").to_str().expect("utf-8"),
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("field demo-8 has no geo-reference"), "{}", stderr(&out));
}

#[test]
fn field_show_describes_the_field() {
    let out = furrow(&["field", "show", "iowa-corn"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    for part in [
        "field iowa-corn",
        "48 rows, 0.76 m apart, 180 m long",
        "49 lanes, 0..=48",
        "alleys    y 60 m (3 m wide), y 120 m (3 m wide)",
        "lane 12 y 50..55 m",
        "EPSG:32615",
        "origin at 42.02030000 N, 93.77400000 W",
        "ha planted",
    ] {
        assert!(text.contains(part), "{part}: {text}");
    }
    let out = furrow(&["field", "show", "tests/bad_missions/fields/feet.yaml"], "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("warning: row_spacing_m is 12 m, outside the usual"),
        "{}",
        stdout(&out)
    );
    assert!(stdout(&out).contains("geo       none"), "{}", stdout(&out));
}

#[test]
fn plan_geojson_has_the_field_and_turns_out_on_the_headland() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("m.geojson");
    let out = furrow(
        &["plan", "missions/iowa-corn-gps.yaml", "--geojson", file.to_str().expect("utf-8")],
        "",
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    for layer in ["m.field.geojson", "m.areas.geojson"] {
        assert!(dir.path().join(layer).is_file(), "{layer}");
    }
    let path: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("m.path.geojson")).expect("written"),
    )
    .expect("JSON");
    let field = shipped("iowa-corn");
    let geo = field.geo().expect("geo").geo().expect("PROJ");
    let l = field.row_length_m();
    let mut beyond = 0;
    for trip in path["features"].as_array().expect("trips") {
        for p in trip["geometry"]["coordinates"].as_array().expect("corners") {
            let (_, y) = geo
                .field_from_wgs84(p[1].as_f64().expect("lat"), p[0].as_f64().expect("lon"))
                .expect("PROJ");
            // A switch at a row end turns out on the headland, beyond the row end.
            if y < -0.5 || y > l + 0.5 {
                beyond += 1;
                assert!(
                    y > -field.headland_m() && y < l + field.headland_m(),
                    "y {y} is beyond the headland"
                );
            }
        }
    }
    assert!(beyond > 0, "no row switch went out on the headland");
}

mod round_trip {
    //! A random geo-referenced field -> `field_layers` (with digitising noise added) ->
    //! `import` -> the same field, within the noise.

    use furrow::field::Field;
    use furrow::gis;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use serde_json::Value;

    /// A field file: rows, spacing, length, azimuth, origin in degrees, alleys.
    fn field(
        rows: u32,
        spacing: f64,
        length: f64,
        azimuth: f64,
        lat: f64,
        lon: f64,
        alleys: &[f64],
    ) -> Field {
        let zone = (((lon + 180.0) / 6.0).floor() as u32 + 1).min(60);
        let crs = if lat >= 0.0 { 32600 + zone } else { 32700 + zone };
        let mut yaml = format!(
            "name: random\nrows: {rows}\nrow_spacing_m: {spacing}\nrow_length_m: {length}\n\
             crs: EPSG:{crs}\norigin: {{ lat: {lat}, lon: {lon} }}\nrow_azimuth_deg: {azimuth}\nheadland_m: 7.25\n"
        );
        if !alleys.is_empty() {
            yaml.push_str("alleys:\n");
            for y in alleys {
                yaml.push_str(&format!("  - {{ y_m: {y}, width_m: 2.5 }}\n"));
            }
        }
        Field::from_yaml_str(&yaml, "random.yaml").expect("a valid random field")
    }

    /// Moves every coordinate by up to `noise_m` metres (in degrees at this latitude).
    fn jitter(value: &mut Value, noise_m: f64, lat: f64, rng: &mut rand_chacha::ChaCha8Rng) {
        match value {
            Value::Array(items) if items.len() == 2 && items.iter().all(Value::is_f64) => {
                let dlat = noise_m / 111_320.0;
                let dlon = dlat / lat.to_radians().cos();
                let lon = items[0].as_f64().unwrap_or_default() + rng.random_range(-dlon..=dlon);
                let lat = items[1].as_f64().unwrap_or_default() + rng.random_range(-dlat..=dlat);
                *value = serde_json::json!([lon, lat]);
            }
            Value::Array(items) => items.iter_mut().for_each(|v| jitter(v, noise_m, lat, rng)),
            Value::Object(map) => {
                if let Some(g) = map.get_mut("geometry") {
                    jitter(g, noise_m, lat, rng);
                }
                if let Some(c) = map.get_mut("coordinates") {
                    jitter(c, noise_m, lat, rng);
                }
                if let Some(f) = map.get_mut("features") {
                    jitter(f, noise_m, lat, rng);
                }
            }
            _ => {}
        }
    }

    fn round_trip(original: &Field, noise_m: f64, seed: u64, lat: f64) -> Field {
        let layers = gis::field_layers(original).expect("exports");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (mut lines, mut areas) = (layers.lines, layers.areas);
        if noise_m > 0.0 {
            jitter(&mut lines, noise_m, lat, &mut rng);
            jitter(&mut areas, noise_m, lat, &mut rng);
        }
        let read = |name: &str, v: &Value| gis::geojson(name, &v.to_string()).expect("reads");
        let layers = [read("f.geojson", &lines), read("f.areas.geojson", &areas)];
        gis::import(&layers, &gis::Options::default())
            .unwrap_or_else(|e| panic!("imports: {e}"))
            .field
    }

    fn angle_between(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(360.0);
        d.min(360.0 - d)
    }

    fn arb() -> impl Strategy<Value = (u32, f64, f64, f64, f64, f64, bool, u64)> {
        (
            3u32..30,
            0.3f64..3.0,
            30.0f64..400.0,
            0.0f64..360.0,
            -60.0f64..60.0,
            -179.0f64..179.0,
            any::<bool>(),
            any::<u64>(),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// Without noise: the same field, to 1 mm and 0.001 deg.
        #[test]
        fn exported_then_imported_is_the_same_field((rows, s, l, az, lat, lon, alley, seed) in arb()) {
            let alleys: Vec<f64> = if alley { vec![(l / 2.0).round()] } else { Vec::new() };
            let original = field(rows, (s * 1000.0).round() / 1000.0, l.round(), (az * 1000.0).round() / 1000.0, lat, lon, &alleys);
            let back = round_trip(&original, 0.0, seed, lat);
            let (a, b) = (original.geo().expect("geo"), back.geo().expect("geo"));
            prop_assert_eq!(&a.crs, &b.crs);
            prop_assert!((a.origin_easting_m - b.origin_easting_m).abs() <= 1e-3, "{:?} {:?}", a, b);
            prop_assert!((a.origin_northing_m - b.origin_northing_m).abs() <= 1e-3, "{:?} {:?}", a, b);
            prop_assert!(angle_between(a.row_azimuth_deg, b.row_azimuth_deg) <= 1e-3, "{:?} {:?}", a, b);
            prop_assert!((original.row_spacing_m() - back.row_spacing_m()).abs() <= 1e-3);
            prop_assert!((original.row_length_m() - back.row_length_m()).abs() <= 1e-3);
            prop_assert_eq!(original.rows(), back.rows());
            prop_assert_eq!(original.alleys(), back.alleys());
            prop_assert_eq!(original.headland_m(), back.headland_m());
        }

        /// With up to 1 cm of digitising noise on every vertex: the same field within it.
        #[test]
        fn a_noisy_digitising_gives_the_field_within_the_noise((rows, s, l, az, lat, lon, alley, seed) in arb()) {
            let alleys: Vec<f64> = if alley { vec![(l / 2.0).round()] } else { Vec::new() };
            let original = field(rows, (s * 1000.0).round() / 1000.0, l.round(), az, lat, lon, &alleys);
            let back = round_trip(&original, 0.01, seed, lat);
            let (a, b) = (original.geo().expect("geo"), back.geo().expect("geo"));
            prop_assert_eq!(original.rows(), back.rows());
            prop_assert!((original.row_spacing_m() - back.row_spacing_m()).abs() <= 0.01);
            prop_assert!((original.row_length_m() - back.row_length_m()).abs() <= 0.03);
            let across = ((a.origin_easting_m - b.origin_easting_m).powi(2) + (a.origin_northing_m - b.origin_northing_m).powi(2)).sqrt();
            prop_assert!(across <= 0.03, "origin {across} m off: {a:?} {b:?}");
            prop_assert!(angle_between(a.row_azimuth_deg, b.row_azimuth_deg) <= 0.05, "{:?} {:?}", a, b);
            prop_assert_eq!(original.alleys().len(), back.alleys().len());
            for (x, y) in original.alleys().iter().zip(back.alleys()) {
                prop_assert!((x.y_m - y.y_m).abs() <= 0.03 && (x.width_m - y.width_m).abs() <= 0.03, "{x:?} {y:?}");
            }
            prop_assert!((original.headland_m() - back.headland_m()).abs() <= 0.03);
        }
    }
}

#[test]
fn hostile_gis_files_get_an_error_never_a_crash() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rotated = std::fs::read(Path::new(ROOT).join(fixture("rotated.shp"))).expect("fixture");
    let dbf = std::fs::read(Path::new(ROOT).join(fixture("rotated.dbf"))).expect("fixture");
    // Bytes that are no file of their kind; a shapefile cut in half; and one whose first
    // record claims a billion parts (offset 144) or points (148) it does not hold.
    let noise: Vec<u8> =
        (0..3000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("noise.geojson", noise.clone()),
        ("noise.kml", noise.clone()),
        ("noise.kmz", noise.clone()),
        ("noise.shp", noise.clone()),
        ("half.shp", rotated[..rotated.len() / 2].to_vec()),
        ("deep.geojson", format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)).into_bytes()),
        ("nan.geojson", br#"{"type":"LineString","coordinates":[[1e999,2],[3,4]]}"#.to_vec()),
    ];
    for (name, offset) in [("parts.shp", 144), ("points.shp", 148)] {
        let mut bytes = rotated.clone();
        bytes[offset..offset + 4].copy_from_slice(&0x3fff_ffffi32.to_le_bytes());
        cases.push((name, bytes));
    }
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).expect("written");
        std::fs::write(path.with_extension("dbf"), &dbf).expect("written");
        let out = furrow(
            &[
                "field",
                "import",
                path.to_str().expect("utf-8"),
                "--crs",
                "EPSG:32616",
                "-o",
                dir.path().join("x.yaml").to_str().expect("utf-8"),
            ],
            "",
        );
        assert_eq!(out.status.code(), Some(3), "{name}: {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"), "{name}: {}", stderr(&out));
    }
}

#[test]
fn regression_new_outputs_were_readable_by_their_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, _) = import(dir.path(), &[&fixture("rotated.geojson")], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // A new file gets what any new file gets here (0666 less the umask), not 0600.
    let reference = dir.path().join("reference");
    std::fs::write(&reference, "").expect("written");
    let mode = |p: &Path| std::fs::metadata(p).expect("exists").permissions().mode() & 0o777;
    assert_eq!(mode(&dir.path().join("out.yaml")), mode(&reference));
}
