//! Line segments and the exact ray-segment intersection every query is built on.

use glam::DVec2;

/// Extra parameter slack at both ends of a segment when a ray is tested against it, so a ray
/// through the shared corner of two walls cannot slip between them through rounding
/// (about 1e-9 of the segment length: 1e-6 cm on a 10 m wall).
pub(crate) const END_SLACK: f64 = 1e-9;

/// Distance from the ray's line below which a segment parallel to the ray counts as lying on it
/// (cm).
pub(crate) const COLLINEAR_TOLERANCE_CM: f64 = 1e-9;

/// A straight wall piece from `a` to `b` (world frame, cm).
///
/// A segment with `a == b` is *degenerate*: it behaves as a point obstacle (rays must pass exactly
/// through it to hit it, discs touch it as a point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub a: DVec2,
    pub b: DVec2,
}

impl Segment {
    /// The segment from `a` to `b`.
    pub fn new(a: DVec2, b: DVec2) -> Self {
        Self { a, b }
    }

    /// The segment from `(ax, ay)` to `(bx, by)`.
    pub fn from_coords(ax: f64, ay: f64, bx: f64, by: f64) -> Self {
        Self::new(DVec2::new(ax, ay), DVec2::new(bx, by))
    }

    /// Length in cm.
    pub fn length(&self) -> f64 {
        (self.b - self.a).length()
    }

    /// `b - a`.
    pub fn direction(&self) -> DVec2 {
        self.b - self.a
    }

    /// The unit normal on the left of `a -> b` (the direction rotated by +90°).
    /// A degenerate segment has no normal and returns [`DVec2::ZERO`].
    pub fn unit_normal(&self) -> DVec2 {
        let d = self.b - self.a;
        let len = d.length();
        if len > 0.0 {
            d.perp() / len
        } else {
            DVec2::ZERO
        }
    }

    /// The point of the segment nearest to `p`.
    pub fn closest_point(&self, p: DVec2) -> DVec2 {
        closest_point_ad(self.a, self.b - self.a, p)
    }

    /// Euclidean distance from `p` to the segment (cm).
    pub fn distance_to_point(&self, p: DVec2) -> f64 {
        (p - self.closest_point(p)).length()
    }

    /// Whether both end points are finite.
    pub fn is_finite(&self) -> bool {
        self.a.is_finite() && self.b.is_finite()
    }
}

/// A ray's nearest hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance from the ray origin to the hit point along the ray (cm).
    pub distance_cm: f64,
    /// The hit point (world frame).
    pub point: DVec2,
    /// Index of the hit segment in [`crate::geom::SegmentIndex::segments`].
    pub segment: u32,
    /// Unit normal of the hit segment, oriented towards the ray origin (`normal · dir <= 0`), so
    /// the angle of incidence is the angle between `-dir` and `normal`. For a degenerate (point)
    /// segment this is `-dir`.
    pub normal: DVec2,
}

impl RayHit {
    /// The hit at distance `t` along `origin + t * dir_unit` on segment number `segment`, whose
    /// [`Segment::unit_normal`] is `unit_normal`.
    pub(crate) fn new(
        origin: DVec2,
        dir_unit: DVec2,
        t: f64,
        unit_normal: DVec2,
        segment: u32,
    ) -> Self {
        let mut normal = unit_normal;
        if normal == DVec2::ZERO {
            normal = -dir_unit;
        } else if normal.dot(dir_unit) > 0.0 {
            normal = -normal;
        }
        Self {
            distance_cm: t,
            point: origin + dir_unit * t,
            segment,
            normal,
        }
    }

    /// Cosine of the angle between the surface normal and the direction back to the origin of a
    /// ray travelling along `dir_unit` (1 = head-on, 0 = grazing).
    pub fn cos_incidence(&self, dir_unit: DVec2) -> f64 {
        -self.normal.dot(dir_unit)
    }
}

/// Exact parametric intersection of the ray `origin + t * dir_unit` (`t >= 0`) with `seg`:
/// the distance `t` to the first point of the segment on the ray, or `None`.
///
/// - Crossing: `t` where the ray meets the segment's line, if the meeting point lies on the
///   segment (its ends extended by a relative 1e-9 so shared corners are watertight).
/// - Parallel: no hit, unless the segment lies on the ray's line (within 1e-9 cm); then `t` is the
///   distance to its nearer end (0 if the origin lies on the segment). A degenerate segment is hit
///   only if it lies on the ray.
/// - Non-finite input gives `None`.
pub fn ray_segment(origin: DVec2, dir_unit: DVec2, seg: &Segment) -> Option<f64> {
    let (a, d) = ray_data(seg.a, seg.b - seg.a);
    let t = ray_t(origin, dir_unit, a, d);
    (t < f64::INFINITY).then_some(t)
}

/// The segment `a + s d` as the ray test sees it: both ends pushed out by [`END_SLACK`] of its
/// length, so the test itself checks `0 <= u <= 1`.
#[inline]
pub(crate) fn ray_data(a: DVec2, d: DVec2) -> (DVec2, DVec2) {
    (a - d * END_SLACK, d * (1.0 + 2.0 * END_SLACK))
}

/// The kernel of [`ray_segment`] on a segment given as start `a` and direction `d` (already
/// through [`ray_data`]): the distance to the hit, or `+inf` for a miss. Every cast in the crate
/// goes through this one function, so the grid and the brute-force reference compute
/// bit-identical distances.
#[inline(always)]
pub(crate) fn ray_t(origin: DVec2, dir: DVec2, a: DVec2, d: DVec2) -> f64 {
    let (ax, ay) = (a.x - origin.x, a.y - origin.y);
    let denom = dir.x * d.y - dir.y * d.x;
    let t_num = ax * d.y - ay * d.x;
    let u_num = ax * dir.y - ay * dir.x;
    // t = t_num / denom and u = u_num / denom; the range tests are done on the numerators after
    // normalising the sign (exact), with no branch on the (random) sign. NaN fails every test.
    let sign = 1.0f64.copysign(denom);
    let (tn, un, den) = (t_num * sign, u_num * sign, denom * sign);
    let inside = (tn >= 0.0) & (un >= 0.0) & (un <= den);
    if den == 0.0 {
        return ray_t_parallel(dir, DVec2::new(ax, ay), d, u_num);
    }
    // The quotient is taken for a miss too and dropped by a mask, not a branch: whether a
    // candidate is hit is a coin toss, which a branch would mispredict (a division costs less:
    // this made casts 3-12 % faster; see `docs/reproduce.md`). The one branch left, the
    // parallel case, is rare.
    let q = tn / den;
    let keep = (inside as u64).wrapping_neg();
    f64::from_bits((q.to_bits() & keep) | (f64::INFINITY.to_bits() & !keep))
}

/// The parallel case of [`ray_t`] (inlined: a call would make the hot loop spill registers).
#[inline(always)]
fn ray_t_parallel(dir: DVec2, ao: DVec2, d: DVec2, u_num: f64) -> f64 {
    // `u_num` is the signed distance of `a` from the ray's line (dir is a unit vector).
    if u_num.is_nan() || u_num.abs() > COLLINEAR_TOLERANCE_CM {
        return f64::INFINITY;
    }
    let t0 = ao.dot(dir);
    let t1 = (ao + d).dot(dir);
    let (lo, hi) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if hi >= 0.0 {
        lo.max(0.0)
    } else {
        f64::INFINITY
    }
}

/// Closest point to `p` on the segment `a + s d`, `s` in `[0, 1]`.
#[inline(always)]
pub(crate) fn closest_point_ad(a: DVec2, d: DVec2, p: DVec2) -> DVec2 {
    let dd = d.dot(d);
    if dd > 0.0 {
        let s = ((p - a).dot(d) / dd).clamp(0.0, 1.0);
        a + d * s
    } else {
        a
    }
}

/// Distance from `p` to the segment `a + s d`, `s` in `[0, 1]`.
#[inline(always)]
pub(crate) fn distance_ad(a: DVec2, d: DVec2, p: DVec2) -> f64 {
    (p - closest_point_ad(a, d, p)).length()
}

/// How far a disc of `radius` centred at `from` moves along the unit `dir` before it touches the
/// segment `a + s d` (the first `t >= 0` with distance `== radius`), ignoring any limit; `None` if
/// it never does. The caller handles the disc overlapping at the start (`Some(0.0)` is returned
/// when the start distance is below `radius`).
pub(crate) fn sweep_disc_segment(
    from: DVec2,
    dir: DVec2,
    radius: f64,
    a: DVec2,
    d: DVec2,
) -> Option<f64> {
    if distance_ad(a, d, from) < radius {
        return Some(0.0);
    }
    let mut best: Option<f64> = None;
    let mut take = |t: f64| {
        if t >= 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    // The body: the two lines parallel to the segment at distance `radius`.
    let len = d.length();
    if len > 0.0 {
        let n = d.perp() / len;
        let mut h0 = n.dot(from - a);
        let mut closing = n.dot(dir);
        if h0 < 0.0 {
            h0 = -h0;
            closing = -closing;
        }
        // The centre approaches the line when `closing < 0`.
        if closing < 0.0 && h0 >= radius {
            let t = (h0 - radius) / -closing;
            let c = from + dir * t;
            let s = (c - a).dot(d) / (len * len);
            if (0.0..=1.0).contains(&s) {
                take(t);
            }
        }
    }
    // The two end caps: circles of `radius` around each end point.
    for e in [a, a + d] {
        let f = from - e;
        let b = f.dot(dir);
        let c = f.dot(f) - radius * radius;
        let disc = b * b - c;
        if b < 0.0 && disc >= 0.0 {
            take((-b - disc.sqrt()).max(0.0));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn length_normal_and_closest_point() {
        let s = Segment::from_coords(0.0, 0.0, 10.0, 0.0);
        assert_eq!(s.length(), 10.0);
        assert_eq!(s.unit_normal(), v(0.0, 1.0));
        assert_eq!(s.closest_point(v(3.0, 4.0)), v(3.0, 0.0));
        assert_eq!(s.closest_point(v(-3.0, 4.0)), v(0.0, 0.0));
        assert_eq!(s.distance_to_point(v(13.0, 4.0)), 5.0);
        let p = Segment::from_coords(1.0, 1.0, 1.0, 1.0);
        assert_eq!(p.unit_normal(), DVec2::ZERO);
        assert_eq!(p.distance_to_point(v(4.0, 5.0)), 5.0);
    }

    #[test]
    fn ray_hits_a_perpendicular_wall() {
        let s = Segment::from_coords(10.0, -5.0, 10.0, 5.0);
        assert_eq!(ray_segment(v(0.0, 0.0), v(1.0, 0.0), &s), Some(10.0));
        assert_eq!(ray_segment(v(0.0, 0.0), v(-1.0, 0.0), &s), None);
        assert_eq!(ray_segment(v(0.0, 6.0), v(1.0, 0.0), &s), None);
        // Through an end point.
        assert_eq!(ray_segment(v(0.0, 5.0), v(1.0, 0.0), &s), Some(10.0));
        // A 45° ray: hits at (10, 10 * tan 45°) = (10, 10)? No, the wall ends at y = 5.
        let d = v(1.0, 1.0).normalize();
        assert_eq!(ray_segment(v(0.0, 0.0), d, &s), None);
        let t = ray_segment(v(0.0, -5.0), d, &s);
        assert!(t.is_some_and(|t| (t - 10.0 * 2f64.sqrt()).abs() < 1e-12));
    }

    #[test]
    fn parallel_and_collinear_rays() {
        // Collinear hits are at the segment's near end, which the ray test sees pushed out by
        // END_SLACK of the length (1e-8 cm here).
        let near = |t: Option<f64>, want: f64| t.is_some_and(|t| (t - want).abs() < 1e-7);
        let s = Segment::from_coords(10.0, 0.0, 20.0, 0.0);
        assert_eq!(ray_segment(v(0.0, 1.0), v(1.0, 0.0), &s), None);
        assert!(near(ray_segment(v(0.0, 0.0), v(1.0, 0.0), &s), 10.0));
        assert_eq!(ray_segment(v(15.0, 0.0), v(1.0, 0.0), &s), Some(0.0));
        assert_eq!(ray_segment(v(25.0, 0.0), v(1.0, 0.0), &s), None);
        assert!(near(ray_segment(v(25.0, 0.0), v(-1.0, 0.0), &s), 5.0));
        let p = Segment::from_coords(5.0, 0.0, 5.0, 0.0);
        assert_eq!(ray_segment(v(0.0, 0.0), v(1.0, 0.0), &p), Some(5.0));
        assert_eq!(ray_segment(v(0.0, 0.1), v(1.0, 0.0), &p), None);
        let nan = Segment::from_coords(f64::NAN, 0.0, 1.0, 1.0);
        assert_eq!(ray_segment(v(0.0, 0.0), v(1.0, 0.0), &nan), None);
    }

    #[test]
    fn hit_normal_faces_the_origin() {
        let s = Segment::from_coords(10.0, -5.0, 10.0, 5.0);
        let dir = v(1.0, 0.0);
        let h = RayHit::new(v(0.0, 0.0), dir, 10.0, s.unit_normal(), 0);
        assert_eq!(h.normal, v(-1.0, 0.0));
        assert_eq!(h.cos_incidence(dir), 1.0);
        let r = Segment::from_coords(10.0, 5.0, 10.0, -5.0);
        assert_eq!(
            RayHit::new(v(0.0, 0.0), dir, 10.0, r.unit_normal(), 0).normal,
            v(-1.0, 0.0)
        );
    }

    #[test]
    fn disc_sweeps_against_body_and_caps() {
        let a = v(10.0, -5.0);
        let d = v(0.0, 10.0);
        // Head-on into the body: centre stops at x = 8.
        let t = sweep_disc_segment(v(0.0, 0.0), v(1.0, 0.0), 2.0, a, d);
        assert_eq!(t, Some(8.0));
        // Passing above the top end at height 6: touches the cap at (10, 5) when the
        // horizontal offset is sqrt(4 - 1).
        let t = sweep_disc_segment(v(0.0, 6.0), v(1.0, 0.0), 2.0, a, d);
        assert!(t.is_some_and(|t| (t - (10.0 - 3f64.sqrt())).abs() < 1e-12));
        // Passing well clear.
        assert_eq!(
            sweep_disc_segment(v(0.0, 8.0), v(1.0, 0.0), 2.0, a, d),
            None
        );
        // Moving away.
        assert_eq!(
            sweep_disc_segment(v(0.0, 0.0), v(-1.0, 0.0), 2.0, a, d),
            None
        );
        // Overlapping at the start.
        assert_eq!(
            sweep_disc_segment(v(9.0, 0.0), v(-1.0, 0.0), 2.0, a, d),
            Some(0.0)
        );
    }
}
