//! Tests of the kernels against scalar references: ties, hints, the f32 screen, golden digests.

use super::*;

#[test]
fn lane_argmin_breaks_ties_to_lowest_index() {
    let mut d = vec![5.0; 16];
    d[11] = 1.0;
    d[3] = 1.0;
    d[9] = 1.0;
    assert_eq!(lane_argmin(&d), (3, 1.0));
    let all_inf = vec![f64::INFINITY; 8];
    assert_eq!(lane_argmin(&all_inf).0, 0);
}

#[test]
fn assign_matches_scalar_nearest() {
    let dims = 3;
    let centres: Vec<f64> = (0..37 * dims)
        .map(|i| ((i * 7919) % 101) as f64 * 0.1)
        .collect();
    let data: Vec<f64> = (0..200 * dims)
        .map(|i| ((i * 104_729) % 97) as f64 * 0.1)
        .collect();
    let table = CentreTable::new(&centres, dims);
    let mut assignments = vec![0u32; 200];
    let mut min_sq = vec![0.0; 200];
    let mut sums = vec![0.0; 37 * dims];
    let mut counts = vec![0u64; 37];
    assign(
        &data,
        &table,
        AssignOutput {
            assignments: &mut assignments,
            min_sq: Some(&mut min_sq),
            sums: &mut sums,
            counts: &mut counts,
        },
    );
    for (i, x) in data.chunks_exact(dims).enumerate() {
        let mut best = (0usize, f64::INFINITY);
        for (c, centre) in centres.chunks_exact(dims).enumerate() {
            let d = squared_distance(x, centre);
            if d < best.1 {
                best = (c, d);
            }
        }
        assert_eq!(assignments[i] as usize, best.0, "point {i}");
        assert_eq!(min_sq[i].to_bits(), best.1.to_bits());
    }
    assert_eq!(counts.iter().sum::<u64>(), 200);
}

/// FNV-1a over the bit patterns.
fn digest(values: &[f64]) -> u64 {
    values.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
        v.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
    })
}

/// The summation orders are part of the contract (native and wasm32 must agree bit for bit):
/// these digests change only if an order changes, which must be deliberate.
#[test]
fn golden_digests_of_the_fixed_order_sums() {
    let mut rng = crate::rng::SimRng::seed_from_u64(2024);
    let p = 13;
    let rows: Vec<f64> = (0..1000 * p).map(|_| 125.0 + 60.0 * rng.normal()).collect();
    let mut sums = CrossSums::new(p);
    assert!(sums.ingest(&rows, &rows[..p]));
    let (sum, cross) = sums.totals();
    let cross_digest = digest(&[sum, cross].concat());

    let dims = 10;
    let points: Vec<f64> = (0..2000 * dims).map(|_| rng.normal()).collect();
    let table = CentreTable::new(&points[..117 * dims], dims);
    let mut assignments = vec![0u32; 2000];
    let mut min_sq = vec![0.0; 2000];
    let mut centre_sums = vec![0.0; 117 * dims];
    let mut counts = vec![0u64; 117];
    let totals = assign(
        &points,
        &table,
        AssignOutput {
            assignments: &mut assignments,
            min_sq: Some(&mut min_sq),
            sums: &mut centre_sums,
            counts: &mut counts,
        },
    );
    let assign_digest = digest(&[min_sq, centre_sums, vec![totals.sse]].concat());
    assert_eq!(
        (cross_digest, assign_digest),
        (8_510_758_383_190_612_952, 17_585_603_351_625_763_363),
        "update the golden digests only for a deliberate change of summation order"
    );
}

/// Runs a pass with the given incoming assignments; returns (assignments, min_sq, sums, counts, sse).
fn pass(
    data: &[f64],
    table: &CentreTable,
    hints: &[u32],
) -> (Vec<u32>, Vec<f64>, Vec<f64>, Vec<u64>, f64) {
    let n = hints.len();
    let mut assignments = hints.to_vec();
    let mut min_sq = vec![0.0; n];
    let mut sums = vec![0.0; table.count() * table.dims];
    let mut counts = vec![0u64; table.count()];
    let totals = assign(
        data,
        table,
        AssignOutput {
            assignments: &mut assignments,
            min_sq: Some(&mut min_sq),
            sums: &mut sums,
            counts: &mut counts,
        },
    );
    (assignments, min_sq, sums, counts, totals.sse)
}

#[test]
fn hints_never_change_the_result() {
    // Tight blobs around 60 centres (so the triangle test prunes almost everything), some
    // duplicated centres (exact ties) and some far points (no pruning).
    let dims = 6;
    let mut rng = crate::rng::SimRng::seed_from_u64(11);
    let mut centres: Vec<f64> = (0..50 * dims).map(|_| 10.0 * rng.normal()).collect();
    centres.extend_from_within(..10 * dims);
    let mut data = Vec::new();
    for i in 0..3000 {
        let c = i % 60;
        let spread = if i % 7 == 0 { 8.0 } else { 0.3 };
        for d in 0..dims {
            data.push(centres[c * dims + d] + spread * rng.normal());
        }
    }
    let table = CentreTable::new(&centres, dims);
    let cold = pass(&data, &table, &vec![u32::MAX; 3000]);
    let warm = pass(&data, &table, &cold.0);
    let random: Vec<u32> = (0..3000).map(|_| rng.below(60) as u32).collect();
    let shuffled = pass(&data, &table, &random);
    for other in [&warm, &shuffled] {
        assert_eq!(other.0, cold.0);
        assert_eq!(other.4.to_bits(), cold.4.to_bits());
        assert_eq!(digest(&other.1), digest(&cold.1));
        assert_eq!(digest(&other.2), digest(&cold.2));
        assert_eq!(other.3, cold.3);
    }
    assert!(cold.0.iter().all(|&a| a < 50), "ties go to the first copy");
    // And against brute force.
    for (x, &a) in data.chunks_exact(dims).zip(&cold.0) {
        let d: Vec<f64> = centres
            .chunks_exact(dims)
            .map(|c| squared_distance(x, c))
            .collect();
        let best = (0..60).fold(0, |b, c| if d[c] < d[b] { c } else { b });
        assert_eq!(a as usize, best);
    }
}

/// Brute force: lowest exact squared distance, lowest index on ties.
fn brute_nearest(x: &[f64], centres: &[f64], dims: usize) -> (u32, f64) {
    let mut best = (0u32, f64::INFINITY);
    for (c, centre) in centres.chunks_exact(dims).enumerate() {
        let d = squared_distance(x, centre);
        if d < best.1 {
            best = (c as u32, d);
        }
    }
    best
}

/// The f32 screen must never change the answer: centres closer together than f32 can tell
/// apart (relative 1e-9 at a 1e6 offset), exact duplicates, subnormal-scale values, and norms
/// beyond the screen's limit (which take the exact path), all cold (no hints), against brute
/// force bit for bit.
#[test]
fn the_f32_screen_gives_the_exact_argmin() {
    let dims = 10;
    let mut rng = crate::rng::SimRng::seed_from_u64(77);
    let cases: [(f64, f64, f64); 7] = [
        // (offset, centre spread, point spread); f32's spacing is 6e-5 at 1e3, 1e-6 at 10
        (0.0, 3.0, 1.0),
        (1e6, 1e-3, 1e-3),
        (1e3, 3e-4, 3e-4),
        (10.0, 2e-6, 2e-6),
        (1e3, 1e-7, 1e-7),
        (0.0, 1e-39, 1e-39),
        (1e19, 1e6, 1e6),
    ];
    for (case, &(offset, spread, noise)) in cases.iter().enumerate() {
        let mut centres: Vec<f64> = (0..100 * dims)
            .map(|_| offset + spread * rng.normal())
            .collect();
        // Duplicates and near-duplicates (one ulp-scale nudge) of the first centres.
        centres.extend_from_within(..10 * dims);
        for i in 0..10 * dims {
            let v = centres[i];
            centres.push(v + v.abs() * 1e-15);
        }
        let count = centres.len() / dims;
        let mut data = Vec::new();
        for i in 0..2000 {
            let c = i % count;
            for d in 0..dims {
                data.push(centres[c * dims + d] + noise * rng.normal());
            }
        }
        let table = CentreTable::new(&centres, dims);
        let (assignments, min_sq, ..) = pass(&data, &table, &vec![u32::MAX; 2000]);
        for (i, x) in data.chunks_exact(dims).enumerate() {
            let (c, d) = brute_nearest(x, &centres, dims);
            assert_eq!(assignments[i], c, "case {case}, point {i}");
            assert_eq!(min_sq[i].to_bits(), d.to_bits(), "case {case}, point {i}");
        }
    }
}

#[test]
fn assign_breaks_exact_ties_to_the_lowest_centre_in_every_block() {
    // 10 dimensions, 70 centres: whole blocks of 32 and tail blocks of 8. Centre c + 35 is a
    // copy of centre c, so every point has at least two nearest centres.
    let dims = 10;
    let mut rng = crate::rng::SimRng::seed_from_u64(3);
    let mut centres: Vec<f64> = (0..35 * dims).map(|_| rng.normal()).collect();
    centres.extend_from_within(..);
    let data: Vec<f64> = (0..300 * dims).map(|_| rng.normal()).collect();
    let table = CentreTable::new(&centres, dims);
    let mut assignments = vec![u32::MAX; 300];
    let mut sums = vec![0.0; centres.len()];
    let mut counts = vec![0u64; 70];
    let totals = assign(
        &data,
        &table,
        AssignOutput {
            assignments: &mut assignments,
            min_sq: None,
            sums: &mut sums,
            counts: &mut counts,
        },
    );
    assert_eq!(totals.changed, 300);
    let mut sse = 0.0;
    for (x, &a) in data.chunks_exact(dims).zip(&assignments) {
        let d: Vec<f64> = centres
            .chunks_exact(dims)
            .map(|c| squared_distance(x, c))
            .collect();
        let best = (0..70).fold(0, |b, c| if d[c] < d[b] { c } else { b });
        assert_eq!(a as usize, best);
        assert!(best < 35);
        sse += d[best];
    }
    assert_eq!(totals.sse, sse);
    assert!(counts[35..].iter().all(|&c| c == 0));
}
