//! Why an import was refused: each error names the file and the feature, says what is
//! wrong in the field's terms, and its help says how to fix the data or which option to
//! give. Rendered with miette at the CLI.

use super::layers::Place;
use crate::field::number;

#[derive(Debug, Clone, PartialEq, thiserror::Error, miette::Diagnostic)]
pub enum ImportError {
    #[error("cannot read {file}: {message}")]
    Read { file: String, message: String },

    #[error("{file} is not a file furrow imports")]
    #[diagnostic(help(
        "furrow imports GeoJSON (.geojson, .json), ESRI Shapefile (.shp with its .dbf and .prj) and KML (.kml, .kmz)"
    ))]
    Format { file: String },

    #[error("{file} is not valid {format}: {message}")]
    #[diagnostic(help("check the file in QGIS or with `ogrinfo {file}`"))]
    Parse { file: String, format: &'static str, message: String },

    #[error("{file} has no .prj beside it, so its coordinates have no CRS")]
    #[diagnostic(help(
        "give the data's CRS with --crs, e.g. --crs EPSG:32616 (UTM zone 16N) or --crs EPSG:4326 (longitude/latitude)"
    ))]
    NoPrj { file: String },

    #[error("{file}: PROJ does not know the CRS {crs}: {message}")]
    #[diagnostic(help("name the CRS as AUTHORITY:CODE, e.g. EPSG:32616"))]
    UnknownCrs { file: String, crs: String, message: String },

    #[error("{file} says its CRS is {stated}, but --crs says {given}")]
    #[diagnostic(help(
        "--crs is for files that state no CRS (a shapefile without a .prj); leave it out"
    ))]
    CrsConflict { file: String, stated: String, given: String },

    #[error("{place}: points are not part of a field")]
    #[diagnostic(help(
        "a field is row lines (LineStrings) and polygons; sample points belong in a mission (`sample at LAT, LON`): remove them or import only the layers of the field"
    ))]
    Points { place: Place },

    #[error("no features in {files}")]
    #[diagnostic(help("export the layer with its features, or name the right file"))]
    NoFeatures { files: String },

    #[error("{place}: coordinates ({}, {}) look like latitude and longitude swapped", number(.x), number(.y))]
    #[diagnostic(help(
        "GeoJSON, KML and shapefiles in EPSG:4326 give longitude first ([lon, lat]); read so, this point lies at latitude {}, beyond the 80 S to 84 N where UTM (and farming) reaches. Re-export with the axes in that order", number(.y)
    ))]
    Swapped { place: Place, x: f64, y: f64 },

    #[error("{place}: ({}, {}) is a place near a pole, beyond the UTM zones (80 S to 84 N)", number(.x), number(.y))]
    #[diagnostic(help(
        "check the coordinates: GeoJSON and KML give longitude first, then latitude"
    ))]
    Polar { place: Place, x: f64, y: f64 },

    #[error("{place}: coordinates ({}, {}) are not degrees, but the CRS ({crs}) is geographic", number(.x), number(.y))]
    #[diagnostic(help(
        "the data is probably in a projected CRS (metres): fix its .prj, or for a file with none give --crs EPSG:XXXX"
    ))]
    NotDegrees { place: Place, x: f64, y: f64, crs: String },

    #[error(
        "{place}: coordinates ({}, {}) look like degrees, but the CRS ({crs}) is projected, in metres", number(.x), number(.y)
    )]
    #[diagnostic(help(
        "the data is probably longitude/latitude: fix its .prj, or for a file with none give --crs EPSG:4326"
    ))]
    DegreesInProjected { place: Place, x: f64, y: f64, crs: String },

    #[error(
        "{place}: coordinates ({}, {}) lie farther from the origin of {crs} than any place on the earth (40,000 km)", number(.x), number(.y)
    )]
    #[diagnostic(help(
        "check the feature's coordinates (a unit or an exponent typed wrong?) and the file's CRS"
    ))]
    NotOnEarth { place: Place, x: f64, y: f64, crs: String },

    #[error("{file}: PROJ cannot put the data's centre ({}, {}) in {crs} on the earth: {message}", number(.x), number(.y))]
    #[diagnostic(help("check the features' coordinates and the file's CRS"))]
    OffEarth { file: String, x: f64, y: f64, crs: String, message: String },

    #[error("no row lines in {files}")]
    #[diagnostic(help(
        "rows are LineStrings, one per row (or its pieces broken at alleys), in any order and direction; a feature or layer named `lane`, `trip` or `headland` is not a row"
    ))]
    NoRows { files: String },

    #[error("one row in {files}: furrow fits the spacing between rows")]
    #[diagnostic(help(
        "digitise at least two rows (and their neighbours, for a check of the spacing)"
    ))]
    OneRow { files: String },

    #[error("{place}: a row line of one point, or all its points in one place")]
    #[diagnostic(help("delete the feature or digitise the row"))]
    Degenerate { place: Place },

    #[error("{first} and {second} cross")]
    #[diagnostic(help(
        "furrow's rows are straight and parallel and never meet: a line joined across two rows? split or redraw it"
    ))]
    Crossing { first: Place, second: Place },

    #[error("{first} and {second} lie on the same stretch of row {row}")]
    #[diagnostic(help("the row is digitised twice: delete one of the lines"))]
    Overlap { row: usize, first: Place, second: Place },

    #[error(
        "row {row} is curved: a vertex of {place} lies {deviation_m:.3} m from the row's straight line (tolerance {tolerance_m} m)"
    )]
    #[diagnostic(help(
        "furrow's model is straight rows: import the straight part of the field (split it into blocks), or raise --max-deviation-m if the digitising is this rough"
    ))]
    Curved { row: usize, place: Place, deviation_m: f64, tolerance_m: f64 },

    #[error(
        "row {row} ({place}) is not parallel to the others: {angle_deg:.3} deg off their direction, its vertices up to {off_m:.3} m from a parallel line (tolerances {tolerance_deg} deg, {tolerance_m} m)"
    )]
    #[diagnostic(help(
        "furrow's rows are parallel: check the row's digitising, import blocks of parallel rows separately, or raise --max-angle-deg / --max-deviation-m"
    ))]
    NotParallel {
        row: usize,
        place: Place,
        angle_deg: f64,
        off_m: f64,
        tolerance_deg: f64,
        tolerance_m: f64,
    },

    #[error(
        "uneven spacing: rows {row} and {next} ({place}) are {gap_m:.3} m apart, the median spacing is {median_m:.3} m ({percent:.1} % off; tolerance {tolerance_percent} %)"
    )]
    #[diagnostic(help(
        "every lane is one spacing wide in furrow's model: a missing row (digitise it), an extra line (delete it), or a field of two spacings (import each block); --max-spacing-spread raises the tolerance"
    ))]
    Uneven {
        row: usize,
        next: usize,
        place: Place,
        gap_m: f64,
        median_m: f64,
        percent: f64,
        tolerance_percent: f64,
    },

    #[error(
        "{place}: its `row` number {number} is out of order across the field (row {row} by place)"
    )]
    #[diagnostic(help(
        "number the rows in the order they lie across the field, or remove the `row` attribute"
    ))]
    Numbering { row: usize, place: Place, number: i64 },

    #[error("{place}: {message}")]
    #[diagnostic(help("{help}"))]
    Feature { place: Place, message: String, help: String },

    #[error("the imported field does not check: {message}")]
    #[diagnostic(help("{help}"))]
    Field { message: String, help: String },
}
