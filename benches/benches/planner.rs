//! Planning-step timing (one UAV, a ring of targets, H = 10, constant-work mode) and VFL-FE.
//! Run with `cargo bench -p firetrack-benches --bench planner`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use firetrack_benches::planner::{Scene, ring};
use firetrack_core::camera::FootprintSpec;
use std::hint::black_box;

fn planning_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_step");
    for n in [100usize, 300, 1000] {
        let scene = Scene::new(n);
        group.bench_function(BenchmarkId::new("prepare+plan", n), |b| {
            let mut planner = Scene::planner();
            b.iter(|| black_box(scene.plan(&mut planner)))
        });
        group.bench_function(BenchmarkId::new("prepare", n), |b| b.iter(|| black_box(scene.prepare())));
    }
    group.finish();
}

fn vfl_fe(c: &mut Criterion) {
    let targets = ring(1000);
    let mut out = targets.clone();
    let half_short = FootprintSpec::DISSERTATION.footprint().unwrap().half_short_side_m();
    c.bench_function("reduce::reduce 1000 points, S = 100", |b| {
        b.iter(|| black_box(firetrack_core::reduce::reduce(black_box(&targets), 100, half_short, &mut out)))
    });
}

criterion_group!(benches, planning_step, vfl_fe);
criterion_main!(benches);
