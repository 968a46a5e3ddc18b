//! The README's example missions are real: both check clean and say the same thing.

use std::path::Path;

use furrow::mission::{self, Source};

use crate::support::ROOT;

/// The code block that contains `marker`, without its fences.
fn block_containing(readme: &str, marker: &str) -> String {
    let at = readme.find(marker).unwrap_or_else(|| panic!("README has `{marker}`"));
    let open = readme[..at].rfind("```").expect("an opening fence");
    let body = &readme[open..];
    let body = &body[body.find('\n').expect("fence line") + 1..];
    body[..body.find("```").expect("closing fence")].to_string()
}

#[test]
fn readme_missions_check_clean_and_agree() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).expect("README");
    let dsl = block_containing(&readme, "# a mission in the mission language");
    let yaml = block_containing(&readme, "# the same mission in YAML");
    let check = |name: &str, text: String| {
        // Placed beside the shipped missions, so the field resolves as theirs does.
        let c = mission::check(Source::new(Path::new(ROOT).join("missions").join(name), text));
        assert!(c.diagnostics.is_empty(), "{name}: {:#?}", c.diagnostics);
        c.mission.expect("clean")
    };
    assert_eq!(check("readme.mission", dsl), check("readme.yaml", yaml));
}
