//! Stable sorting through one shared copy of the standard library's sort.
//!
//! Every `slice::sort_by` with its own element type or closure compiles to a full copy of the
//! sort (about 3 KB of WebAssembly each, and core had a dozen). The functions here sort the
//! positions `0..n` instead, in one non-generic function that takes the comparison as a `&dyn`
//! closure, and then move the elements into that order in place (following the permutation's
//! cycles, so nothing is cloned). A stable sort's result is fixed by the comparison alone, so
//! each function gives exactly the order of its `slice` namesake.
//!
//! For the few small sorts off the hot paths (turn orders, merge candidates, label orders);
//! sorts inside per-scan loops stay on `slice::sort_unstable_by`.

use std::cmp::Ordering;

/// `v.sort_by(cmp)`: stable, in place.
pub fn sort_by<T>(v: &mut [T], cmp: impl Fn(&T, &T) -> Ordering) {
    let mut order = sorted_positions(v.len(), &|a, b| cmp(&v[a], &v[b]));
    permute(v, &mut order);
}

/// `v.sort_by_key(key)`: stable, in place.
pub fn sort_by_key<T, K: Ord>(v: &mut [T], key: impl Fn(&T) -> K) {
    sort_by(v, |a, b| key(a).cmp(&key(b)));
}

/// `v.sort()`: stable, in place.
pub fn sort<T: Ord>(v: &mut [T]) {
    sort_by(v, T::cmp);
}

/// The positions `0..n` stably sorted by `cmp` (the one instantiation of the standard sort).
#[inline(never)]
fn sorted_positions(n: usize, cmp: &dyn Fn(usize, usize) -> Ordering) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| cmp(a, b));
    order
}

/// Rearranges `v` so that position `i` holds what was at `order[i]`, by swaps along the cycles
/// of the permutation. `order` is used up (each visited position is set to itself).
fn permute<T>(v: &mut [T], order: &mut [usize]) {
    for start in 0..v.len() {
        if order[start] == start {
            continue;
        }
        let mut j = start;
        loop {
            let k = order[j];
            order[j] = j;
            if k == start {
                break;
            }
            v.swap(j, k);
            j = k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (this layer imports nothing, not even `rng`).
    struct Lcg(u64);
    impl Lcg {
        fn next_u64(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            self.0 >> 17
        }
    }

    /// Random (key, tag) pairs with many equal keys, so stability shows: the tag is the original
    /// position.
    fn pairs(rng: &mut Lcg, n: usize, keys: u64) -> Vec<(u64, usize)> {
        (0..n).map(|i| (rng.next_u64() % keys, i)).collect()
    }

    #[test]
    fn the_order_is_exactly_the_standard_stable_sorts() {
        let mut rng = Lcg(11);
        for n in [0, 1, 2, 3, 7, 20, 21, 100, 1000] {
            for keys in [1, 2, 5, 1000] {
                let v = pairs(&mut rng, n, keys);
                let mut want = v.clone();
                want.sort_by_key(|a| a.0);
                let mut got = v.clone();
                sort_by(&mut got, |a, b| a.0.cmp(&b.0));
                assert_eq!(got, want, "sort_by, n {n}, keys {keys}");
                let mut got = v.clone();
                sort_by_key(&mut got, |a| std::cmp::Reverse(a.0));
                want.sort_by_key(|a| std::cmp::Reverse(a.0));
                assert_eq!(got, want, "sort_by_key, n {n}, keys {keys}");
                let mut got = v.clone();
                sort(&mut got);
                let mut want = v;
                want.sort();
                assert_eq!(got, want, "sort, n {n}, keys {keys}");
            }
        }
    }

    #[test]
    fn floats_with_total_cmp_and_elements_that_cannot_be_cloned() {
        let mut rng = Lcg(3);
        let v: Vec<f64> = (0..500)
            .map(|_| (rng.next_u64() % 50) as f64 - 25.5)
            .chain([f64::NAN, -0.0, 0.0, f64::INFINITY])
            .collect();
        let mut want = v.clone();
        want.sort_by(f64::total_cmp);
        let mut got = v;
        sort_by(&mut got, f64::total_cmp);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&want));
        // Boxes move; none is cloned.
        let mut boxed: Vec<Box<u32>> = [5, 3, 9, 3, 1].into_iter().map(Box::new).collect();
        sort_by_key(&mut boxed, |b| **b);
        assert_eq!(
            boxed.iter().map(|b| **b).collect::<Vec<_>>(),
            [1, 3, 3, 5, 9]
        );
    }
}
