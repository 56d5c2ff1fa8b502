use super::*;

fn t(x: f32, y: f32, ring: u16) -> Target {
    Target { position: Vec2::new(x, y), ring, zone: ring, unobserved_s: 0.0 }
}

#[test]
fn zone_weights_reproduce_the_dissertations_worked_example() {
    // Zones of 2, 3 and 2 points; the first two of zone 2 observed (§3.3.3).
    let zone_of_point = [0usize, 0, 1, 1, 1, 2, 2];
    let observed = [false, false, true, true, false, false, false];
    let mut unobserved = [0u32; 3];
    for (z, o) in zone_of_point.iter().zip(&observed) {
        if !o {
            unobserved[*z] += 1;
        }
    }
    assert_eq!(unobserved, [2, 1, 2]);
    let cfg = CostConfig::default();
    let mut w = [0.0f32; 3];
    zone_weights(&cfg, &unobserved, &mut w);
    let per_point: Vec<f32> = zone_of_point.iter().map(|z| w[*z]).collect();
    let (w1, w2) = (cfg.zone_weight_max, cfg.zone_weight_min);
    // The printed vector ends in `w3·w3`, a typo: zone 3 ties zone 1 for the maximum.
    assert_eq!(per_point, [w1, w1, w2, w2, w2, w1, w1]);
    // Three distinct counts use the middle weight; one zone alone gets the maximum.
    zone_weights(&cfg, &[5, 3, 1], &mut w);
    assert_eq!(w, [cfg.zone_weight_max, cfg.zone_weight_mid, cfg.zone_weight_min]);
    let mut one = [0.0f32];
    zone_weights(&cfg, &[4], &mut one);
    assert_eq!(one, [cfg.zone_weight_max]);
}

#[test]
fn edges_follow_rings_and_close_them() {
    let targets = [t(0.0, 0.0, 0), t(1.0, 0.0, 0), t(1.0, 1.0, 0), t(5.0, 5.0, 1), t(6.0, 5.0, 1)];
    let e: Vec<(Vec2, Vec2)> = edges(&targets).collect();
    let p = |i: usize| targets[i].position;
    assert_eq!(e, vec![(p(0), p(1)), (p(1), p(2)), (p(2), p(0)), (p(3), p(4)), (p(4), p(3))]);
}

#[test]
fn signed_distance_of_a_square_by_hand() {
    let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
    vertices[..4].copy_from_slice(&[
        Vec2::new(0.0, 0.0),
        Vec2::new(10.0, 0.0),
        Vec2::new(10.0, 10.0),
        Vec2::new(0.0, 10.0),
    ]);
    let sq = Obstacle { vertices, len: 4 };
    let (d, g) = signed_distance(&sq, Vec2::new(15.0, 5.0));
    assert_eq!((d, g), (5.0, Vec2::new(1.0, 0.0)));
    // Inside, 3 m from the east edge: moving east raises the signed distance toward 0.
    let (d, g) = signed_distance(&sq, Vec2::new(7.0, 5.0));
    assert_eq!((d, g), (-3.0, Vec2::new(1.0, 0.0)));
    let (d, _) = signed_distance(&sq, Vec2::new(13.0, 14.0));
    assert_eq!(d, 5.0);
}

/// The sequential scan `signed_distance` was before its edges were tabled per tick: the
/// reference the tabled, vectorisable version must match bit for bit.
fn signed_distance_scan(ob: &Obstacle, p: Vec2) -> (f32, Vec2) {
    let n = usize::from(ob.len).clamp(3, MAX_OBSTACLE_VERTICES);
    let (mut best, mut best_dir, mut inside) = (f32::INFINITY, Vec2::ZERO, false);
    for i in 0..MAX_OBSTACLE_VERTICES {
        let live = i < n;
        let (a, b) = (ob.vertices[i % n], ob.vertices[(i + 1) % n]);
        let ab = b - a;
        let len_sq = ab.norm_sq();
        let s = if len_sq > 0.0 { ((p - a).dot(ab) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
        let d = p - (a + ab * s);
        let r = d.norm();
        if live && r < best {
            best = r;
            best_dir = if r > 0.0 { d * (1.0 / r) } else { Vec2::ZERO };
        }
        if live && ((a.y > p.y) != (b.y > p.y)) {
            let x_cross = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x_cross {
                inside = !inside;
            }
        }
    }
    if inside { (-best, -best_dir) } else { (best, best_dir) }
}

#[test]
fn signed_distance_matches_the_sequential_scan_bit_for_bit() {
    let mut rng = crate::nn::SplitMix64::new(11);
    let mut coord = |scale: f32| (crate::nn::unit(&mut rng) - 0.5) * scale;
    let bits = |(d, g): (f32, Vec2)| (d.to_bits(), g.x.to_bits(), g.y.to_bits());
    for case in 0..2000 {
        let len = 3 + case % (MAX_OBSTACLE_VERTICES - 2);
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        for v in vertices.iter_mut().take(len) {
            // Snapped to a 10 m lattice every fourth case: repeated vertices (zero-length
            // edges), horizontal edges and points exactly on edges or vertices.
            *v = Vec2::new(coord(400.0), coord(400.0));
            if case % 4 == 0 {
                *v = Vec2::new((v.x / 100.0).round() * 10.0, (v.y / 100.0).round() * 10.0);
            }
        }
        let ob = Obstacle { vertices, len: len as u8 };
        for k in 0..8 {
            let mut p = Vec2::new(coord(600.0), coord(600.0));
            if case % 4 == 0 {
                p = if k == 0 {
                    vertices[0]
                } else {
                    Vec2::new((p.x / 60.0).round() * 10.0, (p.y / 60.0).round() * 10.0)
                };
            }
            assert_eq!(
                bits(signed_distance(&ob, p)),
                bits(signed_distance_scan(&ob, p)),
                "case {case}, point {p:?}"
            );
        }
    }
}

/// The intended in-view reward, isolated as the difference from a cost without it: a
/// point just seen is worth nothing, one unseen for `stale_after_s` or longer the full
/// `R·ρ/√(r² + ρ²)`, one between its share (by hand for a triangle of targets).
#[test]
fn the_in_view_reward_pays_for_stale_points_only() {
    let state = crate::uav::State { position: Vec2::new(50.0, 30.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let view = crate::camera::FootprintSpec::DISSERTATION.footprint().unwrap().at(&state);
    let mut targets = [t(0.0, 0.0, 0), t(100.0, 0.0, 0), t(50.0, 80.0, 0)];
    let ages = [0.0, 150.0, 600.0];
    for (target, age) in targets.iter_mut().zip(ages) {
        target.unobserved_s = age;
    }
    let scene = Scene {
        view: &view,
        position: state.position,
        reach_m: 260.0,
        targets: &targets,
        zone_weight: &[],
        teammates: &[],
        obstacles: &[],
        objective: Objective::Track,
    };
    let cfg = CostConfig::default();
    let without = CostConfig { stale_reward: 0.0, ..cfg };
    let (with, without) = (Terms::prepare(&cfg, &scene).unwrap(), Terms::prepare(&without, &scene).unwrap());
    let rho = cfg.stale_reward_radius_m;
    for p in [Vec2::new(20.0, 30.0), Vec2::new(-400.0, 250.0), Vec2::new(50.0, 80.0)] {
        let expected: f32 = targets
            .iter()
            .zip(ages)
            .map(|(target, age)| {
                let share = (age / cfg.stale_after_s).min(1.0);
                -cfg.stale_reward * share * rho / libm::sqrtf((p - target.position).norm_sq() + rho * rho)
            })
            .sum();
        let reward = with.stage_cost(p, 1) - without.stage_cost(p, 1);
        assert!((reward - expected).abs() <= 1e-3 * expected.abs(), "at {p:?}: {reward} vs {expected}");
    }
    // All just seen: no reward anywhere.
    let fresh = [t(0.0, 0.0, 0), t(100.0, 0.0, 0), t(50.0, 80.0, 0)];
    let scene = Scene { targets: &fresh, ..scene };
    let (with, without) = (
        Terms::prepare(&cfg, &scene).unwrap(),
        Terms::prepare(&CostConfig { stale_reward: 0.0, ..cfg }, &scene).unwrap(),
    );
    for p in [Vec2::new(20.0, 30.0), Vec2::new(0.0, 0.0)] {
        assert_eq!(with.stage_cost(p, 1), without.stage_cost(p, 1));
    }
}

/// Two UAVs passing head-on 40 m abreast half-way through a step (65.6 m apart at the
/// stage positions either side) are charged for 40 m; the step's gradients against
/// central differences of its value.
#[test]
fn collision_is_charged_half_way_through_a_step() {
    let state = crate::uav::State { position: Vec2::ZERO, speed_m_s: 26.0, heading_rad: 0.0 };
    let view = crate::camera::FootprintSpec::DISSERTATION.footprint().unwrap().at(&state);
    // The teammate flies west along y = 40 m, 52 m per stage: stages 3 and 4 (indices 2
    // and 3) at x = 52 and 0 m.
    let mut plan = [Vec2::ZERO; MAX_HORIZON];
    for (j, q) in plan.iter_mut().enumerate() {
        *q = Vec2::new(156.0 - 52.0 * j as f32, 40.0);
    }
    let targets = [t(0.0, 1000.0, 0), t(100.0, 1000.0, 0), t(50.0, 1080.0, 0)];
    let mates = [Teammate { plan, len: MAX_HORIZON as u8 }];
    let scene = Scene {
        view: &view,
        position: state.position,
        reach_m: 260.0,
        targets: &targets,
        zone_weight: &[],
        teammates: &mates,
        obstacles: &[],
        objective: Objective::Track,
    };
    let cfg = CostConfig { give_way_offset_m: 0.0, ..CostConfig::default() };
    let terms = Terms::prepare(&cfg, &scene).unwrap();
    let d_s = cfg.safe_distance_m + cfg.separation_margin_m;
    let penalty = |d: f32| cfg.collision_weight * (d - d_s).min(0.0).powi(2);
    // Own step 4 (stage 3 → 4) flies east from x = 0 to 52 m on y = 0.
    let (from, to) = (Vec2::new(0.0, 0.0), Vec2::new(52.0, 0.0));
    let (c, _, _) = terms.collision_step(from, to, 4);
    let at_end = to.distance(Vec2::new(0.0, 40.0));
    let expected = penalty(40.0) + penalty(at_end);
    assert!((c - expected).abs() <= 1e-4 * expected, "{c} vs {expected}");
    // Gradients, off the symmetric point.
    let (from, to) = (Vec2::new(-7.0, 12.0), Vec2::new(47.0, 3.0));
    let (_, g_from, g_to) = terms.collision_step(from, to, 4);
    // Steps of 0.5 m: the f32 cost (about 10⁶) rounds by 0.06, 0.06 per unit of gradient.
    let h = 0.5f32;
    let f = |a: Vec2, b: Vec2| f64::from(terms.collision_step(a, b, 4).0);
    let (dx, dy) = (Vec2::new(h, 0.0), Vec2::new(0.0, h));
    let numeric = [
        (f(from + dx, to) - f(from - dx, to)) / (2.0 * f64::from(h)),
        (f(from + dy, to) - f(from - dy, to)) / (2.0 * f64::from(h)),
        (f(from, to + dx) - f(from, to - dx)) / (2.0 * f64::from(h)),
        (f(from, to + dy) - f(from, to - dy)) / (2.0 * f64::from(h)),
    ];
    let exact = [g_from.x, g_from.y, g_to.x, g_to.y].map(f64::from);
    for (n, e) in numeric.iter().zip(exact) {
        assert!((n - e).abs() <= 1e-3 * e.abs().max(1.0), "{numeric:?} vs {exact:?}");
    }
}

#[test]
fn bad_scenes_are_refused() {
    let view = crate::camera::FootprintSpec::DISSERTATION.footprint().unwrap().at(&crate::uav::State {
        position: Vec2::ZERO,
        speed_m_s: 18.0,
        heading_rad: 0.0,
    });
    let cfg = CostConfig::default();
    let scene = |targets: &'static [Target]| Scene {
        view: &view,
        position: Vec2::ZERO,
        reach_m: 260.0,
        targets,
        zone_weight: &[],
        teammates: &[],
        obstacles: &[],
        objective: Objective::Track,
    };
    assert_eq!(Terms::prepare(&cfg, &scene(&[])).err(), Some(Error::NoTargets));
    static NAN: [Target; 1] =
        [Target { position: Vec2::new(f32::NAN, 0.0), ring: 0, zone: 0, unobserved_s: 0.0 }];
    assert_eq!(Terms::prepare(&cfg, &scene(&NAN)).err(), Some(Error::NonFinite));
    static SPLIT: [Target; 3] = [
        Target { position: Vec2::new(0.0, 0.0), ring: 0, zone: 0, unobserved_s: 0.0 },
        Target { position: Vec2::new(1.0, 0.0), ring: 1, zone: 0, unobserved_s: 0.0 },
        Target { position: Vec2::new(2.0, 0.0), ring: 0, zone: 0, unobserved_s: 0.0 },
    ];
    assert_eq!(Terms::prepare(&cfg, &scene(&SPLIT)).err(), Some(Error::RingNotContiguous));
}
