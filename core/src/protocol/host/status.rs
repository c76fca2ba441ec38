//! [`SessionStatus`]: everything a robot panel shows about a session, in one serializable value.

use super::{Counters, HostSession};
use crate::protocol::{Done, Hello};
use serde::Serialize;

/// The robot's announcement, as shown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HelloStatus<'a> {
    pub version: u16,
    pub sonars: usize,
    pub bearings_deg: &'a [f64],
    pub max_range_cm: f64,
    pub wheel_base_cm: f64,
    pub name: &'a str,
    pub firmware: &'a str,
}

/// A motion's end, as shown (`end` is the wire code: `C`, `B`, `S` or `W`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoneStatus {
    pub seq: u16,
    pub distance_cm: f64,
    pub angle_deg: f64,
    pub end: String,
}

impl From<&Done> for DoneStatus {
    fn from(d: &Done) -> Self {
        DoneStatus {
            seq: d.seq,
            distance_cm: d.distance_cm,
            angle_deg: d.angle_deg,
            end: d.end.code().to_string(),
        }
    }
}

/// The state of a session ([`HostSession::status`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionStatus<'a> {
    pub hello: Option<HelloStatus<'a>>,
    pub counters: Counters,
    /// The command in flight.
    pub busy: Option<&'static str>,
    pub exploring: bool,
    pub explore_recorded: u32,
    pub explore_target: u32,
    pub sequences_waiting: usize,
    pub scans: u64,
    pub last_done: Option<DoneStatus>,
    /// `[x_cm, y_cm, heading_deg]` from the latest `ODOM`.
    pub odometry: Option<[f64; 3]>,
    /// Whether `odometry` is the world frame (the virtual robot).
    pub odometry_is_world: bool,
    /// Recent `LOG` and `ERR` texts, oldest first.
    pub recent: Vec<&'a str>,
    /// What the latest explore motion the robot cut short did to the run
    /// ([`HostSession::cut_short`]); the counts are `counters.motions_cut_short` and
    /// `counters.sequences_dropped`.
    pub cut_short: Option<&'a str>,
}

impl<'a> From<&'a Hello> for HelloStatus<'a> {
    fn from(h: &'a Hello) -> Self {
        HelloStatus {
            version: h.version,
            sonars: h.bearings_deg.len(),
            bearings_deg: &h.bearings_deg,
            max_range_cm: h.max_range_cm,
            wheel_base_cm: h.wheel_base_cm,
            name: &h.name,
            firmware: &h.firmware,
        }
    }
}

impl HostSession {
    /// Everything a robot panel shows (see [`SessionStatus`]).
    pub fn status(&self) -> SessionStatus<'_> {
        let (explore_recorded, explore_target) = self.explore_progress().unwrap_or((0, 0));
        SessionStatus {
            hello: self.hello().map(HelloStatus::from),
            counters: self.counters(),
            busy: self.busy_with(),
            exploring: self.exploring(),
            explore_recorded,
            explore_target,
            sequences_waiting: self.sequences_waiting(),
            scans: self.scans(),
            last_done: self.last_done().map(DoneStatus::from),
            odometry: self
                .last_odometry()
                .map(|o| [o.x_cm, o.y_cm, o.heading_deg]),
            odometry_is_world: self.odometry_is_world,
            recent: self.recent_lines().collect(),
            cut_short: self.cut_short(),
        }
    }
}
