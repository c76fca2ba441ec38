//! Fuzz target: see `fuzz/harness/map.rs` for what it checks (the same check replays
//! `fuzz/seeds/map/` on stable in `core/tests/fuzz_corpus.rs`).
#![no_main]

include!("../harness/map.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = check(data);
});
