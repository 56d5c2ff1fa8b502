//! Fire file formats and front extraction on the ForeFire reference raster
//! (`tests/data/fires/ff_three_zones_fm1.asc`, 200 × 200 cells of 30 m).
//! Run with `cargo bench -p firetrack-benches --bench fire_files`.
//!
//! Budgets: reading fronts CSV ≥ 100 MB/s (plain), extracting one front ≤ 1 ms.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use firetrack_sim::fire::contour::{Extractor, Options};
use firetrack_sim::fire::fronts::{self, Precision};
use firetrack_sim::fire::{Raster, asc};
use std::hint::black_box;
use std::path::Path;

fn raster() -> Raster {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/fires/ff_three_zones_fm1.asc");
    match asc::read_path(&path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

fn extractor(r: &Raster) -> Extractor {
    match Extractor::new(r, &Options { horizon_s: Some(10_800.0), ..Options::default() }) {
        Ok(ex) => ex,
        Err(e) => panic!("{e}"),
    }
}

fn fronts_read(c: &mut Criterion) {
    let r = raster();
    // The reference replay's shape: a frame every 10 s to the horizon, 0.1 m coordinates.
    let frames = extractor(&r).fronts(0.0, 10.0, 10_800.0);
    let mut csv = Vec::new();
    if let Err(e) = fronts::write(&mut csv, &frames, Precision::Decimetre) {
        panic!("{e}");
    }
    let dir = std::env::temp_dir().join(format!("firetrack-bench-{}", std::process::id()));
    let gz = dir.join("fronts.csv.gz");
    let written = std::fs::create_dir_all(&dir).is_ok()
        && fronts::write_path(&gz, &frames, Precision::Decimetre).is_ok();

    let mut group = c.benchmark_group("fronts_read");
    group.throughput(Throughput::Bytes(csv.len() as u64));
    group.sample_size(20);
    group.bench_function(
        BenchmarkId::new("plain", format!("{} frames, {} B", frames.len(), csv.len())),
        |b| b.iter(|| fronts::read(black_box(csv.as_slice()), "bench").map(|f| f.len())),
    );
    if written {
        // Throughput in uncompressed bytes, so the two lines compare.
        group.bench_function("gzip", |b| b.iter(|| fronts::read_path(black_box(&gz)).map(|f| f.len())));
    }
    group.finish();
    std::fs::remove_dir_all(&dir).ok();

    let asc_text = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/fires/ff_three_zones_fm1.asc"),
    );
    if let Ok(bytes) = asc_text {
        let mut group = c.benchmark_group("asc_read");
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_function("ff_three_zones_fm1", |b| {
            b.iter(|| asc::parse(black_box(&bytes), "bench").map(|r| r.cols))
        });
        group.finish();
    }
}

fn fronts_extract(c: &mut Criterion) {
    let r = raster();
    let mut ex = extractor(&r);
    let mut group = c.benchmark_group("fronts_extract");
    for t_s in [2000.0, 6000.0, 10_800.0] {
        group.bench_with_input(BenchmarkId::new("front", t_s), &t_s, |b, &t| {
            b.iter(|| ex.front(black_box(t)))
        });
    }
    group.bench_function("Extractor::new", |b| b.iter(|| extractor(black_box(&r))));
    group.finish();
}

criterion_group!(benches, fronts_read, fronts_extract);
criterion_main!(benches);
