//! Whether an obstacle incursion could have been avoided once the obstacle was known.
//!
//! An obstacle the camera first sees closer than the airframe can turn away from is not the
//! planner's failure: no planner could have kept out of it. The simulator (never the tracker)
//! decides which case an incursion is by flying, with the same [`Model`] the run flies (same
//! `dt`, same limits), a family of extremal manoeuvres from the UAV's true state at the tick its
//! camera first saw the obstacle (the tick its tracker first got it, whose control is the first
//! that could answer it):
//!
//! - the bank held at its limit to one side, `left` or `right`;
//! - the bank at its limit to one side, reversed once to the other at tick `k` after first
//!   sight, for every `k` from 1 to the end of the held turn's look-ahead
//!   (`left-then-right-at-Ks`, `right-then-left-at-Ks`);
//! - each with the acceleration held at `accel_min` (`brake`), 0 (`cruise`) or `accel_max`
//!   (`accelerate`).
//!
//! Each is flown until, after its reversal and once its speed has reached its final value
//! (`V_min`, `V_max`, or the start's speed when cruising), it has turned through a further
//! 360°, or for [`MAX_TICKS`] ticks, whichever comes first. From then on it flies the same
//! circle again, so a manoeuvre that kept out of the obstacle over its look-ahead keeps out of
//! it for good (the obstacle is taken to stay where it is). Switching later than the held
//! turn's look-ahead would start the same circle again from a point already flown.
//!
//! A manoeuvre keeps out when the polygon's signed distance ([`cost::signed_distance`],
//! positive outside) is positive at every tick from first sight to the end of its look-ahead.
//! The incursion is *avoidable* when at least one manoeuvre keeps out; the evidence is the
//! best manoeuvre (the one whose closest approach is largest, the first in the order above on
//! a tie) and that closest approach, negative when even the best one goes inside.

use firetrack_core::cost::{self, Obstacle};
pub use firetrack_core::reflex::{Manoeuvre, Side, Throttle};
use firetrack_core::uav::{self, Model, State};

/// Most ticks one manoeuvre is flown: the work stays bounded for a small `dt` or a slow turn
/// (at dt 1 s a held turn at 15° and 26 m/s closes in 62 ticks). A manoeuvre cut short is
/// judged over the ticks flown.
pub const MAX_TICKS: u32 = 2048;

/// A short name of `m`: `left-brake`, `right-then-left-at-3s-accelerate` (the reversal's time
/// after first sight, for a control period of `dt_s`).
pub fn name(m: &Manoeuvre, dt_s: f32) -> String {
    let side = |s: Side| match s {
        Side::Left => "left",
        Side::Right => "right",
    };
    let throttle = match m.throttle {
        Throttle::Brake => "brake",
        Throttle::Cruise => "cruise",
        Throttle::Accelerate => "accelerate",
    };
    match m.switch_tick {
        None => format!("{}-{throttle}", side(m.first)),
        Some(k) => format!(
            "{}-then-{}-at-{}s-{throttle}",
            side(m.first),
            side(m.first.other()),
            seconds(f64::from(k) * f64::from(dt_s)),
        ),
    }
}

/// Flies `m` from `start` over its look-ahead (at most [`MAX_TICKS`] ticks), calling `visit`
/// with each tick's state, tick 0 (`start`) included; returns the ticks flown.
///
/// # Errors
/// The model's [`uav::Error`] when `start` cannot be flown (not finite, or its speed outside
/// the envelope). Every later state comes from a flown one, so none fails.
pub fn fly(
    m: &Manoeuvre,
    model: &Model,
    start: &State,
    mut visit: impl FnMut(u32, &State),
) -> Result<u32, uav::Error> {
    // The first step checks the start as the run's model would.
    model.step(start, m.control(0, model.limits()))?;
    Ok(m.fly(model, start, MAX_TICKS, |t, s| {
        visit(t, s);
        true
    }))
}

/// The closest approach of `m` to `obstacle` from `start`, m: the least signed distance over
/// the ticks flown (negative: it went inside).
///
/// # Errors
/// As [`fly`].
pub fn closest_approach_m(
    m: &Manoeuvre,
    model: &Model,
    start: &State,
    obstacle: &Obstacle,
) -> Result<f64, uav::Error> {
    let mut closest = f64::INFINITY;
    fly(m, model, start, |_, s| {
        closest = closest.min(f64::from(cost::signed_distance(obstacle, s.position).0));
    })?;
    Ok(closest)
}

/// What the manoeuvres showed about one incursion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// Some manoeuvre kept out of the obstacle.
    pub avoidable: bool,
    /// The manoeuvre that kept farthest from it.
    pub best: Manoeuvre,
    /// Its closest approach, m (negative: even it went inside).
    pub closest_approach_m: f64,
    /// Manoeuvres flown (a reversal that shares a prefix already as close as the best so far
    /// is not flown: it cannot do better).
    pub flown: u32,
}

/// Flies the family (module docs) from `start`, the UAV's state when it first saw `obstacle`.
///
/// # Errors
/// The model's [`uav::Error`] when `start` cannot be flown.
///
/// # Panics
/// Never.
///
/// # Memory
/// One `f64` per tick of a held turn's look-ahead (at most [`MAX_TICKS`] + 1), reused.
pub fn assess(model: &Model, start: &State, obstacle: &Obstacle) -> Result<Verdict, uav::Error> {
    let distance = |s: &State| f64::from(cost::signed_distance(obstacle, s.position).0);
    // The first manoeuvre flown replaces this (a closest approach is never −∞).
    let mut best =
        (Manoeuvre { first: Side::Left, switch_tick: None, throttle: Throttle::Brake }, f64::NEG_INFINITY);
    let mut flown = 0;
    // Per tick of the held turn: its closest approach up to then, shared by every reversal
    // from a later tick.
    let mut prefix_m: Vec<f64> = Vec::new();
    for throttle in Throttle::ALL {
        for first in [Side::Left, Side::Right] {
            let held = Manoeuvre { first, switch_tick: None, throttle };
            prefix_m.clear();
            let mut closest = f64::INFINITY;
            let ticks = fly(&held, model, start, |_, s| {
                closest = closest.min(distance(s));
                prefix_m.push(closest);
            })?;
            flown += 1;
            if closest > best.1 {
                best = (held, closest);
            }
            for k in 1..ticks {
                // A reversal at `k` flies the held turn's ticks 0..=k: it can come no farther
                // from the obstacle than the held turn did up to then.
                let shared = prefix_m.get(k as usize).copied().unwrap_or(f64::NEG_INFINITY);
                if shared <= best.1 {
                    continue;
                }
                let m = Manoeuvre { switch_tick: Some(k), ..held };
                let c = closest_approach_m(&m, model, start, obstacle)?;
                flown += 1;
                if c > best.1 {
                    best = (m, c);
                }
            }
        }
    }
    let (best, closest_approach_m) = best;
    Ok(Verdict { avoidable: closest_approach_m > 0.0, best, closest_approach_m, flown })
}

/// `s` seconds without trailing zeros (`3`, `0.5`), to the millisecond.
fn seconds(s: f64) -> String {
    let text = format!("{s:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use firetrack_core::Vec2;
    use firetrack_core::cost::MAX_OBSTACLE_VERTICES;
    use firetrack_core::uav::{Control, Limits};

    /// The envelope: v ∈ [11, 26] m/s, a ∈ [−5, 5] m/s², dt 1 s, bank ±`bank_rad`.
    fn model(bank_rad: f32) -> Model {
        let limits = Limits {
            speed_min_m_s: 11.0,
            speed_max_m_s: 26.0,
            accel_min_m_s2: -5.0,
            accel_max_m_s2: 5.0,
            bank_max_rad: bank_rad,
        };
        Model::new(limits, 1.0).unwrap()
    }

    /// ±15°, 0.2617994 rad (the dissertation's chapters 4–5).
    const BANK_15: f32 = std::f32::consts::PI / 12.0;
    /// ±60°, 1.0471976 rad (chapter 3).
    const BANK_60: f32 = std::f32::consts::FRAC_PI_3;

    /// An axis-aligned square of side `side_m` whose near (west) side is at `x0`, centred on
    /// `y = yc`.
    fn square(x0: f32, yc: f32, side_m: f32) -> Obstacle {
        let h = 0.5 * side_m;
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        vertices[..4].copy_from_slice(&[
            Vec2::new(x0, yc - h),
            Vec2::new(x0 + side_m, yc - h),
            Vec2::new(x0 + side_m, yc + h),
            Vec2::new(x0, yc + h),
        ]);
        Obstacle { vertices, len: 4 }
    }

    /// At the origin heading east (+x) at `v` m/s.
    fn east(v: f32) -> State {
        State { position: Vec2::ZERO, speed_m_s: v, heading_rad: 0.0 }
    }

    #[test]
    fn a_square_60_m_ahead_at_26_m_s_is_unavoidable_at_15_degrees_and_avoidable_at_60() {
        let ob = square(60.0, 0.0, 30.0);
        let start = east(26.0);
        assert!((cost::signed_distance(&ob, start.position).0 - 60.0).abs() < 1e-4);

        let tight = assess(&model(BANK_15), &start, &ob).unwrap();
        assert!(!tight.avoidable, "{tight:?}");
        assert!(tight.closest_approach_m <= 0.0, "{tight:?}");
        // Every reversal was considered: more manoeuvres than the six held turns.
        assert!(tight.flown > 6, "{tight:?}");
        // No held turn comes out better than the best.
        for throttle in Throttle::ALL {
            for first in [Side::Left, Side::Right] {
                let held = Manoeuvre { first, switch_tick: None, throttle };
                let c = closest_approach_m(&held, &model(BANK_15), &start, &ob).unwrap();
                assert!(c <= tight.closest_approach_m, "{held:?}: {c} m");
            }
        }

        let wide = assess(&model(BANK_60), &start, &ob).unwrap();
        assert!(wide.avoidable, "{wide:?}");
        assert!(wide.closest_approach_m > 0.0);
        // The best manoeuvre really keeps out, flown on its own.
        let again = closest_approach_m(&wide.best, &model(BANK_60), &start, &ob).unwrap();
        assert_eq!(again, wide.closest_approach_m);
        assert!(again > 0.0);
    }

    #[test]
    fn a_square_500_m_ahead_is_avoidable_at_15_degrees() {
        let v = assess(&model(BANK_15), &east(26.0), &square(500.0, 0.0, 30.0)).unwrap();
        assert!(v.avoidable, "{v:?}");
        // A held turn at 26 m/s reaches about its radius, 257 m, ahead: it stays > 200 m off.
        assert!(v.closest_approach_m > 200.0, "{v:?}");
    }

    #[test]
    fn a_square_beside_the_track_is_avoided_by_turning_away_from_it() {
        // A 60 m square on the held left turn's circle (R 152 m at 20 m/s), 60° into it and
        // 46 m left of the track: turning right keeps out, left goes in.
        let ob = square(105.0, 76.0, 60.0);
        let m = model(BANK_15);
        let v = assess(&m, &east(20.0), &ob).unwrap();
        assert!(v.avoidable, "{v:?}");
        assert_eq!(v.best.first, Side::Right, "{v:?}");
        let left = Manoeuvre { first: Side::Left, switch_tick: None, throttle: Throttle::Cruise };
        assert!(closest_approach_m(&left, &m, &east(20.0), &ob).unwrap() < 0.0);
    }

    #[test]
    fn a_held_turn_flies_the_closed_form_circle() {
        // Cruising at 26 m/s and 15°, each tick turns by Δθ = g·dt·tan φ / v and moves v·dt
        // along the heading before it: the positions are the vertices of a regular polygon
        // whose circumcircle has radius R = v·dt / (2 sin(Δθ/2)) about (v·dt/2, R cos(Δθ/2)),
        // within 0.1 % of the continuous turn radius v² / (g tan φ) = 257.3 m.
        let m = model(BANK_15);
        let (v, dt) = (26.0f64, 1.0f64);
        let dth = 9.81 * f64::from(BANK_15).tan() * dt / v;
        let r = v * dt / (2.0 * (0.5 * dth).sin());
        let kinematic = v * v / (9.81 * f64::from(BANK_15).tan());
        assert!((r / kinematic - 1.0).abs() < 1e-3, "R {r} m, kinematic {kinematic} m");
        let centre = (0.5 * v * dt, r * (0.5 * dth).cos());
        let left = Manoeuvre { first: Side::Left, switch_tick: None, throttle: Throttle::Cruise };
        let mut top = f64::NEG_INFINITY;
        let ticks = fly(&left, &m, &east(26.0), |t, s| {
            let (x, y) = (f64::from(s.position.x), f64::from(s.position.y));
            let off = (x - centre.0).hypot(y - centre.1) - r;
            assert!(off.abs() < 0.05, "tick {t}: {off} m off the circle");
            top = top.max(y);
        })
        .unwrap();
        // 360° at Δθ a tick.
        assert_eq!(ticks, (std::f64::consts::TAU / dth).ceil() as u32);
        assert!((top - (centre.1 + r)).abs() < r * (1.0 - (0.5 * dth).cos()) + 0.05, "top {top}");

        // A square whose near side lies 50 m beyond the circle's top: the held turn's closest
        // approach is 50 m plus the top vertex's sag below the circle (< 0.33 m here).
        let beyond = (centre.1 + r) as f32 + 50.0;
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        let cx = centre.0 as f32;
        vertices[..4].copy_from_slice(&[
            Vec2::new(cx - 15.0, beyond),
            Vec2::new(cx + 15.0, beyond),
            Vec2::new(cx + 15.0, beyond + 30.0),
            Vec2::new(cx - 15.0, beyond + 30.0),
        ]);
        let ob = Obstacle { vertices, len: 4 };
        let closest = closest_approach_m(&left, &m, &east(26.0), &ob).unwrap();
        let sag = r * (1.0 - (0.5 * dth).cos());
        assert!(closest >= 50.0 - 0.01 && closest <= 50.0 + sag + 0.01, "closest {closest} m, sag {sag} m");
    }

    #[test]
    fn a_reversal_holds_one_side_then_the_other() {
        let m = model(BANK_15);
        let limits = m.limits();
        let r = Manoeuvre { first: Side::Right, switch_tick: Some(3), throttle: Throttle::Accelerate };
        assert_eq!(r.control(2, limits), Control { accel_m_s2: 5.0, bank_rad: -BANK_15 });
        assert_eq!(r.control(3, limits), Control { accel_m_s2: 5.0, bank_rad: BANK_15 });
        assert_eq!(name(&r, 1.0), "right-then-left-at-3s-accelerate");
        assert_eq!(name(&r, 0.1), "right-then-left-at-0.3s-accelerate");
        let l = Manoeuvre { first: Side::Left, switch_tick: None, throttle: Throttle::Brake };
        assert_eq!(name(&l, 1.0), "left-brake");
        // After the reversal the UAV turns the other way: its heading comes back towards 0.
        let mut headings = Vec::new();
        fly(&r, &m, &east(20.0), |_, s| headings.push(s.heading_rad)).unwrap();
        assert!(headings[3] < headings[2] && headings[5] > headings[3], "{headings:?}");
    }

    #[test]
    fn a_start_outside_the_envelope_is_a_typed_error() {
        let ob = square(60.0, 0.0, 30.0);
        assert_eq!(assess(&model(BANK_15), &east(5.0), &ob), Err(uav::Error::SpeedOutsideEnvelope));
        let nan = State { position: Vec2::new(f32::NAN, 0.0), ..east(20.0) };
        assert_eq!(assess(&model(BANK_15), &nan, &ob), Err(uav::Error::NonFiniteState));
    }
}
