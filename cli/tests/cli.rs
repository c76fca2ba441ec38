//! Pins down the command line contract: each command prints one JSON object with the documented
//! keys; bad arguments and files give a one-line error, a non-zero exit and no output file; the
//! bundled real-robot log imports with the documented command.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sonarmap"))
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sonarmap-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).current_dir(root()).output().expect("runs")
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.trim().lines().count(), 1, "one JSON line: {text}");
    serde_json::from_str(text.trim()).expect("stdout is JSON")
}

fn one_line_error(out: &Output) -> String {
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("sonarmap: error: "), "{err}");
    err
}

#[test]
fn explore_learn_report_and_run() {
    let d = tmp("run");
    let data = d.join("data.csv");
    let out = run(&[
        "explore",
        "--world",
        "worlds/lab.json",
        "--sequences",
        "200",
        "--seed",
        "3",
        "--out",
        data.to_str().expect("utf8"),
    ]);
    let j = json_of(&out);
    for key in ["sequences", "snapshots", "avoidances", "bumps", "seconds"] {
        assert!(j.get(key).is_some(), "{key} in {j}");
    }
    assert_eq!(j["sequences"], 200);
    assert_eq!(j["snapshots"], 800);
    assert_eq!(j["bumps"], 0);

    let map = d.join("map.json");
    let j = json_of(&run(&[
        "learn",
        "--data",
        data.to_str().expect("utf8"),
        "--out",
        map.to_str().expect("utf8"),
    ]));
    for key in [
        "sequences",
        "dims",
        "components",
        "cumulative",
        "states",
        "mean_entropy_bits",
        "normalize",
    ] {
        assert!(j.get(key).is_some(), "{key} in {j}");
    }
    assert_eq!(j["dims"], 48);
    assert_eq!(j["normalize"], "columns");
    assert!(j["cumulative"].as_f64().expect("number") >= 0.8);

    let rep = d.join("report");
    let j = json_of(&run(&[
        "report",
        "--data",
        data.to_str().expect("utf8"),
        "--map",
        map.to_str().expect("utf8"),
        "--world",
        "worlds/lab.json",
        "--out",
        rep.to_str().expect("utf8"),
    ]));
    assert!(j["purity_region"].as_f64().expect("purity") > 0.0);
    for f in [
        "fig5_cumulative.png",
        "fig6_components.png",
        "fig7_states.png",
        "fig8_transitions.png",
        "summary.json",
    ] {
        let len = std::fs::metadata(rep.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 100, "{f}: {len} bytes");
    }

    let all = d.join("all");
    let j = json_of(&run(&[
        "run",
        "--world",
        "worlds/lab.json",
        "--sequences",
        "200",
        "--seed",
        "3",
        "--out",
        all.to_str().expect("utf8"),
    ]));
    // `run` is explore + learn with the same seed: same numbers as the separate commands.
    let sep: Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(j["states"], sep["states"]);
    assert_eq!(j["components"], sep["components"]);
    assert_eq!(
        std::fs::read_to_string(all.join("data.csv")).expect("data"),
        std::fs::read_to_string(&data).expect("data"),
        "same seed, byte-identical dataset"
    );
}

#[test]
fn the_documented_import_command_works_on_the_real_log() {
    let log = root().join("../shared/data/wall-following/sensor_readings_24.csv");
    if !log.exists() {
        // The log lives beside the project on these machines; elsewhere the test says it skipped,
        // straight to stderr (the harness hides `eprintln!` of a passing test).
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: the_documented_import_command_works_on_the_real_log: {} not found, put the \
             UCI wall-following robot log (sensor_readings_24.csv) there",
            log.display()
        );
        return;
    }
    let d = tmp("import");
    let wf = d.join("wf.csv");
    let j = json_of(&run(&[
        "import",
        "--csv",
        log.to_str().expect("utf8"),
        "--range-columns",
        "S1-S24",
        "--range-unit",
        "m",
        "--max-range",
        "5",
        "--bearings-deg",
        "0,-15",
        "--action-column",
        "OUTPUT",
        "--steps",
        "4",
        "--out",
        wf.to_str().expect("utf8"),
    ]));
    assert_eq!(j["rows"], 5456);
    assert_eq!(j["skipped_rows"], 0);
    assert_eq!(
        j["sequences"], 1364,
        "5456 rows / 4 = 1364 disjoint windows"
    );
    assert_eq!(j["sensors"], 24);
    let text = std::fs::read_to_string(&wf).expect("written");
    assert!(
        text.contains("\"bearings_deg\":[0.0,-15.0,-30.0"),
        "S2 is 15° clockwise of S1"
    );
    let j = json_of(&run(&[
        "learn",
        "--data",
        wf.to_str().expect("utf8"),
        "--out",
        d.join("m.json").to_str().expect("utf8"),
    ]));
    assert_eq!(j["dims"], 96);
}

#[test]
fn bad_input_gives_one_line_errors_and_no_partial_files() {
    let d = tmp("bad");
    let out_csv = d.join("x.csv");
    let e = one_line_error(&run(&[
        "explore",
        "--world",
        "worlds/missing.json",
        "--out",
        out_csv.to_str().expect("utf8"),
    ]));
    assert!(e.contains("missing.json"), "{e}");
    assert!(!out_csv.exists());

    let bad_world = d.join("bad.json");
    std::fs::write(&bad_world, r#"{"schema_version":1,"name":"b","units":"cm","walls":[[[0,0],[1,"x"]]],"start":{"x_cm":1,"y_cm":1,"heading_deg":0}}"#).expect("write");
    let e = one_line_error(&run(&[
        "explore",
        "--world",
        bad_world.to_str().expect("utf8"),
        "--out",
        out_csv.to_str().expect("utf8"),
    ]));
    assert!(e.contains("walls[0][1]: expected [x, y] numbers"), "{e}");
    assert!(!out_csv.exists());

    let e = one_line_error(&run(&[
        "explore",
        "--world",
        "worlds/lab.json",
        "--steps",
        "0",
        "--out",
        out_csv.to_str().expect("utf8"),
    ]));
    assert!(e.contains("steps"), "{e}");

    // An unknown planner or history is refused by name, with the values that exist.
    for (flag, value) in [("--planner", "bogus"), ("--history", "sometimes")] {
        let o = run(&[
            "navigate",
            "--world",
            "worlds/lab.json",
            "--map",
            "m.json",
            "--data",
            "d.csv",
            "--goal-region",
            "corner",
            flag,
            value,
        ]);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(&format!("invalid value '{value}' for '{flag}")),
            "{e}"
        );
        assert!(e.contains("possible values"), "{e}");
    }

    let bad_csv = d.join("bad.csv");
    std::fs::write(&bad_csv, "not a dataset\n").expect("write");
    let map = d.join("m.json");
    let e = one_line_error(&run(&[
        "learn",
        "--data",
        bad_csv.to_str().expect("utf8"),
        "--out",
        map.to_str().expect("utf8"),
    ]));
    assert!(e.contains("line 1"), "{e}");
    assert!(!map.exists());

    let e = one_line_error(&run(&[
        "learn",
        "--data",
        bad_csv.to_str().expect("utf8"),
        "--out",
        map.to_str().expect("utf8"),
        "--normalize",
        "sideways",
    ]));
    assert!(e.contains("--normalize"), "{e}");
}

/// With declaring off, `navigate` prints what it printed before the robot declared arrival
/// (`cli/tests/data/navigate_before_declaring.json`, from the commit before declaring existed,
/// 4f42cde, with the commands below), plus the wall-following baseline; with declaring on, the
/// map policies add their declarations and the baselines stay as they were.
#[test]
fn navigate_without_declaring_prints_what_it_printed_before() {
    let d = tmp("declare");
    let data = d.join("data.csv");
    let map = d.join("map.json");
    let utf8 = |p: &Path| p.to_str().expect("utf8").to_string();
    json_of(&run(&[
        "explore",
        "--world",
        "worlds/lab.json",
        "--sequences",
        "800",
        "--seed",
        "3",
        "--out",
        &utf8(&data),
    ]));
    json_of(&run(&[
        "learn",
        "--data",
        &utf8(&data),
        "--out",
        &utf8(&map),
    ]));
    let navigate = |extra: &[&str]| {
        let map = utf8(&map);
        let mut args = vec![
            "navigate",
            "--world",
            "worlds/lab.json",
            "--map",
            &map,
            "--goal-region",
            "corner#3",
            "--trials",
            "8",
            "--seed",
            "11",
            "--budget",
            "40",
            "--oracle-cell-cm",
            "100",
        ];
        args.extend_from_slice(extra);
        json_of(&run(&args))
    };
    let before =
        std::fs::read_to_string(root().join("cli/tests/data/navigate_before_declaring.json"))
            .expect("fixture");
    for off in [&["--no-declare"][..], &["--declare-threshold", "2"][..]] {
        let mut now = navigate(off);
        let wall = now
            .as_object_mut()
            .and_then(|o| o.remove("baseline_wall"))
            .expect("baseline_wall");
        assert_eq!(wall["trials"], 8, "{wall}");
        assert_eq!(now.to_string(), before.trim(), "{off:?}");
    }
    let on = navigate(&[]);
    let before: Value = serde_json::from_str(&before).expect("json");
    for key in ["baseline_random", "baseline_straight", "oracle_grid"] {
        assert_eq!(on[key], before[key], "{key}");
        assert!(
            on[key].get("declared_rate").is_none(),
            "{key} has no belief"
        );
    }
    for policy in ["qmdp", "nearest", "most_likely"] {
        let p = &on["policies"][policy];
        let (declared, inside) = (p["declared"].as_u64(), p["declared_inside"].as_u64());
        let (Some(declared), Some(inside)) = (declared, inside) else {
            panic!("{policy}: {p}");
        };
        assert!(inside <= declared && declared <= 8, "{p}");
        assert_eq!(p["declared_rate"].as_f64(), Some(declared as f64 / 8.0));
        if declared == 0 {
            assert!(p["declared_precision"].is_null(), "{p}");
        } else {
            assert_eq!(
                p["declared_precision"].as_f64(),
                Some(inside as f64 / declared as f64)
            );
        }
    }
    assert_eq!(on["declared_rate"], on["policies"]["qmdp"]["declared_rate"]);
    let e = one_line_error(&run(&[
        "navigate",
        "--world",
        "worlds/lab.json",
        "--map",
        &utf8(&map),
        "--goal-region",
        "corner#3",
        "--declare-threshold",
        "0",
    ]));
    assert!(e.contains("declare_threshold"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
