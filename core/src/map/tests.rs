//! The map's tests.

use super::forecast::Frame;
use super::grid::{GRID_BUCKETS, Grid, NIL};
use super::ring::{FEW_MARKED, area2, crossing_of_few, edges, ring_problem};
use super::*;
use crate::camera::{Footprint, FootprintSpec, View};
use crate::geometry::distance_to_segment;
use crate::nn::{SplitMix64, unit};
use crate::uav::State;
use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, RngAlgorithm, TestRng, TestRunner};

fn config() -> MapConfig {
    MapConfig::default()
}

fn view(x: f32, y: f32, heading: f32, along: f32, across: f32) -> View {
    let fp = Footprint::from_extents(along, across).unwrap();
    fp.at(&State { position: Vec2::new(x, y), speed_m_s: 18.0, heading_rad: heading })
}

fn pts<const N: usize>(map: &Map<N>) -> Vec<(f32, f32)> {
    map.points().iter().map(|p| (p.position.x, p.position.y)).collect()
}

/// A counter-clockwise ellipse of `n` points.
#[test]
fn resampling_keeps_a_young_fires_few_point_ring_in_shape() {
    // A three-point ring, as a 30 m contour gives a small fire (seen in a simulate run):
    // one edge of 48 m gets a midpoint, two corners 19 m apart merge, and the three points
    // left lie on a line, a sliver no forecast can grow again. Jittered, so that rounding
    // lets some slivers through the ring checks.
    let mut rng = SplitMix64::new(11);
    let mut map: Map = Map::new(&config()).unwrap();
    for _ in 0..400 {
        let mut jitter = |x: f32| x + 0.5 * (unit(&mut rng) - 0.5);
        let tri = [(3173.25, 3016.13), (3129.71, 3036.98), (3158.1, 3004.9)]
            .map(|(x, y)| Vec2::new(jitter(x), jitter(y)));
        map.load_front(0.0, &[&tri]).unwrap();
        // Predicted points, as the ring of a fire nobody watches is.
        map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        let before = area2(map.points());
        let report = map.resample();
        let after = area2(map.points());
        assert!(after >= 0.5 * before && map.len() >= 3, "area {after} of {before}, {report:?}");
    }
    // A large ring resamples as usual.
    let big = ellipse((3000.0, 3000.0), 800.0, 500.0, 100);
    map.load_front(0.0, &[&big]).unwrap();
    let before = area2(map.points());
    let report = map.resample();
    assert_eq!(report.rings_kept, 0, "{report:?}");
    assert!((area2(map.points()) / before - 1.0).abs() < 0.01);
}

fn ellipse(c: (f64, f64), a: f64, b: f64, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new((c.0 + a * t.cos()) as f32, (c.1 + b * t.sin()) as f32)
        })
        .collect()
}

/// Flies a footprint round a circular front (radius 500 m, growing by `spread` m/s) for
/// `laps`, folding each 1 s frame's sighting with every point moved uniformly within a disc
/// of `disturbance` m, advancing (without a forecast) and resampling every 10 frames as the
/// tracker does. Returns the map, the fold reports' sum and the mean distance of its points
/// from the true circle at the end, m.
fn fly_round(
    config: &MapConfig,
    spread: f32,
    disturbance: f32,
    laps: usize,
    seed: u64,
) -> (Map, FoldReport, f32) {
    use core::f32::consts::{FRAC_PI_2, TAU};
    let c = Vec2::new(3000.0, 3000.0);
    let radius = |t: f32| 500.0 + spread * t;
    let circle = |r: f32, n: usize| -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                c + Vec2::new(
                    r * libm::cosf(TAU * k as f32 / n as f32),
                    r * libm::sinf(TAU * k as f32 / n as f32),
                )
            })
            .collect()
    };
    let mut map: Map = Map::new(config).unwrap();
    map.load_front(0.0, &[&circle(radius(0.0), 100)]).unwrap();
    let mut rng = SplitMix64::new(seed);
    let mut total = FoldReport::default();
    let (mut a, mut t) = (0.0f32, 0.0f32);
    while a < laps as f32 * TAU {
        t += 1.0;
        let r = radius(t);
        a += 20.0 / r;
        let truth = circle(r, (TAU * r / 20.0) as usize);
        let v = view(c.x + r * libm::cosf(a), c.y + r * libm::sinf(a), a + FRAC_PI_2, 172.5, 363.4);
        // The circle's points in view, counter-clockwise from the first after one outside.
        let first = (0..truth.len()).find(|&k| !v.contains(truth[k])).unwrap();
        let mut seen = Vec::new();
        for k in 0..truth.len() {
            let p = truth[(first + k) % truth.len()];
            if v.contains(p) {
                let (dx, dy) = loop {
                    let (x, y) = (2.0 * unit(&mut rng) - 1.0, 2.0 * unit(&mut rng) - 1.0);
                    if x * x + y * y <= 1.0 {
                        break (x * disturbance, y * disturbance);
                    }
                };
                seen.push(p + Vec2::new(dx, dy));
            }
        }
        let report =
            map.fold_observation(t, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
        total.add(&report);
        if (t as u32).is_multiple_of(10) {
            map.advance(&Persistence { span_s: 100.0 }, t).unwrap();
            map.resample();
        }
    }
    // Of the points seen in the last 30 s, each against the front when it was seen.
    let fresh: Vec<f32> = map
        .points()
        .iter()
        .filter(|p| p.observed_s >= t - 30.0)
        .map(|p| (p.position.distance(c) - radius(p.observed_s)).abs())
        .collect();
    let error = fresh.iter().sum::<f32>() / fresh.len().max(1) as f32;
    (map, total, error)
}

#[test]
fn a_filtered_map_averages_noisy_frames_onto_the_front() {
    // Three laps round a 500 m fire, frames jittered within 50 m (σ 25 m across the front).
    for spread in [0.0, 0.3] {
        let exact = MapConfig { observation_sigma_m: 0.0, ..config() };
        let filtered = MapConfig { observation_sigma_m: 25.0, ..config() };
        let (clean_map, _, clean) = fly_round(&exact, spread, 0.0, 3, 7);
        let (raw_map, raw_report, raw) = fly_round(&exact, spread, 50.0, 3, 7);
        let (map, report, error) = fly_round(&filtered, spread, 50.0, 3, 7);
        check_invariants(&map, config().zone_distance_m);
        assert_eq!(map.ring_count(), 1);
        // Taken as exact, the jitter stays in the map and a third of the frames are refused
        // as self-crossing; filtered, the map lies within a quarter of the noise.
        assert!(raw > 15.0 && raw_report.splices_rejected > 200, "raw {raw} m, {raw_report:?}");
        let share = if spread == 0.0 { 0.4 } else { 0.7 };
        assert!(error < share * raw, "spread {spread}: {error} m against {raw} m raw");
        assert!(report.splices_rejected < 20, "{report:?}");
        // Neither crumpled nor thinned: about as many points as the exact map.
        let ratio = map.len() as f32 / clean_map.len() as f32;
        assert!((0.9..1.15).contains(&ratio), "{} points against {}", map.len(), clean_map.len());
        assert!(raw_map.len() > map.len(), "the raw map is crumpled");
        assert!(clean < 2.5, "exact frames: {clean} m");
    }
}

/// A straight stretch of belief along y = 0 (a large square ring's south side), seen at
/// `now_s` by a footprint centred on (x, 0), and the frame's points.
fn square_ring() -> Vec<Vec2> {
    let mut ring = Vec::new();
    for k in 0..40 {
        ring.push(Vec2::new(3000.0 + 30.0 * k as f32, 3000.0));
    }
    for k in 0..40 {
        ring.push(Vec2::new(4200.0, 3000.0 + 30.0 * k as f32));
    }
    for k in 0..40 {
        ring.push(Vec2::new(4200.0 - 30.0 * k as f32, 4200.0));
    }
    for k in 0..40 {
        ring.push(Vec2::new(3000.0, 4200.0 - 30.0 * k as f32));
    }
    ring
}

#[test]
fn a_sighting_moves_a_belief_point_by_its_filter_gain() {
    // σₒ = 30 m pools one neighbour on either side (k = 3 points of one each); a point last
    // seen exactly 30 s ago at 1 m/s has σ = 30 m: K = 900 / (900 + 900/3) = 0.75, so a line
    // seen 10 m north moves it 7.5 m, and σ becomes √(0.25 · 900) = 15 m.
    let config = MapConfig { observation_sigma_m: 30.0, uncertainty_growth_m_s: 1.0, ..config() };
    let mut map: Map = Map::new(&config).unwrap();
    map.load_front(0.0, &[&square_ring()]).unwrap();
    let v = view(3600.0, 3000.0, 0.0, 172.0, 100.0);
    let seen: Vec<Vec2> =
        (0..40).map(|k| Vec2::new(3000.0 + 30.0 * k as f32, 3010.0)).filter(|p| v.contains(*p)).collect();
    let report =
        map.fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    assert_eq!(report.points_updated, seen.len() as u32, "{report:?}");
    assert_eq!((report.points_added, report.points_removed, report.splices_rejected), (0, 0, 0));
    let at = |map: &Map, x: f32| {
        *map.points().iter().find(|p| (p.position.x - x).abs() < 1e-3 && p.position.y < 3100.0).unwrap()
    };
    let middle = at(&map, 3600.0);
    assert!((middle.position.y - 3007.5).abs() < 1e-3, "{middle:?}");
    assert_eq!(middle.sigma_dm, 150);
    assert!(middle.observed && middle.observed_s == 30.0);
    // The end points of the stretch pool one side only: k = 2, K = 900 / 1350, 6.67 m.
    let end = at(
        &map,
        3000.0 + 30.0 * seen.iter().map(|p| ((p.x - 3000.0) / 30.0).round() as i32).min().unwrap() as f32,
    );
    assert!((end.position.y - 3000.0 - 20.0 / 3.0).abs() < 1e-2, "{end:?}");
    // Outside the footprint nothing moved.
    assert_eq!(at(&map, 3000.0).position, Vec2::new(3000.0, 3000.0));
    // Seen again at once, with σ 15 m the same 10 m line moves it 2.5 m less far.
    let report =
        map.fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    assert_eq!(report.points_updated, seen.len() as u32);
    let again = at(&map, 3600.0);
    // K = 225 / (225 + 300) = 0.43: 2.5 m of the 2.5 m left go 1.07 m.
    assert!((again.position.y - (3007.5 + 2.5 * 225.0 / 525.0)).abs() < 1e-3, "{again:?}");
}

#[test]
fn a_noisy_frame_that_saw_fire_near_a_ring_keeps_it() {
    // A young fire wholly inside the footprint; the detector's noise put every reported
    // point just outside it. Taken as exact, the ring was not seen and goes; filtered, the
    // frame's report keeps it.
    let ring = ellipse((3000.0, 3000.0), 40.0, 30.0, 12);
    let v = view(3000.0, 3000.0, 0.0, 172.0, 363.0);
    let reported: Vec<Vec2> = (0..5).map(|k| Vec2::new(2900.0 + 40.0 * k as f32, 3190.0)).collect();
    assert!(reported.iter().all(|p| !v.contains(*p)));
    let line = [Line { points: &reported, closed: false }];
    for (sigma, kept) in [(0.0, false), (80.0, true)] {
        let mut map: Map = Map::new(&MapConfig { observation_sigma_m: sigma, ..config() }).unwrap();
        map.load_front(0.0, &[&ring]).unwrap();
        map.fold_observation(10.0, &v, &line, Ground::Unburned).unwrap();
        assert_eq!(map.ring_count() == 1, kept, "σₒ {sigma}");
        // With nothing reported at all, the ring has gone whatever the noise.
        map.fold_observation(11.0, &v, &[], Ground::Burned).unwrap();
        assert!(map.is_empty() || map.ring_count() == 1, "σₒ {sigma}");
    }
}

/// Independent check of every invariant, in f64 and by brute force.
fn check_invariants<const N: usize>(map: &Map<N>, zone_distance_m: f32) {
    let points = map.points();
    assert!(points.len() <= N);
    let mut rings: Vec<&[Point]> = Vec::new();
    let mut start = 0;
    for k in 1..=points.len() {
        if k == points.len() || points[k].ring != points[start].ring {
            assert_eq!(usize::from(points[start].ring), rings.len(), "ring ids must count up from 0");
            rings.push(&points[start..k]);
            start = k;
        }
    }
    assert_eq!(rings.len(), map.ring_count());
    let mut last_zone: Option<u16> = None;
    for ring in &rings {
        let n = ring.len();
        assert!(n >= MIN_RING_POINTS, "ring of {n} points");
        let p: Vec<(f64, f64)> =
            ring.iter().map(|q| (f64::from(q.position.x), f64::from(q.position.y))).collect();
        assert!(p.iter().all(|q| q.0.is_finite() && q.1.is_finite()));
        let area: f64 = (0..n).map(|i| p[i].0 * p[(i + 1) % n].1 - p[(i + 1) % n].0 * p[i].1).sum();
        assert!(area > 0.0, "ring must run counter-clockwise (area {area})");
        for i in 0..n {
            let (a, b) = (p[i], p[(i + 1) % n]);
            assert!((a.0 - b.0).hypot(a.1 - b.1) > 0.0, "zero-length edge");
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let (c, d) = (p[j], p[(j + 1) % n]);
                assert!(!touch64(a, b, c, d), "edges {i} and {j} of a {n}-point ring touch");
            }
        }
        // Zones: a new zone exactly at edges longer than D_f, numbered up along storage.
        for (i, q) in ring.iter().enumerate() {
            if let Some(z) = last_zone {
                let new_zone = i == 0 || q.position.distance(ring[i - 1].position) > zone_distance_m;
                assert_eq!(q.zone, if new_zone { z + 1 } else { z }, "zone numbering at point {i}");
            }
            last_zone = Some(q.zone);
        }
    }
    assert_eq!(map.zone_count(), last_zone.map_or(0, |z| usize::from(z) + 1));
}

fn touch64(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let o =
        |p: (f64, f64), q: (f64, f64), r: (f64, f64)| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
    let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (o1, o2, o3, o4) = (o(a, b, c), o(a, b, d), o(c, d, a), o(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on(a, b, c))
        || (o2 == 0.0 && on(a, b, d))
        || (o3 == 0.0 && on(c, d, a))
        || (o4 == 0.0 && on(c, d, b))
}

#[test]
fn splice_replaces_the_belief_inside_the_footprint() {
    let mut map: Map = Map::new(&config()).unwrap();
    let square: Vec<Vec2> =
        [(0., 0.), (50., 0.), (100., 0.), (100., 50.), (100., 100.), (50., 100.), (0., 100.), (0., 50.)]
            .iter()
            .map(|&(x, y)| Vec2::new(x, y))
            .collect();
    map.load_front(0.0, &[&square]).unwrap();
    assert_eq!(map.len(), 8);
    // Footprint x ∈ [80, 120], y ∈ [30, 70]: only (100, 50) is inside.
    let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
    let seen = [Vec2::new(110.0, 40.0), Vec2::new(110.0, 60.0), Vec2::new(500.0, 500.0)];
    let report =
        map.fold_observation(10.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    assert_eq!(
        pts(&map),
        vec![
            (0., 0.),
            (50., 0.),
            (100., 0.),
            (110., 40.),
            (110., 60.),
            (100., 100.),
            (50., 100.),
            (0., 100.),
            (0., 50.)
        ]
    );
    assert_eq!((report.points_added, report.points_removed, report.points_outside), (2, 1, 1));
    assert_eq!(report.lines_spliced, 1);
    assert!(!report.degraded());
    // The new points are observed at 10 s; the old ones keep their time.
    assert!(map.points()[3].observed && map.points()[3].observed_s == 10.0);
    assert_eq!(map.points()[0].observed_s, 0.0);
    // Shoelace by hand: the square's 10 000 m² plus the trapezoid (100,0)-(110,40)-(110,60)-(100,100)
    // minus nothing: 10 000 + (10·40/2 + 10·20 + 10·40/2) = 10 600 m².
    assert!((0.5 * area2(map.points()) - 10_600.0).abs() < 1e-2);
    // Disagreement: the replaced belief (100, 50) was observed, not predicted: not counted.
    assert_eq!(report.disagreement_count, 0);
}

/// A 100 m square, a point every 10 m, counter-clockwise from the origin.
fn fine_square() -> Vec<Vec2> {
    let mut ring = Vec::new();
    for (from, step) in
        [((0., 0.), (10., 0.)), ((100., 0.), (0., 10.)), ((100., 100.), (-10., 0.)), ((0., 100.), (0., -10.))]
    {
        for k in 0..10 {
            ring.push(Vec2::new(from.0 + step.0 * k as f32, from.1 + step.1 * k as f32));
        }
    }
    ring
}

#[test]
fn a_footprint_without_fire_over_burned_ground_pushes_the_line_beyond_it() {
    // Footprint x ∈ [80, 120], y ∈ [30, 70] on the square's east edge; no line seen.
    // Any heading a multiple of a right angle gives the same square footprint.
    for heading in [0.0, core::f32::consts::FRAC_PI_2, core::f32::consts::PI, -core::f32::consts::FRAC_PI_2] {
        let mut map: Map = Map::new(&config()).unwrap();
        map.load_front(0.0, &[&fine_square()]).unwrap();
        let v = view(100.0, 50.0, heading, 40.0, 40.0);
        let r = map.fold_observation(10.0, &v, &[], Ground::Burned).unwrap();
        // The five points x = 100, y = 30..70 go; the line runs round the footprint's far
        // side: (100, 30), (120, 30), (120, 70), (100, 70), checked now.
        assert_eq!(r.points_removed, 5, "heading {heading}");
        // Just outside it: 0.5 m out for ring 0.
        assert!(!map.points().iter().any(|p| v.contains(p.position)));
        assert!(
            (0.5 * area2(map.points()) - (10_800.0 + 20.0 + 20.5)).abs() < 0.5,
            "{}",
            0.5 * area2(map.points())
        );
        let new: Vec<(f32, f32)> = map
            .points()
            .iter()
            .filter(|p| p.observed_s == 10.0 && !p.observed)
            .map(|p| (p.position.x, p.position.y))
            .collect();
        let want = [(100.0, 29.5), (120.5, 29.5), (120.5, 70.5), (100.0, 70.5)];
        assert_eq!(new.len(), want.len(), "heading {heading}: {new:?}");
        for (got, want) in new.iter().zip(want) {
            assert!(
                (got.0 - want.0).abs() < 1e-3 && (got.1 - want.1).abs() < 1e-3,
                "heading {heading}: {new:?}"
            );
        }
    }
}

#[test]
fn a_footprint_without_fire_over_unburned_ground_removes_the_line_in_it() {
    let mut map: Map = Map::new(&config()).unwrap();
    map.load_front(0.0, &[&fine_square()]).unwrap();
    let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
    let r = map.fold_observation(10.0, &v, &[], Ground::Unburned).unwrap();
    // Straight across from (100, 20) to (100, 80): the square's area, no point in the
    // footprint, none checked now (the fire may come yet).
    assert_eq!(r.points_removed, 5);
    assert!((0.5 * area2(map.points()) - 10_000.0).abs() < 0.5);
    assert!(!map.points().iter().any(|p| v.contains(p.position) || p.observed_s == 10.0));
}

#[test]
fn a_stretch_across_a_footprint_corner_goes_round_the_corner() {
    // Footprint x ∈ [90, 130], y ∈ [80, 120] holds the square's corner (100, 100).
    let v = view(110.0, 100.0, 0.0, 40.0, 40.0);
    // Burned: round the far side of the footprint grown by 0.5 m, [89.5, 130.5]²-ish.
    let burned = 10_000.0 + 41.0 * 41.0 - 10.5 * 20.5;
    // Unburned: straight from (100, 70) to (80, 100), cutting 20 × 30 / 2 m².
    for (ground, area) in [(Ground::Burned, burned), (Ground::Unburned, 10_000.0 - 300.0)] {
        let mut map: Map = Map::new(&config()).unwrap();
        map.load_front(0.0, &[&fine_square()]).unwrap();
        map.fold_observation(10.0, &v, &[], ground).unwrap();
        assert!((0.5 * area2(map.points()) - area).abs() < 0.5, "{ground:?}: {}", 0.5 * area2(map.points()));
    }
}

#[test]
fn two_rings_seen_burned_between_them_merge() {
    // Two squares 20 m apart; a footprint over the gap, x ∈ [80, 140], y ∈ [30, 70],
    // sees no line and burned ground: the fires have met there.
    let mut map: Map = Map::new(&config()).unwrap();
    let east: Vec<Vec2> = fine_square().iter().map(|p| Vec2::new(p.x + 120.0, p.y)).collect();
    map.load_front(0.0, &[&fine_square(), &east]).unwrap();
    let v = view(110.0, 50.0, 0.0, 60.0, 40.0);
    map.fold_observation(10.0, &v, &[], Ground::Burned).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 20.0).unwrap();
    assert_eq!(map.rings().count(), 1, "{r:?}");
    assert!(
        !map.points().iter().any(|p| v.contains(p.position) && p.position.y > 30.5 && p.position.y < 69.5)
    );
}

#[test]
fn disagreement_measures_distance_to_the_predicted_belief() {
    let mut map: Map = Map::new(&config()).unwrap();
    let square: Vec<Vec2> = [(0., 0.), (100., 0.), (100., 50.), (100., 100.), (0., 100.)]
        .iter()
        .map(|&(x, y)| Vec2::new(x, y))
        .collect();
    map.load_front(0.0, &[&square]).unwrap();
    map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert!(map.points().iter().all(|p| !p.observed));
    let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
    // The belief's edge is x = 100; observed points 7 m and 9 m beyond it.
    let seen = [Vec2::new(107.0, 40.0), Vec2::new(109.0, 60.0)];
    let r =
        map.fold_observation(20.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    assert_eq!(r.disagreement_count, 2);
    assert!((r.disagreement_mean_m().unwrap() - 8.0).abs() < 1e-4);
    assert!((r.disagreement_max_m - 9.0).abs() < 1e-4);
}

#[test]
fn rejected_inputs_leave_the_map_untouched() {
    let mut map: Map = Map::new(&config()).unwrap();
    let ring = ellipse((3000.0, 3000.0), 500.0, 300.0, 64);
    map.load_front(0.0, &[&ring]).unwrap();
    let before = map.points().to_vec();
    let v = view(3500.0, 3000.0, 0.5, 172.5, 363.4);
    let nan = [Vec2::new(3500.0, f32::NAN)];
    assert_eq!(
        map.fold_observation(1.0, &v, &[Line { points: &nan, closed: false }], Ground::Unburned),
        Err(Error::NonFinitePoint)
    );
    assert_eq!(map.fold_observation(f32::NAN, &v, &[], Ground::Unburned), Err(Error::NonFiniteTime));
    assert_eq!(
        map.fold_observation(1.0, &v, &[Line { points: &[], closed: false }], Ground::Unburned),
        Err(Error::EmptyLine)
    );
    let two = [Vec2::new(3500.0, 3000.0), Vec2::new(3501.0, 3001.0)];
    assert_eq!(
        map.fold_observation(1.0, &v, &[Line { points: &two, closed: true }], Ground::Unburned),
        Err(Error::RingTooSmall)
    );
    let many = [Line { points: &two, closed: false }; MAX_LINES + 1];
    assert_eq!(map.fold_observation(1.0, &v, &many, Ground::Unburned), Err(Error::TooManyLines));
    let clockwise: Vec<Vec2> = ring.iter().rev().copied().collect();
    assert_eq!(map.load_front(1.0, &[&clockwise]), Err(Error::NotCounterClockwise));
    let bow_tie =
        [Vec2::new(0.0, 0.0), Vec2::new(100.0, 100.0), Vec2::new(100.0, 0.0), Vec2::new(0.0, 100.0)];
    assert_eq!(map.load_front(1.0, &[&bow_tie]), Err(Error::NotSimple));
    let repeated = [Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(0.0, 100.0)];
    assert_eq!(map.load_front(1.0, &[&repeated]), Err(Error::NotSimple));
    assert_eq!(map.load_front(1.0, &[&two]), Err(Error::RingTooSmall));
    assert_eq!(map.load_front(1.0, &[ring.as_slice(); MAX_RINGS + 1]), Err(Error::TooManyRings));
    assert_eq!(map.advance(&Persistence { span_s: 0.0 }, 5.0), Err(Error::BadSpan));
    assert_eq!(map.advance(&Persistence { span_s: 100.0 }, -5.0), Err(Error::TimeWentBackwards));
    assert_eq!(map.points(), &before[..]);
    assert_eq!(crate::Error::from(Error::NotSimple).to_string(), "map: a ring crosses itself");
}

#[test]
fn zones_split_at_edges_longer_than_d_f() {
    let mut map: Map = Map::new(&config()).unwrap();
    let ring: Vec<Vec2> = [
        (0., 0.),
        (100., 0.),
        (2000., 0.),
        (2100., 0.),
        (2100., 100.),
        (2000., 100.),
        (100., 100.),
        (0., 100.),
    ]
    .iter()
    .map(|&(x, y)| Vec2::new(x, y))
    .collect();
    map.load_front(0.0, &[&ring]).unwrap();
    assert_eq!(map.zone_count(), 2);
    check_invariants(&map, 500.0);
    let west = map.points().iter().filter(|p| p.position.x < 1000.0).map(|p| p.zone).collect::<Vec<_>>();
    let east = map.points().iter().filter(|p| p.position.x > 1000.0).map(|p| p.zone).collect::<Vec<_>>();
    assert_eq!(west.len(), 4);
    assert!(west.iter().all(|&z| z == west[0]) && east.iter().all(|&z| z == east[0]) && west[0] != east[0]);
    // A second ring is a zone of its own.
    let small = ellipse((5000.0, 5000.0), 100.0, 100.0, 20);
    map.load_front(0.0, &[&ring, &small]).unwrap();
    assert_eq!((map.ring_count(), map.zone_count()), (2, 3));
}

#[test]
fn an_advance_that_crosses_its_ring_in_many_places_is_repaired_not_frozen() {
    // A comb: a circle of radius 1000 m cut by 20 slots 6 m wide and 100 m deep. Every
    // point goes 5 m outward and 8 m around toward its nearest slot: across the front,
    // each slot's walls close 16 m on a 6 m gap, 20 bays closing at once, more than the
    // repair rounds revert one at a time.
    const SLOTS: usize = 20;
    const ARC_POINTS: usize = 10;
    const HALF_WIDTH_RAD: f32 = 0.003;
    const SECTOR: f32 = core::f32::consts::TAU / SLOTS as f32;
    let centre = Vec2::new(3000.0, 3000.0);
    let at = |a: f32, r: f32| centre + Vec2::new(libm::cosf(a), libm::sinf(a)) * r;
    struct Comb;
    impl Forecast for Comb {
        fn span_s(&self) -> f32 {
            10.0
        }
        fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
            let d = p - Vec2::new(3000.0, 3000.0);
            let radial = d * (1.0 / d.norm());
            // Counter-clockwise when the nearest slot lies ahead.
            let a = libm::atan2f(d.y, d.x).rem_euclid(SECTOR);
            let toward = if a > SECTOR / 2.0 { 1.0 } else { -1.0 };
            p + radial * 5.0 + Vec2::new(-radial.y, radial.x) * (8.0 * toward)
        }
    }
    let mut ring = Vec::new();
    for k in 0..SLOTS {
        let (a0, a1) = (k as f32 * SECTOR + HALF_WIDTH_RAD, (k + 1) as f32 * SECTOR - HALF_WIDTH_RAD);
        for j in 0..ARC_POINTS {
            ring.push(at(a0 + (a1 - a0) * (j as f32 + 0.5) / ARC_POINTS as f32, 1000.0));
        }
        let wall = [1000.0, 975.0, 950.0, 925.0, 900.0];
        ring.extend(wall.iter().map(|&r| at(a1, r)));
        ring.extend(wall.iter().rev().map(|&r| at(a1 + 2.0 * HALF_WIDTH_RAD, r)));
    }
    let mut map: Map = Map::new(&config()).unwrap();
    map.load_front(0.0, &[&ring]).unwrap();
    assert_eq!(map.points().len(), SLOTS * (ARC_POINTS + 10));
    let r = map.advance(&Comb, 10.0).unwrap();
    assert_eq!(r.rings_frozen, 0, "{r:?}");
    assert!(r.reverted >= 2 * SLOTS as u32, "{r:?}");
    let mut grid = Grid::<1024> { heads: [NIL; GRID_BUCKETS], next: [0; 1024], marks: [false; 1024] };
    assert_eq!(ring_problem(&mut grid, map.points()), None, "the ring stays simple");
    // The arcs between the slots went straight out.
    let mut away = 0;
    for (p, old) in map.points().iter().zip(&ring) {
        let a = libm::atan2f(old.y - 3000.0, old.x - 3000.0).rem_euclid(SECTOR);
        if (a - SECTOR / 2.0).abs() < SECTOR / 4.0 {
            let radius = p.position.distance(centre);
            assert!((radius - 1005.0).abs() < 0.01, "radius {radius}");
            away += 1;
        }
    }
    assert!(away >= SLOTS * ARC_POINTS / 2, "{away} points between the slots");
}

#[test]
fn advance_moves_unobserved_points_outward_only() {
    struct Radial(f32);
    impl Forecast for Radial {
        fn span_s(&self) -> f32 {
            100.0
        }
        fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
            let d = p - Vec2::new(3000.0, 3000.0);
            p + d * (self.0 / d.norm())
        }
    }
    let mut map: Map = Map::new(&config()).unwrap();
    let ring = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
    map.load_front(0.0, &[&ring]).unwrap();
    let r = map.advance(&Radial(50.0), 10.0).unwrap();
    assert_eq!((r.moved, r.held, r.reverted), (200, 0, 0));
    for p in map.points() {
        let radius = p.position.distance(Vec2::new(3000.0, 3000.0));
        assert!((radius - 1005.0).abs() < 0.01, "radius {radius}");
        assert!(!p.observed);
    }
    // Inward motion is refused: a spreading front leaves its zone's centre.
    let before = map.points().to_vec();
    let r = map.advance(&Radial(-50.0), 20.0).unwrap();
    assert_eq!((r.moved, r.held), (0, 200));
    assert_eq!(pts(&map), before.iter().map(|p| (p.position.x, p.position.y)).collect::<Vec<_>>());
    // Points observed at `now` keep their observed position.
    let v = view(4005.0, 3000.0, 0.0, 172.5, 363.4);
    let seen: Vec<Vec2> =
        ellipse((3000.0, 3000.0), 1010.0, 1010.0, 400).into_iter().filter(|p| v.contains(*p)).collect();
    let seen: Vec<Vec2> = {
        // In counter-clockwise order, starting below the x axis.
        let mut s = seen;
        s.sort_by(|a, b| (a.y).partial_cmp(&b.y).unwrap());
        s
    };
    map.fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    let observed: Vec<Point> = map.points().iter().filter(|p| p.observed).copied().collect();
    assert_eq!(observed.len(), seen.len());
    map.advance(&Radial(50.0), 30.0).unwrap();
    for p in &observed {
        assert!(map.points().contains(p), "an observed point moved");
    }
    check_invariants(&map, 500.0);
}

#[test]
fn advance_moves_points_across_the_front_not_along_it() {
    // 50 m outward and 80 m counter-clockwise along the circle, per span.
    struct Swirl;
    impl Forecast for Swirl {
        fn span_s(&self) -> f32 {
            100.0
        }
        fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
            let d = p - Vec2::new(3000.0, 3000.0);
            let radial = d * (1.0 / d.norm());
            p + radial * 50.0 + Vec2::new(-radial.y, radial.x) * 80.0
        }
    }
    let mut map: Map = Map::new(&config()).unwrap();
    let ring = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
    map.load_front(0.0, &[&ring]).unwrap();
    let before = map.points().to_vec();
    let r = map.advance(&Swirl, 100.0).unwrap();
    assert_eq!((r.moved, r.held, r.reverted, r.rings_frozen), (200, 0, 0, 0));
    // Each point went 50 m straight out: its bearing from the centre is unchanged.
    for (p, old) in map.points().iter().zip(&before) {
        let (d, d0) = (p.position - Vec2::new(3000.0, 3000.0), old.position - Vec2::new(3000.0, 3000.0));
        assert!((d.norm() - 1050.0).abs() < 0.05, "radius {}", d.norm());
        assert!((d.x * d0.y - d.y * d0.x).abs() / (d.norm() * d0.norm()) < 1e-5, "{p:?} slid from {old:?}");
    }
    check_invariants(&map, 500.0);
}

fn square(x0: f32, y0: f32, side: f32) -> [Vec2; 4] {
    [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(u, v)| Vec2::new(x0 + side * u, y0 + side * v))
}

/// `got` is `want` read from some starting point (rings may be rotated).
fn same_cycle(got: &[(f32, f32)], want: &[(f32, f32)]) -> bool {
    got.len() == want.len()
        && (0..want.len()).any(|k| got.iter().zip(want.iter().cycle().skip(k)).all(|(g, w)| g == w))
}

#[test]
fn fold_reports_add_up() {
    let a = FoldReport {
        points_added: 3,
        lines_spliced: 1,
        disagreement_max_m: 5.0,
        disagreement_count: 2,
        ..FoldReport::default()
    };
    let b = FoldReport {
        points_added: 4,
        splices_rejected: 1,
        reduced: true,
        disagreement_max_m: 2.0,
        disagreement_sum_m: 6.0,
        disagreement_count: 3,
        ..FoldReport::default()
    };
    let mut sum = FoldReport::default();
    sum.add(&a);
    sum.add(&b);
    assert_eq!((sum.points_added, sum.lines_spliced, sum.splices_rejected), (7, 1, 1));
    assert!(sum.reduced && !sum.abandoned && sum.degraded());
    assert_eq!((sum.disagreement_max_m, sum.disagreement_sum_m, sum.disagreement_count), (5.0, 6.0, 5));
}

#[test]
fn memory_is_as_documented() {
    assert_eq!(core::mem::size_of::<Point>(), 20);
    assert_eq!(core::mem::size_of::<Map<1024>>(), 46_152);
}

#[test]
fn fires_that_meet_merge_into_the_outline_of_their_union() {
    // Squares (0..200)² and (100..300)², hand-traced union: the crossings at (200, 100)
    // and (100, 200) join them; the corners (200, 200) and (100, 100) are burned ground.
    let mut map: Map = Map::new(&config()).unwrap();
    map.load_front(0.0, &[&square(0.0, 0.0, 200.0), &square(100.0, 100.0, 200.0)]).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert_eq!((r.rings_merged, r.rings_inside_removed, r.merges_refused), (1, 0, 0));
    assert_eq!(map.ring_count(), 1);
    let want = [
        (0.0, 0.0),
        (200.0, 0.0),
        (200.0, 100.0),
        (300.0, 100.0),
        (300.0, 300.0),
        (100.0, 300.0),
        (100.0, 200.0),
        (0.0, 200.0),
    ];
    assert!(same_cycle(&pts(&map), &want), "{:?}", pts(&map));
    check_invariants(&map, 500.0);

    // A ring inside another is burned ground: removed; rings that only touch stay apart.
    map.load_front(0.0, &[&square(0.0, 0.0, 300.0), &square(100.0, 100.0, 50.0)]).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert_eq!((r.rings_merged, r.rings_inside_removed, r.merges_refused), (0, 1, 0));
    assert!(same_cycle(&pts(&map), &[(0.0, 0.0), (300.0, 0.0), (300.0, 300.0), (0.0, 300.0)]));
    map.load_front(0.0, &[&square(0.0, 0.0, 100.0), &square(100.0, 100.0, 100.0)]).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert_eq!((r.rings_merged, r.merges_refused, map.ring_count()), (0, 1, 2));
    // A ring touching one that merges is refused once per advance, not once per pass.
    let corner = square(-100.0, -100.0, 100.0);
    map.load_front(0.0, &[&corner, &square(0.0, 0.0, 200.0), &square(100.0, 100.0, 200.0)]).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert_eq!((r.rings_merged, r.merges_refused, map.ring_count()), (1, 1, 2));
    map.load_front(0.0, &[&square(0.0, 0.0, 100.0), &square(500.0, 0.0, 100.0)]).unwrap();
    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
    assert_eq!((r.rings_merged, r.rings_inside_removed, r.merges_refused, map.ring_count()), (0, 0, 0, 2));
}

/// Even-odd point-in-polygon in f64, independent of the map's.
fn inside64(ring: &[(f64, f64)], (x, y): (f64, f64)) -> bool {
    let mut inside = false;
    for (k, &(ax, ay)) in ring.iter().enumerate() {
        let (bx, by) = ring[(k + 1) % ring.len()];
        if (ay > y) != (by > y) && x < ax + (y - ay) / (by - ay) * (bx - ax) {
            inside = !inside;
        }
    }
    inside
}

#[test]
fn merged_rings_cover_what_the_two_fires_burned() {
    // Two random ellipses: after the advance, a lattice point is burned in the map iff it
    // lies in either ellipse (but for points within a few metres of an edge, where the
    // polygon and the lattice disagree by rounding), and the rings stay simple.
    let mut runner = runner(64, 5);
    runner
        .run(
            &(
                (-300.0f64..300.0, -300.0f64..300.0),
                (100.0f64..400.0, 60.0f64..300.0),
                (100.0f64..400.0, 60.0f64..300.0),
                12usize..80,
            ),
            |((dx, dy), (a1, b1), (a2, b2), n)| {
                let e1 = ellipse((2000.0, 2000.0), a1, b1, n);
                let e2 = ellipse((2000.0 + dx, 2000.0 + dy), a2, b2, n + 7);
                let mut map: Map = Map::new(&config()).unwrap();
                map.load_front(0.0, &[&e1, &e2]).unwrap();
                let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
                prop_assert_eq!(r.merges_refused, 0);
                check_invariants(&map, 500.0);
                let to64 = |ring: &[Vec2]| -> Vec<(f64, f64)> {
                    ring.iter().map(|p| (f64::from(p.x), f64::from(p.y))).collect()
                };
                let (p1, p2) = (to64(&e1), to64(&e2));
                let rings: Vec<Vec<(f64, f64)>> = map
                    .rings()
                    .map(|ring| {
                        ring.iter().map(|p| (f64::from(p.position.x), f64::from(p.position.y))).collect()
                    })
                    .collect();
                let near_edge = |ring: &[(f64, f64)], q: (f64, f64)| {
                    (0..ring.len()).any(|k| {
                        let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                        let d = distance_to_segment(
                            Vec2::new(q.0 as f32, q.1 as f32),
                            Vec2::new(a.0 as f32, a.1 as f32),
                            Vec2::new(b.0 as f32, b.1 as f32),
                        );
                        d < 1.0
                    })
                };
                for i in 0..40 {
                    for j in 0..40 {
                        let q = (1500.0 + 25.0 * f64::from(i), 1500.0 + 25.0 * f64::from(j));
                        if near_edge(&p1, q) || near_edge(&p2, q) {
                            continue;
                        }
                        let burned = inside64(&p1, q) || inside64(&p2, q);
                        let believed = rings.iter().filter(|ring| inside64(ring, q)).count();
                        // Exactly one ring: no burned point is claimed by two rings any more.
                        prop_assert_eq!(believed, usize::from(burned), "at {:?}", q);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn resample_keeps_the_spacing() {
    let mut map: Map = Map::new(&config()).unwrap();
    let square = [Vec2::new(0.0, 0.0), Vec2::new(300.0, 0.0), Vec2::new(300.0, 300.0), Vec2::new(0.0, 300.0)];
    map.load_front(0.0, &[&square]).unwrap();
    let r = map.resample();
    assert_eq!(map.len(), 40);
    assert_eq!((r.inserted, r.merged, r.coarsened), (36, 0, false));
    for ring in map.rings() {
        for (a, b) in edges(ring) {
            assert!((a.position.distance(b.position) - 30.0).abs() < 1e-3);
        }
    }
    assert!(map.points().iter().filter(|p| !p.observed).count() == 36);
    // A dense ring merges down to about one point per spacing.
    let dense = ellipse((3000.0, 3000.0), 100.0, 100.0, 400);
    map.load_front(0.0, &[&dense]).unwrap();
    map.resample();
    let n = map.len();
    assert!((14..=28).contains(&n), "{n} points on a 628 m ring");
    for (a, b) in edges(map.points()) {
        let d = a.position.distance(b.position);
        assert!((22.5..=45.0).contains(&d), "edge of {d} m");
    }
    check_invariants(&map, 500.0);
}

#[test]
fn capacity_overflow_degrades_visibly() {
    let mut map: Map<64> = Map::new(&config()).unwrap();
    let big = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
    let r = map.load_front(0.0, &[&big]).unwrap();
    assert!(r.reduced && map.len() <= 64);
    check_invariants(&map, 500.0);
    // 6283 m at 30 m would be 209 points: coarsened to fit 7/8 of 64.
    let r = map.resample();
    assert!(r.coarsened && r.spacing_m > 30.0 && map.len() <= 56, "{r:?}, {} points", map.len());
    check_invariants(&map, 500.0);
    // An observation with more points than room: the map is thinned first.
    let v = view(4000.0, 3000.0, 0.0, 172.5, 363.4);
    let seen: Vec<Vec2> = (0..40).map(|k| Vec2::new(4010.0, 2850.0 + 7.5 * k as f32)).collect();
    let r =
        map.fold_observation(5.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
    assert!(r.reduced && r.degraded(), "{r:?}");
    assert!(map.len() <= 64);
    check_invariants(&map, 500.0);
}

#[test]
fn closed_lines_replace_or_start_rings() {
    let mut map: Map = Map::new(&config()).unwrap();
    let a = ellipse((3000.0, 3000.0), 50.0, 40.0, 16);
    map.load_front(0.0, &[&a]).unwrap();
    let v = view(3000.0, 3000.0, 0.0, 172.5, 363.4);
    let seen = ellipse((3010.0, 3000.0), 60.0, 45.0, 20);
    let r = map.fold_observation(5.0, &v, &[Line { points: &seen, closed: true }], Ground::Unburned).unwrap();
    assert_eq!((r.rings_replaced, map.ring_count(), map.len()), (1, 1, 20));
    // A fire far from every ring starts one.
    let v2 = view(1000.0, 1000.0, 0.0, 172.5, 363.4);
    let spot = ellipse((1000.0, 1000.0), 30.0, 30.0, 8);
    let r =
        map.fold_observation(6.0, &v2, &[Line { points: &spot, closed: true }], Ground::Unburned).unwrap();
    assert_eq!((r.rings_added, map.ring_count()), (1, 2));
    // A ring wholly inside a footprint that sees nothing is gone.
    let r = map.fold_observation(7.0, &v2, &[], Ground::Unburned).unwrap();
    assert_eq!((r.rings_removed, map.ring_count()), (1, 1));
    check_invariants(&map, 500.0);
}

/// The true front of the property test: a wobbly ellipse growing with time.
fn true_front(t: f64, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            let r = (1.0 + 0.12 * (3.0 * th + 0.3).sin()) * (1.0 + 0.0004 * t);
            Vec2::new(
                (3000.0 + 700.0 * r * th.cos() + 0.2 * t) as f32,
                (3000.0 + 450.0 * r * th.sin()) as f32,
            )
        })
        .collect()
}

/// What a footprint sees of a ring: its runs inside the footprint, in ring order.
fn observe(front: &[Vec2], v: &View, noise: &mut SplitMix64, noise_m: f32) -> (Vec<Vec<Vec2>>, bool) {
    let n = front.len();
    let inside: Vec<bool> = front.iter().map(|p| v.contains(*p)).collect();
    if inside.iter().all(|&b| b) {
        return (vec![front.to_vec()], true);
    }
    let Some(start) = (0..n).find(|&k| !inside[k]) else { return (vec![], false) };
    let mut lines = Vec::new();
    let mut cur: Vec<Vec2> = Vec::new();
    for d in 1..=n {
        let k = (start + d) % n;
        if inside[k] {
            let jitter = Vec2::new(noise_m * (2.0 * unit(noise) - 1.0), noise_m * (2.0 * unit(noise) - 1.0));
            cur.push(front[k] + jitter);
        } else if !cur.is_empty() {
            lines.push(std::mem::take(&mut cur));
        }
    }
    (lines, false)
}

#[derive(Clone, Debug)]
enum Op {
    Fold { angle: f32, offset_m: f32, heading: f32, noise_m: f32 },
    Advance { dt_s: f32, rate: f32, swirl: f32 },
    Resample,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (0.0f32..std::f32::consts::TAU, -250.0f32..250.0, -3.2f32..3.2, 0.0f32..4.0)
            .prop_map(|(angle, offset_m, heading, noise_m)| Op::Fold { angle, offset_m, heading, noise_m }),
        2 => (1.0f32..40.0, -1.0f32..3.0, -0.5f32..0.5).prop_map(|(dt_s, rate, swirl)| Op::Advance { dt_s, rate, swirl }),
        1 => Just(Op::Resample),
    ]
}

/// A forecast that spreads radially at `rate` m/s and swirls around the centre.
struct Field {
    rate: f32,
    swirl: f32,
}

impl Forecast for Field {
    fn span_s(&self) -> f32 {
        100.0
    }
    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        let d = p - Vec2::new(3000.0, 3000.0);
        let n = d.norm().max(1.0);
        p + d * (100.0 * self.rate / n) + Vec2::new(-d.y, d.x) * (self.swirl / n * 100.0)
    }
}

/// Runs `ops` from the true front at 300 s, checking every invariant after every step;
/// returns (lines spliced, points moved, splices refused, folds that reduced the map).
fn run_sequence<const N: usize>(ops: &[Op], rng: &mut SplitMix64) -> [u32; 4] {
    let mut counts = [0u32; 4];
    let cfg = config();
    let mut map: Map<N> = Map::new(&cfg).unwrap();
    let mut t = 300.0f32;
    let truth = true_front(f64::from(t), 256);
    map.load_front(t, &[&truth]).unwrap();
    check_invariants(&map, cfg.zone_distance_m);
    let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
    for op in ops {
        match *op {
            Op::Fold { angle, offset_m, heading, noise_m } => {
                t += 1.0;
                let truth = true_front(f64::from(t), 256);
                let k = ((angle / std::f32::consts::TAU) * 256.0) as usize % 256;
                let centre = truth[k] + (truth[k] - Vec2::new(3000.0, 3000.0)) * (offset_m / 800.0);
                let v = fp.at(&State { position: centre, speed_m_s: 18.0, heading_rad: heading });
                let (lines, closed) = observe(&truth, &v, rng, noise_m);
                let lines: Vec<Line<'_>> =
                    lines.iter().take(MAX_LINES).map(|l| Line { points: l, closed }).collect();
                let before = map.points().to_vec();
                let r = map.fold_observation(t, &v, &lines, Ground::Unburned).unwrap();
                if r.abandoned {
                    assert_eq!(map.points(), &before[..]);
                }
                counts[0] += r.lines_spliced;
                counts[2] += r.splices_rejected;
                counts[3] += u32::from(r.reduced);
            }
            Op::Advance { dt_s, rate, swirl } => {
                t += dt_s;
                counts[1] += map.advance(&Field { rate, swirl }, t).unwrap().moved;
            }
            Op::Resample => {
                map.resample();
            }
        }
        check_invariants(&map, cfg.zone_distance_m);
    }
    counts
}

fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = RunnerConfig { cases, failure_persistence: None, ..RunnerConfig::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

#[test]
fn rings_stay_ordered_and_simple_under_random_observations() {
    let mut runner = runner(48, 7);
    let total = std::cell::Cell::new([0u32; 4]);
    runner
        .run(&(proptest::collection::vec(op(), 1..40), any::<u64>()), |(ops, seed)| {
            let mut rng = SplitMix64::new(seed);
            let c = run_sequence::<1024>(&ops, &mut rng);
            total.set(core::array::from_fn(|k| total.get()[k] + c[k]));
            Ok(())
        })
        .unwrap();
    let [spliced, moved, refused, reduced] = total.get();
    println!(
        "1024 points: {spliced} lines spliced, {moved} points advanced, {refused} splices refused, {reduced} reductions"
    );
    // The sequences must exercise what they check.
    assert!(spliced > 200 && moved > 10_000, "{:?}", total.get());
}

#[test]
fn a_small_map_degrades_but_stays_valid() {
    let mut runner = runner(24, 9);
    let total = std::cell::Cell::new([0u32; 4]);
    runner
        .run(&(proptest::collection::vec(op(), 1..30), any::<u64>()), |(ops, seed)| {
            let mut rng = SplitMix64::new(seed);
            let c = run_sequence::<96>(&ops, &mut rng);
            total.set(core::array::from_fn(|k| total.get()[k] + c[k]));
            Ok(())
        })
        .unwrap();
    let [spliced, _, refused, reduced] = total.get();
    println!("96 points: {spliced} lines spliced, {refused} splices refused, {reduced} reductions");
    assert!(spliced > 50 && reduced > 5, "{:?}", total.get());
}

#[test]
fn the_spatial_hash_and_the_direct_pass_agree_with_brute_force() {
    let mut runner = runner(256, 3);
    let grid = std::cell::RefCell::new(Grid::<1024> {
        heads: [NIL; GRID_BUCKETS],
        next: [NIL; 1024],
        marks: [false; 1024],
    });
    runner
        .run(&proptest::collection::vec((0.0f32..std::f32::consts::TAU, 50.0f32..400.0), 3..60), |spokes| {
            // A polygon from random spokes: often self-intersecting, sometimes not.
            let ring: Vec<Point> = spokes
                .iter()
                .map(|&(a, r)| Point {
                    position: Vec2::new(1000.0 + r * a.cos(), 1000.0 + r * a.sin()),
                    observed_s: 0.0,
                    ring: 0,
                    zone: 0,
                    observed: true,
                    sigma_dm: 0,
                })
                .collect();
            let n = ring.len();
            let p: Vec<(f64, f64)> =
                ring.iter().map(|q| (f64::from(q.position.x), f64::from(q.position.y))).collect();
            let mut brute = false;
            for i in 0..n {
                for j in i + 2..n {
                    if !(i == 0 && j == n - 1) && touch64(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]) {
                        brute = true;
                    }
                }
            }
            prop_assert_eq!(grid.borrow_mut().first_crossing(&ring, None).is_some(), brute);
            // Only edges marked new checked against all: finds a crossing iff one involves them.
            let marks: Vec<bool> = (0..n).map(|k| k % 3 == 0).collect();
            let mut brute_marked = false;
            for i in 0..n {
                for j in i + 2..n {
                    if !(i == 0 && j == n - 1)
                        && (marks[i] || marks[j])
                        && touch64(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])
                    {
                        brute_marked = true;
                    }
                }
            }
            prop_assert_eq!(grid.borrow_mut().first_crossing(&ring, Some(&marks)).is_some(), brute_marked);
            // At most 20 of 60 marked: the direct pass answers, and the same.
            prop_assert_eq!(crossing_of_few(&ring, &marks).map(|c| c.is_some()), Some(brute_marked));
            let all = vec![true; n];
            let direct = crossing_of_few(&ring, &all).map(|c| c.is_some());
            prop_assert_eq!(direct, (n <= FEW_MARKED).then_some(brute));
            Ok(())
        })
        .unwrap();
}

#[test]
fn a_map_built_in_place_over_a_used_one_is_a_new_one() {
    let mut used: Box<Map> = Box::new(Map::new(&config()).unwrap());
    used.load_front(0.0, &[&ellipse((3000.0, 3000.0), 400.0, 300.0, 80)]).unwrap();
    let _ = used.resample();
    let mut slot = Box::new(core::mem::MaybeUninit::new(*used));
    assert!(Map::new_in(&mut slot, &MapConfig { width_m: -1.0, ..config() }).is_err());
    let other = MapConfig { observation_sigma_m: 25.0, ..config() };
    let built = Map::new_in(&mut slot, &other).unwrap();
    let fresh: Box<Map> = Box::new(Map::new(&other).unwrap());
    // Debug prints every field, arrays whole: equal text is an equal map.
    assert_eq!(format!("{built:?}"), format!("{fresh:?}"));
}
