//! Web Serial in the browser: whether it is there, asking for ports, their labels, JS error texts.

use js_sys::futures::JsFuture;
use js_sys::{Function, Promise, Reflect};
use sonarmap_core::protocol::DEFAULT_BAUD;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{
    ReadableStreamDefaultReader, SerialOptions, SerialPort, WritableStreamDefaultWriter,
};

use crate::error::{invalid, JsResult};

/// `navigator.serial`, when this browser has Web Serial.
pub(super) fn navigator_serial() -> Option<web_sys::Serial> {
    let window = web_sys::window()?;
    let navigator = window.navigator();
    let serial = Reflect::get(&navigator, &"serial".into()).ok()?;
    if serial.is_undefined() || serial.is_null() {
        return None;
    }
    Some(serial.unchecked_into())
}

/// Whether this browser has Web Serial (Chromium-based desktop browsers on a secure page; not
/// Firefox before 151, Safari or mobile browsers).
#[wasm_bindgen(js_name = serialSupported)]
pub fn serial_supported() -> bool {
    navigator_serial().is_some()
}

/// The protocol's default baud rate (115200).
#[wasm_bindgen(js_name = defaultBaud)]
pub fn default_baud() -> u32 {
    DEFAULT_BAUD
}

pub(super) fn no_serial() -> JsError {
    invalid(
        "this browser has no Web Serial (use Chrome, Edge or Opera on a desktop, from https or \
         localhost); the virtual robot works everywhere",
    )
}

/// Ask the user for a serial port (`navigator.serial.requestPort()`); call it from a click
/// handler. Resolves to the port, rejects when the user cancels.
#[wasm_bindgen(js_name = requestSerialPort)]
pub fn request_serial_port() -> JsResult<Promise> {
    let serial = navigator_serial().ok_or_else(no_serial)?;
    Ok(serial.request_port().unchecked_into())
}

/// The ports this page was granted before (`navigator.serial.getPorts()`): an array, empty
/// without Web Serial.
#[wasm_bindgen(js_name = grantedSerialPorts)]
pub fn granted_serial_ports() -> Promise {
    match navigator_serial() {
        Some(serial) => serial.get_ports().unchecked_into::<Promise>(),
        None => Promise::new(&mut |resolve, _| {
            let _ = resolve.call1(&JsValue::NULL, &js_sys::Array::new());
        }),
    }
}

/// A short label for a port: `"USB 2341:0042"` from its USB ids, or `"serial port"`.
#[wasm_bindgen(js_name = serialPortLabel)]
pub fn serial_port_label(port: &JsValue) -> String {
    let info = Reflect::get(port, &"getInfo".into())
        .ok()
        .and_then(|f| f.dyn_into::<Function>().ok())
        .and_then(|f| f.call0(port).ok());
    let id = |key: &str| {
        info.as_ref()
            .and_then(|i| Reflect::get(i, &key.into()).ok())
            .and_then(|v| v.as_f64())
    };
    match (id("usbVendorId"), id("usbProductId")) {
        (Some(v), Some(p)) => format!("USB {:04x}:{:04x}", v as u32, p as u32),
        _ => "serial port".to_string(),
    }
}

/// The text of a JS error (its `name: message`), or its string form.
pub(super) fn js_error_text(e: &JsValue) -> String {
    if let Some(err) = e.dyn_ref::<js_sys::Error>() {
        let name = String::from(err.name());
        let message = String::from(err.message());
        if name.is_empty() || name == "Error" {
            return message;
        }
        return format!("{name}: {message}");
    }
    e.as_string().unwrap_or_else(|| format!("{e:?}"))
}

pub(super) fn js_error_name(e: &JsValue) -> String {
    Reflect::get(e, &"name".into())
        .ok()
        .and_then(|n| n.as_string())
        .unwrap_or_default()
}

/// Opens `port` at `baud` (8N1) and takes its reader and writer; closes it again when either is
/// missing. Rejects with the browser's reason (port in use, no permission).
pub(super) async fn open_port(
    port: &SerialPort,
    baud: u32,
) -> Result<(ReadableStreamDefaultReader, WritableStreamDefaultWriter), JsValue> {
    let options = SerialOptions::new(baud);
    options.set_data_bits(8);
    options.set_stop_bits(1);
    JsFuture::from(port.open(&options)).await.map_err(|e| {
        JsValue::from(invalid(format!(
            "could not open the port at {baud} baud ({}); is another program using it?",
            js_error_text(&e)
        )))
    })?;
    let readable = port.readable();
    let writer = port.writable().get_writer();
    match (readable.is_null(), writer) {
        (false, Ok(w)) => Ok((
            readable
                .get_reader()
                .unchecked_into::<ReadableStreamDefaultReader>(),
            w,
        )),
        (_, Err(e)) => {
            let _ = JsFuture::from(port.close()).await;
            Err(invalid(format!(
                "the port cannot be written ({})",
                js_error_text(&e)
            ))
            .into())
        }
        (true, _) => {
            let _ = JsFuture::from(port.close()).await;
            Err(invalid("the port cannot be read").into())
        }
    }
}
