//! Replay check against an independent fire simulator: ForeFire's `three zones` arrival-time
//! raster (`tests/data/fires/`, described in `tests/data/README.md`). Fronts extracted from the
//! raster must enclose the burned areas ForeFire's sidecar JSON states, merge as the zones
//! merge, and survive the fronts CSV round trip.

use firetrack_sim::fire::contour::{self, Extractor, MIN_POINTS};
use firetrack_sim::fire::fronts::{self, Front, Precision, Ring};
use firetrack_sim::fire::{Raster, asc};
use std::path::{Path, PathBuf};

const NAME: &str = "ff_three_zones_fm1";

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/fires")
}

struct Reference {
    raster: Raster,
    horizon_s: f64,
    /// (t_s, burned area m²) from the sidecar.
    areas_m2: Vec<(f64, f64)>,
}

fn reference() -> Reference {
    let dir = data_dir();
    let raster = asc::read_path(&dir.join(format!("{NAME}.asc"))).expect("reference raster reads");
    let json = std::fs::read_to_string(dir.join(format!("{NAME}.json"))).expect("sidecar reads");
    let json: serde_json::Value = serde_json::from_str(&json).expect("sidecar is JSON");
    let horizon_s = json["horizon_s"].as_f64().expect("horizon_s");
    let mut areas_m2: Vec<(f64, f64)> = json["burned_area_m2"]
        .as_object()
        .expect("burned_area_m2")
        .iter()
        .map(|(t, a)| (t.parse().expect("time key"), a.as_f64().expect("area")))
        .collect();
    areas_m2.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(areas_m2.iter().map(|a| a.0).collect::<Vec<_>>(), vec![2000.0, 6000.0, 10_800.0]);
    Reference { raster, horizon_s, areas_m2 }
}

fn extractor(r: &Reference) -> Extractor {
    let options = contour::Options { horizon_s: Some(r.horizon_s), ..contour::Options::default() };
    Extractor::new(&r.raster, &options).expect("raster contours")
}

/// 5 % while the fires are a few cells across, 2 % from 6000 s on.
fn tolerance(t_s: f64) -> f64 {
    if t_s < 6000.0 { 0.05 } else { 0.02 }
}

#[test]
fn raster_matches_its_sidecar() {
    let r = reference();
    assert_eq!(
        (r.raster.cols, r.raster.rows, r.raster.cell_m, r.raster.origin_m),
        (200, 200, 30.0, (0.0, 0.0))
    );
    // The sidecar defines its areas as burned cells × 900 m²: the reader must reproduce them.
    for &(t, area) in &r.areas_m2 {
        assert_eq!(r.raster.burned_area_m2(t), area, "burned cells at {t} s");
    }
    // Ignition cells (counted from the south) hold 0.
    for (col, row) in [(40, 40), (80, 40), (60, 80)] {
        assert_eq!(r.raster.get(col, row), Some(0.0), "ignition cell ({col}, {row})");
    }
}

#[test]
fn front_areas_match_forefire_burned_areas() {
    let r = reference();
    let mut ex = extractor(&r);
    for &(t, expected) in &r.areas_m2 {
        let (front, holes) = ex.front_and_holes(t);
        let outer: f64 = front.area_m2();
        let hole: f64 = holes.iter().map(|h| h.area_m2()).sum();
        let area = outer - hole;
        let rel = area / expected - 1.0;
        println!(
            "t = {t:>6} s: {} ring(s), {} hole(s), front area {:.4} km² vs ForeFire {:.4} km² ({:+.2} %)",
            front.rings.len(),
            holes.len(),
            area / 1e6,
            expected / 1e6,
            100.0 * rel
        );
        assert!(
            rel.abs() <= tolerance(t),
            "area at {t} s: {area} m² vs {expected} m² ({:+.2} %)",
            100.0 * rel
        );
        for ring in &front.rings {
            assert!(ring.is_ccw(), "outer rings are counter-clockwise");
            assert!(ring.len() >= MIN_POINTS);
            // Resampled about one cell apart.
            let spacing = ring.perimeter_m() / ring.len() as f64;
            assert!((spacing - 30.0).abs() < 1.0 || ring.len() == MIN_POINTS, "spacing {spacing} m");
            // The first point is the east-most.
            let east = ring.points_m.iter().map(|p| p.0).fold(f64::MIN, f64::max);
            assert!((ring.points_m[0].0 - east).abs() < 1e-6);
        }
        assert!(holes.iter().all(|h| !h.is_ccw()), "holes are clockwise");
    }
}

#[test]
fn rings_merge_as_the_zones_merge() {
    let r = reference();
    let mut ex = extractor(&r);
    // The README: three separate fires until about 4000 s, two merged by 6000 s, all three by
    // 10 000 s.
    assert_eq!(ex.front(2000.0).rings.len(), 3, "three separate fires at 2000 s");
    assert_eq!(ex.front(6000.0).rings.len(), 2, "two fires merged by 6000 s");
    assert_eq!(ex.front(10_800.0).rings.len(), 1, "one fire at the horizon");
    // In between, the count never goes back up.
    let counts: Vec<(f64, usize)> =
        (1..=108).map(|k| k as f64 * 100.0).map(|t| (t, ex.front(t).rings.len())).collect();
    for w in counts.windows(2) {
        assert!(
            w[1].1 <= w[0].1,
            "ring count rose from {} at {} s to {} at {} s",
            w[0].1,
            w[0].0,
            w[1].1,
            w[1].0
        );
    }
    let merges: Vec<_> = counts.windows(2).filter(|w| w[1].1 < w[0].1).map(|w| (w[1].0, w[1].1)).collect();
    println!("ring count drops (t_s, rings): {merges:?}");
}

#[test]
fn fronts_round_trip_through_csv() {
    let r = reference();
    let mut ex = extractor(&r);
    let frames: Vec<Front> = ex.fronts(0.0, 100.0, r.horizon_s);
    assert_eq!(frames.len(), 109);
    let dir = std::env::temp_dir().join(format!("firetrack-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");

    // Full precision: exactly the same fronts back; through a gzipped file too (every tenth
    // frame: compression is slow in a debug build).
    let path = dir.join("fronts.csv");
    fronts::write_path(&path, &frames, Precision::Full).expect("writes");
    assert_eq!(fronts::read_path(&path).expect("reads"), frames);
    let sparse: Vec<Front> = frames.iter().step_by(10).cloned().collect();
    let path = dir.join("fronts.csv.gz");
    fronts::write_path(&path, &sparse, Precision::Full).expect("writes");
    assert_eq!(fronts::read_path(&path).expect("reads"), sparse);

    // 0.1 m, as the reference replay is written: the same frames, rings and point counts,
    // and the areas within the rounding (≤ 0.05 m × perimeter).
    let path = dir.join("fronts_dm.csv");
    fronts::write_path(&path, &frames, Precision::Decimetre).expect("writes");
    let back = fronts::read_path(&path).expect("reads");
    assert_eq!(back.len(), frames.len());
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!(a.t_s, b.t_s);
        assert_eq!(a.rings.len(), b.rings.len());
        for (ra, rb) in a.rings.iter().zip(&b.rings) {
            assert_eq!(ra.len(), rb.len());
            let bound = 0.05 * 2.0 * ra.perimeter_m() + 1e-6;
            assert!((ra.area_m2() - rb.area_m2()).abs() <= bound, "t {} s", a.t_s);
        }
    }
    // And the areas read back still match ForeFire's.
    for &(t, expected) in &r.areas_m2 {
        let frame = back.iter().find(|f| f.t_s == t).expect("frame at the sidecar's time");
        let (_, holes) = ex.front_and_holes(t);
        let area = frame.area_m2() - holes.iter().map(|h| h.area_m2()).sum::<f64>();
        assert!(
            (area / expected - 1.0).abs() <= tolerance(t),
            "read-back area at {t} s: {area} vs {expected}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn agrees_with_the_reference_replay() {
    let path = data_dir().join(format!("{NAME}_fronts.csv.gz"));
    let reference_fronts = fronts::read_path(&path).expect("reference replay reads");
    assert_eq!(reference_fronts.len(), 1081);
    let r = reference();
    let mut ex = extractor(&r);
    let (mut same_rings, mut compared) = (0, 0);
    let mut worst = 0.0f64;
    for reference_front in reference_fronts.iter().step_by(10).filter(|f| f.t_s >= 1000.0) {
        let ours = ex.front(reference_front.t_s);
        compared += 1;
        if ours.rings.len() == reference_front.rings.len() {
            same_rings += 1;
            // Ring by ring, each matched to the reference ring nearest its centroid (ids are
            // per frame and near-equal fires may be listed in either order).
            for ring in &ours.rings {
                let c = ring.centroid_m().expect("non-empty ring");
                let nearest = reference_front
                    .rings
                    .iter()
                    .min_by(|a, b| {
                        let d =
                            |r: &Ring| r.centroid_m().map_or(f64::INFINITY, |q| (q.0 - c.0).hypot(q.1 - c.1));
                        d(a).total_cmp(&d(b))
                    })
                    .expect("reference rings");
                let rel = ring.area_m2() / nearest.area_m2() - 1.0;
                assert!(
                    rel.abs() < 0.01,
                    "t {} s: ring area {} vs {} m²",
                    reference_front.t_s,
                    ring.area_m2(),
                    nearest.area_m2()
                );
                assert!(
                    ring.len().abs_diff(nearest.len()) * 100 <= nearest.len() * 5,
                    "t {} s: point counts",
                    reference_front.t_s
                );
            }
        }
        let rel = ours.area_m2() / reference_front.area_m2() - 1.0;
        worst = worst.max(rel.abs());
        assert!(
            rel.abs() < 0.01,
            "t {} s: ours {} m², reference {} m²",
            reference_front.t_s,
            ours.area_m2(),
            reference_front.area_m2()
        );
    }
    println!(
        "reference replay: {same_rings}/{compared} frames with the same ring count, \
         worst area difference {:.3} %",
        100.0 * worst
    );
    assert!(same_rings * 100 >= compared * 95, "{same_rings}/{compared}");
}
