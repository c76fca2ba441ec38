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

pub use behaviour::{AvoidParams, Behaviour, Heard, TurnDecision};

use crate::dataset::{turn_action_id, turn_action_table, Dataset, SequenceMeta};
use crate::geom::DVec2;
use crate::rng::SimRng;
use crate::robot::drive::{DriveError, DriveModel};
use crate::robot::sonar::{SonarError, SonarModel, SonarRing};
use crate::robot::Pose;
use crate::world::World;
use serde::{Deserialize, Serialize};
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
    /// Number of episodes; each after the first starts at a random free pose. Default 1.
    pub episodes: u32,
    pub avoid: AvoidParams,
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
#[derive(Debug, Clone)]
pub struct Explorer<'w> {
    world: &'w World,
    config: RobotConfig,
    params: ExploreParams,
    behaviour: Behaviour,
    rng: SimRng,
    pose: Pose,
    episode: u32,
    scan: Vec<f64>,
    dataset: Dataset,
    stats: ExploreStats,
    /// Body-centre positions at every snapshot and after every turn.
    trail: Vec<DVec2>,
}

impl<'w> Explorer<'w> {
    /// Set up a run; checks every parameter.
    pub fn new(
        world: &'w World,
        config: RobotConfig,
        params: ExploreParams,
        seed: u64,
    ) -> Result<Explorer<'w>, ExploreError> {
        let invalid = |field, expected, found: String| ExploreError::Invalid {
            field,
            expected,
            found,
        };
        config.sonar.validate()?;
        config.drive.validate()?;
        if params.steps == 0 || params.steps > 64 {
            return Err(invalid("steps", "1 to 64", params.steps.to_string()));
        }
        if !(params.step_cm.is_finite() && params.step_cm > 0.0) {
            return Err(invalid(
                "step_cm",
                "a positive number",
                params.step_cm.to_string(),
            ));
        }
        if params.random_turns_deg.is_empty()
            || params
                .random_turns_deg
                .iter()
                .any(|d| d % 30 != 0 || d.abs() > 180)
        {
            return Err(invalid(
                "random_turns_deg",
                "a non-empty list of multiples of 30 in [-180, 180]",
                format!("{:?}", params.random_turns_deg),
            ));
        }
        if params.episodes == 0 || params.episodes > params.sequences.max(1) {
            return Err(invalid(
                "episodes",
                "between 1 and the number of sequences",
                params.episodes.to_string(),
            ));
        }
        if config.ring.mounts.is_empty() {
            return Err(invalid("ring", "at least one sonar", "0".into()));
        }
        if !(config.body_radius_cm.is_finite() && config.body_radius_cm > 0.0) {
            return Err(invalid(
                "body_radius_cm",
                "a positive number",
                config.body_radius_cm.to_string(),
            ));
        }
        let behaviour = Behaviour::new(
            &config,
            params.steps,
            params.step_cm,
            &params.random_turns_deg,
            params.avoid.clone(),
        );
        let dataset = Dataset::new(
            config.ring.bearings_deg(),
            params.steps,
            params.step_cm,
            config.sonar.max_range_cm,
            turn_action_table(),
            format!("simulator world={} seed={seed}", world.name),
        );
        let n = config.ring.mounts.len();
        Ok(Explorer {
            world,
            behaviour,
            rng: SimRng::seed_from_u64(seed),
            pose: world.start,
            episode: 0,
            scan: vec![0.0; n],
            dataset,
            stats: ExploreStats::default(),
            trail: vec![world.start.position()],
            config,
            params,
        })
    }

    /// Whether all requested sequences are recorded.
    pub fn is_done(&self) -> bool {
        self.dataset.len() as u32 >= self.params.sequences
    }

    fn take_snapshot(&mut self) {
        self.config.sonar.scan(
            &self.config.ring,
            self.world.index(),
            &self.pose,
            &mut self.rng,
            &mut self.scan,
        );
    }

    fn drive(&mut self, command: (f64, f64)) {
        let noisy = self.config.drive.noisy(command, &mut self.rng);
        let out = self.config.drive.execute(
            &self.pose,
            noisy,
            self.world.index(),
            self.config.body_radius_cm,
        );
        self.pose = out.pose;
        if out.bumped {
            self.stats.bumps += 1;
        }
    }

    fn start_new_episode_if_due(&mut self) {
        let per = self.params.sequences.div_ceil(self.params.episodes).max(1);
        let next = self.dataset.len() as u32 / per;
        if next > self.episode && next < self.params.episodes {
            self.episode = next;
            if let Some(p) = self.world.free_space().sample(&mut self.rng) {
                let heading = self
                    .rng
                    .uniform_range(-std::f64::consts::PI, std::f64::consts::PI);
                self.pose = Pose::new(p.x, p.y, heading);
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
        if self.dataset.is_empty() {
            self.trail.clear();
        } else {
            self.trail.push(DVec2::NAN);
        }
        self.trail.push(pose.position());
    }

    fn step_sequence_inner(&mut self, choose: Option<&mut TurnChooser<'_>>) -> Option<usize> {
        if self.is_done() {
            return None;
        }
        self.start_new_episode_if_due();
        let m = self.params.steps as usize;
        let r = self.scan.len();
        let start_pose = self.pose;
        let mut readings = Vec::with_capacity(m * r);
        for step in 0..m {
            if step > 0 {
                let cmd = self.config.drive.move_command(self.params.step_cm);
                self.drive(cmd);
                self.stats.moves += 1;
                self.trail.push(self.pose.position());
            }
            self.take_snapshot();
            self.stats.snapshots += 1;
            readings.extend_from_slice(&self.scan);
        }
        // The turn after the sequence: random, or collision avoidance on the latest scan.
        let wanted = match choose {
            Some(choose) => {
                let w = choose(&readings);
                // Nearest multiple of 30 (ties away from zero), wrapped into (-180, 180].
                let w = ((w as i64 + if w >= 0 { 15 } else { -15 }) / 30 * 30).rem_euclid(360);
                (if w > 180 { w - 360 } else { w }) as i32
            }
            None => {
                let random_index =
                    self.rng.below(self.params.random_turns_deg.len() as u64) as usize;
                self.params.random_turns_deg[random_index]
            }
        };
        let mut total_turn = 0i32;
        let mut avoid = false;
        let mut chains = 0;
        // What the behaviour decides on: what it heard during the sequence, then after each
        // chained turn that memory turned with the robot plus the fresh scan.
        let snapshots: Vec<&[f64]> = readings.chunks(r).collect();
        let mut heard = Heard::from_sequence(&self.behaviour, &snapshots, self.params.step_cm);
        loop {
            match self.behaviour.decide(&heard, wanted, chains > 0) {
                TurnDecision::Go { turn_deg, avoided } => {
                    avoid |= avoided;
                    total_turn += turn_deg;
                    let cmd = self
                        .config
                        .drive
                        .turn_command((turn_deg as f64).to_radians());
                    self.drive(cmd);
                    break;
                }
                TurnDecision::Chain { turn_deg } => {
                    avoid = true;
                    chains += 1;
                    total_turn += turn_deg;
                    let cmd = self
                        .config
                        .drive
                        .turn_command((turn_deg as f64).to_radians());
                    self.drive(cmd);
                    self.take_snapshot();
                    heard.turned((turn_deg as f64).to_radians());
                    heard.add_scan(&self.behaviour, &self.scan);
                    if chains >= 4 {
                        // Boxed in on every side: go the most open way and let bumps count.
                        let best = self.behaviour.most_open_turn(&heard);
                        total_turn += best;
                        let cmd = self.config.drive.turn_command((best as f64).to_radians());
                        self.drive(cmd);
                        break;
                    }
                }
            }
        }
        if avoid {
            self.stats.avoidances += 1;
        }
        self.trail.push(self.pose.position());
        let region = self
            .world
            .region_at(start_pose.position())
            .map(str::to_string);
        let meta = SequenceMeta {
            episode: self.episode,
            action: turn_action_id(total_turn),
            avoid,
            start_pose: Some(start_pose),
            region,
        };
        // Readings come from the sonar model, which clamps to [0, max range].
        if self.dataset.push(&readings, meta).is_err() {
            return None;
        }
        self.stats.sequences += 1;
        Some(self.dataset.len() - 1)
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
