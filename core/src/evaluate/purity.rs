//! Evaluation against ground truth (never used by the robot): purity of states against region
//! labels and against (region, 30° heading bin), since the paper's states combine local structure
//! and posture.

use crate::dataset::Dataset;
use std::collections::BTreeMap;

/// Purity of a clustering against labels: Σ over clusters of the largest label count, divided by
/// the number of labelled items. `None` when nothing is labelled.
pub fn purity<L: Ord + Clone>(assignments: &[u32], labels: &[Option<L>]) -> Option<f64> {
    let mut table: BTreeMap<u32, BTreeMap<L, u32>> = BTreeMap::new();
    let mut n = 0u64;
    for (&s, l) in assignments.iter().zip(labels) {
        if let Some(l) = l {
            *table.entry(s).or_default().entry(l.clone()).or_default() += 1;
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let hit: u64 = table
        .values()
        .map(|m| m.values().copied().max().unwrap_or(0) as u64)
        .sum();
    Some(hit as f64 / n as f64)
}

/// 30° heading bin (0..12) of a heading in radians, bins centred on multiples of 30°.
pub fn heading_bin(heading_rad: f64) -> u32 {
    let deg = heading_rad.to_degrees().rem_euclid(360.0);
    (((deg + 15.0) / 30.0).floor() as u32) % 12
}

/// Purity against region label and against (region, heading bin) for a simulated dataset.
pub fn region_purities(dataset: &Dataset, assignments: &[u32]) -> (Option<f64>, Option<f64>) {
    let regions: Vec<Option<String>> = dataset.meta().iter().map(|m| m.region.clone()).collect();
    let with_heading: Vec<Option<(String, u32)>> = dataset
        .meta()
        .iter()
        .map(|m| match (&m.region, m.start_pose) {
            (Some(r), Some(p)) => Some((r.clone(), heading_bin(p.heading_rad))),
            _ => None,
        })
        .collect();
    (
        purity(assignments, &regions),
        purity(assignments, &with_heading),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn purity_by_hand() {
        let a = [0, 0, 0, 1, 1, 2];
        let l = [Some("x"), Some("x"), Some("y"), Some("y"), Some("y"), None];
        assert_eq!(purity(&a, &l), Some(4.0 / 5.0));
        assert_eq!(purity::<&str>(&a, &[None; 6]), None);
    }

    #[test]
    fn heading_bins_centre_on_multiples_of_30() {
        assert_eq!(heading_bin(0.0), 0);
        assert_eq!(heading_bin(14.9f64.to_radians()), 0);
        assert_eq!(heading_bin(15.1f64.to_radians()), 1);
        assert_eq!(heading_bin((-20.0f64).to_radians()), 11);
        assert_eq!(heading_bin(180f64.to_radians()), 6);
    }
}
