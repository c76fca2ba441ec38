//! Fuzz target: see `fuzz/harness/world.rs` for what it checks (the same check replays
//! `fuzz/seeds/world/` on stable in `core/tests/fuzz_corpus.rs`).
#![no_main]

include!("../harness/world.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = check(data);
});
