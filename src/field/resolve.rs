//! Finding a field by what a user typed: a file, `fields/NAME.yaml`, or one of the fields
//! shipped in the binary ([`builtin`]).

use std::path::Path;

use super::{Field, FieldError};

/// The fields shipped in `fields/`, built into the binary so that `furrow bench` and the
/// examples run from any directory.
pub mod builtin {
    /// `(name, YAML text)` of every shipped field.
    pub const FIELDS: &[(&str, &str)] = &[
        ("paper-65", include_str!("../../fields/paper-65.yaml")),
        ("iowa-corn", include_str!("../../fields/iowa-corn.yaml")),
        ("demo-8", include_str!("../../fields/demo-8.yaml")),
        ("yard-12", include_str!("../../fields/yard-12.yaml")),
    ];

    /// The YAML text of a shipped field, by name.
    pub fn yaml(name: &str) -> Option<&'static str> {
        FIELDS.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
    }
}

/// Finds a field by what a user typed: an existing file path, then `fields/NAME.yaml` in the
/// working directory, then a shipped field of that name.
pub fn resolve(spec: &str) -> Result<Field, FieldError> {
    let path = Path::new(spec);
    if path.is_file() {
        return Field::load(path);
    }
    let local = Path::new("fields").join(format!("{spec}.yaml"));
    if local.is_file() {
        return Field::load(&local);
    }
    if let Some(text) = builtin::yaml(spec) {
        return Field::from_yaml_str(text, &format!("<built-in field {spec}>"));
    }
    Err(FieldError::not_found(spec))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_fields_load() {
        for (name, text) in builtin::FIELDS {
            let f = Field::from_yaml_str(text, name).unwrap();
            assert_eq!(f.name(), *name);
        }
    }
}
