//! Running the reference firmware in simavr from a test: what is missing to run it, building the
//! sketch (arduino-mk) and a harness from `firmware/sim/` (gcc over libsimavr), and the rule for
//! skipping. Shared by `core/tests/firmware.rs` and `cli/tests/robot_firmware.rs`.
//!
//! Without the tools a test prints a `SKIPPED:` line naming what is missing and checks nothing,
//! except in a firmware run (`cargo xtask test` sets `SONARMAP_FIRMWARE_REQUIRED`, and its
//! firmware step the two capture variables), where a missing tool fails the test.
#![allow(dead_code)] // each test binary uses part of it

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, OnceLock};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Variables that make this a firmware run, in which nothing may be skipped.
pub const FIRMWARE_RUN_VARS: [&str; 3] = [
    "SONARMAP_FIRMWARE_REQUIRED",
    "SONARMAP_FIRMWARE_UART",
    "SONARMAP_FIRMWARE_SESSION",
];

/// What is missing to build and run the firmware, if anything.
pub fn missing_tools() -> Vec<&'static str> {
    let mut missing = Vec::new();
    for (tool, arg) in [
        ("make", "--version"),
        ("avr-gcc", "--version"),
        ("gcc", "--version"),
    ] {
        let ok = Command::new(tool)
            .arg(arg)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            missing.push(tool);
        }
    }
    for (file, what) in [
        ("/usr/share/arduino/Arduino.mk", "arduino-mk"),
        (
            "/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h",
            "arduino-core-avr",
        ),
        ("/usr/include/simavr/sim_avr.h", "libsimavr-dev"),
    ] {
        if !Path::new(file).exists() {
            missing.push(what);
        }
    }
    missing
}

/// Whether `test` can run the firmware; prints a `SKIPPED:` line when it cannot (and fails in a
/// firmware run).
pub fn available(test: &str) -> bool {
    let missing = missing_tools();
    if missing.is_empty() {
        return true;
    }
    let run: Vec<&str> = FIRMWARE_RUN_VARS
        .into_iter()
        .filter(|v| std::env::var_os(v).is_some())
        .collect();
    assert!(
        run.is_empty(),
        "{test}: a firmware run ({} set) without {}",
        run.join(", "),
        missing.join(", ")
    );
    // Straight to stderr: the test harness would swallow eprintln! of a passing test.
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: {test}: missing {} (firmware/check.sh installs them)",
        missing.join(", ")
    );
    false
}

/// Builds the firmware once per test binary; returns its ELF.
pub fn elf() -> PathBuf {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    ELF.get_or_init(|| {
        let sketch = root().join("firmware/sonarmap_robot");
        let made = Command::new("make")
            .args(["-s", "-C"])
            .arg(&sketch)
            .output()
            .expect("make runs");
        assert!(
            made.status.success(),
            "firmware build failed:\n{}{}",
            String::from_utf8_lossy(&made.stdout),
            String::from_utf8_lossy(&made.stderr)
        );
        let elf = sketch.join("build-mega-atmega2560/sonarmap_robot_.elf");
        assert!(elf.exists(), "no {}", elf.display());
        elf
    })
    .clone()
}

/// Builds `firmware/sim/<name>.c` against libsimavr (and `libs`) once per test binary.
pub fn harness(name: &str, libs: &[&str]) -> PathBuf {
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !built.iter().any(|b| b == name) {
        let cc = Command::new("gcc")
            .args(["-O2", "-Wall", "-Wextra", "-I/usr/include/simavr", "-o"])
            .arg(&out)
            .arg(root().join(format!("firmware/sim/{name}.c")))
            .arg("-lsimavr")
            .args(libs)
            .output()
            .expect("gcc runs");
        assert!(
            cc.status.success(),
            "harness {name} failed to build:\n{}",
            String::from_utf8_lossy(&cc.stderr)
        );
        built.push(name.to_owned());
    }
    out
}

/// The signed PWM duty (-255..255) of each wheel from a time (us of simulated time) on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MotorSample {
    pub us: u64,
    pub left: i32,
    pub right: i32,
}

/// What the firmware did during a scripted session.
#[derive(Debug)]
pub struct Session {
    /// Every byte it wrote to UART0.
    pub capture: Vec<u8>,
    /// Its motor driver inputs, at the start and at every change.
    pub motors: Vec<MotorSample>,
}

/// Plays `script` (`firmware/sim/uart_session.c`'s format, one entry a line) against the firmware
/// for `duration_ms` of simulated time. `name` names the files (one per test).
pub fn session(name: &str, script: &str, duration_ms: u64) -> Session {
    let harness = harness("uart_session", &[]);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let script_path = dir.join(format!("{name}.script"));
    let capture_path = dir.join(format!("{name}.capture"));
    let motors_path = dir.join(format!("{name}.motors"));
    std::fs::write(&script_path, script).expect("writing the script");
    let out = Command::new(harness)
        .arg(elf())
        .arg(&script_path)
        .arg(duration_ms.to_string())
        .arg(&capture_path)
        .arg(&motors_path)
        .output()
        .expect("uart_session runs");
    assert!(
        out.status.success(),
        "uart_session failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let capture = std::fs::read(&capture_path).expect("the capture");
    let motors = std::fs::read_to_string(&motors_path)
        .expect("the motor trace")
        .lines()
        .map(|l| {
            let f: Vec<i64> = l
                .split(' ')
                .map(|x| {
                    x.parse()
                        .unwrap_or_else(|_| panic!("motor trace line {l:?}"))
                })
                .collect();
            assert_eq!(f.len(), 3, "motor trace line {l:?}");
            MotorSample {
                us: f[0] as u64,
                left: f[1] as i32,
                right: f[2] as i32,
            }
        })
        .collect();
    Session { capture, motors }
}

/// The sketch's `#define NAME value` as a number.
pub fn sketch_define(name: &str) -> f64 {
    const SKETCH: &str = include_str!("../../../firmware/sonarmap_robot/sonarmap_robot.ino");
    SKETCH
        .lines()
        .find_map(|l| {
            let rest = l.strip_prefix("#define ")?.strip_prefix(name)?;
            let value = rest.split_whitespace().next()?;
            value.trim_end_matches(['f', 'U', 'L']).parse().ok()
        })
        .unwrap_or_else(|| panic!("the sketch defines no number {name}"))
}
