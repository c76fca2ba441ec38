//! Pins down: one pass equals two passes, the spectrum's invariants (orthonormal vectors,
//! eigenvalues summing to the non-constant variables, `Rω = λω`), agreement with an independent
//! Jacobi eigensolver, constant columns without NaN, row standardization, and the errors.
use super::*;
use crate::rng::SimRng;
use proptest::prelude::*;

/// `n × p` rows of correlated "sonar-like" data: a few latent factors, large means (cm ranges).
fn sonar_like(n: usize, p: usize, seed: u64) -> Vec<f64> {
    let mut rng = SimRng::seed_from_u64(seed);
    let factors = 3;
    let loadings: Vec<f64> = (0..factors * p).map(|_| rng.normal() * 30.0).collect();
    let base: Vec<f64> = (0..p).map(|_| 60.0 + 150.0 * rng.uniform()).collect();
    let mut data = Vec::with_capacity(n * p);
    for _ in 0..n {
        let z: Vec<f64> = (0..factors).map(|_| rng.normal()).collect();
        for j in 0..p {
            let mut v = base[j] + 5.0 * rng.normal();
            for f in 0..factors {
                v += z[f] * loadings[f * p + j];
            }
            data.push(v.clamp(0.0, 250.0));
        }
    }
    data
}

/// Means, population stds and the correlation matrix the textbook way (two passes).
fn two_pass(data: &[f64], p: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = (data.len() / p) as f64;
    let mut mean = vec![0.0; p];
    for row in data.chunks_exact(p) {
        for j in 0..p {
            mean[j] += row[j];
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let mut cov = vec![0.0; p * p];
    for row in data.chunks_exact(p) {
        for i in 0..p {
            for j in 0..p {
                cov[i * p + j] += (row[i] - mean[i]) * (row[j] - mean[j]);
            }
        }
    }
    for c in &mut cov {
        *c /= n;
    }
    let std: Vec<f64> = (0..p).map(|i| cov[i * p + i].sqrt()).collect();
    let mut r = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            if std[i] > 0.0 && std[j] > 0.0 {
                r[i * p + j] = cov[i * p + j] / (std[i] * std[j]);
            }
        }
    }
    (mean, std, r)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn fit(data: &[f64], p: usize, selection: ComponentSelection) -> PcaModel {
    PcaModel::fit(data, p, Normalize::Columns, selection).expect("fit")
}

#[test]
fn one_pass_equals_two_pass_for_large_means() {
    for &(n, p) in &[(5000, 48), (777, 13), (3, 5)] {
        let data = sonar_like(n, p, 11);
        let mut acc = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        acc.push_rows(&data).expect("push");
        let (mean, std, r) = two_pass(&data, p);
        assert!(max_abs_diff(&acc.means(), &mean) < 1e-9, "means n={n}");
        assert!(max_abs_diff(&acc.stds(), &std) < 1e-9, "stds n={n}");
        assert!(max_abs_diff(&acc.correlation(), &r) < 1e-9, "R n={n}");
    }
}

#[test]
fn push_one_by_one_equals_push_rows_bit_for_bit_and_merge_is_close() {
    let p = 12;
    let data = sonar_like(1000, p, 5);
    let mut block = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    block.push_rows(&data).expect("push");
    let mut single = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    for row in data.chunks_exact(p) {
        single.push(row).expect("push");
    }
    let mut pieces = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    pieces.push_rows(&data[..300 * p]).expect("push");
    pieces.push_rows(&data[300 * p..]).expect("push");
    assert_eq!(block.correlation(), single.correlation());
    assert_eq!(block.correlation(), pieces.correlation());
    assert_eq!(block.means(), single.means());

    let mut left = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    let mut right = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    left.push_rows(&data[..437 * p]).expect("push");
    right.push_rows(&data[437 * p..]).expect("push");
    left.merge(&right).expect("merge");
    assert_eq!(left.rows(), 1000);
    assert!(max_abs_diff(&left.means(), &block.means()) < 1e-10);
    assert!(max_abs_diff(&left.stds(), &block.stds()) < 1e-10);
    assert!(max_abs_diff(&left.correlation(), &block.correlation()) < 1e-12);
    let mut empty = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
    empty.merge(&block).expect("merge into empty");
    assert_eq!(empty.correlation(), block.correlation());
    let other = PcaAccumulator::new(p + 1, Normalize::Columns).expect("acc");
    assert!(matches!(
        left.merge(&other),
        Err(PcaError::MergeMismatch { .. })
    ));
}

#[test]
fn spectrum_invariants_hold() {
    let p = 20;
    let data = sonar_like(2000, p, 3);
    let model = fit(&data, p, ComponentSelection::Fixed(p as u32));
    let acc = {
        let mut a = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        a.push_rows(&data).expect("push");
        a
    };
    let r = acc.correlation();
    let sum: f64 = model.eigenvalues.iter().sum();
    assert!((sum - p as f64).abs() < 1e-9, "trace {sum}");
    for w in model.eigenvalues.windows(2) {
        assert!(w[0] >= w[1]);
    }
    for (j, (wj, &lambda)) in model.components.iter().zip(&model.eigenvalues).enumerate() {
        for (i, wi) in model.components.iter().enumerate() {
            let dot: f64 = wi.iter().zip(wj).map(|(a, b)| a * b).sum();
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((dot - expected).abs() < 1e-12, "ω{i}·ω{j} = {dot}");
        }
        for row in 0..p {
            let rw: f64 = (0..p).map(|c| r[row * p + c] * wj[c]).sum();
            assert!(
                (rw - lambda * wj[row]).abs() < 1e-9,
                "Rω = λω, component {j}"
            );
        }
        // Sign convention: the largest-magnitude entry is positive.
        let big = wj
            .iter()
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
        assert!(big > 0.0);
    }
    assert_eq!(*model.cumulative.last().expect("non-empty"), 1.0);
}

#[test]
fn variance_selection_keeps_the_smallest_k_reaching_the_threshold() {
    let p = 24;
    let data = sonar_like(1500, p, 8);
    let model = fit(&data, p, ComponentSelection::Variance(0.8));
    let k = model.kept();
    assert!(model.cumulative[k - 1] >= 0.8);
    assert!(k == 1 || model.cumulative[k - 2] < 0.8);
    assert_eq!(model.cumulative_kept(), model.cumulative[k - 1]);
    let all = fit(&data, p, ComponentSelection::Variance(1.0));
    assert!(all.kept() <= p);
    assert_eq!(all.cumulative_kept(), 1.0);
}

#[test]
fn training_scores_have_mean_zero_and_variance_lambda() {
    let p = 10;
    let data = sonar_like(3000, p, 21);
    let model = fit(&data, p, ComponentSelection::Fixed(4));
    let scores = model.transform(&data).expect("transform");
    let n = 3000.0;
    for j in 0..4 {
        let mean: f64 = scores.iter().skip(j).step_by(4).sum::<f64>() / n;
        let var: f64 = scores.iter().skip(j).step_by(4).map(|f| f * f).sum::<f64>() / n;
        assert!(mean.abs() < 1e-9, "mean {mean}");
        assert!((var - model.eigenvalues[j]).abs() < 1e-9, "var {var}");
    }
    // scores() of one row equals transform() bit for bit.
    let mut one = vec![0.0; 4];
    model.scores(&data[7 * p..8 * p], &mut one).expect("scores");
    assert_eq!(one, scores[7 * 4..8 * 4]);
}

#[test]
fn reconstruction_error_falls_monotonically_with_k() {
    let p = 16;
    let data = sonar_like(800, p, 2);
    let mut previous = f64::INFINITY;
    let mut x_hat = vec![0.0; p];
    let mut rebuilt = vec![0.0; p];
    for k in 1..=p {
        let model = fit(&data, p, ComponentSelection::Fixed(k as u32));
        let scores = model.transform(&data).expect("transform");
        let mut err = 0.0;
        for (row, f) in data.chunks_exact(p).zip(scores.chunks_exact(k)) {
            model.standardize(row, &mut x_hat).expect("standardize");
            model.reconstruct(f, &mut rebuilt).expect("reconstruct");
            err += x_hat
                .iter()
                .zip(&rebuilt)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>();
        }
        // The residual is n times the discarded eigenvalues.
        let discarded: f64 = model.eigenvalues[k..].iter().sum();
        assert!((err / 800.0 - discarded).abs() < 1e-8, "k={k}");
        assert!(err <= previous + 1e-9, "k={k}: {err} > {previous}");
        previous = err;
    }
    assert!(previous < 1e-15 * 800.0 * p as f64 + 1e-12);
}

#[test]
fn constant_columns_give_zero_eigenvalues_and_no_nan() {
    let p = 6;
    let mut data = sonar_like(500, p, 4);
    for row in data.chunks_exact_mut(p) {
        row[1] = 123.25;
        row[4] = 0.0;
    }
    let model = fit(&data, p, ComponentSelection::Fixed(p as u32));
    assert_eq!(model.std[1], 0.0);
    assert_eq!(model.std[4], 0.0);
    let sum: f64 = model.eigenvalues.iter().sum();
    assert!((sum - 4.0).abs() < 1e-9, "sum {sum}");
    assert!(model.eigenvalues[4].abs() < 1e-12 && model.eigenvalues[5].abs() < 1e-12);
    let scores = model.transform(&data).expect("transform");
    assert!(scores.iter().all(|v| v.is_finite()));
    assert!(model
        .components
        .iter()
        .flatten()
        .chain(&model.proportion)
        .chain(&model.cumulative)
        .all(|v| v.is_finite()));
    let mut x_hat = vec![1.0; p];
    model
        .standardize(&[9.0; 6], &mut x_hat)
        .expect("standardize");
    assert_eq!((x_hat[1], x_hat[4]), (0.0, 0.0));
    // All constant: nothing to analyse.
    let flat = vec![5.0; 40];
    assert_eq!(
        PcaModel::fit(&flat, 4, Normalize::Columns, ComponentSelection::default()),
        Err(PcaError::NoVariance { rows: 10, dims: 4 })
    );
}

#[test]
fn rows_then_columns_ignores_row_offset_and_scale() {
    let p = 8;
    let data = sonar_like(600, p, 9);
    let mut rng = SimRng::seed_from_u64(1);
    let mut scaled = data.clone();
    for row in scaled.chunks_exact_mut(p) {
        let (a, b) = (0.5 + 2.0 * rng.uniform(), 100.0 * rng.uniform());
        for v in row {
            *v = a * *v + b;
        }
    }
    let sel = ComponentSelection::Fixed(3);
    let m1 = PcaModel::fit(&data, p, Normalize::RowsThenColumns, sel).expect("fit");
    let m2 = PcaModel::fit(&scaled, p, Normalize::RowsThenColumns, sel).expect("fit");
    assert!(max_abs_diff(&m1.eigenvalues, &m2.eigenvalues) < 1e-9);
    let s1 = m1.transform(&data).expect("t");
    let s2 = m2.transform(&scaled).expect("t");
    assert!(max_abs_diff(&s1, &s2) < 1e-8);
    // Row-standardized data: each row has mean 0, so the column means sum to 0.
    assert!(m1.mean.iter().sum::<f64>().abs() < 1e-9);
    // A constant row becomes zeros, not NaN.
    let mut with_flat = data.clone();
    with_flat[..p].fill(42.0);
    let m3 = PcaModel::fit(&with_flat, p, Normalize::RowsThenColumns, sel).expect("fit");
    let mut out = vec![0.0; p];
    m3.standardize(&[42.0; 8], &mut out).expect("standardize");
    assert!(out.iter().all(|v| v.is_finite()));
    // Columns mode is not invariant (sanity check that the test can fail).
    let c1 = fit(&data, p, sel);
    let c2 = fit(&scaled, p, sel);
    assert!(max_abs_diff(&c1.eigenvalues, &c2.eigenvalues) > 1e-3);
}

#[test]
fn normalize_names_round_trip() {
    for mode in Normalize::ALL {
        assert_eq!(mode.to_string().parse::<Normalize>(), Ok(mode));
        let json = serde_json::to_string(&mode).expect("serialize");
        assert_eq!(json, format!("\"{mode}\""));
        assert_eq!(
            serde_json::from_str::<Normalize>(&json).expect("parse"),
            mode
        );
    }
    assert_eq!(Normalize::default(), Normalize::Columns);
    assert!(matches!(
        "rows".parse::<Normalize>(),
        Err(PcaError::UnknownNormalize { .. })
    ));
    let json = serde_json::to_string(&ComponentSelection::default()).expect("serialize");
    assert_eq!(json, r#"{"variance":0.8}"#);
}

/// `sonar_like(200, 4, 1)` with a NaN at row 150, column 2.
fn data_with_nan() -> Vec<f64> {
    let mut data = sonar_like(200, 4, 1);
    data[4 * 150 + 2] = f64::NAN;
    data
}

#[test]
fn bad_input_is_rejected_with_its_position() {
    let sel = ComponentSelection::default();
    assert_eq!(
        PcaModel::fit(&[], 3, Normalize::Columns, sel),
        Err(PcaError::NoRows)
    );
    assert_eq!(
        PcaModel::fit(&[1.0; 7], 3, Normalize::Columns, sel),
        Err(PcaError::RaggedData { len: 7, dims: 3 })
    );
    assert_eq!(
        PcaModel::fit(&[1.0; 6], 0, Normalize::Columns, sel),
        Err(PcaError::BadDims { dims: 0, max: 2048 })
    );
    let data = data_with_nan();
    for normalize in Normalize::ALL {
        let err = PcaModel::fit(&data, 4, normalize, sel).expect_err("NaN");
        assert!(
            matches!(
                err,
                PcaError::NonFinite {
                    row: 150,
                    column: 2,
                    ..
                }
            ),
            "{err:?}"
        );
    }
}

#[test]
fn an_accumulator_records_nothing_of_a_bad_batch_or_row() {
    let data = data_with_nan();
    let good = sonar_like(10, 4, 2);
    let mut acc = PcaAccumulator::new(4, Normalize::Columns).expect("acc");
    acc.push_rows(&good).expect("push");
    let before = acc.correlation();
    let err = acc.push_rows(&data).expect_err("NaN");
    assert!(
        matches!(
            err,
            PcaError::NonFinite {
                row: 160,
                column: 2,
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(acc.rows(), 10);
    assert_eq!(acc.correlation(), before);
    assert!(matches!(
        acc.push(&[1.0, 2.0]),
        Err(PcaError::RowLength { .. })
    ));
    assert!(matches!(
        acc.push(&[1.0, f64::INFINITY, 2.0, 3.0]),
        Err(PcaError::NonFinite {
            row: 10,
            column: 1,
            ..
        })
    ));
    assert_eq!(acc.rows(), 10);
}

#[test]
fn values_too_large_to_accumulate_are_rejected_with_their_position() {
    let mut far = PcaAccumulator::new(2, Normalize::Columns).expect("acc");
    far.push(&[0.0, -1.0e308]).expect("first row");
    let err = far.push(&[1.0, 1.0e308]).expect_err("overflow");
    assert!(
        matches!(
            err,
            PcaError::ValueTooLarge {
                row: 1,
                column: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let err = far
        .push_rows(&[1.0, 2.0, 1.0, 1.0e308])
        .expect_err("overflow");
    assert!(
        matches!(
            err,
            PcaError::ValueTooLarge {
                row: 2,
                column: 1,
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(far.rows(), 1);
}

#[test]
fn bad_selections_and_lengths_are_rejected() {
    let data = sonar_like(50, 4, 3);
    for bad in [0.0, -0.1, 1.5, f64::NAN] {
        assert!(matches!(
            PcaModel::fit(
                &data,
                4,
                Normalize::Columns,
                ComponentSelection::Variance(bad)
            ),
            Err(PcaError::ThresholdOutOfRange { .. })
        ));
    }
    for bad in [0, 5] {
        assert_eq!(
            PcaModel::fit(&data, 4, Normalize::Columns, ComponentSelection::Fixed(bad)),
            Err(PcaError::ComponentsOutOfRange {
                requested: bad,
                dims: 4
            })
        );
    }
    let model = fit(&data, 4, ComponentSelection::Fixed(2));
    let mut out = vec![0.0; 3];
    assert!(matches!(
        model.scores(&[0.0; 4], &mut out),
        Err(PcaError::OutputLength { .. })
    ));
    assert!(matches!(
        model.transform(&[0.0; 5]),
        Err(PcaError::RaggedData { .. })
    ));
}

#[test]
fn fits_are_reproducible_and_serialize() {
    let data = sonar_like(400, 12, 6);
    let a = fit(&data, 12, ComponentSelection::default());
    let b = fit(&data, 12, ComponentSelection::default());
    assert_eq!(a, b);
    // serde_json without its `float_roundtrip` feature may parse the last bit differently.
    let json = serde_json::to_string(&a).expect("serialize");
    let back: PcaModel = serde_json::from_str(&json).expect("parse");
    assert_eq!(
        (back.normalize, back.dims, back.rows),
        (a.normalize, a.dims, a.rows)
    );
    assert!(max_abs_diff(&back.mean, &a.mean) < 1e-12);
    assert!(max_abs_diff(&back.eigenvalues, &a.eigenvalues) < 1e-12);
    assert!(max_abs_diff(&back.components[0], &a.components[0]) < 1e-12);
}

/// Cyclic Jacobi rotations: an eigensolver independent of faer, for small matrices.
fn jacobi_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut m = a.to_vec();
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i * n + j] * m[i * n + j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = m[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (m[q * n + q] - m[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let mkp = m[k * n + p];
                    let mkq = m[k * n + q];
                    m[k * n + p] = c * mkp - s * mkq;
                    m[k * n + q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let mpk = m[p * n + k];
                    let mqk = m[q * n + k];
                    m[p * n + k] = c * mpk - s * mqk;
                    m[q * n + k] = s * mpk + c * mqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut pairs: Vec<(f64, Vec<f64>)> = (0..n)
        .map(|j| {
            let mut col: Vec<f64> = (0..n).map(|i| v[i * n + j]).collect();
            fix_sign(&mut col);
            (m[j * n + j], col)
        })
        .collect();
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    pairs.into_iter().unzip()
}

#[test]
fn faer_agrees_with_jacobi_on_small_matrices() {
    let mut rng = SimRng::seed_from_u64(77);
    for n in [1, 2, 3, 5, 8] {
        for _ in 0..5 {
            let b: Vec<f64> = (0..n * n).map(|_| rng.normal()).collect();
            // A symmetric matrix with distinct eigenvalues (almost surely).
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>();
                }
            }
            let (lf, vf) = symmetric_eigen(&a, n).expect("faer");
            let (lj, vj) = jacobi_eigen(&a, n);
            let scale = lj[0].abs().max(1.0);
            for (x, y) in lf.iter().zip(&lj) {
                assert!(
                    (x - y.max(0.0)).abs() < 1e-10 * scale,
                    "n={n}: {lf:?} vs {lj:?}"
                );
            }
            for (x, y) in vf.iter().zip(&vj) {
                assert!(max_abs_diff(x, y) < 1e-7, "n={n}: {x:?} vs {y:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn prop_orthonormal_and_trace(
        seed in 0u64..1000,
        n in 2usize..60,
        p in 1usize..10,
        offset in -500.0f64..500.0,
    ) {
        let mut rng = SimRng::seed_from_u64(seed);
        let data: Vec<f64> = (0..n * p).map(|_| offset + 20.0 * rng.normal()).collect();
        let model = PcaModel::fit(&data, p, Normalize::Columns, ComponentSelection::Fixed(p as u32));
        let model = match model {
            Ok(m) => m,
            Err(PcaError::NoVariance { .. }) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let nonconstant = model.std.iter().filter(|&&s| s > 0.0).count() as f64;
        let sum: f64 = model.eigenvalues.iter().sum();
        prop_assert!((sum - nonconstant).abs() < 1e-9);
        for (i, a) in model.components.iter().enumerate() {
            for (j, b) in model.components.iter().enumerate() {
                let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
                let expected = if i == j { 1.0 } else { 0.0 };
                prop_assert!((dot - expected).abs() < 1e-9);
            }
        }
        let (mean, std, _) = two_pass(&data, p);
        let tol = 1e-9 * (1.0 + offset.abs());
        prop_assert!(max_abs_diff(&model.mean, &mean) < tol);
        for (a, b) in model.std.iter().zip(&std) {
            prop_assert!(*a == 0.0 || (a - b).abs() < 1e-9);
        }
    }
}

#[test]
fn row_length_is_capped_at_max_dims_before_any_p_by_p_allocation() {
    // 20,000 values would be a 3.2 GB cross-product matrix: refused at once.
    for dims in [MAX_DIMS + 1, 20_000, usize::MAX] {
        assert_eq!(
            PcaAccumulator::new(dims, Normalize::Columns).map(|_| ()),
            Err(PcaError::BadDims {
                dims: dims as u64,
                max: 2048
            })
        );
    }
    let e = PcaModel::fit(
        &[1.0; 20_000],
        20_000,
        Normalize::Columns,
        Default::default(),
    )
    .expect_err("too long");
    assert_eq!(
        e.to_string(),
        "row length 20000 is outside 1..=2048 (values per sequence)"
    );
    // The cap itself is accepted, and a model fits there.
    let acc = PcaAccumulator::new(MAX_DIMS, Normalize::RowsThenColumns).expect("at the cap");
    assert_eq!(acc.dims(), 2048);
    let data = sonar_like(3, 1024, 5);
    let model = fit(&data, 1024, ComponentSelection::Fixed(2));
    assert_eq!(model.components.len(), 2);
    assert_eq!(model.components[0].len(), 1024);
}
