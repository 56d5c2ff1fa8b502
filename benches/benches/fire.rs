//! Host timing of the built-in fire generator. Run with
//! `cargo bench -p firetrack-benches --bench fire`.

use criterion::{Criterion, criterion_group, criterion_main};
use firetrack_sim::fire::fuel::{FuelModel, Moisture};
use firetrack_sim::fire::rothermel::{Conditions, Fuelbed, WindHeight};
use firetrack_sim::fire::scenario::Scenario;
use std::hint::black_box;

fn fire(c: &mut Criterion) {
    // The budget: a 200 × 200 arrival-time raster in well under 100 ms.
    let mut group = c.benchmark_group("fire_generate");
    for name in ["three-zones", "two-zones-original"] {
        let Some(scenario) = Scenario::builtin(name) else { continue };
        group.bench_function(name, |b| b.iter(|| black_box(&scenario).generate()));
    }
    group.finish();

    let Ok(fuel) = FuelModel::by_code("GS2") else { return };
    c.bench_function("rothermel::Fuelbed::new GS2", |b| {
        b.iter(|| Fuelbed::new(black_box(fuel), black_box(&Moisture::default())))
    });
    let Ok(bed) = Fuelbed::new(fuel, &Moisture::default()) else { return };
    let conditions = Conditions {
        wind_m_s: 6.0,
        wind_height: WindHeight::TwentyFoot,
        wind_toward_rad: 0.4,
        slope: 0.2,
        upslope_rad: 1.2,
    };
    c.bench_function("rothermel::Fuelbed::fire", |b| b.iter(|| bed.fire(black_box(&conditions))));
}

criterion_group!(benches, fire);
criterion_main!(benches);
