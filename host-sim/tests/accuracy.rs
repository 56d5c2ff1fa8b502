//! The accuracy metric (eq 15) against shapes whose areas are worked out by hand.

use firetrack_sim::fire::Ring;
use firetrack_sim::predict_eval::accuracy::{self, Grid, Region, Score};

/// Counter-clockwise axis-aligned rectangle.
fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Ring {
    Ring::new(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
}

fn region(rings: &[Ring]) -> Region {
    Region::from_rings(rings, &[])
}

/// Scores with cells of 10 m anchored at (0, 0).
fn score(predicted: &Region, truth: &Region) -> Score {
    accuracy::compare(predicted, truth, &Grid::covering(predicted, truth, 10.0, (0.0, 0.0)))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn offset_squares() {
    // Truth [0, 100]², prediction moved 20 m east: two 20 × 100 slivers differ.
    let truth = region(&[rect(0.0, 0.0, 100.0, 100.0)]);
    let pred = region(&[rect(20.0, 0.0, 120.0, 100.0)]);
    let s = score(&pred, &truth);
    assert!(close(s.true_area_m2, 10_000.0, 1e-6) && close(s.predicted_area_m2, 10_000.0, 1e-6));
    assert!(close(s.symmetric_difference_m2, 4000.0, 1e-6), "{s:?}");
    assert!(close(s.intersection_m2, 8000.0, 1e-6) && close(s.union_m2, 12_000.0, 1e-6));
    assert!(close(s.accuracy, 0.6, 1e-12) && close(s.error(), 0.4, 1e-12));
    assert!(close(s.jaccard, 2.0 / 3.0, 1e-12));
    // 10 m cells: 100 each, 80 shared.
    assert_eq!((s.cells.hits, s.cells.misses, s.cells.false_alarms), (80, 20, 20));
    assert!(close(s.cells.csi, 80.0 / 120.0, 1e-12));

    // Moved (20, 30) m: the overlap is 80 × 70 m.
    let pred = region(&[rect(20.0, 30.0, 120.0, 130.0)]);
    let s = score(&pred, &truth);
    assert!(close(s.intersection_m2, 5600.0, 1e-6));
    assert!(close(s.symmetric_difference_m2, 8800.0, 1e-6));
    assert!(close(s.accuracy, 1.0 - 0.88, 1e-12));
    assert!(close(s.jaccard, 5600.0 / 14_400.0, 1e-12));
    assert_eq!((s.cells.hits, s.cells.misses, s.cells.false_alarms), (56, 44, 44));
}

#[test]
fn square_in_a_square() {
    let big = region(&[rect(0.0, 0.0, 100.0, 100.0)]);
    let small = region(&[rect(25.0, 25.0, 75.0, 75.0)]);
    // Predicting the small square: 7500 m² missed of 10 000.
    let s = score(&small, &big);
    assert!(close(s.symmetric_difference_m2, 7500.0, 1e-6));
    assert!(close(s.accuracy, 0.25, 1e-12));
    assert!(close(s.jaccard, 0.25, 1e-12));
    assert_eq!((s.cells.hits, s.cells.misses, s.cells.false_alarms), (25, 75, 0));
    // Predicting the big one for the small truth: off by three times the true area, where the
    // printed form would score 1 − 3; an accuracy stays within [0, 1].
    let s = score(&big, &small);
    assert!(close(s.symmetric_difference_m2, 3.0 * 2500.0, 1e-6));
    assert_eq!(s.accuracy, 0.0);
    assert_eq!((s.cells.hits, s.cells.misses, s.cells.false_alarms), (25, 0, 75));
}

#[test]
fn identical_shapes_score_one() {
    let ring = Ring::new(
        (0..64)
            .map(|k| {
                let th = std::f64::consts::TAU * f64::from(k) / 64.0;
                (3000.0 + 400.0 * th.cos(), 2000.0 + 250.0 * th.sin())
            })
            .collect(),
    );
    let a = region(std::slice::from_ref(&ring));
    let s = score(&a, &a.clone());
    assert!(s.symmetric_difference_m2 <= 1e-6, "{s:?}");
    assert!(close(s.accuracy, 1.0, 1e-12));
    assert!(close(s.jaccard, 1.0, 1e-12));
    assert_eq!(s.cells.csi, 1.0);
    assert_eq!((s.cells.misses, s.cells.false_alarms), (0, 0));
    assert_eq!(s.zones.len(), 1);
    assert!(s.zones.first().is_some_and(|z| close(z.accuracy, 1.0, 1e-12)));
    // Orientation does not matter: the same ring clockwise is the same region.
    let s = score(&region(&[ring.reversed()]), &a);
    assert!(s.symmetric_difference_m2 <= 1e-6);
}

#[test]
fn disjoint_zones_are_matched_by_overlap() {
    // Two true zones 1 km apart; each prediction moved 10 m east, and a false alarm far away.
    let truth = region(&[rect(0.0, 0.0, 100.0, 100.0), rect(1000.0, 0.0, 1200.0, 100.0)]);
    let pred = region(&[
        rect(1010.0, 0.0, 1210.0, 100.0),
        rect(10.0, 0.0, 110.0, 100.0),
        rect(5000.0, 5000.0, 5050.0, 5020.0),
    ]);
    let s = score(&pred, &truth);
    assert_eq!(s.zones.len(), 2);
    // Zone order follows the true region's polygons; find each by its area.
    let mut zones = s.zones.clone();
    zones.sort_by(|a, b| a.true_area_m2.total_cmp(&b.true_area_m2));
    let (small, large) = (zones[0], zones[1]);
    assert!(close(small.true_area_m2, 10_000.0, 1e-6) && close(large.true_area_m2, 20_000.0, 1e-6));
    assert!(close(small.symmetric_difference_m2, 2000.0, 1e-6), "{small:?}");
    assert!(close(large.symmetric_difference_m2, 2000.0, 1e-6), "{large:?}");
    assert!(close(small.accuracy, 0.8, 1e-12) && close(large.accuracy, 0.9, 1e-12));
    assert_eq!((small.predicted_zones, large.predicted_zones), (1, 1));
    assert!(close(s.unmatched_predicted_m2, 1000.0, 1e-6));
    // The total: both zones' differences and the false alarm.
    assert!(close(s.symmetric_difference_m2, 5000.0, 1e-6));
    assert!(close(s.accuracy, 1.0 - 5000.0 / 30_000.0, 1e-12));
}

#[test]
fn overlapping_rings_count_once_and_holes_are_subtracted() {
    // Two fires merging: rings overlap by a 50 × 100 strip; the region is their union.
    let merged = region(&[rect(0.0, 0.0, 100.0, 100.0), rect(50.0, 0.0, 150.0, 100.0)]);
    assert!(close(merged.area_m2(), 15_000.0, 1e-6));
    assert_eq!(merged.zones().len(), 1);
    // An unburned island inside the truth: a prediction without it is off by its area.
    let hole = rect(40.0, 40.0, 60.0, 60.0).reversed();
    let with_hole = Region::from_rings(&[rect(0.0, 0.0, 100.0, 100.0)], &[hole]);
    assert!(close(with_hole.area_m2(), 9600.0, 1e-6));
    let s = score(&region(&[rect(0.0, 0.0, 100.0, 100.0)]), &with_hole);
    assert!(close(s.symmetric_difference_m2, 400.0, 1e-6));
    assert!(close(s.accuracy, 1.0 - 400.0 / 9600.0, 1e-12));
    // The hole's 4 cells are false alarms.
    assert_eq!((s.cells.hits, s.cells.misses, s.cells.false_alarms), (96, 0, 4));
}

#[test]
fn degenerate_input_is_ignored_not_fatal() {
    let empty = Region::from_rings(&[Ring::new(vec![(0.0, 0.0), (1.0, 1.0)])], &[]);
    assert_eq!(empty.area_m2(), 0.0);
    let truth = region(&[rect(0.0, 0.0, 100.0, 100.0)]);
    let s = score(&empty, &truth);
    assert_eq!(s.accuracy, 0.0);
    assert_eq!(s.jaccard, 0.0);
    assert!(score(&truth, &empty).accuracy.is_nan());
    let s = score(&empty, &Region::empty());
    assert_eq!((s.jaccard, s.cells.csi), (1.0, 1.0));
}

#[test]
fn rasterised_disc_matches_its_area() {
    // A disc of radius 600 m on the 30 m grid: cell centres inside ≈ π r² / 900.
    let disc = Ring::new(
        (0..720)
            .map(|k| {
                let th = std::f64::consts::TAU * f64::from(k) / 720.0;
                (3000.0 + 600.0 * th.cos(), 3000.0 + 600.0 * th.sin())
            })
            .collect(),
    );
    let r = region(&[disc]);
    let grid = Grid::covering(&r, &r, 30.0, (0.0, 0.0));
    let cells = grid.rasterise(&r).iter().filter(|&&c| c).count() as f64;
    let expected = std::f64::consts::PI * 600.0 * 600.0 / 900.0;
    assert!((cells - expected).abs() < 0.01 * expected, "{cells} cells, expected about {expected}");
}
