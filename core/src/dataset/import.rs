//! Import a raw ring log: a CSV with one snapshot per row, in time order (for example the UCI
//! wall-following robot log), into a [`Dataset`] of sequences.
//!
//! Sequences are windows of `steps` consecutive rows starting every `stride` rows (default: the
//! window length, i.e. disjoint windows); a sequence's action is the action column of its last
//! row; consecutive windows are consecutive sequences of one episode. Readings above the maximum
//! range are clamped to it and counted. Rows that do not parse are skipped and reported with their
//! line number, never silently.

use super::csv_format::record_line;
use super::{check_layout, ActionDef, Dataset, DatasetError, SequenceMeta, MAX_STEPS};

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

/// Expand `S1-S24` or `a,b,c` into column names; a span may name at most `header_width`
/// columns (more cannot all be in the header).
fn expand_columns(spec: &str, header_width: usize) -> Result<Vec<String>, DatasetError> {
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
        let count = u64::from(nb - na) + 1;
        if count > header_width as u64 {
            return Err(bad(format!(
                "the span {spec} names {count} columns; expected at most the header's {header_width}"
            )));
        }
        return Ok((na..=nb).map(|n| format!("{pa}{n}")).collect());
    }
    Ok(spec.split(',').map(|s| s.trim().to_string()).collect())
}

/// Turn a ring log into a dataset.
pub fn import_ring_log(text: &str, opts: &ImportOptions) -> Result<ImportOutcome, DatasetError> {
    let stride = checked_options(opts)?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = rdr.headers().map_err(|e| DatasetError::Header {
        line: 1,
        message: e.to_string(),
    })?;
    let names = expand_columns(&opts.range_columns, header.len())?;
    check_layout(names.len(), opts.steps).map_err(|e| DatasetError::Options {
        what: "range columns x steps".into(),
        message: e.to_string(),
    })?;
    let (range_idx, action_idx) = column_indices(header, &names, &opts.action_column)?;
    let scale = opts.range_unit.to_cm();
    let max_range_cm = opts.max_range * scale;
    let bearings = ring_bearings(opts, names.len())?;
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
    let mut rec = csv::StringRecord::new();
    loop {
        let read = rdr.read_record(&mut rec);
        let line = match &read {
            Err(e) => record_line(text.as_bytes(), e.position()),
            Ok(_) => record_line(text.as_bytes(), rec.position()),
        };
        match read {
            Ok(true) => rows += 1,
            Ok(false) => break,
            Err(e) => {
                rows += 1;
                skipped.push(SkippedRow {
                    line,
                    reason: e.to_string(),
                });
                continue;
            }
        }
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

/// Checks the steps, stride, maximum range and bearings of `opts`; returns the stride.
fn checked_options(opts: &ImportOptions) -> Result<u32, DatasetError> {
    let opt_err = |what: &str, message: String| DatasetError::Options {
        what: what.into(),
        message,
    };
    if opts.steps == 0 || opts.steps > MAX_STEPS {
        return Err(opt_err(
            "steps",
            format!("expected 1 to {MAX_STEPS}, found {}", opts.steps),
        ));
    }
    for (what, v) in [
        ("first bearing", opts.first_bearing_deg),
        ("bearing step", opts.bearing_step_deg),
    ] {
        if !v.is_finite() {
            return Err(opt_err(
                what,
                format!("expected a finite number of degrees, found {v}"),
            ));
        }
    }
    let stride = opts.stride.unwrap_or(opts.steps);
    if stride == 0 {
        return Err(opt_err("stride", "expected at least 1".into()));
    }
    // Checked in cm, as the dataset holds it: 1e308 m would be an infinite range in cm.
    let max_range_cm = opts.max_range * opts.range_unit.to_cm();
    if !(max_range_cm.is_finite() && max_range_cm > 0.0) {
        return Err(opt_err(
            "max range",
            format!(
                "expected a positive number (finite in cm), found {} {}",
                short(opts.max_range),
                opts.range_unit
            ),
        ));
    }
    Ok(stride)
}

/// `v` as plain digits, or in exponent form when that would be long (`1e308`, not 309 digits).
fn short(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-6..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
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

/// Bearings of `r` sensors from the first bearing and the step, each in (-180, 180]; refused
/// when one is not a finite number (a finite first bearing and step so large that
/// `first + step × i` overflows).
fn ring_bearings(opts: &ImportOptions, r: usize) -> Result<Vec<f64>, DatasetError> {
    (0..r)
        .map(|i| {
            let b = opts.first_bearing_deg + opts.bearing_step_deg * i as f64;
            if !b.is_finite() {
                return Err(DatasetError::Options {
                    what: "bearings".into(),
                    message: format!(
                        "sensor {i}'s bearing {} + {i} x {} is {b}; expected a finite number of \
                         degrees",
                        short(opts.first_bearing_deg),
                        short(opts.bearing_step_deg)
                    ),
                });
            }
            // keep in (-180, 180]
            let w = (b + 180.0).rem_euclid(360.0) - 180.0;
            Ok(if w == -180.0 { 180.0 } else { w })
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
                range_columns: "S2-S5".into(),
                ..opts()
            },
        )
        .expect_err("missing column");
        assert_eq!(
            e.to_string(),
            "line 1: no column named \"S4\" (range columns)"
        );
        assert_eq!(expand_columns("A,B", 2).expect("list"), vec!["A", "B"]);
    }

    fn refusal(o: ImportOptions) -> String {
        import_ring_log(LOG, &o).expect_err("refused").to_string()
    }

    #[test]
    fn steps_span_and_layout_are_capped_before_allocating() {
        assert_eq!(
            refusal(ImportOptions {
                steps: 4_000_000_000,
                ..opts()
            }),
            "steps: expected 1 to 64, found 4000000000"
        );
        assert_eq!(
            refusal(ImportOptions { steps: 0, ..opts() }),
            "steps: expected 1 to 64, found 0"
        );
        // 64 steps is explore's most, and import takes it (the log is too short for a window).
        let out = import_ring_log(
            LOG,
            &ImportOptions {
                steps: MAX_STEPS,
                ..opts()
            },
        )
        .expect("64 steps");
        assert_eq!((out.dataset.steps, out.dataset.len()), (64, 0));
        assert_eq!(
            refusal(ImportOptions {
                range_columns: "S1-S4294967295".into(),
                ..opts()
            }),
            "range columns: the span S1-S4294967295 names 4294967295 columns; expected at most \
             the header's 4"
        );
        assert_eq!(
            refusal(ImportOptions {
                range_columns: "S0-S4294967295".into(),
                ..opts()
            }),
            "range columns: the span S0-S4294967295 names 4294967296 columns; expected at most \
             the header's 4"
        );
        // A header of 40 range columns at 64 steps: 2560 values per sequence, over MAX_DIMS.
        let names: Vec<String> = (1..=40).map(|i| format!("S{i}")).collect();
        let wide = format!("{},OUTPUT\n{}1,Go\n", names.join(","), "1,".repeat(40));
        let e = import_ring_log(
            &wide,
            &ImportOptions {
                range_columns: "S1-S40".into(),
                steps: 64,
                ..opts()
            },
        )
        .expect_err("too many values");
        assert_eq!(
            e.to_string(),
            "range columns x steps: 40 sensors x 64 steps make 2560 values per sequence; \
             expected 1 to 2048"
        );
    }

    #[test]
    fn non_finite_bearings_are_refused() {
        for (first, step, what) in [
            (f64::NAN, 0.0, "first bearing"),
            (0.0, f64::INFINITY, "bearing step"),
            (f64::NEG_INFINITY, 30.0, "first bearing"),
        ] {
            let e = refusal(ImportOptions {
                first_bearing_deg: first,
                bearing_step_deg: step,
                ..opts()
            });
            assert!(
                e.starts_with(&format!(
                    "{what}: expected a finite number of degrees, found "
                )),
                "{e}"
            );
        }
        assert_eq!(
            refusal(ImportOptions {
                first_bearing_deg: f64::NAN,
                ..opts()
            }),
            "first bearing: expected a finite number of degrees, found NaN"
        );
        // Finite, but sensor 1's bearing overflows: refused rather than written as null.
        assert_eq!(
            refusal(ImportOptions {
                first_bearing_deg: 1e308,
                bearing_step_deg: 1e308,
                ..opts()
            }),
            "bearings: sensor 1's bearing 1e308 + 1 x 1e308 is inf; expected a finite number \
             of degrees"
        );
        // Large but finite bearings are wrapped into (-180, 180].
        let out = import_ring_log(
            LOG,
            &ImportOptions {
                first_bearing_deg: 720.0 + 90.0,
                bearing_step_deg: -360.0 * 3.0 - 90.0,
                ..opts()
            },
        )
        .expect("wrapped");
        assert_eq!(out.dataset.bearings_deg, vec![90.0, 0.0, -90.0]);
    }

    #[test]
    fn a_maximum_range_must_be_finite_and_positive_in_cm() {
        for (max_range, unit, found) in [
            (1e308, RangeUnit::M, "1e308 m"),
            (f64::INFINITY, RangeUnit::Cm, "inf cm"),
            (f64::NAN, RangeUnit::Cm, "NaN cm"),
            (0.0, RangeUnit::Mm, "0 mm"),
            (-5.0, RangeUnit::M, "-5 m"),
            (1e-323, RangeUnit::Mm, "1e-323 mm"),
        ] {
            assert_eq!(
                refusal(ImportOptions {
                    max_range,
                    range_unit: unit,
                    ..opts()
                }),
                format!("max range: expected a positive number (finite in cm), found {found}")
            );
        }
        // 1e300 m is still finite in cm.
        let out = import_ring_log(
            LOG,
            &ImportOptions {
                max_range: 1e300,
                ..opts()
            },
        )
        .expect("finite");
        assert_eq!(out.dataset.max_range_cm, 1e302);
    }

    #[test]
    fn skipped_rows_name_their_file_line_past_blank_lines_and_quoted_breaks() {
        // Line 1 header, 2 a row, 3 blank, 4-5 a row with a quoted label over two lines, 6 blank,
        // 7 a bad row, 8 a good one.
        let log = "S1,S2,S3,OUTPUT\n1,2,3,Go\n\n1,2,3,\"Go\nnow\"\n\noops,2,3,Go\n1,2,3,Go\n";
        let out = import_ring_log(log, &opts()).expect("imports");
        assert_eq!(out.rows, 4);
        assert_eq!(
            out.skipped,
            vec![SkippedRow {
                line: 7,
                reason: "column S1: expected a non-negative number, found \"oops\"".into()
            }]
        );
    }
}
