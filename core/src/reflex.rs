//! The local obstacle reflex (dissertation §3.3.5, §3.4): when an obstacle polygon enters the
//! camera footprint, slow down and bank away from the obstacle's side for that tick, before the
//! planner takes the remembered obstacle into its cost.
//!
//! And the guard over every control the tracker flies (the plan's, the reflex's, hold's): the
//! cost only penalises stages near an obstacle, so a plan may still head into one, and the
//! reflex's one tick may not be enough. A control flies only when the state it leads to keeps a
//! way out: some held turn of the [`Manoeuvre`] family from there keeps outside every known
//! obstacle for a whole circle. Otherwise the best manoeuvre of the family flies (the one
//! whose closest approach is largest), and is held while it keeps out, until a control of the
//! planner is safe again. The simulator judges an incursion avoidable with the same family,
//! so an avoidable incursion is one the guard avoids.

use crate::camera::View;
use crate::config::ReflexConfig;
use crate::cost::{Clearance, Obstacle};
use crate::geometry::{Vec2, encloses};
use crate::math;
use crate::uav::{Control, GRAVITY_M_S2, Limits, Model, State};

/// Whether any part of `obstacle` lies inside the footprint `view`.
pub fn overlaps(view: &View, obstacle: &Obstacle) -> bool {
    let v = obstacle.vertices();
    if v.iter().any(|p| view.contains(*p)) {
        return true;
    }
    // No vertex inside: the polygon still overlaps if a footprint corner is inside it, or an
    // edge crosses the footprint.
    let corners = view.corners();
    if corners.iter().any(|c| contains(v, *c)) {
        return true;
    }
    let (half_along, half_across) = view.half_extents();
    let n = v.len();
    (0..n).any(|i| {
        let a = view.to_body(v.get(i).copied().unwrap_or_default());
        let b = view.to_body(v.get((i + 1) % n).copied().unwrap_or_default());
        segment_meets_box(a, b, half_along, half_across)
    })
}

/// The reflex control when an obstacle of `obstacles` overlaps the footprint, else `None`:
/// the configured deceleration, and the configured bank away from the side where the
/// overlapping obstacles' vertices lie on average (left: turn right), both clamped to `limits`.
pub fn react(cfg: &ReflexConfig, limits: &Limits, view: &View, obstacles: &[Obstacle]) -> Option<Control> {
    let mut lateral = 0.0f32;
    let mut any = false;
    for ob in obstacles.iter().filter(|ob| overlaps(view, ob)) {
        any = true;
        let verts = ob.vertices();
        let centroid = verts.iter().fold(Vec2::ZERO, |s, p| s + *p) * (1.0 / verts.len().max(1) as f32);
        lateral += view.to_body(centroid).y;
    }
    if !any {
        return None;
    }
    // Body y is positive to the left; a positive bank turns left.
    let bank = if lateral > 0.0 { -cfg.bank_rad } else { cfg.bank_rad };
    Some(limits.clamp(Control { accel_m_s2: cfg.accel_m_s2, bank_rad: bank }))
}

/// Which way an extremal manoeuvre holds the bank.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Bank at `+bank_max`: turning counter-clockwise.
    Left,
    /// Bank at `−bank_max`: turning clockwise.
    Right,
}

impl Side {
    /// The other side.
    pub fn other(self) -> Self {
        match self {
            Self::Left => Self::Right,
            Self::Right => Self::Left,
        }
    }

    fn bank_rad(self, limits: &Limits) -> f32 {
        match self {
            Self::Left => limits.bank_max_rad,
            Self::Right => -limits.bank_max_rad,
        }
    }
}

/// The acceleration an extremal manoeuvre holds throughout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Throttle {
    /// `accel_min`: slowing to `V_min` tightens the turn.
    Brake,
    /// 0: the speed at the start.
    Cruise,
    /// `accel_max`: the obstacle is passed sooner, on a wider turn.
    Accelerate,
}

impl Throttle {
    /// The order manoeuvres are tried in (and ties broken by).
    pub const ALL: [Self; 3] = [Self::Brake, Self::Cruise, Self::Accelerate];

    fn accel_m_s2(self, limits: &Limits) -> f32 {
        match self {
            Self::Brake => limits.accel_min_m_s2,
            Self::Cruise => 0.0,
            Self::Accelerate => limits.accel_max_m_s2,
        }
    }
}

/// One extremal manoeuvre, flown from its start (tick 0): the bank at its limit to one side,
/// reversed once to the other at `switch_tick` or held, with the acceleration held at a limit
/// or 0.
///
/// Flown until, after its reversal and once its speed has stopped changing, it has turned
/// through a further 360° (or for a given most ticks): from then on it flies the same circle
/// again, so a manoeuvre that kept out of a fixed obstacle over its look-ahead keeps out of it
/// for good.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Manoeuvre {
    /// The side the bank is held to first.
    pub first: Side,
    /// The tick from which the bank is held to the other side, if it is reversed (≥ 1).
    pub switch_tick: Option<u32>,
    /// The acceleration.
    pub throttle: Throttle,
}

impl Manoeuvre {
    /// The bank held to `first` throughout.
    pub const fn held(first: Side, throttle: Throttle) -> Self {
        Self { first, switch_tick: None, throttle }
    }

    /// The control at tick `tick` (0: the start).
    pub fn control(&self, tick: u32, limits: &Limits) -> Control {
        let side = match self.switch_tick {
            Some(k) if tick >= k => self.first.other(),
            _ => self.first,
        };
        Control { accel_m_s2: self.throttle.accel_m_s2(limits), bank_rad: side.bank_rad(limits) }
    }

    /// The same manoeuvre started one tick later: what is left of it after its first control.
    pub fn after_one_tick(&self) -> Self {
        match self.switch_tick {
            Some(k) if k > 1 => Self { switch_tick: Some(k - 1), ..*self },
            Some(_) => Self::held(self.first.other(), self.throttle),
            None => *self,
        }
    }

    /// Flies it from `start` with `model` over its look-ahead, at most `max_ticks` ticks,
    /// calling `visit` with each tick's state, tick 0 (`start`) included, until `visit`
    /// returns `false`; returns the ticks flown.
    pub fn fly(
        &self,
        model: &Model,
        start: &State,
        max_ticks: u32,
        mut visit: impl FnMut(u32, &State) -> bool,
    ) -> u32 {
        let limits = model.limits();
        // The heading change of a tick at full bank is this over the speed (the model's eq 18).
        let turn_m_rad = GRAVITY_M_S2 * model.dt_s() * math::tan(limits.bank_max_rad);
        let mut state = *start;
        let mut tick = 0;
        let mut turned_rad = 0.0f32;
        if !visit(tick, &state) {
            return tick;
        }
        while tick < max_ticks && turned_rad < core::f32::consts::TAU {
            let next = model.propagate(&state, self.control(tick, limits));
            // The final circle begins once the bank no longer reverses and the speed has
            // stopped changing; its 360° are counted from there.
            let reversed = self.switch_tick.is_none_or(|k| tick >= k);
            if reversed && next.speed_m_s == state.speed_m_s {
                turned_rad += turn_m_rad / state.speed_m_s;
            }
            state = next;
            tick += 1;
            if !visit(tick, &state) {
                break;
            }
        }
        tick
    }
}

/// Most ticks the guard flies one manoeuvre: a held turn at 26 m/s closes in 62 ticks at
/// ±15° and 1 s, in 128 at ±7.4°; a slower turn is judged over its first 128 ticks. Bounds
/// the guard's work per tick.
pub const LOOKAHEAD_TICKS: u32 = 128;
/// Latest reversal the guard tries, ticks after now (the simulator's judgement tries every
/// one).
pub const LATEST_REVERSAL_TICKS: u32 = 16;

/// The known obstacles near a state, and the manoeuvres flown against them.
#[derive(Clone, Copy, Debug)]
pub struct Guard<'a> {
    model: &'a Model,
    clearance: Clearance,
}

impl<'a> Guard<'a> {
    /// The guard for manoeuvres from `state` (or one tick on) among `obstacles`: only those a
    /// manoeuvre could reach are kept.
    pub fn new(model: &'a Model, state: &State, obstacles: &[Obstacle]) -> Self {
        Self { model, clearance: Clearance::near(obstacles, state.position, reach_m(model)) }
    }

    /// No obstacle is within reach: every control is safe.
    pub fn is_clear(&self) -> bool {
        self.clearance.is_empty()
    }

    /// `state` is inside an obstacle already (one that appeared over the UAV): no manoeuvre of
    /// the family keeps out, and each turns about inside; the way out is the planner's.
    pub fn is_inside(&self, state: &State) -> bool {
        self.clearance.distance(state.position) <= 0.0
    }

    /// The closest approach of `m` flown from `start`, m (negative: it goes inside), or a
    /// value at or below `floor` as soon as it comes that close (flying on cannot raise it).
    pub fn closest_approach_m(&self, m: &Manoeuvre, start: &State, floor: f32) -> f32 {
        let mut closest = f32::INFINITY;
        m.fly(self.model, start, LOOKAHEAD_TICKS, |_, s| {
            closest = closest.min(self.clearance.distance(s.position));
            closest > floor
        });
        closest
    }

    /// Whether some held turn from `state` keeps out of every obstacle; `prefer`'s turns are
    /// tried first (the one a control already banks to).
    pub fn has_way_out(&self, state: &State, prefer: Side) -> bool {
        [prefer, prefer.other()].into_iter().any(|side| {
            Throttle::ALL
                .into_iter()
                .any(|throttle| self.closest_approach_m(&Manoeuvre::held(side, throttle), state, 0.0) > 0.0)
        })
    }

    /// The manoeuvre from `state` whose closest approach is largest (held turns, then each
    /// reversal up to [`LATEST_REVERSAL_TICKS`]; the first on a tie), and that approach.
    pub fn best(&self, state: &State) -> (Manoeuvre, f32) {
        let mut best = (Manoeuvre::held(Side::Left, Throttle::Brake), f32::NEG_INFINITY);
        // Per tick of the held turn: its closest approach up to then, shared by every reversal
        // from a later tick.
        let mut prefix_m = [f32::NEG_INFINITY; LATEST_REVERSAL_TICKS as usize + 1];
        for throttle in Throttle::ALL {
            for first in [Side::Left, Side::Right] {
                let held = Manoeuvre::held(first, throttle);
                let mut closest = f32::INFINITY;
                let ticks = held.fly(self.model, state, LOOKAHEAD_TICKS, |t, s| {
                    closest = closest.min(self.clearance.distance(s.position));
                    if let Some(p) = prefix_m.get_mut(t as usize) {
                        *p = closest;
                    }
                    true
                });
                if closest > best.1 {
                    best = (held, closest);
                }
                for k in 1..ticks.min(LATEST_REVERSAL_TICKS + 1) {
                    // A reversal at `k` flies the held turn's ticks 0..=k: it comes no farther
                    // from the obstacles than the held turn did up to then.
                    if prefix_m.get(k as usize).is_none_or(|&shared| shared <= best.1) {
                        continue;
                    }
                    let m = Manoeuvre { switch_tick: Some(k), ..held };
                    let c = self.closest_approach_m(&m, state, best.1);
                    if c > best.1 {
                        best = (m, c);
                    }
                }
            }
        }
        best
    }
}

/// How far from its start a manoeuvre of the guard can fly, m: the distance covered at the
/// top speed until its speed has settled and its bank no longer reverses, then the diameter
/// of the widest circle; at most the look-ahead's length.
fn reach_m(model: &Model) -> f32 {
    let l = model.limits();
    let dt = model.dt_s();
    let v = l.speed_max_m_s;
    let path = v * dt * LOOKAHEAD_TICKS as f32;
    let slowest = l.accel_max_m_s2.min(-l.accel_min_m_s2);
    let tan = math::tan(l.bank_max_rad);
    if !(slowest > 0.0 && tan > 0.0) {
        return path;
    }
    // Whole ticks, rounded up.
    let settle_ticks = (l.speed_max_m_s - l.speed_min_m_s) / (slowest * dt) + 1.0;
    let circle = 2.0 * v * v / (GRAVITY_M_S2 * tan);
    // A metre of slack for rounding.
    (v * dt * (settle_ticks + LATEST_REVERSAL_TICKS as f32) + circle + 1.0).min(path)
}

/// Whether `p` lies inside the polygon `poly`.
fn contains(poly: &[Vec2], p: Vec2) -> bool {
    encloses(poly.iter().copied().zip(poly.iter().copied().cycle().skip(1)), p)
}

/// Liang–Barsky: does segment `a`–`b` meet the box |x| ≤ hx, |y| ≤ hy?
fn segment_meets_box(a: Vec2, b: Vec2, hx: f32, hy: f32) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [(-d.x, a.x + hx), (d.x, hx - a.x), (-d.y, a.y + hy), (d.y, hy - a.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::FootprintSpec;
    use crate::cost::MAX_OBSTACLE_VERTICES;
    use crate::uav::State;

    fn square(centre: Vec2, half: f32) -> Obstacle {
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        for (k, (dx, dy)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].into_iter().enumerate() {
            vertices[k] = centre + Vec2::new(dx * half, dy * half);
        }
        Obstacle { vertices, len: 4 }
    }

    fn view_east() -> View {
        // Heading east: the footprint spans x ∈ [−86.3, 86.3], y ∈ [−181.7, 181.7] about the UAV.
        let state = State { position: Vec2::new(1000.0, 1000.0), speed_m_s: 18.0, heading_rad: 0.0 };
        FootprintSpec::DISSERTATION.footprint().unwrap().at(&state)
    }

    #[test]
    fn overlap_by_vertex_corner_and_crossing_edge() {
        let v = view_east();
        assert!(overlaps(&v, &square(Vec2::new(1080.0, 1000.0), 10.0)), "vertex inside");
        assert!(!overlaps(&v, &square(Vec2::new(1120.0, 1000.0), 10.0)), "just ahead of the front edge");
        assert!(overlaps(&v, &square(Vec2::new(1000.0, 1000.0), 500.0)), "footprint inside the obstacle");
        // A thin bar across the footprint with every vertex outside it.
        let mut bar = square(Vec2::ZERO, 0.0);
        bar.vertices[..4].copy_from_slice(&[
            Vec2::new(1050.0, 700.0),
            Vec2::new(1060.0, 700.0),
            Vec2::new(1060.0, 1300.0),
            Vec2::new(1050.0, 1300.0),
        ]);
        assert!(overlaps(&v, &bar), "edge crossing");
    }

    #[test]
    fn reflex_banks_away_from_the_obstacle_side_within_limits() {
        let v = view_east();
        let cfg = ReflexConfig::default();
        let left = [square(Vec2::new(1060.0, 1150.0), 20.0)];
        let right = [square(Vec2::new(1060.0, 850.0), 20.0)];
        let lim = Limits::CHAPTER_3;
        let on_left = react(&cfg, &lim, &v, &left).unwrap();
        assert_eq!(on_left, Control { accel_m_s2: -5.0, bank_rad: -core::f32::consts::FRAC_PI_4 });
        let on_right = react(&cfg, &lim, &v, &right).unwrap();
        assert_eq!(on_right.bank_rad, core::f32::consts::FRAC_PI_4);
        // The chapters 4–5 limit ±π/12 clamps the reflex bank.
        let tight = react(&cfg, &Limits::CHAPTERS_4_5, &v, &left).unwrap();
        assert_eq!(tight.bank_rad, -core::f32::consts::PI / 12.0);
        assert_eq!(react(&cfg, &lim, &v, &[square(Vec2::new(2000.0, 2000.0), 20.0)]), None);
    }

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Obstacle {
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        vertices[..4].copy_from_slice(&[
            Vec2::new(x0, y0),
            Vec2::new(x1, y0),
            Vec2::new(x1, y1),
            Vec2::new(x0, y1),
        ]);
        Obstacle { vertices, len: 4 }
    }

    #[test]
    fn the_guard_takes_the_side_that_stays_clear() {
        // Due east at 26 m/s, braking at 5 m/s² with a 15° bank: the left path is
        // (0, 0), (26, 0), (46.9, 2.1), (62.5, 5.7), (72.7, 9.9), (81.5, 16.4), (88.7, 24.8), …, its
        // farthest east 96.0 m at 45 m north; the right path is its mirror.
        let model = Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
        let state = State { position: Vec2::ZERO, speed_m_s: 26.0, heading_rad: 0.0 };
        let mut path = [Vec2::ZERO; 6];
        Manoeuvre::held(Side::Left, Throttle::Brake).fly(&model, &state, 5, |t, s| {
            path[t as usize] = s.position;
            true
        });
        assert!((path[5].x - 81.5).abs() < 0.1 && (path[5].y - 16.4).abs() < 0.1, "{path:?}");
        // Ahead and to the right: only a left turn clears it, whichever side is preferred.
        let right = [rect(85.0, -100.0, 200.0, 10.0)];
        let guard = Guard::new(&model, &state, &right);
        assert!(!guard.is_clear());
        assert!(guard.has_way_out(&state, Side::Right));
        let (best, closest) = guard.best(&state);
        assert_eq!(best.first, Side::Left, "{best:?}");
        assert!(closest > 0.0 && closest == guard.closest_approach_m(&best, &state, f32::NEG_INFINITY));
        for throttle in Throttle::ALL {
            assert!(guard.closest_approach_m(&Manoeuvre::held(Side::Right, throttle), &state, 0.0) <= 0.0);
        }
        // Its mirror.
        let left = [rect(85.0, -10.0, 200.0, 100.0)];
        assert_eq!(Guard::new(&model, &state, &left).best(&state).0.first, Side::Right);
        // A wall across both: no way out, and the best goes least deep.
        let wall = [rect(60.0, -300.0, 200.0, 300.0)];
        let guard = Guard::new(&model, &state, &wall);
        assert!(!guard.has_way_out(&state, Side::Left));
        let (best, closest) = guard.best(&state);
        assert!(closest <= 0.0);
        for first in [Side::Left, Side::Right] {
            for throttle in Throttle::ALL {
                let c =
                    guard.closest_approach_m(&Manoeuvre::held(first, throttle), &state, f32::NEG_INFINITY);
                assert!(c <= closest, "{best:?} {closest} m, held {first:?} {throttle:?} {c} m");
            }
        }
        // Far away: nothing to guard against.
        assert!(Guard::new(&model, &state, &[rect(5000.0, 0.0, 5100.0, 100.0)]).is_clear());
    }

    #[test]
    fn a_manoeuvre_one_tick_on_flies_the_rest_of_it() {
        let model = Model::new(Limits::CHAPTER_3, 1.0).unwrap();
        let state = State { position: Vec2::new(10.0, -20.0), speed_m_s: 15.0, heading_rad: 1.0 };
        for m in [
            Manoeuvre::held(Side::Right, Throttle::Accelerate),
            Manoeuvre { first: Side::Left, switch_tick: Some(1), throttle: Throttle::Brake },
            Manoeuvre { first: Side::Right, switch_tick: Some(4), throttle: Throttle::Cruise },
        ] {
            let mut whole = [state; 12];
            m.fly(&model, &state, 11, |t, s| {
                whole[t as usize] = *s;
                true
            });
            let rest = m.after_one_tick();
            rest.fly(&model, &whole[1], 10, |t, s| {
                assert_eq!(*s, whole[t as usize + 1], "{m:?} tick {t}");
                true
            });
            assert_eq!(model.propagate(&state, m.control(0, model.limits())), whole[1]);
        }
    }

    #[test]
    fn no_manoeuvre_flies_beyond_the_guards_reach() {
        for (bank_deg, dt) in [(5.0f32, 1.0f32), (15.0, 1.0), (60.0, 1.0), (30.0, 0.2), (45.0, 2.0)] {
            let limits = Limits { bank_max_rad: bank_deg.to_radians(), ..Limits::CHAPTER_3 };
            let model = Model::new(limits, dt).unwrap();
            let reach = reach_m(&model);
            for v in [limits.speed_min_m_s, 18.0, limits.speed_max_m_s] {
                let state = State { position: Vec2::new(100.0, 200.0), speed_m_s: v, heading_rad: -2.0 };
                for throttle in Throttle::ALL {
                    for switch_tick in [None, Some(1), Some(LATEST_REVERSAL_TICKS)] {
                        let m = Manoeuvre { first: Side::Left, switch_tick, throttle };
                        m.fly(&model, &state, LOOKAHEAD_TICKS, |_, s| {
                            assert!(s.position.distance(state.position) <= reach, "{m:?} ±{bank_deg}°");
                            true
                        });
                    }
                }
            }
        }
    }
}
