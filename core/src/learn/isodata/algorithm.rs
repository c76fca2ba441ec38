//! The ISODATA iteration (Tou & Gonzalez, *Pattern Recognition Principles*, 1974, §3.3.6).
//!
//! Per iteration `t = 1..=I`:
//! 1. assign every point to its nearest centre (exact squared Euclidean distance, lowest index on
//!    ties);
//! 2. discard clusters with fewer than `θ_N` members and reassign their points (if every cluster is
//!    that small, the largest is kept);
//! 3. move each centre to the mean of its members; compute each cluster's mean distance `D_j` to
//!    its centre, the overall `D̄ = Σ n_j D_j / N` and the per-dimension standard deviations;
//! 4. on the last iteration stop here; if there are at most `K/2` clusters, or on an odd iteration
//!    with fewer than `2K`, try to split: a cluster `j` with `σ_max > θ_S` and either
//!    (`D_j > D̄` and `n_j > 2(θ_N + 1)`) or at most `K/2` clusters is replaced by two centres
//!    `z_j ± γ σ_max` along its dimension of largest spread (appended second);
//! 5. if nothing split: take the `L` closest pairs of centres nearer than `θ_C` in ascending order
//!    and lump each pair neither of whose members was lumped already in this iteration, into the
//!    member-weighted mean.
//!
//! The loop also stops early when an iteration neither changed an assignment nor split, lumped or
//! discarded, after an iteration that did none of that either. If it ran to `I`, plain k-means passes
//! (steps 1-3, at most `I` of them) then settle the assignment, and a last assignment makes sure
//! every point belongs to the nearest of the final centres; empty clusters are dropped. Finally the
//! clusters are renumbered by size (largest first; ties by earliest member).

use super::{CheckedIsodataParams, Clustering, IsodataError, IterationRecord};
use crate::learn::kernels::{assign, squared_distance, AssignOutput, AssignTotals, CentreTable};
use crate::rng::SimRng;

/// Totals of one [`assign_and_update`] pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassStats {
    /// Sum over points of the squared distance to the nearest centre.
    pub sse: f64,
    /// Points whose assignment differs from the one passed in.
    pub changed: u64,
    /// Members per centre.
    pub sizes: Vec<u32>,
}

/// One k-means assignment-and-update pass (the inner loop of ISODATA, public for benchmarks and
/// experiments): every point of `data` (`n × dims`) goes to its nearest centre of `centres`
/// (row-major, `c × dims`), written to `assignments` (length `n`; its previous content is
/// compared with to count changes and, where it names a centre, used as a hint: the pass then
/// skips the centres the triangle inequality rules out, which never changes the result), and
/// `new_centres` (length `c × dims`) receives the members'
/// means (an empty centre keeps its old position).
pub fn assign_and_update(
    data: &[f64],
    dims: usize,
    centres: &[f64],
    assignments: &mut [u32],
    new_centres: &mut [f64],
) -> Result<PassStats, IsodataError> {
    let n = check_points(data, dims)?;
    if centres.is_empty() || centres.len() % dims != 0 {
        return Err(IsodataError::BadCentres {
            len: centres.len() as u64,
            dims: dims as u32,
        });
    }
    if let Some(pos) = centres.iter().position(|v| !v.is_finite()) {
        return Err(IsodataError::NonFiniteCentre {
            centre: (pos / dims) as u64,
            dim: (pos % dims) as u32,
            value: centres[pos],
        });
    }
    check_output("assignments", assignments.len(), n)?;
    check_output("new_centres", new_centres.len(), centres.len())?;
    let table = CentreTable::new(centres, dims);
    let mut counts = vec![0u64; table.count()];
    let totals = assign(
        data,
        &table,
        AssignOutput {
            assignments,
            min_sq: None,
            sums: new_centres,
            counts: &mut counts,
        },
    );
    means_in_place(new_centres, &counts, centres, dims);
    Ok(PassStats {
        sse: totals.sse,
        changed: totals.changed,
        sizes: counts.iter().map(|&c| u32_saturating(c)).collect(),
    })
}

/// Clusters `data` (`n × dims`, row-major) with ISODATA under `params`.
pub fn fit(
    data: &[f64],
    dims: usize,
    params: &CheckedIsodataParams,
) -> Result<Clustering, IsodataError> {
    fit_with_progress(data, dims, params, &mut |_| {})
}

/// Share of the progress fraction that the ISODATA iterations take; the plain k-means passes
/// that settle a run which did not converge take the rest.
const ITERATIONS_SHARE: f64 = 0.8;

/// [`fit`], reporting after each pass the fraction of the run done: iteration `t` of at most `I`
/// is `0.8 t / I`, a settling k-means pass `e` is `0.8 + 0.2 e / I`, and the end is exactly 1.
/// A run that converges early jumps to 1. Fractions never decrease.
pub fn fit_with_progress(
    data: &[f64],
    dims: usize,
    params: &CheckedIsodataParams,
    progress: &mut dyn FnMut(f64),
) -> Result<Clustering, IsodataError> {
    let n = check_points(data, dims)?;
    let mut rng = SimRng::seed_from_u64(params.seed());
    let centres = initial_centres(data, dims, n, params.initial_clusters() as usize, &mut rng);
    let mut st = State {
        data,
        dims,
        centres,
        assignments: vec![u32::MAX; n],
        min_sq: vec![0.0; n],
        sums: Vec::new(),
        counts: Vec::new(),
    };
    let max_iterations = params.max_iterations();
    let mut history = Vec::new();
    let mut previous_structural = true;
    let mut converged = false;
    let mut iteration = 0;
    while iteration < max_iterations {
        iteration += 1;
        let last = iteration == max_iterations;
        let totals = st.assign();
        let discarded = st.discard_small(params.min_members());
        st.update();
        let (mut splits, mut merges) = (0, 0);
        if !last {
            let nc = st.count();
            let desired = params.desired_clusters() as usize;
            let few = 2 * nc <= desired;
            let split_step = few || (iteration % 2 == 1 && nc < 2 * desired);
            if split_step {
                splits = st.split(params, few);
            }
            if splits == 0 {
                merges = st.lump(params);
            }
        }
        history.push(IterationRecord {
            iteration,
            clusters: u32_saturating(st.count() as u64),
            splits,
            merges,
            discarded,
            sse: totals.sse,
        });
        let structural = discarded + splits + merges > 0;
        if !structural && !previous_structural && totals.changed == 0 {
            converged = true;
            break;
        }
        previous_structural = structural;
        progress(ITERATIONS_SHARE * f64::from(iteration) / f64::from(max_iterations));
    }
    if !converged {
        // Settle with plain k-means passes (θ_N still applies), then one last assignment.
        for extra in 1..=max_iterations {
            let totals = st.assign();
            let discarded = st.discard_small(params.min_members());
            st.update();
            history.push(IterationRecord {
                iteration: iteration.saturating_add(extra),
                clusters: u32_saturating(st.count() as u64),
                splits: 0,
                merges: 0,
                discarded,
                sse: totals.sse,
            });
            if totals.changed == 0 && discarded == 0 {
                converged = true;
                break;
            }
            progress(
                ITERATIONS_SHARE
                    + (1.0 - ITERATIONS_SHARE) * f64::from(extra) / f64::from(max_iterations),
            );
        }
        if !converged {
            st.assign();
            st.drop_empty();
        }
    }
    let clustering = st.finish(history);
    progress(1.0);
    Ok(clustering)
}

/// Working state of one run.
#[derive(Clone)]
struct State<'a> {
    data: &'a [f64],
    dims: usize,
    /// Centres, row-major `count × dims`.
    centres: Vec<f64>,
    assignments: Vec<u32>,
    /// Squared distance of each point to its centre at the last assignment.
    min_sq: Vec<f64>,
    /// Per-centre coordinate sums and member counts of the last assignment.
    sums: Vec<f64>,
    counts: Vec<u64>,
}

impl State<'_> {
    fn count(&self) -> usize {
        self.centres.len() / self.dims
    }

    fn centre(&self, c: usize) -> &[f64] {
        &self.centres[c * self.dims..(c + 1) * self.dims]
    }

    /// Step 1: a full assignment pass.
    fn assign(&mut self) -> AssignTotals {
        let table = CentreTable::new(&self.centres, self.dims);
        self.sums.resize(self.centres.len(), 0.0);
        self.counts.resize(self.count(), 0);
        assign(
            self.data,
            &table,
            AssignOutput {
                assignments: &mut self.assignments,
                min_sq: Some(&mut self.min_sq),
                sums: &mut self.sums,
                counts: &mut self.counts,
            },
        )
    }

    /// Step 2: removes the clusters with fewer than `min_members` members (all but the largest if
    /// every cluster is that small) and reassigns. Returns how many were removed.
    fn discard_small(&mut self, min_members: u32) -> u32 {
        let min = u64::from(min_members);
        let mut keep: Vec<bool> = self.counts.iter().map(|&c| c >= min).collect();
        if !keep.iter().any(|&k| k) {
            let mut largest = 0;
            for (c, &n) in self.counts.iter().enumerate() {
                if n > self.counts[largest] {
                    largest = c;
                }
            }
            if let Some(k) = keep.get_mut(largest) {
                *k = true;
            }
        }
        let removed = keep.iter().filter(|&&k| !k).count();
        if removed > 0 {
            self.retain_centres(&keep, None);
            // Points of kept clusters keep their nearest centre; the others move to theirs.
            self.assign_orphans();
        }
        u32_saturating(removed as u64)
    }

    /// The assignment right after [`State::retain_centres`] dropped centres (no centre moved):
    /// exactly what [`State::assign`] gives, at the cost of the orphaned points alone. A point
    /// whose centre survived keeps it and its distance (dropping other centres brings none
    /// nearer, and the survivors keep their order, so ties resolve as before); a point without
    /// one (label `u32::MAX`) gets its nearest survivor by the same exact search; sums and counts
    /// are then added up in point order, as `assign` does.
    fn assign_orphans(&mut self) {
        let dims = self.dims;
        let orphans: Vec<usize> = (0..self.assignments.len())
            .filter(|&i| self.assignments[i] == u32::MAX)
            .collect();
        if !orphans.is_empty() {
            let table = CentreTable::without_hints(&self.centres, dims);
            let mut points = Vec::with_capacity(orphans.len() * dims);
            for &i in &orphans {
                points.extend_from_slice(&self.data[i * dims..(i + 1) * dims]);
            }
            let mut labels = vec![u32::MAX; orphans.len()];
            let mut sq = vec![0.0; orphans.len()];
            let mut sums = vec![0.0; self.centres.len()];
            let mut counts = vec![0u64; table.count()];
            assign(
                &points,
                &table,
                AssignOutput {
                    assignments: &mut labels,
                    min_sq: Some(&mut sq),
                    sums: &mut sums,
                    counts: &mut counts,
                },
            );
            for ((&i, &label), &d) in orphans.iter().zip(&labels).zip(&sq) {
                self.assignments[i] = label;
                self.min_sq[i] = d;
            }
        }
        self.sums.clear();
        self.sums.resize(self.centres.len(), 0.0);
        self.counts.clear();
        self.counts.resize(self.count(), 0);
        for (x, &a) in self.data.chunks_exact(dims).zip(&self.assignments) {
            let b = a as usize;
            self.counts[b] += 1;
            for (s, &v) in self.sums[b * dims..(b + 1) * dims].iter_mut().zip(x) {
                *s += v;
            }
        }
    }

    /// Drops the centres with `keep[c] == false` (order preserved) and relabels the points so the
    /// labels stay good hints for the next assignment: a point of a dropped centre takes the label
    /// of `into[c]` if that is kept (a lumped pair), no label (`u32::MAX`) otherwise.
    fn retain_centres(&mut self, keep: &[bool], into: Option<&[usize]>) {
        let dims = self.dims;
        let mut kept = Vec::with_capacity(self.centres.len());
        let mut new_index = vec![u32::MAX; keep.len()];
        let mut next = 0u32;
        for (c, (centre, &k)) in self.centres.chunks_exact(dims).zip(keep).enumerate() {
            if k {
                kept.extend_from_slice(centre);
                new_index[c] = next;
                next += 1;
            }
        }
        let label: Vec<u32> = (0..keep.len())
            .map(|c| {
                if keep[c] {
                    new_index[c]
                } else {
                    into.and_then(|t| t.get(c))
                        .and_then(|&t| new_index.get(t))
                        .copied()
                        .unwrap_or(u32::MAX)
                }
            })
            .collect();
        for a in &mut self.assignments {
            *a = label.get(*a as usize).copied().unwrap_or(u32::MAX);
        }
        self.centres = kept;
    }

    /// Step 3: centres to their members' means (empty clusters stay put).
    fn update(&mut self) {
        let old = self.centres.clone();
        self.centres.copy_from_slice(&self.sums);
        means_in_place(&mut self.centres, &self.counts, &old, self.dims);
    }

    /// Per-cluster mean distance to the centre (`D_j`) and per-dimension population standard
    /// deviation (`count × dims`), about the current centres.
    fn spreads(&self) -> (Vec<f64>, Vec<f64>) {
        let dims = self.dims;
        let count = self.count();
        let mut dist_sum = vec![0.0; count];
        let mut sq = vec![0.0; count * dims];
        for (x, &a) in self.data.chunks_exact(dims).zip(&self.assignments) {
            let c = a as usize;
            let centre = &self.centres[c * dims..(c + 1) * dims];
            let mut s = 0.0;
            for ((q, &xv), &cv) in sq[c * dims..(c + 1) * dims].iter_mut().zip(x).zip(centre) {
                let t = xv - cv;
                *q += t * t;
                s += t * t;
            }
            dist_sum[c] += s.sqrt();
        }
        for (c, &n) in self.counts.iter().enumerate() {
            if n > 0 {
                let nf = n as f64;
                dist_sum[c] /= nf;
                for q in &mut sq[c * dims..(c + 1) * dims] {
                    *q = (*q / nf).sqrt();
                }
            }
        }
        (dist_sum, sq)
    }

    /// Step 4: splits the qualifying clusters; returns how many split.
    fn split(&mut self, params: &CheckedIsodataParams, few: bool) -> u32 {
        let dims = self.dims;
        let (mean_dist, stds) = self.spreads();
        let total: f64 = mean_dist
            .iter()
            .zip(&self.counts)
            .map(|(&d, &n)| d * n as f64)
            .sum();
        let overall = total / self.assignments.len() as f64;
        let min_split_members = 2 * (u64::from(params.min_members()) + 1);
        let mut appended = Vec::new();
        let mut splits = 0u32;
        for c in 0..self.count() {
            let std_c = &stds[c * dims..(c + 1) * dims];
            let mut widest = 0;
            for (d, &s) in std_c.iter().enumerate() {
                if s > std_c[widest] {
                    widest = d;
                }
            }
            let sigma_max = std_c[widest];
            let big = mean_dist[c] > overall && self.counts[c] > min_split_members;
            if sigma_max > params.max_std() && (big || few) {
                let offset = params.split_fraction() * sigma_max;
                let mut plus = self.centre(c).to_vec();
                plus[widest] += offset;
                self.centres[c * dims + widest] -= offset;
                appended.extend_from_slice(&plus);
                splits += 1;
            }
        }
        self.centres.extend_from_slice(&appended);
        splits
    }

    /// Step 5: lumps up to `L` close pairs; returns how many pairs were lumped.
    fn lump(&mut self, params: &CheckedIsodataParams) -> u32 {
        let limit = params.max_merges() as usize;
        let theta = params.min_centre_distance();
        if limit == 0 || theta <= 0.0 {
            return 0;
        }
        let threshold = theta * theta;
        let count = self.count();
        let mut pairs = Vec::new();
        for i in 0..count {
            for j in i + 1..count {
                let d = squared_distance(self.centre(i), self.centre(j));
                if d < threshold {
                    pairs.push((d, i, j));
                }
            }
        }
        crate::order::sort_by(&mut pairs, |a, b| {
            a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
        });
        pairs.truncate(limit);
        let dims = self.dims;
        let mut lumped = vec![false; count];
        let mut keep = vec![true; count];
        let mut into: Vec<usize> = (0..count).collect();
        let mut merges = 0u32;
        for &(_, i, j) in &pairs {
            if lumped[i] || lumped[j] {
                continue;
            }
            let (ni, nj) = (self.counts[i] as f64, self.counts[j] as f64);
            let (wi, wj) = if ni + nj > 0.0 {
                (ni / (ni + nj), nj / (ni + nj))
            } else {
                (0.5, 0.5)
            };
            for d in 0..dims {
                let zi = self.centres[i * dims + d];
                let zj = self.centres[j * dims + d];
                self.centres[i * dims + d] = wi * zi + wj * zj;
            }
            self.counts[i] += self.counts[j];
            lumped[i] = true;
            lumped[j] = true;
            keep[j] = false;
            into[j] = i;
            merges += 1;
        }
        if merges > 0 {
            self.retain_centres(&keep, Some(&into));
            let counts = std::mem::take(&mut self.counts);
            self.counts = counts
                .into_iter()
                .zip(&keep)
                .filter_map(|(n, &k)| k.then_some(n))
                .collect();
        }
        merges
    }

    /// Removes clusters without members after a final assignment, relabelling the points.
    fn drop_empty(&mut self) {
        let keep: Vec<bool> = self.counts.iter().map(|&n| n > 0).collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        // No point carries a dropped label, so every point keeps a label.
        self.retain_centres(&keep, None);
        self.counts.retain(|&n| n > 0);
    }

    /// Renumbers (largest first, ties by earliest member) and packages the result.
    fn finish(self, history: Vec<IterationRecord>) -> Clustering {
        let dims = self.dims;
        let count = self.count();
        let mut first_member = vec![usize::MAX; count];
        let mut sq_sum = vec![0.0; count];
        for (i, (&a, &d)) in self.assignments.iter().zip(&self.min_sq).enumerate() {
            let c = a as usize;
            if first_member[c] == usize::MAX {
                first_member[c] = i;
            }
            sq_sum[c] += d;
        }
        let mut order: Vec<usize> = (0..count).collect();
        crate::order::sort_by(&mut order, |&a, &b| {
            self.counts[b]
                .cmp(&self.counts[a])
                .then(first_member[a].cmp(&first_member[b]))
        });
        let mut label = vec![0u32; count];
        for (new, &old) in order.iter().enumerate() {
            label[old] = new as u32;
        }
        Clustering {
            dims: dims as u32,
            centres: order.iter().map(|&c| self.centre(c).to_vec()).collect(),
            assignments: self
                .assignments
                .iter()
                .map(|&a| label[a as usize])
                .collect(),
            sizes: order
                .iter()
                .map(|&c| u32_saturating(self.counts[c]))
                .collect(),
            spread: order
                .iter()
                .map(|&c| {
                    let n = self.counts[c];
                    if n == 0 {
                        0.0
                    } else {
                        (sq_sum[c] / n as f64).sqrt()
                    }
                })
                .collect(),
            history,
        }
    }
}

/// k-means++ seeding: the first centre uniformly, each next one with probability proportional to
/// the squared distance to the nearest centre chosen so far. Centres are distinct points; fewer than
/// `k` when the data has fewer distinct points.
fn initial_centres(data: &[f64], dims: usize, n: usize, k: usize, rng: &mut SimRng) -> Vec<f64> {
    let point = |i: usize| &data[i * dims..(i + 1) * dims];
    let first = rng.below(n as u64) as usize;
    let mut centres = point(first).to_vec();
    let mut nearest: Vec<f64> = (0..n)
        .map(|i| squared_distance(point(i), point(first)))
        .collect();
    while centres.len() / dims < k {
        let total: f64 = nearest.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            break;
        }
        let target = rng.uniform() * total;
        let mut running = 0.0;
        let mut pick = None;
        for (i, &d) in nearest.iter().enumerate() {
            if d > 0.0 {
                running += d;
                pick = Some(i);
                if running > target {
                    break;
                }
            }
        }
        let Some(pick) = pick else { break };
        centres.extend_from_slice(point(pick));
        for (i, d) in nearest.iter_mut().enumerate() {
            let e = squared_distance(point(i), point(pick));
            if e < *d {
                *d = e;
            }
        }
    }
    centres
}

/// Divides per-centre sums by counts in place; a centre without members takes `fallback`'s value.
fn means_in_place(sums: &mut [f64], counts: &[u64], fallback: &[f64], dims: usize) {
    for ((s, &n), old) in sums
        .chunks_exact_mut(dims)
        .zip(counts)
        .zip(fallback.chunks_exact(dims))
    {
        if n == 0 {
            s.copy_from_slice(old);
        } else {
            let nf = n as f64;
            for v in s {
                *v /= nf;
            }
        }
    }
}

/// Validates the points and returns how many there are.
fn check_points(data: &[f64], dims: usize) -> Result<usize, IsodataError> {
    if dims == 0 || u32::try_from(dims).is_err() {
        return Err(IsodataError::BadDims { dims: dims as u64 });
    }
    if data.len() % dims != 0 {
        return Err(IsodataError::RaggedData {
            len: data.len() as u64,
            dims: dims as u32,
        });
    }
    if data.is_empty() {
        return Err(IsodataError::NoPoints);
    }
    if let Some(pos) = data.iter().position(|v| !v.is_finite()) {
        return Err(IsodataError::NonFinite {
            point: (pos / dims) as u64,
            dim: (pos % dims) as u32,
            value: data[pos],
        });
    }
    Ok(data.len() / dims)
}

fn check_output(name: &'static str, found: usize, expected: usize) -> Result<(), IsodataError> {
    if found == expected {
        Ok(())
    } else {
        Err(IsodataError::OutputLength {
            name,
            expected: expected as u64,
            found: found as u64,
        })
    }
}

fn u32_saturating(x: u64) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests;
