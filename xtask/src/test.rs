//! `cargo xtask test`: everything CI runs, from a fresh Debian machine.
//!
//! 1. set-up: the wasm32 rustup target and the firmware tool chain from Debian (installed when
//!    missing);
//! 2. `cargo fmt --check`;
//! 3. clippy `-D warnings` on the workspace (all targets) and on the wasm32 crates;
//! 4. every native test (`cargo test --workspace`; dependencies are optimised in dev builds), with
//!    `SONARMAP_FIRMWARE_REQUIRED=1`, so the tests that run the firmware in simavr
//!    (`core/tests/firmware.rs`, `cli/tests/robot_firmware.rs`) fail instead of skipping;
//! 5. `cargo check -p sonarmap-core --target wasm32-unknown-unknown`;
//! 6. the reference firmware: built with Debian's Arduino tool chain, run in simavr, its
//!    handshake and a scripted session checked with the core codec (`firmware/check.sh`);
//! 7. the browser app (`web.rs`): build, the module's size (at most 1.2 MiB), browser tests,
//!    wasm-bindgen-test. The speed targets are `cargo xtask bench-web`, not run here.

use crate::util::{self, Result};
use crate::web;

/// Debian packages that build the reference firmware (arduino-mk), run it (simavr) and build the
/// test harnesses of `firmware/sim/` (gcc over libsimavr).
const FIRMWARE_PACKAGES: [&str; 8] = [
    "make",
    "gcc",
    "arduino-mk",
    "gcc-avr",
    "avr-libc",
    "arduino-core-avr",
    "simavr",
    "libsimavr-dev",
];

/// Installs the firmware tool chain when a package is missing (as root on a fresh machine).
pub fn ensure_firmware_tools() -> Result<()> {
    let missing: Vec<&str> = FIRMWARE_PACKAGES
        .into_iter()
        .filter(|p| {
            !util::output("dpkg-query", &["-W", "-f=${Status}", p])
                .is_some_and(|s| s.contains("install ok installed"))
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let noninteractive = [("DEBIAN_FRONTEND", "noninteractive")];
    util::run_env("apt-get", &["update"], &noninteractive)?;
    let mut args = vec!["install", "-y"];
    args.extend(missing);
    util::run_env("apt-get", &args, &noninteractive)
}

/// Build the reference firmware with Debian's Arduino tool chain (installed when missing), run it
/// in simavr, and check its handshake and a scripted session with the core codec.
///
/// The captures of an earlier run are removed first and must exist afterwards, and the protocol
/// tests get both capture variables, with which they fail rather than skip: this step passes only
/// if the firmware really ran now.
fn firmware() -> Result<()> {
    let build = "firmware/sonarmap_robot/build-mega-atmega2560";
    let uart = format!("{build}/uart0.txt");
    let session = format!("{build}/session.txt");
    for capture in [&uart, &session] {
        let path = util::root().join(capture);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(format!("removing the old capture {}: {e}", path.display())),
        }
    }
    util::run("bash", &["firmware/check.sh"])?;
    for capture in [&uart, &session] {
        let path = util::root().join(capture);
        let len = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        if len == 0 {
            return Err(format!(
                "firmware/check.sh passed but wrote no {}: the firmware did not run",
                path.display()
            ));
        }
    }
    util::run_env(
        "cargo",
        &["test", "-p", "sonarmap-core", "--test", "protocol"],
        &[
            ("SONARMAP_FIRMWARE_UART", uart.as_str()),
            ("SONARMAP_FIRMWARE_SESSION", session.as_str()),
        ],
    )
}

pub fn run(args: &[String]) -> Result<()> {
    let _quick = args.iter().any(|a| a == "--quick");
    util::ensure_wasm_target()?;
    ensure_firmware_tools()?;
    util::run("cargo", &["fmt", "--all", "--", "--check"])?;
    util::run(
        "cargo",
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    util::run(
        "cargo",
        &[
            "clippy",
            "-p",
            "sonarmap-core",
            "--target",
            "wasm32-unknown-unknown",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    util::run(
        "cargo",
        &[
            "check",
            "-p",
            "sonarmap-core",
            "--target",
            "wasm32-unknown-unknown",
        ],
    )?;
    util::run_env(
        "cargo",
        &["test", "--workspace"],
        &[("SONARMAP_FIRMWARE_REQUIRED", "1")],
    )?;
    firmware()?;
    web::test()?;
    eprintln!("\nxtask test: all checks passed");
    Ok(())
}
