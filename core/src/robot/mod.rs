//! The robot: pose, Power Wheeled Steering drive and the sonar ring.

pub mod pose;

pub use pose::{normalize_angle_rad, Pose};
