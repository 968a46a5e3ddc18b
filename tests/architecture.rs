//! The architecture ARCHITECTURE.md states, checked on the source: which module may import
//! which (layers only import downwards), no import circle among the files, the mission's
//! syntax seen only by `mission` and the CLI, and nothing below the CLI printing.
//!
//! Imports are read from the code of every file ([`source`]: comments and literals blanked,
//! test items left out, the production code before and after them kept): `crate::`,
//! `super::` and `self::` paths, use groups nested to any depth, resolved to the file they
//! lead into. A module naming its own child by its bare name (`mod moves; use moves::X;`) is
//! no edge: a parent file is its children's interface, and the children reach it by
//! `super::`; any other path would have to name the crate, which this sees too.

mod source;

use std::collections::{BTreeMap, BTreeSet};

use source::{File, files, imports, target};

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
    ("timing", &["field", "robot", "control"]),
    ("planner", &["field", "robot", "rl", "timing"]),
    ("batch", &["lines", "planner"]),
    ("bench", &["batch", "field", "planner", "robot"]),
    ("mission", &["field", "robot", "planner", "input", "snippet", "suggest"]),
    ("program", &["field", "robot", "planner", "mission", "gis", "units", "timing"]),
    (
        "sim",
        &[
            "field", "robot", "control", "timing", "planner", "mission", "program", "lines",
            "units", "files",
        ],
    ),
    ("calibrate", &["robot", "timing", "sim", "lines"]),
    ("amiga", &["field", "robot", "control", "sim", "suggest"]),
    ("records", &["field", "mission", "program", "gis", "sim", "lines", "units"]),
    ("live", &["field", "robot", "control", "planner", "mission", "program", "sim", "units"]),
    (
        "session",
        &[
            "field", "robot", "files", "planner", "mission", "program", "sim", "amiga", "records",
            "live",
        ],
    ),
    (
        "tui",
        &["field", "robot", "planner", "mission", "program", "sim", "live", "session", "units"],
    ),
];

/// The CLI sees everything; nothing sees the CLI.
const EDGE: &str = "cli";

/// Paths only `mission` itself and the CLI may name: the syntax of mission files.
const MISSION_SYNTAX: &[&str] = &["mission::dsl", "mission::yaml", "mission::raw"];

fn top(module: &str) -> &str {
    module.split("::").next().unwrap_or_default()
}

/// The library's production files (test files may import what they like).
fn production() -> Vec<File> {
    files().into_iter().filter(|f| !f.test).collect()
}

#[test]
fn layers_only_import_downwards() {
    let allowed: BTreeMap<&str, &[&str]> = MAY_IMPORT.iter().copied().collect();
    let mut wrong = Vec::new();
    for file in production() {
        let from = top(&file.module);
        if from.is_empty() || from == EDGE {
            continue;
        }
        let Some(may) = allowed.get(from) else {
            wrong.push(format!("{}: module `{from}` is not in MAY_IMPORT", file.path.display()));
            continue;
        };
        for path in imports(&file.code, &file.module) {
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

/// Which file imports which: `module -> the modules (files) it names`, itself left out.
fn import_graph(files: &[File]) -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeSet<String> = files.iter().map(|f| f.module.clone()).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let out = edges.entry(file.module.clone()).or_default();
        for path in imports(&file.code, &file.module) {
            if let Some(to) = target(&path, &modules).filter(|to| **to != file.module) {
                out.insert(to.clone());
            }
        }
    }
    edges
}

/// Every import circle of `edges`: its strongly connected components of more than one file
/// (Tarjan's algorithm), each sorted, in order.
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct Tarjan<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, (usize, usize)>,
        stack: Vec<&'a str>,
        out: Vec<Vec<String>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, at: &'a str) -> usize {
            let n = self.index.len();
            self.index.insert(at, (n, n));
            self.stack.push(at);
            let mut low = n;
            for next in self.edges.get(at).into_iter().flatten() {
                let next = next.as_str();
                match self.index.get(next) {
                    None => low = low.min(self.visit(next)),
                    Some(&(i, _)) if self.stack.contains(&next) => low = low.min(i),
                    Some(_) => {}
                }
            }
            self.index.insert(at, (n, low));
            if low == n {
                let from = self.stack.iter().rposition(|m| *m == at).expect("on the stack");
                let mut part: Vec<String> = self.stack.drain(from..).map(str::to_string).collect();
                if part.len() > 1 {
                    part.sort();
                    self.out.push(part);
                }
            }
            low
        }
    }
    let mut t = Tarjan { edges, index: BTreeMap::new(), stack: Vec::new(), out: Vec::new() };
    for module in edges.keys() {
        if !t.index.contains_key(module.as_str()) {
            t.visit(module);
        }
    }
    t.out.sort();
    t.out
}

#[test]
fn no_import_circle_among_the_files() {
    let found = circles(&import_graph(&production()));
    let shown: Vec<String> = found.iter().map(|c| c.join(" <-> ")).collect();
    assert!(found.is_empty(), "import circles among src/ files:\n{}", shown.join("\n"));
}

#[test]
fn only_mission_and_the_cli_know_the_mission_syntax() {
    let mut wrong = Vec::new();
    for file in production() {
        if matches!(top(&file.module), "mission" | EDGE) {
            continue;
        }
        for path in imports(&file.code, &file.module) {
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
    for file in production() {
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
/// furrow's only unsafe code. Test code is read too: a test's PROJ object would print.
#[test]
fn only_proj_log_makes_proj_objects_and_holds_unsafe_code() {
    let making = ["Proj::new", "new_known_crs", "ProjBuilder", "create_crs_to_crs", "proj_sys::"];
    let mut wrong = Vec::new();
    for file in files() {
        if file.module == "field::proj_log" {
            assert!(file.code.contains("proj_log_func"), "the hook moved out of proj_log");
            continue;
        }
        let whole = source::blank(&std::fs::read_to_string(&file.path).expect("readable"));
        for p in making.iter().chain(&["unsafe"]) {
            if whole.contains(p) {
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

/// The longest a function of the library may be, in lines from `fn` to its closing brace:
/// a longer one does several steps, each of which wants its own name.
const LONGEST_FUNCTION: usize = 120;

#[test]
fn no_function_is_longer_than_120_lines() {
    let mut long = Vec::new();
    for file in production() {
        for (name, line, lines) in source::functions(&file.code) {
            if lines > LONGEST_FUNCTION {
                long.push(format!("{}:{line}: fn {name}: {lines} lines", file.path.display()));
            }
        }
    }
    assert!(long.is_empty(), "functions over {LONGEST_FUNCTION} lines:\n{}", long.join("\n"));
}

/// The checker sees what it must: paths in nested groups, `super::` and `self::` paths
/// resolved, deep paths, code after a test module, and not comments, strings or tests.
#[test]
fn the_checker_reads_paths_groups_and_skips_comments_and_tests() {
    let text = "use crate::{field::Field, robot::{clearance, Robot}};\n// crate::tui\n\
        let s = \"crate::cli // \";\nlet x = crate::planner::hybrid::grid::Grid::of(a);\n\
        #[cfg(test)]\nmod tests { use crate::cli; }\n#[cfg(test)]\nuse crate::bench;\n\
        use super::{moves::Move, inner::Y};\nuse super::super::plan::Leg;\nuse self::inner::X;\n";
    let code = source::without_tests(&source::blank(text));
    assert_eq!(
        imports(&code, "planner::tour::search"),
        [
            "field::Field",
            "robot::clearance",
            "robot::Robot",
            "planner::hybrid::grid::Grid::of",
            "planner::tour::moves::Move",
            "planner::tour::inner::Y",
            "planner::plan::Leg",
            "planner::tour::search::inner::X",
        ]
    );
    let modules: BTreeSet<String> =
        ["planner", "planner::hybrid", "planner::hybrid::grid"].map(String::from).into();
    assert_eq!(
        target("planner::hybrid::grid::Grid::of", &modules).map(String::as_str),
        Some("planner::hybrid::grid")
    );
}

/// The circle check finds a circle of two files tied by `super::` and one of three, and
/// no circle where the edges only go one way.
#[test]
fn the_checker_finds_circles_tied_by_super() {
    let file = |module: &str, text: &str| File {
        path: format!("src/{}.rs", module.replace("::", "/")).into(),
        module: module.to_string(),
        test: false,
        code: source::without_tests(&source::blank(text)),
    };
    let files = [
        file("a", "mod b; mod c;"),
        file("a::b", "use super::c::C;\nfn f() {}\n#[cfg(test)]\nmod tests;\nuse super::d::D;"),
        file("a::c", "use super::b::B;"),
        file("a::d", "use crate::e::E;"),
        file("e", "use crate::a::b::{self};"),
        file("f", "use crate::a::c::C;"),
    ];
    let found = circles(&import_graph(&files));
    assert_eq!(found, [vec!["a::b", "a::c", "a::d", "e"]]);
    assert_eq!(
        source::functions("fn f(x: u32) -> Vec<u32> {\n  vec![x]\n}\n"),
        [("f".to_string(), 1, 3)]
    );
}

/// Files of the library whose production code names any of `names`, outside `allowed`
/// modules (and their children).
fn naming(names: &[&str], allowed: &[&str]) -> Vec<String> {
    naming_where(names, |module| !allowed.iter().any(|m| within(module, m)))
}

/// Whether `module` is `m` or one of its children.
fn within(module: &str, m: &str) -> bool {
    module == m || module.starts_with(&format!("{m}::"))
}

/// Files of the library whose production code names any of `names`, among the modules
/// `checked` picks.
fn naming_where(names: &[&str], checked: impl Fn(&str) -> bool) -> Vec<String> {
    let mut wrong = Vec::new();
    for file in production().iter().filter(|f| checked(&f.module)) {
        for name in names {
            if file.code.contains(name) {
                wrong.push(format!("{}: {name}", file.path.display()));
            }
        }
    }
    wrong
}

/// Planners do no I/O and read no clock (their callers time them); `program::compile`
/// neither; the runner reads no clock (pacing is the live supervisor's), nor do the
/// controllers.
#[test]
fn planners_the_program_and_the_runner_do_no_io_and_read_no_clock() {
    let io_and_clocks = [
        "std::fs",
        "fs::read",
        "File::open",
        "File::create",
        "Instant::now",
        "SystemTime",
        "now_utc",
    ];
    let pure = ["timing", "planner", "program", "control", "sim::runner"];
    let wrong = naming_where(&io_and_clocks, |module| pure.iter().any(|m| within(module, m)));
    assert!(wrong.is_empty(), "I/O or a clock where there must be none:\n{}", wrong.join("\n"));
}

/// The robot is an argument, never a default: `Robot::AMIGA` is named only where it is
/// defined, where a mission's unset settings start from it, and at the CLI's one constant
/// for the commands without a mission.
#[test]
fn the_robot_is_named_only_where_a_mission_starts_from_it() {
    let wrong = naming(&["Robot::AMIGA"], &["robot", "mission::analyze", "cli::common"]);
    assert!(wrong.is_empty(), "the Amiga's profile as a default:\n{}", wrong.join("\n"));
}

/// Only the vehicle backend builds a real robot's vehicle: nothing else knows which robot
/// it drives.
#[test]
fn only_the_session_builds_a_real_robot() {
    let wrong = naming(&["AmigaVehicle::new", "AmigaVehicle {"], &["amiga", "session::robot"]);
    assert!(wrong.is_empty(), "a real robot built outside session::robot:\n{}", wrong.join("\n"));
}

/// The validator shares no code with the planners: of the planner module it names only
/// types (the plan and query contract), never a function or a planner's module.
#[test]
fn the_validator_shares_no_code_with_the_planners() {
    let file = production().into_iter().find(|f| f.module == "planner::validate").expect("there");
    let mut wrong = Vec::new();
    for path in imports(&file.code, &file.module) {
        let Some(rest) = path.strip_prefix("planner::") else { continue };
        let last = rest.rsplit("::").next().unwrap_or_default();
        let contract =
            ["plan", "query", "plan_error"].contains(&rest.split("::").next().unwrap_or(""));
        if !last.starts_with(char::is_uppercase) || (rest.contains("::") && !contract) {
            wrong.push(path);
        }
    }
    assert!(wrong.is_empty(), "the validator names planner code: {wrong:?}");
}
