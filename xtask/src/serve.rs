//! `cargo xtask serve`: build the site into `www/` ([`crate::web::build`]) and serve it on
//! 127.0.0.1 ([`crate::http::serve_dir`]).

use crate::util::{root, Result};
use crate::{http, web};

pub fn run(args: &[String]) -> Result<()> {
    let mut port = 8000u16;
    let mut build = true;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--port" => {
                port = it
                    .next()
                    .and_then(|p| p.parse().ok())
                    .ok_or("--port: expected a port number")?
            }
            "--no-build" => build = false,
            other => return Err(format!("serve: unknown argument {other:?}")),
        }
    }
    if build {
        web::build()?;
    }
    http::serve_dir(&root().join("www"), port)
}
