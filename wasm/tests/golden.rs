//! The seeded end-to-end run of `core/tests/golden.rs` in a real browser (headless Chromium
//! through `wasm-bindgen-test-runner`, run by `cargo xtask test`): `corridors`, seed 7, 3000
//! sequences, default settings, compared with the same committed file. Once through core's
//! `fingerprint_run` (the same function as natively) and once through the page's bindings with
//! their default settings, so the browser's defaults are pinned too.
#![cfg(target_arch = "wasm32")]

use sonarmap_core::digest::{fingerprint_run, RunFingerprint};
use sonarmap_core::world::World;
use sonarmap_wasm::{learn_map, ExplorerHandle, WorldHandle};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const GOLDEN: &str = include_str!("../../core/tests/golden/corridors_seed7.json");
const CORRIDORS: &str = include_str!("../../worlds/corridors.json");
const SEED: u64 = 7;
const SEQUENCES: u32 = 3000;
const BLESS: &str = "the file is blessed natively: if the change is intended, run \
    SONARMAP_BLESS=1 cargo test -p sonarmap-core --test golden and commit the file on its own";

fn expected() -> RunFingerprint {
    RunFingerprint::from_json(GOLDEN).expect("core/tests/golden/corridors_seed7.json parses")
}

#[wasm_bindgen_test]
fn corridors_seed7_matches_the_native_golden_file() {
    let world = World::from_json(CORRIDORS).expect("bundled corridors.json");
    let found = fingerprint_run(&world, SEQUENCES, SEED).expect("the run");
    let expected = expected();
    assert!(
        found == expected,
        "the seeded run in the browser differs from core/tests/golden/corridors_seed7.json:\n  \
         expected {expected:?}\n  found    {found:?}\n{BLESS}"
    );
}

#[wasm_bindgen_test]
fn the_page_bindings_with_their_defaults_give_the_golden_run() {
    let world = WorldHandle::from_json(CORRIDORS).expect("bundled corridors.json");
    // Only the run's size and seed: every other setting is the bindings' default.
    let settings = js_sys::Object::new();
    let set = |k: &str, v: JsValue| js_sys::Reflect::set(&settings, &k.into(), &v).expect("set");
    set("sequences", SEQUENCES.into());
    set("seed", (SEED as f64).into());
    let mut explorer = ExplorerHandle::new(&world, settings.into()).expect("explorer");
    explorer.run_all(None, 1).expect("explores");
    let dataset = explorer.dataset();
    let map = learn_map(&dataset, JsValue::UNDEFINED, None).expect("learns");
    let found = (dataset.digest(), map.components(), map.state_count());
    let e = expected();
    assert_eq!(
        found,
        (e.csv_fnv1a64.clone(), e.components, e.states),
        "the page's bindings with default settings differ from \
         core/tests/golden/corridors_seed7.json; {BLESS}"
    );
}
