//! The sonar ring and its physical model.
//!
//! ## The ring
//! A [`SonarRing`] is a list of [`SonarMount`]s: each sensor sits on the body rim `offset_cm` from
//! the centre in the direction `bearing_rad` (robot frame, counter-clockwise, 0 = forward) and
//! faces outwards along that bearing. The paper's robot has 12 sensors 30° apart
//! ([`SonarRing::default_ring`], sensor 0 forward).
//!
//! ## The physical model ([`SonarModel`])
//! Each sensor sends a cone of `beam_width_deg` (full width), sampled by `rays_per_beam` rays
//! spread evenly across it, both edges included. A ray returns an echo only from a surface that
//! the **transducer faces** within `critical_angle_deg`: the angle of incidence is measured between
//! the hit surface's normal and the **sensor's beam axis**, not the individual ray. A returning
//! ray's range is that ray's own hit distance, and the reading is the nearest returning ray;
//! with no returning ray the sensor reads `max_range_cm`.
//!
//! Why the axis and not the ray: with per-ray incidence, a 30° cone facing a wall at 30° would
//! still hear it through its edge ray (15° off the wall's normal), so the critical angle would in
//! effect be 35°. The paper's sensor "has high accuracy for incident angle less than 20° from
//! the surface normal": a wall faced at 10° returns its range (the distance along the ray of the
//! cone nearest to the perpendicular) and a wall faced at 30° returns nothing.
//!
//! ### Edges and corners (`edge_echo_range_cm`, default 150)
//! A planar wall reflects like a mirror, but a wall's end, a convex corner and a concave corner
//! scatter sound in every direction (Kuc & Siegel's corner/edge targets, Leonard &
//! Durrant-Whyte's *Directed Sonar Sensing*): such a vertex (any segment endpoint) echoes when it
//! lies inside the cone (within half the beam width of the axis), in line of sight and nearer than
//! `edge_echo_range_cm` (edges are weak reflectors, heard only at shorter range). Without this a
//! convex corner approached obliquely would be invisible, since neither of its faces is faced
//! within the critical angle. Set `edge_echo_range_cm = 0` to turn it off.
//!
//! ### Multipath (optional, `multipath = true`)
//! A ray whose surface is not faced reflects specularly once: its direction is mirrored about the
//! surface normal and it continues from the hit point with the remaining range budget
//! (`max_range_cm - d1`). If the reflected ray hits a surface it meets within the critical angle
//! of *its own* direction (so the pulse can come back along the same path), the echo's range is
//! `d1 + d2`: a false range longer than the distance to the first surface, never above max range.
//! The reading is the nearest of all direct and multipath returns.
//!
//! ### Noise and dropouts ([`SonarModel::scan`])
//! A sensor with an echo of range `r` reads `r + (noise_const_cm + noise_proportional * r) * z`
//! with `z` standard normal, clamped to `[min_range_cm, max_range_cm]`; with probability
//! `dropout_probability` a sensor reads `max_range_cm` whatever it hears. Random numbers are drawn
//! in a fixed order: for each sensor in ring order, one uniform (the dropout draw), then, if the
//! sensor has an echo, one normal (drawn even when the reading is dropped). So a seed reproduces
//! the readings exactly, natively and in the browser (all trigonometry goes through `libm`).
//! [`SonarModel::scan_noiseless`] is the exact model without any of this (echo range clamped to
//! `[min_range_cm, max_range_cm]`, or max range).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geom::{DVec2, FanCandidates, SegmentIndex};
use crate::rng::SimRng;
use crate::robot::Pose;

/// Largest accepted [`SonarModel::rays_per_beam`].
pub const MAX_RAYS_PER_BEAM: u32 = 1024;

/// How far a reflected ray starts off the reflecting surface (cm), so it cannot hit it again.
const REFLECTION_LIFT_CM: f64 = 1e-6;

/// Angles in files are degrees; inside they are radians. Degrees are written rounded to 1e-9° so
/// a bearing made from whole degrees is written as whole degrees (and reads back bit-exact).
mod degrees {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(super::rad_to_clean_deg(*rad))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d).map(f64::to_radians)
    }
}

/// Radians to degrees, rounded to 1e-9° (so `30f64.to_radians()` gives back exactly 30).
fn rad_to_clean_deg(rad: f64) -> f64 {
    let deg = rad.to_degrees();
    let rounded = (deg * 1e9).round() / 1e9;
    if rounded.is_finite() {
        rounded
    } else {
        deg
    }
}

/// One sensor: on the body rim `offset_cm` from the centre in the direction `bearing_rad` (robot
/// frame, counter-clockwise, 0 = forward), facing outwards along that bearing. Serialized as
/// `{"bearing_deg": .., "offset_cm": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarMount {
    #[serde(rename = "bearing_deg", with = "degrees")]
    pub bearing_rad: f64,
    pub offset_cm: f64,
}

/// The ring of sensors, in reading order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SonarRing {
    pub mounts: Vec<SonarMount>,
}

impl SonarRing {
    /// `count` sensors at bearings `first_bearing_rad + i * step_rad`, all `offset_cm` from the
    /// centre.
    pub fn uniform(count: usize, first_bearing_rad: f64, step_rad: f64, offset_cm: f64) -> Self {
        Self {
            mounts: (0..count)
                .map(|i| SonarMount {
                    bearing_rad: first_bearing_rad + i as f64 * step_rad,
                    offset_cm,
                })
                .collect(),
        }
    }

    /// Like [`SonarRing::uniform`] with angles in degrees; each bearing is converted from
    /// `first_deg + i * step_deg`, so whole-degree bearings stay exact in files.
    pub fn uniform_deg(count: usize, first_deg: f64, step_deg: f64, offset_cm: f64) -> Self {
        Self {
            mounts: (0..count)
                .map(|i| SonarMount {
                    bearing_rad: (first_deg + i as f64 * step_deg).to_radians(),
                    offset_cm,
                })
                .collect(),
        }
    }

    /// The paper's ring: 12 sensors 30° apart on the rim, sensor 0 forward, counter-clockwise.
    pub fn default_ring(body_radius_cm: f64) -> Self {
        Self::uniform_deg(12, 0.0, 30.0, body_radius_cm)
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.mounts.len()
    }

    /// Whether the ring has no sensors.
    pub fn is_empty(&self) -> bool {
        self.mounts.is_empty()
    }

    /// The bearings in degrees, rounded to 1e-9° (`[0, 30, ..., 330]` for the default ring).
    pub fn bearings_deg(&self) -> Vec<f64> {
        self.mounts
            .iter()
            .map(|m| rad_to_clean_deg(m.bearing_rad))
            .collect()
    }

    /// Checks that every mount is finite with a non-negative offset.
    pub fn validate(&self) -> Result<(), SonarError> {
        for (index, m) in self.mounts.iter().enumerate() {
            if !m.bearing_rad.is_finite() || !m.offset_cm.is_finite() || m.offset_cm < 0.0 {
                return Err(SonarError::Mount {
                    index: index as u32,
                    bearing_rad: m.bearing_rad,
                    offset_cm: m.offset_cm,
                });
            }
        }
        Ok(())
    }
}

/// An invalid sonar model or ring.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SonarError {
    #[error("sonar {field}: expected a finite number, found {value}")]
    NotFinite { field: &'static str, value: f64 },
    #[error("sonar {field}: expected a value >= 0, found {value}")]
    Negative { field: &'static str, value: f64 },
    #[error("sonar beam_width_deg: expected 0 to 180 degrees, found {beam_width_deg}")]
    BeamWidth { beam_width_deg: f64 },
    #[error("sonar rays_per_beam: expected 1 to {max}, found {rays_per_beam}")]
    RaysPerBeam { rays_per_beam: u32, max: u32 },
    #[error(
        "sonar range: expected max_range_cm > min_range_cm, found min {min_range_cm}, max {max_range_cm}"
    )]
    RangeOrder {
        min_range_cm: f64,
        max_range_cm: f64,
    },
    #[error(
        "sonar critical_angle_deg: expected more than 0 and at most 90 degrees, found {critical_angle_deg}"
    )]
    CriticalAngle { critical_angle_deg: f64 },
    #[error("sonar {field}: expected a probability in [0, 1], found {value}")]
    Probability { field: &'static str, value: f64 },
    #[error(
        "sonar mount {index}: expected a finite bearing and a finite offset >= 0, found bearing {bearing_rad} rad, offset {offset_cm} cm"
    )]
    Mount {
        index: u32,
        bearing_rad: f64,
        offset_cm: f64,
    },
}

/// The sensor's physics (see the module docs). Every parameter is public; the defaults are the
/// paper's sensor with mild noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SonarModel {
    /// Full width of the beam cone, degrees. Default 30.
    pub beam_width_deg: f64,
    /// Rays sampled evenly across the cone, both edges included (1 = the axis only). Default 7.
    pub rays_per_beam: u32,
    /// Longest range, also the reading without an echo, cm. Default 250 (the paper's sensor).
    pub max_range_cm: f64,
    /// Shortest range; nearer echoes read this, cm. Default 0.
    pub min_range_cm: f64,
    /// Largest angle between the beam axis and a surface normal that still echoes, degrees.
    /// Default 20 (the paper's sensor).
    pub critical_angle_deg: f64,
    /// One specular bounce for unfaced surfaces (false, longer ranges). Default false.
    pub multipath: bool,
    /// Constant part of the noise standard deviation, cm. Default 1.
    pub noise_const_cm: f64,
    /// Part of the noise standard deviation proportional to the range. Default 0.01 (1 %).
    pub noise_proportional: f64,
    /// Probability that a reading is lost (reads max range). Default 0.002.
    pub dropout_probability: f64,
    /// Vertices (wall ends, corners) inside the cone echo up to this range, cm; 0 turns edge
    /// echoes off. Default 150.
    pub edge_echo_range_cm: f64,
}

impl Default for SonarModel {
    fn default() -> Self {
        Self {
            beam_width_deg: 30.0,
            rays_per_beam: 7,
            max_range_cm: 250.0,
            min_range_cm: 0.0,
            critical_angle_deg: 20.0,
            multipath: false,
            noise_const_cm: 1.0,
            noise_proportional: 0.01,
            dropout_probability: 0.002,
            edge_echo_range_cm: 150.0,
        }
    }
}

/// The exact echo of one sensor, before noise and clamping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Echo {
    /// The echo's range (`d1` direct, `d1 + d2` multipath), cm.
    pub range_cm: f64,
    /// Which ray of the cone returned it (0 = the clockwise edge; `u32::MAX` for an edge echo).
    pub ray: u32,
    /// Where the returning path last met a surface (world frame).
    pub hit_in_world: DVec2,
    /// For a multipath echo, where the ray was reflected first (world frame).
    pub bounce_in_world: Option<DVec2>,
}

/// One sensor's origin and beam axis in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    pub origin_in_world: DVec2,
    /// Unit vector along the beam axis.
    pub axis_in_world: DVec2,
}

/// Rotates `v` by the angle whose cosine and sine are `(c, s)`.
#[inline]
fn rotate(v: DVec2, c: f64, s: f64) -> DVec2 {
    DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// What a scan computes once for all its beams: the fan's trigonometry, the cone's half-angle,
/// the sensors' bearings and the buffers of the per-beam candidate gather. One is kept per thread
/// and reused by every scan ([`with_scan_setup`]); the trigonometry is recomputed only when the
/// model's angles change (so it is the very same bits as computing it afresh).
struct ScanSetup {
    /// The parameters the trigonometry was computed from: the bits of `beam_width_deg` and
    /// `critical_angle_deg`, and `rays_per_beam`.
    key: (u64, u64, u32),
    fan: RayFan,
    cos_critical: f64,
    /// Cosine and sine of half the beam width.
    cos_half: f64,
    sin_half: f64,
    candidates: FanCandidates,
    /// The vertices near the current pose ([`SonarModel::vertices_near`]).
    vertices: Vec<DVec2>,
    /// Per ring position, the bits of the last bearing seen there and its cosine and sine.
    bearings: Vec<(u64, f64, f64)>,
}

impl ScanSetup {
    fn key(model: &SonarModel) -> (u64, u64, u32) {
        (
            model.beam_width_deg.to_bits(),
            model.critical_angle_deg.to_bits(),
            model.rays_per_beam,
        )
    }

    fn new(model: &SonarModel) -> Self {
        let half = 0.5 * model.beam_width_deg.to_radians();
        Self {
            key: Self::key(model),
            fan: RayFan::new(model),
            cos_critical: libm::cos(model.critical_angle_deg.to_radians()),
            cos_half: libm::cos(half),
            sin_half: libm::sin(half),
            candidates: FanCandidates::default(),
            vertices: Vec::new(),
            bearings: Vec::new(),
        }
    }

    /// Makes the trigonometry that of `model` (keeping the buffers).
    fn refresh(&mut self, model: &SonarModel) {
        if self.key != Self::key(model) {
            let fresh = Self::new(model);
            self.key = fresh.key;
            self.fan = fresh.fan;
            self.cos_critical = fresh.cos_critical;
            self.cos_half = fresh.cos_half;
            self.sin_half = fresh.sin_half;
        }
    }

    /// `(cos, sin)` of the bearing of the sensor at ring position `i` (computed when it differs
    /// from the last bearing seen there).
    fn bearing_cos_sin(&mut self, i: usize, bearing_rad: f64) -> (f64, f64) {
        if self.bearings.len() <= i {
            self.bearings
                .resize(i + 1, (f64::NAN.to_bits(), f64::NAN, f64::NAN));
        }
        let slot = &mut self.bearings[i];
        if slot.0 != bearing_rad.to_bits() {
            *slot = (
                bearing_rad.to_bits(),
                libm::cos(bearing_rad),
                libm::sin(bearing_rad),
            );
        }
        (slot.1, slot.2)
    }
}

std::thread_local! {
    static SCAN_SETUP: std::cell::RefCell<Option<ScanSetup>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with this thread's [`ScanSetup`], made current for `model` (a fresh one if it is
/// already in use further up the stack).
fn with_scan_setup<R>(model: &SonarModel, f: impl FnOnce(&mut ScanSetup) -> R) -> R {
    SCAN_SETUP.with(|cell| match cell.try_borrow_mut() {
        Ok(mut slot) => {
            let setup = slot.get_or_insert_with(|| ScanSetup::new(model));
            setup.refresh(model);
            f(setup)
        }
        Err(_) => f(&mut ScanSetup::new(model)),
    })
}

/// The cosines and sines of a model's ray offsets, computed once per scan.
struct RayFan {
    small: [(f64, f64); 16],
    len: usize,
    /// Offsets when there are more than fit in `small` (computed per ray).
    first_rad: f64,
    step_rad: f64,
}

impl RayFan {
    fn new(model: &SonarModel) -> Self {
        let len = model.rays_per_beam.clamp(1, MAX_RAYS_PER_BEAM) as usize;
        let width = model.beam_width_deg.to_radians();
        let (first_rad, step_rad) = if len > 1 {
            (-0.5 * width, width / (len - 1) as f64)
        } else {
            (0.0, 0.0)
        };
        let mut small = [(1.0, 0.0); 16];
        if len <= small.len() {
            for (i, cs) in small.iter_mut().enumerate().take(len) {
                let a = first_rad + i as f64 * step_rad;
                *cs = (libm::cos(a), libm::sin(a));
            }
        }
        Self {
            small,
            len,
            first_rad,
            step_rad,
        }
    }

    fn cos_sin(&self, i: usize) -> (f64, f64) {
        if self.len <= self.small.len() {
            self.small[i]
        } else {
            let a = self.first_rad + i as f64 * self.step_rad;
            (libm::cos(a), libm::sin(a))
        }
    }
}

impl SonarModel {
    /// Checks every parameter: finite numbers, non-negative ranges and noise, `max > min`,
    /// beam width in `[0, 180]`, 1 to [`MAX_RAYS_PER_BEAM`] rays, critical angle in `(0, 90]`,
    /// dropout probability in `[0, 1]`.
    pub fn validate(&self) -> Result<(), SonarError> {
        let finite = [
            ("beam_width_deg", self.beam_width_deg),
            ("max_range_cm", self.max_range_cm),
            ("min_range_cm", self.min_range_cm),
            ("critical_angle_deg", self.critical_angle_deg),
            ("noise_const_cm", self.noise_const_cm),
            ("noise_proportional", self.noise_proportional),
            ("dropout_probability", self.dropout_probability),
            ("edge_echo_range_cm", self.edge_echo_range_cm),
        ];
        for (field, value) in finite {
            if !value.is_finite() {
                return Err(SonarError::NotFinite { field, value });
            }
        }
        let non_negative = [
            ("min_range_cm", self.min_range_cm),
            ("noise_const_cm", self.noise_const_cm),
            ("noise_proportional", self.noise_proportional),
            ("edge_echo_range_cm", self.edge_echo_range_cm),
        ];
        for (field, value) in non_negative {
            if value < 0.0 {
                return Err(SonarError::Negative { field, value });
            }
        }
        if !(0.0..=180.0).contains(&self.beam_width_deg) {
            return Err(SonarError::BeamWidth {
                beam_width_deg: self.beam_width_deg,
            });
        }
        if !(1..=MAX_RAYS_PER_BEAM).contains(&self.rays_per_beam) {
            return Err(SonarError::RaysPerBeam {
                rays_per_beam: self.rays_per_beam,
                max: MAX_RAYS_PER_BEAM,
            });
        }
        if self.max_range_cm <= self.min_range_cm {
            return Err(SonarError::RangeOrder {
                min_range_cm: self.min_range_cm,
                max_range_cm: self.max_range_cm,
            });
        }
        if !(self.critical_angle_deg > 0.0 && self.critical_angle_deg <= 90.0) {
            return Err(SonarError::CriticalAngle {
                critical_angle_deg: self.critical_angle_deg,
            });
        }
        if !(0.0..=1.0).contains(&self.dropout_probability) {
            return Err(SonarError::Probability {
                field: "dropout_probability",
                value: self.dropout_probability,
            });
        }
        Ok(())
    }

    /// The ray offsets from the beam axis, radians, clockwise edge first.
    pub fn ray_offsets_rad(&self) -> Vec<f64> {
        let fan = RayFan::new(self);
        (0..fan.len)
            .map(|i| fan.first_rad + i as f64 * fan.step_rad)
            .collect()
    }

    /// Where sensor `mount` sits and points when the robot is at `pose` (world frame).
    pub fn beam(mount: &SonarMount, pose: &Pose) -> Beam {
        let (ch, sh) = (libm::cos(pose.heading_rad), libm::sin(pose.heading_rad));
        Self::beam_with(mount, pose, ch, sh)
    }

    fn beam_with(mount: &SonarMount, pose: &Pose, ch: f64, sh: f64) -> Beam {
        let (cb, sb) = (libm::cos(mount.bearing_rad), libm::sin(mount.bearing_rad));
        Self::beam_from(mount, (cb, sb), pose, ch, sh)
    }

    /// [`SonarModel::beam_with`] given the cosine and sine of the mount's bearing.
    fn beam_from(mount: &SonarMount, (cb, sb): (f64, f64), pose: &Pose, ch: f64, sh: f64) -> Beam {
        let axis = rotate(DVec2::new(cb, sb), ch, sh);
        Beam {
            origin_in_world: pose.position() + axis * mount.offset_cm,
            axis_in_world: axis,
        }
    }

    /// The rays of sensor `mount`'s cone at `pose`: `(origin, unit direction)` in the world frame,
    /// clockwise edge first (for drawing cones; the model casts exactly these).
    pub fn beam_rays(&self, mount: &SonarMount, pose: &Pose) -> Vec<(DVec2, DVec2)> {
        let beam = Self::beam(mount, pose);
        let fan = RayFan::new(self);
        (0..fan.len)
            .map(|i| {
                let (c, s) = fan.cos_sin(i);
                (beam.origin_in_world, rotate(beam.axis_in_world, c, s))
            })
            .collect()
    }

    /// The exact echo of sensor `mount` at `pose` (no noise, no clamping), or `None` if nothing
    /// returns within max range.
    pub fn echo(&self, mount: &SonarMount, index: &SegmentIndex, pose: &Pose) -> Option<Echo> {
        let (ch, sh) = (libm::cos(pose.heading_rad), libm::sin(pose.heading_rad));
        let beam = Self::beam_with(mount, pose, ch, sh);
        let mut setup = ScanSetup::new(self);
        let mut vertices = Vec::new();
        self.vertices_near(index, pose, &mut vertices, &mut setup.candidates);
        self.nearest_echo(&beam, &mut setup, &vertices, index)
    }

    /// The nearer of the beam's surface echo and its edge echo.
    ///
    /// Every ray of the beam (the cone's rays and the lines of sight to vertices) starts at the
    /// sensor and stays inside the cone and the max range, so the segments they can hit are
    /// gathered once per beam and each ray is tested against those alone
    /// ([`SegmentIndex::cast_among`], the same result as [`SegmentIndex::cast`]).
    fn nearest_echo(
        &self,
        beam: &Beam,
        setup: &mut ScanSetup,
        vertices: &[DVec2],
        index: &SegmentIndex,
    ) -> Option<Echo> {
        let axis = beam.axis_in_world;
        let (c, s) = (setup.cos_half, setup.sin_half);
        index.gather_fan(
            beam.origin_in_world,
            rotate(axis, c, -s),
            rotate(axis, c, s),
            self.max_range_cm,
            &mut setup.candidates,
        );
        let setup = &*setup;
        self.echo_of_beam(beam, setup, index)
            .into_iter()
            .chain(self.edge_echo(beam, setup, vertices, index))
            .min_by(|a, b| a.range_cm.total_cmp(&b.range_cm))
    }

    /// Segment endpoints that could echo for a robot at `pose` (within edge range of any sensor).
    fn vertices_near(
        &self,
        index: &SegmentIndex,
        pose: &Pose,
        out: &mut Vec<DVec2>,
        scratch: &mut FanCandidates,
    ) {
        out.clear();
        if self.edge_echo_range_cm > 0.0 {
            // Sensors sit on the body rim; 100 cm covers any sane ring offset.
            let reach = self.edge_echo_range_cm.min(self.max_range_cm) + 100.0;
            index.endpoints_near_with(pose.position(), reach, out, scratch);
        }
    }

    /// The nearest vertex inside the cone, in range and in line of sight.
    fn edge_echo(
        &self,
        beam: &Beam,
        setup: &ScanSetup,
        vertices: &[DVec2],
        index: &SegmentIndex,
    ) -> Option<Echo> {
        let cos_half = setup.cos_half;
        let limit = self.edge_echo_range_cm.min(self.max_range_cm);
        let mut best: Option<Echo> = None;
        for &v in vertices {
            let d = v - beam.origin_in_world;
            let dist = d.length();
            if dist <= 1e-9 || dist > limit || best.is_some_and(|b| b.range_cm <= dist) {
                continue;
            }
            let dir = d / dist;
            if dir.dot(beam.axis_in_world) < cos_half {
                continue;
            }
            // In line of sight when nothing is hit clearly before the vertex itself.
            let occluded = index
                .cast_among(&setup.candidates, beam.origin_in_world, dir, dist - 1e-3)
                .is_some_and(|h| h.point.distance(v) > 1e-3);
            if !occluded {
                best = Some(Echo {
                    range_cm: dist,
                    ray: u32::MAX,
                    hit_in_world: v,
                    bounce_in_world: None,
                });
            }
        }
        best
    }

    fn echo_of_beam(&self, beam: &Beam, setup: &ScanSetup, index: &SegmentIndex) -> Option<Echo> {
        let (fan, cos_critical) = (&setup.fan, setup.cos_critical);
        let max = self.max_range_cm;
        let mut best: Option<Echo> = None;
        for i in 0..fan.len {
            let (c, s) = fan.cos_sin(i);
            let dir = rotate(beam.axis_in_world, c, s);
            let limit = best.map_or(max, |b| b.range_cm.min(max));
            let Some(hit) = index.cast_among(&setup.candidates, beam.origin_in_world, dir, limit)
            else {
                continue;
            };
            let candidate = if hit.cos_incidence(beam.axis_in_world) >= cos_critical {
                Some(Echo {
                    range_cm: hit.distance_cm,
                    ray: i as u32,
                    hit_in_world: hit.point,
                    bounce_in_world: None,
                })
            } else if self.multipath {
                let n = hit.normal;
                let reflected = dir - n * (2.0 * dir.dot(n));
                let budget = limit - hit.distance_cm;
                let from = hit.point + n * REFLECTION_LIFT_CM;
                index
                    .cast(from, reflected, budget)
                    .filter(|h2| h2.cos_incidence(reflected) >= cos_critical)
                    .map(|h2| Echo {
                        range_cm: (hit.distance_cm + h2.distance_cm).min(max),
                        ray: i as u32,
                        hit_in_world: h2.point,
                        bounce_in_world: Some(hit.point),
                    })
            } else {
                None
            };
            if let Some(e) = candidate {
                if best.is_none_or(|b| e.range_cm < b.range_cm) {
                    best = Some(e);
                }
            }
        }
        best
    }

    /// Clamps a range to `[min_range_cm, max_range_cm]` (never panics, even on a bad model).
    fn clamp_range(&self, r: f64) -> f64 {
        r.max(self.min_range_cm).min(self.max_range_cm)
    }

    /// The exact model: for each sensor of `ring` (in order) its echo range clamped to
    /// `[min_range_cm, max_range_cm]`, or max range without an echo. `out_cm` has one entry per
    /// sensor (`ring.len()`); extra entries are left alone.
    pub fn scan_noiseless(
        &self,
        ring: &SonarRing,
        index: &SegmentIndex,
        pose: &Pose,
        out_cm: &mut [f64],
    ) {
        debug_assert_eq!(out_cm.len(), ring.len(), "one output per sensor");
        let (ch, sh) = (libm::cos(pose.heading_rad), libm::sin(pose.heading_rad));
        with_scan_setup(self, |setup| {
            let mut vertices = std::mem::take(&mut setup.vertices);
            self.vertices_near(index, pose, &mut vertices, &mut setup.candidates);
            for (i, (mount, out)) in ring.mounts.iter().zip(out_cm.iter_mut()).enumerate() {
                let bearing = setup.bearing_cos_sin(i, mount.bearing_rad);
                let beam = Self::beam_from(mount, bearing, pose, ch, sh);
                let echo = self.nearest_echo(&beam, setup, &vertices, index);
                *out = match echo {
                    Some(e) => self.clamp_range(e.range_cm),
                    None => self.max_range_cm,
                };
            }
            setup.vertices = vertices;
        });
    }

    /// A noisy scan: the exact model plus Gaussian noise and dropouts, drawing from `rng` in the
    /// fixed order described in the module docs. `out_cm` has one entry per sensor
    /// (`ring.len()`); extra entries are left alone.
    pub fn scan(
        &self,
        ring: &SonarRing,
        index: &SegmentIndex,
        pose: &Pose,
        rng: &mut SimRng,
        out_cm: &mut [f64],
    ) {
        debug_assert_eq!(out_cm.len(), ring.len(), "one output per sensor");
        let (ch, sh) = (libm::cos(pose.heading_rad), libm::sin(pose.heading_rad));
        with_scan_setup(self, |setup| {
            let mut vertices = std::mem::take(&mut setup.vertices);
            self.vertices_near(index, pose, &mut vertices, &mut setup.candidates);
            for (i, (mount, out)) in ring.mounts.iter().zip(out_cm.iter_mut()).enumerate() {
                let dropped = rng.uniform() < self.dropout_probability;
                let bearing = setup.bearing_cos_sin(i, mount.bearing_rad);
                let beam = Self::beam_from(mount, bearing, pose, ch, sh);
                let echo = self.nearest_echo(&beam, setup, &vertices, index);
                let reading = match echo {
                    Some(e) => {
                        let z = rng.normal();
                        let sd = self.noise_const_cm + self.noise_proportional * e.range_cm;
                        self.clamp_range(e.range_cm + sd * z)
                    }
                    None => self.max_range_cm,
                };
                *out = if dropped { self.max_range_cm } else { reading };
            }
            setup.vertices = vertices;
        });
    }
}

#[cfg(test)]
mod tests;
