//! The local obstacle reflex (dissertation §3.3.5, §3.4): when an obstacle polygon enters the
//! camera footprint, slow down and bank away from the obstacle's side for that tick, before the
//! planner takes the remembered obstacle into its cost.

use crate::camera::View;
use crate::config::ReflexConfig;
use crate::cost::Obstacle;
use crate::geometry::Vec2;
use crate::uav::{Control, Limits};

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

/// Crossing-number point-in-polygon test.
fn contains(poly: &[Vec2], p: Vec2) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) =
            (poly.get(i).copied().unwrap_or_default(), poly.get((i + 1) % n).copied().unwrap_or_default());
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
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
}
