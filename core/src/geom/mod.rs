//! Geometry: segments, exact ray casting and the spatial index.
//!
//! Everything is in the world frame, in centimetres. [`ray_segment`] is the exact ray-segment
//! intersection; [`SegmentIndex`] is a uniform grid over a fixed set of walls answering ray casts
//! ([`SegmentIndex::cast`]), nearest-wall distances, disc sweeps (how far the robot's body can
//! move) and line-of-sight checks, each bit-identical to its brute-force reference.

mod index;
mod sectors;
mod segment;

pub use glam::DVec2;
pub(crate) use index::FanCandidates;
pub use index::{SegmentIndex, MAX_CELLS};
pub use segment::{ray_segment, RayHit, Segment};
