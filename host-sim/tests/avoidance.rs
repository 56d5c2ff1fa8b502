//! Avoidable means avoided: whenever the simulator's judgement ([`avoidability::assess`]) finds
//! a manoeuvre that keeps a UAV out of an obstacle its camera has just seen, the tracker, flown
//! in closed loop from that state, keeps out too.

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::cost::{self, MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::link::{KEY_LEN, Key};
use firetrack_core::map::Ground;
use firetrack_core::reflex;
use firetrack_core::tracker::{CameraFrame, Member, Mode, TickInput, Tracker};
use firetrack_core::uav::{Model, State};
use firetrack_sim::sim::avoidability;

/// Ticks flown after first sight: far longer than any escape takes.
const TICKS: u32 = 240;

/// The tracker's configuration with the bank limit `bank_rad`.
fn config(bank_rad: f32) -> Config {
    let mut cfg = Config::default();
    cfg.uav.limits.bank_max_rad = bank_rad;
    cfg
}

/// A square of side `side_m` centred `along_m` ahead of `start` and `left_m` to its left,
/// turned by `turn_rad` from facing it.
fn square(start: &State, along_m: f32, left_m: f32, side_m: f32, turn_rad: f32) -> Obstacle {
    let (s, c) = start.heading_rad.sin_cos();
    let centre = start.position + Vec2::new(c, s) * along_m + Vec2::new(-s, c) * left_m;
    let h = 0.5 * side_m;
    let (ts, tc) = (start.heading_rad + turn_rad).sin_cos();
    let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
    for (v, (x, y)) in vertices.iter_mut().zip([(-h, -h), (h, -h), (h, h), (-h, h)]) {
        *v = centre + Vec2::new(x * tc - y * ts, x * ts + y * tc);
    }
    Obstacle { vertices, len: 4 }
}

/// What flying the tracker from `start` with `obstacle` in its camera showed.
struct Flown {
    /// The least signed distance to the obstacle over the ticks flown, m.
    closest_m: f32,
    /// Ticks in the reflex (the guard's manoeuvre or the dissertation's reflex).
    reflex_ticks: u32,
}

/// Flies one tracker (no fire known: it holds its course unless the guard steps in) from
/// `start`; its camera reports `obstacle` on every tick the footprint overlaps it, as the
/// simulator's does.
fn fly(cfg: &Config, start: State, obstacle: &Obstacle) -> Flown {
    let key = Key::new(&[7; KEY_LEN]);
    let mut tracker: Box<Tracker> =
        Box::new(Tracker::new(cfg, &key, Member { id: 0, team_size: 1 }, 1).unwrap());
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let footprint = cfg.camera.footprint().unwrap();
    let mut state = start;
    let mut flown = Flown { closest_m: cost::signed_distance(obstacle, state.position).0, reflex_ticks: 0 };
    for tick in 0..TICKS {
        let in_view = reflex::overlaps(&footprint.at(&state), obstacle);
        let seen = if in_view { std::slice::from_ref(obstacle) } else { &[] };
        let out = tracker
            .step(&TickInput {
                now_s: 100.0 + tick as f32 * cfg.uav.dt_s,
                state,
                camera: Some(CameraFrame { seen: &[], obstacles: seen, ground: Ground::Unburned }),
                messages: &[],
                initial_front: None,
            })
            .unwrap();
        flown.reflex_ticks += u32::from(out.report.mode == Mode::Reflex);
        state = model.step(&state, out.control).unwrap();
        flown.closest_m = flown.closest_m.min(cost::signed_distance(obstacle, state.position).0);
    }
    flown
}

#[test]
fn a_square_60_m_dead_ahead_at_26_m_s_is_hit_at_15_degrees_and_avoided_at_60() {
    let start = State { position: Vec2::new(3000.0, 3000.0), speed_m_s: 26.0, heading_rad: 0.3 };
    // Near side 60 m ahead.
    let ob = square(&start, 75.0, 0.0, 30.0, 0.0);
    assert!((cost::signed_distance(&ob, start.position).0 - 60.0).abs() < 1e-2);
    for (deg, avoidable) in [(15.0f32, false), (60.0, true)] {
        let cfg = config(deg.to_radians());
        let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
        let verdict = avoidability::assess(&model, &start, &ob).unwrap();
        assert_eq!(verdict.avoidable, avoidable, "±{deg}°: {verdict:?}");
        let flown = fly(&cfg, start, &ob);
        assert!(flown.reflex_ticks > 0, "±{deg}°: the guard never acted");
        if avoidable {
            assert!(flown.closest_m > 0.0, "±{deg}°: avoidable, and it went {} m inside", -flown.closest_m);
        } else {
            assert!(flown.closest_m <= 0.0);
        }
    }
}

/// A small deterministic generator (xorshift64*): the cases are the same on every run.
struct Cases(u64);

impl Cases {
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * u
    }
}

#[test]
fn every_avoidable_obstacle_is_avoided_on_any_airframe() {
    let mut cases = Cases(0x5eed_f17e);
    let (mut avoidable, mut tight, mut unavoidable) = (0, 0, 0);
    for _ in 0..160 {
        let bank_rad = cases.uniform(8.0, 60.0).to_radians();
        let cfg = config(bank_rad);
        let limits = cfg.uav.limits;
        let start = State {
            position: Vec2::new(3000.0, 3000.0),
            speed_m_s: cases.uniform(limits.speed_min_m_s, limits.speed_max_m_s),
            heading_rad: cases.uniform(-3.1, 3.1),
        };
        let side_m = cases.uniform(10.0, 150.0);
        let ob = square(
            &start,
            cases.uniform(0.5 * side_m + 20.0, 0.5 * side_m + 85.0),
            cases.uniform(-150.0, 150.0),
            side_m,
            cases.uniform(0.0, 1.6),
        );
        let footprint = cfg.camera.footprint().unwrap();
        if !reflex::overlaps(&footprint.at(&start), &ob) {
            // The camera does not see it yet: it is first seen from a later state.
            continue;
        }
        let model = Model::new(limits, cfg.uav.dt_s).unwrap();
        let verdict = avoidability::assess(&model, &start, &ob).unwrap();
        let flown = fly(&cfg, start, &ob);
        if verdict.avoidable {
            avoidable += 1;
            // Straight on would have gone in: only a manoeuvre kept it out.
            let straight = (0..60).any(|k| {
                let p = start.position
                    + Vec2::new(start.heading_rad.cos(), start.heading_rad.sin())
                        * (k as f32 * start.speed_m_s);
                cost::signed_distance(&ob, p).0 < 0.0
            });
            tight += u32::from(straight && verdict.closest_approach_m < 30.0);
            assert!(
                flown.closest_m > 0.0,
                "±{:.1}°, {start:?}, side {side_m:.0} m: avoidable ({verdict:?}), and the tracker went {} m inside",
                bank_rad.to_degrees(),
                -flown.closest_m
            );
        } else {
            unavoidable += 1;
        }
    }
    println!("{avoidable} avoidable ({tight} of them tight, on the course), {unavoidable} unavoidable");
    assert!(tight >= 10 && unavoidable >= 5, "the cases do not test the boundary");
}
