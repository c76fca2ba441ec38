//! The robot: pose, Power Wheeled Steering drive and the sonar ring.

pub mod drive;
pub mod pose;
pub mod sonar;

pub use drive::{DriveModel, MotionOutcome};
pub use pose::{normalize_angle_rad, Pose};
pub use sonar::{SonarError, SonarModel, SonarMount, SonarRing};
