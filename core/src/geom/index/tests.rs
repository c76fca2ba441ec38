//! Tests of the spatial index: each query against its brute-force reference.

use super::*;
use proptest::prelude::*;

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

fn square_room(side: f64) -> Vec<Segment> {
    vec![
        Segment::from_coords(0.0, 0.0, side, 0.0),
        Segment::from_coords(side, 0.0, side, side),
        Segment::from_coords(side, side, 0.0, side),
        Segment::from_coords(0.0, side, 0.0, 0.0),
    ]
}

#[test]
fn casts_inside_a_square_room() {
    let idx = SegmentIndex::new(square_room(100.0));
    let h = idx.cast(v(30.0, 40.0), v(1.0, 0.0), 1000.0);
    let h = h.expect("hits the east wall");
    assert_eq!(h.distance_cm, 70.0);
    assert_eq!(h.segment, 1);
    assert_eq!(h.point, v(100.0, 40.0));
    assert_eq!(h.normal, v(-1.0, 0.0));
    let h = idx.cast(v(30.0, 40.0), v(0.0, -1.0), 1000.0);
    assert_eq!(h.map(|h| (h.distance_cm, h.segment)), Some((40.0, 0)));
    // Out of range.
    assert!(idx.cast(v(30.0, 40.0), v(1.0, 0.0), 69.0).is_none());
    // From outside, through the room.
    let h = idx.cast(v(-50.0, 50.0), v(1.0, 0.0), 1000.0);
    assert_eq!(h.map(|h| (h.distance_cm, h.segment)), Some((50.0, 3)));
    // Missing the room.
    assert!(idx.cast(v(-50.0, 150.0), v(1.0, 0.0), 1000.0).is_none());
    // Into the corner: both walls at the same distance, the lower index wins.
    let d = v(1.0, 1.0).normalize();
    let h = idx.cast(v(50.0, 50.0), d, 1000.0).expect("corner");
    assert!((h.distance_cm - 50.0 * 2f64.sqrt()).abs() < 1e-9);
    assert_eq!(Some(h), idx.cast_brute(v(50.0, 50.0), d, 1000.0));
}

#[test]
fn empty_and_non_finite_segments_are_ignored() {
    let idx = SegmentIndex::new(Vec::new());
    assert!(idx.cast(v(0.0, 0.0), v(1.0, 0.0), 10.0).is_none());
    assert_eq!(idx.nearest_distance(v(0.0, 0.0), f64::INFINITY), None);
    assert_eq!(idx.sweep_circle(v(0.0, 0.0), v(1.0, 0.0), 10.0, 1.0), 10.0);
    assert_eq!(idx.bounds(), (DVec2::ZERO, DVec2::ZERO));
    let idx = SegmentIndex::new(vec![
        Segment::from_coords(f64::NAN, 0.0, 1.0, 0.0),
        Segment::from_coords(10.0, -1.0, 10.0, 1.0),
    ]);
    let h = idx.cast(v(0.0, 0.0), v(1.0, 0.0), 100.0);
    assert_eq!(h.map(|h| h.segment), Some(1));
    assert_eq!(idx.bounds(), (v(10.0, -1.0), v(10.0, 1.0)));
}

#[test]
fn endpoints_near_equals_brute_force() {
    let mut rng = crate::rng::SimRng::seed_from_u64(4);
    let segs: Vec<Segment> = (0..300)
        .map(|_| {
            let a = v(
                rng.uniform_range(0.0, 2000.0),
                rng.uniform_range(0.0, 2000.0),
            );
            a_to(
                a,
                v(
                    rng.uniform_range(-80.0, 80.0),
                    rng.uniform_range(-80.0, 80.0),
                ),
            )
        })
        .collect();
    let index = SegmentIndex::new(segs.clone());
    let mut got = Vec::new();
    for _ in 0..200 {
        let p = v(
            rng.uniform_range(-100.0, 2100.0),
            rng.uniform_range(-100.0, 2100.0),
        );
        let r = rng.uniform_range(0.0, 400.0);
        index.endpoints_near(p, r, &mut got);
        let mut want: Vec<DVec2> = segs
            .iter()
            .flat_map(|s| [s.a, s.b])
            .filter(|e| (*e - p).length_squared() <= r * r)
            .collect();
        want.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        want.dedup();
        assert_eq!(got, want, "p {p:?} r {r}");
    }
}

fn a_to(a: DVec2, d: DVec2) -> Segment {
    Segment::new(a, a + d)
}

#[test]
fn nearest_distance_and_blocking() {
    let idx = SegmentIndex::new(square_room(100.0));
    assert_eq!(
        idx.nearest_distance(v(30.0, 40.0), f64::INFINITY),
        Some(30.0)
    );
    assert_eq!(idx.nearest_distance(v(30.0, 40.0), 29.0), None);
    assert_eq!(
        idx.nearest_distance(v(-30.0, -40.0), f64::INFINITY),
        Some(50.0)
    );
    assert!(!idx.segment_blocked(v(10.0, 10.0), v(90.0, 90.0)));
    assert!(idx.segment_blocked(v(10.0, 10.0), v(110.0, 90.0)));
    assert!(idx.segment_blocked(v(50.0, 0.0), v(50.0, 0.0)));
    assert!(!idx.segment_blocked(v(50.0, 1.0), v(50.0, 1.0)));
}

#[test]
fn sweeps_a_disc_in_a_room() {
    let idx = SegmentIndex::new(square_room(100.0));
    assert_eq!(
        idx.sweep_circle(v(50.0, 50.0), v(1.0, 0.0), 100.0, 10.0),
        40.0
    );
    assert_eq!(
        idx.sweep_circle(v(50.0, 50.0), v(1.0, 0.0), 20.0, 10.0),
        20.0
    );
    assert_eq!(idx.sweep_circle(v(5.0, 50.0), v(1.0, 0.0), 20.0, 10.0), 0.0);
    // Sliding along a wall at exactly the radius does not count as contact.
    assert_eq!(
        idx.sweep_circle(v(50.0, 10.0), v(1.0, 0.0), 20.0, 10.0),
        20.0
    );
    // Towards a free-standing post: touches its end cap.
    let idx = SegmentIndex::new(vec![Segment::from_coords(100.0, 0.0, 100.0, -50.0)]);
    let t = idx.sweep_circle(v(0.0, 6.0), v(1.0, 0.0), 500.0, 10.0);
    assert!((t - (100.0 - 8.0)).abs() < 1e-12, "{t}");
}

#[test]
fn short_casts_go_through_the_sector_lists() {
    // A room with a pillar: the lists exist, hold entries, and a cast through them finds
    // the pillar in front of the far wall.
    let mut segs = square_room(600.0);
    segs.push(Segment::from_coords(300.0, 250.0, 300.0, 350.0));
    let idx = SegmentIndex::new(segs);
    let lists = idx.sectors().expect("sector lists for a small room");
    let (o, d) = (v(100.0, 300.0), v(1.0, 0.0));
    let list = lists.list(o, d).expect("a list for a ray inside the room");
    assert!(list.iter().any(|&[_, id]| id == 4), "{list:?}");
    let h = idx.cast(o, d, 250.0).expect("the pillar");
    assert_eq!((h.distance_cm, h.segment), (200.0, 4));
    assert_eq!(Some(h), idx.cast_brute(o, d, 250.0));
    // Beyond the lists' range the walk answers, the same way.
    let h = idx.cast(v(100.0, 100.0), d, 1000.0).expect("the east wall");
    assert_eq!((h.distance_cm, h.segment), (500.0, 1));
}

#[test]
fn long_lists_hand_over_to_the_walk() {
    // Twenty short walls east of the origin, 10 cm apart from 40 to 230 cm, alternately above
    // and below the x axis: the eastern lists of the origin's cell would hold more than eight
    // of them, so each is a single stop entry, and the casts walk the grid. Rays that pass
    // between the walls and rays that hit one must agree with the brute force.
    let mut segs = square_room(600.0);
    let base = v(100.0, 300.0);
    for i in 0..20 {
        let x = base.x + 40.0 + 10.0 * i as f64;
        let (y0, y1) = if i % 2 == 0 {
            (2.0, 12.0)
        } else {
            (-12.0, -2.0)
        };
        segs.push(Segment::from_coords(x, base.y + y0, x, base.y + y1));
    }
    let idx = SegmentIndex::new(segs);
    let lists = idx.sectors().expect("sector lists");
    let list = lists.list(base, v(1.0, 0.1).normalize()).expect("a list");
    assert_eq!(list[0], [0, super::super::sectors::STOP]);
    let (stop, _) = lists.lookup(base, v(1.0, 0.1).normalize()).expect("a list");
    assert!(stop, "the stop bit of a stop entry");
    let (mut walls, mut room) = (0, 0);
    for i in 0..=90 {
        let a = (i as f64 - 45.0).to_radians() * 0.5;
        let d = v(libm::cos(a), libm::sin(a));
        let want = idx.cast_brute(base, d, 250.0);
        assert_eq!(idx.cast(base, d, 250.0), want, "angle {a}");
        match want {
            Some(h) if h.segment >= 4 => walls += 1,
            _ => room += 1,
        }
    }
    assert!(
        walls > 0 && room > 0,
        "{walls} rays hit the short walls, {room} passed them"
    );
}

#[test]
fn cluttered_casts_take_the_short_walk_and_equal_brute_force() {
    // 400 random short walls in a 10 m room: most sector lists are long (stop entries), and
    // the grid's padding is deep enough for those casts to take the short walk at once. Random
    // rays, and rays from the walk grid's corners along the axes and diagonals (ties between
    // the boundaries of both axes), must agree with the brute force.
    let mut state = 0x5eed_u64;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut segs = square_room(1000.0);
    for _ in 0..400 {
        let a = v(rnd() * 1000.0, rnd() * 1000.0);
        let angle = rnd() * std::f64::consts::TAU;
        let len = 10.0 + 60.0 * rnd();
        segs.push(Segment::new(
            a,
            a + v(libm::cos(angle), libm::sin(angle)) * len,
        ));
    }
    let idx = SegmentIndex::new(segs);
    let sectors = idx.sector_data().expect("sector lists");
    assert!(sectors.stop_short, "{idx:?}");
    let mut stops = 0;
    for _ in 0..4000 {
        let o = v(rnd() * 1000.0, rnd() * 1000.0);
        let a = rnd() * std::f64::consts::TAU;
        let d = v(libm::cos(a), libm::sin(a));
        if let Some((stop, g)) = sectors.lists.lookup(o, d) {
            // The stop bit a cast reads says what the group says.
            assert_eq!(stop, g[0][1] == super::super::sectors::STOP, "{o:?} {d:?}");
            stops += u32::from(stop);
        }
        for m in [250.0, SECTOR_RANGE_CM * rnd()] {
            assert_eq!(
                idx.cast(o, d, m),
                idx.cast_brute(o, d, m),
                "{o:?} {d:?} {m}"
            );
        }
    }
    assert!(stops > 2000, "{stops} of 4000 casts hit a stop entry");
    let dirs = [
        v(1.0, 0.0),
        v(-1.0, 0.0),
        v(0.0, 1.0),
        v(0.0, -1.0),
        v(1.0, 1.0).normalize(),
        v(-1.0, 1.0).normalize(),
        v(1.0, -1.0).normalize(),
        v(-1.0, -1.0).normalize(),
    ];
    let n = (1000.0 / idx.cell_cm) as usize;
    for i in 0..n {
        for j in 0..n {
            let o = idx.lo + v(i as f64, j as f64) * idx.cell_cm;
            for d in dirs {
                let m = 250.0;
                assert_eq!(idx.cast(o, d, m), idx.cast_brute(o, d, m), "{o:?} {d:?}");
            }
        }
    }
}

#[test]
fn lists_longer_than_a_group_go_on_in_the_overflow() {
    // Six short walls north-east of the origin, 30 cm apart: the list of the origin's cell for
    // the first octant holds more of them than its group, so the group ends in a continuation.
    // Rays onto the far walls are answered from the overflow, and equal the brute force.
    use super::super::sectors::{CONT, GROUP, STOP};
    let mut segs = square_room(600.0);
    let base = v(100.0, 300.0);
    for i in 0..6 {
        let x = base.x + 40.0 + 30.0 * i as f64;
        segs.push(Segment::from_coords(x, base.y + 20.0, x, base.y + 30.0));
    }
    let idx = SegmentIndex::new(segs);
    let lists = idx.sectors().expect("sector lists");
    let group = lists.list(base, v(1.0, 0.1).normalize()).expect("a list");
    let [_, mark] = group[GROUP - 1];
    assert!(mark >= CONT && mark != STOP, "{group:?}");
    let far: Vec<u32> = lists.overflow(mark - CONT).iter().map(|e| e[1]).collect();
    let mut from_overflow = 0;
    for i in 0..=200 {
        let a = (i as f64 * 0.2).to_radians();
        let d = v(libm::cos(a), libm::sin(a));
        let want = idx.cast_brute(base, d, 250.0);
        assert_eq!(idx.cast(base, d, 250.0), want, "angle {a}");
        if want.is_some_and(|h| far.contains(&h.segment)) {
            from_overflow += 1;
        }
    }
    assert!(
        from_overflow > 0,
        "no ray hit a wall listed in the overflow: {far:?}"
    );
}

#[test]
fn grid_is_fine_enough_for_many_segments() {
    let segs: Vec<Segment> = (0..400)
        .map(|i| {
            let x = (i % 20) as f64 * 50.0;
            let y = (i / 20) as f64 * 50.0;
            Segment::from_coords(x, y, x + 20.0, y + 10.0)
        })
        .collect();
    let idx = SegmentIndex::new(segs);
    let (_, nx, ny) = idx.grid_shape();
    assert!(nx * ny >= 100, "{idx:?}");
}

/// A coordinate in `[0, 1000]`, often on a 50 cm lattice (cell boundaries, shared corners).
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![0.0..1000.0f64, (0..=20i32).prop_map(|k| k as f64 * 50.0)]
}

fn segment() -> impl Strategy<Value = Segment> {
    prop_oneof![
        6 => (coord(), coord(), coord(), coord())
            .prop_map(|(ax, ay, bx, by)| Segment::from_coords(ax, ay, bx, by)),
        3 => (coord(), coord(), -60.0..60.0f64, -60.0..60.0f64)
            .prop_map(|(ax, ay, dx, dy)| Segment::from_coords(ax, ay, ax + dx, ay + dy)),
        1 => (coord(), coord(), coord(), any::<bool>()).prop_map(|(a, b, c, vertical)| {
            if vertical {
                Segment::from_coords(a, b, a, c)
            } else {
                Segment::from_coords(b, a, c, a)
            }
        }),
    ]
}

fn direction() -> impl Strategy<Value = DVec2> {
    prop_oneof![
        4 => (0.0..std::f64::consts::TAU).prop_map(|a| v(libm::cos(a), libm::sin(a))),
        1 => prop::sample::select(vec![
            v(1.0, 0.0),
            v(-1.0, 0.0),
            v(0.0, 1.0),
            v(0.0, -1.0),
            v(1.0, 1.0).normalize(),
            v(-1.0, 1.0).normalize(),
        ]),
    ]
}

fn point() -> impl Strategy<Value = DVec2> {
    prop_oneof![
        4 => (-200.0..1200.0f64, -200.0..1200.0f64).prop_map(|(x, y)| v(x, y)),
        1 => (coord(), coord()).prop_map(|(x, y)| v(x, y)),
    ]
}

fn max_dist() -> impl Strategy<Value = f64> {
    prop_oneof![0.0..2000.0f64, Just(f64::INFINITY), Just(250.0)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn cast_equals_brute_force(
        segs in prop::collection::vec(segment(), 1..200),
        rays in prop::collection::vec((point(), direction(), max_dist()), 32),
    ) {
        let idx = SegmentIndex::new(segs);
        for (o, d, m) in rays {
            let g = idx.cast(o, d, m);
            let b = idx.cast_brute(o, d, m);
            prop_assert_eq!(g, b, "origin {:?} dir {:?} max {} in {:?}", o, d, m, idx);
        }
    }

    /// Short casts (the sector lists' rays) from points on, near and beside segments, along
    /// and across them, up to and just past the lists' range.
    #[test]
    fn short_casts_equal_brute_force(
        segs in prop::collection::vec(segment(), 1..120),
        rays in prop::collection::vec(
            (0..120usize, 0.0..=1.0f64, -3i32..=3, 0.0..1.0f64, 0..4u8, direction(), 0.0..1.0f64),
            48,
        ),
    ) {
        let idx = SegmentIndex::new(segs.clone());
        for (k, s, offset_exp, side, how, dir, frac) in rays {
            let seg = segs[k % segs.len()];
            let along = seg.b - seg.a;
            // A point of the segment, or 1e-5 to 1e5 cm to one side of it.
            let normal = DVec2::new(-along.y, along.x).normalize_or_zero();
            let off = if offset_exp == -3 { 0.0 } else { 10f64.powi(offset_exp * 2 - 1) };
            let o = seg.a + along * s + normal * off * (side * 2.0 - 1.0);
            let d = match how {
                0 => along.normalize_or(dir),
                1 => (seg.b - o).normalize_or(dir),
                _ => dir,
            };
            for m in [SECTOR_RANGE_CM * frac, SECTOR_RANGE_CM, SECTOR_RANGE_CM * 1.01, 250.0] {
                prop_assert_eq!(
                    idx.cast(o, d, m),
                    idx.cast_brute(o, d, m),
                    "origin {:?} dir {:?} max {} in {:?}", o, d, m, idx
                );
            }
        }
    }

    #[test]
    fn fan_casts_equal_grid_casts(
        segs in prop::collection::vec(segment(), 1..200),
        fans in prop::collection::vec(
            (point(), 0.0..std::f64::consts::TAU, 0.0..1.4f64, 0.0..400.0f64),
            8,
        ),
        offsets in prop::collection::vec((0.0..=1.0f64, 0.0..=1.1f64), 12),
    ) {
        let idx = SegmentIndex::new(segs);
        let mut cands = FanCandidates::default();
        for (o, heading, half, range) in fans {
            let axis = v(libm::cos(heading), libm::sin(heading));
            let rot = |a: f64| {
                let (c, s) = (libm::cos(a), libm::sin(a));
                v(c * axis.x - s * axis.y, s * axis.x + c * axis.y)
            };
            idx.gather_fan(o, rot(-half), rot(half), range, &mut cands);
            // Rays across the cone (both edges included) and a few just outside it, with
            // limits up to and beyond the gathered range.
            let mut rays = vec![(rot(-half), range), (rot(half), range), (axis, f64::INFINITY)];
            for &(f, l) in &offsets {
                rays.push((rot(-half + 2.0 * half * f), range * l));
                rays.push((rot(half + 1e-3 * f), range * l));
            }
            for (d, m) in rays {
                prop_assert_eq!(
                    idx.cast_among(&cands, o, d, m),
                    idx.cast(o, d, m),
                    "origin {:?} dir {:?} max {} fan {} +-{} range {}", o, d, m, heading, half, range
                );
            }
        }
    }

    #[test]
    fn nearest_distance_equals_brute_force(
        segs in prop::collection::vec(segment(), 1..200),
        queries in prop::collection::vec((point(), max_dist()), 32),
    ) {
        let idx = SegmentIndex::new(segs);
        for (p, m) in queries {
            prop_assert_eq!(idx.nearest_distance(p, m), idx.nearest_distance_brute(p, m));
        }
    }

    #[test]
    fn sweep_is_safe_tight_and_equals_brute_force(
        segs in prop::collection::vec(segment(), 1..200),
        sweeps in prop::collection::vec((point(), direction(), 0.0..400.0f64, 0.0..30.0f64), 16),
    ) {
        let idx = SegmentIndex::new(segs);
        for (from, dir, dist, radius) in sweeps {
            let t = idx.sweep_circle(from, dir, dist, radius);
            prop_assert_eq!(t, idx.sweep_circle_brute(from, dir, dist, radius));
            prop_assert!((0.0..=dist).contains(&t));
            let start = idx.nearest_distance_brute(from, f64::INFINITY).unwrap_or(f64::INFINITY);
            if start < radius {
                prop_assert_eq!(t, 0.0);
                continue;
            }
            // Safe: nowhere along the way does the disc overlap a segment.
            for k in 0..=64 {
                let c = from + dir * (t * k as f64 / 64.0);
                let gap = idx.nearest_distance_brute(c, f64::INFINITY).unwrap_or(f64::INFINITY);
                prop_assert!(gap >= radius - 1e-9, "overlap {} at {}/64 of {}", radius - gap, k, t);
            }
            // Tight: stopping short of `dist` means touching a segment.
            if t < dist {
                let c = from + dir * t;
                let gap = idx.nearest_distance_brute(c, f64::INFINITY).unwrap_or(f64::INFINITY);
                prop_assert!(gap <= radius + 1e-7, "gap {} above radius {}", gap, radius);
            }
        }
    }

    #[test]
    fn blocked_paths_agree_with_brute_force(
        segs in prop::collection::vec(segment(), 1..100),
        paths in prop::collection::vec((point(), point()), 32),
    ) {
        let idx = SegmentIndex::new(segs);
        for (a, b) in paths {
            let d = b - a;
            let len = d.length();
            let brute = if len == 0.0 {
                idx.nearest_distance_brute(a, 0.0).is_some()
            } else {
                idx.cast_brute(a, d / len, len).is_some()
            };
            prop_assert_eq!(idx.segment_blocked(a, b), brute);
        }
    }
}
