//! Criterion bench of exploration: 300 sequences (1,200 snapshots, 900 moves) on the bundled
//! corridor world, seeded. Run with `cargo bench -p sonarmap-core --bench explore`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sonarmap_core::explore::{explore, ExploreParams, RobotConfig};
use sonarmap_core::world::World;
use std::hint::black_box;

fn bench_explore(c: &mut Criterion) {
    let text = include_str!("../../worlds/corridors.json");
    let world = match World::from_json(text) {
        Ok(w) => w,
        Err(e) => panic!("corridors.json: {e}"),
    };
    let params = ExploreParams {
        sequences: 300,
        ..ExploreParams::default()
    };
    let mut g = c.benchmark_group("explore");
    g.throughput(Throughput::Elements(300));
    g.bench_function("corridors_300_sequences", |b| {
        b.iter(|| {
            black_box(explore(&world, RobotConfig::default(), params.clone(), 7).map(|r| r.1))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_explore);
criterion_main!(benches);
