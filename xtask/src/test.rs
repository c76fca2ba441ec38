//! `cargo xtask test`: everything CI runs, from a fresh Debian machine.
//!
//! 1. set-up: the wasm32 rustup target, the firmware tool chain, Chromium, Node and the npm
//!    packages (each installed when missing);
//! 2. `cargo fmt --check`;
//! 3. two chains side by side, each a build of its own (`target/` and `target/web/`):
//!    - native: clippy `-D warnings` on the workspace (all targets); the reference firmware built
//!      with Debian's Arduino tool chain and run in simavr (`firmware/check.sh`, which captures
//!      its handshake and a scripted session); every native test (`cargo test --workspace`;
//!      dependencies are optimised in dev builds) with `SONARMAP_FIRMWARE_REQUIRED=1` and the two
//!      captures, so the tests that run the firmware (`core/tests/firmware.rs`,
//!      `cli/tests/robot_firmware.rs`, the captures in `core/tests/protocol.rs`) fail instead of
//!      skipping;
//!    - web (`web.rs`, output in `target/web/xtask-web.log`): the pinned wasm-bindgen CLI, clippy
//!      for wasm32 (which lints `sonarmap-core` as built for the page too), the site, the
//!      module's size (at most 1.2 MiB), wasm-bindgen-test in headless Chromium;
//! 4. the browser end-to-end tests (`tests/*.mjs`) with the CLI the native tests built as the
//!    reference.
//!
//! Every step's time is printed as it ends, and the table of all of them at the end. The speed
//! targets are `cargo xtask bench-web`, not run here.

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

/// Where `firmware/check.sh` wrote the firmware's UART0 capture and its scripted session.
struct Captures {
    uart: String,
    session: String,
}

/// Build the reference firmware with Debian's Arduino tool chain (installed when missing), run it
/// in simavr, and capture its handshake and a scripted session, which the protocol tests then
/// check with the core codec.
///
/// The captures of an earlier run are removed first and must exist afterwards, and the tests get
/// both capture variables, with which they fail rather than skip: the firmware checks pass only if
/// the firmware really ran now.
fn firmware() -> Result<Captures> {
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
    let abs = |p: &str| util::root().join(p).to_string_lossy().to_string();
    Ok(Captures {
        uart: abs(&uart),
        session: abs(&session),
    })
}

pub fn run(args: &[String]) -> Result<()> {
    let _quick = args.iter().any(|a| a == "--quick");
    let start = std::time::Instant::now();
    util::ensure_wasm_target()?;
    ensure_firmware_tools()?;
    web::setup()?;
    util::run("cargo", &["fmt", "--all", "--", "--check"])?;

    // The browser build and its own checks run beside the native ones, in a target directory of
    // their own (`target/web`), their output in a log file. On 2 cores this overlaps the long
    // single-threaded stretches of each (linking, the one-unit LTO of the .wasm, test runs).
    let web_log = web::target_dir().join("web").join("xtask-web.log");
    let web_log2 = web_log.clone();
    let web = std::thread::spawn(move || -> Result<()> {
        util::log_to(&web_log2, "web")?;
        web::build_and_test_wasm()
    });

    let native = (|| -> Result<()> {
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
        // The firmware's captures first, so the one `cargo test --workspace` build runs the
        // protocol tests against them too.
        let captures = firmware()?;
        util::run_env(
            "cargo",
            &["test", "--workspace"],
            &[
                ("SONARMAP_FIRMWARE_REQUIRED", "1"),
                ("SONARMAP_FIRMWARE_UART", captures.uart.as_str()),
                ("SONARMAP_FIRMWARE_SESSION", captures.session.as_str()),
            ],
        )
    })();
    let web = web
        .join()
        .unwrap_or_else(|_| Err("the browser build thread panicked".into()))
        .map_err(|e| {
            format!(
                "{e}\n--- last lines of {} ---\n{}",
                web_log.display(),
                util::tail(&web_log, 40)
            )
        });
    native?;
    web?;
    // The CLI that `cargo test --workspace` just built is the browser tests' native reference
    // (any profile gives the same numbers), so no second build of it.
    web::browser_tests(web::target_dir().join("debug").join("sonarmap"))?;
    util::print_steps(start);
    eprintln!("\nxtask test: all checks passed");
    Ok(())
}
