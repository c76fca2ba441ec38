//! Benchmarks of the learning stages on seeded synthetic data.
//!
//! - `pca_fit_1000000x48`: the whole PCA fit (one pass over 1,000,000 sequences of 48 values,
//!   correlation matrix, 48 × 48 eigendecomposition, 80 % selection). Reference: numpy's
//!   standardize + ZᵀZ + eigh takes about 0.68 s on the project machines.
//! - `isodata_pass_1000000x10x117`: one ISODATA assignment-and-update pass of 1,000,000 points of
//!   10 dimensions against 117 centres, with the previous pass's assignments as hints (as in every
//!   ISODATA iteration after the first). Reference: scikit-learn's Lloyd iteration, about 0.245 s.
//! - `isodata_pass_cold_1000000x10x117`: the same pass without hints (every point against every
//!   centre).
//! - `isodata_fit_3000x10`: a whole ISODATA run at the paper's size with the default parameters.
//!
//! Run with `cargo bench -p sonarmap-core --bench learn`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use sonarmap_core::learn::isodata::{self, IsodataParams};
use sonarmap_core::learn::{assign_and_update, ComponentSelection, Normalize, PcaModel};
use sonarmap_core::rng::SimRng;

/// `n × p` ranges in cm (0-250) driven by a few latent factors plus noise, like sonar sequences.
fn sonar_like(n: usize, p: usize, seed: u64) -> Vec<f64> {
    let mut rng = SimRng::seed_from_u64(seed);
    let factors = 6;
    let loadings: Vec<f64> = (0..factors * p).map(|_| rng.normal() * 25.0).collect();
    let base: Vec<f64> = (0..p).map(|_| 60.0 + 120.0 * rng.uniform()).collect();
    let mut data = Vec::with_capacity(n * p);
    let mut z = vec![0.0; factors];
    for _ in 0..n {
        for v in &mut z {
            *v = rng.normal();
        }
        for j in 0..p {
            let mut v = base[j] + 8.0 * rng.normal();
            for (f, &zf) in z.iter().enumerate() {
                v += zf * loadings[f * p + j];
            }
            data.push(v.clamp(0.0, 250.0));
        }
    }
    data
}

/// `n` points in `dims` dimensions around `k` centres whose spread falls with the dimension (like
/// PC scores), and the centres themselves.
fn score_like(n: usize, dims: usize, k: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = SimRng::seed_from_u64(seed);
    let scale: Vec<f64> = (0..dims)
        .map(|d| 3.0 - 1.8 * d as f64 / dims as f64)
        .collect();
    let centres: Vec<f64> = (0..k * dims)
        .map(|i| scale[i % dims] * rng.normal())
        .collect();
    let mut data = Vec::with_capacity(n * dims);
    for _ in 0..n {
        let c = rng.below(k as u64) as usize;
        for d in 0..dims {
            data.push(centres[c * dims + d] + 0.8 * rng.normal());
        }
    }
    (data, centres)
}

fn pca(c: &mut Criterion) {
    let p = 48;
    let data = sonar_like(1_000_000, p, 1);
    let mut group = c.benchmark_group("learn");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("pca_fit_1000000x48", |b| {
        b.iter(|| {
            PcaModel::fit(
                black_box(&data),
                p,
                Normalize::Columns,
                ComponentSelection::default(),
            )
        })
    });
    group.finish();
}

fn isodata_pass(c: &mut Criterion) {
    let (dims, k) = (10, 117);
    let (data, centres) = score_like(1_000_000, dims, k, 2);
    let n = data.len() / dims;
    let mut assignments = vec![u32::MAX; n];
    let mut new_centres = vec![0.0; centres.len()];
    let mut group = c.benchmark_group("learn");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    // As inside ISODATA: the previous pass's assignments are the hints (after the first
    // iteration of the benchmark they are exact), so the triangle test skips most centres.
    group.bench_function("isodata_pass_1000000x10x117", |b| {
        b.iter(|| {
            assign_and_update(
                black_box(&data),
                dims,
                black_box(&centres),
                &mut assignments,
                &mut new_centres,
            )
        })
    });
    // Without hints: every point against every centre (the vector path alone).
    group.bench_function("isodata_pass_cold_1000000x10x117", |b| {
        b.iter_batched_ref(
            || vec![u32::MAX; n],
            |cold| {
                assign_and_update(
                    black_box(&data),
                    dims,
                    black_box(&centres),
                    cold,
                    &mut new_centres,
                )
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn isodata_fit(c: &mut Criterion) {
    let dims = 10;
    let (data, _) = score_like(3000, dims, 117, 3);
    let params = IsodataParams::new().check().unwrap_or_default();
    let mut group = c.benchmark_group("learn");
    group.sample_size(10);
    group.bench_function("isodata_fit_3000x10", |b| {
        b.iter(|| isodata::fit(black_box(&data), dims, &params))
    });
    group.finish();
}

criterion_group!(benches, pca, isodata_pass, isodata_fit);
criterion_main!(benches);
