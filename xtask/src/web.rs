//! The browser app: build it (`cargo xtask build-web`, also run by `serve`) and test it in a real
//! headless Chromium (`web::test`, run by `cargo xtask test`).
//!
//! Build: `sonarmap-wasm` for wasm32 with the `wasm-release` profile, `wasm-bindgen --target web`
//! into `www/pkg/` (ignored by git), the bundled `worlds/*.json` copied to `www/pkg/worlds/` with an
//! `index.json`. The wasm-bindgen CLI must be the exact version the crate pins
//! (`wasm/Cargo.toml`); it is installed with `cargo install` only when the one on the PATH differs.
//! A static copy of `www/` is then all a host needs (`docs/hosting.md`).
//!
//! `wasm-opt` (npm `binaryen`, installed with `npm ci` when missing) then optimises the module.
//!
//! Test, on a fresh Debian machine as root ([`setup`], [`build_and_test_wasm`], [`browser_tests`]):
//! Chromium and its driver from apt when missing, `npm ci` (playwright-core and binaryen, never a
//! browser download), clippy for wasm32, the site, the module's size against [`MAX_WASM_BYTES`]
//! (deterministic), the `wasm-bindgen-test` tests of the bindings in headless Chromium, and
//! `node --test tests/` against a static server on a free port with a native CLI as the
//! reference. Every wasm32 build goes to `target/web/`.
//!
//! Bench (`cargo xtask bench-web`, never run by `test`: timings on a loaded machine are not a
//! pass/fail for CI): the size check, then `bench/web.mjs` (first render, browser / native speed),
//! failing when a target is missed.

use crate::http;
use crate::util::{self, output, root, Result};
use std::path::{Path, PathBuf};

const WASM_TARGET: &str = "wasm32-unknown-unknown";
const PROFILE: &str = "wasm-release";
const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
/// The most the shipped `www/pkg/sonarmap_wasm_bg.wasm` may weigh: 1.2 MiB.
const MAX_WASM_BYTES: u64 = 1_258_291;

/// The cargo target directory (honours `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) if !d.is_empty() => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                root().join(d)
            }
        }
        _ => root().join("target"),
    }
}

/// Where every wasm32 build goes (`target/web`): a directory of its own, so `cargo xtask test`
/// builds the site beside the native tests without waiting for their build lock, and `serve`,
/// `build-web` and `test` reuse each other's builds.
fn web_target_dir() -> PathBuf {
    target_dir().join("web")
}

/// The exact wasm-bindgen version pinned in `wasm/Cargo.toml` (`wasm-bindgen = "=X.Y.Z"`).
fn pinned_wasm_bindgen() -> Result<String> {
    let path = root().join("wasm").join("Cargo.toml");
    let text =
        std::fs::read_to_string(&path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    text.lines()
        .map(str::trim)
        .find_map(|l| {
            let rest = l.strip_prefix("wasm-bindgen")?.trim_start();
            let rest = rest.strip_prefix('=')?.trim();
            let v = rest.trim_matches('"').strip_prefix('=')?;
            Some(v.to_string())
        })
        .ok_or_else(|| {
            format!(
                "{}: expected a line `wasm-bindgen = \"=X.Y.Z\"`",
                path.display()
            )
        })
}

/// Install the wasm-bindgen CLI matching the crate when the one on the PATH differs.
pub fn ensure_wasm_bindgen() -> Result<()> {
    let want = pinned_wasm_bindgen()?;
    let have = output("wasm-bindgen", &["--version"]).unwrap_or_default();
    if have.split_whitespace().nth(1) == Some(want.as_str()) {
        return Ok(());
    }
    eprintln!("xtask: wasm-bindgen {want} is needed (found {have:?}); installing it");
    // No --locked: its lock file asks for crate versions the registry here lacks (DESIGN.md).
    // Built without LTO, in many codegen units at opt-level 1: it compiles in about half the
    // time, and processing our modules stays a matter of seconds.
    util::run_env(
        "cargo",
        &["install", "wasm-bindgen-cli", "--version", &want],
        &[
            ("CARGO_PROFILE_RELEASE_LTO", "false"),
            ("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "16"),
            ("CARGO_PROFILE_RELEASE_OPT_LEVEL", "1"),
        ],
    )
}

/// Build the site into `www/pkg/`: the wasm module, its JS glue and the bundled worlds.
pub fn build() -> Result<()> {
    util::ensure_wasm_target()?;
    ensure_wasm_bindgen()?;
    let root = root();
    let dir = web_target_dir().to_string_lossy().to_string();
    let remap = remap_registry_paths();
    util::run(
        "cargo",
        &[
            "build",
            "--profile",
            PROFILE,
            "-p",
            "sonarmap-wasm",
            "--target",
            WASM_TARGET,
            "--target-dir",
            &dir,
            "--config",
            &remap,
        ],
    )?;
    let wasm = web_target_dir()
        .join(WASM_TARGET)
        .join(PROFILE)
        .join("sonarmap_wasm.wasm");
    let pkg = root.join("www").join("pkg");
    std::fs::create_dir_all(&pkg).map_err(|e| format!("creating {}: {e}", pkg.display()))?;
    let pkg_s = pkg.to_string_lossy().to_string();
    let wasm_s = wasm.to_string_lossy().to_string();
    util::run(
        "wasm-bindgen",
        &["--target", "web", "--out-dir", &pkg_s, &wasm_s],
    )?;
    let bg = pkg.join("sonarmap_wasm_bg.wasm");
    optimize(&bg)?;
    copy_worlds(&root, &pkg)?;
    let size = std::fs::metadata(&bg).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "xtask: site built in {} (sonarmap_wasm_bg.wasm: {:.2} MB)",
        root.join("www").display(),
        size as f64 / 1e6
    );
    Ok(())
}

/// A `--config` value that adds, to the wasm32 rustflags of `.cargo/config.toml` (cargo joins
/// arrays), a `--remap-path-prefix` that drops `$CARGO_HOME/registry/src/<registry>/` from the
/// source paths of dependencies. Those paths are in the module as panic locations (about 100 of
/// them, 59 bytes of prefix each on crates.io): without them the module is about 6 KB smaller
/// and the same bytes wherever the cargo home is.
fn remap_registry_paths() -> String {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")))
        .unwrap_or_default();
    let mut flags: Vec<String> = std::fs::read_dir(home.join("registry").join("src"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| format!("\"--remap-path-prefix={}/=\"", e.path().display()))
        .collect();
    flags.sort();
    format!("target.{WASM_TARGET}.rustflags=[{}]", flags.join(", "))
}

/// `wasm-opt` of the npm `binaryen` package (`npm ci` installs it). Debian's binaryen is never
/// used (its output is rejected by Chromium with this wasm-bindgen).
fn wasm_opt() -> PathBuf {
    root()
        .join("node_modules")
        .join("binaryen")
        .join("bin")
        .join("wasm-opt")
}

/// Optimise the module in place with `wasm-opt`, installed by [`ensure_npm_packages`] when
/// missing, so the shipped size does not depend on what happens to be installed.
fn optimize(wasm: &Path) -> Result<()> {
    ensure_npm_packages(false)?;
    let w = wasm.to_string_lossy().to_string();
    util::run(
        &wasm_opt().to_string_lossy(),
        &[
            // -Oz, then binaryen's whole-program flow analysis and -Oz again, repeated while the
            // module shrinks (about 2 KB less than one -Oz).
            "-Oz",
            "--gufa-optimizing",
            "-Oz",
            "--converge",
            // Rust never relies on a load, store or division trapping: it checks first.
            "--ignore-implicit-traps",
            // Rust puts its 1 MiB stack first, growing down to address 0, and data above it:
            // the lowest 1 KiB is reached only by a stack about to overflow (saves ~8 KB).
            "--low-memory-unused",
            "--strip-producers",
            "--strip-target-features",
            "--enable-bulk-memory",
            "--enable-nontrapping-float-to-int",
            "--enable-sign-ext",
            "--enable-mutable-globals",
            "--enable-reference-types",
            "--enable-multivalue",
            "--enable-simd",
            &w,
            "-o",
            &w,
        ],
    )
}

/// Copy the bundled worlds into the served tree with an `index.json` listing them, so a static
/// host has them.
pub fn copy_worlds(root: &Path, pkg: &Path) -> Result<()> {
    let dst = pkg.join("worlds");
    std::fs::create_dir_all(&dst).map_err(|e| e.to_string())?;
    let mut names = Vec::new();
    for entry in std::fs::read_dir(root.join("worlds")).map_err(|e| e.to_string())? {
        let path = entry.map_err(|e| e.to_string())?.path();
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            if let Some(name) = path.file_name() {
                std::fs::copy(&path, dst.join(name)).map_err(|e| e.to_string())?;
                names.push(name.to_string_lossy().to_string());
            }
        }
    }
    names.sort();
    let index = format!(
        "[{}]",
        names
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(",")
    );
    std::fs::write(dst.join("index.json"), index).map_err(|e| e.to_string())
}

/// Chromium and its WebDriver (and Node.js for the tests) from Debian when missing (root on a
/// fresh machine).
fn ensure_browser_tools() -> Result<()> {
    let mut missing: Vec<&str> = Vec::new();
    if !Path::new(CHROMIUM).is_file() || !Path::new(CHROMEDRIVER).is_file() {
        missing.extend(["chromium", "chromium-driver"]);
    }
    if output("node", &["--version"]).is_none() || output("npm", &["--version"]).is_none() {
        missing.extend(["nodejs", "npm"]);
    }
    if missing.is_empty() {
        return Ok(());
    }
    util::run("apt-get", &["update"])?;
    let mut args = vec!["install", "-y"];
    args.extend(missing);
    util::run("apt-get", &args)
}

/// The npm packages of `package.json` (playwright-core, binaryen's `wasm-opt`, never a browser
/// download): `npm ci` always when `always`, else only when `wasm-opt` is missing.
fn ensure_npm_packages(always: bool) -> Result<()> {
    if !always && wasm_opt().is_file() {
        return Ok(());
    }
    if output("npm", &["--version"]).is_none() {
        util::run("apt-get", &["update"])?;
        util::run("apt-get", &["install", "-y", "nodejs", "npm"])?;
    }
    util::run_in(
        &root(),
        "npm",
        &["ci", "--no-audit", "--no-fund"],
        &[("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")],
    )
}

/// A free TCP port on 127.0.0.1.
fn free_port() -> Result<u16> {
    let l = std::net::TcpListener::bind(("127.0.0.1", 0)).map_err(|e| e.to_string())?;
    l.local_addr().map(|a| a.port()).map_err(|e| e.to_string())
}

/// What the browser steps share: the built site served on a free port and a native CLI (the
/// reference numbers).
struct Site {
    url: String,
    cli: PathBuf,
}

/// A static server over the built `www/` on a free port (it lives as long as the xtask), with
/// `cli` as the native reference.
fn serve_site(cli: PathBuf) -> Result<Site> {
    let port = free_port()?;
    let www = root().join("www");
    std::thread::spawn(move || {
        if let Err(e) = http::serve_dir(&www, port) {
            eprintln!("xtask: static server: {e}");
        }
    });
    Ok(Site {
        url: format!("http://127.0.0.1:{port}/"),
        cli,
    })
}

/// The built module's size against [`MAX_WASM_BYTES`] (the same bytes for the same tool chain,
/// so a pass/fail check).
fn check_wasm_size() -> Result<()> {
    let wasm = root().join("www").join("pkg").join("sonarmap_wasm_bg.wasm");
    let bytes = std::fs::metadata(&wasm)
        .map_err(|e| format!("{}: {e}", wasm.display()))?
        .len();
    eprintln!(
        "xtask: {}: {bytes} bytes (at most {MAX_WASM_BYTES})",
        wasm.display()
    );
    if bytes > MAX_WASM_BYTES {
        return Err(format!(
            "{}: {bytes} bytes, {} over the limit of {MAX_WASM_BYTES} (1.2 MiB)",
            wasm.display(),
            bytes - MAX_WASM_BYTES
        ));
    }
    Ok(())
}

/// `cargo xtask bench-web`: the module's size, then the browser's speed against native and its
/// first render, checked against their targets by `bench/web.mjs` (which fails when one is
/// missed). Both run; the command fails when either does.
pub fn bench() -> Result<()> {
    setup()?;
    build()?;
    // Speed is compared with the release CLI, the one users run.
    util::run("cargo", &["build", "--release", "-p", "sonarmap-cli"])?;
    let site = serve_site(target_dir().join("release").join("sonarmap"))?;
    let size = check_wasm_size();
    let speed = run_bench(&site);
    match (size, speed) {
        (Ok(()), Ok(())) => Ok(()),
        (Err(e), Ok(())) | (Ok(()), Err(e)) => Err(e),
        (Err(a), Err(b)) => Err(format!("{a}; {b}")),
    }
}

fn run_bench(site: &Site) -> Result<()> {
    util::run_in(
        &root(),
        "node",
        &["bench/web.mjs"],
        &[
            ("SONARMAP_URL", &site.url),
            ("SONARMAP_CLI", &site.cli.to_string_lossy()),
            ("CHROMIUM", CHROMIUM),
        ],
    )
}

/// What the browser steps need installed: Chromium, its driver, Node and the npm packages.
pub fn setup() -> Result<()> {
    ensure_browser_tools()?;
    ensure_npm_packages(true)
}

/// The browser build and its checks that need no native CLI, as `cargo xtask test` runs them
/// beside the native tests: the wasm-bindgen CLI, clippy for wasm32 (`-D warnings`; clippy also
/// lints the workspace crates it builds, so this covers `sonarmap-core` for wasm32), the site,
/// its size against [`MAX_WASM_BYTES`], and the `wasm-bindgen-test` tests of the bindings in
/// headless Chromium.
pub fn build_and_test_wasm() -> Result<()> {
    ensure_wasm_bindgen()?;
    let dir = web_target_dir().to_string_lossy().to_string();
    util::run(
        "cargo",
        &[
            "clippy",
            "-p",
            "sonarmap-wasm",
            "--all-targets",
            "--target",
            WASM_TARGET,
            "--target-dir",
            &dir,
            "--",
            "-D",
            "warnings",
        ],
    )?;
    build()?;
    check_wasm_size()?;
    // wasm-bindgen-test in headless Chromium (wasm/webdriver.json adds --no-sandbox for root).
    util::run_in(
        &root().join("wasm"),
        "cargo",
        &[
            "test",
            "-p",
            "sonarmap-wasm",
            "--target",
            WASM_TARGET,
            "--target-dir",
            &dir,
        ],
        &[
            (
                "CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER",
                "wasm-bindgen-test-runner",
            ),
            ("CHROMEDRIVER", CHROMEDRIVER),
            ("WASM_BINDGEN_TEST_TIMEOUT", "300"),
        ],
    )
}

/// The end-to-end tests of the built site (`node --test tests/`) with `cli` as the native
/// reference (any build of the CLI gives the same numbers; `test` passes the one its native
/// tests built).
pub fn browser_tests(cli: PathBuf) -> Result<()> {
    let site = serve_site(cli)?;
    let shots = target_dir().join("screenshots");
    util::run_in(
        &root(),
        "node",
        &["--test", "--test-concurrency=1", "tests/"],
        &[
            ("SONARMAP_URL", &site.url),
            ("SONARMAP_CLI", &site.cli.to_string_lossy()),
            ("SONARMAP_SCREENSHOTS", &shots.to_string_lossy()),
            ("CHROMIUM", CHROMIUM),
        ],
    )
}
