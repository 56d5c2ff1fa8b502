//! Host timing of the core's building blocks. Run with `cargo bench -p firetrack-benches`.

use criterion::{Criterion, criterion_group, criterion_main};
use firetrack_core::camera::FootprintSpec;
use firetrack_core::uav::{Control, Limits, Model, State};
use firetrack_core::{Vec2, math};
use std::hint::black_box;

fn uav_and_camera(c: &mut Criterion) {
    let model = Model::new(Limits::CHAPTER_3, 1.0).unwrap();
    let state = State { position: Vec2::new(4000.0, 5000.0), speed_m_s: 18.0, heading_rad: 0.3 };
    let control = Control { accel_m_s2: 3.0, bank_rad: 0.2 };
    c.bench_function("uav::Model::step", |b| b.iter(|| model.step(black_box(&state), black_box(control))));

    let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
    let points: Vec<Vec2> = (0..1000)
        .map(|i| Vec2::new(3500.0 + (i % 40) as f32 * 25.0, 4500.0 + (i / 40) as f32 * 40.0))
        .collect();
    c.bench_function("camera: 1000 points in footprint", |b| {
        b.iter(|| {
            let view = fp.at(black_box(&state));
            points.iter().filter(|p| view.contains(**p)).count()
        })
    });
    c.bench_function("math::sin_cos", |b| b.iter(|| math::sin_cos(black_box(1.234))));
}

criterion_group!(benches, uav_and_camera);
criterion_main!(benches);
