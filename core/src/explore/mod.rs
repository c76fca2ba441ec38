//! Exploration exactly as the paper's section 2: the robot records *sequences* of sonar
//! snapshots while moving forward, takes a random turn after each sequence, and avoids collisions
//! using nothing but its sonar readings.
//!
//! A sequence is `steps` (m) snapshots of all r sonars: one at the current pose, then m-1 times
//! (move `step_cm`, snapshot). After each sequence a random turn is drawn from the action set
//! (uniform, default {0, ±30, ±60, ±90}°). If the way ahead along the new heading is not clear
//! (see [`behaviour`]), collision avoidance takes over: the robot turns by the smallest action
//! that clears, chaining ±90° turns (with a fresh scan after each) when none does, so dead ends are
//! escaped. The sequence is then flagged `avoid` and the total turn actually executed is recorded
//! as its action.

pub mod behaviour;
pub mod controller;
pub mod metrics;

pub use behaviour::{AvoidParams, Behaviour, FreeRuns, Heard, TurnDecision, CANDIDATE_TURNS_DEG};
pub use controller::{Action, ControllerError, RecordedSequence, SequenceController};

use crate::dataset::{turn_action_table, Dataset, SequenceMeta};
use crate::geom::DVec2;
use crate::rng::SimRng;
use crate::robot::drive::{DriveError, DriveModel};
use crate::robot::sonar::{SonarError, SonarModel, SonarRing};
use crate::robot::Pose;
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::borrow::Borrow;
use std::sync::Arc;
use thiserror::Error;

/// Picks the wanted turn (degrees) after a sequence from that sequence's readings.
pub type TurnChooser<'a> = dyn FnMut(&[f64]) -> i32 + 'a;

/// The robot's body, sensors and drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotConfig {
    /// Round body radius, cm. Default 20.
    pub body_radius_cm: f64,
    pub ring: SonarRing,
    pub sonar: SonarModel,
    pub drive: DriveModel,
}

impl Default for RobotConfig {
    fn default() -> Self {
        let body_radius_cm = crate::world::DEFAULT_BODY_RADIUS_CM;
        Self {
            body_radius_cm,
            ring: SonarRing::default_ring(body_radius_cm),
            sonar: SonarModel::default(),
            drive: DriveModel::default(),
        }
    }
}

/// Exploration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExploreParams {
    /// Number of sequences to record. Default 3000 (the paper's).
    pub sequences: u32,
    /// Snapshots per sequence (m). Default 4.
    pub steps: u32,
    /// Distance between snapshots, cm. Default 20.
    pub step_cm: f64,
    /// The random turns, degrees (multiples of 30). Default 0, ±30, ±60, ±90.
    pub random_turns_deg: Vec<i32>,
    /// Number of episodes; each after the first starts at a random heading at a random free
    /// point with the avoidance margin clear ([`sample_clear_point`]), and looks (and turns away
    /// if blocked) before its first move. Default 1.
    pub episodes: u32,
    pub avoid: AvoidParams,
    /// What collision avoidance tests paths against. Default [`Avoidance::Sonar`].
    pub avoidance: Avoidance,
}

/// What collision avoidance tests the paths against.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Avoidance {
    /// What the sonar heard during the sequence (the behaviour a robot has).
    #[default]
    Sonar,
    /// The true walls (simulator only): the same margin, path and decision rule, as the
    /// yardstick of what any sonar-based avoidance could do.
    Exact,
}

impl Avoidance {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Avoidance::Sonar => "sonar",
            Avoidance::Exact => "exact",
        }
    }
}

impl Default for ExploreParams {
    fn default() -> Self {
        Self {
            sequences: 3000,
            steps: 4,
            step_cm: 20.0,
            random_turns_deg: vec![0, 30, -30, 60, -60, 90, -90],
            episodes: 1,
            avoid: AvoidParams::default(),
            avoidance: Avoidance::Sonar,
        }
    }
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExploreStats {
    pub sequences: u64,
    pub snapshots: u64,
    pub moves: u64,
    pub avoidances: u64,
    pub bumps: u64,
    /// Sequences ended early (their path became blocked while recording) and dropped.
    pub ended_early: u64,
}

/// Bad exploration settings.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExploreError {
    #[error("explore {field}: expected {expected}, found {found}")]
    Invalid {
        field: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error(transparent)]
    Sonar(#[from] SonarError),
    #[error(transparent)]
    Drive(#[from] DriveError),
}

/// A running exploration: call [`Explorer::step_sequence`] repeatedly (the browser animates it
/// this way) or [`Explorer::run`].
///
/// It holds its world as `W`: by default an [`Arc<World>`] it shares ownership of (the page keeps
/// an exploration alive across calls), or a plain `&World` for a run that ends in the caller's
/// scope (every native batch run).
#[derive(Debug, Clone)]
pub struct Explorer<W: Borrow<World> = Arc<World>> {
    world: W,
    config: RobotConfig,
    params: ExploreParams,
    controller: SequenceController,
    rng: SimRng,
    pose: Pose,
    /// The episode id written with each sequence: a new one at each put-down and after each
    /// sequence ended early (see `docs/formats.md`).
    episode: u32,
    /// Put-downs so far (the first episode at the start pose is put-down 0).
    put_down: u32,
    /// Whether the robot was just put down somewhere (a random episode start or
    /// [`Explorer::set_pose`]): the next sequence first looks before it moves.
    at_new_place: bool,
    scan: Vec<f64>,
    dataset: Dataset,
    stats: ExploreStats,
    /// Body-centre positions at every snapshot and after every turn.
    trail: Vec<DVec2>,
}

impl<W: Borrow<World>> Explorer<W> {
    /// Set up a run; checks every parameter.
    pub fn new(
        world: W,
        config: RobotConfig,
        params: ExploreParams,
        seed: u64,
    ) -> Result<Explorer<W>, ExploreError> {
        let invalid = |field, expected, found: String| ExploreError::Invalid {
            field,
            expected,
            found,
        };
        config.sonar.validate()?;
        config.drive.validate()?;
        let controller = SequenceController::new(&config, &params)?;
        if params.episodes == 0 || params.episodes > params.sequences.max(1) {
            return Err(invalid(
                "episodes",
                "between 1 and the number of sequences",
                params.episodes.to_string(),
            ));
        }
        let dataset = Dataset::new(
            config.ring.bearings_deg(),
            params.steps,
            params.step_cm,
            config.sonar.max_range_cm,
            turn_action_table(),
            format!("simulator world={} seed={seed}", world.borrow().name),
        );
        let n = config.ring.mounts.len();
        let start = world.borrow().start;
        Ok(Explorer {
            world,
            controller,
            rng: SimRng::seed_from_u64(seed),
            pose: start,
            episode: 0,
            put_down: 0,
            at_new_place: false,
            scan: vec![0.0; n],
            dataset,
            stats: ExploreStats::default(),
            trail: vec![start.position()],
            config,
            params,
        })
    }

    /// The world explored.
    pub fn world(&self) -> &World {
        self.world.borrow()
    }

    /// Whether all requested sequences are recorded.
    pub fn is_done(&self) -> bool {
        self.dataset.len() as u32 >= self.params.sequences
    }

    fn take_snapshot(&mut self) {
        self.config.sonar.scan(
            &self.config.ring,
            self.world.borrow().index(),
            &self.pose,
            &mut self.rng,
            &mut self.scan,
        );
    }

    /// Execute a wheel command with noise; whether it bumped.
    fn drive(&mut self, command: (f64, f64)) -> bool {
        let noisy = self.config.drive.noisy(command, &mut self.rng);
        let out = self.config.drive.execute(
            &self.pose,
            noisy,
            self.world.borrow().index(),
            self.config.body_radius_cm,
        );
        self.pose = out.pose;
        if out.bumped {
            self.stats.bumps += 1;
        }
        out.bumped
    }

    fn start_new_episode_if_due(&mut self) {
        let per = self.params.sequences.div_ceil(self.params.episodes).max(1);
        let next = self.dataset.len() as u32 / per;
        if next > self.put_down && next < self.params.episodes {
            self.put_down = next;
            if !self.dataset.is_empty() {
                self.episode += 1;
            }
            let clearance = self.config.body_radius_cm + self.params.avoid.margin_cm;
            if let Some(p) = sample_clear_point(self.world.borrow(), &mut self.rng, clearance) {
                let heading = self
                    .rng
                    .uniform_range(-std::f64::consts::PI, std::f64::consts::PI);
                self.pose = Pose::new(p.x, p.y, heading);
                self.at_new_place = true;
                self.trail.push(DVec2::NAN);
                self.trail.push(p);
            }
        }
    }

    /// Record one sequence and execute the turn after it. Returns the index of the new sequence,
    /// or `None` when the run is complete.
    pub fn step_sequence(&mut self) -> Option<usize> {
        self.step_sequence_inner(None)
    }

    /// Like [`step_sequence`](Self::step_sequence), but the turn after the sequence is asked of
    /// `choose` (given the sequence's readings, snapshot-major, cm) instead of drawn at random.
    /// The same collision avoidance overrides a blocked choice; the executed turn is recorded as
    /// the sequence's action (see [`Dataset::meta`]). The wanted turn is rounded to a multiple of
    /// 30° and wrapped into (-180, 180]. No random draw replaces the random turn, so the
    /// generator's stream differs from [`step_sequence`](Self::step_sequence) from there on.
    pub fn step_sequence_with(&mut self, mut choose: impl FnMut(&[f64]) -> i32) -> Option<usize> {
        self.step_sequence_inner(Some(&mut choose))
    }

    /// Put the robot at `pose` (for example a random trial start). The trail gets a break (a NaN
    /// point) unless nothing has been recorded yet.
    pub fn set_pose(&mut self, pose: Pose) {
        self.pose = pose;
        self.at_new_place = true;
        if self.dataset.is_empty() {
            self.trail.clear();
        } else {
            self.trail.push(DVec2::NAN);
        }
        self.trail.push(pose.position());
    }

    fn step_sequence_inner(&mut self, mut choose: Option<&mut TurnChooser<'_>>) -> Option<usize> {
        if self.is_done() {
            return None;
        }
        self.start_new_episode_if_due();
        if std::mem::take(&mut self.at_new_place) {
            // Put down at a random heading it may face a wall: look before the first move.
            self.controller.begin_at_new_place();
        } else {
            self.controller.begin();
        }
        let mut start_pose = self.pose;
        let sequence = loop {
            if self.params.avoidance == Avoidance::Exact && self.controller.needs_free_runs() {
                let runs = self.exact_free_runs();
                self.controller.set_exact_runs(Some(runs));
            }
            match self.controller.action() {
                Action::Scan { in_sequence } => {
                    if in_sequence && self.controller.partial_readings().is_empty() {
                        // After any orientation turns: the sequence starts here.
                        start_pose = self.pose;
                    }
                    self.take_snapshot();
                    // The sonar model's readings are finite and within range.
                    self.controller.scanned(&self.scan).ok()?;
                }
                Action::Forward { cm } => {
                    let cmd = self.config.drive.move_command(cm);
                    let before = self.pose.position();
                    let bumped = self.drive(cmd);
                    self.stats.moves += 1;
                    self.trail.push(self.pose.position());
                    // Dead reckoning of the commanded step, as the behaviour assumes; a bump
                    // stops the body short, which a real robot's bumper would also tell.
                    let driven = if bumped {
                        self.pose.position().distance(before)
                    } else {
                        cm
                    };
                    self.controller.moved(driven, bumped).ok()?;
                }
                Action::ChooseTurn => {
                    let wanted = match choose.as_mut() {
                        Some(choose) => choose(self.controller.partial_readings()),
                        None => self.controller.random_turn(&mut self.rng),
                    };
                    self.controller.choose(wanted).ok()?;
                }
                Action::Turn { deg } => {
                    let cmd = self.config.drive.turn_command((deg as f64).to_radians());
                    let bumped = self.drive(cmd);
                    self.controller.moved(0.0, bumped).ok()?;
                }
                Action::Finished => break self.controller.take_sequence()?,
            }
        };
        // Counted here: a dropped first sequence at a new place records none.
        self.stats.snapshots += self.controller.steps() as u64;
        self.stats.ended_early = self.controller.ended_early();
        if sequence.avoided {
            self.stats.avoidances += 1;
        }
        if sequence.after_break && !self.dataset.is_empty() {
            // The previous sequence's turn does not lead here: a new episode.
            self.episode += 1;
        }
        self.trail.push(self.pose.position());
        let region = self
            .world()
            .region_at(start_pose.position())
            .map(str::to_string);
        let meta = SequenceMeta {
            episode: self.episode,
            action: sequence.action,
            avoid: sequence.avoided,
            start_pose: Some(start_pose),
            region,
        };
        // Readings come from the sonar model, which clamps to [0, max range].
        if self.dataset.push(&sequence.readings, meta).is_err() {
            return None;
        }
        self.stats.sequences += 1;
        Some(self.dataset.len() - 1)
    }

    /// The free runs of the grown body (radius plus margin) along every candidate turn from the
    /// true pose, against the true walls (exact-geometry avoidance).
    fn exact_free_runs(&self) -> FreeRuns {
        let behaviour = self.controller.behaviour();
        let reach = 2.0 * behaviour.path_cm() + 1.0;
        // Already closer to a wall than the margin (drive noise): test the paths with the
        // clearance the body has now, so only moving closer counts as blocked.
        let clearance = match self
            .world()
            .index()
            .nearest_distance(self.pose.position(), behaviour.clearance_cm())
        {
            Some(d) if d < behaviour.clearance_cm() => (d - 1e-6).max(0.0),
            _ => behaviour.clearance_cm(),
        };
        let mut runs = [0.0; 12];
        for (run, &t) in runs.iter_mut().zip(CANDIDATE_TURNS_DEG.iter()) {
            let h = self.pose.heading_rad + f64::from(t).to_radians();
            let dir = DVec2::new(libm::cos(h), libm::sin(h));
            let free =
                self.world()
                    .index()
                    .sweep_circle(self.pose.position(), dir, reach, clearance);
            // Nothing within reach: the way is open as far as any check looks.
            *run = if free >= reach { f64::INFINITY } else { free };
        }
        FreeRuns(runs)
    }

    /// Run to completion, calling `progress(done, total)` after every sequence.
    pub fn run(&mut self, mut progress: impl FnMut(u32, u32)) {
        let total = self.params.sequences;
        while let Some(i) = self.step_sequence() {
            progress(i as u32 + 1, total);
        }
    }

    pub fn dataset(&self) -> &Dataset {
        &self.dataset
    }

    pub fn into_dataset(self) -> Dataset {
        self.dataset
    }

    pub fn stats(&self) -> ExploreStats {
        self.stats
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The latest scan, cm per sensor.
    pub fn last_scan(&self) -> &[f64] {
        &self.scan
    }

    /// Body-centre positions visited (NaN points separate episodes).
    pub fn trail(&self) -> &[DVec2] {
        &self.trail
    }

    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    pub fn params(&self) -> &ExploreParams {
        &self.params
    }
}

/// Explore a world in one call: the dataset and the counters.
pub fn explore(
    world: &World,
    config: RobotConfig,
    params: ExploreParams,
    seed: u64,
) -> Result<(Dataset, ExploreStats), ExploreError> {
    let mut e = Explorer::new(world, config, params, seed)?;
    e.run(|_, _| {});
    let stats = e.stats();
    Ok((e.into_dataset(), stats))
}

/// A uniformly drawn free point at least `clearance_cm` from every wall and obstacle edge, for a
/// random episode or trial start: the robot is put down where its own avoidance margin holds,
/// not touching a wall, since a corner a few cm from the body can lie in the blind gap between
/// two sonar cones. Falls back to a plain free point after 64 tries; `None` if there is none.
pub fn sample_clear_point(world: &World, rng: &mut SimRng, clearance_cm: f64) -> Option<DVec2> {
    let mut any = None;
    for _ in 0..64 {
        let p = world.free_space().sample(rng)?;
        if world.index().nearest_distance(p, clearance_cm).is_none() {
            return Some(p);
        }
        any.get_or_insert(p);
    }
    any
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridors() -> World {
        World::from_json(include_str!("../../../worlds/corridors.json")).expect("world")
    }

    /// An explorer that owns its world (as the page keeps one across calls): built in a function
    /// whose world goes out of scope, it is `'static` and keeps running.
    fn owned_explorer(params: ExploreParams) -> Explorer {
        let world = Arc::new(corridors());
        Explorer::new(world, RobotConfig::default(), params, 7).expect("explorer")
    }

    fn is_static<T: 'static>(_: &T) {}

    #[test]
    fn an_owning_explorer_records_what_a_borrowing_one_does() {
        let params = ExploreParams {
            sequences: 40,
            ..ExploreParams::default()
        };
        let mut owned = owned_explorer(params.clone());
        is_static(&owned);
        owned.run(|_, _| {});
        let world = corridors();
        let mut borrowed =
            Explorer::new(&world, RobotConfig::default(), params, 7).expect("explorer");
        borrowed.run(|_, _| {});
        assert_eq!(owned.dataset().len(), 40);
        assert_eq!(owned.dataset().to_csv(), borrowed.dataset().to_csv());
        assert_eq!(owned.world().name, "corridors");
    }
}
