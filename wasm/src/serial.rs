//! The page's robot link (`RobotLink` in JS): one [`HostSession`] over the Web Serial transport
//! (web-sys `Serial`, `SerialPort` and its streams) or over the in-page virtual robot, a timer,
//! and events for the robot panel.
//!
//! - Web Serial: [`request_serial_port`] on a click (`navigator.serial.requestPort`),
//!   [`granted_serial_ports`] on reload (`getPorts`), [`RobotLinkHandle::connect_serial`] opens at
//!   a baud rate (default [`DEFAULT_BAUD`]) and runs a read loop into the session's decoder and a
//!   write queue (one write in flight, the rest coalesced). A read error or a `disconnect` event
//!   (cable pulled) ends the connection: the session ends its explore run and keeps what was
//!   recorded. Recoverable line errors (framing, parity, break, buffer overrun) only re-open the
//!   reader. [`serial_supported`] tells a browser without Web Serial.
//! - Virtual: [`RobotLinkHandle::connect_virtual`] puts core's `VirtualRobot<SimBody>` on the
//!   current world behind the same session, exchanged every timer tick, so moves take simulated
//!   time.
//! - Every [`TICK_MS`] the session polls (keepalive, deadlines, the explore run's next command).
//!   `STOP` goes out on disconnect and from [`RobotLinkHandle::stop_now`] (the page calls it on
//!   `pagehide`).
//!
//! Events reach JS through the callback given to the constructor, as plain objects
//! `{type, ...}` (see [`LinkEvent`]); they are sent only after every borrow of the link is
//! released, so a handler may call back into the link.

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::DatasetHandle;
use crate::view::image_data;
use crate::virtual_port::options_from_js;
use crate::world::{from_plain, to_plain, WorldHandle};
use js_sys::futures::{future_to_promise, spawn_local};
use js_sys::{Function, Promise, Uint8Array};
use serde::Serialize;
use sonarmap_core::protocol::host::{
    catch_up, clean_bearing_deg, clock_ms, wrong_version_text, DoneStatus, HostError, HostSession,
    RobotExploreSettings, SessionEvent, SessionStatus,
};
use sonarmap_core::protocol::{SimBody, VirtualRobot, DEFAULT_BAUD};
use sonarmap_core::render::Pixmap;
use sonarmap_core::world::World;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{
    EventTarget, ImageData, ReadableStreamDefaultReader, SerialPort, WritableStreamDefaultWriter,
};

use io::{close_link, dispatch, flush, listen_for_disconnect, read_loop, start_timer, tick};
pub use port::{
    default_baud, granted_serial_ports, request_serial_port, serial_port_label, serial_supported,
};
use port::{navigator_serial, no_serial, open_port};

/// The link's timer period.
pub const TICK_MS: i32 = 20;

/// Longest stretch of simulated time the virtual robot catches up in one timer tick.
const VIRTUAL_CATCH_UP_MS: f64 = 5000.0;

/// How long a last `STOP` may take to write before the port is closed anyway.
const LAST_WRITE_MS: i32 = 500;

/// Read errors after which the port stays usable (Web Serial spec): the read loop takes a new
/// reader and goes on.
const RECOVERABLE_READ_ERRORS: [&str; 4] = [
    "BufferOverrunError",
    "FramingError",
    "ParityError",
    "BreakError",
];

fn now_ms() -> f64 {
    js_sys::Date::now()
}

/// What the panel hears from the link (`{type: "hello" | ..., ...}` in JS).
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum LinkEvent {
    /// The port is open; waiting for `HELLO`.
    Opened,
    Hello,
    Scan,
    Done(DoneStatus),
    /// New recorded sequences: take them with `takeSequencesInto`.
    Sequence,
    ExploreEnded {
        text: String,
        error: bool,
    },
    Message {
        text: String,
        error: bool,
    },
    /// The port went away (cable pulled, read error): the link is closed.
    Lost {
        text: String,
    },
    /// The link closed on request.
    Closed,
}

#[derive(Debug)]
struct SerialIo {
    port: SerialPort,
    reader: ReadableStreamDefaultReader,
    writer: WritableStreamDefaultWriter,
    queue: Vec<u8>,
    writing: bool,
}

#[derive(Debug)]
enum Transport {
    Idle,
    Virtual(Box<VirtualRobot<SimBody>>),
    Serial(SerialIo),
}

type Listener = Closure<dyn FnMut(web_sys::Event)>;

struct Link {
    session: HostSession,
    transport: Transport,
    /// Bumped whenever a transport starts or ends, so callbacks of an old one do nothing.
    generation: u32,
    on_event: Function,
    events: Vec<LinkEvent>,
    timer: Option<(i32, Closure<dyn FnMut()>)>,
    listeners: Vec<(EventTarget, Listener)>,
    /// Closures that may still be running when they are retired; dropped on the next connect.
    retired: Vec<Box<dyn std::any::Any>>,
    /// The virtual robot's world (region labels of its sequences).
    world: Option<World>,
    world_name: String,
    virtual_seed: u64,
    ring: Option<Pixmap>,
    /// The session asked to close the port (a robot of another protocol version).
    close_requested: bool,
    /// Simulated time the virtual robot has reached.
    virtual_ms: f64,
}

impl Link {
    fn connected(&self) -> bool {
        !matches!(self.transport, Transport::Idle)
    }

    /// Moves session events into link events.
    fn collect(&mut self) {
        for e in self.session.take_events() {
            self.events.push(match e {
                SessionEvent::Hello => LinkEvent::Hello,
                SessionEvent::Scan => LinkEvent::Scan,
                SessionEvent::Done(d) => LinkEvent::Done(DoneStatus::from(&d)),
                SessionEvent::WrongVersion { version } => {
                    self.close_requested = true;
                    LinkEvent::Message {
                        text: wrong_version_text(version, "page"),
                        error: true,
                    }
                }
                SessionEvent::Sequence => LinkEvent::Sequence,
                SessionEvent::ExploreEnded { text, error } => {
                    LinkEvent::ExploreEnded { text, error }
                }
                SessionEvent::Message { text, error } => LinkEvent::Message { text, error },
            });
        }
    }

    /// One exchange at `now`: the virtual robot runs and answers (a few rounds, so a reply and
    /// the next command need not wait a tick each), the session polls, output is queued.
    fn step(&mut self, now: f64) {
        match &mut self.transport {
            Transport::Idle => {}
            Transport::Virtual(robot) => {
                catch_up(
                    &mut self.session,
                    robot,
                    self.virtual_ms,
                    now,
                    f64::from(TICK_MS),
                    VIRTUAL_CATCH_UP_MS,
                );
                self.virtual_ms = now;
            }
            Transport::Serial(io) => {
                self.session.poll(now);
                io.queue.extend(self.session.take_output());
            }
        }
        self.collect();
    }

    fn stop_timer(&mut self) {
        if let Some((id, closure)) = self.timer.take() {
            if let Some(w) = web_sys::window() {
                w.clear_interval_with_handle(id);
            }
            self.retired.push(Box::new(closure));
        }
        for (target, listener) in self.listeners.drain(..) {
            let _ = target.remove_event_listener_with_callback(
                "disconnect",
                listener.as_ref().unchecked_ref(),
            );
            self.retired.push(Box::new(listener));
        }
    }
}

/// Everything the panel shows, as a plain object: the transport and the session's status.
#[derive(Serialize)]
struct Status<'a> {
    connected: bool,
    transport: &'static str,
    /// What the ring display says (core's `ring_caption`).
    ring: String,
    #[serde(flatten)]
    session: SessionStatus<'a>,
}

/// The page's link to a robot (`RobotLink` in JS); see the module docs.
#[wasm_bindgen(js_name = RobotLink)]
pub struct RobotLinkHandle {
    link: Rc<RefCell<Link>>,
}

#[wasm_bindgen(js_class = RobotLink)]
impl RobotLinkHandle {
    /// A closed link; `on_event(event)` hears every [`LinkEvent`].
    #[wasm_bindgen(constructor)]
    pub fn new(on_event: Function) -> RobotLinkHandle {
        RobotLinkHandle {
            link: Rc::new(RefCell::new(Link {
                session: HostSession::new(),
                transport: Transport::Idle,
                generation: 0,
                on_event,
                events: Vec::new(),
                timer: None,
                listeners: Vec::new(),
                retired: Vec::new(),
                world: None,
                world_name: String::new(),
                virtual_seed: 0,
                ring: None,
                close_requested: false,
                virtual_ms: 0.0,
            })),
        }
    }

    #[wasm_bindgen(getter)]
    pub fn connected(&self) -> bool {
        self.link.borrow().connected()
    }

    /// Connect to a virtual robot at the start of `world` (`options`: `{seed, speed, sonar}`).
    #[wasm_bindgen(js_name = connectVirtual)]
    pub fn connect_virtual(&self, world: &WorldHandle, options: JsValue) -> JsResult<()> {
        let options = options_from_js(&options)?;
        let mut robot = options
            .build(World::clone(&world.world))
            .js("virtual robot sonar")?;
        {
            let mut l = self.link.borrow_mut();
            if l.connected() {
                return Err(invalid("already connected: disconnect first"));
            }
            let now = now_ms();
            robot.open(clock_ms(now));
            l.generation = l.generation.wrapping_add(1);
            l.transport = Transport::Virtual(Box::new(robot));
            l.session.opened(now);
            l.virtual_ms = now;
            l.session.odometry_is_world = true;
            l.world = Some(World::clone(&world.world));
            l.world_name = world.world.name.clone();
            l.virtual_seed = options.seed;
            l.events.push(LinkEvent::Opened);
        }
        start_timer(&self.link)?;
        tick(&self.link);
        Ok(())
    }

    /// Open a Web Serial `port` at `baud` (8N1) and start talking; resolves once open, rejects
    /// with the browser's reason (port in use, no permission).
    #[wasm_bindgen(js_name = connectSerial)]
    pub fn connect_serial(&self, port: JsValue, baud: u32) -> Promise {
        let rc = self.link.clone();
        future_to_promise(async move {
            if rc.borrow().connected() {
                return Err(JsValue::from(invalid(
                    "already connected: disconnect first",
                )));
            }
            if navigator_serial().is_none() {
                return Err(no_serial().into());
            }
            let baud = if baud == 0 { DEFAULT_BAUD } else { baud };
            let port: SerialPort = port.unchecked_into();
            let (reader, writer) = open_port(&port, baud).await?;
            let generation = {
                let mut l = rc.borrow_mut();
                l.generation = l.generation.wrapping_add(1);
                l.transport = Transport::Serial(SerialIo {
                    port: port.clone(),
                    reader: reader.clone(),
                    writer,
                    queue: Vec::new(),
                    writing: false,
                });
                l.session.opened(now_ms());
                l.session.odometry_is_world = false;
                l.world = None;
                l.events.push(LinkEvent::Opened);
                l.generation
            };
            listen_for_disconnect(&rc, &port, generation);
            start_timer(&rc).map_err(JsValue::from)?;
            spawn_local(read_loop(rc.clone(), reader, generation));
            tick(&rc);
            Ok(JsValue::UNDEFINED)
        })
    }

    /// Send `STOP`, close the port and stop the timer; resolves when closed.
    pub fn disconnect(&self) -> Promise {
        let rc = self.link.clone();
        future_to_promise(async move {
            close_link(&rc).await;
            Ok(JsValue::UNDEFINED)
        })
    }

    /// `STOP` at once, best effort, without waiting (the page calls it on `pagehide`); a running
    /// explore run ends.
    #[wasm_bindgen(js_name = stopNow)]
    pub fn stop_now(&self) {
        {
            let mut l = self.link.borrow_mut();
            let stop = l.session.stop_line();
            l.session.stop(now_ms());
            let _ = l.session.take_output();
            match &mut l.transport {
                Transport::Idle => {}
                Transport::Virtual(robot) => robot.receive(clock_ms(now_ms()), &stop),
                Transport::Serial(io) => {
                    let _ = io.writer.write_with_chunk(&Uint8Array::from(&stop[..]));
                }
            }
        }
        dispatch(&self.link);
    }

    fn command(
        &self,
        f: impl FnOnce(&mut HostSession, f64) -> Result<(), HostError>,
    ) -> JsResult<()> {
        let result = {
            let mut l = self.link.borrow_mut();
            let now = now_ms();
            let r = f(&mut l.session, now);
            l.step(now);
            r
        };
        flush(&self.link);
        dispatch(&self.link);
        result.map_err(invalid)
    }

    /// Drive `distance_cm` straight (negative: backwards); throws when the robot is busy.
    pub fn step(&self, distance_cm: f64) -> JsResult<()> {
        self.command(|s, now| s.step(now, distance_cm))
    }

    /// Turn `angle_deg` on the spot (counter-clockwise positive).
    pub fn turn(&self, angle_deg: f64) -> JsResult<()> {
        self.command(|s, now| s.turn(now, angle_deg))
    }

    /// One scan.
    pub fn scan(&self) -> JsResult<()> {
        self.command(|s, now| s.scan(now))
    }

    /// `STOP` now (ends an explore run).
    pub fn stop(&self) -> JsResult<()> {
        self.command(|s, now| {
            s.stop(now);
            Ok(())
        })
    }

    /// Explore on the robot with the simulator's behaviour: `{sequences, steps, step_cm, seed}`.
    pub fn explore(&self, form: JsValue) -> JsResult<()> {
        let settings: RobotExploreSettings = if form.is_undefined() || form.is_null() {
            RobotExploreSettings::default()
        } else {
            from_plain(&form, "robot explore settings")?
        };
        self.command(|s, now| s.start_explore(now, settings))
    }

    /// End the explore run after the sequence being recorded.
    #[wasm_bindgen(js_name = finishExplore)]
    pub fn finish_explore(&self) {
        self.link
            .borrow_mut()
            .session
            .finish_explore_after_sequence();
    }

    /// Whether this robot's sequences (with the latest explore settings) can be appended to
    /// `dataset`.
    #[wasm_bindgen(js_name = fitsDataset)]
    pub fn fits_dataset(&self, dataset: &DatasetHandle) -> bool {
        self.link.borrow().session.fits(&dataset.dataset)
    }

    /// An empty dataset with this robot's layout; its source names the robot (and, for the
    /// virtual robot, the world and seed, so the page draws its trail on that world).
    #[wasm_bindgen(js_name = newDataset)]
    pub fn new_dataset(&self) -> JsResult<DatasetHandle> {
        let l = self.link.borrow();
        let source = if l.session.odometry_is_world {
            format!(
                "virtual robot world={} seed={}",
                l.world_name, l.virtual_seed
            )
        } else {
            l.session.robot_source().map_err(invalid)?
        };
        let dataset = l
            .session
            .new_dataset(&source)
            .ok_or_else(|| invalid(HostError::NoLayout))?;
        Ok(DatasetHandle { dataset })
    }

    /// Sequences recorded on the robot and not taken yet.
    #[wasm_bindgen(getter, js_name = sequencesWaiting)]
    pub fn sequences_waiting(&self) -> u32 {
        self.link.borrow().session.sequences_waiting() as u32
    }

    /// Append the recorded sequences not taken yet to `dataset` (one episode per explore run);
    /// returns how many went in. Throws, taking nothing, when the layouts differ.
    #[wasm_bindgen(js_name = takeSequencesInto)]
    pub fn take_sequences_into(&self, dataset: &mut DatasetHandle) -> JsResult<u32> {
        let mut l = self.link.borrow_mut();
        let Link { session, world, .. } = &mut *l;
        let (n, skipped) = session
            .take_sequences_into(&mut dataset.dataset, |p| {
                world
                    .as_ref()
                    .and_then(|w| w.region_at(p.position()))
                    .map(str::to_string)
            })
            .map_err(invalid)?;
        if let Some(e) = skipped {
            l.events.push(LinkEvent::Message {
                text: e.to_string(),
                error: true,
            });
        }
        Ok(n)
    }

    /// Everything the panel shows, as a plain object (see [`Status`]).
    pub fn status(&self) -> JsResult<JsValue> {
        let l = self.link.borrow();
        to_plain(&Status {
            connected: l.connected(),
            ring: sonarmap_core::render::ring::ring_caption(
                l.connected(),
                l.session.hello(),
                l.session.scans(),
            ),
            transport: match l.transport {
                Transport::Idle => "none",
                Transport::Virtual(_) => "virtual",
                Transport::Serial(_) => "serial",
            },
            session: l.session.status(),
        })
    }

    /// The latest scan (cm, one per sonar in `HELLO` order).
    #[wasm_bindgen(js_name = lastScan)]
    pub fn last_scan(&self) -> Vec<f64> {
        self.link.borrow().session.last_scan().to_vec()
    }

    /// Bearings of the sonars in degrees (the simulator's convention, `[0, 360)`).
    pub fn bearings(&self) -> Vec<f64> {
        self.link
            .borrow()
            .session
            .hello()
            .map(|h| {
                h.bearings_deg
                    .iter()
                    .map(|&b| clean_bearing_deg(b))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The sonar ring display: the latest scan drawn around the robot (forward is up), as
    /// `ImageData` of `width × height` pixels.
    #[wasm_bindgen(js_name = renderRing)]
    pub fn render_ring(&self, width_px: u32, height_px: u32) -> JsResult<ImageData> {
        let mut l = self.link.borrow_mut();
        let (w, h) = (width_px.clamp(40, 2000), height_px.clamp(40, 2000));
        let stale = l
            .ring
            .as_ref()
            .is_none_or(|p| p.width() != w || p.height() != h);
        if stale {
            l.ring = Some(
                sonarmap_core::render::new_pixmap(w, h, sonarmap_core::render::draw::WHITE)
                    .js("ring view")?,
            );
        }
        let connected = l.connected();
        let Link { ring, session, .. } = &mut *l;
        let pixmap = ring
            .as_mut()
            .ok_or_else(|| invalid("ring view: no pixmap"))?;
        sonarmap_core::render::ring::draw_ring(
            pixmap,
            connected,
            session.hello(),
            session.last_scan(),
            session.scans(),
        );
        image_data(pixmap.data(), pixmap.width(), pixmap.height())
    }
}

impl std::fmt::Debug for RobotLinkHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let l = self.link.try_borrow();
        f.debug_struct("RobotLink")
            .field("connected", &l.as_ref().map(|l| l.connected()).ok())
            .finish_non_exhaustive()
    }
}

impl Drop for RobotLinkHandle {
    fn drop(&mut self) {
        if let Ok(mut l) = self.link.try_borrow_mut() {
            l.stop_timer();
        }
    }
}

mod io;
mod port;
