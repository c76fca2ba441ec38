//! Pins down: separated blobs recovered exactly whatever the initial count, splitting of a wide
//! cluster, lumping of close centres, discarding of tiny clusters, the output invariants (every
//! point assigned to its nearest centre, no empty cluster, sizes sorted), seeded
//! reproducibility, and the one-pass kernel against brute force.
use super::super::IsodataParams;
use super::*;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Reassigning only the orphans after a discard gives bit for bit what a full pass gives.
    #[test]
    fn reassigning_orphans_equals_a_full_assignment(
        seed in 0u64..1000,
        n in 1usize..300,
        k in 2usize..40,
        drop_mask in any::<u64>(),
    ) {
        let dims = 3;
        let mut rng = SimRng::seed_from_u64(seed);
        // Coarse values so ties between centres happen too.
        let data: Vec<f64> = (0..n * dims).map(|_| (rng.below(8) as f64) * 0.5).collect();
        let centres: Vec<f64> = (0..k * dims).map(|_| (rng.below(8) as f64) * 0.5).collect();
        let mut st = State {
            data: &data,
            dims,
            centres,
            assignments: vec![u32::MAX; n],
            min_sq: vec![0.0; n],
            sums: Vec::new(),
            counts: Vec::new(),
        };
        st.assign();
        let mut keep: Vec<bool> = (0..k).map(|c| drop_mask >> (c % 64) & 1 == 1).collect();
        keep[0] = true;
        st.retain_centres(&keep, None);
        let mut full = st.clone();
        full.assign();
        st.assign_orphans();
        prop_assert_eq!(&st.assignments, &full.assignments);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&st.min_sq), bits(&full.min_sq));
        prop_assert_eq!(bits(&st.sums), bits(&full.sums));
        prop_assert_eq!(&st.counts, &full.counts);
    }
}

/// `per_blob` points around each centre with the given std per dimension, interleaved.
fn blobs(centres: &[Vec<f64>], std: &[f64], per_blob: usize, seed: u64) -> (Vec<f64>, Vec<u32>) {
    let mut rng = SimRng::seed_from_u64(seed);
    let mut data = Vec::new();
    let mut truth = Vec::new();
    for _ in 0..per_blob {
        for (b, c) in centres.iter().enumerate() {
            for (d, &v) in c.iter().enumerate() {
                data.push(v + std[d] * rng.normal());
            }
            truth.push(b as u32);
        }
    }
    (data, truth)
}

/// `true` when two labellings describe the same partition.
fn same_partition(a: &[u32], b: &[u32]) -> bool {
    use std::collections::BTreeMap;
    let mut ab = BTreeMap::new();
    let mut ba = BTreeMap::new();
    a.iter()
        .zip(b)
        .all(|(&x, &y)| *ab.entry(x).or_insert(y) == y && *ba.entry(y).or_insert(x) == x)
}

fn check_invariants(c: &Clustering, data: &[f64], dims: usize) {
    let n = data.len() / dims;
    assert_eq!(c.assignments.len(), n);
    assert_eq!(c.sizes.iter().map(|&s| s as usize).sum::<usize>(), n);
    assert!(
        c.sizes.iter().all(|&s| s > 0),
        "empty cluster: {:?}",
        c.sizes
    );
    assert!(c.sizes.windows(2).all(|w| w[0] >= w[1]), "sizes not sorted");
    assert_eq!(c.centres.len(), c.sizes.len());
    assert_eq!(c.spread.len(), c.sizes.len());
    let mut counted = vec![0u32; c.len()];
    for (x, &a) in data.chunks_exact(dims).zip(&c.assignments) {
        assert!((a as usize) < c.len());
        assert_eq!(c.classify(x), a, "assignment is not the nearest centre");
        counted[a as usize] += 1;
    }
    assert_eq!(counted, c.sizes);
}

fn five_blob_centres() -> Vec<Vec<f64>> {
    vec![
        vec![0.0, 0.0, 0.0],
        vec![20.0, 0.0, 0.0],
        vec![0.0, 20.0, 0.0],
        vec![0.0, 0.0, 20.0],
        vec![20.0, 20.0, 20.0],
    ]
}

#[test]
fn separated_blobs_are_recovered_whatever_the_initial_count() {
    let (data, truth) = blobs(&five_blob_centres(), &[0.5; 3], 60, 1);
    for initial in [1, 2, 5, 12] {
        for seed in 0..4 {
            let params = IsodataParams::new()
                .initial_clusters(initial)
                .desired_clusters(5)
                .min_members(5)
                .max_std(1.0)
                .min_centre_distance(3.0)
                .max_merges(4)
                .max_iterations(30)
                .seed(seed)
                .check()
                .expect("params");
            let c = fit(&data, 3, &params).expect("fit");
            check_invariants(&c, &data, 3);
            assert_eq!(c.len(), 5, "initial {initial} seed {seed}: {:?}", c.history);
            assert!(
                same_partition(&c.assignments, &truth),
                "initial {initial} seed {seed}"
            );
        }
    }
}

#[test]
fn a_too_wide_cluster_is_split() {
    let (data, _) = blobs(&[vec![0.0, 0.0]], &[6.0, 0.3], 400, 2);
    let params = IsodataParams::new()
        .initial_clusters(1)
        .desired_clusters(2)
        .min_members(5)
        .max_std(1.0)
        .min_centre_distance(0.5)
        .check()
        .expect("params");
    let c = fit(&data, 2, &params).expect("fit");
    check_invariants(&c, &data, 2);
    assert_eq!(c.history[0].splits, 1);
    assert!(c.len() >= 2);
    // The split is along x: the centres differ mostly in x.
    let dx = (c.centres[0][0] - c.centres[1][0]).abs();
    let dy = (c.centres[0][1] - c.centres[1][1]).abs();
    assert!(dx > 10.0 * dy, "{:?}", c.centres);
}

#[test]
fn two_close_centres_are_lumped() {
    let (data, _) = blobs(&[vec![0.0, 0.0], vec![0.6, 0.0]], &[0.1, 0.1], 100, 3);
    let params = IsodataParams::new()
        .initial_clusters(2)
        .desired_clusters(1)
        .min_members(5)
        .max_std(10.0)
        .min_centre_distance(1.0)
        .check()
        .expect("params");
    let c = fit(&data, 2, &params).expect("fit");
    check_invariants(&c, &data, 2);
    assert_eq!(c.history[0].clusters, 1, "{:?}", c.history);
    assert_eq!(c.history[0].merges, 1);
    assert_eq!(c.len(), 1);
    assert!((c.centres[0][0] - 0.3).abs() < 0.05);
}

#[test]
fn tiny_clusters_are_discarded_and_their_points_reassigned() {
    let (mut data, _) = blobs(&[vec![0.0, 0.0], vec![10.0, 0.0]], &[0.5, 0.5], 100, 4);
    data.extend_from_slice(&[50.0, 50.0, 50.5, 50.0, 50.0, 50.5]);
    let params = IsodataParams::new()
        .initial_clusters(3)
        .desired_clusters(2)
        .min_members(5)
        .max_std(2.0)
        .min_centre_distance(1.0)
        .check()
        .expect("params");
    let c = fit(&data, 2, &params).expect("fit");
    check_invariants(&c, &data, 2);
    assert!(c.sizes.iter().all(|&s| s >= 5), "{:?}", c.sizes);
    assert_eq!(c.len(), 2);
    // k-means++ picks the far outliers first almost surely.
    assert!(c.history.iter().any(|h| h.discarded > 0), "{:?}", c.history);
    // Fewer points than θ_N: one cluster survives.
    let few = [0.0, 1.0, 2.0];
    let c = fit(&few, 1, &IsodataParams::new().check().expect("defaults")).expect("fit");
    assert_eq!(c.sizes, vec![3]);
}

#[test]
fn seeded_runs_are_identical() {
    let mut rng = SimRng::seed_from_u64(9);
    let data: Vec<f64> = (0..3000 * 10)
        .map(|i| rng.normal() * (3.0 - (i % 10) as f64 * 0.2))
        .collect();
    let params = IsodataParams::new().seed(42).check().expect("params");
    let a = fit(&data, 10, &params).expect("fit");
    let b = fit(&data, 10, &params).expect("fit");
    assert_eq!(a, b);
    check_invariants(&a, &data, 10);
    let json = serde_json::to_string(&a).expect("serialize");
    let back: Clustering = serde_json::from_str(&json).expect("parse");
    assert_eq!(back.assignments, a.assignments);
    assert_eq!(back.sizes, a.sizes);
}

#[test]
fn bad_data_is_rejected() {
    let params = CheckedIsodataParams::default();
    assert_eq!(fit(&[], 2, &params), Err(IsodataError::NoPoints));
    assert_eq!(
        fit(&[1.0; 3], 2, &params),
        Err(IsodataError::RaggedData { len: 3, dims: 2 })
    );
    assert_eq!(
        fit(&[1.0; 4], 0, &params),
        Err(IsodataError::BadDims { dims: 0 })
    );
    let mut data = vec![0.0; 20];
    data[13] = f64::NAN;
    assert!(matches!(
        fit(&data, 2, &params),
        Err(IsodataError::NonFinite {
            point: 6,
            dim: 1,
            ..
        })
    ));
}

#[test]
fn assign_and_update_matches_brute_force() {
    let mut rng = SimRng::seed_from_u64(5);
    let dims = 4;
    let n = 500;
    let data: Vec<f64> = (0..n * dims).map(|_| rng.normal()).collect();
    let mut centres: Vec<f64> = (0..13 * dims).map(|_| rng.normal()).collect();
    // One centre far away stays empty and keeps its position.
    centres[12 * dims..].fill(1e3);
    let mut assignments = vec![0u32; n];
    let mut new_centres = vec![0.0; centres.len()];
    let stats =
        assign_and_update(&data, dims, &centres, &mut assignments, &mut new_centres).expect("pass");
    let mut sums = vec![0.0; centres.len()];
    let mut counts = vec![0u32; 13];
    let mut sse = 0.0;
    for (i, x) in data.chunks_exact(dims).enumerate() {
        let (mut best, mut best_d) = (0, f64::INFINITY);
        for (c, centre) in centres.chunks_exact(dims).enumerate() {
            let d = squared_distance(x, centre);
            if d < best_d {
                (best, best_d) = (c, d);
            }
        }
        assert_eq!(assignments[i] as usize, best);
        sse += best_d;
        counts[best] += 1;
        for d in 0..dims {
            sums[best * dims + d] += x[d];
        }
    }
    assert_eq!(stats.sizes, counts);
    assert_eq!(stats.sse, sse);
    assert_eq!(
        stats.changed,
        assignments.iter().filter(|&&a| a != 0).count() as u64
    );
    for c in 0..12 {
        for d in 0..dims {
            assert_eq!(
                new_centres[c * dims + d],
                sums[c * dims + d] / f64::from(counts[c])
            );
        }
    }
    assert_eq!(&new_centres[12 * dims..], &centres[12 * dims..]);
    let again =
        assign_and_update(&data, dims, &centres, &mut assignments, &mut new_centres).expect("pass");
    assert_eq!(again.changed, 0);
    assert!(matches!(
        assign_and_update(
            &data,
            dims,
            &centres[..3],
            &mut assignments,
            &mut new_centres
        ),
        Err(IsodataError::BadCentres { .. })
    ));
    assert!(matches!(
        assign_and_update(
            &data,
            dims,
            &centres,
            &mut assignments[..3],
            &mut new_centres
        ),
        Err(IsodataError::OutputLength {
            name: "assignments",
            ..
        })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn prop_every_point_assigned_no_empty_cluster(
        seed in 0u64..10_000,
        n in 1usize..300,
        dims in 1usize..5,
        initial in 1u32..20,
        desired in 1u32..30,
        min_members in 1u32..10,
        max_std in 0.05f64..3.0,
        min_centre_distance in 0.0f64..2.0,
    ) {
        let mut rng = SimRng::seed_from_u64(seed);
        let data: Vec<f64> = (0..n * dims).map(|_| rng.normal() * 2.0).collect();
        let params = IsodataParams::new()
            .initial_clusters(initial)
            .desired_clusters(desired)
            .min_members(min_members)
            .max_std(max_std)
            .min_centre_distance(min_centre_distance)
            .max_iterations(12)
            .seed(seed)
            .check()
            .expect("params");
        let c = fit(&data, dims, &params).expect("fit");
        check_invariants(&c, &data, dims);
    }
}
