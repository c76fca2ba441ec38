//! The dataset of sonar sequences: what the simulator and a real robot produce and what the
//! learning pipeline consumes.
//!
//! A *sequence* is `steps` (m) snapshots of all r sonars taken 20 cm apart along a line; its
//! readings are stored snapshot-major (`index = step * r + sensor`), so one sequence is a row of
//! `p = r · m` values in cm. Each sequence carries the action executed after it, whether that turn
//! came from collision avoidance, its episode and, for simulated data, the ground-truth start pose
//! and region label.

mod csv_format;
mod import;

pub use import::{import_ring_log, ImportOptions, ImportOutcome, RangeUnit, SkippedRow};

use crate::geom::DVec2;
use crate::robot::Pose;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The most values a sequence may have (`p = sensors × steps`), so that the `p × p` correlation
/// matrix of PCA stays at most 32 MB. Room for real data: the paper has 48 (12 × 4), the UCI log
/// at m = 4 has 96 (24 × 4), and 24 sonars (the wire protocol's most) at 64 steps
/// ([`MAX_STEPS`]) make 1,536. Files and PCA inputs with more are refused.
pub const MAX_DIMS: usize = 2048;

/// The most snapshots a sequence may have (m): what exploration records and import windows
/// take. The paper uses 4.
pub const MAX_STEPS: u32 = 64;

/// Checks a layout of `sensors` × `steps` against [`MAX_DIMS`] (at least one of each).
pub fn check_layout(sensors: usize, steps: u32) -> Result<(), DatasetError> {
    let dims = sensors as u64 * u64::from(steps);
    if dims == 0 || dims > MAX_DIMS as u64 {
        return Err(DatasetError::Layout {
            sensors: sensors as u64,
            steps,
            max: MAX_DIMS as u32,
        });
    }
    Ok(())
}

/// One entry of the action table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionDef {
    pub id: u32,
    pub label: String,
    /// Turn angle in degrees (counter-clockwise positive) for simulated data; `None` for free
    /// labels from imported logs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_deg: Option<f64>,
}

/// Per-sequence facts besides the readings.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceMeta {
    pub episode: u32,
    /// Id (into the action table) of the action executed after this sequence.
    pub action: u32,
    /// Whether that action was chosen by collision avoidance.
    pub avoid: bool,
    /// Ground-truth pose at the first snapshot, when known (simulation).
    pub start_pose: Option<Pose>,
    /// Ground-truth region label at the first snapshot, when known.
    pub region: Option<String>,
}

/// Errors reading or building a dataset. Line numbers are 1-based lines of the file.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DatasetError {
    #[error("line {line}: {message}")]
    Header { line: u32, message: String },
    #[error("line {line}, column {column:?}: {message}")]
    Row {
        line: u32,
        column: String,
        message: String,
    },
    #[error("sequence has {found} readings, expected {expected} (sensors × steps)")]
    WrongLength { expected: u32, found: u32 },
    #[error("action id {id} is not in the action table")]
    UnknownAction { id: u32 },
    #[error("reading {value} at index {index} is outside [0, {max_range_cm}] cm")]
    BadReading {
        index: u32,
        value: f64,
        max_range_cm: f64,
    },
    #[error("{what}: {message}")]
    Options { what: String, message: String },
    #[error("the datasets differ in {what}; cannot append")]
    Incompatible { what: String },
    #[error("the file has no data rows")]
    Empty,
    #[error(
        "{sensors} sensors x {steps} steps make {} values per sequence; expected 1 to {max}",
        *.sensors * u64::from(*.steps)
    )]
    Layout { sensors: u64, steps: u32, max: u32 },
}

/// What [`Dataset::summary`] reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetSummary {
    pub sequences: u32,
    pub sensors: u32,
    pub steps: u32,
    pub dims: u32,
    pub step_cm: f64,
    pub max_range_cm: f64,
    pub bearings_deg: Vec<f64>,
    pub source: String,
    /// Distinct episode ids.
    pub episodes: u32,
    /// Sequences whose turn collision avoidance replaced.
    pub avoidances: u32,
    /// Whether any sequence has a start pose.
    pub has_poses: bool,
}

/// A set of sonar sequences with their layout and action table.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Bearing of each sensor in degrees, robot frame, counter-clockwise from forward.
    pub bearings_deg: Vec<f64>,
    /// Snapshots per sequence (m).
    pub steps: u32,
    /// Distance between snapshots in cm.
    pub step_cm: f64,
    pub max_range_cm: f64,
    pub actions: Vec<ActionDef>,
    /// Free text: where the data came from (e.g. `simulator corridors seed 7`).
    pub source: String,
    readings_cm: Vec<f64>,
    meta: Vec<SequenceMeta>,
}

impl Dataset {
    /// An empty dataset with the given layout.
    pub fn new(
        bearings_deg: Vec<f64>,
        steps: u32,
        step_cm: f64,
        max_range_cm: f64,
        actions: Vec<ActionDef>,
        source: impl Into<String>,
    ) -> Dataset {
        Dataset {
            bearings_deg,
            steps,
            step_cm,
            max_range_cm,
            actions,
            source: source.into(),
            readings_cm: Vec::new(),
            meta: Vec::new(),
        }
    }

    /// Number of sensors (r).
    pub fn sensors(&self) -> usize {
        self.bearings_deg.len()
    }

    /// Values per sequence (p = r · m).
    pub fn dims(&self) -> usize {
        self.sensors() * self.steps as usize
    }

    /// Number of sequences.
    pub fn len(&self) -> usize {
        self.meta.len()
    }

    pub fn is_empty(&self) -> bool {
        self.meta.is_empty()
    }

    /// All readings, n × p row-major (cm).
    pub fn readings(&self) -> &[f64] {
        &self.readings_cm
    }

    /// The readings of sequence `i` (p values, snapshot-major).
    pub fn sequence(&self, i: usize) -> &[f64] {
        let p = self.dims();
        &self.readings_cm[i * p..(i + 1) * p]
    }

    /// Where the sequences `ids` started, as `(position, heading_rad)` (ids without a start pose
    /// or outside the dataset are left out).
    pub fn start_rays(&self, ids: &[u32]) -> Vec<(DVec2, f64)> {
        ids.iter()
            .filter_map(|&i| self.meta.get(i as usize)?.start_pose)
            .map(|p| (p.position(), p.heading_rad))
            .collect()
    }

    /// The length of a sequence's straight path, first to last snapshot (cm).
    pub fn sequence_length_cm(&self) -> f64 {
        f64::from(self.steps.saturating_sub(1)) * self.step_cm
    }

    /// The layout and counts a dataset panel shows.
    pub fn summary(&self) -> DatasetSummary {
        let mut episodes: Vec<u32> = self.meta.iter().map(|m| m.episode).collect();
        crate::order::sort(&mut episodes);
        episodes.dedup();
        DatasetSummary {
            sequences: self.len() as u32,
            sensors: self.sensors() as u32,
            steps: self.steps,
            dims: self.dims() as u32,
            step_cm: self.step_cm,
            max_range_cm: self.max_range_cm,
            bearings_deg: self.bearings_deg.clone(),
            source: self.source.clone(),
            episodes: episodes.len() as u32,
            avoidances: self.meta.iter().filter(|m| m.avoid).count() as u32,
            has_poses: self.meta.iter().any(|m| m.start_pose.is_some()),
        }
    }

    /// Per-sequence metadata.
    pub fn meta(&self) -> &[SequenceMeta] {
        &self.meta
    }

    /// Label of an action id (or `"?"` when the id is not in the table).
    pub fn action_label(&self, id: u32) -> &str {
        self.actions
            .iter()
            .find(|a| a.id == id)
            .map(|a| a.label.as_str())
            .unwrap_or("?")
    }

    /// Position of an action id in the action table.
    pub fn action_index(&self, id: u32) -> Option<usize> {
        self.actions.iter().position(|a| a.id == id)
    }

    /// Append one sequence after checking its length, values and action.
    pub fn push(&mut self, readings_cm: &[f64], meta: SequenceMeta) -> Result<(), DatasetError> {
        if readings_cm.len() != self.dims() {
            return Err(DatasetError::WrongLength {
                expected: self.dims() as u32,
                found: readings_cm.len() as u32,
            });
        }
        if let Some((i, &v)) = readings_cm
            .iter()
            .enumerate()
            .find(|(_, &v)| !(v.is_finite() && (0.0..=self.max_range_cm).contains(&v)))
        {
            return Err(DatasetError::BadReading {
                index: i as u32,
                value: v,
                max_range_cm: self.max_range_cm,
            });
        }
        if self.action_index(meta.action).is_none() {
            return Err(DatasetError::UnknownAction { id: meta.action });
        }
        self.readings_cm.extend_from_slice(readings_cm);
        self.meta.push(meta);
        Ok(())
    }

    /// Append every sequence of `other` (same layout and action table), keeping `self` unchanged
    /// on error.
    pub fn append(&mut self, other: &Dataset) -> Result<(), DatasetError> {
        let checks = [
            (self.bearings_deg == other.bearings_deg, "sensor bearings"),
            (self.steps == other.steps, "steps per sequence"),
            (self.max_range_cm == other.max_range_cm, "max range"),
            (self.actions == other.actions, "action table"),
        ];
        if let Some((_, what)) = checks.iter().find(|(ok, _)| !ok) {
            return Err(DatasetError::Incompatible {
                what: (*what).to_string(),
            });
        }
        self.readings_cm.extend_from_slice(&other.readings_cm);
        self.meta.extend(other.meta.iter().cloned());
        Ok(())
    }

    /// Per-sequence columns for the transition graph: (actions, episodes).
    pub fn actions_and_episodes(&self) -> (Vec<u32>, Vec<u32>) {
        (
            self.meta.iter().map(|m| m.action).collect(),
            self.meta.iter().map(|m| m.episode).collect(),
        )
    }

    /// Serialize to the CSV format of `docs/formats.md`.
    pub fn to_csv(&self) -> String {
        csv_format::write(self)
    }

    /// Parse the CSV format of `docs/formats.md`.
    pub fn from_csv(text: &str) -> Result<Dataset, DatasetError> {
        csv_format::read(text)
    }

    /// A copy holding only the sequences whose index satisfies `keep` (for held-out splits).
    pub fn filter(&self, mut keep: impl FnMut(usize, &SequenceMeta) -> bool) -> Dataset {
        let mut out = Dataset::new(
            self.bearings_deg.clone(),
            self.steps,
            self.step_cm,
            self.max_range_cm,
            self.actions.clone(),
            self.source.clone(),
        );
        for (i, m) in self.meta.iter().enumerate() {
            if keep(i, m) {
                out.readings_cm.extend_from_slice(self.sequence(i));
                out.meta.push(m.clone());
            }
        }
        out
    }

    /// A copy with every sequence's episode id replaced by `episode(index, meta)` (for splits
    /// that need other episode boundaries, e.g. contiguous blocks of one long episode).
    pub fn relabel_episodes(
        &self,
        mut episode: impl FnMut(usize, &SequenceMeta) -> u32,
    ) -> Dataset {
        let mut out = self.clone();
        for (i, m) in out.meta.iter_mut().enumerate() {
            m.episode = episode(i, m);
        }
        out
    }
}

/// The simulator's action table: every multiple of 30° in (-180, 180], id = index.
/// Random turns use 0, ±30, ±60, ±90 (the paper's 7 actions); chained avoidance turns can add the
/// others.
pub fn turn_action_table() -> Vec<ActionDef> {
    let degs = [0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180];
    degs.iter()
        .enumerate()
        .map(|(i, &d)| ActionDef {
            id: i as u32,
            label: format!("{d:+}°").replace("+0°", "0°"),
            turn_deg: Some(d as f64),
        })
        .collect()
}

/// The action id of a turn (degrees, any multiple of 30) in [`turn_action_table`].
pub fn turn_action_id(turn_deg: i32) -> u32 {
    let d = ((turn_deg % 360) + 540) % 360 - 180; // (-180, 180]
    let d = if d == -180 { 180 } else { d };
    match d {
        0 => 0,
        180 => 11,
        d if d > 0 => ((d / 30) * 2 - 1) as u32,
        d => ((-d / 30) * 2) as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_ids_match_the_table() {
        let table = turn_action_table();
        for a in &table {
            let d = a.turn_deg.map(|d| d as i32).unwrap_or(999);
            assert_eq!(turn_action_id(d), a.id, "{a:?}");
        }
        assert_eq!(turn_action_id(-180), 11);
        assert_eq!(turn_action_id(270), turn_action_id(-90));
        assert_eq!(table[1].label, "+30°");
        assert_eq!(table[0].label, "0°");
    }

    #[test]
    fn push_checks_length_range_and_action() {
        let mut d = Dataset::new(vec![0.0, 180.0], 2, 20.0, 250.0, turn_action_table(), "t");
        let meta = SequenceMeta {
            episode: 0,
            action: 0,
            avoid: false,
            start_pose: None,
            region: None,
        };
        assert!(d.push(&[1.0, 2.0, 3.0], meta.clone()).is_err());
        assert!(matches!(
            d.push(&[1.0, 2.0, 300.0, 4.0], meta.clone()),
            Err(DatasetError::BadReading { index: 2, .. })
        ));
        let bad_action = SequenceMeta {
            action: 99,
            ..meta.clone()
        };
        assert!(d.push(&[1.0, 2.0, 3.0, 4.0], bad_action).is_err());
        d.push(&[1.0, 2.0, 3.0, 4.0], meta).expect("valid");
        assert_eq!(d.len(), 1);
        assert_eq!(d.sequence(0), &[1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn summary_and_start_rays() {
        let mut d = Dataset::new(vec![0.0, 180.0], 3, 20.0, 250.0, turn_action_table(), "t");
        let meta = |episode, avoid, pose: Option<Pose>| SequenceMeta {
            episode,
            action: 1,
            avoid,
            start_pose: pose,
            region: None,
        };
        let r = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        d.push(&r, meta(0, false, Some(Pose::new(10.0, 20.0, 0.5))))
            .expect("valid");
        d.push(&r, meta(0, true, None)).expect("valid");
        d.push(&r, meta(3, false, None)).expect("valid");
        let s = d.summary();
        assert_eq!((s.sequences, s.sensors, s.steps, s.dims), (3, 2, 3, 6));
        assert_eq!((s.episodes, s.avoidances, s.has_poses), (2, 1, true));
        assert_eq!(d.sequence_length_cm(), 40.0);
        assert_eq!(
            d.start_rays(&[2, 0, 9]),
            vec![(DVec2::new(10.0, 20.0), 0.5)]
        );
    }

    #[test]
    fn relabel_episodes_changes_only_the_episode_ids() {
        let mut d = Dataset::new(vec![0.0], 1, 20.0, 250.0, turn_action_table(), "t");
        for (i, episode) in [4u32, 4, 9].into_iter().enumerate() {
            let meta = SequenceMeta {
                episode,
                action: i as u32,
                avoid: i == 1,
                start_pose: None,
                region: None,
            };
            d.push(&[10.0 * i as f64], meta).expect("valid");
        }
        let r = d.relabel_episodes(|i, m| m.episode * 10 + i as u32);
        let episodes: Vec<u32> = r.meta().iter().map(|m| m.episode).collect();
        assert_eq!(episodes, vec![40, 41, 92]);
        assert_eq!(r.readings(), &[0.0, 10.0, 20.0]);
        assert_eq!(r.actions_and_episodes().0, vec![0, 1, 2]);
        assert!(r.meta()[1].avoid && !r.meta()[2].avoid);
    }
}
