//! # sonarmap-core
//!
//! Behaviour-based statistical maps for a sonar-ring mobile robot, after *Behavior-Based Map
//! Representation for a Sonar-based Mobile Robot by Statistical Methods*: a robot wanders with three
//! behaviours (forward motion, random turns, collision avoidance), records sequences of sonar
//! snapshots, reduces them with PCA, clusters the scores into states with ISODATA and estimates
//! action-conditioned transition probabilities between states by maximum likelihood.
//!
//! ## Conventions
//! - Units: lengths in centimetres (`_cm`), angles in radians inside the code (`_rad`) and in
//!   degrees in files and on the command line (`_deg`).
//! - World frame: x right, y up, headings counter-clockwise from +x. Robot frame: x forward, y left.
//!   Positive turns are counter-clockwise (left).
//! - Randomness is explicit: every draw comes from a [`rng::SimRng`] passed in, and trigonometry
//!   goes through `libm`, so one seed reproduces a run bit for bit, natively and in the browser.
//! - Core knows nothing of files, clocks, threads or the browser: it takes `&str`, bytes and values
//!   and returns values. The one exception is [`par`]: with the `parallel` feature (the CLI's) it
//!   spreads independent tasks over threads, with results in task order, so the output is the
//!   same on any number of threads.

pub mod dataset;
pub mod digest;
pub mod evaluate;
pub mod explore;
pub mod geom;
pub mod json;
pub mod learn;
pub mod model;
pub mod nav;
pub mod order;
pub mod par;
pub mod protocol;
pub mod render;
pub mod report;
pub mod rng;
pub mod robot;
pub mod world;

pub use rng::DEFAULT_SEED;
