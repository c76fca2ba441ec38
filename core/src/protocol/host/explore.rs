//! Explore runs on the robot: the simulator's behaviour code driving the session's commands.

use crate::explore::{Action, ExploreParams, SequenceController};
use crate::protocol::{Done, HostCommand};
use crate::rng::SimRng;

use super::{
    with_seq, ExploreRun, HostError, HostSession, MotionEnd, Origin, RobotExploreSettings,
    RobotSequence, SessionEvent,
};

/// An explore run ends when this many of its motions in a row were cut short.
pub const MAX_CUTS_IN_A_ROW: u32 = 3;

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
            after_cut: false,
            cuts_in_a_row: 0,
        });
        self.cut_short = None;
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

    pub(super) fn explore_moved(&mut self, now_ms: f64, command: &HostCommand, done: &Done) {
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        if matches!(done.end, MotionEnd::Watchdog | MotionEnd::Stopped) {
            self.explore_cut_short(now_ms, command, done);
            return;
        }
        run.cuts_in_a_row = 0;
        if let Err(e) = run.controller.moved(done.distance_cm, done.bumped()) {
            self.end_explore_with_error(format!("explore: {e}"));
            return;
        }
        self.advance_explore(now_ms);
    }

    /// An explore motion the robot ended before its end (`DONE ... W` or `S`): the step or turn
    /// did not happen as the behaviour asked, so the sequence being recorded (which a turn after
    /// its snapshots still belongs to) ends early by the one rule of `docs/formats.md`: it is
    /// dropped, the robot looks around again where it stands, and the next sequence starts a new
    /// episode. After [`MAX_CUTS_IN_A_ROW`] in a row the run ends.
    fn explore_cut_short(&mut self, now_ms: f64, command: &HostCommand, done: &Done) {
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        let dropped = !run.controller.partial_readings().is_empty();
        run.controller.begin_at_new_place();
        run.want_start_pose = false;
        run.start_pose = None;
        run.after_cut = true;
        run.cuts_in_a_row += 1;
        let in_a_row = run.cuts_in_a_row;
        self.counters.motions_cut_short += 1;
        if dropped {
            self.counters.sequences_dropped += 1;
        }
        let why = match done.end {
            MotionEnd::Watchdog => "the robot's watchdog (no line from the host for 1 s)",
            _ => "a stop",
        };
        let did = match *command {
            HostCommand::Step { distance_cm, .. } => {
                format!("{:.1} of {distance_cm:.1} cm", done.distance_cm)
            }
            HostCommand::Turn { angle_deg, .. } => {
                format!("{:.1} of {angle_deg:.1}°", done.angle_deg)
            }
            _ => format!("{:.1} cm, {:.1}°", done.distance_cm, done.angle_deg),
        };
        let what = if dropped {
            "the sequence being recorded was dropped and the next one starts a new episode"
        } else {
            "no sequence was being recorded"
        };
        let text = format!(
            "{} {} was cut short by {why} after {did}: {what}",
            command.tag(),
            done.seq
        );
        self.note(text.clone());
        self.cut_short = Some(text.clone());
        if in_a_row >= MAX_CUTS_IN_A_ROW {
            self.end_explore_with_error(format!(
                "{in_a_row} motions in a row were cut short (the last: {text})"
            ));
            return;
        }
        self.message(text, false);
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
                    if let Some(mut recorded) = run.controller.take_sequence() {
                        recorded.after_break |= std::mem::take(&mut run.after_cut);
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
