//! The "Virtual robot (demo)" port: core's [`VirtualRobot`] over a [`SimBody`] in the current
//! world, as a JS class (`VirtualRobot`): host bytes in, robot bytes out, time from the caller's
//! timer. The robot panel uses it directly; the browser tests wrap it in a fake
//! `navigator.serial` port.

use crate::error::JsResult;
use crate::world::{from_plain, WorldHandle};
use serde::Deserialize;
use sonarmap_core::explore::RobotConfig;
use sonarmap_core::protocol::{SimBody, VirtualRobot, VirtualRobotConfig};
use sonarmap_core::robot::SonarModel;
use wasm_bindgen::prelude::*;

/// Options of the virtual robot (a plain JS object; every key optional).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VirtualOptions {
    /// Seed of the body's sonar and wheel noise. Default 1.
    pub seed: u64,
    /// How many times faster than the default 20 cm/s and 90 °/s it moves. Default 1.
    pub speed: f64,
    /// The sonar model (default: the simulator's default).
    pub sonar: Option<SonarModel>,
}

impl Default for VirtualOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            speed: 1.0,
            sonar: None,
        }
    }
}

impl VirtualOptions {
    pub(crate) fn from_js(options: &JsValue) -> JsResult<Self> {
        if options.is_undefined() || options.is_null() {
            Ok(Self::default())
        } else {
            from_plain(options, "virtual robot options")
        }
    }

    /// The robot, closed, at the world's start pose.
    pub(crate) fn build(&self, world: &WorldHandle) -> JsResult<VirtualRobot<SimBody>> {
        let mut config = RobotConfig::default();
        if let Some(sonar) = &self.sonar {
            sonar
                .validate()
                .map_err(|e| crate::error::to_js("virtual robot sonar", e))?;
            config.sonar = sonar.clone();
        }
        let speed = if self.speed.is_finite() && self.speed > 0.0 {
            self.speed.min(1000.0)
        } else {
            1.0
        };
        let defaults = VirtualRobotConfig::default();
        let robot_config = VirtualRobotConfig {
            name: "sonarmap-virtual".into(),
            step_speed_cm_s: defaults.step_speed_cm_s * speed,
            turn_speed_deg_s: defaults.turn_speed_deg_s * speed,
            ..defaults
        };
        let body = SimBody::new(world.world.clone(), config, self.seed);
        Ok(VirtualRobot::new(body, robot_config))
    }
}

/// Milliseconds as the robot's clock (never negative).
pub(crate) fn clock_ms(now_ms: f64) -> u64 {
    if now_ms.is_finite() && now_ms > 0.0 {
        now_ms as u64
    } else {
        0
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
    /// A closed virtual robot at the start of `world`; `options` as [`VirtualOptions`]
    /// (`{seed, speed, sonar}`).
    #[wasm_bindgen(constructor)]
    pub fn new(world: &WorldHandle, options: JsValue) -> JsResult<VirtualRobotHandle> {
        let options = VirtualOptions::from_js(&options)?;
        Ok(VirtualRobotHandle {
            robot: options.build(world)?,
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
