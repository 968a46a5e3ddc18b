//! The architecture ARCHITECTURE.md states, checked on the source: which module may import
//! which (layers only import downwards), no import circle among the files, the mission's
//! syntax seen only by `mission` and the CLI, and nothing below the CLI printing.
//!
//! Imports are read as text (`crate::a::b` paths, `use crate::{a, b}` groups) outside
//! comments and test modules: the code keeps to `use crate::...` and `super::...` paths, and
//! a path written any other way would have to name the crate, which this would see too.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::support::ROOT;

/// What each top-level module of the library may import, besides itself. The order is the
/// layering, lowest first: a module names only modules above it in this list.
const MAY_IMPORT: &[(&str, &[&str])] = &[
    ("units", &[]),
    ("lines", &[]),
    ("suggest", &[]),
    ("input", &[]),
    ("snippet", &[]),
    ("files", &[]),
    ("field", &["input", "snippet", "suggest"]),
    ("robot", &["field"]),
    ("gis", &["field", "input"]),
    ("rl", &[]),
    ("control", &["robot"]),
    ("planner", &["field", "robot", "rl"]),
    ("batch", &["lines", "planner"]),
    ("bench", &["batch", "field", "planner", "robot"]),
    ("mission", &["field", "robot", "planner", "input", "snippet", "suggest"]),
    ("program", &["field", "robot", "planner", "mission", "gis", "units"]),
    (
        "sim",
        &["field", "robot", "control", "planner", "mission", "program", "lines", "units", "files"],
    ),
    ("amiga", &["field", "robot", "control", "sim", "suggest"]),
    ("records", &["field", "mission", "program", "gis", "sim", "lines", "units"]),
    ("live", &["field", "robot", "control", "planner", "mission", "program", "sim", "units"]),
    ("tui", &["field", "robot", "planner", "mission", "program", "sim", "live", "units"]),
];

/// The CLI sees everything; nothing sees the CLI.
const EDGE: &str = "cli";

/// Paths only `mission` itself and the CLI may name: the syntax of mission files.
const MISSION_SYNTAX: &[&str] = &["mission::dsl", "mission::yaml", "mission::raw"];

/// A source file: its module path (`planner::hybrid::grid`), its text without comments and
/// test modules.
struct File {
    path: PathBuf,
    module: String,
    code: String,
}

fn files() -> Vec<File> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("src/ is readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = Path::new(ROOT).join("src");
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    paths.sort();
    paths
        .into_iter()
        .filter(|p| !p.ends_with("main.rs"))
        .map(|path| {
            let rel = path.strip_prefix(&src).expect("under src").with_extension("");
            let module = rel.to_string_lossy().replace('/', "::");
            let module = if module == "lib" { String::new() } else { module };
            let text = std::fs::read_to_string(&path).expect("readable");
            File { path, module, code: code_of(&text) }
        })
        .collect()
}

/// The text without `//` comments and without everything from the first `#[cfg(test)]` on
/// (tests sit at the bottom of their file and may use anything).
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or_default();
    text.lines()
        .map(|l| l.split_once("//").map_or(l, |(code, _)| code))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `crate::...` path the code names, `crate::{a::b, c}` groups spread out.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            out.extend(group[..end].split(',').map(|p| path_head(p.trim())));
        } else {
            out.push(path_head(rest));
        }
    }
    out.retain(|p| !p.is_empty());
    out
}

/// The leading `a::b::c` of `text`.
fn path_head(text: &str) -> String {
    let end =
        text.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(text.len());
    text[..end].trim_end_matches(':').to_string()
}

/// The file a path leads into: its longest prefix that is a module of `modules`.
fn target<'m>(path: &str, modules: &'m BTreeSet<String>) -> Option<&'m String> {
    let segments: Vec<&str> = path.split("::").collect();
    (1..=segments.len()).rev().find_map(|k| modules.get(&segments[..k].join("::")))
}

fn top(module: &str) -> &str {
    module.split("::").next().unwrap_or_default()
}

#[test]
fn layers_only_import_downwards() {
    let files = files();
    let allowed: BTreeMap<&str, &[&str]> = MAY_IMPORT.iter().copied().collect();
    let mut wrong = Vec::new();
    for file in &files {
        let from = top(&file.module);
        if from.is_empty() || from == EDGE {
            continue;
        }
        let Some(may) = allowed.get(from) else {
            wrong.push(format!("{}: module `{from}` is not in MAY_IMPORT", file.path.display()));
            continue;
        };
        for path in crate_paths(&file.code) {
            let to = top(&path);
            if to != from && !may.contains(&to) {
                wrong.push(format!("{}: `{from}` imports `crate::{path}`", file.path.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the layering:\n{}", wrong.join("\n"));
    // The table itself is a layering: a module names only modules listed before it.
    for (i, (module, may)) in MAY_IMPORT.iter().enumerate() {
        for m in *may {
            let below = MAY_IMPORT[..i].iter().any(|(n, _)| n == m);
            assert!(below, "`{module}` may import `{m}`, which is not below it");
        }
    }
}

#[test]
fn no_import_circle_among_the_files() {
    let files = files();
    let modules: BTreeSet<String> = files.iter().map(|f| f.module.clone()).collect();
    let mut edges: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for file in &files {
        let out = edges.entry(&file.module).or_default();
        for path in crate_paths(&file.code) {
            if let Some(to) = target(&path, &modules).filter(|to| **to != file.module) {
                out.insert(to);
            }
        }
    }
    // Depth-first search for a back edge; the circle is the stack from its target.
    fn visit<'a>(
        at: &'a str,
        edges: &BTreeMap<&'a str, BTreeSet<&'a str>>,
        done: &mut BTreeSet<&'a str>,
        stack: &mut Vec<&'a str>,
    ) -> Option<Vec<&'a str>> {
        if let Some(i) = stack.iter().position(|m| *m == at) {
            return Some(stack[i..].to_vec());
        }
        if !done.insert(at) {
            return None;
        }
        stack.push(at);
        for next in edges.get(at).into_iter().flatten() {
            if let Some(circle) = visit(next, edges, done, stack) {
                return Some(circle);
            }
        }
        stack.pop();
        None
    }
    let mut done = BTreeSet::new();
    for module in edges.keys() {
        let circle = visit(module, &edges, &mut done, &mut Vec::new());
        assert_eq!(circle, None, "an import circle among src/ files");
    }
}

#[test]
fn only_mission_and_the_cli_know_the_mission_syntax() {
    let mut wrong = Vec::new();
    for file in files() {
        if matches!(top(&file.module), "mission" | EDGE) {
            continue;
        }
        for path in crate_paths(&file.code) {
            if MISSION_SYNTAX.iter().any(|s| path.starts_with(s)) {
                wrong.push(format!("{}: crate::{path}", file.path.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "mission syntax seen outside mission:\n{}", wrong.join("\n"));
}

#[test]
fn nothing_below_the_cli_prints() {
    // The terminal UI's edge draws on the terminal it owns; everything else hands text up.
    let drawing = ["tui::term"];
    let printing = ["println!", "eprintln!", "print!(", "eprint!(", "io::stdout()", "io::stderr()"];
    let mut wrong = Vec::new();
    for file in files() {
        if top(&file.module) == EDGE || drawing.contains(&file.module.as_str()) {
            continue;
        }
        for p in printing {
            if file.code.contains(p) {
                wrong.push(format!("{}: {p}", file.path.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "printing below the CLI:\n{}", wrong.join("\n"));
}

/// PROJ objects are made in `field::proj_log` only, so PROJ's log is always captured (a
/// `Proj::new` elsewhere would print `proj_create: ...` on stderr again), and its hook is
/// furrow's only unsafe code.
#[test]
fn only_proj_log_makes_proj_objects_and_holds_unsafe_code() {
    let making = ["Proj::new", "new_known_crs", "ProjBuilder", "create_crs_to_crs", "proj_sys::"];
    let mut wrong = Vec::new();
    for file in files() {
        if file.module == "field::proj_log" {
            assert!(file.code.contains("proj_log_func"), "the hook moved out of proj_log");
            continue;
        }
        for p in making.iter().chain(&["unsafe"]) {
            if file.code.contains(p) {
                wrong.push(format!("{}: {p}", file.path.display()));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "PROJ objects or unsafe code outside field::proj_log:\n{}",
        wrong.join("\n")
    );
}

/// The checker sees what it must: a path in a group, a deep path, and not a comment.
#[test]
fn the_checker_reads_paths_groups_and_skips_comments() {
    let code = code_of(
        "use crate::{field::Field, robot::clearance};\n// crate::tui\nlet x = crate::planner::hybrid::grid::Grid::of(a);\n#[cfg(test)]\nuse crate::cli;",
    );
    assert_eq!(
        crate_paths(&code),
        ["field::Field", "robot::clearance", "planner::hybrid::grid::Grid::of"]
    );
    let modules: BTreeSet<String> =
        ["planner", "planner::hybrid", "planner::hybrid::grid"].map(String::from).into();
    assert_eq!(
        target("planner::hybrid::grid::Grid::of", &modules).map(String::as_str),
        Some("planner::hybrid::grid")
    );
}
