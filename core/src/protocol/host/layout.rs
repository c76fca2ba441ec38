//! The robot's layout in the simulator's terms: its config, bearings, and sequences in a dataset.

use crate::dataset::{Dataset, DatasetError, SequenceMeta};
use crate::protocol::Hello;
use crate::robot::sonar::{SonarMount, SonarRing};
use crate::robot::Pose;
use crate::world::DEFAULT_BODY_RADIUS_CM;

use super::{HostSession, RobotConfig, RobotSequence};

impl HostSession {
    /// The robot's ring, drive and layout as the simulator's [`RobotConfig`]: bearings from
    /// `HELLO` (wrapped into `[0, 360)` like the simulator's ring, so both fill compatible
    /// datasets), mounted on a body of the default radius, the robot's maximum range and wheel
    /// base.
    pub fn robot_config(hello: &Hello) -> RobotConfig {
        let defaults = RobotConfig::default();
        RobotConfig {
            body_radius_cm: DEFAULT_BODY_RADIUS_CM,
            ring: SonarRing {
                mounts: hello
                    .bearings_deg
                    .iter()
                    .map(|&b| SonarMount {
                        bearing_rad: clean_bearing_deg(b).to_radians(),
                        offset_cm: DEFAULT_BODY_RADIUS_CM,
                    })
                    .collect(),
            },
            sonar: crate::robot::SonarModel {
                max_range_cm: hello.max_range_cm,
                ..defaults.sonar
            },
            drive: crate::robot::drive::DriveModel {
                wheel_base_cm: hello.wheel_base_cm,
                ..defaults.drive
            },
        }
    }
}

/// A bearing from `HELLO` (−180..180) as the simulator writes them: in `[0, 360)`, rounded to
/// 1e-9°.
pub fn clean_bearing_deg(b: f64) -> f64 {
    let b = b.rem_euclid(360.0);
    let b = (b * 1e9).round() / 1e9;
    if b >= 360.0 {
        0.0
    } else {
        b
    }
}

/// Appends recorded robot sequences to `dataset` in episode `episode`; returns how many went in.
/// A sequence recorded after one was ended early and dropped (`after_break`) starts the next
/// episode when the current one already holds sequences, as in the simulator (the previous
/// sequence's turn does not lead to it); `episode` is left at the last one used. A sequence that
/// does not fit (which the controller never makes) is skipped with its error.
pub fn append_sequences(
    dataset: &mut Dataset,
    sequences: &[RobotSequence],
    episode: &mut u32,
    region_of: impl Fn(&Pose) -> Option<String>,
) -> (u32, Option<DatasetError>) {
    let mut n = 0;
    let mut first_error = None;
    for s in sequences {
        let used = dataset.meta().last().is_some_and(|m| m.episode == *episode);
        if s.recorded.after_break && used {
            *episode += 1;
        }
        let max = dataset.max_range_cm;
        let readings: Vec<f64> = s
            .recorded
            .readings
            .iter()
            .map(|&r| {
                if r.is_finite() {
                    r.clamp(0.0, max)
                } else {
                    max
                }
            })
            .collect();
        let meta = SequenceMeta {
            episode: *episode,
            action: s.recorded.action,
            avoid: s.recorded.avoided,
            start_pose: s.start_pose,
            region: s.start_pose.as_ref().and_then(&region_of),
        };
        match dataset.push(&readings, meta) {
            Ok(()) => n += 1,
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    (n, first_error)
}
