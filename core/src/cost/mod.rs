//! The tracking cost of one planning stage (dissertation eq 26–44), its gradient with respect
//! to the UAV's position, and the per-plan preparation that keeps its work bounded.
//!
//! [`Terms::prepare`] runs once per tick over all targets, teammates and obstacles, and
//! reduces them to fixed-size tables; [`Terms::stage`] is then evaluated `H` times per cost
//! evaluation, with work that depends only on the table sizes (constant work: padded slots are
//! masked by a zero weight, never skipped).
//!
//! Terms, with what differs from the printed equations (docs/architecture.md, "Where the
//! printed equations are not taken literally"):
//!
//! - **Fire line** (eq 30–34, 37): per-edge excess `e_m = r_m + r_{m+1} − B_m` (zero exactly on
//!   segment `m`), combined over the nearest edges by a softmax-weighted mean
//!   `Σ π_m e_m`, `π ∝ exp(−e_m/τ)`: a smooth minimum that draws the UAV onto the line itself.
//!   The printed `2Σr − B_sum` has the same minimiser as `Σr` (B_sum does not depend on the
//!   UAV) and traps the UAV in the polygon's centre; it stays selectable ([`Form::Literal`]).
//! - **Unobserved targets** (eq 36, 39–40): a weighted mean distance, the weight of target `m`
//!   being its zone weight (eq 39) times a staleness factor `(1+ω)^(t_unobserved / unit)`
//!   relative to the stalest target's, floored at `1/cap` (relative, so that targets long
//!   unseen never tie at a cap and pull toward their common centre). The printed `(1+ω)^k`
//!   indexes the horizon step instead; selectable.
//!   Targets beyond the horizon's reach enter through the exact second-order expansion of their
//!   summed distance about the UAV's position, so their cost is `O(1)` per stage.
//! - **Stale targets in view** (eq 35's intent): each of the nearest targets earns
//!   `−R·s·ρ/√(r² + ρ²)`, `s = min(1, t_unobserved / t_stale)`, so what is worth flying over is
//!   fire nobody has seen lately, and a point just seen is worth nothing. The printed eq 35
//!   rewards `−c/r` for every target in view *now*, that is for points being seen: an agile
//!   airframe then circles over them (at a ±60° bank limit on `three-zones`, freshness fell to
//!   24 % against 72 % at ±15°), and only a wide turn radius made the UAVs sweep. The mean
//!   distance alone cannot make them sweep either: it pulls toward the weighted centre of the
//!   stale points, which on a ring lies inside it, so a UAV held on the line parks at the
//!   line's point nearest that centre. The literal form (`staleness = literal`) keeps
//!   `−c/√(r² + ε²)` for targets in view (ε keeps it finite at r = 0).
//! - **Collision** (eq 41–42): `μ·min(0, d − d_s − margin)²` *added* (the printed minus would
//!   reward collisions), against each teammate's broadcast plan at each stage and half-way
//!   through each step (both moving straight between stages), so no pass falls between two
//!   stages unseen; the margin
//!   (`cost.separation_margin_m`) keeps the *flown* separation above d_s.
//! - **Obstacles** (eq 43): `λ·max(0, d₀ − d_signed)²` from each remembered polygon's signed
//!   distance (negative inside): bounded below by 0 and growing into the polygon, plus a
//!   steeper `κ·max(0, d_k − d_signed)²` within the keep-out distance `d_k`, so that a stage
//!   inside costs far more than one in the clearance band (otherwise passing through fast can
//!   cost less than turning around slowly). The printed `−λ·Σ dist(vertex)` is unbounded
//!   below; selectable.
//! - **Nearest-target mode** (eq 44, Algorithm 2): `|p − b_near|` only, plus collision and
//!   obstacle terms, which stay on for safety.

use crate::camera::View;
use crate::config::{CostConfig, Form, MAX_HORIZON};
use crate::geometry::Vec2;
use crate::invariant;
use crate::math;

/// Fire-line edges evaluated exactly per stage: those nearest to the UAV.
pub const MAX_EDGES: usize = 16;
/// Targets evaluated exactly per stage (observed ones and unobserved ones within reach).
pub const MAX_NEAR: usize = 32;
/// Teammates whose plans the collision term reads.
pub const MAX_TEAMMATES: usize = 7;
/// Obstacle polygons the cost evaluates at once: the tracker's remembered obstacles and its
/// geofences together ([`crate::tracker::MAX_REMEMBERED`] + [`crate::tracker::MAX_GEOFENCES`]).
pub const MAX_OBSTACLES: usize = 8;
/// Vertices of one obstacle polygon.
pub const MAX_OBSTACLE_VERTICES: usize = 8;

/// A predicted fire point as the planner sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Predicted position, m.
    pub position: Vec2,
    /// Ring id: consecutive targets with the same ring id are neighbours on the fire line,
    /// and each ring closes (its last point joins its first).
    pub ring: u16,
    /// Zone id (eq 38).
    pub zone: u16,
    /// Time since any UAV last saw this point, s (0 = just observed).
    pub unobserved_s: f32,
}

impl Target {
    /// At the origin, of ring and zone 0, just observed: a filler for unused slots.
    pub const BLANK: Self = Self { position: Vec2::ZERO, ring: 0, zone: 0, unobserved_s: 0.0 };
}

/// A teammate's broadcast plan: its predicted positions at stages 1..=len.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Teammate {
    /// Planned positions, m; stages beyond `len` hold the last one.
    pub plan: [Vec2; MAX_HORIZON],
    /// Valid stages (≥ 1).
    pub len: u8,
}

/// A remembered obstacle polygon (counter-clockwise or clockwise, simple).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Vertices, m.
    pub vertices: [Vec2; MAX_OBSTACLE_VERTICES],
    /// Valid vertices (3..=MAX_OBSTACLE_VERTICES).
    pub len: u8,
}

impl Obstacle {
    /// The valid vertices: none when `len` exceeds [`MAX_OBSTACLE_VERTICES`], a malformed
    /// obstacle that [`Terms::prepare`], the tracker and the fence decoder refuse before
    /// reading its vertices.
    pub fn vertices(&self) -> &[Vec2] {
        self.vertices.get(..usize::from(self.len)).unwrap_or(&[])
    }
}

/// What the planner is asked to do this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// Track the fire line and explore stale points (Algorithm 1).
    Track,
    /// No UAV of the team sees fire: fly to this point, the nearest predicted one (Algorithm 2).
    Nearest(Vec2),
}

/// Why the cost could not be prepared. Nothing is changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// No targets to track.
    NoTargets,
    /// A target, teammate or obstacle coordinate is NaN or infinite.
    NonFinite,
    /// A ring's targets are not contiguous in the slice.
    RingNotContiguous,
    /// A teammate plan is empty or an obstacle has fewer than 3 vertices.
    Malformed,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NoTargets => "no fire targets to plan against",
            Self::NonFinite => "a target, teammate or obstacle coordinate is not finite",
            Self::RingNotContiguous => "a ring's targets are not contiguous",
            Self::Malformed => "a teammate plan is empty or an obstacle has fewer than 3 vertices",
        })
    }
}

impl core::error::Error for Error {}

/// What preparation had to approximate; reported, never silent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Coverage {
    /// Targets evaluated exactly per stage.
    pub near_targets: u16,
    /// Targets within reach that did not fit the exact table (they went to the expansion).
    pub near_overflow: u16,
    /// Fire-line edges evaluated per stage.
    pub edges: u16,
    /// Observed targets dropped because the exact table was full.
    pub observed_dropped: u16,
}

/// Zone weights of eq 39: the zones with the most unobserved points get `max`, those with the
/// fewest get `min` (ties share), the rest `mid`. A single zone, or all zones tied, get `max`.
/// `unobserved[z]` counts zone `z`'s unobserved points; `out[z]` receives its weight.
pub fn zone_weights(cfg: &CostConfig, unobserved: &[u32], out: &mut [f32]) {
    let most = unobserved.iter().copied().max().unwrap_or(0);
    let fewest = unobserved.iter().copied().min().unwrap_or(0);
    for (w, &n) in out.iter_mut().zip(unobserved) {
        *w = if n == most {
            cfg.zone_weight_max
        } else if n == fewest {
            cfg.zone_weight_min
        } else {
            cfg.zone_weight_mid
        };
    }
}

/// Staleness factor `min(cap, (1+ω)^(t / unit))` of unobserved targets (intended form),
/// with its logarithms computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Staleness {
    ln_growth_per_s: f32,
    ln_cap: f32,
}

impl Staleness {
    /// From the cost configuration.
    pub fn new(cfg: &CostConfig) -> Self {
        Self {
            ln_growth_per_s: libm::logf(1.0 + cfg.staleness_growth) / cfg.staleness_unit_s,
            ln_cap: libm::logf(cfg.staleness_cap),
        }
    }

    /// The factor for a target unobserved for `unobserved_s`, relative to the stalest
    /// target's (`stalest_s`): in `[1/cap, 1]`.
    #[inline]
    pub fn factor(&self, unobserved_s: f32, stalest_s: f32) -> f32 {
        math::exp((self.ln_growth_per_s * (unobserved_s.max(0.0) - stalest_s)).max(-self.ln_cap))
    }
}

/// The fixed-size tables one tick's cost is evaluated from.
///
/// # Memory
/// `size_of::<Terms>()`: 4544 bytes, about 4.4 KiB (tables of `MAX_EDGES`, `MAX_NEAR`,
/// `MAX_TEAMMATES × MAX_HORIZON`, and `MAX_OBSTACLES × MAX_OBSTACLE_VERTICES` edges of 6 `f32`).
#[derive(Clone, Debug)]
pub struct Terms {
    form_line: Form,
    form_staleness: Form,
    form_obstacle: Form,
    objective: Objective,
    alpha: f32,
    line_weight: f32,
    softness_m: f32,
    reward_floor_sq: f32,
    staleness_growth: f32,
    // Fire-line edges: end points and length; padding has weight 0.
    edge_a: Points<MAX_EDGES>,
    edge_b: Points<MAX_EDGES>,
    edge_len: [f32; MAX_EDGES],
    // Exact targets: distance weight (unobserved, normalised) and reward weight (observed).
    near_pos: Points<MAX_NEAR>,
    near_dist_w: [f32; MAX_NEAR],
    near_reward_w: [f32; MAX_NEAR],
    near: usize,
    edges: usize,
    // Second-order expansion of the far targets' weighted distance about `origin`.
    origin: Vec2,
    far_value: f32,
    far_grad: Vec2,
    far_hess: [f32; 3],
    // Literal eq 34/37: B_sum (normalised), subtracted.
    line_constant: f32,
    mates: [[Vec2; MAX_HORIZON]; MAX_TEAMMATES],
    /// Each plan's give-way shift: `give_way_offset_m` to the left of the line of sight to
    /// the teammate.
    mates_shift: [Vec2; MAX_TEAMMATES],
    give_way: bool,
    mates_len: usize,
    safe_distance_m: f32,
    collision_weight: f32,
    obstacles: [Polygon; MAX_OBSTACLES],
    obstacles_len: usize,
    obstacle_weight: f32,
    clearance_m: f32,
    keep_out_weight: f32,
    keep_out_m: f32,
    coverage: Coverage,
}

/// Everything [`Terms::prepare`] reads.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// The UAV's footprint at its current pose (decides which targets count as observed).
    pub view: &'a View,
    /// The UAV's current position.
    pub position: Vec2,
    /// How far the UAV can get within the horizon, m (beyond it, targets are expanded).
    pub reach_m: f32,
    /// Predicted fire points, rings contiguous.
    pub targets: &'a [Target],
    /// Weight per zone id (eq 39), indexed by `Target::zone`; missing zones weigh `mid`.
    pub zone_weight: &'a [f32],
    /// Teammates' broadcast plans.
    pub teammates: &'a [Teammate],
    /// Remembered obstacles.
    pub obstacles: &'a [Obstacle],
    /// Track, or fly to the nearest target.
    pub objective: Objective,
}

impl Terms {
    /// Builds the tables for one tick. Work: `O(targets · MAX_EDGES)` once.
    ///
    /// # Errors
    /// [`Error`] for empty, non-finite or malformed input.
    pub fn prepare(cfg: &CostConfig, scene: &Scene<'_>) -> Result<Self, Error> {
        validate(scene)?;
        let mut t = Self::empty(cfg, scene);
        t.prepare_edges(scene);
        t.prepare_targets(cfg, scene);
        for ((dst, shift), mate) in t.mates.iter_mut().zip(t.mates_shift.iter_mut()).zip(scene.teammates) {
            let len = usize::from(mate.len).clamp(1, MAX_HORIZON);
            let last = mate.plan.get(len - 1).copied().unwrap_or(Vec2::ZERO);
            for (j, slot) in dst.iter_mut().enumerate() {
                *slot = if j < len { mate.plan.get(j).copied().unwrap_or(last) } else { last };
            }
            // Moved to the left of the line of sight from this UAV to the teammate, the same
            // for every stage (so the gradient stays exact): repelled from it, each UAV of a
            // pair turns to the right of the line joining them, the two in opposite ways,
            // head-on or crossing.
            let los = dst.first().copied().unwrap_or_default() - scene.position;
            let n = los.norm();
            if t.give_way && n > 1e-3 {
                *shift = Vec2::new(-los.y, los.x) * (cfg.give_way_offset_m / n);
            }
            t.mates_len += 1;
        }
        for (dst, ob) in t.obstacles.iter_mut().zip(scene.obstacles) {
            *dst = Polygon::new(ob);
            t.obstacles_len += 1;
        }
        Ok(t)
    }

    fn empty(cfg: &CostConfig, scene: &Scene<'_>) -> Self {
        Self {
            form_line: cfg.fire_line,
            form_staleness: cfg.staleness,
            form_obstacle: cfg.obstacle,
            objective: scene.objective,
            alpha: cfg.alpha,
            line_weight: cfg.line_weight,
            softness_m: cfg.line_softness_m,
            reward_floor_sq: match cfg.staleness {
                Form::Intended => cfg.stale_reward_radius_m * cfg.stale_reward_radius_m,
                Form::Literal => cfg.observed_reward_floor_m * cfg.observed_reward_floor_m,
            },
            staleness_growth: cfg.staleness_growth,
            edge_a: Points::ZERO,
            edge_b: Points::ZERO,
            edge_len: [0.0; MAX_EDGES],
            near_pos: Points::ZERO,
            near_dist_w: [0.0; MAX_NEAR],
            near_reward_w: [0.0; MAX_NEAR],
            near: 0,
            edges: 0,
            origin: scene.position,
            far_value: 0.0,
            far_grad: Vec2::ZERO,
            far_hess: [0.0; 3],
            line_constant: 0.0,
            mates: [[Vec2::ZERO; MAX_HORIZON]; MAX_TEAMMATES],
            mates_shift: [Vec2::ZERO; MAX_TEAMMATES],
            give_way: cfg.give_way_offset_m > 0.0,
            mates_len: 0,
            safe_distance_m: cfg.safe_distance_m + cfg.separation_margin_m,
            collision_weight: cfg.collision_weight,
            obstacles: [Polygon::PAD; MAX_OBSTACLES],
            obstacles_len: 0,
            obstacle_weight: cfg.obstacle_weight,
            clearance_m: cfg.obstacle_clearance_m,
            keep_out_weight: cfg.obstacle_keep_out_weight,
            keep_out_m: cfg.obstacle_keep_out_m,
            coverage: Coverage::default(),
        }
    }

    /// Keeps the `MAX_EDGES` edges nearest to the UAV (by their excess at its position).
    fn prepare_edges(&mut self, scene: &Scene<'_>) {
        let p = scene.position;
        let mut excess = [0.0f32; MAX_EDGES];
        let mut kept = 0usize;
        let (mut worst, mut worst_excess) = (0usize, f32::NEG_INFINITY);
        for (a, b) in edges(scene.targets) {
            let e = p.distance(a) + p.distance(b) - a.distance(b);
            let slot = if kept < MAX_EDGES {
                kept += 1;
                kept - 1
            } else if e < worst_excess {
                worst
            } else {
                continue;
            };
            if let (Some(len), Some(ex)) = (self.edge_len.get_mut(slot), excess.get_mut(slot)) {
                (*len, *ex) = (a.distance(b), e);
                self.edge_a.set(slot, a);
                self.edge_b.set(slot, b);
            }
            if kept == MAX_EDGES || slot == worst {
                (worst, worst_excess) = (0, f32::NEG_INFINITY);
                for (k, &ek) in excess.iter().enumerate().take(kept) {
                    if ek > worst_excess {
                        (worst, worst_excess) = (k, ek);
                    }
                }
            }
        }
        self.edges = kept;
        self.coverage.edges = kept as u16;
    }

    fn prepare_targets(&mut self, cfg: &CostConfig, scene: &Scene<'_>) {
        let p = scene.position;
        if let Objective::Nearest(goal) = scene.objective {
            // Eq 44: distance to one point, exactly.
            if let Some(w) = self.near_dist_w.get_mut(0) {
                self.near_pos.set(0, goal);
                *w = 1.0;
            }
            self.coverage.near_targets = 1;
            self.near = 1;
            return;
        }
        // Weights: zone × staleness (intended) or zone only (literal; staleness per stage).
        let staleness = Staleness::new(cfg);
        let stalest_s = scene.targets.iter().fold(0.0f32, |m, t| m.max(t.unobserved_s));
        // `R·ρ` of the intended reward `−R·s·ρ/√(r² + ρ²)`.
        let stale_reward = cfg.stale_reward * cfg.stale_reward_radius_m;
        let weight = |t: &Target| {
            let zone = scene.zone_weight.get(usize::from(t.zone)).copied().unwrap_or(cfg.zone_weight_mid);
            match cfg.staleness {
                Form::Intended => zone * staleness.factor(t.unobserved_s, stalest_s),
                Form::Literal => zone,
            }
        };
        // The MAX_NEAR targets nearest to the UAV are evaluated exactly (so the table is full
        // whenever the map holds that many: the per-stage work depends on sizes only).
        let mut sel = [(usize::MAX, f32::INFINITY); MAX_NEAR];
        let mut kept = 0usize;
        let (mut worst, mut worst_d2) = (0usize, f32::INFINITY);
        for (i, t) in scene.targets.iter().enumerate() {
            let d2 = (p - t.position).norm_sq();
            let slot = if kept < MAX_NEAR {
                kept += 1;
                kept - 1
            } else if d2 < worst_d2 {
                worst
            } else {
                continue;
            };
            if let Some(s) = sel.get_mut(slot) {
                *s = (i, d2);
            }
            if kept == MAX_NEAR {
                (worst, worst_d2) = (0, f32::NEG_INFINITY);
                for (k, &(_, dk)) in sel.iter().enumerate() {
                    if dk > worst_d2 {
                        (worst, worst_d2) = (k, dk);
                    }
                }
            }
        }
        let selected = invariant::slice_mut(sel.get_mut(..kept), "kept stops at MAX_NEAR, the slots of sel");
        selected.sort_unstable_by_key(|&(i, _)| i);

        // One pass with raw weights; everything is normalised by their total at the end (the
        // expansion and the table are linear in the weights).
        let mut near = 0usize;
        let mut total = 0.0f32;
        let (mut value, mut grad, mut hess) = (0.0f32, Vec2::ZERO, [0.0f32; 3]);
        for (i, t) in scene.targets.iter().enumerate() {
            let observed = scene.view.contains(t.position);
            let w = if observed { 0.0 } else { weight(t) };
            total += w;
            if selected.get(near).is_some_and(|&(k, _)| k == i) {
                if let (Some(dw), Some(rw)) =
                    (self.near_dist_w.get_mut(near), self.near_reward_w.get_mut(near))
                {
                    self.near_pos.set(near, t.position);
                    *dw = w;
                    *rw = match cfg.staleness {
                        Form::Intended => stale_reward * (t.unobserved_s / cfg.stale_after_s).clamp(0.0, 1.0),
                        Form::Literal if observed => cfg.observed_reward,
                        Form::Literal => 0.0,
                    };
                }
                near += 1;
                continue;
            }
            if observed {
                self.coverage.observed_dropped += 1;
                continue;
            }
            let d = p - t.position;
            let r = d.norm();
            if r <= scene.reach_m {
                self.coverage.near_overflow += 1;
            }
            if r <= 0.0 {
                continue;
            }
            // r(p0 + δ) ≈ r + u·δ + ½ δᵀ (I − u uᵀ)/r δ
            let u = d * (1.0 / r);
            value += w * r;
            grad = grad + u * w;
            let wr = w / r;
            hess[0] += wr * (1.0 - u.x * u.x);
            hess[1] -= wr * u.x * u.y;
            hess[2] += wr * (1.0 - u.y * u.y);
        }
        self.near = near;
        let norm = if total > 0.0 { 1.0 / total } else { 0.0 };
        for dw in self.near_dist_w.iter_mut().take(near) {
            *dw *= norm;
        }
        self.far_value = value * norm;
        self.far_grad = grad * norm;
        self.far_hess = hess.map(|h| h * norm);
        self.coverage.near_targets = near as u16;
        if cfg.fire_line == Form::Literal {
            let mut b_sum = 0.0;
            for (a, b) in edges(scene.targets) {
                b_sum += a.distance(b);
            }
            // Normalised like the distances it is subtracted from (eq 37's `2Σr − B_sum`).
            let count = scene.targets.len().max(1) as f32;
            self.line_constant = b_sum / count;
        }
    }

    /// Weight α of stages 2..H (eq 27–29).
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// What preparation approximated.
    pub fn coverage(&self) -> Coverage {
        self.coverage
    }

    /// Cost of being at `p` at stage `j` (1-based), and its gradient with respect to `p`,
    /// but for the obstacle and collision terms, which depend on the step
    /// ([`obstacle_step`](Self::obstacle_step), [`collision_step`](Self::collision_step)).
    /// Work depends only on the table sizes.
    pub fn stage(&self, p: Vec2, j: usize) -> (f32, Vec2) {
        self.evaluate::<true>(p, j)
    }

    /// The cost of [`stage`](Self::stage) alone, bit for bit, without the gradient's work
    /// (the planner's line search needs only values).
    pub fn stage_cost(&self, p: Vec2, j: usize) -> f32 {
        self.evaluate::<false>(p, j).0
    }

    /// Whether any obstacle is remembered (else [`obstacle_step`](Self::obstacle_step) is 0).
    pub fn has_obstacles(&self) -> bool {
        self.obstacles_len > 0
    }

    /// The obstacle terms of one step of the plan, from `from` to `to`, a step `share` of the
    /// longest one (its speed over `V_max`): the cost and its gradients with respect to
    /// `from`, `to` and `share`.
    ///
    /// The intended form is charged per metre flown, sampled at the step's midpoint and end:
    /// charged per second (per stage), a fast pass through the clearance band costs less than
    /// a slow turn around the obstacle, and at 26 m/s a polygon corner fits between two stage
    /// positions. Per metre, slowing down near an obstacle pays, which also tightens the turn
    /// (its radius grows with v²). The literal form is eq 43 at the stage position only.
    pub fn obstacle_step(&self, from: Vec2, to: Vec2, share: f32) -> (f32, Vec2, Vec2, f32) {
        match self.form_obstacle {
            Form::Intended => {
                let (c_mid, g_mid) = self.obstacle((from + to) * 0.5);
                let (c_end, g_end) = self.obstacle(to);
                let value = 0.5 * (c_mid + c_end);
                let half = 0.5 * share;
                (value * share, g_mid * (0.5 * half), (g_mid * 0.5 + g_end) * half, value)
            }
            Form::Literal => {
                let (c, g) = self.obstacle(to);
                (c, Vec2::ZERO, g, 0.0)
            }
        }
    }

    /// The stage cost, and its gradient when `GRAD` (zero otherwise). The value never depends
    /// on `GRAD`: gradient work only reads what the value computed.
    fn evaluate<const GRAD: bool>(&self, p: Vec2, j: usize) -> (f32, Vec2) {
        let (mut cost, mut grad) = (0.0f32, Vec2::ZERO);
        let mut add = |c: f32, g: Vec2| {
            cost += c;
            grad = grad + g;
        };
        // The near targets' offsets and squared distances serve both explore and reward.
        let near = self.near_pos.from(p);
        let near_sq = near.norms_sq();
        let (explore, explore_grad) = self.explore::<GRAD>(p, &near, &near_sq);
        match self.objective {
            Objective::Nearest(_) => add(explore, explore_grad),
            Objective::Track => {
                let factor = match self.form_staleness {
                    Form::Intended => 1.0,
                    Form::Literal => libm::powf(1.0 + self.staleness_growth, j as f32),
                };
                match self.form_line {
                    Form::Intended => {
                        let (line, line_grad) = self.fire_line::<GRAD>(p);
                        add(self.line_weight * line, line_grad * self.line_weight);
                        add(factor * explore, explore_grad * factor);
                    }
                    Form::Literal => {
                        add(2.0 * factor * explore - self.line_constant, explore_grad * (2.0 * factor))
                    }
                }
                let (reward, reward_grad) = self.reward::<GRAD>(&near, &near_sq);
                add(reward, reward_grad);
            }
        }
        (cost, grad)
    }

    /// Softmax-weighted mean edge excess and its gradient.
    ///
    /// The per-edge work runs over every slot of the fixed tables (padding included, so the
    /// loops have a constant trip count and vectorise on the host); the sums read the live
    /// slots in order, so the bits do not depend on how the per-edge part was computed.
    fn fire_line<const GRAD: bool>(&self, p: Vec2) -> (f32, Vec2) {
        let n = self.edges.min(MAX_EDGES);
        if n == 0 {
            return (0.0, Vec2::ZERO);
        }
        let (da, db) = (self.edge_a.from(p), self.edge_b.from(p));
        let (ra, rb) = (da.norms(), db.norms());
        let mut e = [0.0f32; MAX_EDGES];
        for (((ek, ra), rb), len) in e.iter_mut().zip(&ra).zip(&rb).zip(&self.edge_len) {
            *ek = (ra + rb - len).max(0.0);
        }
        let mut ge = [Vec2::ZERO; MAX_EDGES];
        if GRAD {
            let (ua, ub) = (da.scaled(&inverses_or_zero(ra)), db.scaled(&inverses_or_zero(rb)));
            for (k, gk) in ge.iter_mut().enumerate() {
                *gk = ua.get(k) + ub.get(k);
            }
        }
        let e_all = e;
        let e = invariant::slice(e.get(..n), "n is clamped to MAX_EDGES, the table's length");
        let ge = invariant::slice(ge.get(..n), "n is clamped to MAX_EDGES, the table's length");
        let e_min = e.iter().fold(f32::INFINITY, |m, &ek| m.min(ek));
        let inv_tau = 1.0 / self.softness_m;
        // Every slot (padding too, then ignored): a fixed-length loop that vectorises.
        let mut arg = [0.0f32; MAX_EDGES];
        for (a, ek) in arg.iter_mut().zip(&e_all) {
            *a = -(ek - e_min) * inv_tau;
        }
        let mut pi = math::exp_each(arg);
        let z = pi.iter().take(n).fold(0.0f32, |z, w| z + w);
        let inv_z = 1.0 / z;
        let mut value = 0.0f32;
        for (w, ek) in pi.iter_mut().zip(e) {
            *w *= inv_z;
            value += *w * ek;
        }
        if !GRAD {
            return (value, Vec2::ZERO);
        }
        // d/de_k Σ π e = π_k (1 − (e_k − value)/τ)
        let mut grad = Vec2::ZERO;
        for ((w, ek), gk) in pi.iter().zip(e).zip(ge) {
            grad = grad + *gk * (w * (1.0 - (ek - value) * inv_tau));
        }
        (value, grad)
    }

    /// Weighted distance to the unobserved targets: exact near, expanded far. `dp` holds
    /// `p − near_pos[k]` and `dp_sq` its squared norms.
    fn explore<const GRAD: bool>(
        &self,
        p: Vec2,
        dp: &Points<MAX_NEAR>,
        dp_sq: &[f32; MAX_NEAR],
    ) -> (f32, Vec2) {
        let d = p - self.origin;
        let h = &self.far_hess;
        let hd = Vec2::new(h[0] * d.x + h[1] * d.y, h[1] * d.x + h[2] * d.y);
        let mut value = self.far_value + self.far_grad.dot(d) + 0.5 * d.dot(hd);
        let mut grad = self.far_grad + hd;
        // Per target over every slot (constant trip count), then the sums in order.
        let r = math::sqrt_each(*dp_sq);
        for (w, rk) in self.near_dist_w.iter().zip(&r).take(self.near) {
            value += w * rk;
        }
        if GRAD {
            let mut s = [0.0f32; MAX_NEAR];
            for ((sk, w), rk) in s.iter_mut().zip(&self.near_dist_w).zip(&r) {
                *sk = if *rk > 0.0 { w / rk } else { 0.0 };
            }
            for (k, rk) in r.iter().enumerate().take(self.near) {
                if *rk > 0.0 {
                    grad = grad + dp.get(k) * s.get(k).copied().unwrap_or(0.0);
                }
            }
        }
        (value, grad)
    }

    /// Eq 35 with the floor ε: `−c / √(r² + ε²)`, from [`explore`](Self::explore)'s `dp`, `dp_sq`.
    fn reward<const GRAD: bool>(&self, dp: &Points<MAX_NEAR>, dp_sq: &[f32; MAX_NEAR]) -> (f32, Vec2) {
        let (mut value, mut grad) = (0.0f32, Vec2::ZERO);
        let mut inv = *dp_sq;
        for ik in &mut inv {
            *ik += self.reward_floor_sq;
        }
        let mut inv = math::sqrt_each(inv);
        for ik in &mut inv {
            *ik = 1.0 / *ik;
        }
        for (k, (ik, c)) in inv.iter().zip(&self.near_reward_w).enumerate().take(self.near) {
            value -= c * ik;
            if GRAD {
                grad = grad + dp.get(k) * (c * ik * ik * ik);
            }
        }
        (value, grad)
    }

    /// Whether any teammate's plan is known (else [`collision_step`](Self::collision_step)
    /// is 0).
    pub fn has_teammates(&self) -> bool {
        self.mates_len > 0
    }

    /// Eq 41–42 with the sign that penalises, `μ·min(0, d − d_s)²`, for step `j` (1-based) of
    /// the plan, from `from` to `to`, charged at the step's end and again at its midpoint
    /// against each teammate's plan there (both moving straight between their stage positions;
    /// the teammate static over the first step, where its position before stage 1 is not
    /// known). The cost and its gradients with respect to `from` and `to`.
    ///
    /// Charged at the stage positions only, two UAVs closing head-on at 26 m/s each are 52 m
    /// apart from one stage to the next: a plan could pass a teammate between two stages, and
    /// one that dashed through at full speed spent fewer stages inside `d_s` than one that
    /// turned away (8 UAVs on `three-zones`, seed 2: 64 m). With the midpoint, the closest
    /// approach of such a pass is at most 13 m along the track from a charged point.
    pub fn collision_step(&self, from: Vec2, to: Vec2, j: usize) -> (f32, Vec2, Vec2) {
        let (mut value, mut g_from, mut g_to) = (0.0f32, Vec2::ZERO, Vec2::ZERO);
        let end = j.saturating_sub(1).min(MAX_HORIZON - 1);
        let start = end.saturating_sub(1);
        let k = self.collision_weight;
        let mid = (from + to) * 0.5;
        // The penalty at `p` against `q` and its gradient with respect to `p`.
        let charge = |p: Vec2, q: Vec2| {
            let dq = p - q;
            let d = dq.norm();
            let short = (d - self.safe_distance_m).min(0.0);
            let g = if d > 0.0 { dq * (2.0 * k * short / d) } else { Vec2::ZERO };
            (k * short * short, g)
        };
        for (plan, shift) in self.mates.iter().zip(&self.mates_shift).take(self.mates_len) {
            let q_to = plan.get(end).copied().unwrap_or_default();
            let q_from = if j > 1 { plan.get(start).copied().unwrap_or(q_to) } else { q_to };
            let q_mid = (q_from + q_to) * 0.5;
            let shifts = [Vec2::ZERO, *shift];
            for s in shifts.iter().take(if self.give_way { 2 } else { 1 }) {
                let (c_end, g_end) = charge(to, q_to + *s);
                let (c_mid, g_mid) = charge(mid, q_mid + *s);
                value += c_end + c_mid;
                g_from = g_from + g_mid * 0.5;
                g_to = g_to + g_end + g_mid * 0.5;
            }
        }
        (value, g_from, g_to)
    }

    fn obstacle(&self, p: Vec2) -> (f32, Vec2) {
        let (mut value, mut grad) = (0.0f32, Vec2::ZERO);
        for ob in self.obstacles.iter().take(self.obstacles_len) {
            let k = self.obstacle_weight;
            match self.form_obstacle {
                Form::Intended => {
                    // Both penalties are 0 there (1 m of margin for the rounding of `sd`): the
                    // same value and gradient, without the polygon's work.
                    if ob.beyond(p, self.clearance_m.max(self.keep_out_m) + 1.0) {
                        continue;
                    }
                    let (sd, g) = ob.signed_distance(p);
                    let short = (self.clearance_m - sd).max(0.0);
                    let deep = (self.keep_out_m - sd).max(0.0);
                    let kk = self.keep_out_weight;
                    value += k * short * short + kk * deep * deep;
                    grad = grad - g * (2.0 * (k * short + kk * deep));
                }
                Form::Literal => {
                    for v in 0..ob.len {
                        let dv = p - ob.vertex(v);
                        let r = dv.norm();
                        value -= k * r;
                        if r > 0.0 {
                            grad = grad - dv * (k / r);
                        }
                    }
                }
            }
        }
        (value, grad)
    }
}

/// `N` points stored as separate `x` and `y` arrays, so that the per-point work of a stage
/// runs as fixed-length loops the host vectorises; each point's arithmetic is exactly that of
/// [`Vec2`] (same operations, same order), so the bits match the target's scalar code.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Points<const N: usize> {
    x: [f32; N],
    y: [f32; N],
}

impl<const N: usize> Points<N> {
    const ZERO: Self = Self { x: [0.0; N], y: [0.0; N] };

    fn set(&mut self, k: usize, v: Vec2) {
        if let (Some(x), Some(y)) = (self.x.get_mut(k), self.y.get_mut(k)) {
            (*x, *y) = (v.x, v.y);
        }
    }

    fn get(&self, k: usize) -> Vec2 {
        Vec2::new(self.x.get(k).copied().unwrap_or(0.0), self.y.get(k).copied().unwrap_or(0.0))
    }

    /// `p − self[k]` for every `k` (a loop rather than `array::map`, which the host build
    /// leaves as a call per array instead of inlining and vectorising it).
    fn from(&self, p: Vec2) -> Self {
        let mut out = *self;
        for (x, y) in out.x.iter_mut().zip(&mut out.y) {
            (*x, *y) = (p.x - *x, p.y - *y);
        }
        out
    }

    /// `|self[k]|²`, as [`Vec2::norm_sq`].
    fn norms_sq(&self) -> [f32; N] {
        let mut out = [0.0f32; N];
        for ((o, x), y) in out.iter_mut().zip(&self.x).zip(&self.y) {
            *o = x * x + y * y;
        }
        out
    }

    /// `|self[k]|`, as [`Vec2::norm`].
    fn norms(&self) -> [f32; N] {
        math::sqrt_each(self.norms_sq())
    }

    /// `self[k] · s[k]`.
    fn scaled(&self, s: &[f32; N]) -> Self {
        let mut out = *self;
        for ((x, y), s) in out.x.iter_mut().zip(&mut out.y).zip(s) {
            (*x, *y) = (*x * s, *y * s);
        }
        out
    }
}

/// `1 / r`, or 0 for `r ≤ 0` (a unit vector's scale; zero where the direction is undefined).
fn inverse_or_zero(r: f32) -> f32 {
    if r > 0.0 { 1.0 / r } else { 0.0 }
}

/// [`inverse_or_zero`] of every element, in a plain loop that vectorises (`array::map` stays
/// an out-of-line call on the host, a chained iterator a scalar loop).
fn inverses_or_zero<const N: usize>(mut r: [f32; N]) -> [f32; N] {
    for v in &mut r {
        *v = inverse_or_zero(*v);
    }
    r
}

/// Signed distance from `p` to the polygon's boundary (negative inside) and its gradient.
/// Work is fixed: every slot up to `MAX_OBSTACLE_VERTICES` is visited.
pub fn signed_distance(ob: &Obstacle, p: Vec2) -> (f32, Vec2) {
    Polygon::new(ob).signed_distance(p)
}

/// The obstacles near a point, prepared once for many distance queries: what the obstacle
/// guard flies its manoeuvres against.
#[derive(Clone, Copy, Debug)]
pub struct Clearance {
    polygons: [Polygon; MAX_OBSTACLES],
    len: usize,
}

impl Clearance {
    /// The obstacles of `obstacles` (the first [`MAX_OBSTACLES`]) whose bounding box lies
    /// within `reach_m` of `centre`: the others cannot come nearer than `reach_m` to a path
    /// that stays within `reach_m` of `centre`.
    pub fn near(obstacles: &[Obstacle], centre: Vec2, reach_m: f32) -> Self {
        let mut c = Self { polygons: [Polygon::PAD; MAX_OBSTACLES], len: 0 };
        for ob in obstacles.iter().take(MAX_OBSTACLES) {
            let poly = Polygon::new(ob);
            if !poly.beyond(centre, reach_m)
                && let Some(slot) = c.polygons.get_mut(c.len)
            {
                *slot = poly;
                c.len += 1;
            }
        }
        c
    }

    /// No obstacle is near.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The least signed distance from `p` to the obstacles, m (negative: inside one;
    /// infinite when there are none). An obstacle whose bounding box lies farther than the
    /// least so far is skipped: it cannot be nearer.
    pub fn distance(&self, p: Vec2) -> f32 {
        let mut least = f32::INFINITY;
        // `len` counts the slots filled, so it never exceeds them.
        for poly in self.polygons.iter().take(self.len) {
            if !poly.beyond(p, least) {
                least = least.min(poly.signed_distance(p).0);
            }
        }
        least
    }
}

/// An obstacle's edges, slot `i` from vertex `i` to the next (the last one closing the
/// polygon), with what does not depend on the query point computed once: the same operations
/// ([`Vec2`]'s `b − a`, `norm_sq`) the per-point test would do, so the bits are the same.
/// Padded slots (`i ≥ len`) repeat live edges, are computed like them and are masked.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Polygon {
    /// Edge start: vertex `i`.
    a: Points<MAX_OBSTACLE_VERTICES>,
    /// Edge vector `b − a`.
    ab: Points<MAX_OBSTACLE_VERTICES>,
    /// `|b − a|²`.
    len_sq: [f32; MAX_OBSTACLE_VERTICES],
    /// The edge end's `y` (the crossing test compares both ends with the query point's).
    b_y: [f32; MAX_OBSTACLE_VERTICES],
    /// Live slots (3..=MAX_OBSTACLE_VERTICES).
    len: usize,
    /// Bounding box of the vertices: beyond it by more than the penalties reach, both are 0.
    lo: Vec2,
    hi: Vec2,
}

impl Polygon {
    /// A triangle at the origin: the padding of unused obstacle slots (never evaluated).
    const PAD: Self = Self {
        a: Points::ZERO,
        ab: Points::ZERO,
        len_sq: [0.0; MAX_OBSTACLE_VERTICES],
        b_y: [0.0; MAX_OBSTACLE_VERTICES],
        len: 3,
        lo: Vec2::ZERO,
        hi: Vec2::ZERO,
    };

    fn new(ob: &Obstacle) -> Self {
        let n = usize::from(ob.len).clamp(3, MAX_OBSTACLE_VERTICES);
        let first = ob.vertices.first().copied().unwrap_or_default();
        let mut poly = Self { len: n, lo: first, hi: first, ..Self::PAD };
        for v in ob.vertices.iter().take(n) {
            poly.lo = Vec2::new(poly.lo.x.min(v.x), poly.lo.y.min(v.y));
            poly.hi = Vec2::new(poly.hi.x.max(v.x), poly.hi.y.max(v.y));
        }
        for i in 0..MAX_OBSTACLE_VERTICES {
            // Once per tick: the `%` that wraps the closing edge (and the padding) is cheap here.
            let a = ob.vertices.get(i % n).copied().unwrap_or_default();
            let b = ob.vertices.get((i + 1) % n).copied().unwrap_or_default();
            let ab = b - a;
            poly.a.set(i, a);
            poly.ab.set(i, ab);
            if let (Some(len_sq), Some(b_y)) = (poly.len_sq.get_mut(i), poly.b_y.get_mut(i)) {
                (*len_sq, *b_y) = (ab.norm_sq(), b.y);
            }
        }
        poly
    }

    /// Whether `p` lies farther than `reach` from the bounding box along an axis (so farther
    /// than `reach` from the polygon).
    fn beyond(&self, p: Vec2, reach: f32) -> bool {
        p.x < self.lo.x - reach
            || p.x > self.hi.x + reach
            || p.y < self.lo.y - reach
            || p.y > self.hi.y + reach
    }

    /// Vertex `k` (for `k < len`).
    fn vertex(&self, k: usize) -> Vec2 {
        self.a.get(k)
    }

    /// Signed distance from `p` to the boundary (negative inside) and its gradient.
    ///
    /// Every slot's distance and crossing are computed in fixed-length loops (vectorised on
    /// the host), then reduced in slot order over the live slots: the nearest edge is the
    /// first one with the smallest distance, as a sequential scan would find.
    fn signed_distance(&self, p: Vec2) -> (f32, Vec2) {
        const M: usize = MAX_OBSTACLE_VERTICES;
        let pa = self.a.from(p);
        let mut d = Points::<M>::ZERO;
        let mut crosses = [false; M];
        for k in 0..M {
            let (a, ab, pa) = (self.a.get(k), self.ab.get(k), pa.get(k));
            let len_sq = self.len_sq.get(k).copied().unwrap_or(0.0);
            let b_y = self.b_y.get(k).copied().unwrap_or(0.0);
            let s = if len_sq > 0.0 { (pa.dot(ab) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
            d.set(k, p - (a + ab * s));
            // Crossing-number test on the ray toward +x (`b − a` is `ab`, `p.y − a.y` is `pa.y`).
            let x_cross = a.x + pa.y / ab.y * ab.x;
            if let Some(c) = crosses.get_mut(k) {
                *c = ((a.y > p.y) != (b_y > p.y)) && p.x < x_cross;
            }
        }
        let r = d.norms();
        let mut best = f32::INFINITY;
        let mut nearest = None;
        let mut inside = false;
        for (k, (rk, ck)) in r.iter().zip(&crosses).enumerate() {
            let live = k < self.len;
            if live && *rk < best {
                best = *rk;
                nearest = Some(k);
            }
            inside ^= live && *ck;
        }
        let best_dir = match nearest {
            Some(k) if best > 0.0 => d.get(k) * (1.0 / best),
            _ => Vec2::ZERO,
        };
        if inside { (-best, -best_dir) } else { (best, best_dir) }
    }
}

/// The fire-line edges: consecutive targets of a ring, and each ring's closing edge.
pub fn edges(targets: &[Target]) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
    targets.iter().enumerate().map(move |(i, t)| {
        let next = targets.get(i + 1).filter(|n| n.ring == t.ring);
        let partner = match next {
            Some(n) => n.position,
            // Close the ring: back to its first point.
            None => {
                let start = targets
                    .get(..i)
                    .and_then(|before| before.iter().rposition(|b| b.ring != t.ring))
                    .map_or(0, |k| k + 1);
                targets.get(start).map_or(t.position, |s| s.position)
            }
        };
        (t.position, partner)
    })
}

fn validate(scene: &Scene<'_>) -> Result<(), Error> {
    if scene.targets.is_empty() && matches!(scene.objective, Objective::Track) {
        return Err(Error::NoTargets);
    }
    if !scene.position.is_finite() || !scene.reach_m.is_finite() {
        return Err(Error::NonFinite);
    }
    if let Objective::Nearest(goal) = scene.objective
        && !goal.is_finite()
    {
        return Err(Error::NonFinite);
    }
    for (i, t) in scene.targets.iter().enumerate() {
        if !t.position.is_finite() || !t.unobserved_s.is_finite() {
            return Err(Error::NonFinite);
        }
        // A ring id that reappears after another ring started is not contiguous.
        let prev = i.checked_sub(1).and_then(|k| scene.targets.get(k));
        if prev.is_some_and(|p| p.ring != t.ring)
            && scene.targets.get(..i.saturating_sub(1)).is_some_and(|b| b.iter().any(|b| b.ring == t.ring))
        {
            return Err(Error::RingNotContiguous);
        }
    }
    for m in scene.teammates {
        if m.len == 0 {
            return Err(Error::Malformed);
        }
        if m.plan.iter().take(usize::from(m.len)).any(|q| !q.is_finite()) {
            return Err(Error::NonFinite);
        }
    }
    for ob in scene.obstacles {
        if ob.len < 3 || usize::from(ob.len) > MAX_OBSTACLE_VERTICES {
            return Err(Error::Malformed);
        }
        if ob.vertices().iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
