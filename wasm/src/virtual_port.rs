//! The "Virtual robot (demo)" port: core's [`VirtualRobot`] over a [`SimBody`] in the current
//! world, as a JS class (`VirtualRobot`): host bytes in, robot bytes out, time from the caller's
//! timer. The robot panel uses it directly; the browser tests wrap it in a fake
//! `navigator.serial` port.

use crate::error::{JsContext, JsResult};
use crate::world::{from_plain, WorldHandle};
use sonarmap_core::protocol::host::{clock_ms, VirtualRobotOptions};
use sonarmap_core::protocol::{SimBody, VirtualRobot};
use sonarmap_core::world::World;
use wasm_bindgen::prelude::*;

/// The virtual robot's options from a plain JS object (`{seed, speed, sonar}`, every key
/// optional; `undefined` or `null` for the defaults).
pub(crate) fn options_from_js(options: &JsValue) -> JsResult<VirtualRobotOptions> {
    if options.is_undefined() || options.is_null() {
        Ok(VirtualRobotOptions::default())
    } else {
        from_plain(options, "virtual robot options")
    }
}

/// The simulator behind the wire protocol (`VirtualRobot` in JS).
#[wasm_bindgen(js_name = VirtualRobot)]
#[derive(Debug)]
pub struct VirtualRobotHandle {
    robot: VirtualRobot<SimBody>,
}

#[wasm_bindgen(js_class = VirtualRobot)]
impl VirtualRobotHandle {
    /// A closed virtual robot at the start of `world`; `options` as core's
    /// [`VirtualRobotOptions`] (`{seed, speed, sonar}`).
    #[wasm_bindgen(constructor)]
    pub fn new(world: &WorldHandle, options: JsValue) -> JsResult<VirtualRobotHandle> {
        let options = options_from_js(&options)?;
        Ok(VirtualRobotHandle {
            robot: options
                .build(World::clone(&world.world))
                .js("virtual robot sonar")?,
        })
    }

    /// The port opens at `now_ms`: the robot boots and sends `HELLO`.
    pub fn open(&mut self, now_ms: f64) {
        self.robot.open(clock_ms(now_ms));
    }

    /// The port closes: the motors stop.
    pub fn close(&mut self) {
        self.robot.close();
    }

    #[wasm_bindgen(getter, js_name = isOpen)]
    pub fn is_open(&self) -> bool {
        self.robot.is_open()
    }

    /// Host bytes arriving at `now_ms`.
    pub fn receive(&mut self, now_ms: f64, bytes: &[u8]) {
        self.robot.receive(clock_ms(now_ms), bytes);
    }

    /// Time advances to `now_ms`: motions progress, the watchdog may fire.
    pub fn tick(&mut self, now_ms: f64) {
        self.robot.tick(clock_ms(now_ms));
    }

    /// The robot bytes written since the last call.
    #[wasm_bindgen(js_name = takeOutput)]
    pub fn take_output(&mut self) -> Vec<u8> {
        self.robot.take_output()
    }

    /// `[x_cm, y_cm, heading_deg]` in the world.
    pub fn pose(&self) -> Vec<f64> {
        use sonarmap_core::protocol::RobotBody;
        let p = self.robot.body().pose();
        vec![p.x_cm, p.y_cm, p.heading_deg()]
    }

    /// How many motions the watchdog ended.
    #[wasm_bindgen(getter, js_name = watchdogTrips)]
    pub fn watchdog_trips(&self) -> u32 {
        self.robot.watchdog_trips() as u32
    }
}
