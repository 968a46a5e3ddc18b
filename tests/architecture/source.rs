//! The source as the architecture checks read it: every file of `src/` with its module path,
//! its code with comments and literals blanked (so a `//` or a `println!` inside a string is
//! not code), its test code left out, the paths it imports (`crate::`, `super::`, `self::`,
//! use groups nested to any depth) resolved to modules, and its functions' lengths.
//!
//! Written here rather than with `syn`: the checks need only paths and braces, a lexer of
//! comments and literals is 80 lines, and `syn` with its `full` and `visit` features would add
//! a heavy build to the test binary for it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::support::ROOT;

/// A source file of the library.
pub struct File {
    pub path: PathBuf,
    /// Its module path (`planner::hybrid::grid`; the crate root is empty).
    pub module: String,
    /// Whether the whole file is test code (a `#[cfg(test)] mod tests;` elsewhere).
    pub test: bool,
    /// Its code with comments, strings and characters blanked (lines kept) and test items
    /// (`#[cfg(test)]` and what it applies to) blanked too.
    pub code: String,
}

/// Every `.rs` file under `src/` except `main.rs` (the binary's 40 lines of edge).
pub fn files() -> Vec<File> {
    let src = Path::new(ROOT).join("src");
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    paths.sort();
    let mut files: Vec<File> = paths
        .into_iter()
        .filter(|p| !p.ends_with("main.rs"))
        .map(|path| {
            let rel = path.strip_prefix(&src).expect("under src").with_extension("");
            let module = rel.to_string_lossy().replace('/', "::");
            let module = if module == "lib" { String::new() } else { module };
            let text = std::fs::read_to_string(&path).expect("readable");
            let code = without_tests(&blank(&text));
            File { path, module, test: false, code }
        })
        .collect();
    let tests: BTreeSet<PathBuf> = files.iter().flat_map(test_files).collect();
    for file in &mut files {
        file.test = tests.contains(&file.path);
    }
    files
}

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

/// `text` with every comment, string and character literal replaced by spaces (newlines
/// kept, so lines still count), lifetimes left as they are.
pub fn blank(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank_to = |out: &mut String, from: &[char]| {
        out.extend(from.iter().map(|c| if *c == '\n' { '\n' } else { ' ' }));
    };
    while i < b.len() {
        let rest = &b[i..];
        let end = if rest.starts_with(&['/', '/']) {
            i + rest.iter().position(|c| *c == '\n').unwrap_or(rest.len())
        } else if rest.starts_with(&['/', '*']) {
            i + block_comment_len(rest)
        } else if let Some(len) = raw_string_len(rest) {
            i + len
        } else if rest[0] == '"' || rest.starts_with(&['b', '"']) {
            let open = if rest[0] == 'b' { 2 } else { 1 };
            i + open + quoted_len(&rest[open..], '"')
        } else if rest[0] == '\'' && is_char_literal(rest) {
            i + 1 + quoted_len(&rest[1..], '\'')
        } else {
            out.push(rest[0]);
            i += 1;
            continue;
        };
        // An identifier ending in `r` or `b` before a quote is not a literal's prefix.
        blank_to(&mut out, &b[i..end.min(b.len())]);
        i = end.min(b.len());
    }
    out
}

fn block_comment_len(rest: &[char]) -> usize {
    let (mut depth, mut j) = (0usize, 0usize);
    while j < rest.len() {
        if rest[j..].starts_with(&['/', '*']) {
            depth += 1;
            j += 2;
        } else if rest[j..].starts_with(&['*', '/']) {
            depth -= 1;
            j += 2;
            if depth == 0 {
                return j;
            }
        } else {
            j += 1;
        }
    }
    rest.len()
}

/// The length of `r"..."`, `r#"..."#`, `br##"..."##` at the start of `rest`, if it is one.
fn raw_string_len(rest: &[char]) -> Option<usize> {
    let start = if rest.starts_with(&['b', 'r']) {
        2
    } else if rest[0] == 'r' {
        1
    } else {
        0
    };
    if start == 0 {
        return None;
    }
    let hashes = rest[start..].iter().take_while(|c| **c == '#').count();
    if rest.get(start + hashes) != Some(&'"') {
        return None;
    }
    let body = start + hashes + 1;
    let close: Vec<char> = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
    let at = (body..rest.len()).find(|&j| rest[j..].starts_with(&close))?;
    Some(at + close.len())
}

/// The length of a quoted body ending in `quote` (escapes skipped), the quote included.
fn quoted_len(rest: &[char], quote: char) -> usize {
    let mut j = 0;
    while j < rest.len() {
        match rest[j] {
            '\\' => j += 2,
            c if c == quote => return j + 1,
            _ => j += 1,
        }
    }
    rest.len()
}

/// `'x'`, `'\n'`, `'\u{..}'` rather than a lifetime `'a`.
fn is_char_literal(rest: &[char]) -> bool {
    match rest.get(1) {
        Some('\\') => true,
        Some(_) => rest.get(2) == Some(&'\''),
        None => false,
    }
}

/// `code` (already blanked) with every `#[cfg(test)]` item blanked: the attribute, any
/// attributes after it, and the item to its `;` or its closing brace.
pub fn without_tests(code: &str) -> String {
    let mut out: Vec<char> = code.chars().collect();
    let text: String = out.iter().collect();
    let starts: Vec<usize> = text.match_indices("#[cfg(test)]").map(|(at, _)| at).collect();
    // Byte offsets to char offsets (the blanked code may hold non-ASCII identifiers).
    let chars: Vec<usize> = starts.iter().map(|&b| text[..b].chars().count()).collect();
    for start in chars {
        let end = item_end(&out, start);
        for c in &mut out[start..end] {
            if *c != '\n' {
                *c = ' ';
            }
        }
    }
    out.into_iter().collect()
}

/// Where the item that starts at `at` (with its attributes) ends: after its first `;` at
/// depth 0, or after the brace that closes its first `{`.
fn item_end(code: &[char], at: usize) -> usize {
    let mut depth = 0i32;
    let mut j = at;
    // Skip the attributes: `#[...]` groups, brackets balanced.
    loop {
        while j < code.len() && code[j].is_whitespace() {
            j += 1;
        }
        if code.get(j) == Some(&'#') && code.get(j + 1) == Some(&'[') {
            j = matching(code, j + 1, '[', ']');
        } else {
            break;
        }
    }
    while j < code.len() {
        match code[j] {
            ';' if depth == 0 => return j + 1,
            '{' => return matching(code, j, '{', '}'),
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            _ => {}
        }
        j += 1;
    }
    code.len()
}

/// The index after the `close` that matches the `open` at `at`.
fn matching(code: &[char], at: usize, open: char, close: char) -> usize {
    let mut depth = 0;
    for (j, c) in code.iter().enumerate().skip(at) {
        if *c == open {
            depth += 1;
        } else if *c == close {
            depth -= 1;
            if depth == 0 {
                return j + 1;
            }
        }
    }
    code.len()
}

/// The files that `file` declares as test modules (`#[cfg(test)] mod tests;`, with or
/// without a `#[path]`), read from its unblanked text.
fn test_files(file: &File) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(&file.path).expect("readable");
    let dir = file.path.with_extension("");
    let here = file.path.parent().expect("in a folder").to_path_buf();
    let mut out = Vec::new();
    for (at, _) in text.match_indices("#[cfg(test)]") {
        let item = &text[at..];
        let end = item.find(';').unwrap_or(item.len());
        let decl = &item[..end];
        if decl.contains('{') {
            continue;
        }
        if let Some(p) = decl.split("#[path = \"").nth(1).and_then(|p| p.split('"').next()) {
            out.push(here.join(p));
        } else if let Some(name) = decl.split("mod ").nth(1) {
            let name = name.trim();
            let base = if file.module.is_empty() || file.path.ends_with("mod.rs") {
                here.clone()
            } else {
                dir.clone()
            };
            out.push(base.join(format!("{name}.rs")));
            out.push(base.join(name).join("mod.rs"));
        }
    }
    out
}

/// Every path `code` names from the crate (`crate::`), its module's parent (`super::`) or
/// itself (`self::`), as absolute module paths of the crate (`planner::plan::Leg`), use
/// groups spread out. `module` is the file's module; paths inside an inline module (`mod
/// hook { .. }`) are resolved from it.
pub fn imports(code: &str, module: &str) -> Vec<String> {
    let inline = inline_modules(code);
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    for start in ["crate::", "super::", "self::"] {
        for (at, _) in code.match_indices(start) {
            // `foo_crate::`, `my_super::` are other names.
            let before = at.checked_sub(1).map(|b| bytes[b]);
            let after_path = at >= 2 && &code[at - 2..at] == "::";
            if after_path || before.is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_') {
                continue;
            }
            let mut here: Vec<&str> = module.split("::").filter(|s| !s.is_empty()).collect();
            for (from, to, name) in &inline {
                if *from < at && at < *to {
                    here.push(name);
                }
            }
            let mut base: Vec<String> = here.iter().map(|s| s.to_string()).collect();
            let mut rest = &code[at..];
            if let Some(r) = rest.strip_prefix("crate::") {
                base.clear();
                rest = r;
            } else {
                if let Some(r) = rest.strip_prefix("self::") {
                    rest = r;
                }
                while let Some(r) = rest.strip_prefix("super::") {
                    base.pop();
                    rest = r;
                }
            }
            for path in use_tree(rest) {
                let full: Vec<String> = base.iter().cloned().chain(path).collect();
                if !full.is_empty() {
                    out.push(full.join("::"));
                }
            }
        }
    }
    out
}

/// The paths of the use tree at the start of `text`: `a::b::C`, or `a::{b, c::{D, E}}`.
fn use_tree(text: &str) -> Vec<Vec<String>> {
    let mut prefix = Vec::new();
    let mut rest = text.trim_start();
    loop {
        if let Some(group) = rest.strip_prefix('{') {
            let close = group_end(group);
            let mut out = Vec::new();
            for part in split_top(&group[..close]) {
                for path in use_tree(part) {
                    out.push(prefix.iter().cloned().chain(path).collect());
                }
            }
            return out;
        }
        let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
        let name = &rest[..end];
        if name.is_empty() || name == "self" {
            return vec![prefix];
        }
        prefix.push(name.to_string());
        match rest[end..].trim_start().strip_prefix("::") {
            Some(next) => rest = next.trim_start(),
            None => return vec![prefix],
        }
    }
}

/// The index of the `}` closing a group whose `{` came just before `group`.
fn group_end(group: &str) -> usize {
    let mut depth = 0;
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => return i,
            '}' => depth -= 1,
            _ => {}
        }
    }
    group.len()
}

/// `text` split at its commas outside braces.
fn split_top(text: &str) -> Vec<&str> {
    let (mut out, mut depth, mut from) = (Vec::new(), 0, 0);
    for (i, c) in text.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&text[from..i]);
                from = i + 1;
            }
            _ => {}
        }
    }
    out.push(&text[from..]);
    out.into_iter().filter(|p| !p.trim().is_empty()).collect()
}

/// The inline modules of `code` (`mod name { ... }`): byte ranges and names.
fn inline_modules(code: &str) -> Vec<(usize, usize, String)> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices("mod ") {
        let before = at.checked_sub(1).map(|b| code.as_bytes()[b]);
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_') {
            continue;
        }
        let rest = &code[at + 4..];
        let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
        let name = &rest[..end];
        if let Some(body) = rest[end..].trim_start().strip_prefix('{') {
            let open = code.len() - body.len() - 1;
            let chars: Vec<char> = code[open..].chars().collect();
            let len: usize =
                chars[..matching(&chars, 0, '{', '}')].iter().map(|c| c.len_utf8()).sum();
            out.push((at, open + len, name.to_string()));
        }
    }
    out
}

/// The file a path leads into: its longest prefix that is a module of `modules`.
pub fn target<'m>(path: &str, modules: &'m BTreeSet<String>) -> Option<&'m String> {
    let segments: Vec<&str> = path.split("::").collect();
    (1..=segments.len()).rev().find_map(|k| modules.get(&segments[..k].join("::")))
}

/// The functions of `code` (blanked, tests left out) and their lengths in lines, from the
/// line of `fn` to the line of its closing brace: (name, first line, lines).
pub fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let text: String = chars.iter().collect();
    for (at, _) in text.match_indices("fn ") {
        let before = at.checked_sub(1).map(|b| text.as_bytes()[b]);
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_') {
            continue;
        }
        let rest = &text[at + 3..];
        let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
        let name = rest[..end].to_string();
        if name.is_empty() {
            continue; // `fn(` in a type
        }
        let from = text[..at].chars().count();
        // The body: the first `{` before a `;` (a declaration in a trait has none).
        let mut j = from;
        let mut depth = 0i32;
        let body = loop {
            match chars.get(j) {
                None => break None,
                Some(';') if depth == 0 => break None,
                Some('{') if depth == 0 => break Some(j),
                Some('(' | '[' | '<') => depth += 1,
                Some(')' | ']') => depth -= 1,
                Some('>') if chars.get(j.wrapping_sub(1)) != Some(&'-') => depth -= 1,
                _ => {}
            }
            j += 1;
        };
        let Some(open) = body else { continue };
        let close = matching(&chars, open, '{', '}');
        let line = |k: usize| chars[..k].iter().filter(|c| **c == '\n').count() + 1;
        out.push((name, line(from), line(close.saturating_sub(1)) - line(from) + 1));
    }
    out
}
