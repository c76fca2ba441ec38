//! Dependencies inside `sonarmap-core` point one way: a module imports only from the layers below
//! it (the table is [`LAYERS`], the same as in `ARCHITECTURE.md`).
//!
//! Every `.rs` file under `core/src` is read with its comments and string literals blanked out,
//! and every path into another top-level module is checked against the table: `crate::nav::…`,
//! `crate::{dataset::Dataset, nav::Goal}`, and `super::…` chains that climb out of the file's
//! top-level module (inline `mod … { }` blocks counted). A failure names `file:line`, the module
//! and what it imports.

use std::path::{Path, PathBuf};

/// `(module, layer)`: a module may import only from modules of a lower layer; modules of the same
/// layer do not import each other. `protocol` sits beside `learn` (it needs the simulator, not the
/// statistics); `render` is drawn from anything below it, and only `report` (the figures of a
/// dataset and its map) and the shells (`cli/`, `wasm/`) use it.
const LAYERS: &[(&str, u32)] = &[
    ("rng", 0),
    ("geom", 1),
    ("robot", 2),
    ("world", 3),
    ("dataset", 3),
    ("explore", 4),
    ("learn", 5),
    ("protocol", 5),
    ("model", 6),
    ("digest", 6),
    ("nav", 7),
    ("evaluate", 8),
    ("render", 9),
    ("report", 10),
];

fn layer(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|(_, l)| *l)
}

/// One import of a top-level module from another.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Import {
    line: usize,
    module: String,
}

/// `src` with comments and the contents of string and character literals replaced by spaces
/// (newlines kept, so line numbers stay right).
fn blank(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = c.clone();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let wipe = |out: &mut Vec<char>, from: usize, to: usize| {
        for ch in out.iter_mut().take(to).skip(from) {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
    };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            let end = (i..c.len()).find(|&j| c[j] == '\n').unwrap_or(c.len());
            wipe(&mut out, i, end);
            i = end;
        } else if c[i] == '/' && next == Some('*') {
            let (mut depth, mut j) = (1, i + 2);
            while j < c.len() && depth > 0 {
                if c[j] == '/' && c.get(j + 1) == Some(&'*') {
                    depth += 1;
                    j += 1;
                } else if c[j] == '*' && c.get(j + 1) == Some(&'/') {
                    depth -= 1;
                    j += 1;
                }
                j += 1;
            }
            wipe(&mut out, i, j);
            i = j;
        } else if c[i] == 'r' && (i == 0 || !ident(c[i - 1]) || c[i - 1] == 'b') && {
            let hashes = c[i + 1..].iter().take_while(|&&h| h == '#').count();
            c.get(i + 1 + hashes) == Some(&'"')
        } {
            let hashes = c[i + 1..].iter().take_while(|&&h| h == '#').count();
            let start = i + 2 + hashes;
            let mut j = start;
            while j < c.len() && !(c[j] == '"' && c[j + 1..].iter().take(hashes).all(|&h| h == '#'))
            {
                j += 1;
            }
            wipe(&mut out, start, j);
            i = j + 1 + hashes;
        } else if c[i] == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                j += if c[j] == '\\' { 2 } else { 1 };
            }
            wipe(&mut out, i + 1, j);
            i = j + 1;
        } else if c[i] == '\'' && next == Some('\\') {
            let end = (i + 2..c.len()).find(|&j| c[j] == '\'').unwrap_or(c.len());
            wipe(&mut out, i + 1, end);
            i = end + 1;
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            wipe(&mut out, i + 1, i + 2);
            i += 3;
        } else {
            i += 1;
        }
    }
    out.into_iter().collect()
}

/// The identifier starting at `i` (empty when there is none).
fn ident_at(c: &[char], i: usize) -> String {
    c[i.min(c.len())..]
        .iter()
        .take_while(|ch| ch.is_alphanumeric() || **ch == '_')
        .collect()
}

fn skip_space(c: &[char], mut i: usize) -> usize {
    while i < c.len() && c[i].is_whitespace() {
        i += 1;
    }
    i
}

/// `i` past a `::` (and the spaces around it), if one starts there.
fn after_colons(c: &[char], i: usize) -> Option<usize> {
    let i = skip_space(c, i);
    (c.get(i) == Some(&':') && c.get(i + 1) == Some(&':')).then(|| skip_space(c, i + 2))
}

/// Whether the `{` at `i` follows `mod name`.
fn opens_inline_mod(c: &[char], i: usize) -> bool {
    let is_ident = |ch: &char| ch.is_alphanumeric() || *ch == '_';
    let back_space = |mut j: usize| {
        while j > 0 && c[j - 1].is_whitespace() {
            j -= 1;
        }
        j
    };
    let back_ident = |mut j: usize| {
        while j > 0 && is_ident(&c[j - 1]) {
            j -= 1;
        }
        j
    };
    let name_end = back_space(i);
    let name_start = back_ident(name_end);
    let kw_end = back_space(name_start);
    let kw_start = back_ident(kw_end);
    name_start < name_end
        && name_start > kw_end
        && c[kw_start..kw_end]
            .iter()
            .eq("mod".chars().collect::<Vec<_>>().iter())
}

/// The first segment of each entry of the `{ … }` group opening at `i`.
fn group_heads(c: &[char], i: usize) -> Vec<String> {
    let mut heads = Vec::new();
    let (mut depth, mut j, mut entry_start) = (0, i, true);
    while j < c.len() {
        match c[j] {
            '{' => {
                depth += 1;
                entry_start = depth == 1;
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            ',' if depth == 1 => entry_start = true,
            ch if entry_start && depth == 1 && (ch.is_alphanumeric() || ch == '_') => {
                heads.push(ident_at(c, j));
                entry_start = false;
            }
            _ => {}
        }
        j += 1;
    }
    heads
}

/// The top-level modules that the source of a file named `rel` (relative to `core/src`, e.g.
/// `nav/history/tests.rs`) reaches into, except its own.
fn imports(rel: &str, src: &str) -> Vec<Import> {
    let parts: Vec<&str> = rel.trim_end_matches(".rs").split('/').collect();
    let own = parts[0];
    let file_depth = parts.len() - usize::from(parts.last() == Some(&"mod"));
    let text = blank(src);
    let c: Vec<char> = text.chars().collect();
    let is_ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut found = Vec::new();
    // Brace stack: whether each open brace opened an inline `mod name {`.
    let mut braces: Vec<bool> = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
        }
        if ch == '{' {
            braces.push(opens_inline_mod(&c, i));
        } else if ch == '}' {
            braces.pop();
        }
        let starts_word = i == 0 || !(is_ident(c[i - 1]) || c[i - 1] == '$' || c[i - 1] == ':');
        if !(starts_word && is_ident(ch)) {
            i += 1;
            continue;
        }
        let word = ident_at(&c, i);
        let mut heads = Vec::new();
        if word == "crate" {
            if let Some(j) = after_colons(&c, i + word.len()) {
                heads = if c.get(j) == Some(&'{') {
                    group_heads(&c, j)
                } else {
                    vec![ident_at(&c, j)]
                };
            }
        } else if word == "super" {
            let depth = file_depth + braces.iter().filter(|m| **m).count();
            let (mut climbs, mut j) = (1, i + word.len());
            while let Some(k) = after_colons(&c, j) {
                if ident_at(&c, k) == "super" {
                    climbs += 1;
                    j = k + "super".len();
                } else {
                    if climbs >= depth {
                        heads = if c.get(k) == Some(&'{') {
                            group_heads(&c, k)
                        } else {
                            vec![ident_at(&c, k)]
                        };
                    }
                    break;
                }
            }
        }
        for module in heads {
            if module != own && layer(&module).is_some() {
                found.push(Import { line, module });
            }
        }
        i += word.len();
    }
    found
}

/// `file:line: what` for every import of a module that is not in a lower layer.
fn violations(rel: &str, src: &str) -> Vec<String> {
    let own = rel.split('/').next().unwrap_or(rel).trim_end_matches(".rs");
    let Some(own_layer) = layer(own) else {
        return vec![format!(
            "{rel}: module `{own}` is not in the layer table of core/tests/layers.rs"
        )];
    };
    imports(rel, src)
        .into_iter()
        .filter_map(|imp| {
            let theirs = layer(&imp.module)?;
            (theirs >= own_layer).then(|| {
                format!(
                    "core/src/{rel}:{}: `{own}` (layer {own_layer}) imports `{}` (layer {theirs}), \
                     which is not below it",
                    imp.line, imp.module
                )
            })
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let src = src_dir();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut all = Vec::new();
    let mut checked = 0;
    for path in &files {
        let rel = path
            .strip_prefix(&src)
            .expect("under src")
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "lib.rs" {
            continue;
        }
        let text = std::fs::read_to_string(path).expect("source file");
        all.extend(violations(&rel, &text));
        checked += 1;
    }
    assert!(checked > 50, "only {checked} files under {}", src.display());
    assert!(
        all.is_empty(),
        "imports against the layer table:\n{}",
        all.join("\n")
    );
}

#[test]
fn the_table_lists_exactly_the_crates_modules() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("lib.rs");
    let mut declared: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    declared.sort_unstable();
    let mut table: Vec<&str> = LAYERS.iter().map(|(m, _)| *m).collect();
    table.sort_unstable();
    assert_eq!(declared, table, "lib.rs modules vs the layer table");
}

#[test]
fn learn_importing_nav_is_caught_in_every_spelling() {
    let src = "\
use super::pca::PcaModel;
use crate::nav::Navigator;
use crate::{dataset::Dataset, model::{Episode, LogScore}};
// use crate::evaluate::auto; (a comment)
const S: &str = \"crate::evaluate::x\";
fn f() -> Option<char> { let _c = '{'; crate::nav::plan(); None }
mod inner {
    use super::super::super::super::nav::Goal;
}
";
    let v = violations("learn/isodata/x.rs", src);
    assert_eq!(v.len(), 4, "{v:#?}");
    assert!(v[0].starts_with("core/src/learn/isodata/x.rs:2: `learn` (layer 5) imports `nav`"));
    assert!(v[1].contains(":3: `learn` (layer 5) imports `model` (layer 6)"));
    assert!(v[2].contains(":6: `learn` (layer 5) imports `nav`"));
    assert!(v[3].contains(":8: `learn` (layer 5) imports `nav`"));
    // Imports from below, and `super` within the module, are fine.
    let fine =
        "use crate::dataset::Dataset;\nuse super::super::isodata::fit;\nuse crate::rng::SimRng;\n";
    assert_eq!(violations("learn/isodata/x.rs", fine), Vec::<String>::new());
    // Same layer: learn and protocol do not import each other.
    assert_eq!(
        violations("protocol/codec.rs", "use crate::learn::Map;\n").len(),
        1
    );
    // A module missing from the table is an error, not a pass.
    assert_eq!(violations("planner/mod.rs", "").len(), 1);
}
