//! `furrow field`: `import` makes a field file from GIS data (row lines, a boundary,
//! keep-outs, alleys) and says what it found; `show` prints a field for a person and writes
//! it as GeoJSON for QGIS.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::CliError;
use super::common::{Force, output_error, output_failure, write_json_files};
use crate::field::Field;
use crate::gis::{self, Tolerances};

#[derive(Args, Debug)]
pub struct FieldArgs {
    #[command(subcommand)]
    pub command: FieldCommand,
}

#[derive(Subcommand, Debug)]
pub enum FieldCommand {
    /// Make a field file from GIS data: row centre lines (LineStrings, one per row or its
    /// pieces between alleys, in any order and direction), optionally the field boundary
    /// (a polygon: the headlands), keep-outs on the headlands and alleys (polygons), from
    /// GeoJSON, ESRI Shapefile (.shp with .dbf and .prj) or KML/KMZ. Prints what it found
    /// and writes it at the top of the file.
    Import(ImportArgs),
    /// Print a field (rows, lanes, alleys, blocks, obstacles, geo-reference, area), and
    /// with --geojson write it in WGS84 for QGIS.
    Show(ShowArgs),
}

#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The GIS files: .geojson/.json, .shp, .kml, .kmz (several layers may be given).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// The CRS of files that state none (a shapefile without .prj), e.g. EPSG:32616.
    #[arg(long)]
    crs: Option<String>,
    /// The field's name (default: the boundary's `field` attribute, or the first file's
    /// name).
    #[arg(long)]
    name: Option<String>,
    /// Where to write the field file (default fields/NAME.yaml; a folder: NAME.yaml in
    /// it); never over an existing file without --force.
    #[arg(short = 'o', long = "out")]
    out: Option<PathBuf>,
    /// Refuse a row with a vertex farther than this from its straight line, or from a line
    /// parallel to the others (metres).
    #[arg(long, default_value_t = Tolerances::default().max_deviation_m)]
    max_deviation_m: f64,
    /// Refuse a row more than this off the common direction (degrees).
    #[arg(long, default_value_t = Tolerances::default().max_angle_deg)]
    max_angle_deg: f64,
    /// Refuse adjacent rows whose spacing differs from the median by more than this
    /// fraction.
    #[arg(long, default_value_t = Tolerances::default().max_spacing_spread)]
    max_spacing_spread: f64,
    /// Name rows whose ends lie farther than this from the common extent (metres).
    #[arg(long, default_value_t = Tolerances::default().max_end_offset_m)]
    max_end_offset_m: f64,
    #[command(flatten)]
    force: Force,
}

#[derive(Args, Debug)]
pub struct ShowArgs {
    /// A field file, `fields/NAME.yaml`, or a built-in field's name.
    field: String,
    /// Write the field's lines (rows, lanes, blocked stretches) to this file and its areas
    /// (boundary, headlands, alleys, obstacles) to NAME.areas.geojson beside it, in WGS84
    /// (the field needs a geo-reference).
    #[arg(long)]
    geojson: Option<PathBuf>,
    #[command(flatten)]
    force: Force,
}

pub fn field(args: FieldArgs) -> Result<(), CliError> {
    match args.command {
        FieldCommand::Import(args) => import(args),
        FieldCommand::Show(args) => show(args),
    }
}

fn tolerances(args: &ImportArgs) -> Result<Tolerances, CliError> {
    for (flag, value) in [
        ("--max-deviation-m", args.max_deviation_m),
        ("--max-angle-deg", args.max_angle_deg),
        ("--max-spacing-spread", args.max_spacing_spread),
        ("--max-end-offset-m", args.max_end_offset_m),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CliError::Usage(format!("{flag} must be a positive number, not {value}")));
        }
    }
    Ok(Tolerances {
        max_deviation_m: args.max_deviation_m,
        max_angle_deg: args.max_angle_deg,
        max_spacing_spread: args.max_spacing_spread,
        max_end_offset_m: args.max_end_offset_m,
    })
}

fn import(args: ImportArgs) -> Result<(), CliError> {
    let tolerances = tolerances(&args)?;
    let report = |e: gis::ImportError| CliError::Input(miette::Report::new(e));
    let layers = args
        .files
        .iter()
        .map(|f| gis::read(f, args.crs.as_deref()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(report)?;
    let options = gis::Options { name: args.name.clone(), tolerances };
    let imported = gis::import(&layers, &options).map_err(report)?;
    let out = match &args.out {
        // A folder: the field's file in it, as `fields/` is by default.
        Some(dir) if dir.is_dir() => dir.join(file_name(imported.field.name())?),
        Some(out) => out.clone(),
        None => Path::new("fields").join(file_name(imported.field.name())?),
    };
    let inputs: Vec<&Path> = args.files.iter().map(PathBuf::as_path).collect();
    // The default folder (fields/) is made when the file is written.
    crate::files::check_output_to(&out, &inputs, args.force.force, args.out.is_none())
        .map_err(output_failure)?;
    let sources: Vec<String> = args.files.iter().map(|f| f.display().to_string()).collect();
    let mut imported = imported;
    imported.warnings.extend(imported.field.unit_warnings());
    let text = gis::to_yaml(&imported.raw, &imported.report, &imported.warnings, &sources);
    // The file must read back as the field the import checked.
    let again = Field::from_yaml_str(&text, &out.display().to_string())?;
    if again != imported.field {
        return Err(CliError::Output(format!(
            "the field file written for {} does not read back as the imported field (a bug: please report it)",
            out.display()
        )));
    }
    if args.out.is_none()
        && let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir).map_err(output_error)?;
    }
    crate::files::write_output(&out, text.as_bytes(), &inputs, args.force.force)
        .map_err(output_failure)?;
    let mut stdout = std::io::stdout().lock();
    let mut say = |line: String| writeln!(stdout, "{line}").map_err(output_error);
    for line in &imported.report {
        say(line.clone())?;
    }
    for line in &imported.warnings {
        say(format!("warning: {line}"))?;
    }
    say(format!("wrote {} (field {})", out.display(), imported.field.name()))
}

/// `NAME.yaml`, for a name that is a plain file name.
fn file_name(name: &str) -> Result<String, CliError> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\'])
        && name.chars().all(|c| !c.is_control());
    if !plain {
        return Err(CliError::Usage(format!(
            "the field's name {name:?} is no file name: give the file with -o FILE"
        )));
    }
    Ok(format!("{name}.yaml"))
}

/// The areas layer beside `--geojson FILE`: `NAME.areas.geojson`.
pub(super) fn areas_layer(lines: &Path) -> PathBuf {
    let stem = lines.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    lines.with_file_name(format!("{stem}.areas.geojson"))
}

fn show(args: ShowArgs) -> Result<(), CliError> {
    let field = crate::field::resolve(&args.field)?;
    let input = Path::new(&args.field);
    let inputs: Vec<&Path> = if input.is_file() { vec![input] } else { Vec::new() };
    if let Some(lines) = &args.geojson {
        // A device or FIFO has no folder for the areas beside it (no /dev/null.areas.geojson).
        let areas = (!crate::files::is_stream(lines)).then(|| areas_layer(lines));
        if areas.is_none() {
            err_line!(
                "note: --geojson {} is not a file, so the areas layer that goes beside one (NAME.areas.geojson) was not written; give a file for it",
                lines.display()
            );
        }
        for file in std::iter::once(lines).chain(&areas) {
            crate::files::check_output(file, &inputs, args.force.force).map_err(output_failure)?;
        }
        let layers = gis::field_layers(&field).map_err(|e| CliError::Unplanned(e.to_string()))?;
        let mut files = vec![(lines.as_path(), &layers.lines)];
        files.extend(areas.iter().map(|areas| (areas.as_path(), &layers.areas)));
        write_json_files(&files, &inputs, args.force.force)?;
    }
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(gis::describe(&field).as_bytes()).map_err(output_error)?;
    for warning in field.unit_warnings() {
        writeln!(stdout, "warning: {warning}").map_err(output_error)?;
    }
    Ok(())
}
