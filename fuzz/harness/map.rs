// The map-file fuzz check, shared by `fuzz_targets/map.rs` (libFuzzer) and
// `core/tests/fuzz_corpus.rs` (which replays `fuzz/seeds/map/` on stable). Plain `//` comments:
// this file is `include!`d.
//
// Any text goes to `Map::from_json`: it must return a `Result`, never panic. A map it accepts
// must be usable as the shells use it: its summary, classifying a sequence of the right length
// (an `Ok` or an error, never a panic), and its own `to_json` read back.

use sonarmap_core::learn::{Map, MapError};

pub fn check(data: &[u8]) -> Result<(), MapError> {
    let text = String::from_utf8_lossy(data);
    let map = Map::from_json(&text)?;
    let _ = map.summary();
    let dims = map.pca.dims as usize;
    let _ = map.classify(&vec![100.0; dims]);
    let _ = map.classify(&vec![0.0; dims]);
    let again = map.to_json();
    if let Err(e) = Map::from_json(&again) {
        panic!("a map read back from its own to_json is refused: {e}");
    }
    Ok(())
}
