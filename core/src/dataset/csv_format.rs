//! The dataset CSV (documented in `docs/formats.md`).
//!
//! ```text
//! # sonarmap-dataset {"version":1,"bearings_deg":[0,30,...],"steps":4,"step_cm":20,"max_range_cm":250,"actions":[...],"source":"..."}
//! episode,action,avoid,x_cm,y_cm,heading_deg,region,t0_s0,t0_s1,...,t3_s11
//! 0,3,0,100,100,0,corridor,84.2,...
//! ```
//! One row per sequence. Numbers are written in Rust's shortest round-trip form, so a read of a
//! written file gives back exactly the same values (lossless round trip). Unknown pose fields are
//! empty.

use super::{check_layout, ActionDef, Dataset, DatasetError, SequenceMeta};
use crate::robot::Pose;
use serde::{Deserialize, Serialize};

const MAGIC: &str = "# sonarmap-dataset ";
const FIXED: [&str; 7] = [
    "episode",
    "action",
    "avoid",
    "x_cm",
    "y_cm",
    "heading_deg",
    "region",
];

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    version: u32,
    bearings_deg: Vec<f64>,
    steps: u32,
    step_cm: f64,
    max_range_cm: f64,
    actions: Vec<ActionDef>,
    #[serde(default)]
    source: String,
}

pub(super) fn write(d: &Dataset) -> String {
    let header = Header {
        version: 1,
        bearings_deg: d.bearings_deg.clone(),
        steps: d.steps,
        step_cm: d.step_cm,
        max_range_cm: d.max_range_cm,
        actions: d.actions.clone(),
        source: d.source.clone(),
    };
    let mut out = String::with_capacity(64 + d.len() * d.dims() * 8);
    out.push_str(MAGIC);
    out.push_str(&serde_json::to_string(&header).unwrap_or_default());
    out.push('\n');
    let mut cols: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    for t in 0..d.steps {
        for s in 0..d.sensors() {
            cols.push(format!("t{t}_s{s}"));
        }
    }
    out.push_str(&cols.join(","));
    out.push('\n');
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut record: Vec<String> = Vec::with_capacity(cols.len());
    for (i, m) in d.meta().iter().enumerate() {
        record.clear();
        record.push(m.episode.to_string());
        record.push(m.action.to_string());
        record.push(if m.avoid { "1" } else { "0" }.to_string());
        match m.start_pose {
            Some(p) => {
                record.push(p.x_cm.to_string());
                record.push(p.y_cm.to_string());
                record.push(p.heading_rad.to_degrees().to_string());
            }
            None => record.extend([String::new(), String::new(), String::new()]),
        }
        record.push(m.region.clone().unwrap_or_default());
        record.extend(d.sequence(i).iter().map(|v| v.to_string()));
        // Writing to a Vec cannot fail.
        let _ = w.write_record(&record);
    }
    let bytes = w.into_inner().unwrap_or_default();
    out.push_str(&String::from_utf8_lossy(&bytes));
    out
}

pub(super) fn read(text: &str) -> Result<Dataset, DatasetError> {
    let first = text.lines().next().unwrap_or("");
    let header = read_header(first)?;
    let mut d = Dataset::new(
        header.bearings_deg,
        header.steps,
        header.step_cm,
        header.max_range_cm,
        header.actions,
        header.source,
    );
    // After the first line's end (`\n` or `\r\n`).
    let body_start = text.find('\n').map_or(text.len(), |i| i + 1);
    let body = text.get(body_start..).unwrap_or("");
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(body.as_bytes());
    let names = column_names(&mut rdr, d.dims())?;
    let mut readings = vec![0.0; d.dims()];
    let mut rec = csv::StringRecord::new();
    loop {
        let read = rdr.read_record(&mut rec);
        let pos = match &read {
            Err(e) => e.position().cloned(),
            Ok(_) => rec.position().cloned(),
        };
        // The body starts on line 2 of the file.
        let line = record_line(body.as_bytes(), pos.as_ref()).saturating_add(1);
        let more = read.map_err(|e| DatasetError::Row {
            line,
            column: String::new(),
            message: e.to_string(),
        })?;
        if !more {
            break;
        }
        let meta = read_row(&rec, line, &names, &mut readings)?;
        d.push(&readings, meta)
            .map_err(|e| push_error(e, line, &names))?;
    }
    Ok(d)
}

/// The line (from 1) of `text` on which the record at `pos` starts, as the `u32` of errors
/// (saturating): the csv reader's own position of the record, which is where it began to read it,
/// moved past the empty lines it skipped before the record's first byte. Lines counted by the
/// reader include those inside quoted fields.
pub(super) fn record_line(text: &[u8], pos: Option<&csv::Position>) -> u32 {
    let Some(pos) = pos else {
        return 0;
    };
    let from = usize::try_from(pos.byte()).unwrap_or(usize::MAX);
    let skipped = text
        .get(from..)
        .unwrap_or_default()
        .iter()
        .take_while(|&&b| b == b'\n' || b == b'\r')
        .filter(|&&b| b == b'\n')
        .count() as u64;
    u32::try_from(pos.line().saturating_add(skipped)).unwrap_or(u32::MAX)
}

/// The header line (line 1): the magic prefix and the JSON layout, checked.
fn read_header(first: &str) -> Result<Header, DatasetError> {
    let json = first
        .strip_prefix(MAGIC)
        .ok_or_else(|| DatasetError::Header {
            line: 1,
            message: format!("expected the line to start with {:?}", MAGIC.trim_end()),
        })?;
    let header: Header = crate::json::from_text(json).map_err(|e| DatasetError::Header {
        line: 1,
        message: format!("bad dataset header: {e}"),
    })?;
    if header.version != 1 {
        return Err(DatasetError::Header {
            line: 1,
            message: format!("expected version 1, found {}", header.version),
        });
    }
    if header.bearings_deg.is_empty() || header.steps == 0 {
        return Err(DatasetError::Header {
            line: 1,
            message: "expected at least one sensor and one step".into(),
        });
    }
    // Before anything is sized from the layout.
    check_layout(header.bearings_deg.len(), header.steps).map_err(|e| DatasetError::Header {
        line: 1,
        message: e.to_string(),
    })?;
    if !(header.max_range_cm.is_finite() && header.max_range_cm > 0.0) {
        return Err(DatasetError::Header {
            line: 1,
            message: "expected a positive max_range_cm".into(),
        });
    }
    Ok(header)
}

/// The column names (line 2): the fixed columns, then `p` readings.
fn column_names(rdr: &mut csv::Reader<&[u8]>, p: usize) -> Result<Vec<String>, DatasetError> {
    let names = rdr.headers().map_err(|e| DatasetError::Header {
        line: 2,
        message: e.to_string(),
    })?;
    let expected_cols = FIXED.len() + p;
    if names.len() != expected_cols || names.iter().zip(FIXED).any(|(a, b)| a != b) {
        return Err(DatasetError::Header {
            line: 2,
            message: format!(
                "expected {} columns starting with {}, found {}",
                expected_cols,
                FIXED.join(","),
                names.len()
            ),
        });
    }
    Ok(names.iter().map(str::to_string).collect())
}

/// One data row (file line `line`): its metadata, and its readings into `readings`.
fn read_row(
    rec: &csv::StringRecord,
    line: u32,
    names: &[String],
    readings: &mut [f64],
) -> Result<SequenceMeta, DatasetError> {
    if rec.len() != names.len() {
        return Err(DatasetError::Row {
            line,
            column: String::new(),
            message: format!("expected {} fields, found {}", names.len(), rec.len()),
        });
    }
    let field = |c: usize| rec.get(c).unwrap_or("");
    let num = |c: usize| -> Result<f64, DatasetError> {
        field(c)
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| DatasetError::Row {
                line,
                column: names[c].clone(),
                message: format!("expected a number, found {:?}", field(c)),
            })
    };
    let int = |c: usize| -> Result<u32, DatasetError> {
        field(c)
            .trim()
            .parse::<u32>()
            .map_err(|_| DatasetError::Row {
                line,
                column: names[c].clone(),
                message: format!("expected a non-negative integer, found {:?}", field(c)),
            })
    };
    let episode = int(0)?;
    let action = int(1)?;
    let avoid = match field(2).trim() {
        "0" => false,
        "1" => true,
        other => {
            return Err(DatasetError::Row {
                line,
                column: "avoid".into(),
                message: format!("expected 0 or 1, found {other:?}"),
            })
        }
    };
    let start_pose = if field(3).is_empty() && field(4).is_empty() && field(5).is_empty() {
        None
    } else {
        Some(Pose::new(num(3)?, num(4)?, num(5)?.to_radians()))
    };
    let region = (!field(6).is_empty()).then(|| field(6).to_string());
    for (j, r) in readings.iter_mut().enumerate() {
        *r = num(FIXED.len() + j)?;
    }
    Ok(SequenceMeta {
        episode,
        action,
        avoid,
        start_pose,
        region,
    })
}

/// A row the dataset refused (line `line`), with the column it is about.
fn push_error(e: DatasetError, line: u32, names: &[String]) -> DatasetError {
    DatasetError::Row {
        line,
        column: match &e {
            DatasetError::BadReading { index, .. } => names[FIXED.len() + *index as usize].clone(),
            DatasetError::UnknownAction { .. } => "action".into(),
            _ => String::new(),
        },
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::turn_action_table;

    fn sample() -> Dataset {
        let mut d = Dataset::new(
            vec![0.0, 120.0, -120.0],
            2,
            20.0,
            250.0,
            turn_action_table(),
            "test, with \"quotes\"",
        );
        d.push(
            &[1.0 / 3.0, 250.0, 0.0, 17.25, 99.999_999_999, 1e-7],
            SequenceMeta {
                episode: 0,
                action: 3,
                avoid: true,
                start_pose: Some(Pose::new(100.5, -3.0, 0.7)),
                region: Some("T-junction, north".into()),
            },
        )
        .expect("valid");
        d.push(
            &[5.0; 6],
            SequenceMeta {
                episode: 1,
                action: 0,
                avoid: false,
                start_pose: None,
                region: None,
            },
        )
        .expect("valid");
        d
    }

    #[test]
    fn round_trip_is_lossless() {
        let d = sample();
        let text = d.to_csv();
        let back = Dataset::from_csv(&text).expect("parses");
        assert_eq!(back, d);
        assert_eq!(back.to_csv(), text);
    }

    #[test]
    fn bad_rows_name_line_and_column() {
        let text = sample().to_csv().replace("17.25", "abc");
        let e = Dataset::from_csv(&text)
            .expect_err("bad number")
            .to_string();
        assert_eq!(
            e,
            "line 3, column \"t1_s0\": expected a number, found \"abc\""
        );
        let text = sample().to_csv().replace("\n1,0,0", "\n1,0,7");
        let e = Dataset::from_csv(&text).expect_err("bad flag").to_string();
        assert!(e.starts_with("line 4, column \"avoid\""), "{e}");
        let e = Dataset::from_csv("hello\n")
            .expect_err("no header")
            .to_string();
        assert!(
            e.starts_with("line 1: expected the line to start with"),
            "{e}"
        );
        let text = sample().to_csv().replace("250,0,17.25", "251,0,17.25");
        let e = Dataset::from_csv(&text)
            .expect_err("out of range")
            .to_string();
        assert!(e.contains("t0_s1") && e.contains("outside [0, 250]"), "{e}");
    }

    #[test]
    fn a_header_with_too_many_values_is_refused_before_any_row() {
        // 1,000 sensors x 20 steps: 20,000 values per sequence, over MAX_DIMS.
        let bearings = vec!["0"; 1000].join(",");
        let text = format!(
            "{MAGIC}{{\"version\":1,\"bearings_deg\":[{bearings}],\"steps\":20,\"step_cm\":20,\
             \"max_range_cm\":250,\"actions\":[{{\"id\":0,\"label\":\"go\"}}]}}\n"
        );
        let e = Dataset::from_csv(&text).expect_err("too wide");
        assert_eq!(
            e,
            DatasetError::Header {
                line: 1,
                message: "1000 sensors x 20 steps make 20000 values per sequence; expected 1 \
                          to 2048"
                    .into()
            }
        );
        // At the cap (1 sensor x 2048 steps, 32 x 64) the header is read; the rows decide.
        for (sensors, steps) in [(1usize, 2048u32), (32, 64)] {
            let d = Dataset::new(
                vec![0.0; sensors],
                steps,
                20.0,
                250.0,
                turn_action_table(),
                "",
            );
            let back = Dataset::from_csv(&d.to_csv()).expect("at the cap");
            assert_eq!(back.dims(), crate::dataset::MAX_DIMS);
        }
    }

    #[test]
    fn errors_name_the_file_line_after_blank_lines_and_quoted_newlines() {
        let good = sample().to_csv();
        let mut lines: Vec<&str> = good.lines().collect();
        // Line 3: a blank line; line 4: the first row, its source region quoted over two lines
        // (lines 4-5); lines 6-7: blank; line 8: the second row, made bad.
        let first = lines[2].replace("\"T-junction, north\"", "\"T-junction,\nnorth\"");
        let second = lines[3].replacen("1,0,0", "1,0,7", 1);
        lines.truncate(2);
        let text = format!("{}\n\n{first}\n\n\n{second}\n", lines.join("\n"));
        let e = Dataset::from_csv(&text).expect_err("bad flag").to_string();
        assert!(e.starts_with("line 8, column \"avoid\""), "{e}\n{text}");
        // A field count error (a csv-level error) names its line too.
        let text = format!("{}\n\n{first}\n\n1,2\n", lines.join("\n"));
        let e = Dataset::from_csv(&text).expect_err("short row").to_string();
        assert!(e.starts_with("line 7"), "{e}");
        // CRLF line ends count once.
        let crlf = format!("{}\n\n{first}\n\n\n{second}\n", lines.join("\n")).replace('\n', "\r\n");
        let e = Dataset::from_csv(&crlf).expect_err("bad flag").to_string();
        assert!(e.starts_with("line 8, column \"avoid\""), "{e}");
    }
}
