//! The local obstacle reflex (dissertation §3.3.5, §3.4): when an obstacle polygon enters the
//! camera footprint, slow down and bank away from the obstacle's side for that tick, before the
//! planner takes the remembered obstacle into its cost.
//!
//! And the guard over the planner: the cost only penalises stages near an obstacle, so a plan
//! may still cross one (between stages, or when every way round costs more). A plan that meets
//! a remembered obstacle is checked against an [`escape`], and the escape flies when it meets
//! none, or meets one later.

use crate::camera::View;
use crate::config::{MAX_HORIZON, ReflexConfig};
use crate::cost::Obstacle;
use crate::geometry::{Vec2, encloses, segments_touch};
use crate::plan::Plan;
use crate::uav::{self, Control, Limits, State};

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

/// The first stage (1-based) at which the path from `from` through `stages` meets one of
/// `obstacles`: a stage inside one, or the leg to it crossing an edge; `None` when it meets none.
pub fn first_contact(from: Vec2, stages: &[Vec2], obstacles: &[Obstacle]) -> Option<usize> {
    let mut a = from;
    for (k, &b) in stages.iter().enumerate() {
        let hit = obstacles.iter().any(|ob| {
            let v = ob.vertices();
            contains(v, b)
                || (0..v.len()).any(|i| {
                    let (c, d) = (
                        v.get(i).copied().unwrap_or_default(),
                        v.get((i + 1) % v.len()).copied().unwrap_or_default(),
                    );
                    segments_touch(a, b, c, d)
                })
        });
        if hit {
            return Some(k + 1);
        }
        a = b;
    }
    None
}

/// The way out of `obstacles` for `steps` steps (at most [`MAX_HORIZON`]) from `state`: the
/// reflex's deceleration with the full bank to one side, the side whose path meets no
/// obstacle, else the one that meets its first later; `prefer_left` breaks a tie. Returns the
/// plan (a constant control) and its [`first_contact`].
pub fn escape(
    cfg: &ReflexConfig,
    model: &uav::Model,
    state: &State,
    obstacles: &[Obstacle],
    steps: usize,
    prefer_left: bool,
) -> (Plan, Option<usize>) {
    let steps = steps.clamp(1, MAX_HORIZON);
    let bank = cfg.bank_rad.abs();
    let side = |bank_rad: f32| {
        let u = model.limits().clamp(Control { accel_m_s2: cfg.accel_m_s2, bank_rad });
        let mut plan =
            Plan { controls: [u; MAX_HORIZON], positions: [state.position; MAX_HORIZON], len: steps as u8 };
        let mut s = *state;
        for p in plan.positions.iter_mut().take(steps) {
            s = model.propagate(&s, u);
            *p = s.position;
        }
        let contact = first_contact(state.position, plan.positions.get(..steps).unwrap_or(&[]), obstacles);
        (plan, contact)
    };
    let (first, second) = if prefer_left { (side(bank), side(-bank)) } else { (side(-bank), side(bank)) };
    // Later is better, and no contact latest of all.
    let later = |c: Option<usize>| c.unwrap_or(usize::MAX);
    if later(second.1) > later(first.1) { second } else { first }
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
    fn first_contact_counts_a_leg_that_crosses_between_stages() {
        let ob = [square(Vec2::new(100.0, 0.0), 10.0)];
        let o = Vec2::ZERO;
        assert_eq!(first_contact(o, &[Vec2::new(50.0, 0.0), Vec2::new(150.0, 0.0)], &ob), Some(2));
        assert_eq!(first_contact(o, &[Vec2::new(50.0, 0.0), Vec2::new(95.0, 0.0)], &ob), Some(2));
        assert_eq!(first_contact(o, &[Vec2::new(100.0, 0.0)], &ob), Some(1));
        assert_eq!(first_contact(o, &[Vec2::new(50.0, 20.0), Vec2::new(150.0, 20.0)], &ob), None);
        // Grazing a corner counts.
        assert_eq!(first_contact(Vec2::new(80.0, -20.0), &[Vec2::new(100.0, 0.0)], &ob), Some(1));
        assert_eq!(first_contact(o, &[], &ob), None);
        assert_eq!(first_contact(o, &[Vec2::new(150.0, 0.0)], &[]), None);
    }

    #[test]
    fn the_escape_takes_the_side_that_stays_clear() {
        // Due east at 26 m/s, braking at 5 m/s² with a 15° bank: the left path is
        // (26, 0), (46.9, 2.1), (62.5, 5.7), (72.7, 9.9), (81.5, 16.4), (88.7, 24.8), …, its
        // farthest east 96.0 m at 45 m north; the right path is its mirror.
        let model = uav::Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
        let cfg = ReflexConfig::default();
        let state = State { position: Vec2::ZERO, speed_m_s: 26.0, heading_rad: 0.0 };
        // Ahead and to the right: only the left turn clears it.
        let right = [rect(85.0, -100.0, 200.0, 10.0)];
        assert_eq!(
            first_contact(Vec2::ZERO, &[Vec2::new(26.0, 0.0), Vec2::new(130.0, 0.0)], &right),
            Some(2)
        );
        let (plan, contact) = escape(&cfg, &model, &state, &right, 10, false);
        assert_eq!(contact, None);
        assert_eq!(plan.len, 10);
        assert_eq!(plan.first(), Control { accel_m_s2: -5.0, bank_rad: core::f32::consts::PI / 12.0 });
        let mut s = state;
        for p in &plan.positions[..10] {
            s = model.propagate(&s, plan.first());
            assert_eq!(*p, s.position);
        }
        assert!((plan.positions[5].x - 88.7).abs() < 0.1 && (plan.positions[5].y - 24.8).abs() < 0.1);
        // Its mirror: the right turn, whichever side is preferred.
        let left = [rect(85.0, -10.0, 200.0, 100.0)];
        let (plan, contact) = escape(&cfg, &model, &state, &left, 10, true);
        assert_eq!((contact, plan.first().bank_rad), (None, -core::f32::consts::PI / 12.0));
        // A wall across both: each side meets it at the same stage, and the preferred side flies.
        let wall = [rect(60.0, -300.0, 200.0, 300.0)];
        let (plan, contact) = escape(&cfg, &model, &state, &wall, 10, true);
        assert_eq!((contact, plan.first().bank_rad > 0.0), (Some(3), true));
        let (plan, _) = escape(&cfg, &model, &state, &wall, 10, false);
        assert!(plan.first().bank_rad < 0.0);
    }
}
