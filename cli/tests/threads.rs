//! `--threads` changes how fast batch work runs, never what it prints: `navigate` and `sweep` give
//! the same bytes on one thread and on two.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "sonarmap-threads-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn run(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_sonarmap"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn utf8(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

#[test]
fn navigate_prints_the_same_bytes_on_one_and_two_threads() {
    let d = tmp("navigate");
    let data = d.join("data.csv");
    let map = d.join("map.json");
    run(&[
        "explore",
        "--world",
        "worlds/lab.json",
        "--sequences",
        "800",
        "--seed",
        "3",
        "--out",
        utf8(&data),
    ]);
    run(&["learn", "--data", utf8(&data), "--out", utf8(&map)]);
    let navigate = |threads: &str| {
        run(&[
            "navigate",
            "--world",
            "worlds/lab.json",
            "--map",
            utf8(&map),
            "--goal-region",
            "corner#3",
            "--trials",
            "8",
            "--seed",
            "2",
            "--budget",
            "40",
            "--oracle-cell-cm",
            "100",
            "--threads",
            threads,
        ])
        .stdout
    };
    let one = navigate("1");
    let two = navigate("2");
    assert!(one.len() > 500, "{}", String::from_utf8_lossy(&one));
    assert_eq!(
        String::from_utf8_lossy(&one),
        String::from_utf8_lossy(&two),
        "navigate --threads 1 vs 2"
    );
    // Every controller ran its 8 trials (map policies, straight, wall, oracle and random).
    let j: serde_json::Value = serde_json::from_slice(&one).expect("json");
    assert_eq!(j["trials"], 8, "{j}");
    assert_eq!(j["baseline_random"]["trials"], 8, "{j}");
    assert_eq!(j["oracle_grid"]["trials"], 8, "{j}");
    assert_eq!(j["baseline_wall"]["trials"], 8, "{j}");
    assert_eq!(j["policies"]["nearest"]["trials"], 8, "{j}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_writes_the_same_files_on_one_and_two_threads() {
    let d = tmp("sweep");
    let sweep = |threads: &str| {
        let out = d.join(format!("t{threads}"));
        run(&[
            "sweep",
            "--quick",
            "--experiments",
            "steps,isodata,aliasing,navigation,noise,states",
            "--sequences",
            "600",
            "--nav-sequences",
            "600",
            "--episodes",
            "5",
            "--trials",
            "3",
            "--out",
            utf8(&out),
            "--threads",
            threads,
        ]);
        out
    };
    let one = sweep("1");
    let two = sweep("2");
    for f in [
        "results.json",
        "steps.png",
        "isodata.png",
        "aliasing.png",
        "navigation.png",
        "noise.png",
        "states.png",
    ] {
        let a = std::fs::read(one.join(f)).expect("--threads 1 output");
        let b = std::fs::read(two.join(f)).expect("--threads 2 output");
        assert!(a.len() > 500, "{f}: {} bytes", a.len());
        assert!(a == b, "{f} differs between --threads 1 and 2");
    }
    let _ = std::fs::remove_dir_all(&d);
}
