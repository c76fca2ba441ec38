//! `sonarmap bench`: median wall-clock seconds of the headline workloads, as one JSON object,
//! with the median thread-CPU seconds of the same runs under `cpu_seconds` (Linux; on a busy
//! machine wall time includes waiting for a core, CPU time does not).
//!
//! Workloads (seeded synthetic data, so every run measures the same thing):
//! - `pca_fit_1000000x48`: one-pass standardization + correlation matrix + eigendecomposition of
//!   1,000,000 sequences of 48 values (5 latent factors plus noise, sonar-like scale in cm);
//! - `isodata_pass_1000000x10x117`: one ISODATA assignment-and-update pass over 1,000,000 score
//!   vectors of 10 dimensions against 117 centres, cold (no previous assignment, like one Lloyd
//!   iteration); `isodata_pass_warm_...` the same pass with the previous assignments as hints;
//! - `explore_3000`, `learn_3000` and `paper_run_3000`: the paper-scale run on `corridors.json`
//!   (3000 sequences: explore, learn, and both; `--paper-only` runs just these).
//!
//! The repetitions of a workload are independent runs: they go to `--threads` threads (default
//! every core), each run timed on the thread that does it. With several at once they share the
//! memory bus and caches, so the figures of `docs/reproduce.md` are taken with `--threads 1`.
//!
//! `--write-data DIR` also writes the synthetic matrices as raw little-endian f64 files so
//! `bench/numpy_compare.py` can time numpy / scikit-learn on exactly the same data.

use crate::common::{write_atomic, ThreadsArgs};
use anyhow::{Context, Result};
use clap::Args;
use serde_json::{json, Map as JsonMap, Value};
use sonarmap_core::explore::{explore, ExploreParams, RobotConfig};
use sonarmap_core::learn::{
    assign_and_update, learn, ComponentSelection, LearnSettings, Normalize, PcaModel,
};
use sonarmap_core::par;
use sonarmap_core::rng::SimRng;
use sonarmap_core::world::World;
use std::path::PathBuf;
use std::time::Instant;

const CORRIDORS: &str = include_str!("../../worlds/corridors.json");

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Repetitions per workload (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Use 100,000 instead of 1,000,000 rows for the large workloads (a quick smoke run; the
    /// keys keep their names but carry a `_quick` suffix).
    #[arg(long)]
    pub quick: bool,
    /// Also write the synthetic inputs (raw little-endian f64) into this folder.
    #[arg(long)]
    pub write_data: Option<PathBuf>,
    /// Only the paper-scale workloads (`explore_3000`, `learn_3000`, `paper_run_3000`): the
    /// native reference of `cargo xtask bench-web`.
    #[arg(long, conflicts_with_all = ["quick", "write_data"])]
    pub paper_only: bool,
    #[command(flatten)]
    pub threads: ThreadsArgs,
}

/// n × 48 sonar-like rows: 5 latent factors mixed into 48 values, plus noise, around 120 cm.
pub fn synthetic_sequences(n: usize, p: usize, seed: u64) -> Vec<f64> {
    let mut rng = SimRng::seed_from_u64(seed);
    let factors = 5;
    let loadings: Vec<f64> = (0..factors * p).map(|_| rng.gaussian(0.0, 30.0)).collect();
    let mut out = Vec::with_capacity(n * p);
    let mut z = [0.0; 5];
    for _ in 0..n {
        for v in z.iter_mut() {
            *v = rng.normal();
        }
        for j in 0..p {
            let mut x = 120.0 + rng.gaussian(0.0, 10.0);
            for (f, zf) in z.iter().enumerate() {
                x += loadings[f * p + j] * zf;
            }
            out.push(x);
        }
    }
    out
}

/// n points in `dims` dimensions around `c` random centres, and those centres.
pub fn synthetic_scores(n: usize, dims: usize, c: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = SimRng::seed_from_u64(seed);
    let centres: Vec<f64> = (0..c * dims).map(|_| rng.gaussian(0.0, 3.0)).collect();
    let mut data = Vec::with_capacity(n * dims);
    for _ in 0..n {
        let k = rng.below(c as u64) as usize;
        for d in 0..dims {
            data.push(centres[k * dims + d] + rng.normal());
        }
    }
    (data, centres)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn raw_f64(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// CPU time of the calling thread (ns), from `/proc/thread-self/schedstat` (Linux only). On a
/// shared machine this is what the work cost, whatever else runs; wall time is what the issue's
/// figures are in, so both are reported.
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Median wall seconds and, where the OS tells, median thread-CPU seconds of `repeat` runs.
struct Timing {
    wall: f64,
    cpu: Option<f64>,
}

/// Times `repeat` runs of `run`, each on a state from `setup` (made before its clock starts).
/// The runs are independent tasks (`sonarmap_core::par`): each is timed, wall and thread CPU, on
/// the thread that does it.
fn time<S, T>(
    repeat: u32,
    setup: impl Fn() -> S + Sync + Send,
    run: impl Fn(&mut S) -> Result<T> + Sync + Send,
) -> Result<Timing> {
    let runs: Vec<u32> = (0..repeat.max(1)).collect();
    let timed = par::try_map(runs, |_| -> Result<(f64, Option<f64>)> {
        let mut state = setup();
        let c = thread_cpu_ns();
        let t = Instant::now();
        std::hint::black_box(run(&mut state)?);
        let wall = t.elapsed().as_secs_f64();
        let cpu = match (c, thread_cpu_ns()) {
            (Some(c0), Some(c1)) => Some(c1.saturating_sub(c0) as f64 * 1e-9),
            _ => None,
        };
        Ok((wall, cpu))
    })?;
    let cpu: Option<Vec<f64>> = timed.iter().map(|t| t.1).collect();
    Ok(Timing {
        wall: median(timed.iter().map(|t| t.0).collect()),
        cpu: cpu.map(median),
    })
}

/// Records a timing under `key`: wall seconds in the main object, CPU seconds in `cpu`.
fn record(
    out: &mut JsonMap<String, Value>,
    cpu: &mut JsonMap<String, Value>,
    key: &str,
    t: Timing,
) {
    out.insert(key.to_string(), json!(t.wall));
    if let Some(c) = t.cpu {
        cpu.insert(key.to_string(), json!(c));
    }
}

pub fn run(a: BenchArgs) -> Result<String> {
    let threads = a.threads.clone();
    threads.install(|| bench(a))
}

fn bench(a: BenchArgs) -> Result<String> {
    let mut out = JsonMap::new();
    let mut cpu = JsonMap::new();
    if !a.paper_only {
        large_workloads(&a, &mut out, &mut cpu)?;
    }
    paper_runs(a.repeat, &mut out, &mut cpu)?;
    if !cpu.is_empty() {
        out.insert("cpu_seconds".into(), Value::Object(cpu));
    }
    Ok(Value::Object(out).to_string())
}

/// PCA and ISODATA on the large synthetic data.
fn large_workloads(
    a: &BenchArgs,
    out: &mut JsonMap<String, Value>,
    cpu: &mut JsonMap<String, Value>,
) -> Result<()> {
    let n = if a.quick { 100_000 } else { 1_000_000 };
    let suffix = if a.quick { "_quick" } else { "" };

    eprintln!("bench: generating {n} x 48 sequences");
    let seqs = synthetic_sequences(n, 48, 1);
    let pca = time(
        a.repeat,
        || (),
        |_| {
            Ok(PcaModel::fit(
                &seqs,
                48,
                Normalize::Columns,
                ComponentSelection::Variance(0.8),
            )?)
        },
    )?;
    record(out, cpu, &format!("pca_fit_{n}x48{suffix}"), pca);

    eprintln!("bench: generating {n} x 10 scores, 117 centres");
    let (scores, centres) = synthetic_scores(n, 10, 117, 2);
    let pass = |(assignments, new_centres): &mut (Vec<u32>, Vec<f64>)| -> Result<_> {
        Ok(assign_and_update(
            &scores,
            10,
            &centres,
            assignments,
            new_centres,
        )?)
    };
    // Cold: no previous assignment to use as a hint (what one scikit-learn Lloyd iteration
    // does). Clearing the hint (n u32 stores) is inside the timed closure.
    let buffers = || (vec![0u32; n], vec![0.0; centres.len()]);
    let cold = time(a.repeat, buffers, |b| {
        b.0.fill(u32::MAX);
        pass(b)
    })?;
    record(out, cpu, &format!("isodata_pass_{n}x10x117{suffix}"), cold);
    // Warm: a cold pass's assignment as the hint, as in ISODATA's later iterations (the centres
    // here do not move between passes, so every pass gives that assignment: the best case).
    let mut hinted = (vec![u32::MAX; n], vec![0.0; centres.len()]);
    pass(&mut hinted)?;
    let warm = time(
        a.repeat,
        || (hinted.0.clone(), vec![0.0; centres.len()]),
        pass,
    )?;
    record(
        out,
        cpu,
        &format!("isodata_pass_warm_{n}x10x117{suffix}"),
        warm,
    );

    if let Some(dir) = &a.write_data {
        write_atomic(&dir.join(format!("sequences_{n}x48.f64")), &raw_f64(&seqs))?;
        write_atomic(&dir.join(format!("scores_{n}x10.f64")), &raw_f64(&scores))?;
        write_atomic(&dir.join("centres_117x10.f64"), &raw_f64(&centres))?;
    }
    Ok(())
}

/// The paper-scale workloads on `corridors.json`: explore, learn, and both (3000 sequences).
fn paper_runs(
    repeat: u32,
    out: &mut JsonMap<String, Value>,
    cpu: &mut JsonMap<String, Value>,
) -> Result<()> {
    let world = World::from_json(CORRIDORS).context("bundled corridors.json")?;
    let params = ExploreParams {
        sequences: 3000,
        ..ExploreParams::default()
    };
    let settings = LearnSettings::default();
    let explore_s = time(
        repeat,
        || (),
        |_| {
            Ok(explore(
                &world,
                RobotConfig::default(),
                params.clone(),
                sonarmap_core::DEFAULT_SEED,
            )?)
        },
    )?;
    let (dataset, _) = explore(
        &world,
        RobotConfig::default(),
        params.clone(),
        sonarmap_core::DEFAULT_SEED,
    )?;
    let learn_s = time(repeat, || (), |_| Ok(learn(&dataset, &settings)?))?;
    let paper = time(
        repeat,
        || (),
        |_| {
            let (d, _) = explore(
                &world,
                RobotConfig::default(),
                params.clone(),
                sonarmap_core::DEFAULT_SEED,
            )?;
            Ok(learn(&d, &settings)?)
        },
    )?;
    record(out, cpu, "explore_3000", explore_s);
    record(out, cpu, "learn_3000", learn_s);
    record(out, cpu, "paper_run_3000", paper);
    Ok(())
}
