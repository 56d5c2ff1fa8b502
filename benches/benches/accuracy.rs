//! Host timing of the accuracy metric (eq 15) on one `three-zones` frame: the persistence
//! prediction for 12000 s (the front at 11900 s) against the true front at 12000 s. Run with
//! `cargo bench -p firetrack-benches --bench accuracy`.

use criterion::{Criterion, criterion_group, criterion_main};
use firetrack_sim::fire::contour::{self, Extractor};
use firetrack_sim::fire::scenario::Scenario;
use firetrack_sim::predict_eval::accuracy::{self, Grid, Region};
use std::hint::black_box;

fn accuracy(c: &mut Criterion) {
    let Some(scenario) = Scenario::builtin("three-zones") else { return };
    let Ok(raster) = scenario.generate() else { return };
    let options = contour::Options { horizon_s: Some(scenario.horizon_s), ..contour::Options::default() };
    let Ok(mut extractor) = Extractor::new(&raster, &options) else { return };
    let (truth, holes) = extractor.front_and_holes(12_000.0);
    let predicted = extractor.front(11_900.0);
    let points: usize = truth.rings.iter().chain(&predicted.rings).map(|r| r.len()).sum();
    let t = Region::from_rings(&truth.rings, &holes);
    let p = Region::from_rings(&predicted.rings, &[]);
    let grid = Grid::covering(&p, &t, raster.cell_m, raster.origin_m);
    let score = accuracy::compare(&p, &t, &grid);
    println!(
        "three-zones at 12000 s: {} true and {} predicted rings, {points} points, {} zones; \
         persistence accuracy {:.4}, Jaccard {:.4}, CSI {:.4} on {} × {} cells",
        truth.rings.len(),
        predicted.rings.len(),
        t.zones().len(),
        score.accuracy,
        score.jaccard,
        score.cells.csi,
        grid.cols,
        grid.rows
    );

    let mut group = c.benchmark_group("accuracy three-zones 12000 s");
    group.bench_function("regions from rings (both)", |b| {
        b.iter(|| {
            (
                Region::from_rings(black_box(&truth.rings), black_box(&holes)),
                Region::from_rings(black_box(&predicted.rings), &[]),
            )
        })
    });
    group.bench_function("compare (eq 15, zones, Jaccard, CSI)", |b| {
        b.iter(|| accuracy::compare(black_box(&p), black_box(&t), black_box(&grid)))
    });
    group.bench_function("cells only (CSI)", |b| {
        b.iter(|| accuracy::cells(black_box(&p), black_box(&t), black_box(&grid)))
    });
    group.bench_function("whole: regions + compare", |b| {
        b.iter(|| {
            let t = Region::from_rings(black_box(&truth.rings), black_box(&holes));
            let p = Region::from_rings(black_box(&predicted.rings), &[]);
            accuracy::compare(&p, &t, &grid)
        })
    });
    group.finish();
}

criterion_group!(benches, accuracy);
criterion_main!(benches);
