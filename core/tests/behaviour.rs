//! Closed-loop behaviour of the planner (dissertation chapter 3): the UAV model, the cost and
//! the planner flying against a static or scripted fire, with observation bookkeeping as the
//! tracker will do it (a target seen in the footprint has its staleness reset).

use firetrack_core::Vec2;
use firetrack_core::camera::{Footprint, FootprintSpec};
use firetrack_core::config::MAX_HORIZON;
use firetrack_core::config::{CostConfig, Form, PlannerConfig};
use firetrack_core::cost::{Objective, Obstacle, Scene, Target, Teammate, Terms};
use firetrack_core::plan::{Plan, Planner};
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
                .map(|s| Uav { state: *s, planner: Planner::new(PlannerConfig::default()), plan: None })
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
                obstacles: &self.obstacles,
                objective: objective(&u.state, &self.targets),
            };
            let terms = Terms::prepare(&self.cost, &scene).unwrap();
            let (plan, _) = u.planner.plan(&self.model, &u.state, &terms).unwrap();
            let control = plan.first();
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
