//! The robot bindings in a real browser (headless Chromium through `wasm-bindgen-test-runner`):
//! the `VirtualRobot` port speaks the wire protocol with core's codec, and a `RobotLink` on the
//! virtual robot handshakes, explores a few sequences with the simulator's behaviour on its own
//! timer, hands them to a dataset and disconnects.
#![cfg(target_arch = "wasm32")]

use js_sys::futures::JsFuture;
use sonarmap_core::protocol::{encode_command, HostCommand};
use sonarmap_wasm::{RobotLinkHandle, VirtualRobotHandle, WorldHandle};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const LAB: &str = include_str!("../../worlds/lab.json");

fn fast() -> JsValue {
    let obj = js_sys::Object::new();
    js_sys::Reflect::set(&obj, &"speed".into(), &20.0.into()).expect("set");
    obj.into()
}

async fn sleep(ms: i32) {
    let p = js_sys::Promise::new(&mut |resolve, _| {
        web_sys::window()
            .expect("window")
            .set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms)
            .expect("timer");
    });
    let _ = JsFuture::from(p).await;
}

fn get(v: &JsValue, key: &str) -> JsValue {
    js_sys::Reflect::get(v, &key.into()).unwrap_or(JsValue::UNDEFINED)
}

#[wasm_bindgen_test]
fn the_virtual_port_speaks_the_protocol() {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let mut robot = VirtualRobotHandle::new(&world, JsValue::UNDEFINED).expect("robot");
    assert!(!robot.is_open());
    robot.open(0.0);
    let hello = String::from_utf8(robot.take_output()).expect("ascii");
    assert!(hello.starts_with("$HELLO,1,12,0,30,"), "{hello}");
    let step = encode_command(&HostCommand::Step {
        seq: 1,
        distance_cm: 20.0,
    });
    robot.receive(10.0, step.as_bytes());
    let mut t = 10.0;
    while t < 3000.0 {
        t += 50.0;
        // Keepalives, as a host sends them, so the step runs to its end.
        robot.receive(
            t,
            encode_command(&HostCommand::Keepalive { seq: 2 }).as_bytes(),
        );
        robot.tick(t);
    }
    let out = String::from_utf8(robot.take_output()).expect("ascii");
    assert!(out.starts_with("$DONE,1,"), "{out}");
    assert!(out.contains(",C*"), "{out}");
    assert_eq!(robot.watchdog_trips(), 0);
    robot.close();
    assert!(!robot.is_open());
}

#[wasm_bindgen_test]
async fn a_link_explores_on_the_virtual_robot() {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let seen: Rc<RefCell<Vec<String>>> = Rc::default();
    let log = seen.clone();
    let on_event = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| {
        log.borrow_mut()
            .push(get(&e, "type").as_string().unwrap_or_default());
    });
    let link = RobotLinkHandle::new(
        on_event
            .as_ref()
            .unchecked_ref::<js_sys::Function>()
            .clone(),
    );
    link.connect_virtual(&world, fast()).expect("connect");
    assert!(link.connected());
    assert!(
        link.connect_virtual(&world, fast()).is_err(),
        "one connection at a time"
    );
    let mut waited = 0;
    while get(&link.status().expect("status"), "hello").is_null() && waited < 5000 {
        sleep(20).await;
        waited += 20;
    }
    let status = link.status().expect("status");
    assert_eq!(get(&get(&status, "hello"), "sonars").as_f64(), Some(12.0));
    let form = js_sys::Object::new();
    js_sys::Reflect::set(&form, &"sequences".into(), &3.into()).expect("set");
    link.explore(form.into()).expect("explore");
    while get(&link.status().expect("status"), "exploring") == JsValue::TRUE && waited < 60_000 {
        sleep(50).await;
        waited += 50;
    }
    assert_eq!(link.sequences_waiting(), 3);
    let mut dataset = link.new_dataset().expect("dataset");
    assert_eq!(link.take_sequences_into(&mut dataset).expect("take"), 3);
    assert_eq!(dataset.length(), 3);
    assert!(
        dataset.start_pose(0).is_some(),
        "the virtual robot's poses are the world's"
    );
    let counters = get(&link.status().expect("status"), "counters");
    assert_eq!(get(&counters, "commands_timed_out").as_f64(), Some(0.0));
    assert_eq!(get(&counters, "lines_dropped").as_f64(), Some(0.0));
    let _ = JsFuture::from(link.disconnect()).await;
    assert!(!link.connected());
    let seen = seen.borrow();
    for kind in [
        "opened",
        "hello",
        "scan",
        "done",
        "sequence",
        "explore-ended",
        "closed",
    ] {
        assert!(
            seen.iter().any(|s| s == kind),
            "no {kind} event in {seen:?}"
        );
    }
}

#[wasm_bindgen_test]
async fn a_late_timer_does_not_trip_the_virtual_robots_watchdog() {
    let world = WorldHandle::from_json(LAB).expect("lab world");
    let ends: Rc<RefCell<Vec<String>>> = Rc::default();
    let log = ends.clone();
    let on_event = Closure::<dyn FnMut(JsValue)>::new(move |e: JsValue| {
        if get(&e, "type").as_string().as_deref() == Some("done") {
            log.borrow_mut()
                .push(get(&e, "end").as_string().unwrap_or_default());
        }
    });
    let link = RobotLinkHandle::new(
        on_event
            .as_ref()
            .unchecked_ref::<js_sys::Function>()
            .clone(),
    );
    link.connect_virtual(&world, JsValue::UNDEFINED)
        .expect("connect"); // real time: 20 cm/s
    let mut waited = 0;
    while get(&link.status().expect("status"), "hello").is_null() && waited < 5000 {
        sleep(20).await;
        waited += 20;
    }
    link.step(30.0).expect("step"); // 1.5 s of motion
                                    // The page is busy for 2 s: no timer runs, no keepalive is written meanwhile.
    let t0 = js_sys::Date::now();
    while js_sys::Date::now() - t0 < 2000.0 {}
    while ends.borrow().is_empty() && waited < 10_000 {
        sleep(50).await;
        waited += 50;
    }
    assert_eq!(
        ends.borrow().first().map(String::as_str),
        Some("C"),
        "{:?}",
        ends.borrow()
    );
    let _ = JsFuture::from(link.disconnect()).await;
}
