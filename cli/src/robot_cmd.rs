//! `sonarmap robot`: a real robot over a serial port, driven by the same host session as the
//! page's robot panel (core's `protocol::host::HostSession`): `hello`, `scan`, and `explore`
//! (the simulator's behaviour on the robot, written as a dataset CSV).
//!
//! The session is pure; this file gives it bytes and a clock: every few milliseconds it reads
//! what the port has, lets the session poll (handshake, deadlines, keepalives, the explore run's
//! next command) and writes what the session wants to send. `STOP` goes out before the port is
//! closed, however the command ends (killed with Ctrl-C, the robot's 1 s watchdog stops it).

use crate::common::write_atomic;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde_json::json;
use sonarmap_core::protocol::host::{
    clean_bearing_deg, wrong_version_text, HelloStatus, HostSession, RobotExploreSettings,
    SessionEvent, ANSWER_TIMEOUT_MS, HELLO_WAIT_MS,
};
use sonarmap_core::protocol::DEFAULT_BAUD;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct RobotArgs {
    /// The robot's serial port (`/dev/ttyACM0`, `/dev/ttyUSB0`, `COM3`, ...).
    #[arg(long)]
    pub port: String,
    /// Baud rate (8N1).
    #[arg(long, default_value_t = DEFAULT_BAUD)]
    pub baud: u32,
    #[command(subcommand)]
    pub action: RobotAction,
}

#[derive(Subcommand, Debug)]
pub enum RobotAction {
    /// Wait for the robot's HELLO (asking with INFO when it does not come) and print it.
    Hello,
    /// One scan: every sonar's reading.
    Scan,
    /// Explore on the robot with the simulator's behaviour and write the dataset (CSV).
    Explore(RobotExploreArgs),
}

#[derive(Args, Debug)]
pub struct RobotExploreArgs {
    /// Number of sequences to record.
    #[arg(long, default_value_t = RobotExploreSettings::default().sequences)]
    pub sequences: u32,
    /// Snapshots per sequence (m).
    #[arg(long, default_value_t = RobotExploreSettings::default().steps)]
    pub steps: u32,
    /// Distance between snapshots, cm.
    #[arg(long, default_value_t = RobotExploreSettings::default().step_cm)]
    pub step_cm: f64,
    /// Seed of the random turns.
    #[arg(long, default_value_t = RobotExploreSettings::default().seed)]
    pub seed: u64,
    /// Output dataset (CSV, see docs/formats.md); written as the sequences arrive.
    #[arg(long)]
    pub out: PathBuf,
}

/// The time between two looks at the port.
const POLL: Duration = Duration::from_millis(5);

/// How long to wait for `HELLO`: the boot wait, the `INFO` answer and a margin.
const HELLO_DEADLINE_MS: f64 = HELLO_WAIT_MS + ANSWER_TIMEOUT_MS + 1000.0;

/// What the robot link reads and writes: a serial port, or anything else that moves bytes
/// (`read` returns 0 when nothing arrived within a short while).
pub trait Transport {
    fn read_some(&mut self, buf: &mut [u8]) -> std::io::Result<usize>;
    fn write_all_bytes(&mut self, bytes: &[u8]) -> std::io::Result<()>;
}

impl Transport for Box<dyn serialport::SerialPort> {
    fn read_some(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn write_all_bytes(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.write_all(bytes)?;
        self.flush()
    }
}

/// A host session over a transport, with the wall clock.
pub struct Link<T: Transport> {
    transport: T,
    pub session: HostSession,
    start: Instant,
}

impl<T: Transport> Link<T> {
    /// The session starts at once (the port is open).
    pub fn new(transport: T) -> Link<T> {
        let mut session = HostSession::new();
        session.scan_after_motion = false;
        session.opened(0.0);
        Link {
            transport,
            session,
            start: Instant::now(),
        }
    }

    pub fn now_ms(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * 1000.0
    }

    /// One round: read what arrived, let the session poll, write what it wants sent. Returns the
    /// session's events.
    pub fn pump(&mut self) -> Result<Vec<SessionEvent>> {
        let mut buf = [0u8; 512];
        let n = self
            .transport
            .read_some(&mut buf)
            .context("reading the robot's port")?;
        let now = self.now_ms();
        if n > 0 {
            self.session.receive(now, &buf[..n]);
        }
        self.session.poll(now);
        self.flush()?;
        Ok(self.session.take_events())
    }

    fn flush(&mut self) -> Result<()> {
        let out = self.session.take_output();
        if !out.is_empty() {
            self.transport
                .write_all_bytes(&out)
                .context("writing to the robot's port")?;
        }
        Ok(())
    }

    /// Pumps until `done` says so (or fails), handling the events every command shares: a robot of
    /// another protocol version and the session's error messages end the command.
    pub fn run_until<R>(
        &mut self,
        what: &str,
        deadline_ms: f64,
        mut done: impl FnMut(&mut HostSession, &SessionEvent) -> Option<Result<R>>,
        mut idle: impl FnMut(&mut HostSession) -> Option<Result<R>>,
    ) -> Result<R> {
        loop {
            for event in self.pump()? {
                if let Some(result) = done(&mut self.session, &event) {
                    return result;
                }
                match event {
                    SessionEvent::WrongVersion { version } => {
                        bail!("{}", wrong_version_text(version, "program"))
                    }
                    SessionEvent::Message { text, error: true } => bail!("{what}: {text}"),
                    SessionEvent::Message { text, error: false } => eprintln!("robot: {text}"),
                    _ => {}
                }
            }
            if let Some(result) = idle(&mut self.session) {
                return result;
            }
            if self.now_ms() > deadline_ms {
                bail!(
                    "{what}: no answer from the robot within {:.0} s",
                    deadline_ms / 1000.0
                );
            }
            std::thread::sleep(POLL);
        }
    }

    /// Waits for the robot's `HELLO`.
    pub fn hello(&mut self) -> Result<()> {
        self.run_until(
            "waiting for HELLO",
            HELLO_DEADLINE_MS,
            |_, _| None,
            |s| s.hello().is_some().then_some(Ok(())),
        )
    }

    /// Sends `STOP` (best effort) and gives the robot a moment to take it.
    pub fn stop(&mut self) {
        let now = self.now_ms();
        self.session.stop(now);
        let _ = self.flush();
    }
}

pub fn run(a: RobotArgs) -> Result<String> {
    let port = serialport::new(&a.port, a.baud)
        .timeout(POLL)
        .open()
        .with_context(|| format!("cannot open the serial port {} at {} baud", a.port, a.baud))?;
    let mut link = Link::new(port);
    let result = command(&mut link, &a.action);
    link.stop();
    result
}

/// Runs one command on a connected link; prints nothing, returns the JSON.
pub fn command<T: Transport>(link: &mut Link<T>, action: &RobotAction) -> Result<String> {
    link.hello()?;
    match action {
        RobotAction::Hello => hello_json(link),
        RobotAction::Scan => scan_json(link),
        RobotAction::Explore(e) => explore(link, e),
    }
}

fn hello_json<T: Transport>(link: &Link<T>) -> Result<String> {
    let hello = link.session.hello().context("no HELLO")?;
    Ok(serde_json::to_string(&HelloStatus::from(hello))?)
}

fn scan_json<T: Transport>(link: &mut Link<T>) -> Result<String> {
    let now = link.now_ms();
    link.session.scan(now)?;
    let deadline = link.now_ms() + 2.0 * ANSWER_TIMEOUT_MS;
    link.run_until(
        "scan",
        deadline,
        |_, _| None,
        |s| (s.scans() > 0).then_some(Ok(())),
    )?;
    let s = &link.session;
    let bearings: Vec<f64> = s
        .hello()
        .map(|h| {
            h.bearings_deg
                .iter()
                .map(|&b| clean_bearing_deg(b))
                .collect()
        })
        .unwrap_or_default();
    Ok(json!({"bearings_deg": bearings, "ranges_cm": s.last_scan()}).to_string())
}

fn explore<T: Transport>(link: &mut Link<T>, a: &RobotExploreArgs) -> Result<String> {
    let settings = RobotExploreSettings {
        sequences: a.sequences,
        steps: a.steps,
        step_cm: a.step_cm,
        seed: a.seed,
    };
    let now = link.now_ms();
    link.session.start_explore(now, settings)?;
    let source = link.session.robot_source()?;
    let mut dataset = link
        .session
        .new_dataset(&source)
        .context("no robot layout")?;
    let mut progress = crate::common::Progress::new("robot explore");
    let target = u64::from(a.sequences);
    let mut ended = None;
    let save = |session: &mut HostSession, dataset: &mut sonarmap_core::dataset::Dataset| {
        let (_, skipped) = session.take_sequences_into(dataset, |_| None)?;
        if let Some(e) = skipped {
            eprintln!("robot explore: {e}");
        }
        write_atomic(&a.out, dataset.to_csv().as_bytes())?;
        anyhow::Ok(())
    };
    // No deadline of its own: the session times out every command it sends.
    let result = link.run_until(
        "explore",
        f64::INFINITY,
        |session, event| match event {
            SessionEvent::Sequence => save(session, &mut dataset)
                .map(|()| progress.update(dataset.len() as u64, target))
                .err()
                .map(Err),
            SessionEvent::ExploreEnded { text, error } => {
                ended = Some((text.clone(), *error));
                Some(Ok(()))
            }
            _ => None,
        },
        |_| None,
    );
    save(&mut link.session, &mut dataset)?;
    result?;
    let (text, error) = ended.unwrap_or_default();
    if error {
        bail!(
            "explore: {text}; the {} sequences recorded are in {}",
            dataset.len(),
            a.out.display()
        );
    }
    let s = dataset.summary();
    Ok(json!({
        "out": a.out.display().to_string(),
        "sequences": s.sequences,
        "avoidances": s.avoidances,
        "source": s.source,
        "commands_timed_out": link.session.counters().commands_timed_out,
        "lines_dropped": link.session.counters().lines_dropped,
        "motions_cut_short": link.session.counters().motions_cut_short,
        "sequences_dropped": link.session.counters().sequences_dropped,
    })
    .to_string())
}

#[cfg(test)]
mod tests;
