//! Geometry: segments, exact ray casting and the spatial index.

pub use glam::DVec2;
