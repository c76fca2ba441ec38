//! `sonarmap import`: a raw ring log (one snapshot per row) into a dataset.

use crate::common::{read_text, write_atomic};
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use sonarmap_core::dataset::{import_ring_log, ImportOptions, RangeUnit};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The log: CSV with a header row, one snapshot per row, in time order.
    #[arg(long)]
    pub csv: PathBuf,
    /// Range columns: a list (S1,S2,S3) or a numbered span (S1-S24), in ring order.
    #[arg(long)]
    pub range_columns: String,
    /// Unit of the range columns: m, cm or mm.
    #[arg(long, default_value_t = ImportOptions::default().range_unit.to_string())]
    pub range_unit: String,
    /// Maximum range, in the range unit (larger readings are clamped and counted).
    #[arg(long)]
    pub max_range: f64,
    /// Bearings in our frame (degrees, counter-clockwise): the first sensor's bearing, then the
    /// step between neighbours, e.g. `0,-15` for a clockwise-numbered 24-sensor ring.
    #[arg(long, allow_hyphen_values = true)]
    pub bearings_deg: String,
    /// Column with the action label (a sequence's action is that of its last row).
    #[arg(long)]
    pub action_column: String,
    /// Snapshots per sequence (m).
    #[arg(long, default_value_t = ImportOptions::default().steps)]
    pub steps: u32,
    /// Rows between the starts of consecutive windows (default: steps, i.e. disjoint windows).
    #[arg(long)]
    pub stride: Option<u32>,
    /// Output dataset (CSV).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: ImportArgs) -> Result<String> {
    let unit: RangeUnit = a.range_unit.parse().context("--range-unit")?;
    let parts: Vec<&str> = a.bearings_deg.split(',').map(str::trim).collect();
    let nums: Vec<f64> = parts
        .iter()
        .map(|p| p.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            anyhow::anyhow!(
                "--bearings-deg: expected FIRST,STEP numbers, found {:?}",
                a.bearings_deg
            )
        })?;
    if nums.len() != 2 {
        bail!(
            "--bearings-deg: expected FIRST,STEP (two numbers), found {:?}",
            a.bearings_deg
        );
    }
    let text = read_text(&a.csv)?;
    let opts = ImportOptions {
        range_columns: a.range_columns.clone(),
        range_unit: unit,
        max_range: a.max_range,
        first_bearing_deg: nums[0],
        bearing_step_deg: nums[1],
        action_column: a.action_column.clone(),
        steps: a.steps,
        stride: a.stride,
        ..ImportOptions::default()
    };
    let out = import_ring_log(&text, &opts).with_context(|| a.csv.display().to_string())?;
    for s in &out.skipped {
        eprintln!(
            "sonarmap: warning: {}:{}: skipped: {}",
            a.csv.display(),
            s.line,
            s.reason
        );
    }
    let mut dataset = out.dataset;
    dataset.source = format!("imported from {}", a.csv.display());
    write_atomic(&a.out, dataset.to_csv().as_bytes())?;
    Ok(json!({
        "rows": out.rows,
        "skipped_rows": out.skipped.len(),
        "clamped_readings": out.clamped,
        "sequences": dataset.len(),
        "sensors": dataset.sensors(),
        "steps": dataset.steps,
        "actions": dataset.actions.iter().map(|x| x.label.clone()).collect::<Vec<_>>(),
    })
    .to_string())
}
