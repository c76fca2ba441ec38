//! Worlds: the raw file format ([`spec`]), the checked [`World`] and its [`FreeSpace`].

pub mod free_space;
pub mod spec;
#[allow(clippy::module_inception)]
mod world;

pub use free_space::FreeSpace;
pub use spec::{PointSpec, RegionSpec, StartSpec, WorldSpec, SCHEMA_VERSION};
pub use world::{parse_spec, point_in_polygon, Region, World, WorldError, DEFAULT_BODY_RADIUS_CM};
