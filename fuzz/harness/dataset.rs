// The dataset-CSV fuzz check, shared by `fuzz_targets/dataset.rs` (libFuzzer) and
// `core/tests/fuzz_corpus.rs` (which replays `fuzz/seeds/dataset/` on stable). Plain `//`
// comments: this file is `include!`d.
//
// Any text goes to `Dataset::from_csv`: it must return a `Result`, never panic. A dataset it
// accepts must write itself out (`to_csv`) as a file that reads back with the same layout,
// readings, actions and episodes.

use sonarmap_core::dataset::{Dataset, DatasetError};

pub fn check(data: &[u8]) -> Result<(), DatasetError> {
    let text = String::from_utf8_lossy(data);
    let dataset = Dataset::from_csv(&text)?;
    let written = dataset.to_csv();
    let again = Dataset::from_csv(&written)
        .unwrap_or_else(|e| panic!("a dataset read back from its own to_csv is refused: {e}"));
    assert_eq!(again.len(), dataset.len());
    assert_eq!(again.bearings_deg, dataset.bearings_deg);
    assert_eq!(again.steps, dataset.steps);
    assert_eq!(
        again.readings(),
        dataset.readings(),
        "readings changed through to_csv"
    );
    assert_eq!(again.actions_and_episodes(), dataset.actions_and_episodes());
    Ok(())
}
