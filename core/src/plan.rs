//! The receding-horizon planner: the UAV's own controls over `H` steps, boxed by the limits,
//! chosen to minimise `ℓ(p₁) + α·Σ_{j≥2} ℓ(p_j)` (eq 27–29) for the stage cost of [`cost`].
//!
//! The method is a projected spectral gradient (Barzilai–Borwein step lengths) in normalised
//! controls `z ∈ [−1, 1]^{2H}`, with the exact gradient by reverse-mode differentiation
//! through the UAV model (eq 16–20), a bounded line search, and a warm start from the previous
//! plan shifted by one step next to three fixed seeds (hard left, straight, hard right).
//! The projection also keeps every planned speed inside `[V_min, V_max]` by limiting the
//! acceleration, so the model's speed clamp never flattens the cost.
//!
//! The obstacle and collision terms are charged per step ([`Terms::obstacle_step`],
//! [`Terms::collision_step`]).
//!
//! In [`Work::Constant`] the solver runs exactly `K` iterations of exactly `L` trial steps,
//! whatever the data: the step's work depends only on the buffer sizes.
//!
//! [`cost`]: crate::cost

use crate::config::{MAX_HORIZON, MAX_LINE_SEARCH, PlannerConfig, Work};
use crate::cost::Terms;
use crate::geometry::Vec2;
use crate::math;
use crate::uav::{Control, GRAVITY_M_S2, Model, State};

/// Length of a normalised control vector: acceleration and bank for each horizon step.
pub const N: usize = 2 * MAX_HORIZON;

/// Step length bounds of the spectral gradient, in normalised-control units per cost unit.
const STEP_MIN: f32 = 1.0e-9;
const STEP_MAX: f32 = 1.0e2;
const STEP_FIRST: f32 = 1.0e-3;
/// Trial steps shrink by this factor.
const SHRINK: f32 = 0.25;

/// Why the planner stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// Early-exit mode: the last iteration improved the cost by less than the tolerance.
    Converged,
    /// The iteration budget is spent (always so in constant-work mode).
    IterationLimit,
}

/// What one planning step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// Why it stopped.
    pub exit: Exit,
    /// Iterations run.
    pub iterations: u32,
    /// Cost-only evaluations (seeds and line search).
    pub cost_evaluations: u32,
    /// Cost-and-gradient evaluations.
    pub gradient_evaluations: u32,
    /// Cost of the returned plan.
    pub cost: f32,
}

/// A planned control sequence and the positions it leads to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Controls for steps 0..len (the first is flown now).
    pub controls: [Control; MAX_HORIZON],
    /// Positions after each control, stages 1..=len.
    pub positions: [Vec2; MAX_HORIZON],
    /// Horizon, steps.
    pub len: u8,
}

impl Plan {
    /// The control to fly now.
    pub fn first(&self) -> Control {
        self.controls.first().copied().unwrap_or_default()
    }

    /// Planned positions, stages 1..=len: none when `len` exceeds [`MAX_HORIZON`], which
    /// the planner never makes.
    pub fn positions(&self) -> &[Vec2] {
        self.positions.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

/// Why the planner refused to plan. Its warm start is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The UAV state is non-finite or outside the speed limits.
    BadState,
    /// Every evaluated cost was NaN or infinite.
    NonFiniteCost,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::BadState => "planner: UAV state is non-finite or outside the speed limits",
            Self::NonFiniteCost => "planner: the cost is not finite anywhere it was evaluated",
        })
    }
}

impl core::error::Error for Error {}

/// The planner: its configuration and the warm start carried between ticks.
///
/// # Memory
/// `size_of::<Planner>()` ≈ 300 B: the previous plan's `2·MAX_HORIZON` normalised controls.
#[derive(Clone, Debug)]
pub struct Planner {
    cfg: PlannerConfig,
    warm: [f32; N],
}

impl Planner {
    /// A planner with a straight, constant-speed warm start.
    pub fn new(cfg: PlannerConfig) -> Self {
        Self { cfg, warm: [0.0; N] }
    }

    /// Forgets the warm start.
    pub fn reset(&mut self) {
        self.warm = [0.0; N];
    }

    /// Plans from `state` against `terms`.
    ///
    /// # Errors
    /// [`Error::BadState`] for an invalid state, [`Error::NonFiniteCost`] if no evaluated
    /// cost was finite; the warm start is then unchanged.
    ///
    /// # Panics
    /// Never.
    pub fn plan(&mut self, model: &Model, state: &State, terms: &Terms) -> Result<(Plan, Status), Error> {
        let lim = model.limits();
        let finite =
            state.position.is_finite() && state.speed_m_s.is_finite() && state.heading_rad.is_finite();
        if !finite || state.speed_m_s < lim.speed_min_m_s || state.speed_m_s > lim.speed_max_m_s {
            return Err(Error::BadState);
        }
        let h = (self.cfg.horizon_steps as usize).clamp(1, MAX_HORIZON);
        let problem = Evaluator { model, state, terms, h, alpha: terms.alpha() };
        let mut status = Status {
            exit: Exit::IterationLimit,
            iterations: 0,
            cost_evaluations: 0,
            gradient_evaluations: 0,
            cost: 0.0,
        };

        // Start from the best of the shifted warm start and three fixed seeds.
        let mut z = [0.0f32; N];
        let mut best = f32::INFINITY;
        let mut shifted = [0.0f32; N];
        // Shift by one step; the last step repeats the previous plan's last one.
        for (k, v) in shifted.iter_mut().enumerate().take(2 * h) {
            let from = (k + 2).min(2 * h - 2 + k % 2);
            *v = self.warm.get(from).copied().unwrap_or(0.0);
        }
        for seed in [None, Some(1.0f32), Some(0.0), Some(-1.0)] {
            let mut cand = match seed {
                None => shifted,
                Some(bank) => {
                    let mut c = [0.0f32; N];
                    for pair in c.chunks_exact_mut(2).take(h) {
                        if let [a, b] = pair {
                            *a = 0.0;
                            *b = bank;
                        }
                    }
                    c
                }
            };
            problem.project(&mut cand);
            let c = problem.cost(&cand);
            status.cost_evaluations += 1;
            if c < best {
                best = c;
                z = cand;
            }
        }
        if !best.is_finite() {
            return Err(Error::NonFiniteCost);
        }

        let mut g = [0.0f32; N];
        let mut z_prev = z;
        let mut g_prev = [0.0f32; N];
        let mut step = STEP_FIRST;
        let trials = (self.cfg.line_search_evaluations as usize).clamp(1, MAX_LINE_SEARCH);
        for it in 0..self.cfg.iterations {
            let cost_here = problem.cost_grad(&z, &mut g);
            status.gradient_evaluations += 1;
            status.iterations = it + 1;
            if it > 0 {
                // Barzilai–Borwein: s·s / s·y, kept inside [STEP_MIN, STEP_MAX].
                let (mut ss, mut sy) = (0.0f32, 0.0f32);
                for k in 0..2 * h {
                    let s = z.get(k).copied().unwrap_or(0.0) - z_prev.get(k).copied().unwrap_or(0.0);
                    let y = g.get(k).copied().unwrap_or(0.0) - g_prev.get(k).copied().unwrap_or(0.0);
                    ss += s * s;
                    sy += s * y;
                }
                step =
                    if sy > 0.0 { (ss / sy).clamp(STEP_MIN, STEP_MAX) } else { (step * 4.0).min(STEP_MAX) };
            }
            z_prev = z;
            g_prev = g;

            // Bounded line search: exactly `trials` evaluations in constant-work mode.
            let (mut best_trial, mut best_z) = (cost_here, z);
            let mut t = step;
            let mut accepted_at = None;
            for k in 0..trials {
                let mut cand = z;
                for (c, gk) in cand.iter_mut().zip(&g).take(2 * h) {
                    *c -= t * gk;
                }
                problem.project(&mut cand);
                let c = problem.cost(&cand);
                status.cost_evaluations += 1;
                if c < best_trial {
                    best_trial = c;
                    best_z = cand;
                    accepted_at.get_or_insert(k);
                    if self.cfg.work == Work::EarlyExit {
                        break;
                    }
                }
                t *= SHRINK;
            }
            match accepted_at {
                Some(k) => step *= powi(SHRINK, k),
                None => step = (step * powi(SHRINK, trials)).max(STEP_MIN),
            }
            let improvement = cost_here - best_trial;
            z = best_z;
            best = best_trial;
            if self.cfg.work == Work::EarlyExit
                && improvement <= self.cfg.tolerance * cost_here.abs().max(1.0)
            {
                status.exit = Exit::Converged;
                break;
            }
        }

        status.cost = best;
        let plan = problem.plan(&z);
        self.warm = z;
        Ok((plan, status))
    }
}

fn powi(x: f32, n: usize) -> f32 {
    (0..n).fold(1.0, |acc, _| acc * x)
}

/// One tick's optimisation problem in normalised controls `z ∈ [−1, 1]^{2H}` (pairs of
/// acceleration and bank, each mapped linearly onto its limits): the cost, its exact gradient,
/// and the projection. Public so that reference optimisers and tests evaluate the same cost.
pub struct Evaluator<'a> {
    model: &'a Model,
    state: &'a State,
    terms: &'a Terms,
    h: usize,
    alpha: f32,
}

impl<'a> Evaluator<'a> {
    /// The problem of planning `horizon` steps from `state` against `terms`.
    pub fn new(model: &'a Model, state: &'a State, terms: &'a Terms, horizon: usize) -> Self {
        Self { model, state, terms, h: horizon.clamp(1, MAX_HORIZON), alpha: terms.alpha() }
    }

    /// Horizon, steps (`z` holds `2·horizon` values).
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// The control of step `j` for normalised controls `z`.
    pub fn control(&self, z: &[f32; N], j: usize) -> Control {
        let lim = self.model.limits();
        let (za, zb) = (z.get(2 * j).copied().unwrap_or(0.0), z.get(2 * j + 1).copied().unwrap_or(0.0));
        let mid = 0.5 * (lim.accel_max_m_s2 + lim.accel_min_m_s2);
        let half = 0.5 * (lim.accel_max_m_s2 - lim.accel_min_m_s2);
        Control { accel_m_s2: mid + half * za, bank_rad: lim.bank_max_rad * zb }
    }

    /// Box projection, then the acceleration limited so every planned speed stays in range.
    pub fn project(&self, z: &mut [f32; N]) {
        let lim = self.model.limits();
        let dt = self.model.dt_s();
        let mid = 0.5 * (lim.accel_max_m_s2 + lim.accel_min_m_s2);
        let half = 0.5 * (lim.accel_max_m_s2 - lim.accel_min_m_s2);
        let mut v = self.state.speed_m_s;
        for pair in z.chunks_exact_mut(2).take(self.h) {
            if let [za, zb] = pair {
                *zb = zb.clamp(-1.0, 1.0);
                let a_lo = ((lim.speed_min_m_s - v) / dt).max(lim.accel_min_m_s2);
                let a_hi = ((lim.speed_max_m_s - v) / dt).min(lim.accel_max_m_s2);
                let a = (mid + half * za.clamp(-1.0, 1.0)).clamp(a_lo, a_hi.max(a_lo));
                *za = if half > 0.0 { (a - mid) / half } else { 0.0 };
                v = (v + a * dt).clamp(lim.speed_min_m_s, lim.speed_max_m_s);
            }
        }
    }

    fn stage_weight(&self, j: usize) -> f32 {
        if j == 1 { 1.0 } else { self.alpha }
    }

    /// The horizon cost (`+∞` if not finite).
    pub fn cost(&self, z: &[f32; N]) -> f32 {
        let mut s = *self.state;
        let mut total = 0.0f32;
        let obstacles = self.terms.has_obstacles();
        let teammates = self.terms.has_teammates();
        let per_speed = 1.0 / self.model.limits().speed_max_m_s;
        for j in 0..self.h {
            let from = s;
            s = self.model.propagate(&s, self.control(z, j));
            let mut c = self.terms.stage_cost(s.position, j + 1);
            if obstacles {
                c += self.terms.obstacle_step(from.position, s.position, from.speed_m_s * per_speed).0;
            }
            if teammates {
                c += self.terms.collision_step(from.position, s.position, j + 1).0;
            }
            total += self.stage_weight(j + 1) * c;
        }
        if total.is_finite() { total } else { f32::INFINITY }
    }

    /// Cost and its exact gradient with respect to `z` (reverse mode through eq 16–20),
    /// exact wherever no planned speed sits on a limit.
    pub fn cost_grad(&self, z: &[f32; N], grad: &mut [f32; N]) -> f32 {
        let lim = self.model.limits();
        let dt = self.model.dt_s();
        let half_a = 0.5 * (lim.accel_max_m_s2 - lim.accel_min_m_s2);
        let mut states = [*self.state; MAX_HORIZON + 1];
        let mut dl = [Vec2::ZERO; MAX_HORIZON + 1];
        // Gradient of the cost with respect to the speed of state j (its step's length).
        let mut dv = [0.0f32; MAX_HORIZON + 1];
        let mut total = 0.0f32;
        let obstacles = self.terms.has_obstacles();
        let teammates = self.terms.has_teammates();
        let per_speed = 1.0 / lim.speed_max_m_s;
        for j in 0..self.h {
            let prev = states.get(j).copied().unwrap_or(*self.state);
            let next = self.model.propagate(&prev, self.control(z, j));
            let (mut c, mut g) = self.terms.stage(next.position, j + 1);
            let w = self.stage_weight(j + 1);
            if obstacles {
                let (co, g_from, g_to, g_share) =
                    self.terms.obstacle_step(prev.position, next.position, prev.speed_m_s * per_speed);
                c += co;
                g = g + g_to;
                if let (Some(d), Some(v)) = (dl.get_mut(j), dv.get_mut(j)) {
                    *d = *d + g_from * w;
                    *v = g_share * per_speed * w;
                }
            }
            if teammates {
                let (cc, g_from, g_to) = self.terms.collision_step(prev.position, next.position, j + 1);
                c += cc;
                g = g + g_to;
                if let Some(d) = dl.get_mut(j) {
                    *d = *d + g_from * w;
                }
            }
            total += w * c;
            if let (Some(slot), Some(d)) = (states.get_mut(j + 1), dl.get_mut(j + 1)) {
                *slot = next;
                *d = g * w;
            }
        }
        // Adjoint of the state after step j: (λx, λy, λv, λθ).
        let (mut lx, mut ly, mut lv, mut lt) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        *grad = [0.0; N];
        for j in (0..self.h).rev() {
            let d = dl.get(j + 1).copied().unwrap_or_default();
            lx += d.x;
            ly += d.y;
            let s = states.get(j).copied().unwrap_or(*self.state);
            let u = self.control(z, j);
            let (sin, cos) = math::sin_cos(s.heading_rad);
            let tan = math::tan(u.bank_rad);
            let v = s.speed_m_s;
            // Step j maps state j to state j+1; the projection keeps v + a·dt inside the limits.
            let da = lv * dt;
            let dphi = lt * GRAVITY_M_S2 * dt * (1.0 + tan * tan) / v;
            if let Some(ga) = grad.get_mut(2 * j) {
                *ga = da * half_a;
            }
            if let Some(gb) = grad.get_mut(2 * j + 1) {
                *gb = dphi * lim.bank_max_rad;
            }
            let lv_prev = lx * dt * cos + ly * dt * sin + lv - lt * GRAVITY_M_S2 * dt * tan / (v * v);
            let lt_prev = -lx * v * dt * sin + ly * v * dt * cos + lt;
            lv = lv_prev + dv.get(j).copied().unwrap_or(0.0);
            lt = lt_prev;
        }
        total
    }

    /// The plan `z` flies.
    pub fn plan(&self, z: &[f32; N]) -> Plan {
        let mut plan = Plan {
            controls: [Control::default(); MAX_HORIZON],
            positions: [Vec2::ZERO; MAX_HORIZON],
            len: self.h as u8,
        };
        let mut s = *self.state;
        for j in 0..self.h {
            let u = self.model.limits().clamp(self.control(z, j));
            s = self.model.propagate(&s, u);
            if let (Some(c), Some(p)) = (plan.controls.get_mut(j), plan.positions.get_mut(j)) {
                *c = u;
                *p = s.position;
            }
        }
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::FootprintSpec;
    use crate::config::{CostConfig, Form};
    use crate::cost::{MAX_OBSTACLE_VERTICES, Objective, Obstacle, Scene, Target, Teammate};
    use crate::uav::Limits;

    /// xorshift, seeded: reproducible random problems.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }
    }

    fn ring(centre: Vec2, radius: f32, n: usize, ring: u16, rng: &mut Rng) -> Vec<Target> {
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * core::f32::consts::TAU;
                let r = radius * rng.range(0.9, 1.1);
                Target {
                    position: centre + Vec2::new(r * a.cos(), r * a.sin()),
                    ring,
                    zone: ring,
                    unobserved_s: rng.range(0.0, 600.0),
                }
            })
            .collect()
    }

    struct Case {
        model: Model,
        state: State,
        targets: Vec<Target>,
        teammates: Vec<Teammate>,
        obstacles: Vec<Obstacle>,
    }

    fn random_case(seed: u64) -> Case {
        let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        let model = Model::new(Limits::CHAPTER_3, 1.0).unwrap();
        let centre = Vec2::new(rng.range(2000.0, 4000.0), rng.range(2000.0, 4000.0));
        let mut targets = ring(centre, rng.range(300.0, 1200.0), 120, 0, &mut rng);
        targets.extend(ring(centre + Vec2::new(1500.0, 0.0), 300.0, 40, 1, &mut rng));
        let state = State {
            position: centre + Vec2::new(rng.range(-1500.0, 1500.0), rng.range(-1500.0, 1500.0)),
            speed_m_s: rng.range(13.0, 24.0),
            heading_rad: rng.range(-3.1, 3.1),
        };
        let mut plan = [Vec2::ZERO; MAX_HORIZON];
        for (j, p) in plan.iter_mut().enumerate() {
            *p = state.position + Vec2::new(150.0 - 5.0 * j as f32, rng.range(-100.0, 100.0));
        }
        let teammates = vec![Teammate { plan, len: 10 }];
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        // Near enough for its clearance to matter (and the step-length charge with it: seed 9
        // fails without its speed gradient), too far to be entered: the cost stays smooth.
        let bearing = rng.range(-3.1, 3.1);
        let o = state.position + Vec2::new(300.0 * bearing.cos(), 300.0 * bearing.sin());
        for (k, v) in vertices.iter_mut().take(4).enumerate() {
            let a = k as f32 * core::f32::consts::FRAC_PI_2;
            *v = o + Vec2::new(60.0 * a.cos(), 60.0 * a.sin());
        }
        let obstacles = vec![Obstacle { vertices, len: 4 }];
        Case { model, state, targets, teammates, obstacles }
    }

    fn terms(case: &Case, cfg: &CostConfig) -> Terms {
        let view = FootprintSpec::DISSERTATION.footprint().unwrap().at(&case.state);
        let scene = Scene {
            view: &view,
            position: case.state.position,
            reach_m: 300.0,
            targets: &case.targets,
            zone_weight: &[1.5, 0.5],
            teammates: &case.teammates,
            obstacles: &case.obstacles,
            objective: Objective::Track,
        };
        Terms::prepare(cfg, &scene).unwrap()
    }

    #[test]
    fn gradient_matches_central_differences() {
        let mut worst = 0.0f64;
        for seed in 1..=40u64 {
            let case = random_case(seed);
            // The cases place teammates around d_s; with the separation margin one (seed 2)
            // sits within ε of the collision penalty's C¹ kink, where five-point differences
            // lose their O(ε⁴) accuracy (1.007e-3). The gradient's form does not change.
            let mut cfg = CostConfig { separation_margin_m: 0.0, ..CostConfig::default() };
            // Every third problem without the give-way shift (the others have a second,
            // constant copy of each teammate's plan).
            if seed % 3 == 0 {
                cfg.give_way_offset_m = 0.0;
            }
            if seed % 4 == 0 {
                cfg.fire_line = Form::Literal;
                cfg.staleness = Form::Literal;
                cfg.obstacle = Form::Literal;
            }
            let t = terms(&case, &cfg);
            let h = 10;
            let mut rng = Rng(seed);
            // Small accelerations keep every speed inside the limits (no clamp kinks).
            let z: Vec<f32> = (0..2 * h)
                .map(|k| if k % 2 == 0 { rng.range(-0.1, 0.1) } else { rng.range(-0.9, 0.9) })
                .collect();
            let ev = Evaluator::new(&case.model, &case.state, &t, h);
            let mut zz = [0.0f32; N];
            zz[..2 * h].copy_from_slice(&z);
            let mut g = [0.0f32; N];
            ev.cost_grad(&zz, &mut g);
            // Five-point central differences: O(ε⁴) truncation, so ε can be large enough for
            // the f32 cost's rounding noise to stay small.
            let eps = 2e-2f32;
            let (mut num, mut den) = (0.0f64, 0.0f64);
            let at = |k: usize, d: f32| {
                let mut zd = zz;
                zd[k] += d;
                f64::from(ev.cost(&zd))
            };
            for (k, gk) in g.iter().enumerate().take(2 * h) {
                let fd = (8.0 * (at(k, eps) - at(k, -eps)) - (at(k, 2.0 * eps) - at(k, -2.0 * eps)))
                    / (12.0 * f64::from(eps));
                num += (f64::from(*gk) - fd).powi(2);
                den += fd * fd;
            }
            let rel = (num / den.max(1e-12)).sqrt();
            worst = worst.max(rel);
            assert!(rel <= 1e-3, "seed {seed}: relative gradient error {rel:e}");
        }
        println!("worst relative gradient error over 40 problems: {worst:e}");
    }

    #[test]
    fn constant_work_counts_do_not_depend_on_the_data() {
        let mut counts = None;
        for seed in 1..=10u64 {
            let case = random_case(seed);
            let t = terms(&case, &CostConfig::default());
            let cfg = PlannerConfig::default();
            let mut planner = Planner::new(cfg);
            let (plan, status) = planner.plan(&case.model, &case.state, &t).unwrap();
            assert_eq!(status.exit, Exit::IterationLimit);
            assert_eq!(status.iterations, cfg.iterations);
            assert_eq!(status.gradient_evaluations, cfg.iterations);
            assert_eq!(status.cost_evaluations, 4 + cfg.iterations * cfg.line_search_evaluations);
            let c = (status.cost_evaluations, status.gradient_evaluations);
            assert_eq!(*counts.get_or_insert(c), c);
            assert!(plan.controls.iter().take(10).all(|u| Limits::CHAPTER_3.admits(*u)));
            assert!(status.cost.is_finite());
        }
    }

    #[test]
    fn planning_lowers_the_cost_below_every_seed() {
        for seed in 1..=10u64 {
            let case = random_case(seed);
            let t = terms(&case, &CostConfig::default());
            let straight = Evaluator::new(&case.model, &case.state, &t, 10).cost(&[0.0; N]);
            let (_, status) =
                Planner::new(PlannerConfig::default()).plan(&case.model, &case.state, &t).unwrap();
            assert!(status.cost <= straight, "seed {seed}: {} > straight {straight}", status.cost);
        }
    }

    #[test]
    fn early_exit_stops_on_convergence_within_the_budget() {
        let case = random_case(5);
        let t = terms(&case, &CostConfig::default());
        let cfg = PlannerConfig {
            iterations: 200,
            line_search_evaluations: 8,
            work: Work::EarlyExit,
            ..Default::default()
        };
        let (_, early) = Planner::new(cfg).plan(&case.model, &case.state, &t).unwrap();
        assert_eq!(early.exit, Exit::Converged);
        assert!(early.iterations < 200);
        let constant = PlannerConfig { work: Work::Constant, ..cfg };
        let (_, full) = Planner::new(constant).plan(&case.model, &case.state, &t).unwrap();
        assert_eq!(full.iterations, 200);
        // Stopping early costs little: within 1 % of running the whole budget.
        assert!(early.cost <= full.cost + 0.01 * full.cost.abs(), "{} vs {}", early.cost, full.cost);
    }

    #[test]
    fn bad_state_is_refused_and_warm_start_kept() {
        let case = random_case(3);
        let t = terms(&case, &CostConfig::default());
        let mut planner = Planner::new(PlannerConfig::default());
        planner.plan(&case.model, &case.state, &t).unwrap();
        let warm = planner.warm;
        let bad = State { speed_m_s: f32::NAN, ..case.state };
        assert_eq!(planner.plan(&case.model, &bad, &t), Err(Error::BadState));
        let slow = State { speed_m_s: 5.0, ..case.state };
        assert_eq!(planner.plan(&case.model, &slow, &t), Err(Error::BadState));
        assert_eq!(planner.warm, warm);
    }

    /// Like a graze seen on `three-zones` (3 UAVs, 6015 s): 21 m/s at the 15° bank limit, an
    /// obstacle 70 m ahead that needs a 25 m sidestep to pass. Charged per stage (per second),
    /// the plan cut 6.5 m into its corner at stage 4; charged per metre flown, it brakes into
    /// a tighter turn and stays out.
    #[test]
    fn near_an_obstacle_ahead_the_plan_brakes_and_stays_out() {
        const OB_X: f32 = 70.0;
        const OB_Y: f32 = 25.0;
        let model = Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap();
        let state = State { position: Vec2::ZERO, speed_m_s: 21.0, heading_rad: 0.0 };
        let mut rng = Rng(7);
        let targets = ring(Vec2::new(1500.0, 0.0), 300.0, 60, 0, &mut rng);
        let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
        vertices[..4].copy_from_slice(&[
            Vec2::new(OB_X, -OB_Y),
            Vec2::new(OB_X + 100.0, -OB_Y),
            Vec2::new(OB_X + 100.0, 80.0),
            Vec2::new(OB_X, 80.0),
        ]);
        let case =
            Case { model, state, targets, teammates: vec![], obstacles: vec![Obstacle { vertices, len: 4 }] };
        let t = terms(&case, &CostConfig::default());
        let (plan, _) = Planner::new(PlannerConfig::default()).plan(&case.model, &case.state, &t).unwrap();
        let first = plan.first();
        assert!(first.accel_m_s2 < 0.0, "accelerates toward the obstacle: {first:?}");
        for (j, p) in plan.positions().iter().enumerate() {
            let (sd, _) = crate::cost::signed_distance(&case.obstacles[0], *p);
            assert!(sd > 0.0, "stage {} inside the obstacle: {p:?} ({sd} m)", j + 1);
        }
    }
}
