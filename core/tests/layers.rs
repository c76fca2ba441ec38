//! Dependencies inside `sonarmap-core` point one way: a module imports only the modules its row
//! of [`LAYERS`] allows, and a row allows only modules of lower layers, so no import points up and
//! none goes round in a circle. `ARCHITECTURE.md` shows the same table.
//!
//! Every `.rs` file under `core/src` is split into tokens by `proc-macro2` (so comments, doc
//! comments and string literals are not code), and every path into another top-level module is
//! checked: `crate::nav::…`, `crate::{dataset::Dataset, nav::Goal}`, and `super::…` chains that
//! climb out of the file's top-level module (inline `mod … { }` blocks counted), in `use` lines,
//! in code and inside macro calls. A failure names `file:line`, the module and what it imports.

use proc_macro2::{Delimiter, Spacing, TokenStream, TokenTree};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// What a module may import.
#[derive(Debug, Clone, Copy)]
enum May {
    /// Only these modules.
    Only(&'static [&'static str]),
    /// Any module of a lower layer.
    AllBelow,
}

/// `(module, layer, what it may import)`. The same table, with what lives in each module, is in
/// `ARCHITECTURE.md`.
const LAYERS: &[(&str, u32, May)] = &[
    ("rng", 0, May::Only(&[])),
    ("json", 0, May::Only(&[])),
    ("order", 0, May::Only(&[])),
    ("par", 0, May::Only(&[])),
    ("geom", 1, May::Only(&["rng"])),
    ("robot", 2, May::Only(&["geom", "rng"])),
    (
        "world",
        3,
        May::Only(&["robot", "geom", "rng", "json", "order"]),
    ),
    (
        "dataset",
        3,
        May::Only(&["robot", "geom", "rng", "json", "order"]),
    ),
    (
        "explore",
        4,
        May::Only(&["dataset", "world", "robot", "geom", "rng", "order"]),
    ),
    (
        "learn",
        5,
        May::Only(&["dataset", "robot", "geom", "rng", "json", "order"]),
    ),
    (
        "protocol",
        5,
        May::Only(&["explore", "dataset", "world", "robot", "geom", "rng"]),
    ),
    (
        "model",
        6,
        May::Only(&["learn", "dataset", "robot", "geom", "rng", "order"]),
    ),
    (
        "digest",
        6,
        May::Only(&[
            "learn", "explore", "dataset", "world", "robot", "geom", "rng", "json",
        ]),
    ),
    (
        "nav",
        7,
        May::Only(&[
            "model", "learn", "explore", "dataset", "world", "robot", "geom", "rng", "order", "par",
        ]),
    ),
    (
        "evaluate",
        8,
        May::Only(&[
            "nav", "model", "learn", "explore", "dataset", "world", "robot", "geom", "rng",
            "order", "par",
        ]),
    ),
    ("render", 9, May::AllBelow),
    ("report", 10, May::AllBelow),
];

fn row(module: &str) -> Option<(u32, May)> {
    LAYERS
        .iter()
        .find(|(m, _, _)| *m == module)
        .map(|(_, l, may)| (*l, *may))
}

/// The modules `module` may import, as the table says.
fn allowed(module: &str) -> BTreeSet<&'static str> {
    match row(module) {
        None => BTreeSet::new(),
        Some((_, May::Only(list))) => list.iter().copied().collect(),
        Some((layer, May::AllBelow)) => LAYERS
            .iter()
            .filter(|(_, l, _)| *l < layer)
            .map(|(m, _, _)| *m)
            .collect(),
    }
}

/// One path from a file into a top-level module.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Import {
    line: usize,
    module: String,
}

fn is_ident(t: Option<&TokenTree>, name: &str) -> bool {
    matches!(t, Some(TokenTree::Ident(i)) if i == name)
}

/// Whether `tokens[i..]` starts with `::`.
fn colons_at(tokens: &[TokenTree], i: usize) -> bool {
    matches!(
        (tokens.get(i), tokens.get(i + 1)),
        (Some(TokenTree::Punct(a)), Some(TokenTree::Punct(b)))
            if a.as_char() == ':' && a.spacing() == Spacing::Joint && b.as_char() == ':'
    )
}

/// The top-level module names a path reaches at `tokens[i]`: an identifier, or the first
/// identifier of each entry of a `{ … }` group.
fn heads_at(tokens: &[TokenTree], i: usize) -> Vec<String> {
    match tokens.get(i) {
        Some(TokenTree::Ident(id)) => vec![id.to_string()],
        Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
            let mut heads = Vec::new();
            let mut entry_start = true;
            for t in g.stream() {
                match &t {
                    TokenTree::Punct(p) if p.as_char() == ',' => entry_start = true,
                    TokenTree::Ident(id) if entry_start => {
                        heads.push(id.to_string());
                        entry_start = false;
                    }
                    _ => entry_start = false,
                }
            }
            heads
        }
        _ => Vec::new(),
    }
}

/// Every `crate::X` and every `super::…::X` that climbs to the crate root, in `stream`, whose
/// module sits `depth` levels below the crate root.
fn walk(stream: TokenStream, depth: usize, out: &mut Vec<Import>) {
    let tokens: Vec<TokenTree> = stream.into_iter().collect();
    for (i, t) in tokens.iter().enumerate() {
        let after_path = i >= 2 && colons_at(&tokens, i - 2);
        match t {
            TokenTree::Group(g) => {
                let inline_mod = g.delimiter() == Delimiter::Brace
                    && i >= 2
                    && is_ident(tokens.get(i - 2), "mod")
                    && matches!(tokens.get(i - 1), Some(TokenTree::Ident(_)));
                walk(g.stream(), depth + usize::from(inline_mod), out);
            }
            TokenTree::Ident(id) if id == "crate" && !after_path && colons_at(&tokens, i + 1) => {
                let line = id.span().start().line;
                for module in heads_at(&tokens, i + 3) {
                    out.push(Import { line, module });
                }
            }
            TokenTree::Ident(id) if id == "super" && !after_path => {
                let (mut climbs, mut j) = (1, i + 1);
                while colons_at(&tokens, j) && is_ident(tokens.get(j + 2), "super") {
                    climbs += 1;
                    j += 3;
                }
                if climbs >= depth && colons_at(&tokens, j) {
                    let line = id.span().start().line;
                    for module in heads_at(&tokens, j + 2) {
                        out.push(Import { line, module });
                    }
                }
            }
            _ => {}
        }
    }
}

/// The top-level modules, other than its own, that the source of the file `rel` (relative to
/// `core/src`, e.g. `nav/history/tests.rs`) reaches into.
fn imports(rel: &str, src: &str) -> Result<Vec<Import>, String> {
    let parts: Vec<&str> = rel.trim_end_matches(".rs").split('/').collect();
    let own = parts[0];
    let depth = parts.len() - usize::from(parts.last() == Some(&"mod"));
    let stream: TokenStream = src
        .parse()
        .map_err(|e| format!("core/src/{rel}: does not split into Rust tokens: {e}"))?;
    let mut found = Vec::new();
    walk(stream, depth, &mut found);
    found.retain(|imp| imp.module != own && row(&imp.module).is_some());
    Ok(found)
}

/// `file:line: what` for every import the table does not allow.
fn violations(rel: &str, src: &str) -> Vec<String> {
    let own = rel.split('/').next().unwrap_or(rel).trim_end_matches(".rs");
    let Some((own_layer, _)) = row(own) else {
        return vec![format!(
            "{rel}: module `{own}` is not in the layer table of core/tests/layers.rs"
        )];
    };
    let may = allowed(own);
    match imports(rel, src) {
        Err(e) => vec![e],
        Ok(found) => found
            .into_iter()
            .filter(|imp| !may.contains(imp.module.as_str()))
            .map(|imp| {
                let theirs = row(&imp.module).map_or(0, |(l, _)| l);
                format!(
                    "core/src/{rel}:{}: `{own}` (layer {own_layer}) imports `{}` (layer {theirs}), \
                     which its row of the layer table does not allow",
                    imp.line, imp.module
                )
            })
            .collect(),
    }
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

/// Every file under `core/src` except `lib.rs`, as `(path relative to src, text)`.
fn sources() -> Vec<(String, String)> {
    let src = src_dir();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .iter()
        .map(|path| {
            let rel = path
                .strip_prefix(&src)
                .expect("under src")
                .to_string_lossy()
                .replace('\\', "/");
            let text = std::fs::read_to_string(path).expect("source file");
            (rel, text)
        })
        .filter(|(rel, _)| rel != "lib.rs")
        .collect()
}

#[test]
fn no_module_imports_what_its_layer_does_not_allow() {
    let files = sources();
    assert!(
        files.len() > 50,
        "only {} files under core/src",
        files.len()
    );
    let all: Vec<String> = files
        .iter()
        .flat_map(|(rel, text)| violations(rel, text))
        .collect();
    assert!(
        all.is_empty(),
        "imports against the layer table:\n{}",
        all.join("\n")
    );
}

#[test]
fn the_checker_sees_the_real_imports() {
    // Not a check that passes on nothing: known imports of the real files are found.
    let files = sources();
    let imports_of = |file: &str| -> BTreeSet<String> {
        let (rel, text) = files
            .iter()
            .find(|(rel, _)| rel == file)
            .unwrap_or_else(|| panic!("core/src/{file} is gone"));
        imports(rel, text)
            .expect("tokens")
            .into_iter()
            .map(|i| i.module)
            .collect()
    };
    let set = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    assert!(imports_of("evaluate/auto.rs").is_superset(&set(&["learn", "model"])));
    assert!(imports_of("nav/run.rs").is_superset(&set(&["learn", "explore", "world"])));
    assert!(imports_of("protocol/host/mod.rs").contains("explore"));
    assert!(imports_of("report.rs").contains("render"));
    assert!(imports_of("digest.rs").is_superset(&set(&["explore", "learn"])));
    // And an upward import added to a real file fails it.
    let (_, map_rs) = files
        .iter()
        .find(|(rel, _)| rel == "learn/map.rs")
        .expect("learn/map.rs");
    let bad = format!("{map_rs}\nfn upward() {{ let _ = crate::nav::Goal::state; }}\n");
    assert_eq!(violations("learn/map.rs", &bad).len(), 1);
}

#[test]
fn the_table_lists_exactly_the_crates_modules_and_allows_only_lower_layers() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("lib.rs");
    let mut declared: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    declared.sort_unstable();
    let mut table: Vec<&str> = LAYERS.iter().map(|(m, _, _)| *m).collect();
    table.sort_unstable();
    assert_eq!(declared, table, "lib.rs modules vs the layer table");
    for (module, layer, _) in LAYERS {
        for other in allowed(module) {
            let theirs = row(other).map(|(l, _)| l);
            assert!(
                theirs.is_some_and(|l| l < *layer),
                "`{module}` (layer {layer}) may import `{other}` (layer {theirs:?}), not below it"
            );
        }
    }
}

/// The rows of the layer table of `ARCHITECTURE.md`: `(module, layer, may import)`, with
/// "everything above" read as every module of a lower layer.
fn architecture_table() -> Vec<(String, u32, BTreeSet<String>)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ARCHITECTURE.md");
    let text = std::fs::read_to_string(&path).expect("ARCHITECTURE.md");
    let header = "| layer | module | what lives there | may import |";
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != header)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert!(
        !table.is_empty(),
        "ARCHITECTURE.md has no table headed {header:?}"
    );
    let ticked = |cell: &str| -> Vec<String> {
        cell.split('`')
            .skip(1)
            .step_by(2)
            .map(|s| s.to_string())
            .collect()
    };
    let mut rows: Vec<(String, u32, BTreeSet<String>)> = Vec::new();
    for line in table {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let Ok(layer) = cells[0].parse::<u32>() else {
            continue; // the header
        };
        assert_eq!(
            cells.len(),
            4,
            "ARCHITECTURE.md layer row {line:?}: 4 cells"
        );
        let module = ticked(cells[1]).into_iter().next().expect("a `module`");
        let may: BTreeSet<String> = if cells[3] == "everything above" {
            rows.iter()
                .filter(|(_, l, _)| *l < layer)
                .map(|(m, _, _)| m.clone())
                .collect()
        } else {
            ticked(cells[3]).into_iter().collect()
        };
        rows.push((module, layer, may));
    }
    rows
}

#[test]
fn architecture_md_shows_the_same_table() {
    let doc = architecture_table();
    let code: Vec<(String, u32, BTreeSet<String>)> = LAYERS
        .iter()
        .map(|(m, l, _)| {
            let may = allowed(m).into_iter().map(str::to_string).collect();
            (m.to_string(), *l, may)
        })
        .collect();
    assert_eq!(
        doc, code,
        "the layer table of ARCHITECTURE.md vs LAYERS in core/tests/layers.rs (same order)"
    );
}

#[test]
fn learn_importing_nav_is_caught_in_every_spelling() {
    let src = "\
use super::pca::PcaModel;
use crate::nav::Navigator;
use crate::{dataset::Dataset, model::{Episode, LogScore}};
// use crate::evaluate::auto; (a comment)
/// crate::nav::Goal in a doc comment
const S: &str = \"crate::evaluate::x\";
fn f() -> Option<char> { let _c = '{'; crate::nav::plan(); None }
mod inner {
    use super::super::super::super::nav::Goal;
}
fn g<'a>(x: &'a str) -> bool { matches!(x, crate :: explore :: NAME) }
";
    let v = violations("learn/isodata/x.rs", src);
    assert_eq!(v.len(), 5, "{v:#?}");
    assert!(v[0].starts_with("core/src/learn/isodata/x.rs:2: `learn` (layer 5) imports `nav`"));
    assert!(v[1].contains(":3: `learn` (layer 5) imports `model` (layer 6)"));
    assert!(v[2].contains(":7: `learn` (layer 5) imports `nav`"));
    assert!(v[3].contains(":9: `learn` (layer 5) imports `nav`"));
    // A lower layer that learn's row does not allow is refused too.
    assert!(v[4].contains(":11: `learn` (layer 5) imports `explore` (layer 4)"));
    // Imports the row allows, and `super` within the module, are fine.
    let fine =
        "use crate::dataset::Dataset;\nuse super::super::isodata::fit;\nuse crate::rng::SimRng;\n";
    assert_eq!(violations("learn/isodata/x.rs", fine), Vec::<String>::new());
    // Same layer: learn and protocol do not import each other.
    assert_eq!(
        violations("protocol/codec.rs", "use crate::learn::Map;\n").len(),
        1
    );
    // A module missing from the table, or a file that is not Rust tokens, is an error, not a pass.
    assert_eq!(violations("planner/mod.rs", "").len(), 1);
    assert_eq!(violations("learn/x.rs", "fn f() { \"unclosed }").len(), 1);
}
