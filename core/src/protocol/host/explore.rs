//! Explore runs on the robot: the simulator's behaviour code driving the session's commands.

use crate::explore::{Action, ExploreParams, SequenceController};
use crate::protocol::{Done, HostCommand};
use crate::rng::SimRng;

use super::{
    with_seq, ExploreRun, HostError, HostSession, MotionEnd, Origin, RobotExploreSettings,
    RobotSequence, SessionEvent,
};

impl HostSession {
    /// Start an explore run of `settings.sequences` sequences with the simulator's behaviour.
    /// Its sequences go into a new episode of the dataset they are taken into, even when it
    /// cannot start.
    pub fn start_explore(
        &mut self,
        now_ms: f64,
        settings: RobotExploreSettings,
    ) -> Result<(), HostError> {
        self.episode = None;
        self.teleop_ready()?;
        let hello = self.hello.as_ref().ok_or(HostError::NoHello)?;
        if settings.sequences == 0 {
            return Err(HostError::NoSequences);
        }
        let config = Self::robot_config(hello);
        let params = ExploreParams {
            sequences: settings.sequences,
            steps: settings.steps,
            step_cm: settings.step_cm,
            ..ExploreParams::default()
        };
        let mut controller = SequenceController::new(&config, &params)?;
        // The robot stands wherever it was put: look around before the first move.
        controller.begin_at_new_place();
        self.explore = Some(ExploreRun {
            controller,
            rng: SimRng::seed_from_u64(settings.seed),
            target: settings.sequences,
            recorded: 0,
            want_start_pose: false,
            start_pose: None,
            stop_requested: false,
        });
        self.explore_settings = settings;
        self.advance_explore(now_ms);
        Ok(())
    }

    pub(super) fn end_explore_with_error(&mut self, what: String) {
        if let Some(run) = self.explore.take() {
            self.events.push(SessionEvent::ExploreEnded {
                text: format!(
                    "{what}: the explore run stopped after {} of {} sequences (all of them kept)",
                    run.recorded, run.target
                ),
                error: true,
            });
        }
    }

    pub(super) fn explore_scanned(&mut self, now_ms: f64) {
        let scan = self.last_scan.clone();
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        // The pose at the first snapshot of a sequence (not at the scans of looking around).
        let first_snapshot = run.controller.action() == (Action::Scan { in_sequence: true })
            && run.controller.partial_readings().is_empty();
        if first_snapshot && self.odometry_is_world {
            run.start_pose = None;
            run.want_start_pose = true;
        }
        if let Err(e) = run.controller.scanned(&scan) {
            self.end_explore_with_error(format!("explore: {e}"));
        }
        self.advance_explore(now_ms);
    }

    pub(super) fn explore_moved(&mut self, now_ms: f64, done: &Done) {
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        if let Err(e) = run.controller.moved(done.distance_cm, done.bumped()) {
            self.end_explore_with_error(format!("explore: {e}"));
            return;
        }
        if done.end == MotionEnd::Watchdog {
            self.note(format!(
                "the robot's watchdog ended motion {} (keepalives late?)",
                done.seq
            ));
        }
        self.advance_explore(now_ms);
    }

    /// Issues the explore run's next command when nothing is in flight; records finished
    /// sequences.
    pub(super) fn advance_explore(&mut self, now_ms: f64) {
        loop {
            if !self.open || self.pending.is_some() {
                return;
            }
            let Some(run) = self.explore.as_mut() else {
                return;
            };
            let command = match run.controller.action() {
                Action::Scan { .. } => HostCommand::Scan { seq: 0 },
                Action::Forward { cm } => HostCommand::Step {
                    seq: 0,
                    distance_cm: cm,
                },
                Action::Turn { deg } => HostCommand::Turn {
                    seq: 0,
                    angle_deg: f64::from(deg),
                },
                Action::ChooseTurn => {
                    let wanted = run.controller.random_turn(&mut run.rng);
                    if let Err(e) = run.controller.choose(wanted) {
                        self.end_explore_with_error(format!("explore: {e}"));
                        return;
                    }
                    continue;
                }
                Action::Finished => {
                    if let Some(recorded) = run.controller.take_sequence() {
                        let start_pose = run.start_pose.take();
                        run.recorded += 1;
                        self.sequences.push(RobotSequence {
                            recorded,
                            start_pose,
                        });
                        self.events.push(SessionEvent::Sequence);
                    }
                    let Some(run) = self.explore.as_mut() else {
                        return;
                    };
                    if run.recorded >= run.target || run.stop_requested {
                        let (recorded, target) = (run.recorded, run.target);
                        self.explore = None;
                        self.events.push(SessionEvent::ExploreEnded {
                            text: format!("explored {recorded} of {target} sequences on the robot"),
                            error: false,
                        });
                        return;
                    }
                    run.start_pose = None;
                    run.controller.begin();
                    continue;
                }
            };
            let seq = self.fresh_seq();
            let command = with_seq(command, seq);
            self.send(now_ms, command, Origin::Explore);
            return;
        }
    }

    /// Ask the explore run to end after the sequence being recorded.
    pub fn finish_explore_after_sequence(&mut self) {
        if let Some(run) = self.explore.as_mut() {
            run.stop_requested = true;
        }
    }
}
