//! Checking a raw field into a [`Field`]: the name, the rows and their dimensions, the
//! alleys, the blocked stretches, the geo-reference and the headland obstacles, one step a
//! function. Every step adds its problems to one list and goes on, so a file's independent
//! problems are reported together, in this order; a step whose input an earlier step
//! refused (a row length out of range) checks nothing against it.

use super::limits::{self, Limit};
use super::obstacle::obstacle;
use super::raw::{RawAlley, RawBlock, RawField, RawObstacle, RawOrigin};
use super::{
    Alley, Block, DEFAULT_HEADLAND_M, DEFAULT_ROW_WIDTH_M, Field, FieldErrorKind, GeoReference,
    Obstacle, geo, lane_bounds,
};

use FieldErrorKind as K;

impl Field {
    /// Checks a raw field into a [`Field`], or every independent problem it has (never an
    /// empty list). The steps: the name (`name`), the rows and their dimensions
    /// (`dimensions`), the alleys (`alleys`), the blocked stretches (`blocks`), the
    /// crossings they give (`crossings`), the geo-reference (`geo_reference`) and the
    /// headland obstacles (`obstacles`).
    pub fn check(raw: RawField) -> Result<Field, Vec<FieldErrorKind>> {
        let mut errors = Vec::new();
        name(&raw.name, &mut errors);
        let dims = dimensions(&raw, &mut errors);
        let alleys = alleys(&raw.alleys, &dims, &mut errors);
        let blocked = blocks(&raw.blocked, &dims, &mut errors);
        let crossings_y_m = crossings(&alleys, dims.row_length_m);
        let geo = geo_reference(raw.crs, raw.origin, raw.row_azimuth_deg, &mut errors);
        let obstacles = obstacles(&raw.obstacles, &dims, &mut errors);
        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(Field {
            name: raw.name,
            rows: dims.rows,
            row_spacing_m: raw.row_spacing_m,
            row_length_m: dims.row_length_m,
            outer_lanes: dims.outer_lanes,
            alleys,
            blocked,
            crossings_y_m,
            headland_m: dims.headland_m,
            row_width_m: dims.row_width_m,
            geo,
            obstacles,
        })
    }
}

/// The rows and sizes of a field as checked, for the later steps: each value as the field
/// keeps it, and whether the ones they are checked against are in range.
struct Dimensions {
    /// The number of rows, clamped into `1..=MAX_ROWS` (an error says when it was not).
    rows: u32,
    outer_lanes: bool,
    row_length_m: f64,
    headland_m: f64,
    row_width_m: f64,
    /// Whether `row_length_m` is in its range: alleys, blocks and obstacles are placed
    /// against it only then.
    length_ok: bool,
    /// Whether `headland_m` is in its range: obstacles are placed against it only then.
    headland_ok: bool,
}

/// Whether `value` of `key` is within `limit`; if not, says so in `errors`.
fn in_range(errors: &mut Vec<K>, key: &str, value: f64, limit: &Limit) -> bool {
    let ok = limit.admits(value);
    if !ok {
        errors.push(K::OutOfRange {
            key: key.to_string(),
            value,
            range: limit.range.clone(),
            why: limit.why,
        });
    }
    ok
}

/// The name step: a field has a name, of printable text.
fn name(name: &str, errors: &mut Vec<K>) {
    if name.trim().is_empty() {
        errors.push(K::EmptyName);
    } else if let Some(c) = limits::unprintable(name) {
        errors.push(K::Unprintable { what: "`name`".into(), code: limits::code_point(c) });
    }
}

/// The dimensions step: the number of rows, the spacing, length, headland and plant band
/// each in its range (the band narrower than the spacing), and at least one lane.
fn dimensions(raw: &RawField, errors: &mut Vec<K>) -> Dimensions {
    if raw.rows < 1 {
        errors.push(K::NoRows { rows: raw.rows });
    } else if raw.rows > limits::MAX_ROWS {
        errors.push(K::TooManyRows { rows: raw.rows });
    }
    let rows = u32::try_from(raw.rows.clamp(1, limits::MAX_ROWS)).unwrap_or(1);
    let spacing_ok = in_range(errors, "row_spacing_m", raw.row_spacing_m, &limits::ROW_SPACING_M);
    let length_ok = in_range(errors, "row_length_m", raw.row_length_m, &limits::ROW_LENGTH_M);
    let headland_m = raw.headland_m.unwrap_or(DEFAULT_HEADLAND_M);
    let row_width_m = raw.row_width_m.unwrap_or(DEFAULT_ROW_WIDTH_M);
    let headland_ok = in_range(errors, "headland_m", headland_m, &limits::HEADLAND_M);
    let width_ok = in_range(errors, "row_width_m", row_width_m, &limits::ROW_WIDTH_M);
    if spacing_ok && width_ok && row_width_m >= raw.row_spacing_m {
        errors.push(K::RowTooWide { row_width_m, row_spacing_m: raw.row_spacing_m });
    }
    let outer_lanes = raw.outer_lanes.unwrap_or(true);
    if raw.rows == 1 && !outer_lanes {
        errors.push(K::NoLanes);
    }
    Dimensions {
        rows,
        outer_lanes,
        row_length_m: raw.row_length_m,
        headland_m,
        row_width_m,
        length_ok,
        headland_ok,
    }
}

/// The alleys step: each alley's width in range and the alley strictly inside the rows,
/// none overlapping another; the alleys sorted by `y_m`.
fn alleys(raw: &[RawAlley], dims: &Dimensions, errors: &mut Vec<K>) -> Vec<Alley> {
    let row_length_m = dims.row_length_m;
    let mut alleys = Vec::with_capacity(raw.len());
    for (index, a) in raw.iter().enumerate() {
        let key = format!("alleys[{index}].width_m");
        if !in_range(errors, &key, a.width_m, &limits::ALLEY_WIDTH_M) || !dims.length_ok {
            continue;
        }
        let (lo, hi) = (a.y_m - a.width_m / 2.0, a.y_m + a.width_m / 2.0);
        if !(a.y_m.is_finite() && lo > 0.0 && hi < row_length_m) {
            errors.push(K::AlleyOutside {
                index,
                y_m: a.y_m,
                width_m: a.width_m,
                length_m: row_length_m,
            });
            continue;
        }
        alleys.push((index, Alley { y_m: a.y_m, width_m: a.width_m }));
    }
    alleys.sort_by(|a, b| a.1.y_m.total_cmp(&b.1.y_m));
    for pair in alleys.windows(2) {
        let ((i, a), (k, b)) = (pair[0], pair[1]);
        if a.y_m + a.width_m / 2.0 >= b.y_m - b.width_m / 2.0 {
            errors.push(K::AlleysOverlap { first: i.min(k), second: i.max(k) });
        }
    }
    alleys.into_iter().map(|(_, a)| a).collect()
}

/// The blocks step: each blocked stretch on a lane that exists, inside the rows and not
/// empty; the blocks sorted by `(lane, from_y_m)`.
fn blocks(raw: &[RawBlock], dims: &Dimensions, errors: &mut Vec<K>) -> Vec<Block> {
    let row_length_m = dims.row_length_m;
    let (first_lane, last_lane) = lane_bounds(dims.rows, dims.outer_lanes || dims.rows == 1);
    let mut blocked = Vec::with_capacity(raw.len());
    for (index, b) in raw.iter().enumerate() {
        let lane = u32::try_from(b.lane).ok().filter(|l| (first_lane..=last_lane).contains(l));
        let Some(lane) = lane else {
            errors.push(K::BlockLane { index, lane: b.lane, first_lane, last_lane });
            continue;
        };
        if !dims.length_ok {
            continue;
        }
        if !(b.from_y_m.is_finite()
            && b.to_y_m.is_finite()
            && 0.0 <= b.from_y_m
            && b.to_y_m <= row_length_m)
        {
            errors.push(K::BlockOutside {
                index,
                from_y_m: b.from_y_m,
                to_y_m: b.to_y_m,
                length_m: row_length_m,
            });
        } else if b.from_y_m >= b.to_y_m {
            errors.push(K::BlockEmpty { index, from_y_m: b.from_y_m, to_y_m: b.to_y_m });
        } else {
            blocked.push(Block { lane, from_y_m: b.from_y_m, to_y_m: b.to_y_m });
        }
    }
    blocked.sort_by(|a, b| a.lane.cmp(&b.lane).then(a.from_y_m.total_cmp(&b.from_y_m)));
    blocked
}

/// The crossings step: every y where lanes may be changed, 0, each alley centre and the
/// row length, ascending (the alleys are sorted).
fn crossings(alleys: &[Alley], row_length_m: f64) -> Vec<f64> {
    let mut crossings_y_m = Vec::with_capacity(alleys.len() + 2);
    crossings_y_m.push(0.0);
    crossings_y_m.extend(alleys.iter().map(|a| a.y_m));
    crossings_y_m.push(row_length_m);
    crossings_y_m
}

/// The geo-reference step: none, or all three of `crs`, `origin` and `row_azimuth_deg`
/// (checked by `complete_geo`); some of them alone is an error naming the others.
fn geo_reference(
    crs: Option<String>,
    origin: Option<RawOrigin>,
    row_azimuth_deg: Option<f64>,
    errors: &mut Vec<K>,
) -> Option<GeoReference> {
    match (crs, origin, row_azimuth_deg) {
        (None, None, None) => None,
        (Some(crs), Some(origin), Some(row_azimuth_deg)) => {
            Some(complete_geo(crs, &origin, row_azimuth_deg, errors))
        }
        (crs, origin, row_azimuth_deg) => {
            let missing: Vec<&'static str> = [
                ("crs", crs.is_none()),
                ("origin", origin.is_none()),
                ("row_azimuth_deg", row_azimuth_deg.is_none()),
            ]
            .into_iter()
            .filter_map(|(k, m)| m.then_some(k))
            .collect();
            errors.push(K::PartialGeo { missing: missing.join(", ") });
            None
        }
    }
}

/// Where a field file puts its origin.
#[derive(Clone, Copy)]
enum GivenOrigin {
    /// In the CRS: `easting_m` and `northing_m`.
    Crs { easting_m: f64, northing_m: f64 },
    /// In WGS84 degrees: `lat` and `lon`.
    Wgs84 { lat_deg: f64, lon_deg: f64 },
}

/// A geo-reference given in full: the CRS written `AUTHORITY:CODE`, the azimuth and the
/// origin's two numbers in range, and then what PROJ says of the CRS (`geo_checked`).
/// The reference is kept for the field even when a check fails (the field is then refused).
fn complete_geo(
    crs: String,
    origin: &RawOrigin,
    row_azimuth_deg: f64,
    errors: &mut Vec<K>,
) -> GeoReference {
    let code = crs.split_once(':');
    let mut ok = true;
    if !code.is_some_and(|(a, c)| {
        !a.is_empty() && !c.is_empty() && c.chars().all(|ch| ch.is_ascii_digit())
    }) {
        errors.push(K::BadCrs { crs: crs.clone() });
        ok = false;
    }
    ok &= in_range(errors, "row_azimuth_deg", row_azimuth_deg, &limits::ROW_AZIMUTH_DEG);
    let given = given_origin(origin, errors);
    match given {
        Some(GivenOrigin::Wgs84 { lat_deg, lon_deg }) => {
            ok &= in_range(errors, "origin.lat", lat_deg, &limits::LATITUDE_DEG);
            ok &= in_range(errors, "origin.lon", lon_deg, &limits::LONGITUDE_DEG);
        }
        Some(GivenOrigin::Crs { easting_m, northing_m }) => {
            ok &= in_range(errors, "origin.easting_m", easting_m, &limits::CRS_COORDINATE_M);
            ok &= in_range(errors, "origin.northing_m", northing_m, &limits::CRS_COORDINATE_M);
        }
        None => {}
    }
    // Degrees as (lon, lat) until converted: a geographic CRS's error names the UTM zone of
    // that place.
    let (origin_easting_m, origin_northing_m) = match given {
        Some(GivenOrigin::Crs { easting_m, northing_m }) => (easting_m, northing_m),
        Some(GivenOrigin::Wgs84 { lat_deg, lon_deg }) => (lon_deg, lat_deg),
        None => (0.0, 0.0),
    };
    let mut reference = GeoReference { crs, origin_easting_m, origin_northing_m, row_azimuth_deg };
    if ok
        && let Some(given) = given
        && let Err(kind) = geo_checked(&mut reference, given)
    {
        errors.push(kind);
    }
    reference
}

/// The origin's pair of numbers: easting and northing, or latitude and longitude, not
/// both and not half of one.
fn given_origin(origin: &RawOrigin, errors: &mut Vec<K>) -> Option<GivenOrigin> {
    match (origin.easting_m, origin.northing_m, origin.lat, origin.lon) {
        (Some(easting_m), Some(northing_m), None, None) => {
            Some(GivenOrigin::Crs { easting_m, northing_m })
        }
        (None, None, Some(lat_deg), Some(lon_deg)) => Some(GivenOrigin::Wgs84 { lat_deg, lon_deg }),
        (Some(_), _, Some(_), _)
        | (Some(_), _, _, Some(_))
        | (_, Some(_), Some(_), _)
        | (_, Some(_), _, Some(_)) => {
            errors.push(K::BadOrigin { why: "mixes easting/northing with lat/lon: give one pair" });
            None
        }
        _ => {
            errors.push(K::BadOrigin { why: "needs easting_m and northing_m, or lat and lon" });
            None
        }
    }
}

/// A geo-reference checked: its CRS projected, an origin given in degrees put into it, and
/// the CRS measuring metres at the origin.
fn geo_checked(reference: &mut GeoReference, given: GivenOrigin) -> Result<(), FieldErrorKind> {
    reference.check_projected()?;
    if let GivenOrigin::Wgs84 { lat_deg, lon_deg } = given {
        let (easting_m, northing_m) =
            geo::crs_from_wgs84(&reference.crs, lat_deg, lon_deg).map_err(|e| {
                FieldErrorKind::UnknownCrs { crs: reference.crs.clone(), message: e.message }
            })?;
        (reference.origin_easting_m, reference.origin_northing_m) = (easting_m, northing_m);
    }
    reference.check_measures()
}

/// The obstacles step: each obstacle a simple polygon on one headland, checked only when
/// the row length and the headland are in range.
fn obstacles(raw: &[RawObstacle], dims: &Dimensions, errors: &mut Vec<K>) -> Vec<Obstacle> {
    let mut obstacles = Vec::with_capacity(raw.len());
    if dims.length_ok && dims.headland_ok {
        for (index, o) in raw.iter().enumerate() {
            match obstacle(index, o, dims.row_length_m, dims.headland_m) {
                Ok(o) => obstacles.push(o),
                Err(kind) => errors.push(kind),
            }
        }
    }
    obstacles
}
