//! `sonarmap robot` against the reference firmware end to end: the firmware (built with
//! arduino-mk) runs in simavr with its UART on a pseudo-terminal (`firmware/sim/uart_pty.c`,
//! paced to real time), and the CLI opens that terminal as a serial port: the handshake (the
//! firmware does not reboot when the port opens, so the host asks with INFO), a scan, and an
//! explore run of the simulator's behaviour on the firmware written as a dataset. In simavr no
//! echo ever comes back, so every reading is the maximum range.
//!
//! Needs `make`, `avr-gcc`, Debian's `arduino-mk` and `arduino-core-avr`, `simavr` with
//! `libsimavr-dev`, and `gcc` (`firmware/check.sh` installs them); without them it prints a
//! `SKIPPED:` line and what is missing, and checks nothing (in a firmware run, with
//! `SONARMAP_FIRMWARE_REQUIRED`, `SONARMAP_FIRMWARE_UART` or `SONARMAP_FIRMWARE_SESSION` set, it
//! fails instead; see `core/tests/common/firmware.rs`).

#[path = "../../core/tests/common/firmware.rs"]
mod firmware;

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Output, Stdio};

/// The firmware running in simavr behind a pseudo-terminal; stops when dropped.
struct Firmware {
    child: Child,
    /// Held open: the harness stops when it closes.
    _stdin: ChildStdin,
    port: String,
}

impl Firmware {
    fn start(elf: &Path, harness: &Path) -> Firmware {
        let mut child = Command::new(harness)
            .arg(elf)
            .arg("300")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("the harness starts");
        let stdin = child.stdin.take().expect("stdin");
        let mut line = String::new();
        BufReader::new(child.stdout.take().expect("stdout"))
            .read_line(&mut line)
            .expect("the terminal's path");
        let port = line.trim().to_string();
        assert!(port.starts_with("/dev/"), "harness said {line:?}");
        Firmware {
            child,
            _stdin: stdin,
            port,
        }
    }

    fn robot(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_sonarmap"))
            .args(["robot", "--port", &self.port])
            .args(args)
            .output()
            .expect("sonarmap runs")
    }
}

impl Drop for Firmware {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn the_cli_drives_the_reference_firmware_in_simavr() {
    if !firmware::available("the_cli_drives_the_reference_firmware_in_simavr") {
        return;
    }
    let elf = firmware::elf();
    let harness = firmware::harness("uart_pty", &["-lutil"]);
    let fw = Firmware::start(&elf, &harness);

    let hello = json_of(&fw.robot(&["hello"]));
    assert_eq!(hello["name"], "sonarmap-mega");
    assert_eq!(hello["firmware"], "sonarmap-fw-0.1.0");
    assert_eq!(hello["sonars"], 12);
    assert_eq!(
        hello["version"], 2,
        "asked with VERSION, the firmware speaks version 2"
    );
    assert_eq!(hello["bearings_deg"][7], -150.0);

    // A second program on the same port: no boot HELLO this time, INFO brings it.
    let scan = json_of(&fw.robot(&["scan"]));
    assert_eq!(scan["bearings_deg"][7], 210.0);
    let ranges = scan["ranges_cm"].as_array().expect("ranges");
    assert_eq!(ranges.len(), 12);
    assert!(ranges.iter().all(|r| r == 250.0), "{scan}");

    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("firmware-robot.csv");
    let _ = std::fs::remove_file(&out);
    let path = out.to_str().expect("utf-8 path");
    let explored = json_of(&fw.robot(&[
        "explore",
        "--sequences",
        "2",
        "--steps",
        "3",
        "--seed",
        "5",
        "--out",
        path,
    ]));
    assert_eq!(explored["sequences"], 2);
    assert_eq!(explored["commands_timed_out"], 0);
    assert_eq!(explored["lines_dropped"], 0);
    assert_eq!(explored["motions_cut_short"], 0);
    assert_eq!(
        explored["source"],
        "robot sonarmap-mega firmware sonarmap-fw-0.1.0"
    );
    let csv = std::fs::read_to_string(&out).expect("the dataset");
    let rows: Vec<&str> = csv.lines().filter(|l| l.starts_with("0,")).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    for row in rows {
        let fields: Vec<&str> = row.split(',').collect();
        // episode, action, avoid, x, y, heading, region, then 3 snapshots × 12 readings.
        assert_eq!(fields.len(), 7 + 36, "{row}");
        assert_eq!(
            fields[2], "0",
            "nothing to avoid in an empty simulation: {row}"
        );
        assert!(fields[7..].iter().all(|r| *r == "250"), "{row}");
    }
}
