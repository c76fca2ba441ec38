//! Ray-cast and sonar-scan throughput on two seeded synthetic worlds.
//!
//! - `corr.json`: the bundled `worlds/corridors.json` (rays start in its free space).
//! - `corridors`: a 5 × 5 grid of 3 m blocks with 1.5 m corridors inside a 24 m square (104 walls).
//! - `boxes5000`: 1000 random boxes and 996 random short walls over 50 m × 50 m (5,000 walls);
//!   far more cluttered than any bundled world.
//! - `tiled5000`: `worlds/corridors.json` tiled 16 × 12 times in a border (5,000 walls over
//!   224 m × 156 m; rays start in the copies' free space).
//!
//! `cast/*` casts rays of the sonar's 250 cm range from random points at least 20 cm from every
//! wall (elements = rays); `scan/*` runs the default 12-sensor, 7-ray model at random poses
//! (elements = scans, 84 rays each). Target: at least 20 M rays/s on one core on both worlds.

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use sonarmap_core::geom::{DVec2, Segment, SegmentIndex};
use sonarmap_core::rng::SimRng;
use sonarmap_core::robot::{Pose, SonarModel, SonarRing};
use sonarmap_core::world::World;
use std::hint::black_box;

fn rect(segs: &mut Vec<Segment>, x0: f64, y0: f64, x1: f64, y1: f64) {
    segs.push(Segment::from_coords(x0, y0, x1, y0));
    segs.push(Segment::from_coords(x1, y0, x1, y1));
    segs.push(Segment::from_coords(x1, y1, x0, y1));
    segs.push(Segment::from_coords(x0, y1, x0, y0));
}

fn corridors() -> SegmentIndex {
    let mut segs = Vec::new();
    let (corridor, block) = (150.0, 300.0);
    let pitch = corridor + block;
    let side = corridor + 5.0 * pitch;
    rect(&mut segs, 0.0, 0.0, side, side);
    for i in 0..5 {
        for j in 0..5 {
            let x = corridor + i as f64 * pitch;
            let y = corridor + j as f64 * pitch;
            rect(&mut segs, x, y, x + block, y + block);
        }
    }
    SegmentIndex::new(segs)
}

fn boxes5000() -> SegmentIndex {
    let mut rng = SimRng::seed_from_u64(5000);
    let side = 5000.0;
    let mut segs = Vec::new();
    rect(&mut segs, 0.0, 0.0, side, side);
    for _ in 0..1000 {
        let (w, h) = (
            rng.uniform_range(20.0, 120.0),
            rng.uniform_range(20.0, 120.0),
        );
        let x = rng.uniform_range(0.0, side - w);
        let y = rng.uniform_range(0.0, side - h);
        rect(&mut segs, x, y, x + w, y + h);
    }
    while segs.len() < 5000 {
        let a = DVec2::new(rng.uniform_range(0.0, side), rng.uniform_range(0.0, side));
        let angle = rng.uniform_range(0.0, std::f64::consts::TAU);
        let len = rng.uniform_range(10.0, 100.0);
        let b = a + DVec2::new(libm::cos(angle), libm::sin(angle)) * len;
        segs.push(Segment::new(a, b.clamp(DVec2::ZERO, DVec2::splat(side))));
    }
    SegmentIndex::new(segs)
}

/// A benchmark world: its index, and for a world file its free space (where rays start),
/// repeated every `tile` cm when the world is tiled.
struct BenchWorld {
    name: &'static str,
    index: SegmentIndex,
    world: Option<World>,
    tile: Option<DVec2>,
}

/// `worlds/corridors.json` tiled 16 × 12 times (4,992 walls) inside a border of 8 walls: 5,000
/// walls with the density of the bundled world, so that its casts cost what they cost there
/// if the index does not slow down with the number of walls. Returns the walls and the tile
/// pitch.
fn tiled5000(world: &World) -> (Vec<Segment>, DVec2) {
    let (lo, hi) = world.index().bounds();
    let pitch = hi + DVec2::splat(100.0) - lo.min(DVec2::ZERO);
    let mut segs = Vec::new();
    for i in 0..16 {
        for j in 0..12 {
            let off = DVec2::new(i as f64, j as f64) * pitch;
            for s in world.index().segments() {
                segs.push(Segment::new(s.a + off, s.b + off));
            }
        }
    }
    // The border, each side in two halves.
    let (w, h) = (16.0 * pitch.x, 12.0 * pitch.y);
    let corners = [
        DVec2::new(0.0, 0.0),
        DVec2::new(w / 2.0, 0.0),
        DVec2::new(w, 0.0),
        DVec2::new(w, h / 2.0),
        DVec2::new(w, h),
        DVec2::new(w / 2.0, h),
        DVec2::new(0.0, h),
        DVec2::new(0.0, h / 2.0),
    ];
    for k in 0..8 {
        segs.push(Segment::new(corners[k], corners[(k + 1) % 8]));
    }
    (segs, pitch)
}

/// `n` random points at least `clearance` from every wall, inside the world's bounds (and, for a
/// world file, in its free space reachable from the start).
fn free_points(bw: &BenchWorld, n: usize, clearance: f64, seed: u64) -> Vec<DVec2> {
    let index = &bw.index;
    let mut rng = SimRng::seed_from_u64(seed);
    let (lo, hi) = index.bounds();
    let mut pts = Vec::with_capacity(n);
    while pts.len() < n {
        let p = DVec2::new(rng.uniform_range(lo.x, hi.x), rng.uniform_range(lo.y, hi.y));
        let local = match bw.tile {
            Some(t) => p - (p / t).floor() * t,
            None => p,
        };
        let free = bw
            .world
            .as_ref()
            .is_none_or(|w| w.free_space().contains(local));
        if free && index.nearest_distance(p, clearance).is_none() {
            pts.push(p);
        }
    }
    pts
}

fn rays(bw: &BenchWorld, n: usize, seed: u64) -> Vec<(DVec2, DVec2)> {
    let mut rng = SimRng::seed_from_u64(seed ^ 0xa5a5);
    free_points(bw, n, 20.0, seed)
        .into_iter()
        .map(|p| {
            let a = rng.uniform_range(0.0, std::f64::consts::TAU);
            (p, DVec2::new(libm::cos(a), libm::sin(a)))
        })
        .collect()
}

/// The bundled `worlds/corridors.json` (the world), the synthetic grid, boxes5000 and
/// tiled5000.
fn worlds() -> Vec<BenchWorld> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/corridors.json");
    let text = std::fs::read_to_string(path).expect("worlds/corridors.json");
    let world = World::from_json(&text).expect("corridors.json parses");
    let (tiled, pitch) = tiled5000(&world);
    vec![
        BenchWorld {
            name: "corr.json",
            index: world.index().clone(),
            world: Some(world.clone()),
            tile: None,
        },
        BenchWorld {
            name: "corridors",
            index: corridors(),
            world: None,
            tile: None,
        },
        BenchWorld {
            name: "boxes5000",
            index: boxes5000(),
            world: None,
            tile: None,
        },
        BenchWorld {
            name: "tiled5000",
            index: SegmentIndex::new(tiled),
            world: Some(world),
            tile: Some(pitch),
        },
    ]
}

fn bench_cast(c: &mut Criterion) {
    const RANGE_CM: f64 = 250.0;
    let mut group = c.benchmark_group("cast");
    group.throughput(Throughput::Elements(RAYS as u64));
    for bw in worlds() {
        let (name, index) = (bw.name, &bw.index);
        let rays = rays(&bw, RAYS, 7);
        let hits = rays
            .iter()
            .filter(|(o, d)| index.cast(*o, *d, RANGE_CM).is_some())
            .count();
        eprintln!("{name}: {index:?}");
        eprintln!("{name}: {hits}/{RAYS} rays hit within {RANGE_CM} cm");
        group.bench_with_input(BenchmarkId::new("grid", name), &rays, |b, rays| {
            b.iter(|| {
                let mut sum = 0.0;
                for &(o, d) in rays {
                    if let Some(h) = index.cast(black_box(o), black_box(d), RANGE_CM) {
                        sum += h.distance_cm;
                    }
                }
                sum
            })
        });
        group.bench_with_input(
            BenchmarkId::new("grid_unlimited", name),
            &rays,
            |b, rays| {
                b.iter(|| {
                    let mut sum = 0.0;
                    for &(o, d) in rays {
                        if let Some(h) = index.cast(black_box(o), black_box(d), f64::INFINITY) {
                            sum += h.distance_cm;
                        }
                    }
                    sum
                })
            },
        );
        if (50..=200).contains(&index.len()) {
            group.bench_with_input(BenchmarkId::new("brute", name), &rays, |b, rays| {
                b.iter(|| {
                    let mut sum = 0.0;
                    for &(o, d) in rays {
                        if let Some(h) = index.cast_brute(black_box(o), black_box(d), RANGE_CM) {
                            sum += h.distance_cm;
                        }
                    }
                    sum
                })
            });
        }
    }
    group.finish();
}

fn bench_scan(c: &mut Criterion) {
    const POSES: usize = 256;
    let ring = SonarRing::default_ring(20.0);
    let model = SonarModel::default();
    let mut group = c.benchmark_group("scan");
    group.throughput(Throughput::Elements(POSES as u64));
    for bw in worlds() {
        let (name, index) = (bw.name, &bw.index);
        let mut rng = SimRng::seed_from_u64(11);
        let poses: Vec<Pose> = free_points(&bw, POSES, 20.0, 3)
            .into_iter()
            .map(|p| Pose::new(p.x, p.y, rng.uniform_range(-3.2, 3.2)))
            .collect();
        group.bench_with_input(
            BenchmarkId::new("default_model", name),
            &poses,
            |b, poses| {
                let mut rng = SimRng::seed_from_u64(1);
                let mut out = [0.0; 12];
                b.iter(|| {
                    let mut sum = 0.0;
                    for pose in poses {
                        model.scan(&ring, index, black_box(pose), &mut rng, &mut out);
                        sum += out[0];
                    }
                    sum
                })
            },
        );
    }
    group.finish();
}

/// CPU time of the calling thread (ns), from `/proc/thread-self/schedstat` (Linux only).
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Runs `f` (which does `per_call` elements of work) until at least 0.5 s of thread CPU time has
/// passed and returns elements per CPU second.
fn per_cpu_second(per_call: usize, mut f: impl FnMut() -> f64) -> Option<f64> {
    let mut sink = 0.0;
    for _ in 0..3 {
        sink += f();
    }
    let start = thread_cpu_ns()?;
    let mut calls = 0u64;
    let mut now = start;
    while now - start < 500_000_000 {
        for _ in 0..8 {
            sink += f();
        }
        calls += 8;
        now = thread_cpu_ns()?;
    }
    black_box(sink);
    Some((calls * per_call as u64) as f64 / ((now - start) as f64 * 1e-9))
}

/// Rays per throughput figure (criterion groups and the CPU-time summary).
const RAYS: usize = 4096;

/// The same figures as the criterion groups, measured in thread CPU time rather than wall time
/// (so they mean something on a busy machine). Printed before criterion runs.
fn cpu_time_summary() {
    if thread_cpu_ns().is_none() {
        eprintln!("(no /proc/thread-self/schedstat: CPU-time summary skipped)");
        return;
    }
    eprintln!("CPU-time throughput (one thread):");
    let ring = SonarRing::default_ring(20.0);
    let model = SonarModel::default();
    for bw in worlds() {
        let (name, index) = (bw.name, &bw.index);
        let rays = rays(&bw, RAYS, 7);
        let cast = |range: f64| {
            per_cpu_second(RAYS, || {
                let mut sum = 0.0;
                for &(o, d) in &rays {
                    if let Some(h) = index.cast(black_box(o), black_box(d), range) {
                        sum += h.distance_cm;
                    }
                }
                sum
            })
            .unwrap_or(0.0)
        };
        let (r250, rinf) = (cast(250.0), cast(f64::INFINITY));
        eprintln!(
            "  {name:>9}: cast 250 cm {:6.2} M rays/s, unlimited {:6.2} M rays/s",
            r250 * 1e-6,
            rinf * 1e-6
        );
        if (50..=200).contains(&index.len()) {
            brute_force_summary(name, index, &rays);
        }
        scan_summary(&bw, &ring, &model);
    }
}

/// Calibration figures on `rays`: brute force over the first 50 walls (the room and 11.5
/// blocks), the textbook brute-force loop over them, and brute force over every wall.
fn brute_force_summary(name: &str, index: &SegmentIndex, rays: &[(DVec2, DVec2)]) {
    // A calibration figure: brute force over the first 50 walls (the room and 11.5
    // blocks), the same rays.
    let first50 = SegmentIndex::new(index.segments()[..50].to_vec());
    let brute50 = per_cpu_second(RAYS, || {
        let mut sum = 0.0;
        for &(o, d) in rays {
            if let Some(h) = first50.cast_brute(black_box(o), black_box(d), 250.0) {
                sum += h.distance_cm;
            }
        }
        sum
    })
    .unwrap_or(0.0);
    eprintln!(
        "  {name:>9}: brute force over 50 walls, 250 cm {:6.2} M rays/s",
        brute50 * 1e-6
    );
    // The issue's calibration ("a compiled brute-force loop reaches about 6.6 million
    // here with 50 walls"): the textbook loop, two divisions per wall, no tolerances.
    let walls: Vec<[f64; 4]> = index.segments()[..50]
        .iter()
        .map(|s| [s.a.x, s.a.y, s.b.x - s.a.x, s.b.y - s.a.y])
        .collect();
    let plain50 = per_cpu_second(RAYS, || {
        let mut sum = 0.0;
        for &(o, d) in rays {
            let (o, d) = (black_box(o), black_box(d));
            let mut best = 250.0f64;
            for &[ax, ay, ex, ey] in &walls {
                let den = d.x * ey - d.y * ex;
                let (qx, qy) = (ax - o.x, ay - o.y);
                let t = (qx * ey - qy * ex) / den;
                let u = (qx * d.y - qy * d.x) / den;
                if t >= 0.0 && t < best && (0.0..=1.0).contains(&u) {
                    best = t;
                }
            }
            sum += best;
        }
        sum
    })
    .unwrap_or(0.0);
    eprintln!(
        "  {name:>9}: plain brute-force loop over 50 walls (calibration) {:6.2} M rays/s",
        plain50 * 1e-6
    );
    let brute = per_cpu_second(RAYS, || {
        let mut sum = 0.0;
        for &(o, d) in rays {
            if let Some(h) = index.cast_brute(black_box(o), black_box(d), 250.0) {
                sum += h.distance_cm;
            }
        }
        sum
    })
    .unwrap_or(0.0);
    eprintln!(
        "  {name:>9}: brute force 250 cm {:6.2} M rays/s",
        brute * 1e-6
    );
}

/// Scans per CPU second of the default ring at 256 free poses of `bw`.
fn scan_summary(bw: &BenchWorld, ring: &SonarRing, model: &SonarModel) {
    let (name, index) = (bw.name, &bw.index);
    let mut rng = SimRng::seed_from_u64(11);
    let poses: Vec<Pose> = free_points(bw, 256, 20.0, 3)
        .into_iter()
        .map(|p| Pose::new(p.x, p.y, rng.uniform_range(-3.2, 3.2)))
        .collect();
    let mut out = [0.0; 12];
    let mut scan_rng = SimRng::seed_from_u64(1);
    let scans = per_cpu_second(poses.len(), || {
        for pose in &poses {
            model.scan(ring, index, black_box(pose), &mut scan_rng, &mut out);
        }
        out[0]
    })
    .unwrap_or(0.0);
    eprintln!(
        "  {name:>9}: scan {:8.0} scans/s ({:5.2} M rays/s at 84 rays a scan)",
        scans,
        scans * 84.0 * 1e-6
    );
}

criterion_group!(benches, bench_cast, bench_scan);

/// `SONARMAP_BENCH_PASSES=N [SONARMAP_BENCH_WORLD=name] [SONARMAP_BENCH_WHAT=cast|scan|brute]
/// [SONARMAP_BENCH_RANGE=cm]`:
/// run N passes of one workload, print their rate in thread CPU time, and exit; for counting
/// instructions under `valgrind --tool=cachegrind` (run with two values of N and take the
/// difference), or for comparing two builds quickly.
fn fixed_passes() -> bool {
    let Some(passes) = std::env::var("SONARMAP_BENCH_PASSES")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return false;
    };
    let only = std::env::var("SONARMAP_BENCH_WORLD").ok();
    let what = std::env::var("SONARMAP_BENCH_WHAT").unwrap_or_default();
    let (scan, brute) = (what == "scan", what == "brute");
    // `SONARMAP_BENCH_RANGE=cm` (default 250) for the casts.
    let range: f64 = std::env::var("SONARMAP_BENCH_RANGE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(250.0);
    let ring = SonarRing::default_ring(20.0);
    let model = SonarModel::default();
    for bw in worlds() {
        let (name, index) = (bw.name, &bw.index);
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let rays = rays(&bw, 4096, 7);
        let mut sum = 0.0;
        let mut out = [0.0; 12];
        let mut rng = SimRng::seed_from_u64(1);
        // The first cast builds the lists: not timed.
        sum += index
            .cast(rays[0].0, rays[0].1, range)
            .map_or(0.0, |h| h.distance_cm);
        let start = thread_cpu_ns();
        for _ in 0..passes {
            if scan {
                for &(o, d) in rays.iter().take(256) {
                    let pose = Pose::new(o.x, o.y, libm::atan2(d.y, d.x));
                    model.scan(&ring, index, black_box(&pose), &mut rng, &mut out);
                    sum += out[0];
                }
            } else if brute {
                for &(o, d) in &rays {
                    if let Some(h) = index.cast_brute(black_box(o), black_box(d), 250.0) {
                        sum += h.distance_cm;
                    }
                }
            } else {
                for &(o, d) in &rays {
                    if let Some(h) = index.cast(black_box(o), black_box(d), range) {
                        sum += h.distance_cm;
                    }
                }
            }
        }
        // Thread CPU time of the passes (not of building the world and the rays).
        if let (Some(t0), Some(t1)) = (start, thread_cpu_ns()) {
            let per_pass = if scan { 256.0 * 84.0 } else { 4096.0 };
            let rate = f64::from(passes) * per_pass / ((t1 - t0) as f64 * 1e-9);
            eprintln!("{name}: {:.2} M rays/s (thread CPU time)", rate * 1e-6);
        }
        eprintln!("{name}: {passes} passes, checksum {sum}");
    }
    true
}

fn main() {
    if fixed_passes() {
        return;
    }
    cpu_time_summary();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
