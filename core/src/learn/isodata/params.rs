//! ISODATA parameters: a builder with documented defaults, checked into a valid form before `fit`.

use serde::{Deserialize, Serialize};

use super::IsodataError;

/// The defaults, in one place. They are tuned for what this project feeds ISODATA: the scores of
/// standardized 48-value sonar sequences on the components covering 80 % of the variance (10-11 of
/// them), a few hundred to a few thousand sequences, not whitened.
///
/// Reasoning, from the scale of those scores: the kept eigenvalues sum to about 0.8 · 48 ≈ 38, so a
/// sequence lies on average √38 ≈ 6 from the mean, and the per-component standard deviations run
/// from about 2.6 (first component) down to about 1.1 (last kept). The paper found 117 states in
/// 3000 corridor sequences (≈ 26 per state) and 16 in 300 lab sequences (≈ 19 per state).
///
/// Checked on the bundled worlds with the default exploration (`sonarmap explore`, seed 7, then
/// `sonarmap learn` with these defaults): `corridors` 3000 sequences → 11 components, 117 states;
/// `lab` 300 → 19 states; `office` 3000 → 120 states. Raising `K` to 100 changes `corridors` only
/// to 123 states (the thresholds, not `K`, decide there); lowering it to 20 gives 45.
pub mod defaults {
    /// Centres drawn from the data (k-means++) to start with. Few: splitting grows the count to
    /// where the data asks, and a small start keeps the seeding cheap.
    pub const INITIAL_CLUSTERS: u32 = 10;
    /// `K`, the desired number of clusters. ISODATA splits freely while there are at most `K/2`
    /// clusters and lumps when there are at least `2K`, so the result lands roughly in
    /// `K/2 ..= 2K`: 60 gives 30-120 states, around the paper's 117 for 3000 sequences and still
    /// leaving ≥ 20 sequences per state for the transition counts on smaller data sets.
    pub const DESIRED_CLUSTERS: u32 = 60;
    /// `θ_N`: a cluster with fewer members is discarded and its members reassigned. A state needs
    /// several visits for its 7 action rows to say anything; 8 sequences is about one per action.
    /// It also means only clusters above `2(θ_N + 1) = 18` members split (unless there are at most
    /// `K/2` clusters), so both halves can survive.
    pub const MIN_MEMBERS: u32 = 8;
    /// `θ_S`: a cluster whose largest per-dimension standard deviation exceeds this may split. About
    /// half the weakest kept component's spread over the whole data set (≈ 1.1): a state that still
    /// spreads more than that along some kept component mixes distinct local structures.
    pub const MAX_STD: f64 = 0.6;
    /// `θ_C`: centres closer than this are lumped. One standard deviation of the weakest kept
    /// component: closer states are not reliably told apart by a single noisy sequence.
    pub const MIN_CENTRE_DISTANCE: f64 = 1.0;
    /// `L`: at most this many pairs are lumped per iteration (Tou & Gonzalez suggest a small number
    /// so that lumping stays local).
    pub const MAX_MERGES: u32 = 4;
    /// `I`: iterations of the split/lump loop.
    pub const MAX_ITERATIONS: u32 = 40;
    /// `γ`: a split moves the two new centres `± γ·σ_max` along the dimension of largest spread
    /// (Tou & Gonzalez: `0 < γ ≤ 1`; 0.5 puts them near the halves' means for a normal spread).
    pub const SPLIT_FRACTION: f64 = 0.5;
    /// Seed of the k-means++ initial draw.
    pub const SEED: u64 = 0;
}

/// ISODATA parameters (Ball & Hall; Tou & Gonzalez's formulation), built with chained setters and
/// checked by [`IsodataParams::check`]. Defaults are in [`defaults`] with the reasons.
///
/// ```
/// use sonarmap_core::learn::isodata::IsodataParams;
/// let params = IsodataParams::default().desired_clusters(16).seed(7).check().unwrap();
/// assert_eq!(params.desired_clusters(), 16);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IsodataParams {
    initial_clusters: u32,
    desired_clusters: u32,
    min_members: u32,
    max_std: f64,
    min_centre_distance: f64,
    max_merges: u32,
    max_iterations: u32,
    split_fraction: f64,
    seed: u64,
}

impl Default for IsodataParams {
    fn default() -> Self {
        Self {
            initial_clusters: defaults::INITIAL_CLUSTERS,
            desired_clusters: defaults::DESIRED_CLUSTERS,
            min_members: defaults::MIN_MEMBERS,
            max_std: defaults::MAX_STD,
            min_centre_distance: defaults::MIN_CENTRE_DISTANCE,
            max_merges: defaults::MAX_MERGES,
            max_iterations: defaults::MAX_ITERATIONS,
            split_fraction: defaults::SPLIT_FRACTION,
            seed: defaults::SEED,
        }
    }
}

macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident: $ty:ty;)*) => {
        impl IsodataParams {
            $(
                $(#[$doc])*
                #[must_use]
                pub fn $name(mut self, value: $ty) -> Self {
                    self.$name = value;
                    self
                }
            )*
        }
        impl CheckedIsodataParams {
            $(
                $(#[$doc])*
                pub fn $name(&self) -> $ty {
                    self.0.$name
                }
            )*
        }
    };
}

setters! {
    /// Centres drawn from the data to start with (k-means++; at most the number of distinct
    /// points), `>= 1`.
    initial_clusters: u32;
    /// `K`, the desired number of clusters, `>= 1`.
    desired_clusters: u32;
    /// `θ_N`, the fewest members a cluster may keep, `>= 1`.
    min_members: u32;
    /// `θ_S`, the split threshold on a cluster's largest per-dimension standard deviation, finite `> 0`.
    max_std: f64;
    /// `θ_C`, the lumping threshold on the distance between centres, finite `>= 0`.
    min_centre_distance: f64;
    /// `L`, the most pairs lumped per iteration (0 disables lumping).
    max_merges: u32;
    /// `I`, iterations of the split/lump loop, `>= 1`.
    max_iterations: u32;
    /// `γ`, the split offset as a fraction of `σ_max`, in `(0, 1]`.
    split_fraction: f64;
    /// Seed of the initial draw.
    seed: u64;
}

impl IsodataParams {
    /// Starts from the defaults (the same as [`Default::default`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Checks every parameter, naming the first bad one and the range it must lie in.
    pub fn check(self) -> Result<CheckedIsodataParams, IsodataError> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(IsodataError::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        if self.initial_clusters == 0 {
            return bad("initial_clusters", 0.0, "an integer >= 1");
        }
        if self.desired_clusters == 0 {
            return bad("desired_clusters", 0.0, "an integer >= 1");
        }
        if self.min_members == 0 {
            return bad("min_members", 0.0, "an integer >= 1");
        }
        if !(self.max_std.is_finite() && self.max_std > 0.0) {
            return bad("max_std", self.max_std, "a finite number > 0");
        }
        if !(self.min_centre_distance.is_finite() && self.min_centre_distance >= 0.0) {
            return bad(
                "min_centre_distance",
                self.min_centre_distance,
                "a finite number >= 0",
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "an integer >= 1");
        }
        if !(self.split_fraction > 0.0 && self.split_fraction <= 1.0) {
            return bad("split_fraction", self.split_fraction, "a number in (0, 1]");
        }
        Ok(CheckedIsodataParams(self))
    }
}

/// Parameters that passed [`IsodataParams::check`]; read them with the getters of the same names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CheckedIsodataParams(IsodataParams);

impl CheckedIsodataParams {
    /// The parameters as built.
    pub fn params(&self) -> &IsodataParams {
        &self.0
    }
}

impl Default for CheckedIsodataParams {
    /// The defaults, which are valid.
    fn default() -> Self {
        CheckedIsodataParams(IsodataParams::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_the_check() {
        let checked = IsodataParams::new().check();
        assert_eq!(checked, Ok(CheckedIsodataParams::default()));
    }

    #[test]
    fn bad_values_are_rejected_by_name() {
        let cases: Vec<(IsodataParams, &str)> = vec![
            (IsodataParams::new().initial_clusters(0), "initial_clusters"),
            (IsodataParams::new().desired_clusters(0), "desired_clusters"),
            (IsodataParams::new().min_members(0), "min_members"),
            (IsodataParams::new().max_std(0.0), "max_std"),
            (IsodataParams::new().max_std(f64::NAN), "max_std"),
            (
                IsodataParams::new().min_centre_distance(-1.0),
                "min_centre_distance",
            ),
            (
                IsodataParams::new().min_centre_distance(f64::INFINITY),
                "min_centre_distance",
            ),
            (IsodataParams::new().max_iterations(0), "max_iterations"),
            (IsodataParams::new().split_fraction(0.0), "split_fraction"),
            (IsodataParams::new().split_fraction(1.5), "split_fraction"),
        ];
        for (params, expected) in cases {
            match params.check() {
                Err(IsodataError::InvalidParameter { name, .. }) => assert_eq!(name, expected),
                other => panic!("{expected}: {other:?}"),
            }
        }
        let message = IsodataParams::new()
            .max_std(-2.0)
            .check()
            .expect_err("negative max_std")
            .to_string();
        assert!(
            message.contains("max_std") && message.contains("> 0"),
            "{message}"
        );
    }

    #[test]
    fn serde_fills_missing_fields_with_defaults() {
        let params: IsodataParams =
            serde_json::from_str(r#"{"desired_clusters": 16}"#).expect("partial params parse");
        assert_eq!(params, IsodataParams::new().desired_clusters(16));
        assert!(serde_json::from_str::<IsodataParams>(r#"{"desired": 16}"#).is_err());
    }
}
