//! The reduced sweep runs end to end and writes its results and plots.
use super::*;

#[test]
fn quick_sweep_writes_results_and_plots() {
    let out = std::env::temp_dir().join(format!("sonarmap-sweep-test-{}", std::process::id()));
    let args = SweepArgs {
        out: out.clone(),
        experiments: "steps,isodata,aliasing,navigation".into(),
        quick: true,
        worlds: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds")),
        seed: 7,
        sequences: Some(600),
        episodes: Some(5),
        trials: Some(3),
        nav_sequences: Some(600),
        threads: crate::common::ThreadsArgs { threads: 2 },
    };
    let summary: Value = serde_json::from_str(&run(args).expect("sweep")).expect("json");
    assert_eq!(summary["files"].as_array().map(Vec::len), Some(5));
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("read"))
            .expect("results");
    for key in ["steps", "isodata", "aliasing", "navigation"] {
        assert!(results.get(key).is_some(), "{key}");
        let png = std::fs::read(out.join(format!("{key}.png"))).expect("png");
        assert_eq!(&png[1..4], b"PNG");
    }
    let _ = std::fs::remove_dir_all(&out);
}
