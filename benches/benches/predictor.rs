//! Host timing of the belief map and the predictor, and their memory. Run with
//! `cargo bench -p firetrack-benches --bench predictor`.
//!
//! Budgets (docs/architecture.md, "Budgets"): one retraining on a 1000-pair window ≤ 50 ms; inference on 1000 points
//! ≤ 200 µs; `core` RAM ≤ 256 KiB in all (map, networks, optimiser, history, planner, team).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use firetrack_benches::predictor::{Full, fire, run, started};
use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;
use firetrack_core::config::MapConfig;
use firetrack_core::map::{Forecast, Frame, Ground, Line, Map};
use firetrack_core::uav::State;
use std::hint::black_box;

fn predictor(c: &mut Criterion) {
    let base = started();
    let mut trained = base.clone();
    let outcome = run(&mut trained);
    println!(
        "retraining: {} training pairs + {} held back, {} epochs, held-back error {:.1} m (persistence {:.1} m)",
        outcome.pairs, outcome.held_back, outcome.epochs, outcome.shadow_error_m, outcome.flying_error_m
    );
    c.bench_function("predict: one retraining, 1000-pair window", |b| {
        b.iter_batched(|| base.clone(), |mut p| run(&mut p), BatchSize::LargeInput)
    });

    let model = *trained.flying();
    let fixed = model.fixed();
    let points = fire(2000.0, 1000);
    let frame = Frame::of(points.iter().copied());
    c.bench_function("predict: inference, 1000 points (f32, 8 lanes)", |b| {
        b.iter_batched_ref(
            || points.clone(),
            |p| model.forecast_batch(&frame, black_box(p)),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("predict: inference, 1000 points (f32, one at a time)", |b| {
        b.iter(|| black_box(&points).iter().map(|p| model.forecast(&frame, *p)).fold(0.0, |s, q| s + q.x))
    });
    c.bench_function("predict: inference, 1000 points (Q16.16)", |b| {
        b.iter(|| black_box(&points).iter().map(|p| fixed.forecast(&frame, *p)).fold(0.0, |s, q| s + q.x))
    });

    let extrapolating = firetrack_benches::predictor::extrapolating();
    c.bench_function(
        "predict: on-board extrapolation, 1000 points (file the earlier front, forecast)",
        |b| {
            b.iter_batched_ref(
                || (extrapolating.clone(), points.clone()),
                |(p, q)| p.forecaster(2000.0).forecast_batch(&frame, black_box(q)),
                BatchSize::LargeInput,
            )
        },
    );

    // 880 points: below the 7/8 of capacity that resampling keeps, so a fold needs no thinning.
    let mut map: Box<Map> = Box::new(Map::new(&MapConfig::default()).unwrap());
    map.load_front(2000.0, &[&fire(2000.0, 880)]).unwrap();
    c.bench_function("map: advance 880 points by the network", |b| {
        b.iter_batched_ref(|| map.clone(), |m| m.advance(&model, 2010.0).unwrap(), BatchSize::LargeInput)
    });
    c.bench_function("map: resample 880 points (to 30 m)", |b| {
        b.iter_batched_ref(|| map.clone(), |m| m.resample(), BatchSize::LargeInput)
    });
    let truth = fire(2010.0, 1500);
    let pose = State { position: truth[100], speed_m_s: 18.0, heading_rad: 1.0 };
    let view = FootprintSpec::DISSERTATION.footprint().unwrap().at(&pose);
    let seen: Vec<Vec2> = truth.iter().copied().filter(|p| view.contains(*p)).collect();
    println!("fold: {} points seen in one footprint", seen.len());
    c.bench_function("map: fold one footprint into 880 points", |b| {
        b.iter_batched_ref(
            || map.clone(),
            |m| {
                m.fold_observation(2010.0, &view, &[Line { points: &seen, closed: false }], Ground::Unburned)
                    .unwrap()
            },
            BatchSize::LargeInput,
        )
    });

    let map_bytes = size_of::<Map<1024>>();
    let predictor_bytes = size_of::<Full>();
    println!(
        "size_of: Map<1024> {map_bytes} B, Predictor<1024, 11, 1024> {predictor_bytes} B, together {} B = {:.1} KiB of the 256 KiB budget",
        map_bytes + predictor_bytes,
        (map_bytes + predictor_bytes) as f64 / 1024.0
    );
}

/// Last, as it leaves AVX2 on for the rest of the process: the batched inference in AVX2
/// registers where the CPU has them (`firetrack_core::simd`), the same bits.
fn avx2(c: &mut Criterion) {
    if !firetrack_sim::use_cpu_features() {
        println!("no AVX2 on this CPU: the AVX2 inference is not measured");
        return;
    }
    let mut trained = started();
    run(&mut trained);
    let model = *trained.flying();
    let points = fire(2000.0, 1000);
    let frame = Frame::of(points.iter().copied());
    c.bench_function("predict: inference, 1000 points (f32, 8 lanes, AVX2)", |b| {
        b.iter_batched_ref(
            || points.clone(),
            |p| model.forecast_batch(&frame, black_box(p)),
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, predictor, avx2);
criterion_main!(benches);
