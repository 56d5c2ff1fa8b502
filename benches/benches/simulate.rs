//! Host timing of a shortened `firetrack simulate` run: `three-zones`, 2 UAVs, the 600 s
//! from 300 to 900 s, no log. The fire is generated once, outside the timing; each iteration
//! builds the flight computers and flies every tick (truth, cameras, datalink, trackers, UAV
//! model, metrics). Run with `cargo bench -p firetrack-benches --bench simulate`.
//!
//! The budget of the whole 18000 s run (≤ 10 s) is about 30 times one iteration here, less
//! the early ticks' smaller maps.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use firetrack_sim::scenario::{self, Overrides};
use firetrack_sim::sim::truth::Source;
use firetrack_sim::sim::{self, Nothing};

fn simulate(c: &mut Criterion) {
    let over = Overrides {
        source: Some(Source::Builtin("three-zones".to_owned())),
        uavs: Some(2),
        end_s: Some(900.0),
        ..Overrides::default()
    };
    // As `firetrack simulate --scenario three-zones` flies it: its own flight configuration.
    let Ok(file) = scenario::builtin_defaults("three-zones") else { return };
    let Ok(mut resolved) = scenario::resolve(&file, None, &over) else { return };
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    group.bench_function("three-zones 300-900 s, 2 UAVs", |b| {
        b.iter(|| {
            let outcome =
                sim::run(black_box(&resolved.setup), &mut resolved.truth, &mut Nothing, &mut |_| {});
            black_box(outcome.map(|o| o.team.freshness.mean))
        })
    });
    group.finish();
}

criterion_group!(benches, simulate);
criterion_main!(benches);
