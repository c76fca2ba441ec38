//! Pins a seeded end-to-end run: the `corridors` world, seed 7, 3000 sequences with the default
//! exploration, then learning with the default settings. The dataset CSV's FNV-1a digest, the
//! components kept (k) and the state count must equal `tests/golden/corridors_seed7.json`, which
//! the browser checks too (`wasm/tests/golden.rs`). A behaviour change that moves them re-blesses
//! the file in a commit of its own: `SONARMAP_BLESS=1 cargo test -p sonarmap-core --test golden`.

use sonarmap_core::digest::{fingerprint_run, RunFingerprint};
use sonarmap_core::world::World;
use std::path::PathBuf;

const BLESS_VAR: &str = "SONARMAP_BLESS";
const CORRIDORS: &str = include_str!("../../worlds/corridors.json");
const SEED: u64 = 7;
const SEQUENCES: u32 = 3000;

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/corridors_seed7.json")
}

#[test]
fn corridors_seed7_matches_the_golden_file() {
    let world = World::from_json(CORRIDORS).expect("bundled corridors.json");
    let found = fingerprint_run(&world, SEQUENCES, SEED).expect("the run");
    let path = golden_path();
    if std::env::var_os(BLESS_VAR).is_some_and(|v| !v.is_empty() && v != "0") {
        std::fs::write(&path, found.to_json()).expect("writing the golden file");
        eprintln!("blessed {}: {found:?}", path.display());
        return;
    }
    let bless = format!(
        "if the change is intended, re-bless in a commit of its own: \
         {BLESS_VAR}=1 cargo test -p sonarmap-core --test golden"
    );
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}; {bless}", path.display()));
    let expected = RunFingerprint::from_json(&text)
        .unwrap_or_else(|e| panic!("{}: {e}; {bless}", path.display()));
    assert!(
        found == expected,
        "the seeded run differs from {}:\n  expected {expected:?}\n  found    {found:?}\n{bless}",
        path.display()
    );
}
