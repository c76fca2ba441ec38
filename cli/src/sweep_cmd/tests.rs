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

fn quick_args(out: &std::path::Path, experiments: &str) -> SweepArgs {
    SweepArgs {
        out: out.to_path_buf(),
        experiments: experiments.into(),
        quick: true,
        worlds: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds")),
        seed: 7,
        sequences: Some(600),
        episodes: Some(5),
        trials: Some(4),
        nav_sequences: Some(900),
        threads: crate::common::ThreadsArgs { threads: 2 },
    }
}

fn results_of(args: SweepArgs) -> Value {
    let out = args.out.clone();
    run(args).expect("sweep");
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("read"))
            .expect("results");
    let _ = std::fs::remove_dir_all(&out);
    results
}

#[test]
fn quick_noise_experiment_matches_the_plain_run_at_the_defaults() {
    let out = std::env::temp_dir().join(format!("sonarmap-noise-test-{}", std::process::id()));
    let args = quick_args(&out, "noise");
    let cfg = Config::new(&args);
    let noise = results_of(args)["noise"].clone();
    assert_eq!(noise["steps"], 4);
    assert_eq!(noise["trials"], 4);
    let keys: Vec<&str> = noise_settings().iter().map(|s| s.key).collect();
    assert_eq!(keys.len(), 9);
    assert_eq!(noise["settings"].as_array().map(Vec::len), Some(9));
    // The quick variant: corridors and loop.
    let worlds = noise["worlds"].as_object().expect("worlds");
    assert_eq!(
        worlds.keys().map(String::as_str).collect::<Vec<_>>(),
        ["corridors", "loop"]
    );
    for (name, w) in worlds {
        let rows = w["rows"].as_array().expect("rows");
        assert_eq!(rows.len(), 9, "{name}");
        for (row, key) in rows.iter().zip(&keys) {
            assert_eq!(row["setting"], *key);
            let k = row["components"].as_u64().expect("components");
            assert!((5..=25).contains(&k), "{name} {key}: {k} components");
            assert!(row["states"].as_u64().expect("states") > 0, "{name} {key}");
            let ll = row["heldout_next_state_ln"].as_f64().expect("ln-lik");
            assert!(ll < 0.0 && ll > -10.0, "{name} {key}: {ll}");
            for who in ["map", "random", "oracle_1m"] {
                assert_eq!(row["navigation"][who]["trials"], 4, "{name} {key} {who}");
            }
        }
        // The settings change the maps: not every row has the defaults' state count.
        let states: Vec<u64> = rows.iter().filter_map(|r| r["states"].as_u64()).collect();
        assert!(states.iter().any(|&s| s != states[0]), "{name}: {states:?}");
    }
    // The defaults row is the plain run: the same exploration, map and navigation as the
    // navigation experiment at m = 4 with the default sonar.
    let world = cfg.world("corridors").expect("world");
    let config = RobotConfig::default();
    let (split, _) = cfg
        .data_n(
            &world,
            &config,
            4,
            &AvoidParams::default(),
            cfg.nav_sequences,
            cfg.nav_episodes(),
        )
        .expect("explore");
    let plain = learn_default(&split.train).expect("learn");
    let defaults = &worlds["corridors"]["rows"][0];
    assert_eq!(defaults["components"], plain.map.pca.kept());
    assert_eq!(defaults["states"], plain.map.states.len());
    assert_eq!(defaults["train_sequences"], split.train.len());
    let ll = heldout_next_state(&plain.map, &split.test, 1.0).expect("held out");
    assert_eq!(defaults["heldout_next_state_ln"], json!(ll.mean_ln()));
    let (row, _) =
        navigation_world(&cfg, 4, cfg.nav_episodes(), "corridors", "dead-end").expect("navigation");
    assert_eq!(defaults["states"], row["states"]);
    for (noise_name, nav_name) in [
        ("map", "qmdp"),
        ("random", "random"),
        ("oracle_1m", "oracle_1m"),
    ] {
        assert_eq!(
            defaults["navigation"][noise_name], row["controllers"][nav_name],
            "{noise_name} vs the navigation experiment's {nav_name}"
        );
    }
}

#[test]
fn quick_states_experiment_has_both_series_on_every_world() {
    let out = std::env::temp_dir().join(format!("sonarmap-states-test-{}", std::process::id()));
    let states = results_of(quick_args(&out, "states"))["states"].clone();
    assert_eq!(states["counts"], json!([300, 3000]));
    let worlds = states["worlds"].as_object().expect("worlds");
    assert_eq!(
        worlds.keys().map(String::as_str).collect::<Vec<_>>(),
        ["corridors", "unseen-grid"]
    );
    for (name, w) in worlds {
        assert!(w["train_sequences"].as_u64() >= Some(3000), "{name}");
        assert!(w["held_out_sequences"].as_u64() > Some(300), "{name}");
        let rows = w["rows"].as_array().expect("rows");
        assert_eq!(rows.len(), 2, "{name}");
        for r in rows {
            let k = r["components"].as_u64().expect("components");
            assert!((5..=25).contains(&k), "{name}: {k} components");
            assert_eq!(r["fixed"]["components"], r["components"]);
            assert_eq!(r["scaled"]["components"], r["components"]);
            assert_eq!(r["fixed"]["desired_clusters"], 60);
            assert_eq!(r["fixed"]["min_members"], 8);
        }
        let states = |i: usize, series: &str| rows[i][series]["states"].as_u64().expect("states");
        // More data, more states (at 300 sequences θ_N = 8 leaves room for at most 37).
        assert!(states(0, "fixed") > 0 && states(0, "fixed") <= 37, "{name}");
        assert!(states(1, "fixed") > 2 * states(0, "fixed"), "{name}");
        // The scaled series: K 6, θ_N 1 at 300; the defaults themselves at 3000.
        assert_eq!(rows[0]["scaled"]["desired_clusters"], 6);
        assert_eq!(rows[0]["scaled"]["min_members"], 1);
        assert!(states(0, "scaled") > 0, "{name}");
        assert_eq!(rows[1]["scaled"], rows[1]["fixed"], "{name}");
    }
}
