//! Replays the fuzz targets' seed corpora on stable, with the very checks the fuzz targets run
//! (`fuzz/harness/<target>.rs`, included here): every file under `fuzz/seeds/<target>/` goes
//! through its target's check, which must not panic. A seed named `ok_*` must be accepted and one
//! named `bad_*` refused with an error, so the corpora also pin what each parser takes. Add a
//! crash the fuzzer found to `fuzz/seeds/<target>/` once it is fixed, and it is replayed here.

use std::path::{Path, PathBuf};

mod decode {
    include!("../../fuzz/harness/decode.rs");
}
mod world {
    include!("../../fuzz/harness/world.rs");
}
mod dataset {
    include!("../../fuzz/harness/dataset.rs");
}
mod import {
    include!("../../fuzz/harness/import.rs");
}
mod map {
    include!("../../fuzz/harness/map.rs");
}

/// The seed files of one target, sorted by name (at least one).
fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/seeds")
        .join(target);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("listing {}: {e}", dir.display()));
    paths.sort();
    assert!(!paths.is_empty(), "no seeds in {}", dir.display());
    paths
        .into_iter()
        .map(|p| {
            let name = p
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned());
            let bytes =
                std::fs::read(&p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
            (name, bytes)
        })
        .collect()
}

/// Every seed of `target` through `check`: `ok_*` accepted, `bad_*` refused, the rest either.
/// Returns how many were accepted.
fn replay<E: std::fmt::Display>(target: &str, check: impl Fn(&[u8]) -> Result<(), E>) -> usize {
    let mut accepted = 0;
    for (name, bytes) in seeds(target) {
        match check(&bytes) {
            Ok(()) => {
                assert!(!name.starts_with("bad_"), "{target}/{name} was accepted");
                accepted += 1;
            }
            Err(e) => {
                assert!(!name.starts_with("ok_"), "{target}/{name} was refused: {e}");
                assert!(!e.to_string().is_empty(), "{target}/{name}: an empty error");
            }
        }
    }
    accepted
}

#[test]
fn decoder_seeds_replay() {
    let lines: u64 = seeds("decode")
        .iter()
        .map(|(_, bytes)| decode::check(bytes))
        .sum();
    // The seeds are the example lines of docs/protocol.md, most of which decode in one direction
    // or the other (64 lines in all today).
    assert!(
        lines >= 60,
        "only {lines} lines decoded from the decode seeds"
    );
}

#[test]
fn world_seeds_replay() {
    assert!(replay("world", world::check) >= 5);
}

#[test]
fn dataset_seeds_replay() {
    assert!(replay("dataset", dataset::check) >= 2);
}

#[test]
fn import_seeds_replay() {
    assert!(replay("import", import::check) >= 3);
}

#[test]
fn map_seeds_replay() {
    assert!(replay("map", map::check) >= 1);
}

/// The error `check` gives for the seed `target/name`.
fn refusal<E: std::fmt::Display>(
    target: &str,
    name: &str,
    check: impl Fn(&[u8]) -> Result<(), E>,
) -> String {
    let (_, bytes) = seeds(target)
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no seed {target}/{name}"));
    match check(&bytes) {
        Ok(()) => panic!("{target}/{name} was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_hostile_seeds_are_refused_by_their_caps() {
    // Issue 19: inputs that used to exhaust memory or overflow, each refused by its cap
    // (docs/formats.md, "Limits") rather than for some other reason.
    for (target, name, wanted) in [
        (
            "world",
            "bad_room_10km.json",
            "the world spans 1000000 x 1000000 cm",
        ),
        (
            "world",
            "bad_wall_to_1e308.json",
            "the world spans 1e308 x 400 cm",
        ),
    ] {
        let e = refusal(target, name, world::check);
        assert!(
            e.contains(wanted) && e.contains("at most 4194304"),
            "{name}: {e}"
        );
    }
    assert_eq!(
        refusal(
            "dataset",
            "bad_20000_values_per_sequence.csv",
            dataset::check
        ),
        "line 1: 1000 sensors x 20 steps make 20000 values per sequence; expected 1 to 2048"
    );
    for (name, wanted) in [
        (
            "bad_steps_4000000000.txt",
            "steps: expected 1 to 64, found 4000000000",
        ),
        (
            "bad_span_S1-S4294967295.txt",
            "range columns: the span S1-S4294967295 names 4294967295 columns; expected at most \
             the header's 4",
        ),
        (
            "bad_bearing_nan.txt",
            "first bearing: expected a finite number of degrees, found NaN",
        ),
        (
            "bad_bearings_overflow.txt",
            "bearings: sensor 1's bearing 1e308 + 1 x 1e308 is inf; expected a finite number of \
             degrees",
        ),
        (
            "bad_max_range_1e308_m.txt",
            "max range: expected a positive number (finite in cm), found 1e308 m",
        ),
    ] {
        assert_eq!(refusal("import", name, import::check), wanted, "{name}");
    }
}
