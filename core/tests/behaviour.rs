//! Closed-loop behaviour of the planner (dissertation chapter 3): the UAV model, the cost and
//! the planner flying against a static or scripted fire, with observation bookkeeping as the
//! tracker will do it (a target seen in the footprint has its staleness reset).

use firetrack_core::Vec2;
use firetrack_core::camera::{Footprint, FootprintSpec};
use firetrack_core::config::MAX_HORIZON;
use firetrack_core::config::ReflexConfig;
use firetrack_core::config::{CostConfig, Form, PlannerConfig};
use firetrack_core::cost::{self, Objective, Obstacle, Scene, Target, Teammate, Terms};
use firetrack_core::plan::{Plan, Planner};
use firetrack_core::reflex;
use firetrack_core::uav::{Control, Limits, Model, State};

const CENTRE: Vec2 = Vec2::new(3000.0, 3000.0);
const RADIUS: f32 = 1000.0;

fn circle(n: usize) -> Vec<Target> {
    (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            Target {
                position: CENTRE + Vec2::new(RADIUS * a.cos(), RADIUS * a.sin()),
                ring: 0,
                zone: 0,
                unobserved_s: 0.0,
            }
        })
        .collect()
}

struct Uav {
    state: State,
    planner: Planner,
    plan: Option<Plan>,
    /// Obstacles this UAV has seen (the planner carries their penalty).
    remembered: Vec<Obstacle>,
    /// Whether an obstacle was in the footprint last tick (the reflex acts on entry).
    obstacle_in_view: bool,
    reflexes: u32,
}

struct World {
    model: Model,
    footprint: Footprint,
    cost: CostConfig,
    targets: Vec<Target>,
    seen: Vec<bool>,
    uavs: Vec<Uav>,
    obstacles: Vec<Obstacle>,
    controls: Vec<Control>,
}

impl World {
    fn new(targets: Vec<Target>, starts: &[State], cost: CostConfig) -> Self {
        let model = Model::new(Limits::CHAPTER_3, 1.0).unwrap();
        let n = targets.len();
        Self {
            model,
            footprint: FootprintSpec::DISSERTATION.footprint().unwrap(),
            cost,
            targets,
            seen: vec![false; n],
            uavs: starts
                .iter()
                .map(|s| Uav {
                    state: *s,
                    planner: Planner::new(PlannerConfig::default()),
                    plan: None,
                    remembered: Vec::new(),
                    obstacle_in_view: false,
                    reflexes: 0,
                })
                .collect(),
            obstacles: Vec::new(),
            controls: Vec::new(),
        }
    }

    /// One second: observe, plan every UAV against its teammates' last plans, fly.
    fn tick(&mut self, objective: impl Fn(&State, &[Target]) -> Objective) {
        for t in &mut self.targets {
            t.unobserved_s += 1.0;
        }
        for u in &self.uavs {
            let view = self.footprint.at(&u.state);
            for (t, seen) in self.targets.iter_mut().zip(&mut self.seen) {
                if view.contains(t.position) {
                    t.unobserved_s = 0.0;
                    *seen = true;
                }
            }
        }
        let plans: Vec<Option<Plan>> = self.uavs.iter().map(|u| u.plan).collect();
        for (i, u) in self.uavs.iter_mut().enumerate() {
            let view = self.footprint.at(&u.state);
            let teammates: Vec<Teammate> = plans
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != i)
                .filter_map(|(_, p)| *p)
                .map(|p| {
                    // The broadcast plan is a tick old: shift it by one stage.
                    let mut plan = [Vec2::ZERO; MAX_HORIZON];
                    let pos = p.positions();
                    for (j, slot) in plan.iter_mut().enumerate() {
                        *slot = pos[(j + 1).min(pos.len() - 1)];
                    }
                    Teammate { plan, len: p.len }
                })
                .collect();
            let scene = Scene {
                view: &view,
                position: u.state.position,
                reach_m: 26.0 * 10.0,
                targets: &self.targets,
                zone_weight: &[self.cost.zone_weight_max],
                teammates: &teammates,
                obstacles: &u.remembered,
                objective: objective(&u.state, &self.targets),
            };
            let terms = Terms::prepare(&self.cost, &scene).unwrap();
            let (plan, _) = u.planner.plan(&self.model, &u.state, &terms).unwrap();
            let mut control = plan.first();
            // The reflex acts on the tick an obstacle enters the footprint; from then on the
            // obstacle is remembered and the planner keeps clear of it.
            let in_view: Vec<Obstacle> =
                self.obstacles.iter().filter(|o| reflex::overlaps(&view, o)).copied().collect();
            if !in_view.is_empty()
                && !u.obstacle_in_view
                && let Some(c) = reflex::react(&ReflexConfig::default(), self.model.limits(), &view, &in_view)
            {
                control = c;
                u.reflexes += 1;
            }
            u.obstacle_in_view = !in_view.is_empty();
            for o in in_view {
                if !u.remembered.contains(&o) {
                    u.remembered.push(o);
                }
            }
            self.controls.push(control);
            u.state = self.model.step(&u.state, control).unwrap();
            u.plan = Some(plan);
        }
    }

    fn assert_within_limits(&self) {
        let lim = self.model.limits();
        for c in &self.controls {
            assert!(lim.admits(*c), "control outside limits: {c:?}");
        }
        for u in &self.uavs {
            assert!(u.state.speed_m_s >= lim.speed_min_m_s && u.state.speed_m_s <= lim.speed_max_m_s);
        }
    }
}

fn distance_to_circle(p: Vec2) -> f32 {
    (p.distance(CENTRE) - RADIUS).abs()
}

fn start_at_centre() -> State {
    State { position: CENTRE, speed_m_s: 18.0, heading_rad: 0.3 }
}

/// Mean distance to the fire line over seconds 300..600, flying from the ring's centre.
fn centre_start_mean_distance(cost: CostConfig) -> (f32, World) {
    let mut w = World::new(circle(200), &[start_at_centre()], cost);
    let mut sum = 0.0;
    for t in 0..600 {
        w.tick(|_, _| Objective::Track);
        if t >= 300 {
            sum += distance_to_circle(w.uavs[0].state.position);
        }
    }
    (sum / 300.0, w)
}

#[test]
fn no_centre_trap_with_the_intended_cost_and_a_trap_with_the_literal_one() {
    let half_short = FootprintSpec::DISSERTATION.footprint().unwrap().half_short_side_m();
    let (intended, w) = centre_start_mean_distance(CostConfig::default());
    println!("mean distance to the fire line, 300-600 s: intended {intended:.1} m");
    assert!(intended < half_short, "intended cost: mean distance {intended} m ≥ {half_short} m");
    w.assert_within_limits();

    let literal = CostConfig { fire_line: Form::Literal, staleness: Form::Literal, ..CostConfig::default() };
    let (trapped, w) = centre_start_mean_distance(literal);
    println!("mean distance to the fire line, 300-600 s: literal {trapped:.1} m");
    assert!(trapped > half_short, "literal cost unexpectedly left the centre: {trapped} m");
    w.assert_within_limits();
}

#[test]
fn a_uav_on_the_ring_follows_the_front() {
    let start = State { position: CENTRE + Vec2::new(RADIUS, 0.0), speed_m_s: 18.0, heading_rad: 1.2 };
    let mut w = World::new(circle(200), &[start], CostConfig::default());
    let mut seen_at = None;
    for t in 0..600 {
        w.tick(|_, _| Objective::Track);
        let seen = w.seen.iter().filter(|s| **s).count() as f32 / w.seen.len() as f32;
        if seen >= 0.8 && seen_at.is_none() {
            seen_at = Some(t + 1);
        }
    }
    let seen = w.seen.iter().filter(|s| **s).count() as f32 / w.seen.len() as f32;
    println!("share of the ring seen in 600 s: {:.0} % (80 % after {seen_at:?} s)", 100.0 * seen);
    assert!(seen >= 0.8, "only {:.0} % of the ring seen", 100.0 * seen);
    w.assert_within_limits();
}

fn any_in_view(footprint: &Footprint, state: &State, targets: &[Target]) -> bool {
    let view = footprint.at(state);
    targets.iter().any(|t| view.contains(t.position))
}

#[test]
fn two_uavs_on_crossing_paths_keep_the_safe_distance() {
    // Both start 1.2 km out on opposite sides and head for the same stretch of the ring.
    let a =
        State { position: CENTRE + Vec2::new(RADIUS + 600.0, -600.0), speed_m_s: 20.0, heading_rad: 2.36 };
    let b =
        State { position: CENTRE + Vec2::new(RADIUS + 600.0, 600.0), speed_m_s: 20.0, heading_rad: -2.36 };
    let mut w = World::new(circle(200), &[a, b], CostConfig::default());
    let mut closest = f32::MAX;
    for _ in 0..600 {
        w.tick(|_, _| Objective::Track);
        closest = closest.min(w.uavs[0].state.position.distance(w.uavs[1].state.position));
    }
    println!("closest approach of the two UAVs: {closest:.1} m");
    assert!(closest >= 200.0, "UAVs came within {closest} m");
    w.assert_within_limits();
}

#[test]
fn an_obstacle_on_the_fire_line_is_never_entered() {
    // A 120 m × 80 m rectangle straddling the ring ahead of the UAV.
    let on_line = CENTRE + Vec2::new(0.0, RADIUS);
    let mut vertices = [Vec2::ZERO; firetrack_core::cost::MAX_OBSTACLE_VERTICES];
    for (k, (dx, dy)) in [(-60.0, -40.0), (60.0, -40.0), (60.0, 40.0), (-60.0, 40.0)].into_iter().enumerate()
    {
        vertices[k] = on_line + Vec2::new(dx, dy);
    }
    let rect = Obstacle { vertices, len: 4 };
    let start = State { position: CENTRE + Vec2::new(RADIUS, 0.0), speed_m_s: 18.0, heading_rad: 1.57 };
    let mut w = World::new(circle(200), &[start], CostConfig::default());
    w.obstacles.push(rect);
    let mut entered = 0;
    for _ in 0..900 {
        w.tick(|_, _| Objective::Track);
        let (sd, _) = cost::signed_distance(&rect, w.uavs[0].state.position);
        if sd < 0.0 {
            entered += 1;
        }
    }
    println!("reflex activations: {}, seconds inside the obstacle: {entered}", w.uavs[0].reflexes);
    assert!(w.uavs[0].reflexes >= 1, "the reflex never fired");
    assert_eq!(entered, 0, "the UAV flew into the obstacle");
    w.assert_within_limits();
}

#[test]
fn nearest_target_mode_reaches_a_distant_front() {
    let footprint = FootprintSpec::DISSERTATION.footprint().unwrap();
    // 3 km outside the ring, flying tangentially.
    let start =
        State { position: CENTRE + Vec2::new(RADIUS + 3000.0, 0.0), speed_m_s: 14.0, heading_rad: 1.57 };
    let distance = 3000.0;
    let mut w = World::new(circle(200), &[start], CostConfig::default());
    let fp = footprint;
    let mut reached = None;
    for t in 0..600 {
        w.tick(|s, targets| {
            if any_in_view(&fp, s, targets) {
                Objective::Track
            } else {
                let nearest = targets
                    .iter()
                    .map(|t| t.position)
                    .min_by(|a, b| a.distance(s.position).total_cmp(&b.distance(s.position)))
                    .unwrap();
                Objective::Nearest(nearest)
            }
        });
        if reached.is_none() && any_in_view(&fp, &w.uavs[0].state, &w.targets) {
            reached = Some(t + 1);
        }
    }
    let budget = distance / 26.0 + 60.0;
    println!("front reached after {reached:?} s (budget {budget:.0} s)");
    assert!(reached.is_some_and(|t| (t as f32) <= budget), "reached {reached:?}, budget {budget}");
    w.assert_within_limits();
}
