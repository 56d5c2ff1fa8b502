//! Solution quality of the constant-work planner against reference optimisers run to
//! convergence on the same cost: the best of `argmin`'s L-BFGS (Moré–Thuente line search) over
//! the smooth box transform `z = tanh(w)` from 12 starts (straight, hard left/right, nine
//! random), 300 iterations each, and the planner's own method with 200 iterations of 8 trial
//! steps. (L-BFGS alone is the weaker reference here: optimal plans often bank at the limit,
//! where `tanh` flattens.) 100 seeded random planning problems: one or two irregular fire rings,
//! a UAV within 2 km of them at a random speed and heading, a teammate's plan nearby.
//!
//! `K=… L=… cargo test --release -p firetrack-tests --test planner_quality -- --nocapture`
//! explores other iteration budgets. Reported: the optimality gap `(J_planner − J_ref) / |J_ref|`, median and worst, and the share
//! of the available improvement (from the best start) that the planner left.

use argmin::core::{CostFunction, Error as ArgminError, Executor, Gradient};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;
use firetrack_core::config::{CostConfig, MAX_HORIZON, PlannerConfig};
use firetrack_core::cost::{Objective, Scene, Target, Teammate, Terms};
use firetrack_core::plan::{Evaluator, N, Planner};
use firetrack_core::uav::{Limits, Model, State};

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

struct Case {
    state: State,
    targets: Vec<Target>,
    teammates: Vec<Teammate>,
}

fn sample(seed: u64) -> Case {
    let mut rng = Rng(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) | 1);
    let mut targets = Vec::new();
    let rings = 1 + (seed % 2) as u16;
    for ring in 0..rings {
        let centre = Vec2::new(rng.range(2000.0, 4000.0), rng.range(2000.0, 4000.0));
        let radius = rng.range(300.0, 1200.0);
        let n = (radius * std::f32::consts::TAU / 30.0) as usize;
        let (k1, k2) = (rng.range(0.0, 0.2), rng.range(0.0, 6.3));
        for i in 0..n {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            let r = radius * (1.0 + k1 * (3.0 * a + k2).sin());
            targets.push(Target {
                position: centre + Vec2::new(r * a.cos(), r * a.sin()),
                ring,
                zone: ring,
                unobserved_s: rng.range(0.0, 900.0),
            });
        }
    }
    let anchor = targets[(rng.unit() * targets.len() as f32) as usize % targets.len()].position;
    let state = State {
        position: anchor + Vec2::new(rng.range(-2000.0, 2000.0), rng.range(-2000.0, 2000.0)),
        speed_m_s: rng.range(12.0, 25.0),
        heading_rad: rng.range(-3.1, 3.1),
    };
    let mut plan = [Vec2::ZERO; MAX_HORIZON];
    let offset = Vec2::new(rng.range(-400.0, 400.0), rng.range(-400.0, 400.0));
    for (j, p) in plan.iter_mut().enumerate() {
        *p = state.position + offset + Vec2::new(15.0 * j as f32, 0.0);
    }
    Case { state, targets, teammates: vec![Teammate { plan, len: 10 }] }
}

/// The cost in the reference's unconstrained variables `w`, `z = tanh(w)`.
struct Reference<'a> {
    ev: &'a Evaluator<'a>,
}

impl Reference<'_> {
    fn z(&self, w: &[f64]) -> [f32; N] {
        let mut z = [0.0f32; N];
        for (zk, wk) in z.iter_mut().zip(w) {
            *zk = wk.tanh() as f32;
        }
        z
    }
}

impl CostFunction for Reference<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, w: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(f64::from(self.ev.cost(&self.z(w))))
    }
}

impl Gradient for Reference<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, w: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        let mut g = [0.0f32; N];
        self.ev.cost_grad(&self.z(w), &mut g);
        Ok(w.iter().zip(&g).map(|(wk, gk)| f64::from(*gk) * (1.0 - wk.tanh().powi(2))).collect())
    }
}

fn reference_optimum(ev: &Evaluator<'_>, seed: u64) -> f64 {
    let h = ev.horizon();
    let mut rng = Rng(seed ^ 0xdead_beef);
    let mut starts: Vec<Vec<f64>> = [0.0, 0.95, -0.95]
        .iter()
        .map(|bank: &f64| (0..2 * h).map(|k| if k % 2 == 1 { bank.atanh() } else { 0.0 }).collect())
        .collect();
    for _ in 0..9 {
        starts.push((0..2 * h).map(|_| f64::from(rng.range(-1.5, 1.5))).collect());
    }
    let mut best = f64::INFINITY;
    for w0 in starts {
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), 8);
        let run = Executor::new(Reference { ev }, solver).configure(|s| s.param(w0).max_iters(300)).run();
        match run {
            Ok(res) => best = best.min(res.state.best_cost),
            Err(e) => eprintln!("reference run failed: {e}"),
        }
    }
    best
}

#[test]
fn constant_work_planner_is_within_target_of_the_converged_reference() {
    let model = Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
    let footprint = FootprintSpec::DISSERTATION.footprint().unwrap();
    let cost = CostConfig::default();
    let cfg = PlannerConfig {
        iterations: std::env::var("K")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(PlannerConfig::default().iterations),
        line_search_evaluations: std::env::var("L")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(PlannerConfig::default().line_search_evaluations),
        ..PlannerConfig::default()
    };
    let mut gaps = Vec::new();
    let mut left = Vec::new();
    for seed in 1..=100u64 {
        let case = sample(seed);
        let view = footprint.at(&case.state);
        let scene = Scene {
            view: &view,
            position: case.state.position,
            reach_m: model.limits().speed_max_m_s * cfg.horizon_steps as f32,
            targets: &case.targets,
            zone_weight: &[1.5, 0.5],
            teammates: &case.teammates,
            obstacles: &[],
            objective: Objective::Track,
        };
        let terms = Terms::prepare(&cost, &scene).unwrap();
        let (_, status) = Planner::new(cfg).plan(&model, &case.state, &terms).unwrap();
        let ev = Evaluator::new(&model, &case.state, &terms, cfg.horizon_steps as usize);
        let long = PlannerConfig { iterations: 200, line_search_evaluations: 8, ..cfg };
        let (_, converged) = Planner::new(long).plan(&model, &case.state, &terms).unwrap();
        let reference =
            reference_optimum(&ev, seed).min(f64::from(converged.cost)).min(f64::from(status.cost));
        let straight = f64::from(ev.cost(&[0.0; N]));
        let ours = f64::from(status.cost);
        gaps.push((ours - reference) / reference.abs().max(1.0));
        left.push(if straight > reference { (ours - reference) / (straight - reference) } else { 0.0 });
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let gap_mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let beaten = gaps.iter().filter(|g| **g > 1e-6).count();
    let (gap_median, gap_worst) = median(&mut gaps);
    let (left_median, left_worst) = median(&mut left);
    println!(
        "optimality gap over 100 problems (K = {}, L = {}): median {:.3} %, mean {:.3} %, worst {:.3} %; a reference did better on {beaten} of 100",
        cfg.iterations,
        cfg.line_search_evaluations,
        100.0 * gap_median,
        100.0 * gap_mean,
        100.0 * gap_worst
    );
    println!(
        "share of the improvement over straight flight left on the table: median {:.1} %, worst {:.1} %",
        100.0 * left_median,
        100.0 * left_worst
    );
    assert!(gap_median <= 0.01, "median optimality gap {:.3} % > 1 %", 100.0 * gap_median);
}
