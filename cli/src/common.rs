//! Shared CLI plumbing: reading inputs with good errors, atomic writes, progress on stderr.

use anyhow::{Context, Result};
use sonarmap_core::dataset::Dataset;
use sonarmap_core::par::{with_threads, Threads};
use sonarmap_core::world::World;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::Instant;

/// Read a text file, naming it in the error.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Read and check a world file.
pub fn load_world(path: &Path) -> Result<World> {
    let text = read_text(path)?;
    World::from_json(&text).with_context(|| format!("{}", path.display()))
}

/// Read a dataset CSV.
pub fn load_dataset(path: &Path) -> Result<Dataset> {
    let text = read_text(path)?;
    Dataset::from_csv(&text).with_context(|| format!("{}", path.display()))
}

/// Write bytes atomically: a temporary file beside the target, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// A progress bar on stderr, redrawn at most ~10 times a second (only on a terminal, unless
/// forced), finished with a newline.
pub struct Progress {
    label: &'static str,
    start: Instant,
    last_draw: Option<Instant>,
    enabled: bool,
}

impl Progress {
    pub fn new(label: &'static str) -> Progress {
        Progress {
            label,
            start: Instant::now(),
            last_draw: None,
            enabled: std::io::stderr().is_terminal()
                || std::env::var_os("SONARMAP_PROGRESS").is_some(),
        }
    }

    pub fn update(&mut self, done: u64, total: u64) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        let due = self
            .last_draw
            .map(|t| now.duration_since(t).as_millis() >= 100)
            .unwrap_or(true);
        if !due && done < total {
            return;
        }
        self.last_draw = Some(now);
        let frac = if total == 0 {
            1.0
        } else {
            done as f64 / total as f64
        };
        let width = 30;
        let filled = (frac * width as f64).round() as usize;
        let bar: String = "#".repeat(filled) + &".".repeat(width - filled.min(width));
        let mut err = std::io::stderr();
        let _ = write!(
            err,
            "\r{} [{bar}] {done}/{total} ({:.1} s)",
            self.label,
            self.start.elapsed().as_secs_f64()
        );
        if done >= total {
            let _ = writeln!(err);
        }
        let _ = err.flush();
    }
}

/// `--threads`: how many threads a command's independent tasks run on.
#[derive(clap::Args, Debug, Clone)]
pub struct ThreadsArgs {
    /// Threads for the independent runs (0 = every core, at most 256). The results are the same
    /// on any number.
    #[arg(long, default_value_t = Threads::default().requested())]
    pub threads: u32,
}

impl ThreadsArgs {
    /// The checked count.
    pub fn threads(&self) -> Result<Threads> {
        Threads::new(self.threads).context("--threads")
    }

    /// Runs `f` with its independent tasks on `--threads` threads.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> Result<R> + Send) -> Result<R> {
        with_threads(self.threads()?, f).context("--threads")?
    }
}
