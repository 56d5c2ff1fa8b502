//! Property tests of the belief map through its public API. `map/tests.rs`'s property
//! tests fly a coherent fire (footprints that see the true front); these throw arbitrary finite
//! input at it: lines anywhere, in either direction, crossing themselves or the belief;
//! footprints of any size and heading; forecasts that jump, shrink, swirl or return
//! non-finite positions; fronts that must be refused. After every call: every point finite,
//! counts within capacity, rings and zones well formed, nothing lost without the report
//! saying so, and a refused input changes nothing (a twin map that never saw the refused
//! inputs stays identical). The runner is seeded, so a failure reproduces.

use firetrack_core::Vec2;
use firetrack_core::camera::{Footprint, View};
use firetrack_core::config::MapConfig;
use firetrack_core::map::{
    Error, Forecast, Frame, Ground, Line, MAX_LINES, MAX_RINGS, MIN_RING_POINTS, Map, Point,
};
use firetrack_core::uav::State;
use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, RngAlgorithm, TestRng, TestRunner};

const CENTRE: Vec2 = Vec2::new(3000.0, 3000.0);

/// A piece of observed line, placed relative to the footprint's angle around [`CENTRE`].
#[derive(Clone, Debug)]
enum LineSpec {
    /// An arc of the circle of radius `r_m` from `da` to `da + span` radians past the
    /// footprint's angle (a negative span runs clockwise), each point jittered.
    Arc { r_m: f32, da: f32, span: f32, jitter: Vec<(f32, f32)>, closed: bool },
    /// Points scattered over the footprint, in fractions of its half-extents.
    Scatter { points: Vec<(f32, f32)>, closed: bool },
}

/// A forecast of the kind the predictor could fly, or a broken one.
#[derive(Clone, Copy, Debug)]
enum ForecastSpec {
    /// Outward from the centre at `rate` m per span (inward when negative).
    Radial(f32),
    /// Everything moves by the same vector.
    Shift(f32, f32),
    /// Around the centre by this many radians per span.
    Swirl(f32),
    /// Every point to the same place.
    Collapse,
    /// Non-finite or absurd positions for some points.
    Broken(u8),
}

#[derive(Clone, Debug)]
enum Op {
    /// Replace the belief by rings of `n` points around the centre (may be refused).
    Load {
        rings: Vec<(f32, f32, Vec<f32>)>,
        reversed: bool,
    },
    Fold {
        angle: f32,
        offset_m: f32,
        heading: f32,
        along_m: f32,
        across_m: f32,
        lines: Vec<LineSpec>,
        burned: bool,
    },
    Advance {
        dt_s: f32,
        span_s: f32,
        forecast: ForecastSpec,
    },
    Resample,
    /// An input the map must refuse.
    Refused(u8),
}

fn line_spec() -> impl Strategy<Value = LineSpec> {
    prop_oneof![
        4 => (
            20.0f32..1800.0,
            -0.6f32..0.6,
            -1.2f32..1.2,
            proptest::collection::vec((-8.0f32..8.0, -8.0f32..8.0), 1..60),
            proptest::bool::weighted(0.15),
        )
            .prop_map(|(r_m, da, span, jitter, closed)| LineSpec::Arc { r_m, da, span, jitter, closed }),
        1 => (proptest::collection::vec((-1.2f32..1.2, -1.2f32..1.2), 1..12), proptest::bool::weighted(0.2))
            .prop_map(|(points, closed)| LineSpec::Scatter { points, closed }),
    ]
}

fn forecast_spec() -> impl Strategy<Value = ForecastSpec> {
    prop_oneof![
        4 => (-60.0f32..150.0).prop_map(ForecastSpec::Radial),
        1 => (-200.0f32..200.0, -200.0f32..200.0).prop_map(|(x, y)| ForecastSpec::Shift(x, y)),
        1 => (-0.5f32..0.5).prop_map(ForecastSpec::Swirl),
        1 => Just(ForecastSpec::Collapse),
        1 => any::<u8>().prop_map(ForecastSpec::Broken),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => (
            proptest::collection::vec((50.0f32..1500.0, -3000.0f32..3000.0, proptest::collection::vec(-0.2f32..0.2, 3..300)), 1..4),
            proptest::bool::weighted(0.1),
        )
            .prop_map(|(rings, reversed)| Op::Load { rings, reversed }),
        8 => (
            0.0f32..std::f32::consts::TAU,
            -400.0f32..400.0,
            -3.2f32..3.2,
            20.0f32..900.0,
            20.0f32..900.0,
            proptest::collection::vec(line_spec(), 0..5),
            any::<bool>(),
        )
            .prop_map(|(angle, offset_m, heading, along_m, across_m, lines, burned)| Op::Fold {
                angle,
                offset_m,
                heading,
                along_m,
                across_m,
                lines,
                burned
            }),
        3 => (0.0f32..60.0, 1.0f32..300.0, forecast_spec())
            .prop_map(|(dt_s, span_s, forecast)| Op::Advance { dt_s, span_s, forecast }),
        2 => Just(Op::Resample),
        2 => any::<u8>().prop_map(Op::Refused),
    ]
}

struct Field {
    spec: ForecastSpec,
    span_s: f32,
}

impl Forecast for Field {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        let d = p - CENTRE;
        match self.spec {
            ForecastSpec::Radial(rate) => p + d * (rate / d.norm().max(1.0)),
            ForecastSpec::Shift(x, y) => p + Vec2::new(x, y),
            ForecastSpec::Swirl(a) => {
                CENTRE + Vec2::new(d.x * a.cos() - d.y * a.sin(), d.x * a.sin() + d.y * a.cos())
            }
            ForecastSpec::Collapse => CENTRE,
            ForecastSpec::Broken(k) => {
                let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, 1e30, -f32::MAX];
                // Keyed by the point, so that a map and its twin see the same forecast.
                let which = (p.x.to_bits() ^ p.y.to_bits() ^ u32::from(k)) as usize % 8;
                match bad.get(which) {
                    Some(&v) => Vec2::new(v, p.y),
                    None => p + d * 0.05,
                }
            }
        }
    }
}

/// The map's observable state, to compare before and after.
#[derive(Debug, PartialEq)]
struct Snapshot {
    points: Vec<Point>,
    rings: usize,
    zones: usize,
    advanced_bits: u32,
}

fn snapshot<const N: usize>(map: &Map<N>) -> Snapshot {
    Snapshot {
        points: map.points().to_vec(),
        rings: map.ring_count(),
        zones: map.zone_count(),
        advanced_bits: map.advanced_s().to_bits(),
    }
}

/// Twice the shoelace area, in `f64` relative to the first point (kilometre coordinates and
/// metre rings would otherwise cancel).
fn twice_area(ring: &[Point]) -> f64 {
    let n = ring.len();
    let o = ring[0].position;
    let rel = |p: Vec2| (f64::from(p.x) - f64::from(o.x), f64::from(p.y) - f64::from(o.y));
    (0..n)
        .map(|i| {
            let (a, b) = (rel(ring[i].position), rel(ring[(i + 1) % n].position));
            a.0 * b.1 - b.0 * a.1
        })
        .sum()
}

fn segments_touch(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let f = |v: Vec2| (f64::from(v.x), f64::from(v.y));
    let (a, b, c, d) = (f(a), f(b), f(c), f(d));
    let o =
        |p: (f64, f64), q: (f64, f64), r: (f64, f64)| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
    let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (o1, o2, o3, o4) = (o(a, b, c), o(a, b, d), o(c, d, a), o(c, d, b));
    (o1 * o2 < 0.0 && o3 * o4 < 0.0)
        || (o1 == 0.0 && on(a, b, c))
        || (o2 == 0.0 && on(a, b, d))
        || (o3 == 0.0 && on(c, d, a))
        || (o4 == 0.0 && on(c, d, b))
}

/// Every invariant the map documents, checked from outside by brute force.
fn check_invariants<const N: usize>(map: &Map<N>, zone_distance_m: f32) -> Result<(), TestCaseError> {
    let points = map.points();
    prop_assert!(points.len() <= N && map.len() == points.len());
    prop_assert!(map.ring_count() <= MAX_RINGS && map.zone_count() <= points.len());
    prop_assert!(
        points.iter().all(|p| p.position.is_finite() && p.observed_s.is_finite()),
        "non-finite point"
    );
    let rings: Vec<&[Point]> = map.rings().collect();
    prop_assert_eq!(rings.len(), map.ring_count());
    prop_assert_eq!(rings.iter().map(|r| r.len()).sum::<usize>(), points.len());
    let mut next_zone = 0u16;
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        prop_assert!(n >= MIN_RING_POINTS, "ring {} of {} points", r, n);
        prop_assert!(ring.iter().all(|p| usize::from(p.ring) == r), "ring ids out of order");
        prop_assert!(twice_area(ring) > 0.0, "ring {} is not counter-clockwise", r);
        for i in 0..n {
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let touch = segments_touch(
                    ring[i].position,
                    ring[i + 1].position,
                    ring[j].position,
                    ring[(j + 1) % n].position,
                );
                prop_assert!(!touch, "edges {} and {} of ring {} ({} points) touch", i, j, r, n);
            }
        }
        // Zones count up along storage, a new one at every ring and at every edge longer
        // than D_f; a ring of several zones starts at a zone's start (its closing edge is a
        // gap), so every zone is a contiguous run.
        let mut zones_in_ring = 1;
        for (i, p) in ring.iter().enumerate() {
            if i > 0 && p.position.distance(ring[i - 1].position) > zone_distance_m {
                next_zone += 1;
                zones_in_ring += 1;
            }
            prop_assert_eq!(p.zone, next_zone, "zone of point {} of ring {}", i, r);
        }
        if zones_in_ring > 1 {
            prop_assert!(ring[n - 1].position.distance(ring[0].position) > zone_distance_m, "a zone wraps");
        }
        next_zone += 1;
    }
    prop_assert_eq!(map.zone_count(), usize::from(next_zone));
    Ok(())
}

fn view(angle: f32, offset_m: f32, heading: f32, along_m: f32, across_m: f32, radius_m: f32) -> View {
    let at = CENTRE + Vec2::new(angle.cos(), angle.sin()) * (radius_m + offset_m);
    let footprint = Footprint::from_extents(along_m, across_m).expect("positive extents");
    footprint.at(&State { position: at, speed_m_s: 18.0, heading_rad: heading })
}

fn line_points(spec: &LineSpec, angle: f32, view: &View) -> (Vec<Vec2>, bool) {
    match spec {
        LineSpec::Arc { r_m, da, span, jitter, closed } => {
            let n = jitter.len();
            let span = if *closed && n >= MIN_RING_POINTS { std::f32::consts::TAU } else { *span };
            let points = jitter
                .iter()
                .enumerate()
                .map(|(k, &(jx, jy))| {
                    let a = angle + da + span * k as f32 / n as f32;
                    CENTRE + Vec2::new(a.cos(), a.sin()) * *r_m + Vec2::new(jx, jy)
                })
                .collect();
            (points, *closed && n >= MIN_RING_POINTS)
        }
        LineSpec::Scatter { points, closed } => {
            let (ha, hc) = view.half_extents();
            let ground = points.iter().map(|&(a, c)| view.to_ground(Vec2::new(a * ha, c * hc))).collect();
            (ground, *closed && points.len() >= MIN_RING_POINTS)
        }
    }
}

/// `n` points counter-clockwise on the circle of radius `r_m` around [`CENTRE`].
fn circle(n: usize, r_m: f32) -> Vec<Vec2> {
    (0..n)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / n as f32;
            CENTRE + Vec2::new(a.cos(), a.sin()) * r_m
        })
        .collect()
}

/// A refused input of class `k`: applies it and returns the error it must give.
fn refuse<const N: usize>(map: &mut Map<N>, k: u8, now_s: f32) -> (Result<(), Error>, &'static [Error]) {
    let v = view(0.0, 0.0, 0.0, 400.0, 400.0, 500.0);
    let near = CENTRE + Vec2::new(500.0, 0.0);
    let good = [near, near + Vec2::new(5.0, 40.0), near + Vec2::new(0.0, 80.0)];
    let circle = circle(12, 300.0);
    let fold = |map: &mut Map<N>, t: f32, lines: &[Line<'_>]| {
        map.fold_observation(t, &v, lines, Ground::Unburned).map(|_| ())
    };
    let bad_value = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][usize::from(k / 16 % 3)];
    match k % 16 {
        0 => (fold(map, bad_value, &[]), &[Error::NonFiniteTime]),
        1 => {
            let mut pts = good;
            pts[usize::from(k / 48 % 3)].y = bad_value;
            (fold(map, now_s, &[Line { points: &pts, closed: false }]), &[Error::NonFinitePoint])
        }
        2 => (
            fold(map, now_s, &[Line { points: &good, closed: false }, Line { points: &[], closed: false }]),
            &[Error::EmptyLine],
        ),
        3 => (fold(map, now_s, &[Line { points: &good[..2], closed: true }]), &[Error::RingTooSmall]),
        4 => (
            fold(map, now_s, &[Line { points: &good, closed: false }; MAX_LINES + 1]),
            &[Error::TooManyLines],
        ),
        5 => {
            let many = vec![near; N + 1];
            (fold(map, now_s, &[Line { points: &many, closed: false }]), &[Error::TooManyPoints])
        }
        6 => (
            map.advance(&Field { spec: ForecastSpec::Collapse, span_s: 100.0 }, bad_value).map(|_| ()),
            &[Error::NonFiniteTime],
        ),
        7 if map.advanced_s().is_finite() => (
            map.advance(&Field { spec: ForecastSpec::Collapse, span_s: 100.0 }, map.advanced_s() - 1.0)
                .map(|_| ()),
            &[Error::TimeWentBackwards],
        ),
        8 => {
            let span = [0.0, -5.0, f32::NAN, f32::INFINITY][usize::from(k / 16 % 4)];
            (
                map.advance(&Field { spec: ForecastSpec::Collapse, span_s: span }, now_s).map(|_| ()),
                &[Error::BadSpan],
            )
        }
        9 => (map.load_front(bad_value, &[&circle]).map(|_| ()), &[Error::NonFiniteTime]),
        10 => {
            let mut ring = circle.clone();
            ring[usize::from(k) % 12].x = bad_value;
            (map.load_front(now_s, &[&ring]).map(|_| ()), &[Error::NonFinitePoint])
        }
        11 => (map.load_front(now_s, &[&circle[..2]]).map(|_| ()), &[Error::RingTooSmall]),
        12 => {
            (map.load_front(now_s, &[circle.as_slice(); MAX_RINGS + 1]).map(|_| ()), &[Error::TooManyRings])
        }
        13 => {
            let clockwise: Vec<Vec2> = circle.iter().rev().copied().collect();
            (map.load_front(now_s, &[&clockwise]).map(|_| ()), &[Error::NotCounterClockwise])
        }
        14 => {
            // Two points of the circle swapped: the ring crosses itself.
            let mut ring = circle.clone();
            let i = usize::from(k) % 10;
            ring.swap(i, i + 2);
            (map.load_front(now_s, &[&ring]).map(|_| ()), &[Error::NotSimple, Error::NotCounterClockwise])
        }
        _ => {
            let mut ring = circle.clone();
            ring.insert(3, ring[3]);
            (map.load_front(now_s, &[&ring]).map(|_| ()), &[Error::NotSimple])
        }
    }
}

/// What each kind of call did over a run, so the test can show it reached them.
#[derive(Clone, Copy, Debug, Default)]
struct Reached {
    folds_clean: u32,
    folds_degraded: u32,
    reduced: u32,
    dropped: u32,
    coarsened: u32,
    moved: u32,
    refused: u32,
}

/// Runs `ops` on a map and on a twin that never sees the refused inputs, checking every
/// invariant and report after every call.
fn run<const N: usize>(ops: &[Op], reached: &mut Reached) -> Result<(), TestCaseError> {
    let cfg = MapConfig::default();
    let mut map: Map<N> = Map::new(&cfg).expect("default config");
    let mut twin = map.clone();
    let mut t = 300.0f32;
    let mut radius_m = 600.0f32;
    let first = circle(64, radius_m);
    map.load_front(t, &[&first]).expect("a circle loads");
    twin.load_front(t, &[&first]).expect("a circle loads");
    for (step, op) in ops.iter().enumerate() {
        let _ = step;
        match op {
            Op::Load { rings, reversed } => {
                t += 1.0;
                let built: Vec<Vec<Vec2>> = rings
                    .iter()
                    .map(|(r, dx, jitter)| {
                        let n = jitter.len();
                        let mut ring: Vec<Vec2> = jitter
                            .iter()
                            .enumerate()
                            .map(|(k, j)| {
                                let a = std::f32::consts::TAU * k as f32 / n as f32;
                                CENTRE + Vec2::new(*dx, 0.0) + Vec2::new(a.cos(), a.sin()) * (r * (1.0 + j))
                            })
                            .collect();
                        if *reversed {
                            ring.reverse();
                        }
                        ring
                    })
                    .collect();
                let slices: Vec<&[Vec2]> = built.iter().map(Vec::as_slice).collect();
                let before = snapshot(&map);
                let total: usize = built.iter().map(Vec::len).sum();
                match map.load_front(t, &slices) {
                    Ok(report) => {
                        prop_assert_eq!(report.reduced, total > N);
                        if !report.reduced {
                            prop_assert_eq!(map.len(), total);
                        }
                        prop_assert_eq!(twin.load_front(t, &slices), Ok(report));
                        radius_m = rings[0].0;
                    }
                    Err(_) => prop_assert_eq!(snapshot(&map), before, "a refused front changed the map"),
                }
            }
            Op::Fold { angle, offset_m, heading, along_m, across_m, lines, burned } => {
                let ground = if *burned { Ground::Burned } else { Ground::Unburned };
                t += 1.0;
                let v = view(*angle, *offset_m, *heading, *along_m, *across_m, radius_m);
                let owned: Vec<(Vec<Vec2>, bool)> =
                    lines.iter().map(|l| line_points(l, *angle, &v)).collect();
                let lines: Vec<Line<'_>> =
                    owned.iter().map(|(p, closed)| Line { points: p, closed: *closed }).collect();
                let before = snapshot(&map);
                let r = map.fold_observation(t, &v, &lines, ground);
                prop_assert_eq!(twin.fold_observation(t, &v, &lines, ground), r);
                if owned.iter().map(|(p, _)| p.len()).sum::<usize>() > N {
                    // More line points than the map holds: refused whole, as documented.
                    prop_assert_eq!(r, Err(Error::TooManyPoints));
                    prop_assert_eq!(snapshot(&map), before, "a refused fold changed the map");
                    continue;
                }
                let report =
                    r.map_err(|e| TestCaseError::fail(format!("a finite observation was refused: {e}")))?;
                if report.abandoned {
                    prop_assert_eq!(snapshot(&map), before, "an abandoned fold changed the map");
                    continue;
                }
                let kept: Vec<Vec2> =
                    owned.iter().flat_map(|(p, _)| p.iter().copied()).filter(|p| v.contains(*p)).collect();
                prop_assert_eq!(
                    report.points_outside as usize,
                    owned.iter().map(|(p, _)| p.len()).sum::<usize>() - kept.len()
                );
                let fresh = map.points().iter().filter(|p| p.observed && p.observed_s == t).count();
                let routed = map.points().iter().filter(|p| !p.observed && p.observed_s == t).count();
                if report.splices_rejected == 0 {
                    prop_assert_eq!(fresh, report.points_added as usize, "{:?}", report);
                    prop_assert_eq!(routed, report.points_routed as usize, "{:?}", report);
                }
                if lines.is_empty() && !report.degraded() {
                    // The camera saw no line: none is left inside the footprint, over either ground.
                    let inner = v.grown(-1e-2);
                    prop_assert!(!map.points().iter().any(|p| inner.contains(p.position)), "{:?}", report);
                    prop_assert!(report.points_routed == 0 || *burned);
                }
                if report.degraded() {
                    reached.folds_degraded += 1;
                } else {
                    reached.folds_clean += 1;
                    // Nothing seen is lost silently: a point seen and not in the map now
                    // must be (almost) a point already there or the one before it.
                    let duplicates = kept
                        .iter()
                        .enumerate()
                        .filter(|&(k, p)| {
                            (k > 0 && p.distance(kept[k - 1]) < 1e-2)
                                || before.points.iter().any(|q| q.position.distance(*p) < 1e-2)
                        })
                        .count();
                    prop_assert!(
                        fresh + duplicates >= kept.len(),
                        "{} of {} seen points kept: {:?}",
                        fresh,
                        kept.len(),
                        report
                    );
                }
                reached.reduced += u32::from(report.reduced);
                reached.dropped += u32::from(report.points_dropped > 0);
            }
            Op::Advance { dt_s, span_s, forecast } => {
                t += dt_s;
                let field = Field { spec: *forecast, span_s: *span_s };
                let fixed: Vec<Point> = map.points().iter().filter(|p| p.observed_s >= t).copied().collect();
                let r = map.advance(&field, t);
                prop_assert_eq!(twin.advance(&field, t), r);
                let report =
                    r.map_err(|e| TestCaseError::fail(format!("a finite advance was refused: {e}")))?;
                for p in &fixed {
                    let still =
                        map.points().iter().any(|q| q.position == p.position && q.observed_s == p.observed_s);
                    prop_assert!(still, "a point observed at now moved: {:?}", p);
                }
                prop_assert!(
                    map.points().iter().all(|p| p.observed_s >= t || !p.observed),
                    "an old point still marked observed"
                );
                reached.moved += report.moved;
            }
            Op::Resample => {
                let before = snapshot(&map);
                let report = map.resample();
                prop_assert_eq!(twin.resample(), report);
                if report.abandoned {
                    prop_assert_eq!(snapshot(&map), before, "an abandoned resample changed the map");
                } else {
                    prop_assert!(
                        map.len() <= (N - N / 8).max(MIN_RING_POINTS * map.ring_count()),
                        "{} points after resampling",
                        map.len()
                    );
                }
                prop_assert_eq!(report.coarsened, report.spacing_m > cfg.point_spacing_m, "{:?}", report);
                reached.coarsened += u32::from(report.coarsened);
            }
            Op::Refused(k) => {
                let before = snapshot(&map);
                let (result, expected) = refuse(&mut map, *k, t + 1.0);
                match result {
                    Err(e) => prop_assert!(
                        expected.contains(&e),
                        "refused with {:?}, expected one of {:?}",
                        e,
                        expected
                    ),
                    Ok(()) => {
                        return Err(TestCaseError::fail(format!("input class {} was accepted", k % 16)));
                    }
                }
                prop_assert_eq!(snapshot(&map), before, "refused input class {} changed the map", k % 16);
                reached.refused += 1;
            }
        }
        check_invariants(&map, cfg.zone_distance_m)
            .map_err(|e| TestCaseError::fail(format!("after op {step} ({op:?}): {e}")))?;
        prop_assert_eq!(
            snapshot(&twin),
            snapshot(&map),
            "the twin that never saw the refused inputs differs"
        );
    }
    Ok(())
}

fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = RunnerConfig { cases, failure_persistence: None, ..RunnerConfig::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

fn sweep<const N: usize>(cases: u32, seed: u8, ops: usize) -> Reached {
    let reached = std::cell::Cell::new(Reached::default());
    runner(cases, seed)
        .run(&proptest::collection::vec(op(), 1..ops), |ops| {
            let mut r = reached.get();
            run::<N>(&ops, &mut r)?;
            reached.set(r);
            Ok(())
        })
        .unwrap();
    let r = reached.get();
    println!("map of {N} points: {r:?}");
    r
}

#[test]
fn arbitrary_sequences_keep_a_small_map_valid() {
    let r = sweep::<96>(256, 21, 40);
    // The sequences must reach what they check.
    assert!(r.folds_clean > 50 && r.folds_degraded > 50 && r.reduced > 5 && r.coarsened > 5, "{r:?}");
    assert!(r.moved > 1000 && r.refused > 100, "{r:?}");
}

#[test]
fn arbitrary_sequences_keep_a_large_map_valid() {
    let r = sweep::<512>(64, 22, 30);
    assert!(r.folds_clean > 30 && r.moved > 1000 && r.refused > 30, "{r:?}");
}
