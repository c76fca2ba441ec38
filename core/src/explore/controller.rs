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

use super::behaviour::{Behaviour, Heard, TurnDecision};
use super::{ExploreError, ExploreParams, RobotConfig};
use crate::dataset::turn_action_id;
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
            done: None,
        })
    }

    /// Start a new sequence (drops an unfinished one).
    pub fn begin(&mut self) {
        self.phase = Phase::Snapshot(0);
        self.readings.clear();
        self.heard = Heard::default();
        self.wanted = 0;
        self.total_turn = 0;
        self.avoided = false;
        self.bumped = false;
        self.chains = 0;
        self.done = None;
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
        let clamped: Vec<f64> = scan.iter().map(|&r| r.clamp(0.0, max)).collect();
        self.heard.add_scan(&self.behaviour, &clamped);
        if in_sequence {
            let Phase::Snapshot(k) = self.phase else {
                unreachable!("checked above")
            };
            self.readings.extend_from_slice(&clamped);
            self.phase = if k + 1 < self.steps {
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
                self.phase = Phase::Snapshot(k);
                Ok(())
            }
            Phase::Turning { deg, last } => {
                if last {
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
        if self.chains >= MAX_CHAINS {
            // Boxed in on every side: go the most open way and let bumps count.
            let best = self.behaviour.most_open_turn(&self.heard);
            self.total_turn += best;
            self.phase = Phase::Turning {
                deg: best,
                last: true,
            };
            return;
        }
        match self
            .behaviour
            .decide(&self.heard, self.wanted, self.chains > 0)
        {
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

    fn finish(&mut self) {
        self.done = Some(RecordedSequence {
            readings: std::mem::take(&mut self.readings),
            turn_deg: self.total_turn,
            action: turn_action_id(self.total_turn),
            avoided: self.avoided,
            bumped: self.bumped,
        });
        self.phase = Phase::Finished;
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
