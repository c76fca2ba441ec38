//! Goal areas and start poses: what "go there" means for a navigation run, and where runs start.
//!
//! A [`GoalArea`] is where the user wants the robot: a labelled region of the world
//! (`sonarmap navigate --goal-region`), a disc around a point (a click on the page's world), or a
//! state of the map. [`GoalArea::goal`] turns it into the per-state [`Goal`] the planner works
//! with, from the training data; [`GoalArea::contains`] says whether a true position is there.
//!
//! [`start_poses`] draws start poses away from the goal with their simulator seeds, by one of two
//! [`StartRule`]s: the trials' rule (every start at least a distance away, or an error) and the
//! page's single run (the first draw far enough, else the farthest of a few, from a salted seed).

use super::goal::{distance_to_any, inside_any, Goal, RegionGoal};
use super::NavError;
use crate::dataset::{Dataset, SequenceMeta};
use crate::geom::DVec2;
use crate::rng::SimRng;
use crate::robot::Pose;
use crate::world::World;

/// The radius of a disc goal when none is given (the page's click), cm.
pub const DEFAULT_DISC_RADIUS_CM: f64 = 60.0;

/// Where a navigation run should take the robot.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalArea {
    /// Every polygon of a labelled region of the world, or one of them.
    Region(RegionGoal),
    /// The disc of `radius_cm` around `centre` (world cm).
    Disc { centre: DVec2, radius_cm: f64 },
    /// A state of the map: reached when a sequence is classified as that state.
    State(u32),
}

impl GoalArea {
    /// The per-state goal weights from training data (`meta` and `assignments` of the dataset the
    /// map was learned from):
    /// - a region: each state's fraction of training sequences starting inside it
    ///   ([`Goal::region`]; a sequence without a start pose counts as outside);
    /// - a disc: each state's fraction of training sequences starting within `radius_cm` of the
    ///   centre, among those with a start pose (assignments outside the map are skipped);
    /// - a state: weight 1 on it.
    ///
    /// Hardened at `threshold` when it is positive ([`Goal::hardened`]).
    pub fn goal(
        &self,
        world: &World,
        meta: &[SequenceMeta],
        assignments: &[u32],
        n_states: u32,
        threshold: f64,
    ) -> Result<Goal, NavError> {
        let goal = match self {
            GoalArea::Region(region) => Goal::region(world, region, meta, assignments, n_states)?,
            GoalArea::Disc { centre, radius_cm } => {
                disc_goal(*centre, *radius_cm, meta, assignments, n_states)?
            }
            GoalArea::State(s) => Goal::state(n_states, *s)?,
        };
        Ok(if threshold > 0.0 {
            goal.hardened(threshold)
        } else {
            goal
        })
    }

    /// Whether the true position `p` is at the goal; `None` for a state goal, which is reached by
    /// classification, not by position.
    pub fn contains(&self, world: &World, p: DVec2) -> Result<Option<bool>, NavError> {
        Ok(match self {
            GoalArea::Region(region) => Some(inside_any(&region.polygons(world)?, p)),
            GoalArea::Disc { centre, radius_cm } => Some(p.distance(*centre) <= *radius_cm),
            GoalArea::State(_) => None,
        })
    }

    /// The distance (cm) of a point to the goal, for choosing starts: to the nearest region
    /// polygon (0 inside), to the disc's centre, or to the nearest of `state_points` (the goal
    /// states' training positions, [`state_centroids`]; infinite when there are none).
    pub fn distance_to<'a>(
        &'a self,
        world: &'a World,
        state_points: &'a [DVec2],
    ) -> Result<impl Fn(DVec2) -> f64 + 'a, NavError> {
        let polygons = match self {
            GoalArea::Region(region) => region.polygons(world)?,
            _ => Vec::new(),
        };
        Ok(move |p: DVec2| match self {
            GoalArea::Region(_) => distance_to_any(&polygons, p),
            GoalArea::Disc { centre, .. } => centre.distance(p),
            GoalArea::State(_) => state_points
                .iter()
                .map(|g| g.distance(p))
                .fold(f64::INFINITY, f64::min),
        })
    }
}

/// Disc goal weights (see [`GoalArea::goal`]).
fn disc_goal(
    centre: DVec2,
    radius_cm: f64,
    meta: &[SequenceMeta],
    assignments: &[u32],
    n_states: u32,
) -> Result<Goal, NavError> {
    if !(centre.x.is_finite() && centre.y.is_finite()) {
        return Err(NavError::BadGoalPoint);
    }
    if !(radius_cm.is_finite() && radius_cm > 0.0) {
        return Err(NavError::BadGoalRadius { radius_cm });
    }
    let mut inside = vec![0u32; n_states as usize];
    let mut total = vec![0u32; n_states as usize];
    for (m, &s) in meta.iter().zip(assignments) {
        let Some(start) = m.start_pose else {
            continue;
        };
        if let Some(t) = total.get_mut(s as usize) {
            *t += 1;
            if start.position().distance(centre) <= radius_cm {
                inside[s as usize] += 1;
            }
        }
    }
    let weights: Vec<f64> = inside
        .iter()
        .zip(&total)
        .map(|(&i, &t)| {
            if t == 0 {
                0.0
            } else {
                f64::from(i) / f64::from(t)
            }
        })
        .collect();
    if !weights.iter().any(|&w| w > 0.0) {
        return Err(NavError::DiscNotVisited {
            x: centre.x,
            y: centre.y,
            radius_cm,
        });
    }
    Goal::from_weights(weights)
}

/// Each state's mean training start position (`NaN` for a state without any start pose).
pub fn state_centroids(n_states: u32, dataset: &Dataset, assignments: &[u32]) -> Vec<DVec2> {
    let mut acc = vec![(DVec2::ZERO, 0u32); n_states as usize];
    for (m, &s) in dataset.meta().iter().zip(assignments) {
        if let (Some(p), Some(slot)) = (m.start_pose, acc.get_mut(s as usize)) {
            slot.0 += p.position();
            slot.1 += 1;
        }
    }
    acc.iter()
        .map(|&(sum, n)| if n == 0 { DVec2::NAN } else { sum / n as f64 })
        .collect()
}

/// A start of a navigation run: pose and the simulator seed (sonar and drive noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialStart {
    pub pose: Pose,
    pub seed: u64,
}

/// Salt of the page's single-run starts: its start draws come from `seed ^ SINGLE_RUN_SALT`, so
/// they differ from the simulator's draws of the same seed.
pub const SINGLE_RUN_SALT: u64 = 0x57a7_7105;

/// How [`start_poses`] draws starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartRule {
    /// Navigation trials: every start at least `min_distance_cm` from the goal, drawn from
    /// `seed`, with up to `max_attempts` draws each (an error otherwise); each start's simulator
    /// seed is the next number of the same generator.
    Trials {
        min_distance_cm: f64,
        max_attempts: u32,
    },
    /// The page's single run: the first of up to `draws` draws at least `min_distance_cm` from
    /// the goal, else the farthest of them (the world's start position when no free point can be
    /// drawn), from `seed ^` [`SINGLE_RUN_SALT`]; the simulator seed is `seed` itself.
    SingleRun { min_distance_cm: f64, draws: u32 },
}

/// `n` start poses (uniform free positions with the avoidance margin clear, uniform headings,
/// placed by `rule` with `distance` the distance of a point to the goal) with their simulator
/// seeds, all from `seed`.
pub fn start_poses(
    world: &World,
    distance: impl Fn(DVec2) -> f64,
    n: u32,
    rule: StartRule,
    seed: u64,
) -> Result<Vec<TrialStart>, NavError> {
    // Put down with the avoidance margin clear, as exploration's random starts.
    let clearance = world.body_radius_cm() + crate::explore::AvoidParams::default().margin_cm;
    let mut out = Vec::with_capacity(n as usize);
    match rule {
        StartRule::Trials {
            min_distance_cm,
            max_attempts,
        } => {
            let mut rng = SimRng::seed_from_u64(seed);
            for _ in 0..n {
                let mut found = None;
                for _ in 0..max_attempts.max(1) {
                    let Some(p) = crate::explore::sample_clear_point(world, &mut rng, clearance)
                    else {
                        break;
                    };
                    if distance(p) >= min_distance_cm {
                        found = Some(p);
                        break;
                    }
                }
                let p = found.ok_or(NavError::NoStartPose {
                    min_distance_cm,
                    attempts: max_attempts,
                })?;
                let heading = rng.uniform_range(-std::f64::consts::PI, std::f64::consts::PI);
                out.push(TrialStart {
                    pose: Pose::new(p.x, p.y, heading),
                    seed: rng.next_u64(),
                });
            }
        }
        StartRule::SingleRun {
            min_distance_cm,
            draws,
        } => {
            let mut rng = SimRng::seed_from_u64(seed ^ SINGLE_RUN_SALT);
            for _ in 0..n {
                let mut best: Option<(f64, DVec2)> = None;
                for _ in 0..draws {
                    let Some(p) = crate::explore::sample_clear_point(world, &mut rng, clearance)
                    else {
                        break;
                    };
                    let d = distance(p);
                    if best.is_none_or(|(bd, _)| d > bd) {
                        best = Some((d, p));
                    }
                    if d >= min_distance_cm {
                        break;
                    }
                }
                let p = best.map_or(world.start.position(), |(_, p)| p);
                let heading = rng.uniform_range(-std::f64::consts::PI, std::f64::consts::PI);
                out.push(TrialStart {
                    pose: Pose::new(p.x, p.y, heading),
                    seed,
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> World {
        World::from_json(
            r#"{"schema_version":1,"name":"t","units":"cm",
            "walls":[[[0,0],[800,0],[800,200],[0,200],[0,0]]],
            "start":{"x_cm":50,"y_cm":100,"heading_deg":0},
            "regions":[{"label":"end","polygon":[[700,0],[800,0],[800,200],[700,200]]}]}"#,
        )
        .expect("world")
    }

    fn meta(x: f64) -> SequenceMeta {
        SequenceMeta {
            episode: 0,
            action: 0,
            avoid: false,
            start_pose: Some(Pose::new(x, 100.0, 0.0)),
            region: None,
        }
    }

    #[test]
    fn disc_weights_count_only_sequences_with_a_start_pose() {
        let w = world();
        let mut no_pose = meta(0.0);
        no_pose.start_pose = None;
        let metas = [meta(100.0), meta(130.0), meta(400.0), no_pose, meta(120.0)];
        let assignments = [0, 0, 0, 1, 1];
        let disc = GoalArea::Disc {
            centre: DVec2::new(110.0, 100.0),
            radius_cm: 25.0,
        };
        let g = disc.goal(&w, &metas, &assignments, 3, 0.0).expect("goal");
        // State 0: 2 of 3 within 25 cm; state 1: its one sequence with a pose is inside.
        assert_eq!(g.weights(), &[2.0 / 3.0, 1.0, 0.0]);
        let hard = disc.goal(&w, &metas, &assignments, 3, 0.7).expect("goal");
        assert_eq!(hard.weights(), &[0.0, 1.0, 0.0]);
        let far = GoalArea::Disc {
            centre: DVec2::new(700.0, 100.0),
            radius_cm: 25.0,
        };
        let e = far
            .goal(&w, &metas, &assignments, 3, 0.0)
            .expect_err("nobody went there");
        assert_eq!(
            e.to_string(),
            "no training sequence starts within 25 cm of (700, 100): pick a place the robot \
             explored"
        );
        let bad = GoalArea::Disc {
            centre: DVec2::new(f64::NAN, 0.0),
            radius_cm: 25.0,
        };
        assert!(matches!(
            bad.goal(&w, &metas, &assignments, 3, 0.0),
            Err(NavError::BadGoalPoint)
        ));
        assert_eq!(
            GoalArea::State(2)
                .goal(&w, &metas, &assignments, 3, 0.5)
                .expect("goal")
                .weights(),
            &[0.0, 0.0, 1.0]
        );
    }

    #[test]
    fn contains_and_distance_by_area() {
        let w = world();
        let region = GoalArea::Region(RegionGoal::parse("end").expect("spec"));
        assert_eq!(
            region.contains(&w, DVec2::new(750.0, 50.0)).expect("ok"),
            Some(true)
        );
        let d = region.distance_to(&w, &[]).expect("polygons");
        assert_eq!(d(DVec2::new(500.0, 50.0)), 200.0);
        let disc = GoalArea::Disc {
            centre: DVec2::new(100.0, 100.0),
            radius_cm: 50.0,
        };
        assert_eq!(
            disc.contains(&w, DVec2::new(140.0, 100.0)).expect("ok"),
            Some(true)
        );
        assert_eq!(
            disc.distance_to(&w, &[]).expect("ok")(DVec2::new(400.0, 100.0)),
            300.0
        );
        let state = GoalArea::State(0);
        assert_eq!(state.contains(&w, DVec2::ZERO).expect("ok"), None);
        let points = [DVec2::new(100.0, 100.0), DVec2::new(600.0, 100.0)];
        assert_eq!(
            state.distance_to(&w, &points).expect("ok")(DVec2::new(500.0, 100.0)),
            100.0
        );
        assert_eq!(
            state.distance_to(&w, &[]).expect("ok")(DVec2::ZERO),
            f64::INFINITY
        );
    }

    #[test]
    fn trial_starts_keep_their_distance_and_single_runs_fall_back_to_the_farthest() {
        let w = world();
        let goal = DVec2::new(750.0, 100.0);
        let far = |p: DVec2| p.distance(goal);
        let rule = StartRule::Trials {
            min_distance_cm: 500.0,
            max_attempts: 10_000,
        };
        let starts = start_poses(&w, far, 20, rule, 3).expect("starts");
        assert_eq!(starts.len(), 20);
        assert!(starts.iter().all(|s| far(s.pose.position()) >= 500.0));
        assert_eq!(starts, start_poses(&w, far, 20, rule, 3).expect("again"));
        let impossible = StartRule::Trials {
            min_distance_cm: 5000.0,
            max_attempts: 50,
        };
        assert!(matches!(
            start_poses(&w, far, 1, impossible, 3),
            Err(NavError::NoStartPose { attempts: 50, .. })
        ));
        // The single run never fails: out of reach, it takes the farthest of its draws.
        let single = StartRule::SingleRun {
            min_distance_cm: 5000.0,
            draws: 200,
        };
        let s = start_poses(&w, far, 1, single, 3).expect("start")[0];
        assert_eq!(s.seed, 3);
        assert!(far(s.pose.position()) > 600.0, "{s:?}");
        let other = start_poses(&w, far, 1, single, 4).expect("start")[0];
        assert_ne!(s.pose, other.pose);
    }
}
