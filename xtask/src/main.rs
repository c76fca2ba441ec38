//! sonarmap's task runner.
//!
//! - `cargo xtask serve [--port 8000] [--no-build]`: build everything and serve `www/` on
//!   http://127.0.0.1:PORT.
//! - `cargo xtask test`: install what is missing, then run every check and test (see `test.rs`).
//!
//! Only the standard library is used, so the task runner builds in seconds on a fresh clone.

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
        Some("build-web") => serve::build_site(),
        _ => {
            eprintln!(
                "usage: cargo xtask <command>\n\n  serve [--port N] [--no-build]   build the app and serve www/ on 127.0.0.1\n  test [--quick]                  run every check and test (installs what is missing)\n  build-web                       build the site into www/ without serving"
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
