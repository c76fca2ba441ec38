//! The map: the learned artefact (PCA model + states + transition graph + the settings that made
//! it), one versioned JSON file. Loading it gives back a classifier and planner input identical to
//! the one that was saved.

use super::graph::{GraphError, TransitionGraph};
use super::isodata::{self, CheckedIsodataParams, Clustering, IsodataError, IsodataParams};
use super::pca::{ComponentSelection, Normalize, PcaError, PcaModel};
use crate::dataset::{check_layout, ActionDef, Dataset};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The map file's format tag and version.
pub const MAP_FORMAT: &str = "sonarmap-map";
pub const MAP_VERSION: u32 = 1;

/// Everything that decides a learned map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnSettings {
    /// Standardization before PCA. Default `columns`.
    pub normalize: Normalize,
    /// How many components: a cumulative-proportion threshold (default 0.80) or a fixed count.
    pub selection: ComponentSelection,
    /// Divide each score by √λ before clustering. Default off (the paper's plain Euclidean
    /// distance on scores, section 4).
    pub whiten: bool,
    pub isodata: IsodataParams,
    /// Additive smoothing of transition rows (0 = the paper's plain MLE, eq. 3).
    pub smoothing: f64,
    /// A next state is a peak of an (s, a) row when its probability is at least this.
    pub peak_threshold: f64,
    /// Exemplar sequences kept per state (the members nearest its centre).
    pub exemplars: u32,
}

impl Default for LearnSettings {
    fn default() -> Self {
        Self {
            normalize: Normalize::default(),
            selection: ComponentSelection::default(),
            whiten: false,
            isodata: IsodataParams::default(),
            smoothing: 0.0,
            peak_threshold: 0.2,
            exemplars: 8,
        }
    }
}

/// One state: a cluster of score patterns (a local structure seen from one posture).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub id: u32,
    /// Centre in (possibly whitened) score space, length k.
    pub centre: Vec<f64>,
    /// Number of training sequences assigned to it.
    pub members: u32,
    /// RMS distance of its members to the centre.
    pub spread: f64,
    /// Ids (row numbers in the training dataset) of the members nearest the centre.
    pub exemplars: Vec<u32>,
}

/// The layout of the data the map was learned from (a new sequence must match it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapLayout {
    pub bearings_deg: Vec<f64>,
    pub steps: u32,
    pub step_cm: f64,
    pub max_range_cm: f64,
    pub actions: Vec<ActionDef>,
}

/// The learned map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map {
    pub format: String,
    pub version: u32,
    pub settings: LearnSettings,
    pub layout: MapLayout,
    /// Where the training data came from, and how many sequences.
    pub source: String,
    pub sequences: u64,
    pub pca: PcaModel,
    pub states: Vec<State>,
    pub graph: TransitionGraph,
}

/// Errors of learning or loading a map.
#[derive(Debug, Error)]
pub enum MapError {
    #[error("the dataset is empty")]
    EmptyDataset,
    #[error("PCA: {0}")]
    Pca(#[from] PcaError),
    #[error("ISODATA: {0}")]
    Isodata(#[from] IsodataError),
    #[error("transition graph: {0}")]
    Graph(#[from] GraphError),
    #[error("{0}")]
    Json(#[from] crate::json::JsonError),
    #[error("not a map file: expected format {expected:?} version {version}, found {found:?} version {found_version}")]
    Format {
        expected: &'static str,
        version: u32,
        found: String,
        found_version: u32,
    },
    #[error("the map is inconsistent: {0}")]
    Inconsistent(String),
    #[error("sequence has {found} values, the map expects {expected}")]
    WrongLength { expected: u32, found: u32 },
    /// The map and a dataset disagree on the layout ([`Map::check_fits`]).
    #[error("the map does not fit the dataset: the map expects {what} {expected}, the dataset has {found}")]
    LayoutMismatch {
        what: &'static str,
        expected: String,
        found: String,
    },
    #[error("smoothing: expected a finite number >= 0, found {0}")]
    BadSmoothing(f64),
    #[error("peak threshold: expected a number in (0, 1], found {0}")]
    BadPeakThreshold(f64),
}

/// The result of learning: the map plus per-sequence outputs that are not stored in it.
#[derive(Debug, Clone)]
pub struct Learned {
    pub map: Map,
    /// State of every training sequence.
    pub assignments: Vec<u32>,
    /// Scores used for clustering (n × k, whitened when the settings say so).
    pub scores: Vec<f64>,
    pub clustering: Clustering,
}

/// A stage of [`learn`], as reported to the progress callback of [`learn_with_progress`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LearnStage {
    /// Standardization, the correlation matrix (one pass over the data) and its eigenvectors.
    Pca,
    /// Every sequence projected onto the kept components.
    Scores,
    /// The ISODATA iterations.
    Isodata,
    /// The transition counts and each state's exemplars.
    Graph,
}

impl LearnStage {
    /// Its name on screen.
    pub fn name(self) -> &'static str {
        match self {
            LearnStage::Pca => "PCA",
            LearnStage::Scores => "scores",
            LearnStage::Isodata => "ISODATA",
            LearnStage::Graph => "graph",
        }
    }

    /// The fractions of the whole run at which the stage starts and ends, about its share of
    /// the time on a paper-scale run (ISODATA's passes over every score take nearly all of it).
    fn span(self) -> (f64, f64) {
        match self {
            LearnStage::Pca => (0.0, 0.05),
            LearnStage::Scores => (0.05, 0.07),
            LearnStage::Isodata => (0.07, 0.97),
            LearnStage::Graph => (0.97, 1.0),
        }
    }

    /// The fraction of the whole run when this stage is `within` (0..=1) done.
    fn overall(self, within: f64) -> f64 {
        let (start, end) = self.span();
        start + (end - start) * within.clamp(0.0, 1.0)
    }
}

/// Learn a map from a dataset: PCA → scores → ISODATA → transition graph (DESIGN.md data flow).
pub fn learn(dataset: &Dataset, settings: &LearnSettings) -> Result<Learned, MapError> {
    learn_with_progress(dataset, settings, &mut |_, _| {})
}

/// [`learn`], calling `progress(stage, fraction)` as it goes: `fraction` is the share of the whole
/// run done, from 0 at the start of PCA, rising after each ISODATA pass, to exactly 1 when the
/// map is made (not called on an error after the settings are checked). Fractions never decrease.
pub fn learn_with_progress(
    dataset: &Dataset,
    settings: &LearnSettings,
    progress: &mut dyn FnMut(LearnStage, f64),
) -> Result<Learned, MapError> {
    if dataset.is_empty() {
        return Err(MapError::EmptyDataset);
    }
    if !(settings.smoothing.is_finite() && settings.smoothing >= 0.0) {
        return Err(MapError::BadSmoothing(settings.smoothing));
    }
    if !(settings.peak_threshold > 0.0 && settings.peak_threshold <= 1.0) {
        return Err(MapError::BadPeakThreshold(settings.peak_threshold));
    }
    let checked: CheckedIsodataParams = settings.isodata.check()?;
    progress(LearnStage::Pca, 0.0);
    let p = dataset.dims();
    let pca = PcaModel::fit(
        dataset.readings(),
        p,
        settings.normalize,
        settings.selection,
    )?;
    progress(LearnStage::Scores, LearnStage::Scores.overall(0.0));
    let k = pca.kept();
    let mut scores = pca.transform(dataset.readings())?;
    if settings.whiten {
        super::scale_scores(&mut scores, k, &pca.eigenvalues);
    }
    progress(LearnStage::Isodata, LearnStage::Isodata.overall(0.0));
    let clustering = isodata::fit_with_progress(&scores, k, &checked, &mut |f| {
        progress(LearnStage::Isodata, LearnStage::Isodata.overall(f))
    })?;
    progress(LearnStage::Graph, LearnStage::Graph.overall(0.0));
    let assignments = clustering.assignments.clone();
    let (actions, episodes) = dataset.actions_and_episodes();
    let graph = TransitionGraph::from_sequences(
        &assignments,
        &actions,
        &episodes,
        clustering.len() as u32,
        dataset.actions.len() as u32,
    )?;
    let states = make_states(&clustering, &scores, k, settings.exemplars as usize);
    let map = Map {
        format: MAP_FORMAT.into(),
        version: MAP_VERSION,
        settings: settings.clone(),
        layout: MapLayout {
            bearings_deg: dataset.bearings_deg.clone(),
            steps: dataset.steps,
            step_cm: dataset.step_cm,
            max_range_cm: dataset.max_range_cm,
            actions: dataset.actions.clone(),
        },
        source: dataset.source.clone(),
        sequences: dataset.len() as u64,
        pca,
        states,
        graph,
    };
    progress(LearnStage::Graph, 1.0);
    Ok(Learned {
        map,
        assignments,
        scores,
        clustering,
    })
}

fn make_states(c: &Clustering, scores: &[f64], k: usize, exemplars: usize) -> Vec<State> {
    let mut members: Vec<Vec<(f64, u32)>> = vec![Vec::new(); c.len()];
    for (i, &s) in c.assignments.iter().enumerate() {
        let x = &scores[i * k..(i + 1) * k];
        let d2: f64 = x
            .iter()
            .zip(&c.centres[s as usize])
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        members[s as usize].push((d2, i as u32));
    }
    members
        .into_iter()
        .enumerate()
        .map(|(j, mut m)| {
            // nearest first; ties by sequence id, so the order is defined
            crate::order::sort_by(&mut m, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            State {
                id: j as u32,
                centre: c.centres[j].clone(),
                members: c.sizes[j],
                spread: c.spread[j],
                exemplars: m.iter().take(exemplars).map(|x| x.1).collect(),
            }
        })
        .collect()
}

impl Map {
    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parse and check a map file.
    pub fn from_json(text: &str) -> Result<Map, MapError> {
        let map: Map = crate::json::from_text(text)?;
        if map.format != MAP_FORMAT || map.version != MAP_VERSION {
            return Err(MapError::Format {
                expected: MAP_FORMAT,
                version: MAP_VERSION,
                found: map.format,
                found_version: map.version,
            });
        }
        let k = map.pca.kept();
        // A learned map's layout is within the dataset's caps; also keeps `p` from overflowing.
        check_layout(map.layout.bearings_deg.len(), map.layout.steps)
            .map_err(|e| MapError::Inconsistent(format!("layout: {e}")))?;
        let p = map.layout.bearings_deg.len() * map.layout.steps as usize;
        if map.pca.dims as usize != p {
            return Err(MapError::Inconsistent(format!(
                "pca.dims is {}, the layout has {p} values per sequence",
                map.pca.dims
            )));
        }
        let pca = &map.pca;
        for (name, len, expected) in [
            ("pca.mean", pca.mean.len(), p),
            ("pca.std", pca.std.len(), p),
            ("pca.eigenvalues", pca.eigenvalues.len(), p),
            ("pca.proportion", pca.proportion.len(), p),
            ("pca.cumulative", pca.cumulative.len(), p),
        ] {
            if len != expected {
                return Err(MapError::Inconsistent(format!(
                    "{name} has {len} values, expected {expected} (pca.dims)"
                )));
            }
        }
        if let Some((j, c)) = pca
            .components
            .iter()
            .enumerate()
            .find(|(_, c)| c.len() != p)
        {
            return Err(MapError::Inconsistent(format!(
                "pca.components[{j}] has {} values, expected {p} (pca.dims)",
                c.len()
            )));
        }
        if let Some((i, s)) = map
            .states
            .iter()
            .enumerate()
            .find(|(i, s)| s.id as usize != *i)
        {
            return Err(MapError::Inconsistent(format!(
                "states[{i}] has id {}, expected {i} (ids are the states' positions)",
                s.id
            )));
        }
        if let Some(s) = map.states.iter().find(|s| s.centre.len() != k) {
            return Err(MapError::Inconsistent(format!(
                "state {} has a centre of {} values, expected {k}",
                s.id,
                s.centre.len()
            )));
        }
        if map.graph.n_states() as usize != map.states.len() {
            return Err(MapError::Inconsistent(format!(
                "the graph has {} states, the map {}",
                map.graph.n_states(),
                map.states.len()
            )));
        }
        Ok(map)
    }

    /// Checks that `dataset` has this map's layout, so the map can classify its sequences and
    /// read its actions: the same sensor bearings (to 10⁻⁶°), steps per sequence, step length
    /// and maximum range (to 10⁻⁹ cm), and action table (ids and labels). The error names the
    /// first difference.
    pub fn check_fits(&self, dataset: &Dataset) -> Result<(), MapError> {
        let l = &self.layout;
        let mismatch = |what, expected: String, found: String| {
            Err(MapError::LayoutMismatch {
                what,
                expected,
                found,
            })
        };
        let same_bearings = l.bearings_deg.len() == dataset.bearings_deg.len()
            && l.bearings_deg
                .iter()
                .zip(&dataset.bearings_deg)
                .all(|(a, b)| (a - b).abs() <= 1e-6);
        if !same_bearings {
            return mismatch(
                "sensor bearings (degrees)",
                format!("{:?}", l.bearings_deg),
                format!("{:?}", dataset.bearings_deg),
            );
        }
        if l.steps != dataset.steps {
            return mismatch(
                "steps per sequence",
                l.steps.to_string(),
                dataset.steps.to_string(),
            );
        }
        if (l.step_cm - dataset.step_cm).abs() > 1e-9 {
            return mismatch(
                "step length (cm)",
                l.step_cm.to_string(),
                dataset.step_cm.to_string(),
            );
        }
        if (l.max_range_cm - dataset.max_range_cm).abs() > 1e-9 {
            return mismatch(
                "max range (cm)",
                l.max_range_cm.to_string(),
                dataset.max_range_cm.to_string(),
            );
        }
        let labels = |a: &[ActionDef]| {
            a.iter()
                .map(|d| format!("{} {}", d.id, d.label))
                .collect::<Vec<_>>()
        };
        let (ours, theirs) = (labels(&l.actions), labels(&dataset.actions));
        if ours != theirs {
            return mismatch("actions", format!("{ours:?}"), format!("{theirs:?}"));
        }
        Ok(())
    }

    /// Scores of one sequence (k values), whitened when the map was learned that way.
    pub fn scores(&self, readings_cm: &[f64]) -> Result<Vec<f64>, MapError> {
        sequence_scores(&self.pca, self.settings.whiten, readings_cm)
    }

    /// The nearest state of a sequence.
    pub fn classify(&self, readings_cm: &[f64]) -> Result<u32, MapError> {
        let x = self.scores(readings_cm)?;
        Ok(nearest(&self.states, &x))
    }

    /// Squared distance from scores `x` to every state centre.
    pub fn distances2(&self, x: &[f64]) -> Vec<f64> {
        self.states
            .iter()
            .map(|s| s.centre.iter().zip(x).map(|(c, v)| (c - v) * (c - v)).sum())
            .collect()
    }

    /// Summary numbers (the `learn` command's JSON keys).
    pub fn summary(&self) -> MapSummary {
        MapSummary {
            sequences: self.sequences,
            dims: self.pca.dims,
            components: self.pca.kept() as u32,
            cumulative: self.pca.cumulative_kept(),
            states: self.states.len() as u32,
            mean_entropy_bits: self.graph.mean_entropy_bits(),
            normalize: self.settings.normalize.name().to_string(),
        }
    }
}

/// Scores of one sequence (k values) on `pca`, divided by `√λ` when `whiten` (what
/// [`Map::scores`] computes, for a PCA that has no map yet).
pub fn sequence_scores(
    pca: &PcaModel,
    whiten: bool,
    readings_cm: &[f64],
) -> Result<Vec<f64>, MapError> {
    if readings_cm.len() != pca.dims as usize {
        return Err(MapError::WrongLength {
            expected: pca.dims,
            found: readings_cm.len() as u32,
        });
    }
    let k = pca.kept();
    let mut out = vec![0.0; k];
    pca.scores(readings_cm, &mut out)?;
    if whiten {
        super::scale_scores(&mut out, k, &pca.eigenvalues);
    }
    Ok(out)
}

fn nearest(states: &[State], x: &[f64]) -> u32 {
    let mut best = (f64::INFINITY, 0u32);
    for s in states {
        let d: f64 = s.centre.iter().zip(x).map(|(c, v)| (c - v) * (c - v)).sum();
        if d < best.0 {
            best = (d, s.id);
        }
    }
    best.1
}

/// The headline numbers of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapSummary {
    pub sequences: u64,
    pub dims: u32,
    pub components: u32,
    pub cumulative: f64,
    pub states: u32,
    pub mean_entropy_bits: f64,
    pub normalize: String,
}
