//! Pins down the whole pipeline on simulated data: explore -> learn -> map file. The map file
//! round trip gives back an identical map and classifier; settings that change the map (whiten,
//! normalization, fixed k) do what they say; learning reports its stages with fractions that rise
//! to 1 and gives the same map as without a callback; the figures render.

use sonarmap_core::explore::{explore, ExploreParams, RobotConfig};
use sonarmap_core::learn::{
    learn, learn_with_progress, ComponentSelection, LearnSettings, LearnStage, Map, Normalize,
};
use sonarmap_core::world::World;

fn lab_dataset(sequences: u32) -> sonarmap_core::dataset::Dataset {
    let path = format!("{}/../worlds/lab.json", env!("CARGO_MANIFEST_DIR"));
    let world = World::from_json(&std::fs::read_to_string(path).expect("lab.json")).expect("valid");
    let params = ExploreParams {
        sequences,
        ..ExploreParams::default()
    };
    explore(&world, RobotConfig::default(), params, 7)
        .expect("explores")
        .0
}

#[test]
fn map_file_round_trip_gives_the_same_classifier() {
    let d = lab_dataset(300);
    let learned = learn(&d, &LearnSettings::default()).expect("learns");
    let map = &learned.map;
    let s = map.summary();
    assert_eq!(s.dims, 48);
    assert_eq!(s.sequences, 300);
    assert!(s.components >= 2 && s.components < 48, "{s:?}");
    assert!(s.cumulative >= 0.8, "{s:?}");
    assert!(s.states >= 2, "{s:?}");
    let text = map.to_json();
    let back = Map::from_json(&text).expect("reloads");
    assert!(&back == map, "the reloaded map equals the saved one");
    assert_eq!(back.to_json(), text);
    for i in 0..d.len() {
        assert_eq!(
            back.classify(d.sequence(i)).expect("classifies"),
            learned.assignments[i],
            "sequence {i} is classified into its own cluster"
        );
    }
    // A wrong-length sequence is an error, not a panic.
    assert!(back.classify(&[1.0; 5]).is_err());
}

#[test]
fn map_file_errors_name_the_problem() {
    let d = lab_dataset(120);
    let map = learn(&d, &LearnSettings::default()).expect("learns").map;
    let bad = map
        .to_json()
        .replace("\"sonarmap-map\"", "\"something-else\"");
    let e = Map::from_json(&bad).expect_err("wrong format").to_string();
    assert!(e.starts_with("not a map file"), "{e}");
    let e = Map::from_json("{\"format\": 3}")
        .expect_err("bad json")
        .to_string();
    assert!(e.starts_with("format: "), "{e}");
    // Every PCA vector is as long as pca.dims, and state ids are their positions.
    let json = map.to_json();
    let mut v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let mut cut = v.clone();
    cut["pca"]["mean"].as_array_mut().expect("mean").pop();
    let e = Map::from_json(&cut.to_string())
        .expect_err("short mean")
        .to_string();
    assert!(e.contains("pca.mean has"), "{e}");
    let mut cut = v.clone();
    cut["pca"]["components"][0]
        .as_array_mut()
        .expect("component")
        .pop();
    let e = Map::from_json(&cut.to_string())
        .expect_err("short component")
        .to_string();
    assert!(e.contains("pca.components[0] has"), "{e}");
    v["states"][0]["id"] = serde_json::json!(5);
    let e = Map::from_json(&v.to_string())
        .expect_err("bad id")
        .to_string();
    assert!(e.contains("states[0] has id 5"), "{e}");
    // A layout over the cap of values per sequence (12 sensors x 2^31 steps would wrap to 0 on
    // a 32-bit target) is refused before the lengths are compared.
    let mut huge: serde_json::Value = serde_json::from_str(&json).expect("json");
    huge["layout"]["steps"] = serde_json::json!(1u64 << 31);
    let e = Map::from_json(&huge.to_string())
        .expect_err("huge layout")
        .to_string();
    assert_eq!(
        e,
        "the map is inconsistent: layout: 12 sensors x 2147483648 steps make 25769803776 values \
         per sequence; expected 1 to 2048"
    );
    assert!(Map::from_json(&json).is_ok());
}

#[test]
fn a_map_fits_only_datasets_of_its_layout() {
    let d = lab_dataset(120);
    let map = learn(&d, &LearnSettings::default()).expect("learns").map;
    map.check_fits(&d).expect("fits its own dataset");
    let reloaded = Map::from_json(&map.to_json()).expect("reloads");
    reloaded
        .check_fits(&d)
        .expect("and so does the reloaded map");
    let other = |edit: &dyn Fn(&mut sonarmap_core::dataset::Dataset)| {
        let mut o = d.clone();
        edit(&mut o);
        map.check_fits(&o).expect_err("does not fit").to_string()
    };
    let e = other(&|o| o.steps = 6);
    assert_eq!(
        e,
        "the map does not fit the dataset: the map expects steps per sequence 4, the dataset has 6"
    );
    let e = other(&|o| {
        o.bearings_deg.pop();
    });
    assert!(
        e.contains("the map expects sensor bearings (degrees) [0.0, 30.0"),
        "{e}"
    );
    let e = other(&|o| o.bearings_deg[1] += 0.5);
    assert!(e.contains("sensor bearings"), "{e}");
    let e = other(&|o| o.step_cm = 25.0);
    assert!(
        e.ends_with("step length (cm) 20, the dataset has 25"),
        "{e}"
    );
    let e = other(&|o| o.max_range_cm = 300.0);
    assert!(e.contains("max range (cm)"), "{e}");
    let e = other(&|o| o.actions[0].label = "spin".into());
    assert!(e.contains("the map expects actions [\"0 "), "{e}");
    // A difference below the tolerances is the same layout.
    let mut close = d.clone();
    close.bearings_deg[1] += 1e-9;
    map.check_fits(&close).expect("fits");
}

/// The page saves a dataset as its CSV plus the CSV of each batch appended later (the tail from
/// an index, `Dataset.tailCsv`); reading them back and appending in order gives the same CSV.
#[test]
fn a_dataset_saved_in_chunks_reads_back_the_same() {
    use sonarmap_core::dataset::Dataset;
    let d = lab_dataset(50);
    // The dataset on the page when it held n sequences, and what the page saved as it grew.
    let grown = |n: usize| d.filter(|i, _| i < n);
    let mut saved = vec![grown(20).to_csv()];
    for (from, to) in [(20, 21), (21, 35), (35, 50)] {
        saved.push(grown(to).filter(|i, _| i >= from).to_csv());
    }
    let mut back = Dataset::from_csv(&saved[0]).expect("the whole CSV");
    for chunk in &saved[1..] {
        let part = Dataset::from_csv(chunk).expect("a chunk");
        back.append(&part).expect("the same layout");
    }
    // As read back from one whole CSV: a heading can change in its last bit on its first trip
    // through the file's degrees (docs/formats.md), the same way whether saved whole or in chunks.
    let whole = Dataset::from_csv(&d.to_csv()).expect("the whole dataset's CSV");
    assert_eq!(back.len(), 50);
    assert_eq!(back.to_csv(), whole.to_csv());
    assert_eq!(
        sonarmap_core::digest::dataset_digest(&back),
        sonarmap_core::digest::dataset_digest(&whole)
    );
}

#[test]
fn settings_change_the_map_as_documented() {
    let d = lab_dataset(300);
    let fixed = LearnSettings {
        selection: ComponentSelection::Fixed(4),
        ..LearnSettings::default()
    };
    assert_eq!(learn(&d, &fixed).expect("learns").map.pca.kept(), 4);
    let rows = LearnSettings {
        normalize: Normalize::RowsThenColumns,
        ..LearnSettings::default()
    };
    let m = learn(&d, &rows).expect("learns").map;
    assert_eq!(m.summary().normalize, "rows-then-columns");
    let white = LearnSettings {
        whiten: true,
        ..LearnSettings::default()
    };
    let w = learn(&d, &white).expect("learns");
    // Whitened scores have unit variance per component over the training data.
    let k = w.map.pca.kept();
    let n = d.len() as f64;
    for j in 0..k {
        let col: Vec<f64> = w.scores.iter().skip(j).step_by(k).copied().collect();
        let mean = col.iter().sum::<f64>() / n;
        let var = col.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
        assert!((var - 1.0).abs() < 1e-6, "component {j}: variance {var}");
    }
    let bad = LearnSettings {
        peak_threshold: 0.0,
        ..LearnSettings::default()
    };
    assert!(learn(&d, &bad).is_err());
}

#[test]
fn learning_reports_every_stage_with_rising_fractions_to_one() {
    let d = lab_dataset(400);
    let mut seen: Vec<(LearnStage, f64)> = Vec::new();
    let learned = learn_with_progress(&d, &LearnSettings::default(), &mut |stage, f| {
        seen.push((stage, f))
    })
    .expect("learns");
    assert_eq!(seen.first(), Some(&(LearnStage::Pca, 0.0)));
    assert_eq!(seen.last(), Some(&(LearnStage::Graph, 1.0)));
    for w in seen.windows(2) {
        assert!(w[1].0 >= w[0].0 && w[1].1 >= w[0].1, "went back: {w:?}");
    }
    let stages: Vec<LearnStage> = seen.iter().map(|s| s.0).collect();
    for stage in [LearnStage::Scores, LearnStage::Isodata] {
        assert!(stages.contains(&stage), "{stage:?} not reported: {seen:?}");
    }
    // One report per ISODATA pass: more than a handful, strictly inside (0, 1).
    let inner = seen
        .iter()
        .filter(|s| s.0 == LearnStage::Isodata && s.1 > 0.07 && s.1 < 0.97)
        .count();
    assert!(inner >= 5, "{seen:?}");
    let plain = learn(&d, &LearnSettings::default()).expect("learns");
    assert_eq!(
        learned.map.to_json(),
        plain.map.to_json(),
        "the callback changes nothing"
    );
}

#[test]
fn same_seed_same_map() {
    let d = lab_dataset(200);
    let a = learn(&d, &LearnSettings::default())
        .expect("learns")
        .map
        .to_json();
    let b = learn(&d, &LearnSettings::default())
        .expect("learns")
        .map
        .to_json();
    assert_eq!(a, b);
}

#[test]
fn figures_render_for_simulated_and_pose_free_data() {
    let d = lab_dataset(200);
    let learned = learn(&d, &LearnSettings::default()).expect("learns");
    let path = format!("{}/../worlds/lab.json", env!("CARGO_MANIFEST_DIR"));
    let world = World::from_json(&std::fs::read_to_string(path).expect("lab")).expect("valid");
    let figs = sonarmap_core::report::figures(&d, &learned.map, &learned.assignments, Some(&world))
        .expect("renders");
    for png in [&figs.fig5, &figs.fig6, &figs.fig7, &figs.fig8] {
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert!(png.len() > 5_000, "a real picture, not an empty canvas");
    }
    // Without a world (or poses) Fig. 7 falls back to mean sonar rings.
    let rings =
        sonarmap_core::report::fig7(&d, &learned.assignments, None, &[0, 1]).expect("renders");
    let ink = rings
        .pixels()
        .iter()
        .filter(|p| p.red() < 200 || p.blue() < 200)
        .count();
    assert!(ink > 2_000, "ring plot has content ({ink} dark pixels)");
}
