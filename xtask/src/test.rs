//! `cargo xtask test`: everything CI runs, from a fresh Debian machine.
//!
//! 1. set-up: the wasm32 rustup target (installed when missing);
//! 2. `cargo fmt --check`;
//! 3. clippy `-D warnings` on the workspace (all targets) and on the wasm32 crates;
//! 4. every native test (`cargo test --workspace`; dependencies are optimised in dev builds);
//! 5. `cargo check -p sonarmap-core --target wasm32-unknown-unknown`;
//! 6. the reference firmware: built with Debian's Arduino tool chain, run in simavr, its
//!    handshake and a scripted session checked with the core codec (`firmware/check.sh`);
//! 7. the browser app (`web.rs`): build, browser tests, wasm-bindgen-test.

use crate::util::{self, output, Result};

pub fn ensure_wasm_target() -> Result<()> {
    let installed = output("rustup", &["target", "list", "--installed"]).unwrap_or_default();
    if !installed
        .lines()
        .any(|l| l.trim() == "wasm32-unknown-unknown")
    {
        util::run("rustup", &["target", "add", "wasm32-unknown-unknown"])?;
    }
    Ok(())
}

/// Build the reference firmware with Debian's Arduino tool chain (installed when missing), run it
/// in simavr, and check its handshake and a scripted session with the core codec.
fn firmware() -> Result<()> {
    util::run("bash", &["firmware/check.sh"])?;
    let build = "firmware/sonarmap_robot/build-mega-atmega2560";
    let uart = format!("{build}/uart0.txt");
    let session = format!("{build}/session.txt");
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
    ensure_wasm_target()?;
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
    util::run("cargo", &["test", "--workspace"])?;
    firmware()?;
    crate::web::test()?;
    eprintln!("\nxtask test: all checks passed");
    Ok(())
}
