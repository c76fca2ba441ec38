//! Goals: a state, a set of states, or a labelled region of the world.
//!
//! A [`Goal`] is a weight `g(s) ∈ [0, 1]` per state: the probability that being in state `s`
//! means being at the goal. A state or a set of states has weight 1 on its states. A region goal
//! ([`RegionGoal`]: every polygon with a label, or the `i`-th one) gives each state the fraction
//! of its training sequences that start inside the region: that is what the map knows about where
//! its states are (states are local structures seen from a posture, so one state can occur in
//! several places, and a small region is rarely a whole state).

use super::NavError;
use crate::dataset::SequenceMeta;
use crate::geom::DVec2;
use crate::world::{Region, World};

/// A state belongs to a goal when its weight is at least this (the default of
/// [`Goal::hardened`]'s threshold in `sonarmap navigate --goal-threshold`, the experiments and the
/// page, and of the goal states they report).
pub const DEFAULT_GOAL_THRESHOLD: f64 = 0.5;

/// Per-state goal weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    weights: Vec<f64>,
    /// For a region goal: whether each training sequence starts inside the region.
    inside: Option<Vec<bool>>,
}

impl Goal {
    /// One state of a map with `n_states` states.
    pub fn state(n_states: u32, state: u32) -> Result<Goal, NavError> {
        Self::states(n_states, &[state])
    }

    /// A set of states (weight 1 each).
    pub fn states(n_states: u32, states: &[u32]) -> Result<Goal, NavError> {
        let mut weights = vec![0.0; n_states as usize];
        for &s in states {
            let slot = weights
                .get_mut(s as usize)
                .ok_or(NavError::StateOutOfRange { state: s, n_states })?;
            *slot = 1.0;
        }
        Self::from_weights(weights)
    }

    /// Explicit weights, each in `[0, 1]`, at least one positive.
    pub fn from_weights(weights: Vec<f64>) -> Result<Goal, NavError> {
        if let Some(w) = weights
            .iter()
            .find(|w| !(w.is_finite() && (0.0..=1.0).contains(*w)))
        {
            return Err(NavError::Invalid {
                field: "goal weights",
                expected: "numbers in [0, 1]",
                found: w.to_string(),
            });
        }
        if !weights.iter().any(|w| *w > 0.0) {
            return Err(NavError::EmptyGoal);
        }
        Ok(Goal {
            weights,
            inside: None,
        })
    }

    /// A region goal: each state's weight is the fraction of its training sequences (`meta` and
    /// `assignments` of the dataset the map was learned from, or any dataset classified with the
    /// map) whose start position lies in the region.
    pub fn region(
        world: &World,
        region: &RegionGoal,
        meta: &[SequenceMeta],
        assignments: &[u32],
        n_states: u32,
    ) -> Result<Goal, NavError> {
        if meta.len() != assignments.len() {
            return Err(NavError::LengthMismatch {
                what: "assignments",
                expected: meta.len() as u64,
                found: assignments.len() as u64,
            });
        }
        let polygons = region.polygons(world)?;
        let mut inside = vec![0u64; n_states as usize];
        let mut total = vec![0u64; n_states as usize];
        let mut flags = Vec::with_capacity(meta.len());
        for (m, &s) in meta.iter().zip(assignments) {
            let Some(slot) = total.get_mut(s as usize) else {
                return Err(NavError::StateOutOfRange { state: s, n_states });
            };
            *slot += 1;
            let is_inside = m
                .start_pose
                .is_some_and(|p| polygons.iter().any(|r| r.contains(p.position())));
            if is_inside {
                inside[s as usize] += 1;
            }
            flags.push(is_inside);
        }
        let weights: Vec<f64> = inside
            .iter()
            .zip(&total)
            .map(|(&i, &t)| if t == 0 { 0.0 } else { i as f64 / t as f64 })
            .collect();
        if !weights.iter().any(|w| *w > 0.0) {
            return Err(NavError::GoalNotVisited {
                label: region.to_string(),
            });
        }
        let mut goal = Self::from_weights(weights)?;
        goal.inside = Some(flags);
        Ok(goal)
    }

    /// For a region goal, whether each training sequence starts inside the region.
    pub fn training_inside(&self) -> Option<&[bool]> {
        self.inside.as_deref()
    }

    /// The same goal with weights at least `threshold` raised to 1 and the others set to 0 (a
    /// hard goal: states that only sometimes lie in the region stop attracting the planner).
    /// Falls back to the states of the largest weight when none reaches the threshold.
    pub fn hardened(&self, threshold: f64) -> Goal {
        let t = threshold.min(self.max_weight());
        Goal {
            weights: self
                .weights
                .iter()
                .map(|&w| if w >= t && w > 0.0 { 1.0 } else { 0.0 })
                .collect(),
            inside: self.inside.clone(),
        }
    }

    /// `g(s)` per state.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    pub fn n_states(&self) -> usize {
        self.weights.len()
    }

    /// States with weight at least `threshold`, in id order.
    pub fn states_at_least(&self, threshold: f64) -> Vec<u32> {
        self.weights
            .iter()
            .enumerate()
            .filter(|(_, w)| **w >= threshold && **w > 0.0)
            .map(|(i, _)| i as u32)
            .collect()
    }

    /// The largest weight.
    pub fn max_weight(&self) -> f64 {
        self.weights.iter().copied().fold(0.0, f64::max)
    }
}

/// A labelled region of the world: every polygon with `label`, or only the `index`-th of them
/// (0-based, in file order). Written `LABEL` or `LABEL#INDEX`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RegionGoal {
    pub label: String,
    pub index: Option<u32>,
}

impl RegionGoal {
    /// Parses `LABEL` or `LABEL#INDEX`.
    pub fn parse(spec: &str) -> Result<RegionGoal, NavError> {
        let bad = || NavError::BadRegionSpec {
            spec: spec.to_string(),
        };
        let (label, index) = match spec.rsplit_once('#') {
            Some((l, i)) => (l, Some(i.trim().parse::<u32>().map_err(|_| bad())?)),
            None => (spec, None),
        };
        if label.is_empty() {
            return Err(bad());
        }
        Ok(RegionGoal {
            label: label.to_string(),
            index,
        })
    }

    /// The polygons of the goal, or an error naming the labels the world has.
    pub fn polygons<'w>(&self, world: &'w World) -> Result<Vec<&'w Region>, NavError> {
        let all: Vec<&Region> = world
            .regions
            .iter()
            .filter(|r| r.label == self.label)
            .collect();
        if all.is_empty() {
            return Err(NavError::UnknownRegion {
                label: self.label.clone(),
                known: world.region_labels().join(", "),
            });
        }
        match self.index {
            None => Ok(all),
            Some(i) => all
                .get(i as usize)
                .map(|r| vec![*r])
                .ok_or(NavError::RegionIndex {
                    label: self.label.clone(),
                    index: i,
                    count: all.len() as u32,
                }),
        }
    }
}

impl std::fmt::Display for RegionGoal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.index {
            Some(i) => write!(f, "{}#{i}", self.label),
            None => write!(f, "{}", self.label),
        }
    }
}

/// Whether `p` lies in any of the polygons.
pub fn inside_any(polygons: &[&Region], p: DVec2) -> bool {
    polygons.iter().any(|r| r.contains(p))
}

/// Distance (cm) from `p` to the nearest of the polygons (0 inside one).
pub fn distance_to_any(polygons: &[&Region], p: DVec2) -> f64 {
    let mut best = f64::INFINITY;
    for r in polygons {
        if r.contains(p) {
            return 0.0;
        }
        let n = r.polygon.len();
        for i in 0..n {
            let a = r.polygon[i];
            let b = r.polygon[(i + 1) % n];
            best = best.min(point_segment_distance(p, a, b));
        }
    }
    best
}

fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Pose;

    fn world() -> World {
        World::from_json(
            r#"{"schema_version":1,"name":"t","units":"cm",
            "walls":[[[0,0],[400,0],[400,100],[0,100],[0,0]]],
            "start":{"x_cm":50,"y_cm":50,"heading_deg":0},
            "regions":[{"label":"end","polygon":[[300,0],[400,0],[400,100],[300,100]]},
                       {"label":"end","polygon":[[0,0],[100,0],[100,100],[0,100]]}]}"#,
        )
        .expect("world")
    }

    fn meta(x: f64) -> SequenceMeta {
        SequenceMeta {
            episode: 0,
            action: 0,
            avoid: false,
            start_pose: Some(Pose::new(x, 50.0, 0.0)),
            region: None,
        }
    }

    #[test]
    fn region_weights_are_the_fraction_of_members_starting_inside() {
        let w = world();
        let metas = [
            meta(350.0),
            meta(50.0),
            meta(200.0),
            meta(210.0),
            meta(360.0),
        ];
        let assignments = [0, 0, 1, 1, 2];
        let all = RegionGoal::parse("end").expect("spec");
        let g = Goal::region(&w, &all, &metas, &assignments, 4).expect("goal");
        assert_eq!(g.weights(), &[1.0, 0.0, 1.0, 0.0]);
        let first = RegionGoal::parse("end#0").expect("spec");
        let g = Goal::region(&w, &first, &metas, &assignments, 4).expect("goal");
        assert_eq!(g.weights(), &[0.5, 0.0, 1.0, 0.0]);
        assert_eq!(g.states_at_least(0.5), vec![0, 2]);
        assert!(matches!(
            Goal::region(
                &w,
                &RegionGoal::parse("end#2").expect("spec"),
                &metas,
                &assignments,
                4
            ),
            Err(NavError::RegionIndex { count: 2, .. })
        ));
        assert!(matches!(
            Goal::region(
                &w,
                &RegionGoal::parse("room").expect("spec"),
                &metas,
                &assignments,
                4
            ),
            Err(NavError::UnknownRegion { .. })
        ));
        assert!(matches!(
            Goal::region(&w, &all, &[meta(200.0)], &[1], 4),
            Err(NavError::GoalNotVisited { .. })
        ));
    }

    #[test]
    fn specs_and_distances() {
        assert_eq!(
            RegionGoal::parse("dead-end#2").expect("spec"),
            RegionGoal {
                label: "dead-end".into(),
                index: Some(2)
            }
        );
        assert!(RegionGoal::parse("x#y").is_err());
        assert!(RegionGoal::parse("#1").is_err());
        let w = world();
        let polys = RegionGoal::parse("end")
            .expect("spec")
            .polygons(&w)
            .expect("p");
        assert_eq!(distance_to_any(&polys, DVec2::new(200.0, 50.0)), 100.0);
        assert_eq!(distance_to_any(&polys, DVec2::new(350.0, 50.0)), 0.0);
        assert!(inside_any(&polys, DVec2::new(50.0, 50.0)));
        assert!(Goal::state(3, 3).is_err());
        assert_eq!(
            Goal::states(3, &[0, 2]).expect("g").weights(),
            &[1.0, 0.0, 1.0]
        );
    }
}
