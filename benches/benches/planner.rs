//! Planning-step timing (one UAV, a ring of targets, H = 10, constant-work mode) and VFL-FE.
//! Run with `cargo bench -p firetrack-benches --bench planner`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;
use firetrack_core::config::{CostConfig, PlannerConfig};
use firetrack_core::cost::{Objective, Scene, Target, Terms};
use firetrack_core::plan::Planner;
use firetrack_core::uav::{Limits, Model, State};
use std::hint::black_box;

fn ring(n: usize) -> Vec<Target> {
    (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            let r = 1000.0 + 80.0 * (5.0 * a).sin();
            Target {
                position: Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()),
                ring: 0,
                zone: 0,
                unobserved_s: (i % 37) as f32 * 20.0,
            }
        })
        .collect()
}

fn planning_step(c: &mut Criterion) {
    let model = Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
    let footprint = FootprintSpec::DISSERTATION.footprint().unwrap();
    let state = State { position: Vec2::new(4000.0, 3050.0), speed_m_s: 18.0, heading_rad: 1.4 };
    let cost = CostConfig::default();
    let mut group = c.benchmark_group("plan_step");
    for n in [100usize, 300, 1000] {
        let targets = ring(n);
        group.bench_with_input(BenchmarkId::new("prepare+plan", n), &targets, |b, targets| {
            let mut planner = Planner::new(PlannerConfig::default());
            b.iter(|| {
                let view = footprint.at(&state);
                let scene = Scene {
                    view: &view,
                    position: state.position,
                    reach_m: 260.0,
                    targets,
                    zone_weight: &[1.5],
                    teammates: &[],
                    obstacles: &[],
                    objective: Objective::Track,
                };
                let terms = Terms::prepare(&cost, &scene).unwrap();
                black_box(planner.plan(&model, black_box(&state), &terms).unwrap())
            })
        });
        group.bench_with_input(BenchmarkId::new("prepare", n), &targets, |b, targets| {
            b.iter(|| {
                let view = footprint.at(&state);
                let scene = Scene {
                    view: &view,
                    position: state.position,
                    reach_m: 260.0,
                    targets,
                    zone_weight: &[1.5],
                    teammates: &[],
                    obstacles: &[],
                    objective: Objective::Track,
                };
                black_box(Terms::prepare(&cost, &scene).unwrap())
            })
        });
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
