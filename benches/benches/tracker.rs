//! One `Tracker::step` on the host: a ring of 100, 300 or 1000 fire points, the UAV on the fire
//! line seeing part of it, and 1 or 2 teammates on the datalink (teams of 2 and 3). Each
//! iteration is the next second, so the every-Δk work (history, advance, resample) is averaged
//! in. Run with `cargo bench -p firetrack-benches --bench tracker`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use firetrack_benches::tracker::Scene;
use firetrack_core::tracker::Tracker;
use std::hint::black_box;

fn tracker_step(c: &mut Criterion) {
    println!("size_of::<Tracker<1024, 3>>() = {} bytes", std::mem::size_of::<Tracker<1024, 3>>());
    let mut group = c.benchmark_group("tracker_step");
    for team in [2usize, 3] {
        for n in [100usize, 300, 1000] {
            group.bench_function(BenchmarkId::new(format!("team{team}"), n), |b| {
                let mut scene = Scene::new(team, n);
                b.iter(|| black_box(scene.fly_second()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, tracker_step);
criterion_main!(benches);
