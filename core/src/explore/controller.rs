//! One sequence at a time, as a state machine that asks for actions and is told what happened.
//!
//! This is the behaviour code shared by the simulated robot ([`super::Explorer`]) and a real robot
//! driven over the wire protocol (the browser's robot panel): the controller never touches a world
//! or a pose, it only asks for a scan, a forward step, the wanted turn or a turn, and decides
//! from the readings it is given. The caller carries each [`Action`] out and reports back:
//!
//! ```text
//! begin ─> Scan{in_sequence} ─scanned─> Forward ─moved─> Scan … (m snapshots)
//!       ─> ChooseTurn ─choose─> Turn ─moved─> Finished            (the way is clear)
//!                               Turn(±90) ─moved─> Scan{chain} ─scanned─> … (chained avoidance)
//! ```
//!
//! What the behaviour decides on is what it heard during the sequence and after each chained
//! turn ([`Heard`]), dead-reckoned from the reported forward distance and the commanded turns.
//!
//! A robot put down at a new place (a new episode at a random pose) has heard nothing yet, so
//! its first sequence would drive blind. [`SequenceController::begin_at_new_place`] first looks
//! around (scans, turns 15° left, scans, turns back, scans: a corner in the blind strip between
//! two cones in one scan lies inside a cone in the other) and, when the way ahead is blocked,
//! turns away by the same avoidance rule (re-scanning after each turn) before the first
//! snapshot; those scans and turns belong to no sequence. While it records that first sequence,
//! the rest of its path is checked before every forward step; a blocked one is dropped and the
//! orientation starts again (at most `MAX_REORIENTS` = 3 times).

use super::behaviour::{Behaviour, FreeRuns, Heard, TurnDecision};
use super::{ExploreError, ExploreParams, RobotConfig};
use crate::dataset::{turn_action_id, MAX_STEPS};
use crate::rng::SimRng;
use thiserror::Error;

/// What the controller wants done next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Take a scan and report it with [`SequenceController::scanned`]. `in_sequence` is false
    /// for the extra scans of chained avoidance, which are not part of the recorded sequence.
    Scan { in_sequence: bool },
    /// Drive straight ahead this far, then report with [`SequenceController::moved`].
    Forward { cm: f64 },
    /// Give the wanted turn after the sequence with [`SequenceController::choose`] (for
    /// exploration, a random one: [`SequenceController::random_turn`]).
    ChooseTurn,
    /// Turn in place by this much (positive = left), then report with
    /// [`SequenceController::moved`].
    Turn { deg: i32 },
    /// The sequence is complete: [`SequenceController::take_sequence`], then
    /// [`SequenceController::begin`] for the next one.
    Finished,
}

/// A report that does not fit the action asked for.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerError {
    #[error("{got} reported, but the controller asked for {expected}")]
    OutOfOrder {
        expected: &'static str,
        got: &'static str,
    },
    #[error("a scan of {got} readings, but the robot has {expected} sonars")]
    ScanLength { expected: usize, got: usize },
    #[error("reading {index} is {value}: expected a finite number of cm")]
    BadReading { index: usize, value: f64 },
}

/// A recorded sequence and the turn executed after it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedSequence {
    /// m × r readings, snapshot-major, cm.
    pub readings: Vec<f64>,
    /// Total turn executed after the sequence, degrees (positive = left).
    pub turn_deg: i32,
    /// The dataset action id of that turn ([`turn_action_id`]).
    pub action: u32,
    /// Whether collision avoidance overrode the wanted turn.
    pub avoided: bool,
    /// Whether any motion of the sequence or its turn reported a bump.
    pub bumped: bool,
    /// Whether a sequence was ended early (and dropped) just before this one, in the same run:
    /// the previous recorded sequence's turn does not lead to this one, so the caller starts a
    /// new episode with it (the rule in `docs/formats.md`).
    pub after_break: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    /// Waiting for snapshot `k` of the sequence.
    Snapshot(u32),
    /// Waiting for the move before snapshot `k`.
    Moving(u32),
    ChooseTurn,
    /// Waiting for a turn; `last` when the sequence ends after it.
    Turning {
        deg: i32,
        last: bool,
    },
    ChainScan,
    Finished,
}

/// Most orientation turns at a new place before the controller takes the most open way.
const MAX_ORIENT_TURNS: u32 = 6;

/// At a new place the controller also scans with the ring turned by this much and back: the
/// narrow blind strips between neighbouring cones then fall inside a cone of the other scan.
const LOOK_AROUND_DEG: i32 = 15;

/// Most times in a row a sequence is ended early and the orientation started again before the
/// path check is skipped (the robot then drives on what it heard, and a bump stops it).
const MAX_REORIENTS: u32 = 12;

/// The exploration behaviour for one robot, sequence by sequence.
#[derive(Debug, Clone)]
pub struct SequenceController {
    behaviour: Behaviour,
    steps: u32,
    step_cm: f64,
    sonars: usize,
    random_turns_deg: Vec<i32>,
    phase: Phase,
    readings: Vec<f64>,
    heard: Heard,
    wanted: i32,
    total_turn: i32,
    avoided: bool,
    bumped: bool,
    chains: u32,
    /// Before the first snapshot at a new place: scans and turns until the way ahead is clear.
    orienting: bool,
    /// Look-around turns still to do before deciding at a new place (2, 1, 0).
    looks_left: u8,
    /// Recording the first sequence at a new place: the rest of its path is checked before
    /// every forward step, and a blocked one starts the orientation again.
    first_at_place: bool,
    /// Orientations started again at this place.
    reorients: u32,
    /// A forward step of this sequence bumped: the rest of its snapshots are taken in place.
    contact: bool,
    /// A sequence of this cycle was ended early and dropped (see [`RecordedSequence::after_break`]).
    broke: bool,
    /// Sequences ended early so far (counted over the controller's life).
    ended_early: u64,
    /// The simulator's exact free runs from the current pose, when exact-geometry avoidance is
    /// on (see [`SequenceController::set_exact_runs`]).
    exact: Option<FreeRuns>,
    done: Option<RecordedSequence>,
}

/// The most chained ±90° turns before the controller gives up and takes the most open way.
const MAX_CHAINS: u32 = 4;

impl SequenceController {
    /// Check the parameters that concern one sequence (steps, step length, turns, ring, body).
    pub fn new(
        config: &RobotConfig,
        params: &ExploreParams,
    ) -> Result<SequenceController, ExploreError> {
        let invalid = |field, expected, found: String| ExploreError::Invalid {
            field,
            expected,
            found,
        };
        // The message spells the cap out (a static text): they must agree.
        const _: () = assert!(MAX_STEPS == 64);
        if params.steps == 0 || params.steps > MAX_STEPS {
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
            config,
            params.steps,
            params.step_cm,
            &params.random_turns_deg,
            params.avoid.clone(),
        );
        let sonars = config.ring.mounts.len();
        Ok(SequenceController {
            behaviour,
            steps: params.steps,
            step_cm: params.step_cm,
            sonars,
            random_turns_deg: params.random_turns_deg.clone(),
            phase: Phase::Idle,
            readings: Vec::with_capacity(params.steps as usize * sonars),
            heard: Heard::default(),
            wanted: 0,
            total_turn: 0,
            avoided: false,
            bumped: false,
            chains: 0,
            orienting: false,
            looks_left: 0,
            first_at_place: false,
            reorients: 0,
            contact: false,
            broke: false,
            ended_early: 0,
            exact: None,
            done: None,
        })
    }

    /// Start a new sequence (drops an unfinished one).
    pub fn begin(&mut self) {
        self.phase = Phase::Snapshot(0);
        self.readings.clear();
        // What was heard here, and any touch, outlives its sequence: a corner heard before the
        // turn can lie in the blind strip between two cones after it.
        self.heard = self.heard.carried(self.behaviour.clearance_cm());
        self.wanted = 0;
        self.total_turn = 0;
        self.avoided = false;
        self.bumped = false;
        self.chains = 0;
        self.orienting = false;
        self.looks_left = 0;
        self.first_at_place = false;
        self.reorients = 0;
        self.contact = false;
        self.broke = false;
        self.done = None;
    }

    /// Like [`begin`](Self::begin), for a robot just put down somewhere new: it first looks
    /// around (`Scan { in_sequence: false }`, `Turn { deg: 15 }`, scan, `Turn { deg: -15 }`,
    /// scan) and, while the way ahead is blocked, asks for avoidance turns and re-scans, then
    /// records the sequence as usual (see the module docs). These turns are part of no
    /// sequence's action (there is no earlier sequence at this place).
    pub fn begin_at_new_place(&mut self) {
        self.begin();
        self.orienting = true;
        self.looks_left = 2;
        self.phase = Phase::ChainScan;
    }

    /// What to do now.
    pub fn action(&self) -> Action {
        match self.phase {
            Phase::Idle | Phase::Finished => {
                if self.done.is_some() || self.phase == Phase::Finished {
                    Action::Finished
                } else {
                    // Not begun: the first thing is always the first scan.
                    Action::Scan { in_sequence: true }
                }
            }
            Phase::Snapshot(_) => Action::Scan { in_sequence: true },
            Phase::Moving(_) => Action::Forward { cm: self.step_cm },
            Phase::ChooseTurn => Action::ChooseTurn,
            Phase::Turning { deg, .. } => Action::Turn { deg },
            Phase::ChainScan => Action::Scan { in_sequence: false },
        }
    }

    /// Draw the exploration's random turn (uniform over the action set) from `rng`.
    pub fn random_turn(&self, rng: &mut SimRng) -> i32 {
        let i = rng.below(self.random_turns_deg.len() as u64) as usize;
        self.random_turns_deg[i]
    }

    /// Snapshots per sequence.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Sonars per snapshot.
    pub fn sonars(&self) -> usize {
        self.sonars
    }

    /// The behaviour deciding the turns.
    pub fn behaviour(&self) -> &Behaviour {
        &self.behaviour
    }

    /// Report the scan asked for by [`Action::Scan`]. Readings must be finite; they are clamped
    /// to [0, max range] as the sonar model's are.
    pub fn scanned(&mut self, scan: &[f64]) -> Result<(), ControllerError> {
        if self.phase == Phase::Idle {
            self.begin();
        }
        let in_sequence = match self.phase {
            Phase::Snapshot(_) => true,
            Phase::ChainScan => false,
            _ => return Err(self.out_of_order("a scan")),
        };
        if scan.len() != self.sonars {
            return Err(ControllerError::ScanLength {
                expected: self.sonars,
                got: scan.len(),
            });
        }
        if let Some((index, &value)) = scan.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControllerError::BadReading { index, value });
        }
        let max = self.behaviour.max_range_cm();
        // The clamped copy lives on the stack for any sane ring (no allocation per scan).
        let mut small = [0.0f64; 32];
        let mut large = Vec::new();
        let clamped: &mut [f64] = if scan.len() <= small.len() {
            &mut small[..scan.len()]
        } else {
            large.resize(scan.len(), 0.0);
            &mut large
        };
        for (c, &r) in clamped.iter_mut().zip(scan) {
            *c = r.clamp(0.0, max);
        }
        let clamped = &*clamped;
        self.heard.add_scan(&self.behaviour, clamped);
        if in_sequence {
            let Phase::Snapshot(k) = self.phase else {
                unreachable!("checked above")
            };
            self.readings.extend_from_slice(clamped);
            let rest_cm = (self.steps - 1 - k) as f64 * self.step_cm;
            if k + 1 < self.steps
                && !self.contact
                && self.reorients < MAX_REORIENTS
                && !self
                    .behaviour
                    .ahead_clear(&self.heard, self.exact.as_ref(), rest_cm)
            {
                // The rest of the path is blocked by something heard during the sequence: end
                // it early, drop it, and turn away (nothing of it is recorded).
                self.end_early();
                return Ok(());
            }
            self.phase = if k + 1 < self.steps && self.contact {
                // Touching something ahead: no more forward steps in this sequence.
                Phase::Snapshot(k + 1)
            } else if k + 1 < self.steps {
                Phase::Moving(k + 1)
            } else {
                Phase::ChooseTurn
            };
        } else {
            self.decide();
        }
        Ok(())
    }

    /// Give the wanted turn after [`Action::ChooseTurn`]. It is rounded to the nearest multiple
    /// of 30° (ties away from zero) and wrapped into (-180, 180]. Collision avoidance may still
    /// override it.
    pub fn choose(&mut self, wanted_deg: i32) -> Result<(), ControllerError> {
        if self.phase != Phase::ChooseTurn {
            return Err(self.out_of_order("a wanted turn"));
        }
        let w = wanted_deg as i64;
        let w = ((w + if w >= 0 { 15 } else { -15 }) / 30 * 30).rem_euclid(360);
        self.wanted = (if w > 180 { w - 360 } else { w }) as i32;
        self.decide();
        Ok(())
    }

    /// Report the motion asked for by [`Action::Forward`] or [`Action::Turn`]: `forward_cm` is
    /// the distance actually driven for a forward step (ignored for a turn, whose commanded angle
    /// is what the behaviour's memory turns by), `bumped` whether the body touched something.
    /// After a forward step that bumped, the behaviour remembers a surface touching the front of
    /// the body (so the turn after the sequence leads away from it) and takes the sequence's
    /// remaining snapshots in place instead of driving into it again.
    pub fn moved(&mut self, forward_cm: f64, bumped: bool) -> Result<(), ControllerError> {
        self.bumped |= bumped;
        match self.phase {
            Phase::Moving(k) => {
                let cm = if forward_cm.is_finite() {
                    forward_cm
                } else {
                    self.step_cm
                };
                self.heard.moved_forward(cm);
                if bumped {
                    self.contact = true;
                    self.heard.add_contact(self.behaviour.radius_cm());
                }
                self.phase = Phase::Snapshot(k);
                Ok(())
            }
            Phase::Turning { deg, last } => {
                if last {
                    // Only contacts outlive the sequence (see `begin`): turn them too.
                    self.heard.turned((deg as f64).to_radians());
                }
                if last && self.orienting {
                    self.start_recording();
                } else if last {
                    self.finish();
                } else {
                    self.heard.turned((deg as f64).to_radians());
                    self.phase = Phase::ChainScan;
                }
                Ok(())
            }
            _ => Err(self.out_of_order("a motion")),
        }
    }

    /// The finished sequence, once [`Action::Finished`].
    pub fn take_sequence(&mut self) -> Option<RecordedSequence> {
        let s = self.done.take();
        if s.is_some() {
            self.phase = Phase::Idle;
        }
        s
    }

    /// The readings recorded so far in the current sequence.
    pub fn partial_readings(&self) -> &[f64] {
        &self.readings
    }

    fn decide(&mut self) {
        if self.orienting {
            self.orient();
            return;
        }
        if self.chains >= MAX_CHAINS {
            // Boxed in on every side: go the most open way and let bumps count.
            let best = self
                .behaviour
                .most_open_turn(&self.heard, self.exact.as_ref());
            self.total_turn += best;
            self.phase = Phase::Turning {
                deg: best,
                last: true,
            };
            return;
        }
        match self.behaviour.decide(
            &self.heard,
            self.exact.as_ref(),
            self.wanted,
            self.chains > 0,
        ) {
            TurnDecision::Go { turn_deg, avoided } => {
                self.avoided |= avoided;
                self.total_turn += turn_deg;
                self.phase = Phase::Turning {
                    deg: turn_deg,
                    last: true,
                };
            }
            TurnDecision::Chain { turn_deg } => {
                self.avoided = true;
                self.chains += 1;
                self.total_turn += turn_deg;
                self.phase = Phase::Turning {
                    deg: turn_deg,
                    last: false,
                };
            }
        }
    }

    /// One decision before the first snapshot at a new place (see
    /// [`begin_at_new_place`](Self::begin_at_new_place)).
    fn orient(&mut self) {
        // First look around: scan, turn by LOOK_AROUND_DEG, scan, turn back, scan.
        match self.looks_left {
            2 | 1 => {
                let deg = if self.looks_left == 2 {
                    LOOK_AROUND_DEG
                } else {
                    -LOOK_AROUND_DEG
                };
                self.looks_left -= 1;
                self.phase = Phase::Turning { deg, last: false };
                return;
            }
            _ => {}
        }
        if self.chains >= MAX_ORIENT_TURNS {
            // Boxed in: take the most open way, then start recording whatever it is.
            match self
                .behaviour
                .most_open_turn(&self.heard, self.exact.as_ref())
            {
                0 => self.start_recording(),
                deg => self.phase = Phase::Turning { deg, last: true },
            }
            return;
        }
        let turn = match self
            .behaviour
            .decide(&self.heard, self.exact.as_ref(), 0, false)
        {
            TurnDecision::Go { turn_deg: 0, .. } => None,
            TurnDecision::Go { turn_deg, .. } | TurnDecision::Chain { turn_deg } => Some(turn_deg),
        };
        match turn {
            Some(deg) => {
                self.chains += 1;
                // Re-scan after the turn (never `last`: the sequence has not begun).
                self.phase = Phase::Turning { deg, last: false };
            }
            None => self.start_recording(),
        }
    }

    /// Leave the orientation and wait for the first snapshot, with a fresh memory.
    fn start_recording(&mut self) {
        self.orienting = false;
        self.first_at_place = true;
        self.chains = 0;
        self.heard = self.heard.carried(self.behaviour.clearance_cm());
        self.phase = Phase::Snapshot(0);
    }

    fn finish(&mut self) {
        self.done = Some(RecordedSequence {
            readings: std::mem::take(&mut self.readings),
            turn_deg: self.total_turn,
            action: turn_action_id(self.total_turn),
            avoided: self.avoided,
            bumped: self.bumped,
            after_break: self.broke,
        });
        self.phase = Phase::Finished;
    }

    /// Drop the sequence being recorded and turn away before recording again: at a new place
    /// (nothing recorded there yet) by looking around again, otherwise from what was heard. What
    /// it heard (and any bump) stays remembered for the new decision.
    fn end_early(&mut self) {
        self.ended_early += 1;
        // After a break, `first_at_place` is set again by the new orientation: the place is no
        // longer new (sequences were recorded here).
        let at_new_place = self.first_at_place && !self.broke;
        let broke = self.broke || !at_new_place;
        let (reorients, heard) = (self.reorients + 1, std::mem::take(&mut self.heard));
        self.begin_at_new_place();
        if !at_new_place {
            // It has just heard its surroundings while moving: no look-around needed.
            self.looks_left = 0;
        }
        self.heard = heard;
        self.reorients = reorients;
        self.broke = broke;
    }

    /// What the behaviour remembers of the current sequence (robot frame).
    pub fn heard(&self) -> &Heard {
        &self.heard
    }

    /// Sequences ended early (and dropped) so far.
    pub fn ended_early(&self) -> u64 {
        self.ended_early
    }

    /// Exact-geometry avoidance (simulator only): the free runs of the grown body along every
    /// candidate turn from the current pose, computed from the true walls. Give them before
    /// every [`scanned`](Self::scanned) and [`choose`](Self::choose) while exact avoidance is on;
    /// `None` returns to the sonar-only behaviour.
    pub fn set_exact_runs(&mut self, runs: Option<FreeRuns>) {
        self.exact = runs;
    }

    /// Whether the behaviour is waiting on a report that may decide a turn or end the sequence
    /// (a scan or a wanted turn), so that exact free runs must be fresh.
    pub fn needs_free_runs(&self) -> bool {
        matches!(
            self.phase,
            Phase::Snapshot(_) | Phase::ChainScan | Phase::ChooseTurn | Phase::Idle
        )
    }

    fn out_of_order(&self, got: &'static str) -> ControllerError {
        let expected = match self.action() {
            Action::Scan { .. } => "a scan",
            Action::Forward { .. } | Action::Turn { .. } => "a motion",
            Action::ChooseTurn => "a wanted turn",
            Action::Finished => "take_sequence and begin",
        };
        ControllerError::OutOfOrder { expected, got }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller(steps: u32) -> SequenceController {
        let params = ExploreParams {
            steps,
            ..ExploreParams::default()
        };
        SequenceController::new(&RobotConfig::default(), &params).expect("valid")
    }

    #[test]
    fn open_space_records_m_snapshots_then_turns_as_wanted() {
        let mut c = controller(4);
        c.begin();
        let far = vec![250.0; 12];
        for k in 0..4 {
            assert_eq!(
                c.action(),
                Action::Scan { in_sequence: true },
                "snapshot {k}"
            );
            c.scanned(&far).expect("scan");
            if k < 3 {
                assert_eq!(c.action(), Action::Forward { cm: 20.0 });
                c.moved(20.0, false).expect("move");
            }
        }
        assert_eq!(c.action(), Action::ChooseTurn);
        c.choose(-60).expect("choose");
        assert_eq!(c.action(), Action::Turn { deg: -60 });
        c.moved(0.0, false).expect("turn");
        assert_eq!(c.action(), Action::Finished);
        let s = c.take_sequence().expect("finished");
        assert_eq!(s.readings.len(), 48);
        assert_eq!(s.turn_deg, -60);
        assert_eq!(s.action, turn_action_id(-60));
        assert!(!s.avoided && !s.bumped);
        assert_eq!(c.action(), Action::Scan { in_sequence: true });
    }

    #[test]
    fn a_wall_ahead_overrides_the_wanted_turn_and_a_dead_end_chains() {
        let mut c = controller(2);
        c.begin();
        // Walls 40 cm away on every side: nothing within ±90° clears a 30 cm path.
        let boxed = vec![40.0; 12];
        c.scanned(&boxed).expect("scan");
        c.moved(20.0, false).expect("move");
        c.scanned(&boxed).expect("scan");
        c.choose(0).expect("choose");
        let Action::Turn { deg } = c.action() else {
            panic!("expected a turn, got {:?}", c.action())
        };
        assert_eq!(deg.abs(), 90, "a chained ±90° turn");
        c.moved(0.0, false).expect("turn");
        assert_eq!(c.action(), Action::Scan { in_sequence: false });
        // Open space after the turn: the chain ends with a clear turn.
        c.scanned(&[250.0; 12]).expect("chain scan");
        let Action::Turn { .. } = c.action() else {
            panic!("expected the final turn, got {:?}", c.action())
        };
        c.moved(0.0, true).expect("turn");
        let s = c.take_sequence().expect("finished");
        assert!(s.avoided && s.bumped);
        assert_eq!(s.readings, [boxed.clone(), boxed].concat());
    }

    /// Every reading at max range but the front sensor's.
    fn wall_ahead(cm: f64) -> Vec<f64> {
        let mut v = vec![250.0; 12];
        v[0] = cm;
        v
    }

    #[test]
    fn a_new_place_looks_around_then_turns_away_from_a_wall_before_recording() {
        let mut c = controller(4);
        c.begin_at_new_place();
        assert_eq!(c.action(), Action::Scan { in_sequence: false });
        c.scanned(&wall_ahead(30.0)).expect("first look");
        assert_eq!(c.action(), Action::Turn { deg: 15 });
        c.moved(0.0, false).expect("look left");
        c.scanned(&[250.0; 12]).expect("second look");
        assert_eq!(c.action(), Action::Turn { deg: -15 });
        c.moved(0.0, false).expect("look back");
        c.scanned(&wall_ahead(30.0)).expect("third look");
        // The wall 30 cm ahead blocks the way: an avoidance turn, then a re-check.
        let Action::Turn { deg } = c.action() else {
            panic!("expected an avoidance turn, got {:?}", c.action())
        };
        assert_ne!(deg, 0);
        c.moved(0.0, false).expect("turn away");
        assert_eq!(c.action(), Action::Scan { in_sequence: false });
        c.scanned(&[250.0; 12]).expect("re-check");
        // Clear: the sequence proper starts, and the orientation is part of no action.
        assert_eq!(c.action(), Action::Scan { in_sequence: true });
        assert!(c.partial_readings().is_empty());
        for k in 0..4 {
            c.scanned(&[250.0; 12]).expect("snapshot");
            if k < 3 {
                assert_eq!(c.action(), Action::Forward { cm: 20.0 });
                c.moved(20.0, false).expect("step");
            }
        }
        c.choose(30).expect("choose");
        assert_eq!(c.action(), Action::Turn { deg: 30 });
        c.moved(0.0, false).expect("turn");
        let s = c.take_sequence().expect("finished");
        assert_eq!((s.turn_deg, s.avoided, s.bumped), (30, false, false));
        assert_eq!(s.readings, vec![250.0; 48]);
    }

    #[test]
    fn the_first_sequence_at_a_new_place_is_dropped_when_its_path_becomes_blocked() {
        let mut c = controller(4);
        c.begin_at_new_place();
        for _ in 0..2 {
            c.scanned(&[250.0; 12]).expect("look");
            c.moved(0.0, false).expect("look turn");
        }
        c.scanned(&[250.0; 12]).expect("look");
        assert_eq!(c.action(), Action::Scan { in_sequence: true });
        c.scanned(&[250.0; 12]).expect("snapshot 0");
        c.moved(20.0, false).expect("step");
        // Something 35 cm ahead comes into view: 40 cm of path are left, so it is dropped.
        c.scanned(&wall_ahead(35.0)).expect("snapshot 1");
        assert_eq!(c.action(), Action::Scan { in_sequence: false });
        assert!(
            c.partial_readings().is_empty(),
            "the partial sequence is dropped"
        );
        // The new orientation still knows the wall: after looking around it turns away.
        c.scanned(&[250.0; 12]).expect("look");
        c.moved(0.0, false).expect("look turn");
        c.scanned(&[250.0; 12]).expect("look");
        c.moved(0.0, false).expect("look turn");
        c.scanned(&[250.0; 12]).expect("look");
        let Action::Turn { deg } = c.action() else {
            panic!("expected an avoidance turn, got {:?}", c.action())
        };
        assert_ne!(deg, 0);
    }

    #[test]
    fn a_bump_stops_the_forward_steps_and_the_turn_leads_away() {
        let mut c = controller(4);
        c.begin();
        c.scanned(&[250.0; 12]).expect("snapshot 0");
        assert_eq!(c.action(), Action::Forward { cm: 20.0 });
        // Touched something unseen after 5 cm.
        c.moved(5.0, true).expect("step");
        for _ in 0..3 {
            assert_eq!(c.action(), Action::Scan { in_sequence: true });
            c.scanned(&[250.0; 12]).expect("snapshot in place");
        }
        assert_eq!(c.action(), Action::ChooseTurn);
        c.choose(0).expect("choose");
        let mut total = 0;
        loop {
            match c.action() {
                Action::Turn { deg } => {
                    total += deg;
                    c.moved(0.0, false).expect("turn");
                }
                Action::Scan { in_sequence: false } => c.scanned(&[250.0; 12]).expect("chain"),
                Action::Finished => break,
                other => panic!("unexpected {other:?}"),
            }
        }
        let s = c.take_sequence().expect("finished");
        assert!(s.bumped && s.avoided);
        assert!(total.abs() > 90, "turned away from the contact: {total}°");
        assert_eq!(s.turn_deg, total);
    }

    #[test]
    fn reports_out_of_order_or_malformed_are_errors_naming_what_was_expected() {
        let mut c = controller(4);
        c.begin();
        let e = c.moved(20.0, false).expect_err("no move asked for");
        assert_eq!(
            e.to_string(),
            "a motion reported, but the controller asked for a scan"
        );
        let e = c.scanned(&[1.0; 5]).expect_err("short scan");
        assert_eq!(
            e.to_string(),
            "a scan of 5 readings, but the robot has 12 sonars"
        );
        let mut bad = vec![100.0; 12];
        bad[3] = f64::NAN;
        let e = c.scanned(&bad).expect_err("NaN");
        assert_eq!(
            e.to_string(),
            "reading 3 is NaN: expected a finite number of cm"
        );
        // Nothing was recorded by the bad reports.
        assert!(c.partial_readings().is_empty());
        c.scanned(&[300.0; 12]).expect("clamped");
        assert_eq!(c.partial_readings(), &[250.0; 12]);
    }

    #[test]
    fn wanted_turns_are_rounded_to_the_action_set() {
        for (wanted, expected) in [
            (44, 30),
            (45, 60),
            (-45, -60),
            (179, 180),
            (-170, 180),
            (200, -150),
        ] {
            let mut c = controller(1);
            c.begin();
            c.scanned(&[250.0; 12]).expect("scan");
            c.choose(wanted).expect("choose");
            assert_eq!(
                c.action(),
                Action::Turn { deg: expected },
                "wanted {wanted}"
            );
        }
    }
}
