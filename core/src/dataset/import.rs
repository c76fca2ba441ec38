//! Import a raw ring log: a CSV with one snapshot per row, in time order (for example the UCI
//! wall-following robot log), into a [`Dataset`] of sequences.
//!
//! Sequences are windows of `steps` consecutive rows starting every `stride` rows (default: the
//! window length, i.e. disjoint windows); a sequence's action is the action column of its last
//! row; consecutive windows are consecutive sequences of one episode. Readings above the maximum
//! range are clamped to it and counted. Rows that do not parse are skipped and reported with their
//! line number, never silently.

use super::{ActionDef, Dataset, DatasetError, SequenceMeta};

/// Unit of the range columns in the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeUnit {
    M,
    Cm,
    Mm,
}

impl RangeUnit {
    fn to_cm(self) -> f64 {
        match self {
            RangeUnit::M => 100.0,
            RangeUnit::Cm => 1.0,
            RangeUnit::Mm => 0.1,
        }
    }
}

impl RangeUnit {
    /// The unit's name as written in options: `m`, `cm` or `mm`.
    pub fn as_str(self) -> &'static str {
        match self {
            RangeUnit::M => "m",
            RangeUnit::Cm => "cm",
            RangeUnit::Mm => "mm",
        }
    }
}

impl std::fmt::Display for RangeUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for RangeUnit {
    type Err = DatasetError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "m" => Ok(RangeUnit::M),
            "cm" => Ok(RangeUnit::Cm),
            "mm" => Ok(RangeUnit::Mm),
            other => Err(DatasetError::Options {
                what: "range unit".into(),
                message: format!("expected m, cm or mm, found {other:?}"),
            }),
        }
    }
}

/// How to read a ring log. The defaults are the layout of the UCI wall-following log
/// (`docs/formats.md`): columns `S1-S24` in metres up to 5 m, the first sensor straight ahead and
/// the others clockwise every 15°, the action in column `OUTPUT`, windows of 4 rows.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Range columns, by header name: a list (`S1,S2,S3`) or a numbered span (`S1-S24`).
    pub range_columns: String,
    pub range_unit: RangeUnit,
    /// Maximum range, in `range_unit`.
    pub max_range: f64,
    /// Bearing of the first listed sensor and the step between neighbours, degrees in our frame
    /// (counter-clockwise positive).
    pub first_bearing_deg: f64,
    pub bearing_step_deg: f64,
    /// The column holding the action label.
    pub action_column: String,
    /// Snapshots per sequence (m).
    pub steps: u32,
    /// Rows between the starts of consecutive windows (defaults to `steps`).
    pub stride: Option<u32>,
    /// Distance between snapshots, if known (cm); only recorded.
    pub step_cm: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            range_columns: "S1-S24".into(),
            range_unit: RangeUnit::M,
            max_range: 5.0,
            first_bearing_deg: 0.0,
            bearing_step_deg: -15.0,
            action_column: "OUTPUT".into(),
            steps: 4,
            stride: None,
            step_cm: 0.0,
        }
    }
}

/// A row of the log that could not be used.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedRow {
    pub line: u32,
    pub reason: String,
}

/// The imported dataset and what happened on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOutcome {
    pub dataset: Dataset,
    pub rows: u32,
    pub skipped: Vec<SkippedRow>,
    pub clamped: u64,
}

/// Expand `S1-S24` or `a,b,c` into column names.
fn expand_columns(spec: &str) -> Result<Vec<String>, DatasetError> {
    let bad = |m: String| DatasetError::Options {
        what: "range columns".into(),
        message: m,
    };
    let spec = spec.trim();
    if spec.is_empty() {
        return Err(bad(
            "expected a list like S1,S2 or a span like S1-S24".into()
        ));
    }
    if let Some((a, b)) = spec.split_once('-').filter(|_| !spec.contains(',')) {
        let split = |s: &str| {
            let i = s.find(|c: char| c.is_ascii_digit())?;
            let n: u32 = s[i..].parse().ok()?;
            Some((s[..i].to_string(), n))
        };
        let ((pa, na), (pb, nb)) = match (split(a.trim()), split(b.trim())) {
            (Some(x), Some(y)) => (x, y),
            _ => return Err(bad(format!("expected a span like S1-S24, found {spec:?}"))),
        };
        if pa != pb || nb < na {
            return Err(bad(format!("expected a span like S1-S24, found {spec:?}")));
        }
        return Ok((na..=nb).map(|n| format!("{pa}{n}")).collect());
    }
    Ok(spec.split(',').map(|s| s.trim().to_string()).collect())
}

/// Turn a ring log into a dataset.
pub fn import_ring_log(text: &str, opts: &ImportOptions) -> Result<ImportOutcome, DatasetError> {
    let stride = checked_stride(opts)?;
    let names = expand_columns(&opts.range_columns)?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = rdr.headers().map_err(|e| DatasetError::Header {
        line: 1,
        message: e.to_string(),
    })?;
    let (range_idx, action_idx) = column_indices(header, &names, &opts.action_column)?;
    let scale = opts.range_unit.to_cm();
    let max_range_cm = opts.max_range * scale;
    let bearings = ring_bearings(opts, names.len());
    let ranges = Ranges {
        columns: &range_idx,
        names: &names,
        scale,
        max_range_cm,
    };

    let mut actions: Vec<ActionDef> = Vec::new();
    let mut snapshots: Vec<(Vec<f64>, u32)> = Vec::new();
    let mut skipped = Vec::new();
    let mut clamped = 0u64;
    let mut rows = 0u32;
    for (k, rec) in rdr.records().enumerate() {
        let line = k as u32 + 2;
        rows += 1;
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                skipped.push(SkippedRow {
                    line,
                    reason: e.to_string(),
                });
                continue;
            }
        };
        let label = rec.get(action_idx).unwrap_or("").trim();
        match ranges.snapshot(&rec, &mut clamped) {
            Ok(_) if label.is_empty() => skipped.push(SkippedRow {
                line,
                reason: format!("column {}: empty action", opts.action_column),
            }),
            Ok(snap) => snapshots.push((snap, action_id(&mut actions, label))),
            Err(reason) => skipped.push(SkippedRow { line, reason }),
        }
    }
    if snapshots.is_empty() {
        return Err(DatasetError::Empty);
    }
    let d = Dataset::new(
        bearings,
        opts.steps,
        opts.step_cm,
        max_range_cm,
        actions,
        "imported ring log",
    );
    Ok(ImportOutcome {
        dataset: windows(d, &snapshots, opts.steps as usize, stride as usize)?,
        rows,
        skipped,
        clamped,
    })
}

/// Checks the steps, stride and maximum range of `opts`; returns the stride.
fn checked_stride(opts: &ImportOptions) -> Result<u32, DatasetError> {
    let opt_err = |what: &str, message: String| DatasetError::Options {
        what: what.into(),
        message,
    };
    if opts.steps == 0 {
        return Err(opt_err("steps", "expected at least 1".into()));
    }
    let stride = opts.stride.unwrap_or(opts.steps);
    if stride == 0 {
        return Err(opt_err("stride", "expected at least 1".into()));
    }
    if !(opts.max_range.is_finite() && opts.max_range > 0.0) {
        return Err(opt_err(
            "max range",
            format!("expected a positive number, found {}", opts.max_range),
        ));
    }
    Ok(stride)
}

/// Positions in the header of the range columns `names` and of the action column.
fn column_indices(
    header: &csv::StringRecord,
    names: &[String],
    action_column: &str,
) -> Result<(Vec<usize>, usize), DatasetError> {
    let find = |name: &str| header.iter().position(|h| h.trim() == name);
    let mut range_idx = Vec::with_capacity(names.len());
    for n in names {
        range_idx.push(find(n).ok_or_else(|| DatasetError::Header {
            line: 1,
            message: format!("no column named {n:?} (range columns)"),
        })?);
    }
    let action_idx = find(action_column).ok_or_else(|| DatasetError::Header {
        line: 1,
        message: format!("no column named {action_column:?} (action column)"),
    })?;
    Ok((range_idx, action_idx))
}

/// Bearings of `r` sensors from the first bearing and the step, each in (-180, 180].
fn ring_bearings(opts: &ImportOptions, r: usize) -> Vec<f64> {
    (0..r)
        .map(|i| {
            let b = opts.first_bearing_deg + opts.bearing_step_deg * i as f64;
            // keep in (-180, 180]
            let w = (b + 180.0).rem_euclid(360.0) - 180.0;
            if w == -180.0 {
                180.0
            } else {
                w
            }
        })
        .collect()
}

/// Where a row's ranges are and how to turn them into centimetres.
struct Ranges<'a> {
    columns: &'a [usize],
    names: &'a [String],
    scale: f64,
    max_range_cm: f64,
}

impl Ranges<'_> {
    /// The ranges of one row in cm, clamped to the maximum range (each clamp counted in
    /// `clamped`, up to the first bad value); the reason when a value is not a non-negative number.
    fn snapshot(&self, rec: &csv::StringRecord, clamped: &mut u64) -> Result<Vec<f64>, String> {
        let mut snap = Vec::with_capacity(self.columns.len());
        for (&c, name) in self.columns.iter().zip(self.names) {
            let raw = rec.get(c).unwrap_or("").trim();
            match raw.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => {
                    let cm = v * self.scale;
                    if cm > self.max_range_cm {
                        *clamped += 1;
                        snap.push(self.max_range_cm);
                    } else {
                        snap.push(cm);
                    }
                }
                _ => {
                    return Err(format!(
                        "column {name}: expected a non-negative number, found {raw:?}"
                    ))
                }
            }
        }
        Ok(snap)
    }
}

/// The id of an action label, added to the table when new.
fn action_id(actions: &mut Vec<ActionDef>, label: &str) -> u32 {
    match actions.iter().position(|a| a.label == label) {
        Some(i) => i as u32,
        None => {
            actions.push(ActionDef {
                id: actions.len() as u32,
                label: label.to_string(),
                turn_deg: None,
            });
            actions.len() as u32 - 1
        }
    }
}

/// `d` with windows of `m` snapshots starting every `stride` snapshots, one episode; a window's
/// action is that of its last snapshot.
fn windows(
    mut d: Dataset,
    snapshots: &[(Vec<f64>, u32)],
    m: usize,
    stride: usize,
) -> Result<Dataset, DatasetError> {
    let mut seq = Vec::with_capacity(d.sensors() * m);
    let mut start = 0usize;
    while start + m <= snapshots.len() {
        seq.clear();
        for (snap, _) in &snapshots[start..start + m] {
            seq.extend_from_slice(snap);
        }
        let action = snapshots[start + m - 1].1;
        d.push(
            &seq,
            SequenceMeta {
                episode: 0,
                action,
                avoid: false,
                start_pose: None,
                region: None,
            },
        )?;
        start += stride;
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> ImportOptions {
        ImportOptions {
            range_columns: "S1-S3".into(),
            range_unit: RangeUnit::M,
            max_range: 5.0,
            first_bearing_deg: 0.0,
            bearing_step_deg: -120.0,
            action_column: "OUTPUT".into(),
            steps: 2,
            stride: None,
            step_cm: 0.0,
        }
    }

    const LOG: &str = "S1,S2,S3,OUTPUT\n\
        1.0,2.0,3.0,Go\n\
        1.1,2.1,6.0,Go\n\
        oops,2.2,3.2,Go\n\
        1.3,2.3,3.3,Left\n\
        1.4,2.4,3.4,Go\n\
        1.5,2.5,3.5,Left\n";

    #[test]
    fn windows_actions_clamping_and_skips() {
        let out = import_ring_log(LOG, &opts()).expect("imports");
        let d = &out.dataset;
        assert_eq!(out.rows, 6);
        assert_eq!(out.skipped.len(), 1);
        assert_eq!(out.skipped[0].line, 4);
        assert!(out.skipped[0].reason.contains("S1"), "{:?}", out.skipped);
        assert_eq!(out.clamped, 1);
        assert_eq!(d.len(), 2, "5 good rows -> 2 disjoint windows of 2");
        assert_eq!(d.bearings_deg, vec![0.0, -120.0, 120.0]);
        let want = [100.0, 200.0, 300.0, 110.0, 210.0, 500.0];
        assert!(d
            .sequence(0)
            .iter()
            .zip(want)
            .all(|(a, b)| (a - b).abs() < 1e-9));
        assert_eq!(d.action_label(d.meta()[0].action), "Go");
        assert_eq!(
            d.action_label(d.meta()[1].action),
            "Go",
            "last row of window 2 is 1.4"
        );
        let strided = import_ring_log(
            LOG,
            &ImportOptions {
                stride: Some(1),
                ..opts()
            },
        )
        .expect("imports");
        assert_eq!(strided.dataset.len(), 4);
        assert_eq!(
            strided
                .dataset
                .action_label(strided.dataset.meta()[1].action),
            "Left"
        );
    }

    #[test]
    fn bad_options_are_named() {
        let e = import_ring_log(
            LOG,
            &ImportOptions {
                range_columns: "S1-S9".into(),
                ..opts()
            },
        )
        .expect_err("missing column");
        assert_eq!(
            e.to_string(),
            "line 1: no column named \"S4\" (range columns)"
        );
        assert_eq!(expand_columns("A,B").expect("list"), vec!["A", "B"]);
    }
}
