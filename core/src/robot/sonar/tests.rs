//! Tests of the sonar model: parameters and their files, the cone, multipath, dropout, seeding.

use super::*;
use crate::geom::Segment;
use proptest::prelude::*;

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// A long wall whose normal makes `incidence_deg` with the +x axis, at perpendicular distance
/// `dist` from (x0, 0).
fn tilted_wall(x0: f64, dist: f64, incidence_deg: f64) -> SegmentIndex {
    let a = incidence_deg.to_radians();
    let n = v(libm::cos(a), libm::sin(a));
    let foot = v(x0, 0.0) + n * dist;
    let along = n.perp();
    SegmentIndex::new(vec![Segment::new(
        foot - along * 1000.0,
        foot + along * 1000.0,
    )])
}

fn one_sensor() -> SonarRing {
    SonarRing::uniform(1, 0.0, 0.0, 20.0)
}

fn quiet() -> SonarModel {
    SonarModel {
        noise_const_cm: 0.0,
        noise_proportional: 0.0,
        dropout_probability: 0.0,
        ..SonarModel::default()
    }
}

/// A regular `sides`-gon of circumradius `r` around the origin.
fn polygon_room(sides: usize, r: f64) -> SegmentIndex {
    let p = |i: usize| {
        let a = std::f64::consts::TAU * i as f64 / sides as f64;
        v(r * libm::cos(a), r * libm::sin(a))
    };
    SegmentIndex::new((0..sides).map(|i| Segment::new(p(i), p(i + 1))).collect())
}

#[test]
fn defaults_are_valid_and_documented() {
    let m = SonarModel::default();
    assert_eq!(m.validate(), Ok(()));
    assert_eq!(m.beam_width_deg, 30.0);
    assert_eq!(m.rays_per_beam, 7);
    assert_eq!(m.max_range_cm, 250.0);
    assert_eq!(m.critical_angle_deg, 20.0);
    let ring = SonarRing::default_ring(20.0);
    assert_eq!(ring.len(), 12);
    let expected: Vec<f64> = (0..12).map(|i| i as f64 * 30.0).collect();
    assert_eq!(ring.bearings_deg(), expected);
    assert_eq!(ring.validate(), Ok(()));
    let offsets = m.ray_offsets_rad();
    assert_eq!(offsets.len(), 7);
    assert!((offsets[0] + 15f64.to_radians()).abs() < 1e-15);
    assert!((offsets[6] - 15f64.to_radians()).abs() < 1e-15);
}

#[test]
fn validation_rejects_bad_parameters() {
    let bad = |f: fn(&mut SonarModel)| {
        let mut m = SonarModel::default();
        f(&mut m);
        m.validate()
    };
    assert!(matches!(
        bad(|m| m.max_range_cm = f64::NAN),
        Err(SonarError::NotFinite {
            field: "max_range_cm",
            ..
        })
    ));
    assert!(matches!(
        bad(|m| m.noise_const_cm = -1.0),
        Err(SonarError::Negative {
            field: "noise_const_cm",
            ..
        })
    ));
    assert!(matches!(
        bad(|m| m.rays_per_beam = 0),
        Err(SonarError::RaysPerBeam {
            rays_per_beam: 0,
            ..
        })
    ));
    assert!(matches!(
        bad(|m| m.min_range_cm = 250.0),
        Err(SonarError::RangeOrder { .. })
    ));
    assert!(matches!(
        bad(|m| m.critical_angle_deg = 0.0),
        Err(SonarError::CriticalAngle { .. })
    ));
    assert!(matches!(
        bad(|m| m.critical_angle_deg = 91.0),
        Err(SonarError::CriticalAngle { .. })
    ));
    assert!(bad(|m| m.critical_angle_deg = 90.0).is_ok());
    assert!(matches!(
        bad(|m| m.beam_width_deg = 200.0),
        Err(SonarError::BeamWidth { .. })
    ));
    assert!(matches!(
        bad(|m| m.dropout_probability = 1.5),
        Err(SonarError::Probability { .. })
    ));
    let ring = SonarRing::uniform(2, 0.0, 1.0, -3.0);
    assert!(matches!(
        ring.validate(),
        Err(SonarError::Mount { index: 0, .. })
    ));
    let msg = bad(|m| m.rays_per_beam = 0).map_err(|e| e.to_string());
    assert_eq!(
        msg,
        Err("sonar rays_per_beam: expected 1 to 1024, found 0".to_string())
    );
}

#[test]
fn serde_round_trip_with_degrees_in_files() {
    let ring = SonarRing::default_ring(20.0);
    let json = serde_json::to_string(&ring).unwrap_or_default();
    assert!(json.contains("\"bearing_deg\":30.0"), "{json}");
    let back: SonarRing = serde_json::from_str(&json).unwrap_or(SonarRing { mounts: vec![] });
    assert_eq!(back, ring);
    let model = SonarModel {
        multipath: true,
        ..SonarModel::default()
    };
    let json = serde_json::to_string(&model).unwrap_or_default();
    let back: SonarModel = serde_json::from_str(&json).unwrap_or_default();
    assert_eq!(back, model);
    // Missing fields take their defaults; unknown fields are refused.
    let partial: Result<SonarModel, _> = serde_json::from_str(r#"{"max_range_cm": 300}"#);
    assert_eq!(partial.ok().map(|m| m.max_range_cm), Some(300.0));
    let typo: Result<SonarModel, _> = serde_json::from_str(r#"{"max_range": 300}"#);
    assert!(typo.is_err());
}

#[test]
fn wall_faced_at_10_degrees_returns_its_range() {
    // The sensor sits at (20, 0) facing +x; the wall's normal is 10° off the axis and its
    // foot is 80 cm from the sensor, exactly along the cone's +10° ray.
    let index = tilted_wall(20.0, 80.0, 10.0);
    let ring = one_sensor();
    let pose = Pose::new(0.0, 0.0, 0.0);
    let mut out = [0.0];
    quiet().scan_noiseless(&ring, &index, &pose, &mut out);
    assert!((out[0] - 80.0).abs() < 1e-9, "{out:?}");
    let echo = quiet().echo(&ring.mounts[0], &index, &pose);
    assert_eq!(echo.map(|e| e.ray), Some(5));
    // With the default noise: within 5 sd of the range, and unbiased on average.
    let model = SonarModel {
        dropout_probability: 0.0,
        ..SonarModel::default()
    };
    let mut rng = SimRng::seed_from_u64(10);
    let sd = 1.0 + 0.01 * 80.0;
    let mut sum = 0.0;
    for _ in 0..2000 {
        model.scan(&ring, &index, &pose, &mut rng, &mut out);
        assert!((out[0] - 80.0).abs() < 5.0 * sd, "{out:?}");
        sum += out[0];
    }
    assert!((sum / 2000.0 - 80.0).abs() < 0.2);
}

#[test]
fn wall_faced_at_30_degrees_is_silent_though_an_edge_ray_meets_it_at_15() {
    let index = tilted_wall(20.0, 80.0, 30.0);
    let ring = one_sensor();
    let pose = Pose::new(0.0, 0.0, 0.0);
    // The +15° edge ray does hit it, 15° off its normal.
    let rays = quiet().beam_rays(&ring.mounts[0], &pose);
    let (o, d) = rays[6];
    let hit = index.cast(o, d, 250.0);
    assert!(hit.is_some_and(|h| (h.cos_incidence(d) - libm::cos(15f64.to_radians())).abs() < 1e-9));
    let mut out = [0.0];
    quiet().scan_noiseless(&ring, &index, &pose, &mut out);
    assert_eq!(out[0], 250.0);
    let mut rng = SimRng::seed_from_u64(1);
    SonarModel::default().scan(&ring, &index, &pose, &mut rng, &mut out);
    assert_eq!(out[0], 250.0);
    // The critical angle is a sharp limit on the axis: 19° echoes, 21° does not.
    let mut at = |deg: f64| {
        quiet().scan_noiseless(&ring, &tilted_wall(20.0, 80.0, deg), &pose, &mut out);
        out[0]
    };
    assert!(at(19.0) < 81.0);
    assert_eq!(at(21.0), 250.0);
    assert!(at(-19.0) < 81.0);
    assert_eq!(at(-21.0), 250.0);
}

#[test]
fn nothing_in_range_reads_max_range() {
    let index = tilted_wall(20.0, 300.0, 0.0);
    let mut out = [0.0];
    quiet().scan_noiseless(&one_sensor(), &index, &Pose::new(0.0, 0.0, 0.0), &mut out);
    assert_eq!(out[0], 250.0);
    // Behind the sensor.
    let index = tilted_wall(20.0, 50.0, 0.0);
    quiet().scan_noiseless(
        &one_sensor(),
        &index,
        &Pose::new(0.0, 0.0, std::f64::consts::PI),
        &mut out,
    );
    assert_eq!(out[0], 250.0);
}

/// A mirror at 45° 100 cm ahead of the sensor and a reflector 80 cm above the mirror point.
fn mirror_world() -> SegmentIndex {
    SegmentIndex::new(vec![
        Segment::from_coords(50.0, -50.0, 150.0, 50.0),
        Segment::from_coords(50.0, 80.0, 150.0, 80.0),
    ])
}

#[test]
fn multipath_gives_a_longer_false_range() {
    let index = mirror_world();
    let ring = SonarRing::uniform(1, 0.0, 0.0, 0.0);
    let pose = Pose::new(0.0, 0.0, 0.0);
    let mut out = [0.0];
    quiet().scan_noiseless(&ring, &index, &pose, &mut out);
    assert_eq!(out[0], 250.0, "the mirror is faced at 45°: no direct echo");
    let model = SonarModel {
        multipath: true,
        ..quiet()
    };
    model.scan_noiseless(&ring, &index, &pose, &mut out);
    // The axis ray travels 100 to the mirror and 80 up to the reflector; an edge ray of the
    // cone may find a slightly shorter path, but the range is far beyond the true 100.
    assert!(out[0] > 150.0 && out[0] <= 180.0 + 1e-9, "{out:?}");
    let echo = model.echo(&ring.mounts[0], &index, &pose);
    assert!(echo.is_some_and(|e| e.bounce_in_world.is_some()));
    // The budget is the max range: with a 170 cm sensor the path is out of reach.
    let short = SonarModel {
        max_range_cm: 150.0,
        ..model.clone()
    };
    short.scan_noiseless(&ring, &index, &pose, &mut out);
    assert_eq!(out[0], 150.0);
    // A faced surface on the way is a direct echo and wins when nearer.
    let mut segs = index.segments().to_vec();
    segs.push(Segment::from_coords(40.0, -30.0, 40.0, 30.0));
    model.scan_noiseless(&ring, &SegmentIndex::new(segs), &pose, &mut out);
    assert!((out[0] - 40.0).abs() < 1e-9, "{out:?}");
}

#[test]
fn dropout_rate_is_as_configured() {
    let index = polygon_room(72, 100.0);
    let ring = SonarRing::default_ring(20.0);
    let model = SonarModel {
        dropout_probability: 0.05,
        ..SonarModel::default()
    };
    let pose = Pose::new(0.0, 0.0, 0.3);
    let mut exact = [0.0; 12];
    model.scan_noiseless(&ring, &index, &pose, &mut exact);
    assert!(exact.iter().all(|&r| r < 100.0), "{exact:?}");
    let mut rng = SimRng::seed_from_u64(5);
    let mut out = [0.0; 12];
    let mut dropped = 0;
    let scans = 5000;
    for _ in 0..scans {
        model.scan(&ring, &index, &pose, &mut rng, &mut out);
        dropped += out.iter().filter(|&&r| r == 250.0).count();
    }
    let rate = dropped as f64 / (scans * 12) as f64;
    assert!((rate - 0.05).abs() < 0.005, "{rate}");
}

#[test]
fn same_seed_same_readings() {
    let index = polygon_room(7, 180.0);
    let ring = SonarRing::default_ring(20.0);
    let model = SonarModel {
        multipath: true,
        dropout_probability: 0.1,
        ..SonarModel::default()
    };
    let run = |seed: u64| {
        let mut rng = SimRng::seed_from_u64(seed);
        let mut all = Vec::new();
        for k in 0..50 {
            let pose = Pose::new(k as f64 - 25.0, 10.0, k as f64 * 0.37);
            let mut out = [0.0; 12];
            model.scan(&ring, &index, &pose, &mut rng, &mut out);
            all.extend(out.map(f64::to_bits));
        }
        all
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

fn room_with_boxes() -> SegmentIndex {
    let mut segs = Vec::new();
    let mut rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        segs.push(Segment::from_coords(x0, y0, x1, y0));
        segs.push(Segment::from_coords(x1, y0, x1, y1));
        segs.push(Segment::from_coords(x1, y1, x0, y1));
        segs.push(Segment::from_coords(x0, y1, x0, y0));
    };
    rect(0.0, 0.0, 600.0, 400.0);
    rect(100.0, 100.0, 180.0, 160.0);
    rect(350.0, 220.0, 420.0, 330.0);
    segs.push(Segment::from_coords(250.0, 0.0, 300.0, 150.0));
    SegmentIndex::new(segs)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn readings_stay_within_range(
        x in -50.0..650.0f64,
        y in -50.0..450.0f64,
        heading in -7.0..7.0f64,
        seed in any::<u64>(),
        multipath in any::<bool>(),
        min_range in 0.0..30.0f64,
        noise in 0.0..20.0f64,
    ) {
        let index = room_with_boxes();
        let ring = SonarRing::default_ring(20.0);
        let model = SonarModel {
            multipath,
            min_range_cm: min_range,
            noise_const_cm: noise,
            dropout_probability: 0.1,
            ..SonarModel::default()
        };
        let pose = Pose::new(x, y, heading);
        let mut rng = SimRng::seed_from_u64(seed);
        let mut out = [f64::NAN; 12];
        model.scan(&ring, &index, &pose, &mut rng, &mut out);
        for r in out {
            prop_assert!(r.is_finite() && (min_range..=250.0).contains(&r), "{:?}", out);
        }
        model.scan_noiseless(&ring, &index, &pose, &mut out);
        for r in out {
            prop_assert!(r.is_finite() && (min_range..=250.0).contains(&r), "{:?}", out);
        }
    }
}
