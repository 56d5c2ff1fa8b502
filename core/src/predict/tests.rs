//! The predictor's tests.

use super::model::Model;
use super::pairing::closest_on_segment;
use super::train::Phase;
use super::*;
use crate::config::{self, MapConfig, Pairing, PredictorConfig, PredictorKind};
use crate::geometry::Vec2;
use crate::map::Persistence;
use crate::map::{FoldReport, Forecast, Frame, Map};
use crate::nn::Net;

/// A synthetic fire: an ellipse drifting east, growing 0.6 m/s along x and 0.35 m/s along y.
fn fire(t: f64, n: usize) -> Vec<Vec2> {
    let (cx, cy) = (2500.0 + 0.25 * t, 3000.0);
    let (a, b) = (1200.0 + 0.6 * t, 800.0 + 0.35 * t);
    (0..n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new((cx + a * th.cos()) as f32, (cy + b * th.sin()) as f32)
        })
        .collect()
}

fn distance_to_polyline(p: Vec2, ring: &[Vec2]) -> f32 {
    (0..ring.len())
        .map(|k| p.distance(closest_on_segment(p, ring[k], ring[(k + 1) % ring.len()])))
        .fold(f32::INFINITY, f32::min)
}

fn mean_error(forecast: &impl Forecast, from: &[Vec2], truth: &[Vec2]) -> f32 {
    let frame = Frame::of(from.iter().copied());
    from.iter().map(|p| distance_to_polyline(forecast.forecast(&frame, *p), truth)).sum::<f32>()
        / from.len() as f32
}

type Big = Predictor<1024, 11, 1024>;

fn predictor(config: &PredictorConfig, seed: u64) -> Box<Big> {
    Box::new(Big::new(config, &MapConfig::default(), seed).unwrap())
}

fn map() -> Box<Map> {
    Box::new(Map::new(&MapConfig::default()).unwrap())
}

/// Records the fire at `t - span` and `t` and starts a retraining.
fn trained_history(p: &mut Big, t: f64, n: usize) {
    let mut m = map();
    for time in [t - 100.0, t] {
        m.load_front(time as f32, &[&fire(time, n)]).unwrap();
        p.record(time as f32, &m).unwrap();
    }
    p.start_retrain().unwrap();
}

fn run_to_end(p: &mut Big, budget: u32) -> (Outcome, u32) {
    let mut slices = 0;
    loop {
        slices += 1;
        let s = p.train_slice(budget);
        assert!(s.ticks <= budget * UNIT, "slice over budget: {} ticks", s.ticks);
        assert!(s.gradients <= budget);
        if let Status::Finished(o) = s.status {
            return (o, slices);
        }
        assert!(slices < 1_000_000);
    }
}

#[test]
fn retraining_beats_persistence_on_a_growing_ellipse() {
    let config = PredictorConfig::default();
    let mut p = predictor(&config, 1);
    trained_history(&mut p, 2000.0, 700);
    let (outcome, _) = run_to_end(&mut p, 64);
    println!("{outcome:?}");
    assert_eq!(outcome.end, End::Completed);
    assert!(outcome.swapped);
    assert!(outcome.pairs > 600 && outcome.held_back > 80, "{outcome:?}");
    // Persistence errs by the whole displacement on the held-back pairs (35–60 m).
    assert!(outcome.flying_error_m > 30.0, "{outcome:?}");
    assert!(outcome.shadow_error_m < 0.3 * outcome.flying_error_m, "{outcome:?}");
    // On the next span, from the front at 2000 s to the true front at 2100 s.
    let (from, truth) = (fire(2000.0, 700), fire(2100.0, 2000));
    let persistence = mean_error(&Persistence { span_s: 100.0 }, &from, &truth);
    let trained = mean_error(p.flying(), &from, &truth);
    println!("mean error 100 s ahead: persistence {persistence:.1} m, trained {trained:.1} m");
    assert!(trained < 0.3 * persistence, "trained {trained} m vs persistence {persistence} m");
    // Fixed point: within 0.5 m of f32 on every point of the front.
    let fixed = p.flying().fixed();
    let frame = Frame::of(from.iter().copied());
    let gap = from
        .iter()
        .map(|q| fixed.forecast(&frame, *q).distance(p.flying().forecast(&frame, *q)))
        .fold(0.0f32, f32::max);
    println!("fixed-point gap: {gap:.4} m");
    assert!(gap <= 0.5, "fixed-point gap {gap} m");
    // Batched inference gives the same bits as one point at a time, and in AVX2 registers
    // too (where the CPU has them).
    let mut batch = from.clone();
    p.flying().forecast_batch(&frame, &mut batch);
    for (b, q) in batch.iter().zip(&from) {
        assert_eq!(*b, p.flying().forecast(&frame, *q));
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: just detected.
        #[allow(unsafe_code, reason = "the AVX2 path's test")]
        unsafe {
            crate::simd::assume_avx2();
        }
        let mut wide = from.clone();
        p.flying().forecast_batch(&frame, &mut wide);
        assert_eq!(wide, batch);
    }
}

#[test]
fn the_spread_envelope_is_the_longest_move_observed_at_both_ends() {
    // Measured either way; the flying network is held to it only when configured.
    let mut off =
        predictor(&PredictorConfig { cap_to_observed_spread: false, ..PredictorConfig::default() }, 1);
    trained_history(&mut off, 2000.0, 700);
    run_to_end(&mut off, 64);
    assert!(off.reach_m().is_some());
    assert_eq!(off.flying().reach_m, f32::INFINITY);
    let mut p = predictor(&PredictorConfig { cap_to_observed_spread: true, ..PredictorConfig::default() }, 1);
    assert_eq!(p.reach_m(), None);
    assert_eq!(p.flying().reach_m, f32::INFINITY);
    trained_history(&mut p, 2000.0, 700);
    let (outcome, _) = run_to_end(&mut p, 64);
    assert!(outcome.swapped, "{outcome:?}");
    // The ellipse's east end moves farthest in a span: the centre 25 m and the semi-axis
    // 60 m. Pairs are thinned and refined onto the earlier front's edges: a little less.
    let reach = p.reach_m().unwrap();
    println!("reach {reach:.2} m");
    assert!((80.0..=85.5).contains(&reach), "reach {reach} m");
    assert_eq!(p.flying().reach_m, reach);
    // No forecast goes farther, in f32 or in fixed point (its rounding aside).
    let from = fire(2000.0, 700);
    let frame = Frame::of(from.iter().copied());
    let fixed = p.flying().fixed();
    for q in &from {
        // Within a rounding of the position (km-scale f32).
        assert!(p.flying().forecast(&frame, *q).distance(*q) <= reach + 1e-3);
        assert!(fixed.forecast(&frame, *q).distance(*q) <= reach + 1e-3);
    }
}

#[test]
fn moves_from_predicted_points_do_not_widen_the_envelope() {
    let mut p = predictor(&PredictorConfig::default(), 1);
    let mut m = map();
    m.load_front(1900.0, &[&fire(1900.0, 700)]).unwrap();
    // Advanced once: every point of the earlier front is predicted.
    m.advance(&Persistence { span_s: 100.0 }, 1900.5).unwrap();
    p.record(1900.5, &m).unwrap();
    m.load_front(2000.5, &[&fire(2000.0, 700)]).unwrap();
    p.record(2000.5, &m).unwrap();
    p.start_retrain().unwrap();
    let (outcome, _) = run_to_end(&mut p, 64);
    assert!(outcome.pairs > 600, "{outcome:?}");
    assert_eq!(p.reach_m(), None);
}

#[test]
fn a_forecast_longer_than_the_reach_is_shortened_along_its_way() {
    let mut net = Net::ZERO;
    // Output (0.3, 0.4) units of 100 m: a 50 m move.
    net.output.b = [0.3, 0.4];
    let model = Model { net, scale_m: 100.0, span_s: 100.0, reach_m: 10.0 };
    let frame = Frame::of([Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0), Vec2::new(0.0, 10.0)].into_iter());
    let p = Vec2::new(1000.0, 2000.0);
    let q = model.forecast(&frame, p);
    assert!((q.x - 1006.0).abs() < 1e-3 && (q.y - 2008.0).abs() < 1e-3, "{q:?}");
    let f = model.fixed().forecast(&frame, p);
    assert!(f.distance(q) < 1e-3, "fixed {f:?} vs {q:?}");
    // Within reach: unchanged.
    let free = Model { reach_m: 60.0, ..model };
    let q = free.forecast(&frame, p);
    assert!((q.x - 1030.0).abs() < 1e-3 && (q.y - 2040.0).abs() < 1e-3, "{q:?}");
    assert!(free.fixed().forecast(&frame, p).distance(q) < 1e-3);
}

#[test]
fn slices_of_any_size_give_the_same_network() {
    let config = PredictorConfig { epochs: 2, ..PredictorConfig::default() };
    let mut a = predictor(&config, 9);
    let mut b = predictor(&config, 9);
    trained_history(&mut a, 1500.0, 300);
    trained_history(&mut b, 1500.0, 300);
    let (oa, slices_a) = run_to_end(&mut a, 1);
    let (ob, slices_b) = run_to_end(&mut b, 100_000);
    assert!(slices_a > 500 && slices_b == 1, "{slices_a} and {slices_b} slices");
    assert_eq!(oa, ob);
    assert_eq!(a.flying().net, b.flying().net);
}

#[test]
fn the_shadow_is_swapped_in_only_when_it_beats_the_flying_network() {
    // A front that does not move: persistence is exact and cannot be beaten.
    let config = PredictorConfig { epochs: 2, ..PredictorConfig::default() };
    let mut p = predictor(&config, 2);
    let mut m = map();
    let still = fire(1000.0, 300);
    m.load_front(900.0, &[&still]).unwrap();
    p.record(900.0, &m).unwrap();
    m.load_front(1000.0, &[&still]).unwrap();
    p.record(1000.0, &m).unwrap();
    let before = p.flying().net;
    p.start_retrain().unwrap();
    assert_eq!(p.start_retrain(), Err(Error::Busy));
    let (o, _) = run_to_end(&mut p, 500);
    assert!(o.flying_error_m < 0.01, "{o:?}");
    assert!(!o.swapped);
    assert_eq!(p.flying().net, before);
}

#[test]
fn pairs_follow_the_front_radially_on_concentric_circles() {
    for pairing in [Pairing::Nearest, Pairing::Normal] {
        let config = PredictorConfig { pairing, ..PredictorConfig::default() };
        let mut p = predictor(&config, 4);
        let mut m = map();
        let c = Vec2::new(3000.0, 3000.0);
        let circle = |r: f64, n: usize| -> Vec<Vec2> {
            (0..n)
                .map(|k| {
                    let th = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
                    Vec2::new((3000.0 + r * th.cos()) as f32, (3000.0 + r * th.sin()) as f32)
                })
                .collect()
        };
        m.load_front(900.0, &[&circle(1000.0, 210)]).unwrap();
        p.record(900.0, &m).unwrap();
        m.load_front(1000.0, &[&circle(1050.0, 220)]).unwrap();
        p.record(1000.0, &m).unwrap();
        p.start_retrain().unwrap();
        // Build the pairs only: every point's source-search and filing, no gradient.
        while matches!(p.phase, Phase::Pairing { .. }) {
            p.train_slice(1);
        }
        assert_eq!(p.pairs.len(), 220);
        // The inner circle's frame: its centre, its radius.
        let f = p.frames[0].frame();
        assert!(f.centre.distance(c) < 0.05 && (f.radius_m - 1000.0).abs() < 0.5, "{f:?}");
        let mut worst = 0.0f32;
        for pair in &p.pairs {
            let source = f.centre + Vec2::new(pair.input[0], pair.input[1]) * f.radius_m;
            let later = source + Vec2::new(pair.target[0], pair.target[1]) * p.flying.scale_m;
            // Sources lie on the inner polygon (within its 0.11 m sag), 50 m inward, radially.
            let r = (source - c).norm();
            assert!((r - 1000.0).abs() < 0.5, "{pairing:?}: source radius {r}");
            assert!(((later - source).norm() - 50.0).abs() < 0.6, "{pairing:?}");
            let radial = (later - c) * (1.0 / (later - c).norm());
            let along = (later - source) * (1.0 / (later - source).norm());
            // Along the normal: radial. Nearest: perpendicular to the inner polygon's edge,
            // off radial by at most half its angular step, π/210.
            // Both are blurred by the history's 0.09 m quantisation over 30 m edges (3e-3).
            let tolerance = if pairing == Pairing::Normal { 6e-3 } else { 0.016 };
            worst = worst.max(radial.cross(along).abs());
            assert!(radial.cross(along).abs() < tolerance, "{pairing:?}: not radial");
        }
        println!("{pairing:?}: worst sine of the angle to radial {worst:.2e}");
    }
}

#[test]
fn disturbance_moves_inputs_within_its_radius() {
    let config = PredictorConfig { training_disturbance_m: 200.0, ..PredictorConfig::default() };
    let mut quiet = predictor(&PredictorConfig::default(), 5);
    let mut noisy = predictor(&config, 5);
    for p in [&mut quiet, &mut noisy] {
        trained_history(p, 1200.0, 300);
        while matches!(p.phase, Phase::Pairing { .. }) {
            p.train_slice(1);
        }
    }
    assert_eq!(quiet.frames, noisy.frames);
    let h = quiet.frames[0].frame().radius_m;
    let mut farthest = 0.0f32;
    for (a, b) in quiet.pairs.iter().zip(&noisy.pairs) {
        let d = Vec2::new(a.input[0] - b.input[0], a.input[1] - b.input[1]).norm() * h;
        assert!(d <= 200.01, "disturbance {d} m");
        farthest = farthest.max(d);
        // The target still points at the same later point.
        let later = |q: &Pair| {
            Vec2::new(q.input[0], q.input[1]) * h + Vec2::new(q.target[0], q.target[1]) * quiet.flying.scale_m
        };
        assert!(later(a).distance(later(b)) < 0.05);
    }
    assert!(farthest > 150.0);
}

#[test]
fn schedule_waits_for_history_and_adaptive_trigger_fires() {
    let config = PredictorConfig { epochs: 1, retrain_every_s: 0, ..PredictorConfig::default() };
    let mut p = predictor(&config, 6);
    let mut m = map();
    let mut started = Vec::new();
    for t in (300..=420).step_by(1) {
        let t = t as f32;
        m.load_front(t, &[&fire(f64::from(t), 300)]).unwrap();
        let r = p.step(t, &m, 10_000).unwrap();
        assert_eq!(r.sampled, (t as u32).is_multiple_of(10), "t = {t}");
        if let Some(trigger) = r.started {
            started.push((t, trigger));
        }
    }
    // Due at 300 s, but the first front one span back is there only at 400 s.
    assert_eq!(started, vec![(400.0, Trigger::Schedule { at_s: 300 })]);
    assert!(p.last_outcome().is_some_and(|o| o.swapped));
    assert_eq!(p.due(999.0), None);
    assert_eq!(p.due(1000.0), Some(Trigger::Schedule { at_s: 1000 }));
    // Observations 80 m from the predicted belief: above the 60 m threshold.
    let report = FoldReport { disagreement_sum_m: 400.0, disagreement_count: 5, ..FoldReport::default() };
    p.note_fold(&report);
    assert_eq!(p.disagreement_m(), Some(80.0));
    assert_eq!(p.due(500.0), Some(Trigger::Disagreement { error_m: 80.0 }));
    let calm = FoldReport { disagreement_sum_m: 0.0, disagreement_count: 5, ..FoldReport::default() };
    p.note_fold(&calm);
    assert_eq!(p.disagreement_m(), Some(60.0));
    assert_eq!(p.due(500.0), None);
    // Refused calls change nothing.
    assert_eq!(p.step(f32::NAN, &m, 1), Err(Error::NonFiniteTime));
    assert_eq!(p.step(100.0, &m, 1), Err(Error::TimeWentBackwards));
    // Periodic: due once the period has passed since the last start, whatever its trigger.
    let every = PredictorConfig { retrain_every_s: 50, retrain_at_s: heapless::Vec::new(), ..config };
    let mut p = predictor(&every, 6);
    let mut started = Vec::new();
    for t in 300..=560 {
        let t = t as f32;
        m.load_front(t, &[&fire(f64::from(t), 300)]).unwrap();
        if let Some(trigger) = p.step(t, &m, 10_000).unwrap().started {
            started.push((t, trigger));
        }
    }
    let periodic = Trigger::Periodic { every_s: 50 };
    assert_eq!(started, vec![(400.0, periodic), (450.0, periodic), (500.0, periodic), (550.0, periodic)]);
}

#[test]
fn construction_checks_capacity_and_config() {
    let long = PredictorConfig { history_s: 200, ..PredictorConfig::default() };
    let e = Predictor::<1024, 11, 1024>::new(&long, &MapConfig::default(), 0).unwrap_err();
    assert_eq!(e, crate::Error::Predict(Error::HistoryCapacity));
    assert!(Predictor::<1024, 21, 1024>::new(&long, &MapConfig::default(), 0).is_ok());
    let bad = PredictorConfig { learning_rate: 0.0, ..PredictorConfig::default() };
    let e = Predictor::<64, 11, 64>::new(&bad, &MapConfig::default(), 0).unwrap_err();
    assert!(matches!(e, crate::Error::Config(c) if c.field == "predictor.learning_rate"));
    let short = PredictorConfig { history_s: 50, ..PredictorConfig::default() };
    assert_eq!(short.validate().unwrap_err().problem, config::Problem::MustNotBeBelow("predictor.span_s"));
    let map = MapConfig { width_m: -1.0, ..MapConfig::default() };
    assert_eq!(map.validate().unwrap_err().field, "map.width_m");
    let mut p = predictor(&PredictorConfig::default(), 0);
    assert_eq!(p.start_retrain(), Err(Error::NotEnoughHistory));
    // The fresh flying network is persistence.
    let q = Vec2::new(1234.0, 4321.0);
    assert_eq!(p.flying().forecast(&Frame::of(core::iter::once(q)), q), q);
}

#[test]
fn a_predictor_built_in_place_over_a_used_one_is_a_new_one() {
    let mut used = predictor(&PredictorConfig::default(), 3);
    trained_history(&mut used, 1000.0, 200);
    let _ = run_to_end(&mut used, 64);
    let mut slot = Box::new(core::mem::MaybeUninit::new(*used));
    let too_long = PredictorConfig { history_s: 1000, ..PredictorConfig::default() };
    let refused = Big::new_in(&mut slot, &too_long, &MapConfig::default(), 9).map(|_| ());
    assert_eq!(refused, Err(Error::HistoryCapacity.into()));
    let other = PredictorConfig { pair_search_m: 200.0, ..PredictorConfig::default() };
    let built = Big::new_in(&mut slot, &other, &MapConfig::default(), 9).unwrap();
    // Debug prints every field, arrays whole: equal text is an equal predictor.
    assert_eq!(format!("{built:?}"), format!("{:?}", predictor(&other, 9)));
}

/// A circle of `radius` about (3000, 3000), `n` points, counter-clockwise.
fn circle(radius: f64, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new((3000.0 + radius * th.cos()) as f32, (3000.0 + radius * th.sin()) as f32)
        })
        .collect()
}

fn extrapolating() -> Box<Big> {
    predictor(&PredictorConfig { kind: PredictorKind::Extrapolation, ..PredictorConfig::default() }, 1)
}

/// Records `front` at `t_s`, loaded (observed) at `loaded_s`.
fn record_front(p: &mut Big, front: &[Vec2], loaded_s: f32, t_s: f32) {
    let mut m = map();
    m.load_front(loaded_s, &[front]).unwrap();
    p.record(t_s, &m).unwrap();
}

#[test]
fn the_ring_search_finds_the_nearest_vertex_a_scan_of_every_vertex_finds() {
    let mut p = predictor(&PredictorConfig::default(), 1);
    let mut rng = crate::nn::SplitMix64::new(7);
    // A wobbly ring: vertices 3–60 m apart, so the nearest can be several cells away.
    let front: Vec<Vec2> = (0..700)
        .map(|k| {
            let th = std::f32::consts::TAU * k as f32 / 700.0;
            let r = 1500.0 + 300.0 * (5.0 * th).sin() + 40.0 * crate::nn::unit(&mut rng);
            Vec2::new(3000.0 + r * th.cos(), 3000.0 + r * th.sin())
        })
        .collect();
    record_front(&mut p, &front, 100.0, 100.0);
    let slot = p.slots_newest_first().next().unwrap();
    p.heads = [NIL; BUCKETS];
    p.file_points(slot, 0, front.len());
    let reach_sq = p.config.pair_search_m * p.config.pair_search_m;
    let mut found = 0;
    for _ in 0..3000 {
        // Queries over the whole map and a little outside it (negative coordinates too).
        let q =
            Vec2::new(7000.0 * crate::nn::unit(&mut rng) - 500.0, 7000.0 * crate::nn::unit(&mut rng) - 500.0);
        let scan = (0..front.len())
            .map(|k| ((p.position(slot, k) - q).norm_sq(), k))
            .filter(|&(d, _)| d <= reach_sq)
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map(|(_, k)| k);
        assert_eq!(p.nearest_vertex(slot, q), scan, "at {q:?}");
        found += usize::from(scan.is_some());
    }
    assert!(found > 300, "only {found} queries had a vertex within reach");
}

#[test]
fn extrapolation_repeats_a_circles_growth() {
    // A circle growing 0.5 m/s: 950 m at 900 s, 1000 m at 1000 s; one span (100 s) on it is
    // 1050 m. Each point's nearest point on the earlier circle is straight in, 50 m away.
    let mut p = extrapolating();
    record_front(&mut p, &circle(950.0, 600), 900.0, 900.0);
    let now = circle(1000.0, 600);
    record_front(&mut p, &now, 1000.0, 1000.0);
    let forecaster = p.forecaster(1000.0);
    assert!(matches!(forecaster, Forecaster::Extrapolation(e) if e.has_earlier()));
    assert_eq!(forecaster.span_s(), 100.0);
    let frame = Frame::of(now.iter().copied());
    for q in &now {
        let r = forecaster.forecast(&frame, *q).distance(Vec2::new(3000.0, 3000.0));
        // Polygon chords (1000 m, 600 points: 0.014 m sagitta) and the 0.09 m grid.
        assert!((r - 1050.0).abs() < 0.3, "{r}");
    }
    // Half a span of history: the move is scaled to the span.
    let mut half = extrapolating();
    record_front(&mut half, &circle(975.0, 600), 950.0, 950.0);
    record_front(&mut half, &now, 1000.0, 1000.0);
    let forecaster = half.forecaster(1000.0);
    let r = forecaster.forecast(&frame, now[17]).distance(Vec2::new(3000.0, 3000.0));
    assert!((r - 1050.0).abs() < 0.5, "{r}");
}

#[test]
fn extrapolation_moves_only_from_an_observed_earlier_belief() {
    let mut p = extrapolating();
    // The earlier belief was last observed 100 s before its snapshot: predicted there.
    record_front(&mut p, &circle(950.0, 600), 800.0, 900.0);
    let now = circle(1000.0, 600);
    record_front(&mut p, &now, 1000.0, 1000.0);
    let frame = Frame::of(now.iter().copied());
    let forecaster = p.forecaster(1000.0);
    assert!(now.iter().all(|q| forecaster.forecast(&frame, *q) == *q));
    // Nothing within pair_search_m (300 m) of a new ring: it stays.
    let mut far = extrapolating();
    record_front(&mut far, &circle(500.0, 300), 900.0, 900.0);
    record_front(&mut far, &now, 1000.0, 1000.0);
    let forecaster = far.forecaster(1000.0);
    let mut batch = now.clone();
    forecaster.forecast_batch(&frame, &mut batch);
    assert_eq!(batch, now);
    // No earlier belief at all: persistence.
    let mut young = extrapolating();
    record_front(&mut young, &now, 1000.0, 1000.0);
    let forecaster = young.forecaster(1000.0);
    assert!(matches!(forecaster, Forecaster::Extrapolation(e) if !e.has_earlier()));
    assert_eq!(forecaster.forecast(&frame, now[3]), now[3]);
}

#[test]
fn an_extrapolating_predictor_never_retrains_and_a_network_one_forecasts_with_its_network() {
    let mut p = extrapolating();
    let m = {
        let mut m = map();
        m.load_front(0.0, &[&fire(0.0, 200)]).unwrap();
        m
    };
    for t in 0..=400 {
        let step = p.step(t as f32, &m, 64).unwrap();
        assert_eq!(step.started, None, "at {t} s");
        assert_eq!(step.slice.gradients, 0);
    }
    assert_eq!(p.due(1000.0), None);
    assert_eq!(p.start_retrain(), Err(Error::NoNetwork));
    assert!(p.last_outcome().is_none());

    let mut n = predictor(&PredictorConfig::default(), 1);
    trained_history(&mut n, 1000.0, 200);
    let _ = run_to_end(&mut n, 64);
    let flying = *n.flying();
    let frame = Frame::of(fire(1000.0, 200).into_iter());
    let forecaster = n.forecaster(1000.0);
    assert!(matches!(forecaster, Forecaster::Network(_)));
    let mut batch = fire(1000.0, 200);
    forecaster.forecast_batch(&frame, &mut batch);
    for (b, q) in batch.iter().zip(fire(1000.0, 200)) {
        assert_eq!(*b, flying.forecast(&frame, q));
    }
}
