//! The link's I/O: virtual exchange, event dispatch, writes, read loop, timer, loss and close.

use js_sys::futures::{spawn_local, JsFuture};
use js_sys::{Promise, Reflect, Uint8Array};
use sonarmap_core::protocol::host::clock_ms;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{EventTarget, ReadableStreamDefaultReader, SerialPort};

use super::port::{js_error_name, js_error_text, navigator_serial};
use super::{now_ms, Link, LinkEvent, Transport, LAST_WRITE_MS, RECOVERABLE_READ_ERRORS, TICK_MS};
use crate::error::{invalid, JsResult};
use crate::world::to_plain;

/// Sends the queued events to JS, with no borrow held; closes the port when the session asked.
pub(super) fn dispatch(rc: &Rc<RefCell<Link>>) {
    send_events(rc);
    let close = std::mem::take(&mut rc.borrow_mut().close_requested);
    if close {
        let rc = rc.clone();
        spawn_local(async move {
            close_link(&rc).await;
        });
    }
}

fn send_events(rc: &Rc<RefCell<Link>>) {
    loop {
        let (events, f) = {
            let mut l = rc.borrow_mut();
            l.collect();
            if l.events.is_empty() {
                return;
            }
            (std::mem::take(&mut l.events), l.on_event.clone())
        };
        for e in events {
            match to_plain(&e) {
                Ok(v) => {
                    if let Err(err) = f.call1(&JsValue::NULL, &v) {
                        web_sys::console::error_2(&"robot panel event handler failed".into(), &err);
                    }
                }
                Err(_) => web_sys::console::error_1(&"robot event: cannot convert".into()),
            }
        }
    }
}

/// Starts a write of the queued bytes when none is in flight.
pub(super) fn flush(rc: &Rc<RefCell<Link>>) {
    let (writer, chunk, generation) = {
        let mut l = rc.borrow_mut();
        let generation = l.generation;
        let Transport::Serial(io) = &mut l.transport else {
            return;
        };
        if io.writing || io.queue.is_empty() {
            return;
        }
        io.writing = true;
        (io.writer.clone(), std::mem::take(&mut io.queue), generation)
    };
    let promise = writer.write_with_chunk(&Uint8Array::from(&chunk[..]));
    let rc = rc.clone();
    spawn_local(async move {
        let result = JsFuture::from(promise).await;
        if rc.borrow().generation != generation {
            return;
        }
        match result {
            Ok(_) => {
                if let Transport::Serial(io) = &mut rc.borrow_mut().transport {
                    io.writing = false;
                }
                flush(&rc);
            }
            Err(e) => lost(
                &rc,
                &format!("writing to the port failed ({})", js_error_text(&e)),
            ),
        }
        dispatch(&rc);
    });
}

/// The port went away: end the connection, keep what was recorded, tell the panel.
pub(super) fn lost(rc: &Rc<RefCell<Link>>, text: &str) {
    let io = {
        let mut l = rc.borrow_mut();
        if !matches!(l.transport, Transport::Serial(_)) {
            return;
        }
        l.generation = l.generation.wrapping_add(1);
        l.stop_timer();
        l.session.closed(text);
        l.collect(); // the explore run's end first, then the loss
        l.events.push(LinkEvent::Lost {
            text: text.to_string(),
        });
        match std::mem::replace(&mut l.transport, Transport::Idle) {
            Transport::Serial(io) => io,
            _ => return,
        }
    };
    spawn_local(async move {
        let _ = JsFuture::from(io.reader.cancel()).await;
        io.reader.release_lock();
        io.writer.release_lock();
        let _ = JsFuture::from(io.port.close()).await;
    });
    dispatch(rc);
}

/// Ends the connection when `port` goes away: `disconnect` fires at the port and bubbles to
/// `navigator.serial` (listened to at both, for connection `generation`).
pub(super) fn listen_for_disconnect(rc: &Rc<RefCell<Link>>, port: &SerialPort, generation: u32) {
    let mut targets: Vec<EventTarget> = vec![port.clone().unchecked_into()];
    if let Some(serial) = navigator_serial() {
        targets.push(serial.unchecked_into());
    }
    for target in targets {
        let weak = Rc::downgrade(rc);
        let port_js: JsValue = port.clone().into();
        let listener = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
            let Some(rc) = weak.upgrade() else { return };
            let ours = e.target().is_none_or(|t| {
                let t: JsValue = t.into();
                t == port_js || Reflect::get(&t, &"getPorts".into()).is_ok_and(|f| f.is_function())
            });
            if ours && rc.borrow().generation == generation {
                lost(&rc, "the robot's port was disconnected");
            }
        });
        if target
            .add_event_listener_with_callback("disconnect", listener.as_ref().unchecked_ref())
            .is_ok()
        {
            rc.borrow_mut().listeners.push((target, listener));
        }
    }
}

pub(super) fn tick(rc: &Rc<RefCell<Link>>) {
    rc.borrow_mut().step(now_ms());
    flush(rc);
    dispatch(rc);
}

pub(super) fn start_timer(rc: &Rc<RefCell<Link>>) -> JsResult<()> {
    let weak = Rc::downgrade(rc);
    let closure = Closure::<dyn FnMut()>::new(move || {
        if let Some(rc) = weak.upgrade() {
            tick(&rc);
        }
    });
    let window = web_sys::window().ok_or_else(|| invalid("no window"))?;
    let id = window
        .set_interval_with_callback_and_timeout_and_arguments_0(
            closure.as_ref().unchecked_ref(),
            TICK_MS,
        )
        .map_err(|e| invalid(format!("timer: {}", js_error_text(&e))))?;
    let mut l = rc.borrow_mut();
    l.retired.clear();
    l.timer = Some((id, closure));
    Ok(())
}

pub(super) async fn read_loop(
    rc: Rc<RefCell<Link>>,
    mut reader: ReadableStreamDefaultReader,
    generation: u32,
) {
    loop {
        let result = JsFuture::from(reader.read()).await;
        if rc.borrow().generation != generation {
            return;
        }
        match result {
            Ok(chunk) => {
                let done = Reflect::get(&chunk, &"done".into())
                    .ok()
                    .and_then(|d| d.as_bool())
                    .unwrap_or(false);
                if done {
                    lost(&rc, "the port was closed");
                    return;
                }
                let value = Reflect::get(&chunk, &"value".into()).unwrap_or(JsValue::UNDEFINED);
                if let Some(bytes) = value.dyn_ref::<Uint8Array>() {
                    let bytes = bytes.to_vec();
                    {
                        let mut l = rc.borrow_mut();
                        let now = now_ms();
                        l.session.receive(now, &bytes);
                        l.step(now);
                    }
                    flush(&rc);
                    dispatch(&rc);
                }
            }
            Err(e) => {
                let name = js_error_name(&e);
                if RECOVERABLE_READ_ERRORS.contains(&name.as_str()) {
                    // The port stays open; its `readable` is a fresh stream.
                    let next = {
                        let mut l = rc.borrow_mut();
                        let Transport::Serial(io) = &mut l.transport else {
                            return;
                        };
                        io.reader.release_lock();
                        let readable = io.port.readable();
                        if readable.is_null() || readable.is_undefined() {
                            None
                        } else {
                            let r: ReadableStreamDefaultReader =
                                readable.get_reader().unchecked_into();
                            io.reader = r.clone();
                            Some(r)
                        }
                    };
                    if let Some(r) = next {
                        rc.borrow_mut().events.push(LinkEvent::Message {
                            text: format!("serial line error ({name}); reading goes on"),
                            error: false,
                        });
                        dispatch(&rc);
                        reader = r;
                        continue;
                    }
                }
                lost(
                    &rc,
                    &format!("the robot's port was lost ({})", js_error_text(&e)),
                );
                return;
            }
        }
    }
}

/// Send `STOP`, close the port (or the virtual robot) and stop the timer.
pub(super) async fn close_link(rc: &Rc<RefCell<Link>>) {
    let transport = {
        let mut l = rc.borrow_mut();
        l.generation = l.generation.wrapping_add(1);
        l.stop_timer();
        let stop = l.session.stop_line();
        l.session.stop(now_ms());
        l.session.closed("disconnected");
        let _ = l.session.take_output();
        let transport = std::mem::replace(&mut l.transport, Transport::Idle);
        match transport {
            Transport::Idle => None,
            Transport::Virtual(mut robot) => {
                robot.receive(clock_ms(now_ms()), &stop);
                robot.close();
                l.events.push(LinkEvent::Closed);
                None
            }
            Transport::Serial(io) => Some((io, stop)),
        }
    };
    if let Some((io, stop)) = transport {
        let write = io.writer.write_with_chunk(&Uint8Array::from(&stop[..]));
        let _ = JsFuture::from(Promise::race(&js_sys::Array::of2(
            &write,
            &sleep(LAST_WRITE_MS),
        )))
        .await;
        let _ = JsFuture::from(io.reader.cancel()).await;
        io.reader.release_lock();
        io.writer.release_lock();
        let closed = JsFuture::from(io.port.close()).await;
        let mut l = rc.borrow_mut();
        if let Err(e) = closed {
            l.events.push(LinkEvent::Message {
                text: format!("the port did not close cleanly ({})", js_error_text(&e)),
                error: false,
            });
        }
        l.events.push(LinkEvent::Closed);
    }
    dispatch(rc);
}

/// A promise that resolves after `ms`.
fn sleep(ms: i32) -> Promise {
    Promise::new(&mut |resolve, _| {
        if let Some(w) = web_sys::window() {
            let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms);
        }
    })
}
