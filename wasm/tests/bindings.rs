//! The wasm bindings in a real browser (headless Chromium through `wasm-bindgen-test-runner`, run
//! by `cargo xtask test`): worlds, exploration, datasets, learning, the world view and the
//! figures, and that bad input becomes a JS `Error` naming what was wrong.
#![cfg(target_arch = "wasm32")]

use sonarmap_wasm::{learn_map, DatasetHandle, ExplorerHandle, Figure, MapHandle, WorldHandle};
use wasm_bindgen::{JsCast, JsError, JsValue};
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const LAB: &str = include_str!("../../worlds/lab.json");

fn message(e: JsError) -> String {
    let v = JsValue::from(e);
    v.dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .unwrap_or_default()
}

fn settings(sequences: u32, seed: u64) -> JsValue {
    let obj = js_sys::Object::new();
    let set = |k: &str, v: JsValue| js_sys::Reflect::set(&obj, &k.into(), &v).expect("set");
    set("sequences", sequences.into());
    set("seed", (seed as f64).into());
    obj.into()
}

fn explore(sequences: u32, seed: u64) -> DatasetHandle {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let mut e = ExplorerHandle::new(&world, settings(sequences, seed)).expect("explorer");
    while e.step(17) > 0 {}
    assert!(e.done());
    e.dataset()
}

#[wasm_bindgen_test]
fn world_round_trips_and_bad_files_name_the_path() {
    let w = WorldHandle::from_json(LAB).expect("lab world");
    let again = WorldHandle::from_json(&w.to_json()).expect("round trip");
    assert_eq!(w.to_json(), again.to_json());
    assert_eq!(w.bounds().len(), 4);
    let spec = w.spec().expect("spec");
    let from_spec = WorldHandle::from_spec(spec).expect("from spec");
    assert_eq!(from_spec.to_json(), w.to_json());

    let bad = LAB.replacen("\"units\"", "\"colour\": 1, \"units\"", 1);
    let e = message(WorldHandle::from_json(&bad).expect_err("unknown key"));
    assert!(e.starts_with("world file: "), "{e}");
    assert!(e.contains("colour"), "{e}");
}

#[wasm_bindgen_test]
fn exploration_is_reproducible_and_the_csv_lossless() {
    let a = explore(60, 7);
    let b = explore(60, 7);
    let c = explore(60, 8);
    assert_eq!(a.length(), 60);
    assert_eq!(a.digest(), b.digest(), "same seed, same data");
    assert_ne!(a.digest(), c.digest(), "another seed, other data");
    // The CSV keeps every reading and action exactly (headings go through degrees, so poses only
    // to ~1e-12).
    let back = DatasetHandle::from_csv(&a.to_csv()).expect("csv");
    assert_eq!(back.length(), a.length());
    for i in 0..a.length() {
        assert_eq!(back.sequence(i).expect("row"), a.sequence(i).expect("row"));
        let (p, q) = (
            back.start_pose(i).expect("pose"),
            a.start_pose(i).expect("pose"),
        );
        assert!(
            p.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-9),
            "{p:?} {q:?}"
        );
    }
    assert_eq!(a.sequence(0).expect("row").len(), 48);
    assert!(a.start_pose(0).is_some());
}

#[wasm_bindgen_test]
fn bad_settings_and_bad_csv_are_js_errors() {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let s = settings(10, 1);
    js_sys::Reflect::set(&s, &"steps".into(), &0.into()).expect("set");
    let e = message(ExplorerHandle::new(&world, s).expect_err("steps 0"));
    assert!(e.contains("steps"), "{e}");
    let s = settings(10, 1);
    js_sys::Reflect::set(&s, &"stepz".into(), &3.into()).expect("set");
    let e = message(ExplorerHandle::new(&world, s).expect_err("unknown key"));
    assert!(e.contains("stepz"), "{e}");
    // Nested: the path of a value of the wrong type, and a misspelt key inside `sonar`.
    let s = settings(10, 1);
    let sonar = js_sys::Object::new();
    js_sys::Reflect::set(&sonar, &"max_range_cm".into(), &"far".into()).expect("set");
    js_sys::Reflect::set(&s, &"sonar".into(), &sonar).expect("set");
    let e = message(ExplorerHandle::new(&world, s).expect_err("string range"));
    assert!(
        e.starts_with("exploration settings: sonar.max_range_cm: invalid type: string"),
        "{e}"
    );
    let s = settings(10, 1);
    let sonar = js_sys::Object::new();
    js_sys::Reflect::set(&sonar, &"beam_widht_deg".into(), &20.into()).expect("set");
    js_sys::Reflect::set(&s, &"sonar".into(), &sonar).expect("set");
    let e = message(ExplorerHandle::new(&world, s).expect_err("misspelt nested key"));
    assert!(e.contains("sonar") && e.contains("beam_widht_deg"), "{e}");

    let e = message(DatasetHandle::from_csv("not,a,dataset\n1,2,3\n").expect_err("garbage"));
    assert!(e.starts_with("dataset CSV: "), "{e}");
    let e = message(MapHandle::from_json("{}").expect_err("empty map"));
    assert!(e.starts_with("map file: "), "{e}");
}

#[wasm_bindgen_test]
fn learning_gives_a_map_that_classifies_its_own_data() {
    let d = explore(400, 3);
    // The progress callback gets core's stages and fractions rising to 1.
    let seen = js_sys::Array::new();
    let record = js_sys::Function::new_with_args("stage, fraction", "this.push([stage, fraction])")
        .bind0(&seen);
    let mut map = learn_map(&d, JsValue::UNDEFINED, Some(record)).expect("learn");
    let fractions: Vec<f64> = seen
        .iter()
        .map(|e| js_sys::Array::from(&e).get(1).as_f64().expect("a number"))
        .collect();
    assert!(fractions.len() >= 5, "{fractions:?}");
    assert!(fractions.windows(2).all(|w| w[1] >= w[0]), "{fractions:?}");
    assert_eq!(fractions.last(), Some(&1.0));
    let last = js_sys::Array::from(&seen.get(seen.length() - 1));
    assert_eq!(last.get(0).as_string().as_deref(), Some("graph"));
    assert!(map.components() >= 1);
    assert!(map.state_count() >= 1);
    let learned = map.assignments().expect("assignments");
    assert_eq!(learned.len(), 400);
    assert_eq!(map.palette().len(), 4 * map.state_count() as usize);
    let mut loaded = MapHandle::from_json(&map.to_json()).expect("map round trip");
    assert!(loaded.assignments().is_none());
    assert_eq!(loaded.classify_dataset(&d).expect("classify"), learned);
    // Through JSON the map keeps its shape; floats may differ in the last bit (serde_json parses
    // without `float_roundtrip`), so compare what the page shows.
    assert_eq!(loaded.components(), map.components());
    assert_eq!(loaded.state_count(), map.state_count());
    assert_eq!(loaded.action_labels(), map.action_labels());
    map.set_assignments(vec![u32::MAX; 400])
        .expect_err("out of range states are refused");
}

#[wasm_bindgen_test]
fn the_world_view_and_figures_draw_pixels() {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let d = explore(300, 5);
    let map = learn_map(&d, JsValue::UNDEFINED, None).expect("learn");
    let mut view = sonarmap_wasm::WorldView::new(320, 200);
    view.fit(&world);
    let [x, y, h] = world.start()[..] else {
        panic!("start pose")
    };
    view.show_robot_at(&world, x, y, h, JsValue::UNDEFINED)
        .expect("robot");
    view.show_dataset_states(&d, &map);
    view.highlight(&d, vec![0, 1, 2], vec![200, 0, 0, 255]);
    let image = view.render(&world).expect("render");
    assert_eq!((image.width(), image.height()), (320, 200));
    let data = image.data();
    let non_white = data.chunks(4).filter(|p| p[0] < 250 || p[1] < 250).count();
    assert!(non_white > 500, "{non_white} non-white pixels");
    assert!(data.chunks(4).all(|p| p[3] == 255), "opaque");
    let p = view.px_to_world(100.0, 50.0);
    let q = view.world_to_px(p[0], p[1]);
    assert!((q[0] - 100.0).abs() < 1e-9 && (q[1] - 50.0).abs() < 1e-9);

    for fig in [
        Figure::cumulative(&map).expect("fig5"),
        Figure::components(&map, vec![0, 1]).expect("fig6"),
        Figure::states(&map, &d, &world, vec![0, 1], true).expect("fig7"),
        Figure::rings(&map, &d, vec![0]).expect("rings"),
        Figure::transitions(&map, vec![0]).expect("fig8"),
    ] {
        assert!(fig.width() > 100 && fig.height() > 100);
        let img = fig.image_data().expect("image data");
        assert_eq!(img.width(), fig.width());
    }
    let spec = world.spec().expect("spec");
    view.render_spec(spec, vec![0, 0, 1])
        .expect("editor picture");
}

#[wasm_bindgen_test]
fn ring_logs_import_with_the_cli_options() {
    let mut log = String::from("S1,S2,S3,OUT\n");
    for i in 0..9 {
        log.push_str(&format!(
            "0.{i}5,1.2,9.0,{}\n",
            if i % 2 == 0 { "F" } else { "L" }
        ));
    }
    log.push_str("bad,row,here,F\n");
    let opts = js_sys::Object::new();
    for (k, v) in [
        ("range_columns", JsValue::from("S1-S3")),
        ("range_unit", "m".into()),
        ("max_range", 5.0.into()),
        ("first_bearing_deg", 0.0.into()),
        ("bearing_step_deg", (-120.0).into()),
        ("action_column", "OUT".into()),
        ("steps", 3.into()),
    ] {
        js_sys::Reflect::set(&opts, &k.into(), &v).expect("set");
    }
    let out = DatasetHandle::import_ring_log(&log, opts.into()).expect("import");
    let get = |k: &str| js_sys::Reflect::get(&out, &k.into()).expect("key");
    assert_eq!(get("rows").as_f64(), Some(10.0));
    assert_eq!(get("clamped").as_f64(), Some(9.0), "9.0 m clamps to 5 m");
    let skipped = js_sys::Array::from(&get("skipped"));
    assert_eq!(skipped.length(), 1);
    let e = message(
        DatasetHandle::import_ring_log(&log, JsValue::from(js_sys::Object::new()))
            .expect_err("options missing"),
    );
    assert!(e.starts_with("import options: "), "{e}");
}
