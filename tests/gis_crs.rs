//! `furrow field import` and the data's CRS: a CRS in feet is converted by its unit, Web
//! Mercator (whose grid is not the ground's metres) goes through WGS84 into UTM, a field
//! across the antimeridian gets the UTM zone it lies in, and coordinates or files that
//! cannot be a field are refused in words that say why (fixtures GDAL made, their true
//! values in tests/fixtures/gis/README.md).

use furrow::field::{Field, GeoReference};

use crate::gis::{ORIGIN, fixture, import, near, origin_of, refused};
use crate::support::{furrow, stderr, stdout};

/// The true small field: 8 rows 0.76 m apart, 60 m long, at azimuth 10 in UTM 16N.
fn assert_small(field: &Field, spacing_tolerance_m: f64, length_tolerance_m: f64) {
    assert_eq!(field.rows(), 8);
    let (s, l) = (field.row_spacing_m(), field.row_length_m());
    assert!(near(s, 0.76, spacing_tolerance_m), "spacing {s}");
    assert!(near(l, 60.0, length_tolerance_m), "length {l}");
}

/// Where a field's origin is in UTM 16N (the fixtures' CRS).
fn origin_in_utm16(field: &Field) -> (f64, f64) {
    let geo = field.geo().expect("geo-referenced").geo().expect("PROJ sets up");
    let (lat, lon) = geo.wgs84_from_field(0.0, 0.0).expect("converts");
    let utm = GeoReference {
        crs: "EPSG:32616".into(),
        origin_easting_m: 0.0,
        origin_northing_m: 0.0,
        row_azimuth_deg: 0.0,
    };
    utm.geo().expect("PROJ sets up").crs_from_wgs84(lat, lon).expect("converts")
}

#[test]
fn a_web_mercator_field_goes_through_wgs84_into_utm() {
    // It once imported as 0.9986 m x 79.1 m: Web Mercator's grid is 1.318 of the ground here.
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, field) = import(dir.path(), &[&fixture("small.3857.geojson")], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let field = field.expect("written");
    assert_small(&field, 1e-3, 0.02);
    let geo = field.geo().expect("geo-referenced");
    assert_eq!(geo.crs, "EPSG:32616");
    assert!(near(geo.row_azimuth_deg, 10.0, 0.01), "{}", geo.row_azimuth_deg);
    let (e, n) = origin_of(&field);
    assert!(near(e, ORIGIN.0, 0.02) && near(n, ORIGIN.1, 0.02), "({e}, {n})");
    let text = stdout(&out);
    assert!(text.contains("the data's CRS, EPSG:3857, does not measure metres there"), "{text}");
    assert!(text.contains("1.3183 m of its grid"), "{text}");
    assert!(text.contains("so the data goes through WGS84 into UTM"), "{text}");
}

#[test]
fn a_field_in_us_survey_feet_is_converted_by_its_unit() {
    // It once imported as 2.4945 m x 196.9 m: feet read as metres.
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, field) = import(dir.path(), &[&fixture("small.2966.geojson")], &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let field = field.expect("written");
    // Indiana East's grid and UTM 16N's differ by 0.05 % here, and both from the ground.
    assert_small(&field, 0.76 * 1e-3, 60.0 * 1e-3);
    assert_eq!(field.geo().expect("geo").crs, "EPSG:2966");
    // The field file's origin is in metres: through the foot, it is the same place.
    let (e, n) = origin_in_utm16(&field);
    assert!(near(e, ORIGIN.0, 0.02) && near(n, ORIGIN.1, 0.02), "({e}, {n})");
    let text = stdout(&out);
    assert!(text.contains("projected in EPSG:2966 (US survey foot, 0.3048006 m)"), "{text}");
    assert!(text.contains("the coordinates are converted to metres"), "{text}");
}

#[test]
fn a_field_across_the_antimeridian_gets_the_utm_zone_it_lies_in() {
    // Once "UTM zone 3N ... 164.99991 W", spacing 0.7851 m, azimuth 13.19; with east-west
    // rows zone 30N and a northing of 18,889,029 m.
    let dir = tempfile::tempdir().expect("temp dir");
    for (file, azimuth, west_m) in
        [("antimeridian.geojson", 10.0, 12.0), ("antimeridian-east.geojson", 100.0, 35.0)]
    {
        let (out, field) = import(dir.path(), &[&fixture(file)], &["--force"]);
        assert_eq!(out.status.code(), Some(0), "{file}: {}", stderr(&out));
        let field = field.expect("written");
        assert_small(&field, 1e-3, 0.02);
        let geo = field.geo().expect("geo-referenced");
        assert_eq!(geo.crs, "EPSG:32760", "{file}");
        assert!(near(geo.row_azimuth_deg, azimuth, 0.01), "{file}: {}", geo.row_azimuth_deg);
        let (e, n) = origin_of(&field);
        assert!(near(e, 819_789.017 - west_m, 0.02) && near(n, 8_140_148.366, 0.02), "({e}, {n})");
        let text = stdout(&out);
        assert!(text.contains("UTM zone 60S, the zone of the field's centre, 16."), "{text}");
        assert!(text.contains(", 179.9999") && text.contains(" E)"), "{text}");
    }
}

#[test]
fn a_dbf_with_fewer_records_than_shapes_is_refused() {
    // short-dbf.shp: pond-rows' 12 shapes with the .dbf of its first 3 features.
    let text = refused(&[&fixture("short-dbf.shp")], &[]);
    assert!(text.contains("its .dbf has 3 records for the .shp's 12 shapes"), "{text}");
    assert!(text.contains("export the layer again"), "{text}");
}

#[test]
fn coordinates_beyond_the_earth_are_refused_for_what_they_are() {
    let dir = tempfile::tempdir().expect("temp dir");
    let line = |x: &str| {
        format!(
            r#"{{"type":"Feature","properties":{{}},"geometry":{{"type":"LineString","coordinates":[[{x},4483210],[500123,4483310]]}}}}"#
        )
    };
    let utm = r#""crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::32616"}}"#;
    let far = dir.path().join("far.geojson");
    let features = [line("1e15"), line("500124")].join(",");
    let text = format!(r#"{{"type":"FeatureCollection",{utm},"features":[{features}]}}"#);
    std::fs::write(&far, text).expect("written");
    // It once said "PROJ does not know the CRS EPSG:32616".
    let text = refused(&[far.to_str().expect("utf-8")], &[]);
    assert!(text.contains("coordinates (1e15, 4483210) lie farther from the origin"), "{text}");
    assert!(!text.contains("does not know the CRS"), "{text}");
    // 1e308 in degrees is printed as 1e308, not 309 digits.
    let huge = dir.path().join("huge.geojson");
    let wgs84 = r#"{"type":"LineString","coordinates":[[1e308,40.5],[-87,40.5]]}"#;
    std::fs::write(&huge, wgs84).expect("written");
    let text = refused(&[huge.to_str().expect("utf-8")], &[]);
    assert!(text.contains("coordinates (1e308, 40.5) are not degrees"), "{text}");
    assert!(!text.contains("00000000"), "{text}");
}

#[test]
fn import_into_a_folder_writes_name_yaml_in_it() {
    // It once said "DIR exists; add --force", and with --force "Is a directory".
    let dir = tempfile::tempdir().expect("temp dir");
    let folder = dir.path().to_str().expect("utf-8");
    let args = ["field", "import", "tests/fixtures/gis/rotated.geojson", "-o", folder];
    let out = furrow(&args, "");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let written = dir.path().join("rotated.yaml");
    assert!(stdout(&out).contains(&format!("wrote {}", written.display())), "{}", stdout(&out));
    assert_eq!(Field::load(&written).expect("loads").rows(), 24);
    // Again: the file in the folder exists now, and that is what the error names.
    let again = furrow(&args, "");
    assert_eq!(again.status.code(), Some(4), "{}", stderr(&again));
    assert!(
        stderr(&again).contains(&format!("{} exists", written.display())),
        "{}",
        stderr(&again)
    );
}
