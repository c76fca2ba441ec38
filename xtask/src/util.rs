//! Small helpers: the workspace root, running commands with a visible banner and a timing, the
//! wasm32 target.
//!
//! Every command run through [`run_in`] is timed and recorded, so a task can print the table of
//! its steps at the end ([`print_steps`]). A thread can send the output of its commands to a log
//! file ([`log_to`]): `cargo xtask test` runs the browser build beside the native tests that way,
//! with only its banners (tagged) on the terminal.

use std::cell::RefCell;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::Instant;

/// Every command run so far: its tag and command line, and its seconds.
static STEPS: Mutex<Vec<(String, f64)>> = Mutex::new(Vec::new());

thread_local! {
    /// Where this thread's commands write (a log file) and the tag of their banners.
    static LOG: RefCell<Option<(PathBuf, String)>> = const { RefCell::new(None) };
}

/// From now on the commands this thread runs append their output to `path` (created empty now),
/// and their banners and timings on the terminal start with `[tag]`.
pub fn log_to(path: &Path, tag: &str) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    }
    File::create(path).map_err(|e| format!("creating {}: {e}", path.display()))?;
    LOG.with(|l| *l.borrow_mut() = Some((path.to_path_buf(), tag.to_string())));
    Ok(())
}

/// The last `lines` lines of a log file (for a failure's message).
pub fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// Prints the table of every command run, with its time, and the total wall time since `start`.
pub fn print_steps(start: Instant) {
    let steps = STEPS.lock().map(|s| s.clone()).unwrap_or_default();
    eprintln!("\n| step | time |\n|---|---|");
    for (name, secs) in &steps {
        eprintln!("| `{name}` | {secs:.0} s |");
    }
    eprintln!(
        "| **total (wall; [web] steps run beside the others)** | {:.0} s |",
        start.elapsed().as_secs_f64()
    );
}

pub type Result<T> = std::result::Result<T, String>;

/// The workspace root (the parent of `xtask/`).
pub fn root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().map(PathBuf::from).unwrap_or(here)
}

/// Run a command in the workspace root, printing it first; fail with its exit status.
pub fn run(program: &str, args: &[&str]) -> Result<()> {
    run_in(&root(), program, args, &[])
}

/// Run a command with extra environment variables.
pub fn run_env(program: &str, args: &[&str], env: &[(&str, &str)]) -> Result<()> {
    run_in(&root(), program, args, env)
}

pub fn run_in(
    dir: &std::path::Path,
    program: &str,
    args: &[&str],
    env: &[(&str, &str)],
) -> Result<()> {
    let line = format!("{program} {}", args.join(" "));
    let log = LOG.with(|l| l.borrow().clone());
    let tag = log
        .as_ref()
        .map(|(_, t)| format!("[{t}] "))
        .unwrap_or_default();
    eprintln!("\n==> {tag}{line}");
    let start = Instant::now();
    let mut cmd = Command::new(program);
    cmd.args(args).current_dir(dir);
    for (k, v) in env {
        cmd.env(k, v);
    }
    if let Some((path, _)) = &log {
        let open = || {
            std::fs::OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(|e| format!("opening {}: {e}", path.display()))
        };
        cmd.stdin(Stdio::null()).stdout(open()?).stderr(open()?);
    }
    let status = cmd
        .status()
        .map_err(|e| format!("could not start {program}: {e}"))?;
    let secs = start.elapsed().as_secs_f64();
    eprintln!("    {tag}({secs:.1} s: {line})");
    if let Ok(mut steps) = STEPS.lock() {
        let name = if line.chars().count() > 90 {
            format!("{}…", line.chars().take(90).collect::<String>())
        } else {
            line.clone()
        };
        steps.push((format!("{tag}{name}"), secs));
    }
    if status.success() {
        Ok(())
    } else {
        let more = log
            .map(|(p, _)| format!("; its output is in {}", p.display()))
            .unwrap_or_default();
        Err(format!("`{line}` failed ({status}){more}"))
    }
}

/// The trimmed stdout of a command, if it runs and succeeds.
pub fn output(program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Install the wasm32 rustup target when it is missing.
pub fn ensure_wasm_target() -> Result<()> {
    let installed = output("rustup", &["target", "list", "--installed"]).unwrap_or_default();
    if !installed
        .lines()
        .any(|l| l.trim() == "wasm32-unknown-unknown")
    {
        run("rustup", &["target", "add", "wasm32-unknown-unknown"])?;
    }
    Ok(())
}
