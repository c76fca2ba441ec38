//! The panic hook: a Rust panic shows its message on the page (the element with id
//! `panic-message`, made visible) and in the console. In the worker, where there is no document,
//! it only logs; the worker's `error` event then reaches the page, which shows it the same way.

use wasm_bindgen::JsValue;

/// Install the hook once (later calls replace it with the same hook).
pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        let message = format!("sonarmap crashed (a bug, please report it): {info}");
        web_sys::console::error_1(&JsValue::from_str(&message));
        show_on_page(&message);
    }));
}

fn show_on_page(message: &str) {
    let Some(document) = web_sys::window().and_then(|w| w.document()) else {
        return;
    };
    if let Some(el) = document.get_element_by_id("panic-message") {
        el.set_text_content(Some(message));
        let _ = el.remove_attribute("hidden");
    }
}

/// Panics on purpose with `message`, so the browser tests can check that a panic reaches the page.
#[doc(hidden)]
#[wasm_bindgen::prelude::wasm_bindgen(js_name = __panicForTests)]
pub fn panic_for_tests(message: &str) {
    panic!("{message}");
}
