//! Finding the field a mission names: a file beside the mission, a folder of fields, or a
//! shipped field.

use std::path::{Path, PathBuf};

use super::K;
use crate::field::{self, Field};
use crate::mission::did_you_mean;

/// Finds the field a mission names: a path (relative to the mission), or a name looked up as
/// `fields/NAME.yaml` beside the mission, beside the mission's folder, and in the working
/// directory, then among the shipped fields. A broken field file gives one error per problem,
/// each naming the file's line. Returns the field and the file it came from (none for a
/// shipped field).
pub fn resolve_field(name: &str, mission_dir: &Path) -> Result<(Field, Option<PathBuf>), Vec<K>> {
    let candidates: Vec<PathBuf> =
        if name.ends_with(".yaml") || name.ends_with(".yml") || name.contains('/') {
            vec![mission_dir.join(name), PathBuf::from(name)]
        } else {
            let file = format!("{name}.yaml");
            vec![
                mission_dir.join("fields").join(&file),
                mission_dir.join("..").join("fields").join(&file),
                Path::new("fields").join(&file),
            ]
        };
    let invalid = |path: String, e: field::FieldError| -> Vec<K> {
        e.all()
            .map(|e| K::FieldInvalid {
                path: path.clone(),
                line: e.line(),
                message: e.kind.to_string(),
                help: e.help_text().map(str::to_string),
            })
            .collect()
    };
    for path in &candidates {
        if path.is_file() {
            return Field::load(path)
                .map(|field| (field, Some(path.clone())))
                .map_err(|e| invalid(path.display().to_string(), e));
        }
    }
    if let Some(text) = field::builtin::yaml(name) {
        return Field::from_yaml_str(text, name)
            .map(|field| (field, None))
            .map_err(|e| invalid(name.to_string(), e));
    }
    // The same file spelt two ways (`fields/x.yaml` and `./fields/x.yaml`) is listed once.
    let mut searched: Vec<String> = Vec::new();
    for path in &candidates {
        let shown = path.strip_prefix(".").unwrap_or(path).display().to_string();
        if !searched.contains(&shown) {
            searched.push(shown);
        }
    }
    let shipped: Vec<&'static str> = field::builtin::FIELDS.iter().map(|(n, _)| *n).collect();
    searched.push(format!("the shipped fields ({})", shipped.join(", ")));
    let suggestion = did_you_mean(name, &shipped);
    Err(vec![K::FieldNotFound { name: name.to_string(), searched, suggestion }])
}
