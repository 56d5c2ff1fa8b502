//! The core at the end of the longest supported mission ([`time::MAX_MISSION_S`], 12 h): one
//! tick's time difference, the map's forecast, the predictor's schedule and the tracker's
//! datalink time checks behave there as they do early in a mission.

use firetrack_core::Vec2;
use firetrack_core::config::{Config, MapConfig, PredictorConfig};
use firetrack_core::link::{Key, Message, WIRE_LEN};
use firetrack_core::map::{Forecast, Frame, Map};
use firetrack_core::predict::Predictor;
use firetrack_core::time::{self, MAX_MISSION_S};
use firetrack_core::tracker::{Member, TickInput, Tracker};
use firetrack_core::uav::State;

/// Tick `k` of a mission that started at `start_s` with ticks of `dt_s`, as the simulator
/// computes it: in `f64`, rounded once.
fn tick(start_s: f64, dt_s: f64, k: u32) -> f32 {
    (start_s + f64::from(k) * dt_s) as f32
}

#[test]
fn one_tick_is_resolved_at_the_end_of_the_longest_mission() {
    let end = f64::from(MAX_MISSION_S);
    // Multiples of 2^-8 s are exact below 2^16 s: so is every one-tick difference.
    for dt in [1.0, 0.5, 0.25, 1.0 / 256.0] {
        let start = end - 100.0 * dt;
        for k in 0..100 {
            assert_eq!(tick(start, dt, k + 1) - tick(start, dt, k), dt as f32, "dt {dt} s, tick {k}");
        }
    }
    // Another tick rounds each time by up to half a step: a difference is off by up to one.
    let (dt, step) = (0.1, f64::from(time::ulp_s(MAX_MISSION_S)));
    assert!(step < 0.004, "the f32 step at 12 h is {step} s");
    let start = end - 100.0 * dt;
    for k in 0..100 {
        let d = f64::from(tick(start, dt, k + 1) - tick(start, dt, k));
        assert!((d - dt).abs() <= step + 1e-9, "a 0.1 s tick came out {d} s");
    }
}

/// Moves every point 10 m away from its zone's centre over a 10 s span.
struct Outward;

impl Forecast for Outward {
    fn span_s(&self) -> f32 {
        10.0
    }

    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2 {
        let d = p - frame.centre;
        p + d * (10.0 / d.norm())
    }
}

/// A 1 km circle loaded at `t0_s` and advanced one tick of `dt_s` later: its positions.
fn advanced_one_tick(t0_s: f32, dt_s: f32) -> Vec<Vec2> {
    let centre = Vec2::new(3000.0, 3000.0);
    let ring: Vec<Vec2> = (0..64)
        .map(|i| {
            let a = i as f32 / 64.0 * std::f32::consts::TAU;
            centre + Vec2::new(1000.0 * a.cos(), 1000.0 * a.sin())
        })
        .collect();
    let mut map = Map::<1024>::new(&MapConfig::default()).unwrap();
    map.load_front(t0_s, &[&ring]).unwrap();
    let report = map.advance(&Outward, t0_s + dt_s).unwrap();
    assert_eq!(report.moved as usize, ring.len());
    map.points().iter().map(|p| p.position).collect()
}

#[test]
fn the_map_advances_one_tick_at_twelve_hours_as_at_the_start() {
    for dt in [1.0, 0.5] {
        let early = advanced_one_tick(300.0, dt);
        let late = advanced_one_tick(MAX_MISSION_S - dt, dt);
        // The share of the forecast one tick covers, (now - t) / span, has the same bits.
        assert_eq!(early, late, "dt {dt} s");
        let moved = (early[0] - Vec2::new(4000.0, 3000.0)).norm();
        assert!((moved - 10.0 * dt / 10.0).abs() < 0.05, "moved {moved} m in {dt} s");
    }
}

#[test]
fn the_predictor_samples_every_interval_at_twelve_hours() {
    let cfg = PredictorConfig::default();
    let map_cfg = MapConfig::default();
    let map = Map::<1024>::new(&map_cfg).unwrap();
    // A 0.1 s tick is rounded at every time, but Δk between two times under the same power of
    // two comes out exact.
    for dt in [1.0f64, 0.5, 0.1] {
        let mut predictor = Box::new(Predictor::<1024, 11, 1024>::new(&cfg, &map_cfg, 7).unwrap());
        let ticks = (120.0 / dt).round() as u32;
        let start = f64::from(MAX_MISSION_S) - 120.0;
        let sampled: Vec<u32> =
            (0..=ticks).filter(|&k| predictor.step(tick(start, dt, k), &map, 0).unwrap().sampled).collect();
        let every = (f64::from(cfg.sample_interval_s) / dt).round() as usize;
        assert_eq!(sampled, (0..=ticks).step_by(every).collect::<Vec<_>>(), "dt {dt} s");
    }
}

#[test]
fn the_tracker_judges_message_times_at_twelve_hours() {
    let cfg = Config::default();
    let key = Key::new(&[9; 32]);
    let member = Member { id: 0, team_size: 2 };
    let mut tracker = Box::new(Tracker::<1024, 3>::new(&cfg, &key, member, 1).unwrap());
    let state = State { position: Vec2::new(3000.0, 3000.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let (mut sequence, mut before) = (0, (0, 0));
    // One tick at `now_s` with one teammate message sent at `sent_s`: whether it was
    // accepted and whether it was stale (the tracker's counts run over the mission).
    let mut tick_with = |now_s: f32, sent_s: f32| {
        sequence += 1;
        let messages: [[u8; WIRE_LEN]; 1] =
            [Message::new(1, sequence, (sent_s * 1000.0) as u32, state).encode(&key)];
        let input = TickInput { now_s, state, camera: None, messages: &messages, initial_front: None };
        let link = tracker.step(&input).unwrap().report.link;
        let counts = (link.accepted, link.stale);
        let this_tick = (counts.0 - before.0, counts.1 - before.1);
        before = counts;
        this_tick
    };
    let end = MAX_MISSION_S;
    // The bounds are 5 s old and 1 s ahead, and the clock resolves them to the millisecond.
    assert_eq!(tick_with(end - 3.0, end - 9.0), (0, 1), "6 s old");
    assert_eq!(tick_with(end - 2.0, end - 7.0), (1, 0), "5 s old");
    assert_eq!(tick_with(end - 1.0, end + 1.0), (0, 1), "2 s ahead");
    assert_eq!(tick_with(end, end + 1.0), (1, 0), "1 s ahead");
}
