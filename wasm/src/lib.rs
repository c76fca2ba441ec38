//! # sonarmap-wasm
//!
//! The browser face of [`sonarmap_core`]: a small `#[wasm_bindgen]` API of newtypes around core
//! types, used by the page in `www/` (main thread) and its Web Worker (`www/worker.js`).
//!
//! | JS class / function | wraps | what for |
//! |---|---|---|
//! | [`defaults`] | every `Default` of core the page shows | the page's initial form values |
//! | [`WorldHandle`] (`World`) | [`sonarmap_core::world::World`] | parse/check/save world files, the editor's spec |
//! | [`ExplorerHandle`] (`Explorer`) | [`sonarmap_core::explore::Explorer`] | animated or instant exploration |
//! | [`DatasetHandle`] (`Dataset`) | [`sonarmap_core::dataset::Dataset`] | CSV in/out, ring-log import |
//! | [`MapHandle`] (`StateMap`) / [`learn_map`] | [`sonarmap_core::learn`] | learning, the map file, figures data |
//! | [`NavRunHandle`] (`NavRun`) | [`sonarmap_core::nav::Navigator`] | Navigate: the robot goes to a goal on the map, with its belief |
//! | [`WorldView`] | [`sonarmap_core::render::world_view`] | the world picture on a canvas |
//! | [`Figure`] | [`sonarmap_core::render::figures`] | the paper's figures 5-8 as canvas pixels or PNG |
//! | `serial::RobotLinkHandle` (`RobotLink`, wasm32 only) | [`sonarmap_core::protocol::host::HostSession`] over Web Serial or a virtual robot | the robot panel: connect, teleoperate, explore on the robot |
//! | [`VirtualRobotHandle`] (`VirtualRobot`) | `sonarmap_core::protocol::VirtualRobot<SimBody>` | the "Virtual robot (demo)" port, and the tests' fake serial port |
//!
//! Conventions: JS names are camelCase (`#[wasm_bindgen(js_name)]`); every fallible call returns
//! a JS `Error` whose message is the core error's text, converted in one place ([`error`]); a panic
//! shows its message on the page ([`panic`]). Plain settings objects cross the boundary as JS
//! objects with core's own serde names (snake_case, as in the files), read and written with
//! serde-wasm-bindgen (`world::from_plain`, `world::to_plain`); files (world, map, dataset CSV)
//! stay text, parsed in core, so their errors name lines and paths.

pub mod defaults;
pub mod error;
pub mod explore;
pub mod figures;
pub mod learn;
pub mod navigate;
pub mod panic;
// Web Serial in web-sys needs `--cfg=web_sys_unstable_apis`, which `.cargo/config.toml` sets for
// wasm32 only; natively (unit tests, clippy) the transport is left out.
#[cfg(target_arch = "wasm32")]
pub mod serial;
pub mod view;
pub mod virtual_port;
pub mod world;

pub use defaults::defaults;
pub use error::JsResult;
pub use explore::{DatasetHandle, ExplorerHandle};
pub use figures::Figure;
pub use learn::{learn_map, MapHandle};
pub use navigate::NavRunHandle;
#[cfg(target_arch = "wasm32")]
pub use serial::RobotLinkHandle;
pub use view::WorldView;
pub use virtual_port::VirtualRobotHandle;
pub use world::WorldHandle;

use wasm_bindgen::prelude::*;

/// Runs when the module is instantiated (page or worker): installs the panic hook.
#[wasm_bindgen(start)]
pub fn start() {
    panic::install();
}

/// The crate version, shown in the page footer.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}
