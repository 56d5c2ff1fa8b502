//! One `Tracker::step` on the host: a ring of 100, 300 or 1000 fire points, the UAV on the fire
//! line seeing part of it, and 1 or 2 teammates on the datalink (teams of 2 and 3). Each
//! iteration is the next second, so the every-Δk work (history, advance, resample) is averaged
//! in. Run with `cargo bench -p firetrack-benches --bench tracker`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::link::Message;
use firetrack_core::map::Line;
use firetrack_core::tracker::{TickInput, Tracker};
use firetrack_core::uav::{Model, State};
use std::hint::black_box;

fn ring(n: usize) -> Vec<Vec2> {
    // Perimeter ≈ n × 25 m so that resampling keeps about n points.
    let r = n as f32 * 25.0 / std::f32::consts::TAU;
    (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin())
        })
        .collect()
}

fn tracker_step(c: &mut Criterion) {
    let cfg = Config::default();
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let fp = cfg.camera.footprint().unwrap();
    println!("size_of::<Tracker<1024, 3>>() = {} bytes", std::mem::size_of::<Tracker<1024, 3>>());
    let mut group = c.benchmark_group("tracker_step");
    for team in [2usize, 3] {
        for n in [100usize, 300, 1000] {
            let truth = ring(n);
            let r = truth[0].distance(Vec2::new(3000.0, 3000.0));
            group.bench_with_input(BenchmarkId::new(format!("team{team}"), n), &truth, |b, truth| {
                let mut tracker = Box::new(Tracker::<1024, 3>::new(&cfg, 0, 1).unwrap());
                let mut state =
                    State { position: Vec2::new(3000.0 + r, 3000.0), speed_m_s: 18.0, heading_rad: 1.57 };
                let initial = [&truth[..]];
                let mut t = 300u32;
                b.iter(|| {
                    let view = fp.at(&state);
                    let seen: Vec<Vec2> = truth.iter().copied().filter(|p| view.contains(*p)).collect();
                    let lines: Vec<Line<'_>> =
                        if seen.len() >= 2 { vec![Line { points: &seen, closed: false }] } else { vec![] };
                    let messages: Vec<_> = (1..team)
                        .map(|k| {
                            let a = k as f32 * 2.0;
                            let mate = State {
                                position: Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()),
                                speed_m_s: 16.0,
                                heading_rad: a + 1.57,
                            };
                            let mut m = Message::new(k as u8, t, t * 1000, mate);
                            m.plan_len = 10;
                            m.encode()
                        })
                        .collect();
                    let input = TickInput {
                        now_s: t as f32,
                        state,
                        seen: &lines,
                        obstacles: &[],
                        messages: &messages,
                        initial_front: (t == 300).then_some(&initial[..]),
                    };
                    let out = tracker.step(black_box(&input)).unwrap();
                    state = model.step(&state, out.control).unwrap();
                    t += 1;
                    black_box(out.control)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, tracker_step);
criterion_main!(benches);
