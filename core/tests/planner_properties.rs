//! Property tests of the planner: for any finite scene — targets anywhere, stale or
//! fresh, teammates close or far, obstacles around the UAV, either objective, intended or
//! literal cost forms — the plan's controls are within the UAV's limits and everything it
//! returns is finite. The runner is seeded, so a failure reproduces.

use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;
use firetrack_core::config::{CostConfig, Form, MAX_HORIZON, PlannerConfig};
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Objective, Obstacle, Scene, Target, Teammate, Terms};
use firetrack_core::plan::Planner;
use firetrack_core::uav::{Limits, Model, State};
use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, RngAlgorithm, TestRng, TestRunner};

#[derive(Clone, Debug)]
struct Case {
    state: State,
    centre: Vec2,
    radius: f32,
    /// Per target: angle jitter, radius jitter, time unobserved.
    targets: Vec<(f32, f32, f32)>,
    mates: Vec<(Vec2, f32)>,
    obstacles: Vec<(Vec2, f32)>,
    nearest: bool,
    literal: bool,
    chapter3: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (-2.0e4f32..2.0e4, -2.0e4f32..2.0e4, 11.0f32..26.0, -10.0f32..10.0),
        (-1.0e4f32..1.0e4, -1.0e4f32..1.0e4, 1.0f32..5000.0),
        proptest::collection::vec((-0.05f32..0.05, -50.0f32..50.0, 0.0f32..1.0e5), 3..200),
        proptest::collection::vec((-600.0f32..600.0, -600.0f32..600.0, -3.2f32..3.2), 0..3),
        proptest::collection::vec((-400.0f32..400.0, -400.0f32..400.0, 5.0f32..300.0), 0..3),
        (any::<bool>(), any::<bool>(), any::<bool>()),
    )
        .prop_map(
            |((x, y, v, h), (cx, cy, r), targets, mates, obstacles, (nearest, literal, chapter3))| Case {
                state: State { position: Vec2::new(x, y), speed_m_s: v, heading_rad: h },
                centre: Vec2::new(cx, cy),
                radius: r,
                targets,
                mates: mates.into_iter().map(|(dx, dy, a)| (Vec2::new(x + dx, y + dy), a)).collect(),
                obstacles: obstacles.into_iter().map(|(dx, dy, s)| (Vec2::new(x + dx, y + dy), s)).collect(),
                nearest,
                literal,
                chapter3,
            },
        )
}

fn check(c: &Case) -> Result<(), TestCaseError> {
    let limits = if c.chapter3 { Limits::CHAPTER_3 } else { Limits::CHAPTERS_4_5 };
    let model = Model::new(limits, 1.0).unwrap();
    let mut cfg = CostConfig::default();
    if c.literal {
        (cfg.fire_line, cfg.staleness, cfg.obstacle) = (Form::Literal, Form::Literal, Form::Literal);
    }
    let n = c.targets.len();
    let targets: Vec<Target> = c
        .targets
        .iter()
        .enumerate()
        .map(|(i, &(da, dr, u))| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU + da;
            let r = (c.radius + dr).max(0.0);
            Target {
                position: c.centre + Vec2::new(r * a.cos(), r * a.sin()),
                ring: 0,
                zone: 0,
                unobserved_s: u,
            }
        })
        .collect();
    let mates: Vec<Teammate> = c
        .mates
        .iter()
        .map(|&(p, a)| {
            let mut plan = [p; MAX_HORIZON];
            for (j, q) in plan.iter_mut().enumerate() {
                *q = p + Vec2::new(a.cos(), a.sin()) * (18.0 * j as f32);
            }
            Teammate { plan, len: MAX_HORIZON as u8 }
        })
        .collect();
    let obstacles: Vec<Obstacle> = c
        .obstacles
        .iter()
        .map(|&(p, s)| {
            let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
            vertices[..3].copy_from_slice(&[p, p + Vec2::new(s, 0.0), p + Vec2::new(0.3 * s, s)]);
            Obstacle { vertices, len: 3 }
        })
        .collect();
    let view = FootprintSpec::DISSERTATION.footprint().unwrap().at(&c.state);
    let objective = if c.nearest { Objective::Nearest(targets[0].position) } else { Objective::Track };
    let scene = Scene {
        view: &view,
        position: c.state.position,
        reach_m: 260.0,
        targets: &targets,
        zone_weight: &[1.5],
        teammates: &mates,
        obstacles: &obstacles,
        objective,
    };
    let terms = Terms::prepare(&cfg, &scene).unwrap();
    let mut planner = Planner::new(PlannerConfig::default());
    // Twice: the second plan starts from the first's warm start.
    for _ in 0..2 {
        let (plan, status) =
            planner.plan(&model, &c.state, &terms).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert!(status.cost.is_finite(), "cost {}", status.cost);
        for (u, p) in plan.controls.iter().zip(&plan.positions).take(usize::from(plan.len)) {
            prop_assert!(u.accel_m_s2.is_finite() && u.bank_rad.is_finite(), "{u:?}");
            prop_assert!(limits.admits(*u), "{u:?} outside {limits:?}");
            prop_assert!(p.is_finite(), "{p:?}");
        }
    }
    Ok(())
}

#[test]
fn plans_stay_within_limits_and_finite_for_any_finite_scene() {
    let config = RunnerConfig { cases: 256, failure_persistence: None, ..RunnerConfig::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[8; 32]));
    runner.run(&case(), |c| check(&c)).unwrap();
}

/// The plan of a UAV at the origin flying at 20 m/s along a straight fire line (y = 0), east
/// (`east`) or west, a teammate 400 m ahead flying the other way along it: with the collision
/// term's give-way shift `offset_m`.
fn head_on_plan(offset_m: f32, east: bool) -> firetrack_core::plan::Plan {
    let s = if east { 1.0 } else { -1.0 };
    let model = Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
    let state = State {
        position: Vec2::ZERO,
        speed_m_s: 20.0,
        heading_rad: if east { 0.0 } else { std::f32::consts::PI },
    };
    let targets: Vec<Target> = (0..=80)
        .map(|i| Target {
            position: Vec2::new(s * (-2000.0 + 50.0 * i as f32), 0.0),
            ring: 0,
            zone: 0,
            unobserved_s: 600.0,
        })
        .collect();
    let mut plan = [Vec2::ZERO; MAX_HORIZON];
    for (j, q) in plan.iter_mut().enumerate() {
        *q = Vec2::new(s * (400.0 - 20.0 * j as f32), 0.0);
    }
    let mates = [Teammate { plan, len: MAX_HORIZON as u8 }];
    let view = FootprintSpec::DISSERTATION.footprint().unwrap().at(&state);
    let scene = Scene {
        view: &view,
        position: state.position,
        reach_m: 260.0,
        targets: &targets,
        zone_weight: &[1.0],
        teammates: &mates,
        obstacles: &[],
        objective: Objective::Track,
    };
    let cfg = CostConfig { give_way_offset_m: offset_m, ..CostConfig::default() };
    let terms = Terms::prepare(&cfg, &scene).unwrap();
    Planner::new(PlannerConfig::default()).plan(&model, &state, &terms).unwrap().0
}

#[test]
fn head_on_both_uavs_turn_to_their_right() {
    let last = |p: &firetrack_core::plan::Plan| p.positions[usize::from(p.len) - 1];
    let offset = 100.0;
    // Without the shift, which way each turns is left to rounding (both left here: a
    // different rounding can send one left and one right, into each other's way).
    let (east, west) = (last(&head_on_plan(0.0, true)), last(&head_on_plan(0.0, false)));
    println!("last stage without the shift: eastbound {east:?}, westbound {west:?}");
    let (east, west) = (head_on_plan(offset, true), head_on_plan(offset, false));
    println!("with it: eastbound {:?}, westbound {:?}", last(&east), last(&west));
    assert!(east.first().bank_rad < 0.0 && west.first().bank_rad < 0.0);
    assert!(last(&east).y < -50.0 && last(&west).y > 50.0, "{:?} {:?}", last(&east), last(&west));
}
