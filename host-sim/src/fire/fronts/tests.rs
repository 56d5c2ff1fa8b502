use super::*;

fn square(x0: f64, y0: f64, side: f64) -> Ring {
    Ring::new(vec![(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)])
}

#[test]
fn geometry_of_a_square() {
    let r = square(1000.0, 2000.0, 30.0);
    assert_eq!(r.signed_area_m2(), 900.0);
    assert!(r.is_ccw());
    assert_eq!(r.reversed().signed_area_m2(), -900.0);
    assert_eq!(r.reversed().points_m[0], r.points_m[0]);
    assert_eq!(r.perimeter_m(), 120.0);
    assert_eq!(r.centroid_m(), Some((1015.0, 2015.0)));
    assert_eq!(r.bounds_m(), Some(((1000.0, 2000.0), (1030.0, 2030.0))));
    assert!(r.reversed().into_ccw().is_ccw());
}

#[test]
fn resampling_keeps_spacing_and_start() {
    let r = square(0.0, 0.0, 300.0);
    let s = r.resampled(30.0, 8);
    assert_eq!(s.len(), 40);
    assert_eq!(s.points_m[0], (0.0, 0.0));
    // The corners of a square fall on multiples of 30 m of arc length: exact area.
    assert!((s.area_m2() - 90_000.0).abs() < 1e-6);
    for w in s.points_m.windows(2) {
        assert!((dist(w[0], w[1]) - 30.0).abs() < 1e-9);
    }
    // A small ring still gets the minimum point count.
    assert_eq!(square(0.0, 0.0, 10.0).resampled(30.0, 8).len(), 8);
}
