//! Host instruction counts (valgrind callgrind via `gungraun`): unlike the criterion timings
//! they do not depend on the machine's load, so a change of a few instructions shows. Each
//! benchmark counts one call; its setup (scene, warm-up, training) is not counted, nor is the
//! drop of what it built (returned, so dropped outside the measured function).
//!
//! Run with `cargo bench -p firetrack-benches --bench instructions`; needs valgrind and, once,
//! `cargo install gungraun-runner --version 0.20.0 --locked` (the same version as the crate).

// gungraun's macros generate public modules and items without docs.
#![allow(missing_docs)]

use firetrack_benches::{planner, predictor, tracker};
use firetrack_core::Vec2;
use firetrack_core::map::{Forecast, Frame};
use firetrack_core::plan::{Plan, Planner, Status};
use firetrack_core::tracker::TickOutput;
use gungraun::{library_benchmark, library_benchmark_group, main};
use std::hint::black_box;

/// Ticks flown before the measured one (from 300 s): the measured tick, at 315 s, is a plain
/// tracking tick, with no training slice and away from the every-10 s advance and resampling,
/// so its count is the common tick's, not the worst.
const WARM_TICKS: usize = 15;

/// Planning steps before the measured one: it is warm-started, as the firmware's ticks are.
const WARM_PLANS: usize = 5;

/// A team of `team` over a ring of `n` points after [`WARM_TICKS`], and the next tick's input.
fn warmed(team: usize, n: usize) -> (tracker::Scene, tracker::Tick) {
    let mut scene = tracker::Scene::new(team, n);
    for _ in 0..WARM_TICKS {
        scene.fly_second();
    }
    let tick = scene.tick();
    (scene, tick)
}

#[library_benchmark]
#[bench::team2_300_points(args = (2, 300), setup = warmed)]
#[bench::team3_1000_points(args = (3, 1000), setup = warmed)]
fn tracker_step((mut scene, tick): (tracker::Scene, tracker::Tick)) -> (tracker::Scene, TickOutput) {
    let out = scene.step(black_box(&tick));
    (scene, out)
}

/// A scene of `n` targets and a planner after [`WARM_PLANS`] steps.
fn warm_planner(n: usize) -> (planner::Scene, Planner) {
    let scene = planner::Scene::new(n);
    let mut p = planner::Scene::planner();
    for _ in 0..WARM_PLANS {
        scene.plan(&mut p);
    }
    (scene, p)
}

#[library_benchmark]
#[bench::targets_300(args = (300), setup = warm_planner)]
fn plan_step((scene, mut p): (planner::Scene, Planner)) -> (planner::Scene, Planner, (Plan, Status)) {
    let out = scene.plan(&mut p);
    (scene, p, out)
}

/// The trained flying network, a 1000-point front of its fire and that front's frame.
fn trained() -> (firetrack_core::predict::Model, Frame, Vec<Vec2>) {
    let mut p = predictor::started();
    predictor::run(&mut p);
    let points = predictor::fire(2000.0, 1000);
    (*p.flying(), Frame::of(points.iter().copied()), points)
}

#[library_benchmark]
#[bench::points_1000(setup = trained)]
fn inference((model, frame, mut points): (firetrack_core::predict::Model, Frame, Vec<Vec2>)) -> Vec<Vec2> {
    model.forecast_batch(&frame, black_box(&mut points));
    points
}

/// A predictor with `predictor.kind = extrapolation` holding fronts at 1900 s and 2000 s, and the
/// later front's 1000 points with their frame.
fn extrapolating() -> (Box<predictor::Full>, Frame, Vec<Vec2>) {
    let points = predictor::fire(2000.0, 1000);
    (predictor::extrapolating(), Frame::of(points.iter().copied()), points)
}

#[library_benchmark]
#[bench::points_1000(setup = extrapolating)]
fn extrapolation(
    (mut p, frame, mut points): (Box<predictor::Full>, Frame, Vec<Vec2>),
) -> (Box<predictor::Full>, Vec<Vec2>) {
    p.forecaster(2000.0).forecast_batch(&frame, black_box(&mut points));
    (p, points)
}

library_benchmark_group!(name = host, benchmarks = [tracker_step, plan_step, inference, extrapolation]);
main!(library_benchmark_groups = host);
