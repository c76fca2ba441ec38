//! The table of host lines `core/tests/data/host_lines.json` and how a robot's answers to it are
//! read: one script for every robot (the virtual robot here, the firmware in simavr), so both are
//! held to the same expectations. Shared by `protocol.rs` and `firmware.rs`.

use sonarmap_core::protocol::{frame, RobotDecoder, RobotMessage};

const TABLE: &str = include_str!("../data/host_lines.json");

/// One host line and the answer expected to it.
#[derive(Debug, Clone)]
pub struct Case {
    /// The bytes sent, LF included.
    pub line: Vec<u8>,
    /// `"TAG seq"`, `"ERR seq code"` (seq `-` when unreadable) or `"none"`.
    pub answer: String,
    /// The sequence id in field 1, when it reads as a number: a `SONAR` with another seq is a
    /// stream's, not this case's answer.
    pub seq: Option<u32>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    #[allow(dead_code)]
    about: String,
    cases: Vec<RawCase>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    body: Option<String>,
    line: Option<String>,
    answer: String,
    #[allow(dead_code)]
    why: Option<String>,
}

pub fn cases() -> Vec<Case> {
    let table: Table = serde_json::from_str(TABLE).expect("core/tests/data/host_lines.json");
    table
        .cases
        .into_iter()
        .map(|c| {
            let line = match (&c.body, &c.line) {
                (Some(body), None) => frame(body),
                (None, Some(line)) => format!("{line}\n"),
                _ => panic!("host_lines.json: give a body or a line: {c:?}"),
            };
            let text = c.body.clone().or(c.line.clone()).unwrap_or_default();
            let seq = text.split(',').nth(1).and_then(|s| s.parse().ok());
            Case {
                line: line.into_bytes(),
                answer: c.answer,
                seq,
            }
        })
        .collect()
}

/// A message as the table writes answers.
pub fn key(m: &RobotMessage) -> String {
    let seq = m.seq().map_or("-".to_owned(), |s| s.to_string());
    match m {
        RobotMessage::Error(e) => format!("ERR {seq} {}", e.code.code()),
        _ => format!("{} {seq}", m.tag()),
    }
}

/// Milliseconds between two cases: a scan (about 0.2 s on the firmware) is answered well within.
pub const CASE_MS: u64 = 300;

/// `PING` with this seq starts the script; case `k` ends with `STOP,<MARK+2k>` (which ends any
/// motion it started) and `STREAM,<MARK+2k+1>,0` (which ends any stream).
const MARK: u32 = 1000;

/// The script: `(ms, bytes)` in time order.
pub fn script(cases: &[Case]) -> Vec<(u64, Vec<u8>)> {
    let mut out = vec![(100, frame(&format!("PING,{}", MARK - 1)).into_bytes())];
    for (k, case) in cases.iter().enumerate() {
        let t = 200 + CASE_MS * k as u64;
        let m = MARK + 2 * k as u32;
        out.push((t, case.line.clone()));
        out.push((t + 200, frame(&format!("STOP,{m}")).into_bytes()));
        out.push((t + 220, frame(&format!("STREAM,{},0", m + 1)).into_bytes()));
    }
    out
}

/// How long the script runs (ms).
pub fn script_ms(cases: &[Case]) -> u64 {
    400 + CASE_MS * cases.len() as u64
}

/// The first answer to each case in a robot's output to [`script`].
pub fn answers(capture: &[u8], cases: &[Case], who: &str) -> Vec<String> {
    let mut decoder = RobotDecoder::new();
    let messages: Vec<RobotMessage> = decoder
        .push(capture)
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("{who} sent a bad line: {e}")))
        .collect();
    let start = messages
        .iter()
        .position(|m| matches!(m, RobotMessage::Pong { seq, .. } if u32::from(*seq) == MARK - 1))
        .unwrap_or_else(|| panic!("{who}: no answer to the first PING"));
    let mut got: Vec<Option<String>> = vec![None; cases.len()];
    let mut k = 0;
    for m in &messages[start + 1..] {
        if k == cases.len() {
            break;
        }
        let m_seq = m.seq().map(u32::from);
        let mark = MARK + 2 * k as u32;
        match m {
            RobotMessage::Ok { .. } if m_seq == Some(mark + 1) => {
                k += 1;
                continue;
            }
            RobotMessage::Ok { .. } if m_seq == Some(mark) => continue,
            RobotMessage::Odometry(_) => continue,
            RobotMessage::Scan(_) if m_seq != cases[k].seq => continue,
            _ => {}
        }
        got[k].get_or_insert_with(|| key(m));
    }
    assert_eq!(k, cases.len(), "{who}: the script's last marker never came");
    got.into_iter()
        .map(|a| a.unwrap_or_else(|| "none".to_owned()))
        .collect()
}

/// Fails naming every case whose answer differs.
pub fn check(got: &[String], cases: &[Case], who: &str) {
    let wrong: Vec<String> = cases
        .iter()
        .zip(got)
        .filter(|(c, g)| c.answer != **g)
        .map(|(c, g)| {
            format!(
                "{:?}: expected {}, {who} answered {g}",
                String::from_utf8_lossy(&c.line).trim_end(),
                c.answer
            )
        })
        .collect();
    assert!(
        wrong.is_empty(),
        "{} of {} cases:\n{}",
        wrong.len(),
        cases.len(),
        wrong.join("\n")
    );
}
