//! Fuzz target: see `fuzz/harness/import.rs` for what it checks (the same check replays
//! `fuzz/seeds/import/` on stable in `core/tests/fuzz_corpus.rs`).
#![no_main]

include!("../harness/import.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = check(data);
});
