//! sonarmap's task runner.
//!
//! - `cargo xtask serve [--port 8000] [--no-build]`: build everything and serve `www/` on
//!   http://127.0.0.1:PORT.
//! - `cargo xtask test`: install what is missing, then run every check and test (see `test.rs`).
//! - `cargo xtask build-web`: build the site into `www/` without serving it.
//! - `cargo xtask bench-web`: the wasm size, the first render and browser / native speed, each
//!   against its target (fails when one is missed; not run by `test`, whose checks do not
//!   depend on how loaded the machine is).
//!
//! Only the standard library is used, so the task runner builds in seconds on a fresh clone.
//!
//! Modules, from the bottom: `util` (the workspace root, running commands) and `http` (the static
//! file server); `web` (build the site, test it in Chromium) uses them; the commands `serve` and
//! `test` use `web` and the helpers and never each other.

mod http;
mod serve;
mod test;
mod util;
mod web;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("serve") => serve::run(&args[1..]),
        Some("test") => test::run(&args[1..]),
        Some("build-web") => web::build(),
        Some("bench-web") => web::bench(),
        _ => {
            eprintln!(
                "usage: cargo xtask <command>\n\n  serve [--port N] [--no-build]   build the app and serve www/ on 127.0.0.1\n  test [--quick]                  run every check and test (installs what is missing)\n  build-web                       build the site into www/ without serving\n  bench-web                       the wasm size, first render and browser/native speed against their targets"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}
