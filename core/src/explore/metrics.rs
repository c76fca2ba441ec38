//! How well an exploration explored: the share of random turns collision avoidance overrode, the
//! executed turns (reversals, turns outside the paper's seven), and coverage.
//!
//! ## Coverage
//! The floor is cut into square cells ([`COVERAGE_CELL_CM`], 50 cm); a cell is *visited* when it
//! holds the start of at least one complete (recorded) sequence. The *reference cells* of a world
//! are those a long random-start exploration reaches often ([`ReferenceSpec`]: 200 episodes of
//! 100 sequences, each put down at a random free pose, seed 7, cells with at least 5 starts);
//! coverage is the share of reference cells visited. Cells are measured from each sequence's true
//! start pose, so coverage exists for simulated data only.

use super::{explore, ExploreError, ExploreParams, RobotConfig};
use crate::dataset::Dataset;
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Side of a coverage cell, cm.
pub const COVERAGE_CELL_CM: f64 = 50.0;

/// The paper's seven actions: no turn, ±30, ±60, ±90 degrees.
pub const PAPER_TURNS_DEG: [i32; 7] = [0, 30, -30, 60, -60, 90, -90];

/// Executed turns at least this large (in magnitude) count as reversals, degrees.
pub const REVERSAL_DEG: f64 = 150.0;

/// The counters of a dataset's turns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TurnStats {
    /// Sequences counted.
    pub sequences: u64,
    /// Share of sequences whose turn collision avoidance chose (the wanted turn overridden).
    pub override_share: f64,
    /// Share of executed turns with |turn| >= 150°.
    pub reversal_share: f64,
    /// Share of executed turns outside the paper's seven (0, ±30, ±60, ±90).
    pub outside_paper_share: f64,
    /// Sequences per executed action, by action label (every label of the action table, in
    /// table order, zeros included).
    pub action_counts: BTreeMap<String, u64>,
}

impl TurnStats {
    /// Count a dataset's turns. Actions without a turn angle (imported free labels) count in
    /// `action_counts` only.
    pub fn of(dataset: &Dataset) -> TurnStats {
        let mut counts: BTreeMap<String, u64> = dataset
            .actions
            .iter()
            .map(|a| (a.label.clone(), 0))
            .collect();
        let (mut overrides, mut reversals, mut outside) = (0u64, 0u64, 0u64);
        for m in dataset.meta() {
            *counts
                .entry(dataset.action_label(m.action).to_string())
                .or_insert(0) += 1;
            overrides += u64::from(m.avoid);
            let turn = dataset
                .actions
                .iter()
                .find(|a| a.id == m.action)
                .and_then(|a| a.turn_deg);
            if let Some(t) = turn {
                reversals += u64::from(t.abs() >= REVERSAL_DEG);
                outside += u64::from(!PAPER_TURNS_DEG.iter().any(|&p| f64::from(p) == t));
            }
        }
        let n = dataset.len() as u64;
        let share = |c: u64| if n == 0 { 0.0 } else { c as f64 / n as f64 };
        TurnStats {
            sequences: n,
            override_share: share(overrides),
            reversal_share: share(reversals),
            outside_paper_share: share(outside),
            action_counts: counts,
        }
    }
}

/// A cell of the coverage grid: `(floor(x / 50 cm), floor(y / 50 cm))`.
pub type Cell = (i64, i64);

/// The cell holding a point.
pub fn cell_of(x_cm: f64, y_cm: f64) -> Cell {
    (
        libm::floor(x_cm / COVERAGE_CELL_CM) as i64,
        libm::floor(y_cm / COVERAGE_CELL_CM) as i64,
    )
}

/// Sequence starts per cell (sequences without a start pose are skipped).
pub fn starts_per_cell(dataset: &Dataset) -> BTreeMap<Cell, u32> {
    let mut cells = BTreeMap::new();
    for pose in dataset.meta().iter().filter_map(|m| m.start_pose) {
        *cells.entry(cell_of(pose.x_cm, pose.y_cm)).or_insert(0) += 1;
    }
    cells
}

/// How the reference cells of a world are found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSpec {
    /// Sequences of the reference run. Default 20,000.
    pub sequences: u32,
    /// Its episodes (every one after the first at a random free pose). Default 200.
    pub episodes: u32,
    /// Its seed. Default 7.
    pub seed: u64,
    /// Fewest sequence starts that make a cell a reference cell. Default 5.
    pub min_starts: u32,
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        Self {
            sequences: 20_000,
            episodes: 200,
            seed: 7,
            min_starts: 5,
        }
    }
}

/// The reference cells of `world`: explored with `params` (its sequences, episodes and seed
/// replaced by `spec`'s) and the robot `config`.
pub fn reference_cells(
    world: &World,
    config: &RobotConfig,
    params: &ExploreParams,
    spec: &ReferenceSpec,
) -> Result<BTreeSet<Cell>, ExploreError> {
    let params = ExploreParams {
        sequences: spec.sequences,
        episodes: spec.episodes,
        ..params.clone()
    };
    let (data, _) = explore(world, config.clone(), params, spec.seed)?;
    Ok(starts_per_cell(&data)
        .into_iter()
        .filter(|&(_, n)| n >= spec.min_starts)
        .map(|(c, _)| c)
        .collect())
}

/// Coverage of a dataset against reference cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Reference cells.
    pub reference_cells: u64,
    /// Reference cells holding at least one sequence start.
    pub covered_cells: u64,
    /// `covered_cells / reference_cells` (0 when there are none).
    pub share: f64,
    /// Cells visited by the dataset that are not reference cells.
    pub cells_outside_reference: u64,
}

impl Coverage {
    pub fn of(dataset: &Dataset, reference: &BTreeSet<Cell>) -> Coverage {
        let visited = starts_per_cell(dataset);
        let covered = reference.iter().filter(|c| visited.contains_key(c)).count() as u64;
        let outside = visited.keys().filter(|c| !reference.contains(c)).count() as u64;
        let n = reference.len() as u64;
        Coverage {
            reference_cells: n,
            covered_cells: covered,
            share: if n == 0 {
                0.0
            } else {
                covered as f64 / n as f64
            },
            cells_outside_reference: outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{turn_action_id, turn_action_table, SequenceMeta};
    use crate::robot::Pose;

    fn dataset(rows: &[(i32, bool, f64, f64)]) -> Dataset {
        let mut d = Dataset::new(vec![0.0], 1, 20.0, 250.0, turn_action_table(), "t");
        for &(turn, avoid, x, y) in rows {
            let meta = SequenceMeta {
                episode: 0,
                action: turn_action_id(turn),
                avoid,
                start_pose: Some(Pose::new(x, y, 0.0)),
                region: None,
            };
            d.push(&[100.0], meta).expect("row");
        }
        d
    }

    #[test]
    fn turn_stats_count_overrides_reversals_and_turns_outside_the_seven() {
        let d = dataset(&[
            (0, false, 10.0, 10.0),
            (180, true, 10.0, 10.0),
            (-150, true, 60.0, 10.0),
            (120, false, 60.0, 10.0),
            (90, false, 60.0, 10.0),
        ]);
        let s = TurnStats::of(&d);
        assert_eq!(s.sequences, 5);
        assert!((s.override_share - 0.4).abs() < 1e-12);
        assert!((s.reversal_share - 0.4).abs() < 1e-12);
        assert!((s.outside_paper_share - 0.6).abs() < 1e-12);
        assert_eq!(s.action_counts["+180°"], 1);
        assert_eq!(s.action_counts["+90°"], 1);
        assert_eq!(s.action_counts["-30°"], 0);
        assert_eq!(s.action_counts.len(), 12);
    }

    #[test]
    fn coverage_is_the_share_of_reference_cells_holding_a_start() {
        let d = dataset(&[
            (0, false, 10.0, 10.0),
            (0, false, 60.0, 10.0),
            (0, false, -1.0, 0.0),
        ]);
        let cells = starts_per_cell(&d);
        assert_eq!(cells.get(&(0, 0)), Some(&1));
        assert_eq!(cells.get(&(1, 0)), Some(&1));
        assert_eq!(cells.get(&(-1, 0)), Some(&1));
        let reference: BTreeSet<Cell> = [(0, 0), (1, 0), (2, 0), (3, 0)].into_iter().collect();
        let c = Coverage::of(&d, &reference);
        assert_eq!((c.reference_cells, c.covered_cells), (4, 2));
        assert!((c.share - 0.5).abs() < 1e-12);
        assert_eq!(c.cells_outside_reference, 1);
    }
}
