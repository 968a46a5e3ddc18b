//! GIS data in and out: a field made from the row lines and polygons people already have
//! (GeoJSON, ESRI Shapefile, KML/KMZ), and a field shown back as GeoJSON for QGIS.
//!
//! `read` turns each file into a [`Layer`] of features (geometry in the file's CRS, the
//! attributes, the layer's name); `import` checks the coordinates against their CRS,
//! projects them into the field's CRS (PROJ), fits straight parallel rows (`fit`), places
//! the polygons (`areas`) and checks the result as any field file (`Field::check`);
//! `report` words what was found and writes the field file; `export` writes a field's
//! features in WGS84. The kind of a feature (row, boundary, keep-out, alley...) is read
//! from a `kind` attribute or its layer's name, else from its geometry (`layers`).

mod areas;
mod crs;
pub mod export;
pub mod fit;
mod import;
mod import_error;
pub mod layers;
mod read;
mod report;

pub use export::{ExportError, FieldLayers, describe, field_layers};
pub use fit::Tolerances;
pub use import::{Imported, Options, import};
pub use import_error::ImportError;
pub use layers::{Feature, Kind, Layer, Place, Shape, SourceCrs};
pub use read::{geojson, read};
pub use report::to_yaml;
