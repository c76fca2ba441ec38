// The ring-log import fuzz check, shared by `fuzz_targets/import.rs` (libFuzzer) and
// `core/tests/fuzz_corpus.rs` (which replays `fuzz/seeds/import/` on stable). Plain `//`
// comments: this file is `include!`d.
//
// The input's first line holds the import options, separated by `;`:
// `range_columns;unit;max_range;first_bearing_deg;bearing_step_deg;action_column;steps;stride`
// (a field that does not parse takes the value in brackets: [S1-S4];[cm];[250];[0];[30];
// [OUTPUT];[4];[none]); the rest is the ring log. `import_ring_log` must return a `Result`, never
// panic, and a dataset it makes must survive its own CSV.

use sonarmap_core::dataset::{import_ring_log, Dataset, DatasetError, ImportOptions, RangeUnit};

fn options(line: &str) -> ImportOptions {
    let f: Vec<&str> = line.split(';').collect();
    let field = |i: usize| f.get(i).copied().unwrap_or("").trim();
    let text = |i: usize, default: &str| {
        let v = field(i);
        if v.is_empty() {
            default.to_string()
        } else {
            v.to_string()
        }
    };
    ImportOptions {
        range_columns: text(0, "S1-S4"),
        range_unit: field(1).parse().unwrap_or(RangeUnit::Cm),
        max_range: field(2).parse().unwrap_or(250.0),
        first_bearing_deg: field(3).parse().unwrap_or(0.0),
        bearing_step_deg: field(4).parse().unwrap_or(30.0),
        action_column: text(5, "OUTPUT"),
        steps: field(6).parse().unwrap_or(4),
        stride: field(7).parse().ok(),
        step_cm: 0.0,
    }
}

pub fn check(data: &[u8]) -> Result<(), DatasetError> {
    let text = String::from_utf8_lossy(data);
    let (first, log) = text.split_once('\n').unwrap_or((&text, ""));
    let outcome = import_ring_log(log, &options(first))?;
    let written = outcome.dataset.to_csv();
    let again = Dataset::from_csv(&written)
        .unwrap_or_else(|e| panic!("an imported dataset read back from its CSV is refused: {e}"));
    assert_eq!(again.readings(), outcome.dataset.readings());
    Ok(())
}
