//! `sonarmap learn`, `sonarmap report` and `sonarmap run`.

use crate::common::{load_dataset, load_world, read_text, write_atomic};
use crate::explore_cmd::{explore, ExploreOpts};
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};
use sonarmap_core::dataset::Dataset;
use sonarmap_core::evaluate::heldout::{majority_action_accuracy, split_tail, Split};
use sonarmap_core::evaluate::purity::region_purities;
use sonarmap_core::learn::isodata::defaults;
use sonarmap_core::learn::{
    learn, learn_with_progress, ComponentSelection, IsodataParams, LearnSettings, LearnStage, Map,
    Normalize,
};
use sonarmap_core::nav::experiment::classify_all;
use sonarmap_core::report::{self, Figures};
use sonarmap_core::world::World;
use std::path::{Path, PathBuf};

/// The learning defaults (clap reads every default below from core).
fn learn_defaults() -> LearnSettings {
    LearnSettings::default()
}

/// PCA, ISODATA and graph settings (defaults documented in core).
#[derive(Args, Debug, Clone)]
pub struct LearnOpts {
    /// Keep the fewest components whose cumulative proportion reaches this (default 0.8, the
    /// paper's).
    #[arg(long, conflicts_with = "components")]
    pub variance: Option<f64>,
    /// Keep exactly this many components instead.
    #[arg(long)]
    pub components: Option<u32>,
    /// Standardization before PCA: `columns` (each of the p variables) or `rows-then-columns`
    /// (each sequence first, then each variable).
    #[arg(long, default_value_t = learn_defaults().normalize.to_string())]
    pub normalize: String,
    /// Divide scores by √λ before clustering (default: plain Euclidean distance on scores, as in
    /// the paper's section 4).
    #[arg(long)]
    pub whiten: bool,
    /// ISODATA: centres drawn from the data to start with (k-means++).
    #[arg(long, default_value_t = defaults::INITIAL_CLUSTERS)]
    pub initial_clusters: u32,
    /// ISODATA K: the desired number of clusters.
    #[arg(long, default_value_t = defaults::DESIRED_CLUSTERS)]
    pub desired_clusters: u32,
    /// ISODATA θ_N: fewest members a cluster may keep.
    #[arg(long, default_value_t = defaults::MIN_MEMBERS)]
    pub min_members: u32,
    /// ISODATA θ_S: split threshold on a cluster's largest per-dimension standard deviation.
    #[arg(long, default_value_t = defaults::MAX_STD)]
    pub max_std: f64,
    /// ISODATA θ_C: lump centres closer than this.
    #[arg(long, default_value_t = defaults::MIN_CENTRE_DISTANCE)]
    pub min_centre_distance: f64,
    /// ISODATA L: most pairs lumped per iteration.
    #[arg(long, default_value_t = defaults::MAX_MERGES)]
    pub max_merges: u32,
    /// ISODATA I: iterations.
    #[arg(long, default_value_t = defaults::MAX_ITERATIONS)]
    pub max_iterations: u32,
    /// ISODATA γ: split offset as a fraction of σ_max.
    #[arg(long, default_value_t = defaults::SPLIT_FRACTION)]
    pub split_fraction: f64,
    /// ISODATA seed of the initial draw.
    #[arg(long, default_value_t = defaults::SEED)]
    pub isodata_seed: u64,
    // --- nav (issue 6): automatic ISODATA parameters ---
    /// ISODATA parameters: `manual` (the flags above and the defaults) or `auto` (K and θ_N
    /// chosen by held-out one-step predictive likelihood of the transitions, see
    /// `sonarmap_core::evaluate::auto`; the other flags still apply).
    #[arg(long, default_value = "manual")]
    pub isodata: String,
    // --- end nav ---
    /// Additive smoothing of transition rows (0 = plain MLE, eq. 3).
    #[arg(long, default_value_t = learn_defaults().smoothing)]
    pub smoothing: f64,
    /// A next state is a peak of an (s, a) row at this probability or more.
    #[arg(long, default_value_t = learn_defaults().peak_threshold)]
    pub peak_threshold: f64,
    /// Show learning's progress on stderr: its stage and the share of the run done.
    #[arg(long)]
    pub progress: bool,
}

/// Learn, with a one-line progress display on stderr when asked (rewritten at each new percent).
fn learn_showing_progress(
    dataset: &Dataset,
    settings: &LearnSettings,
    show: bool,
) -> Result<sonarmap_core::learn::Learned> {
    if !show {
        return learn(dataset, settings).context("learn");
    }
    let mut shown: Option<(LearnStage, u32)> = None;
    let mut print = |stage: LearnStage, fraction: f64| {
        let percent = (fraction * 100.0).floor() as u32;
        if shown != Some((stage, percent)) {
            shown = Some((stage, percent));
            eprint!("\rlearn: {:<8} {percent:>3} %", stage.name());
        }
    };
    let learned = learn_with_progress(dataset, settings, &mut print);
    eprintln!();
    learned.context("learn")
}

impl LearnOpts {
    pub fn settings(&self) -> Result<LearnSettings> {
        let normalize: Normalize = self
            .normalize
            .parse()
            .map_err(|e| anyhow::anyhow!("--normalize: {e}"))?;
        let selection = match (self.variance, self.components) {
            (_, Some(k)) => ComponentSelection::Fixed(k),
            (Some(v), None) => ComponentSelection::Variance(v),
            (None, None) => ComponentSelection::default(),
        };
        let isodata = IsodataParams::default()
            .initial_clusters(self.initial_clusters)
            .desired_clusters(self.desired_clusters)
            .min_members(self.min_members)
            .max_std(self.max_std)
            .min_centre_distance(self.min_centre_distance)
            .max_merges(self.max_merges)
            .max_iterations(self.max_iterations)
            .split_fraction(self.split_fraction)
            .seed(self.isodata_seed);
        Ok(LearnSettings {
            normalize,
            selection,
            whiten: self.whiten,
            isodata,
            smoothing: self.smoothing,
            peak_threshold: self.peak_threshold,
            ..learn_defaults()
        })
    }
}

#[derive(Args, Debug)]
pub struct LearnArgs {
    /// Dataset CSV (from `explore` or `import`).
    #[arg(long)]
    pub data: PathBuf,
    /// Output map (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Learn on the first (1 - F) of the sequences (in file order) and report, on the last F,
    /// how often a state's majority training action predicts the action taken
    /// (`heldout_accuracy`) against always predicting the overall majority action
    /// (`heldout_baseline`).
    #[arg(long)]
    pub holdout_fraction: Option<f64>,
    #[command(flatten)]
    pub learn: LearnOpts,
}

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Dataset CSV the map was learned from.
    #[arg(long)]
    pub data: PathBuf,
    /// The map (JSON).
    #[arg(long)]
    pub map: PathBuf,
    /// The world (for Fig. 7 on the world and region purity).
    #[arg(long)]
    pub world: Option<PathBuf>,
    /// Output folder for the figures and summary.json.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub explore: ExploreOpts,
    #[command(flatten)]
    pub learn: LearnOpts,
    /// Output folder: data.csv, map.json, summary.json and the four figures.
    #[arg(long)]
    pub out: PathBuf,
}

/// The learn keys plus purity when the dataset has region labels.
fn summary(map: &Map, dataset: &Dataset, assignments: &[u32]) -> Value {
    let mut v = serde_json::to_value(map.summary()).unwrap_or(Value::Null);
    let (region, region_heading) = region_purities(dataset, assignments);
    if let (Some(obj), Some(r), Some(rh)) = (v.as_object_mut(), region, region_heading) {
        obj.insert("purity_region".into(), json!(r));
        obj.insert("purity_region_heading".into(), json!(rh));
    }
    v
}

pub fn learn_cmd(a: LearnArgs) -> Result<String> {
    let settings = a.learn.settings()?;
    if let Some(f) = a.holdout_fraction {
        if !(f > 0.0 && f < 1.0) {
            bail!("--holdout-fraction: expected a number in (0, 1), found {f}");
        }
    }
    let full = load_dataset(&a.data)?;
    let (dataset, test) = match a.holdout_fraction {
        Some(f) => {
            let Split { train, test } = split_tail(&full, f);
            (train, Some(test))
        }
        None => (full, None),
    };
    let (learned, auto) = a.learn.learn_with(&dataset, &settings)?;
    write_atomic(&a.out, learned.map.to_json().as_bytes())?;
    let mut s = summary(&learned.map, &dataset, &learned.assignments);
    if let (Some(auto), Some(obj)) = (auto, s.as_object_mut()) {
        obj.insert("isodata_auto".into(), auto);
    }
    if let (Some(test), Some(obj)) = (test, s.as_object_mut()) {
        let acc = majority_action_accuracy(&learned.map, &dataset, &learned.assignments, &test)?;
        obj.insert("heldout_sequences".into(), json!(acc.test));
        obj.insert("heldout_accuracy".into(), json!(acc.accuracy));
        obj.insert("heldout_baseline".into(), json!(acc.baseline));
    }
    Ok(s.to_string())
}

/// Write the four figures and summary.json into `dir`.
fn write_report(dir: &Path, dataset: &Dataset, map: &Map, world: Option<&World>) -> Result<Value> {
    let assignments = classify_all(map, dataset).context("classifying the dataset with the map")?;
    let figures: Figures = report::figures(dataset, map, &assignments, world)?;
    for (name, png) in [
        ("fig5_cumulative.png", &figures.fig5),
        ("fig6_components.png", &figures.fig6),
        ("fig7_states.png", &figures.fig7),
        ("fig8_transitions.png", &figures.fig8),
    ] {
        write_atomic(&dir.join(name), png)?;
    }
    let s = summary(map, dataset, &assignments);
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&s)?.as_bytes(),
    )?;
    Ok(s)
}

pub fn report_cmd(a: ReportArgs) -> Result<String> {
    let dataset = load_dataset(&a.data)?;
    let map = Map::from_json(&read_text(&a.map)?).with_context(|| a.map.display().to_string())?;
    if map.pca.dims as usize != dataset.dims() {
        bail!(
            "{}: the map expects {} values per sequence, the dataset has {}",
            a.map.display(),
            map.pca.dims,
            dataset.dims()
        );
    }
    let world = a.world.as_deref().map(load_world).transpose()?;
    Ok(write_report(&a.out, &dataset, &map, world.as_ref())?.to_string())
}

pub fn run_cmd(a: RunArgs) -> Result<String> {
    let settings = a.learn.settings()?;
    let world = load_world(&a.explore.world)?;
    let (dataset, _stats) = explore(&a.explore)?;
    let (learned, auto) = a.learn.learn_with(&dataset, &settings)?;
    write_atomic(&a.out.join("data.csv"), dataset.to_csv().as_bytes())?;
    write_atomic(&a.out.join("map.json"), learned.map.to_json().as_bytes())?;
    let mut s = write_report(&a.out, &dataset, &learned.map, Some(&world))?;
    if let (Some(auto), Some(obj)) = (auto, s.as_object_mut()) {
        obj.insert("isodata_auto".into(), auto);
    }
    Ok(s.to_string())
}

// --- nav (issue 6): `--isodata auto` ---
impl LearnOpts {
    /// Learn with the settings, choosing ISODATA's parameters first when `--isodata auto`; the
    /// second value is the choice's summary for the JSON output.
    pub fn learn_with(
        &self,
        dataset: &Dataset,
        settings: &LearnSettings,
    ) -> Result<(sonarmap_core::learn::Learned, Option<Value>)> {
        use sonarmap_core::evaluate::auto::{learn_auto, AutoIsodata};
        match self.isodata.as_str() {
            "manual" => Ok((
                learn_showing_progress(dataset, settings, self.progress)?,
                None,
            )),
            "auto" => {
                let (learned, report) =
                    learn_auto(dataset, settings, &AutoIsodata::default()).context("learn")?;
                let winner = report.winner().cloned();
                Ok((
                    learned,
                    Some(json!({
                        "desired_clusters": winner.as_ref().map(|w| w.desired_clusters),
                        "min_members": winner.as_ref().map(|w| w.min_members),
                        "validation_ln": winner.as_ref().and_then(|w| w.validation_ln),
                        "candidates": report.candidates.iter().map(|c| json!([
                            c.desired_clusters, c.min_members, c.states, c.validation_ln,
                            c.validation_marginal_ln
                        ])).collect::<Vec<_>>(),
                        "fit_sequences": report.fit_sequences,
                        "validation_sequences": report.validation_sequences,
                        "blocks_as_episodes": report.blocks_as_episodes,
                    })),
                ))
            }
            other => bail!("--isodata: expected auto or manual, found {other:?}"),
        }
    }
}
// --- end nav ---
