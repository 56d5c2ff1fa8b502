//! Every tunable parameter of the flight computer, with the dissertation's values as defaults.
//!
//! One [`Config`] holds them all, nested by the component that reads them. [`Config::validate`]
//! rejects impossible values with an [`Error`] that names the field by its path in the
//! scenario TOML (`cost.zone_weight_max`), so a user can find and fix it.
//!
//! | dissertation | field | default |
//! | --- | --- | --- |
//! | §3.4 α (eq 27–29) | `cost.alpha` | 0.9 |
//! | §3.4 c (eq 35) | `cost.observed_reward` | 1 (the literal form; the intended one is `cost.stale_reward`) |
//! | (ours) stale-target reward, its radius and the staleness for the full reward | `cost.stale_reward`, `cost.stale_reward_radius_m`, `cost.stale_after_s` | 2400, 300 m, 300 s |
//! | §3.4 ω (eq 36) | `cost.staleness_growth` | 0.8 |
//! | §3.4 d_s (eq 41) | `cost.safe_distance_m` | 200 m |
//! | §3.4 μ (eq 42) | `cost.collision_weight` | 10 |
//! | (ours) margin added to d_s in eq 41 | `cost.separation_margin_m` | 100 m |
//! | (ours) right-of-way shift of the second collision term | `cost.give_way_offset_m` | 150 m |
//! | §3.4 λ (eq 43) | `cost.obstacle_weight` | 50 |
//! | §3.4 D_f (eq 38) | `map.zone_distance_m` | 500 m |
//! | §3.4 retraining times | `predictor.retrain_at_s` | 300, 1000, 2000, 6000, 10000, 12000, 16000 s, and every 50 s (`predictor.retrain_every_s`; 0 = the dissertation's times only) |
//! | §2.4 ΔK, Δk, prediction span | `predictor.history_s`, `predictor.sample_interval_s`, `predictor.span_s` | 100, 10, 100 s |
//! | §2.4 observation disturbance | `predictor.training_disturbance_m` | 0 (off; the dissertation's experiments use 200 m) |
//! | §3.4 v, a, φ limits | `uav.limits` | [11, 26] m/s, [−5, 5] m/s², ±π/3 (§4.1.2 and §5.3: ±π/12, the default) |
//! | §3.4 / §4.1.2 camera | `camera` | explicit 172.5273 × 363.3973 m (DJI Phantom 4 at 200 m) |
//! | §3.4 obstacle reflex | `reflex` | a = −5 m/s², bank π/4 |
//! | §5.3 reduction trigger | `reduce.trigger_points` | 300 |
//! | §5.1 short lines S | `reduce.short_lines` | 100 |
//!
//! Parameters the dissertation leaves open have documented choices: the zone weights
//! `w1 > wγ > w2` (eq 39; 1.5, 1.0, 0.5), the horizon `H` (10 steps of 1 s) and the solver's
//! bounded iteration counts (the dissertation ran MATLAB's `fmincon` for up to 3000 steps).
//! Retraining every 50 s (at least 3000 sample gradients, 8 passes) rather than only at the
//! dissertation's seven times: a network trained at 2000 s knows nothing of where the front
//! is at 5000 s, and the retraining costs one 64-gradient slice per tick either way
//! (`firetrack predict-eval`: on `three-zones` the mean error from 2000 s falls from 0.18× to
//! 0.10× persistence's).
//!
//! Times (`…_s`) are seconds since ignition, and the time the flight computer is given each
//! tick is an `f32`: missions are supported up to [`crate::time::MAX_MISSION_S`] (12 h), where
//! its step is 3.9 ms; [`crate::time`] says what that bound rests on.

use crate::camera::FootprintSpec;
use crate::uav::Limits;

/// Most retraining times a schedule holds.
pub const MAX_RETRAIN_TIMES: usize = 16;

/// Longest planning horizon the planner's fixed buffers hold, steps.
pub const MAX_HORIZON: usize = 32;

/// Most solver iterations per tick.
pub const MAX_ITERATIONS: usize = 200;

/// Most line-search trial steps per iteration.
pub const MAX_LINE_SEARCH: usize = 8;

pub use crate::validate::{Error, Problem, finite, require};

fn positive(field: &'static str, value: f32) -> Result<(), Error> {
    finite(field, value)?;
    require(field, value > 0.0, Problem::MustBePositive)
}

fn non_negative(field: &'static str, value: f32) -> Result<(), Error> {
    finite(field, value)?;
    require(field, value >= 0.0, Problem::MustNotBeNegative)
}

/// Largest `map.observation_sigma_m`, m: a belief point's uncertainty is held to 0.1 m up to
/// 6553.5 m, and a gate of three such deviations stays inside it.
pub const MAX_OBSERVATION_SIGMA_M: f32 = 1000.0;

/// The flight computer's whole configuration.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Config {
    /// Airframe and integration step.
    pub uav: UavConfig,
    /// Camera footprint.
    pub camera: FootprintSpec,
    /// Fire belief map.
    pub map: MapConfig,
    /// Fire-spread predictor and its retraining.
    pub predictor: PredictorConfig,
    /// VFL-FE reduction.
    pub reduce: ReduceConfig,
    /// Tracking cost (eq 26–44).
    pub cost: CostConfig,
    /// Bounded-iteration planner.
    pub planner: PlannerConfig,
    /// Local obstacle reflex.
    pub reflex: ReflexConfig,
}

impl Config {
    /// The first impossible value, if any.
    ///
    /// # Errors
    /// [`Error`] naming the field and the problem.
    pub fn validate(&self) -> Result<(), Error> {
        self.uav.validate()?;
        self.camera.footprint()?;
        self.map.validate()?;
        self.predictor.validate()?;
        self.reduce.validate()?;
        self.cost.validate()?;
        self.planner.validate()?;
        self.reflex.validate(&self.uav.limits)
    }
}

/// Airframe envelope and the control period.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct UavConfig {
    /// Speed and control limits.
    pub limits: Limits,
    /// Control and integration step, s (the dissertation replans every second). Tick times
    /// are `f32` seconds: a step that is a multiple of 2⁻⁸ s (1 s, 0.5 s, …) keeps them and
    /// their differences exact up to [`crate::time::MAX_MISSION_S`] (12 h), any other step
    /// to within one `f32` step of the time (3.9 ms at 12 h); see [`crate::time`].
    pub dt_s: f32,
}

impl Default for UavConfig {
    fn default() -> Self {
        Self { limits: Limits::default(), dt_s: 1.0 }
    }
}

impl UavConfig {
    fn validate(&self) -> Result<(), Error> {
        crate::uav::Model::new(self.limits, self.dt_s).map(|_| ())
    }
}

/// Belief-map geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MapConfig {
    /// Adjacent points closer than this belong to one zone (eq 38's `D_f`), m.
    pub zone_distance_m: f32,
    /// Target spacing of points along a ring (about one 30 m fire-grid cell), m.
    pub point_spacing_m: f32,
    /// East–west extent of the mission area from its south-west corner, m (default: the
    /// generator's 200 cells of 30 m). The predictor normalises positions to it and quantises
    /// its history over it; points outside it are kept, but history clamps them to the edge.
    pub width_m: f32,
    /// North–south extent of the mission area, m.
    pub height_m: f32,
    /// Farthest an observed fire line's ends may lie from the belief it replaces, m; a line
    /// farther from every ring starts a ring of its own.
    pub match_distance_m: f32,
    /// The detector's georeferencing error the map allows for: one standard deviation of a
    /// sighted point's offset across the front, m. 0: sightings are exact, and inside a
    /// footprint the belief is replaced by what it saw. Above 0, a sighting updates the belief
    /// points it covers, each by a gain from its own uncertainty and the sighting's (a filter
    /// per point), so that the map averages many noisy frames instead of taking the last.
    pub observation_sigma_m: f32,
    /// How fast a belief point's uncertainty grows while nobody observes it, m/s: the front's
    /// motion the predictor may miss. Smaller trusts the belief longer (less noise, more lag
    /// behind a front that outruns its forecast). Used only with `observation_sigma_m` above 0.
    pub uncertainty_growth_m_s: f32,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            zone_distance_m: 500.0,
            point_spacing_m: 30.0,
            width_m: 6000.0,
            height_m: 6000.0,
            match_distance_m: 500.0,
            observation_sigma_m: 0.0,
            uncertainty_growth_m_s: 0.3,
        }
    }
}

impl MapConfig {
    /// The first impossible value, if any.
    ///
    /// # Errors
    /// [`Error`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        positive("map.zone_distance_m", self.zone_distance_m)?;
        positive("map.point_spacing_m", self.point_spacing_m)?;
        require(
            "map.zone_distance_m",
            self.zone_distance_m > self.point_spacing_m,
            Problem::MustExceed("map.point_spacing_m"),
        )?;
        positive("map.width_m", self.width_m)?;
        require("map.width_m", self.width_m <= 30_000.0, Problem::OutOfRange("(0, 30000] m"))?;
        positive("map.height_m", self.height_m)?;
        require("map.height_m", self.height_m <= 30_000.0, Problem::OutOfRange("(0, 30000] m"))?;
        positive("map.match_distance_m", self.match_distance_m)?;
        non_negative("map.observation_sigma_m", self.observation_sigma_m)?;
        require(
            "map.observation_sigma_m",
            self.observation_sigma_m <= MAX_OBSERVATION_SIGMA_M,
            Problem::OutOfRange("[0, 1000] m"),
        )?;
        positive("map.uncertainty_growth_m_s", self.uncertainty_growth_m_s)
    }
}

/// How a training pair finds the source of a later front point on the earlier front (§2.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Pairing {
    /// The nearest point of the earlier front.
    #[default]
    Nearest,
    /// The earlier front's point found back along the later point's outward normal.
    Normal,
}

/// What advances the map's unobserved points every Δk (`predictor.kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PredictorKind {
    /// The retrained network (§2.4).
    #[default]
    Network,
    /// Last-displacement extrapolation, no learning: each point moves as it moved from the
    /// belief one span earlier (its nearest point there). Nothing is retrained.
    Extrapolation,
}

/// Predictor timing and retraining schedule (§2.4, Table 1).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PredictorConfig {
    /// What advances the map: the network or last-displacement extrapolation.
    pub kind: PredictorKind,
    /// How far ahead the network predicts (Δp), s.
    pub span_s: u32,
    /// How often the map is advanced and history is sampled (Δk), s.
    pub sample_interval_s: u32,
    /// Training history window (ΔK), s.
    pub history_s: u32,
    /// Times at which a retraining starts, s since ignition, strictly increasing.
    pub retrain_at_s: heapless::Vec<u32, MAX_RETRAIN_TIMES>,
    /// Also retrain whenever this long has passed since the last retraining started, s
    /// (0 = only the schedule and the adaptive trigger, as in the dissertation).
    pub retrain_every_s: u32,
    /// Uniform observation disturbance added to training inputs, up to this radius, m
    /// (0 = off; the dissertation's experiments use 200 m).
    pub training_disturbance_m: f32,
    /// The network's output unit: one unit of output is this displacement over a span, m
    /// (a front spreading at 1 m/s moves 100 m in the default span).
    pub displacement_scale_m: f32,
    /// Training pairs of earlier retrainings are kept this long, s: a UAV sees a few dozen
    /// front points per Δk, too few to train on from one window alone.
    pub pair_memory_s: u32,
    /// Kept pairs top a retraining's own up to this many (newest first); a window with more
    /// pairs of its own trains on those alone (recent pairs predict better).
    pub pair_target: u32,
    /// How a later front point finds its source on the earlier front.
    pub pairing: Pairing,
    /// Farthest a source may lie from its later point, m; farther points make no pair.
    pub pair_search_m: f32,
    /// Also train on points of the later front that were predicted, not observed (the
    /// dissertation's map mixes both; off: only observed points are targets).
    pub train_on_predicted: bool,
    /// Shorten every predicted move to the spread envelope, the longest move measured with
    /// both ends observed ([`crate::predict::Predictor::reach_m`]): left unobserved, a belief
    /// otherwise drifts outward ever faster. It keeps the UAVs on the line, where they meet
    /// head-on more often than the collision term alone keeps apart: fly it with
    /// `cost.give_way_offset_m` (README, "The obstacle guard, the spread envelope and the
    /// give-way shift").
    pub cap_to_observed_spread: bool,
    /// Passes over the training pairs in one retraining (at least).
    pub epochs: u32,
    /// More passes when there are few pairs: a retraining makes at least this many sample
    /// gradients (a young fire's front has few points, and 16 passes over 60 pairs teach a
    /// network nothing).
    pub min_gradients: u32,
    /// Sample gradients averaged per optimiser step.
    pub batch_size: u32,
    /// Adam step size.
    pub learning_rate: f32,
    /// Every this many pairs, one is held back to judge the shadow network (8: 12.5 %).
    pub holdback_every: u32,
    /// A retraining with fewer training pairs than this does not run.
    pub min_pairs: u32,
    /// Retrain when observed points disagree with the predicted belief by more than this on
    /// average (smoothed over folds), m; 0 = never.
    pub adaptive_threshold_m: f32,
    /// Shortest time between the starts of two adaptive retrainings, s.
    pub adaptive_min_interval_s: u32,
}

impl Default for PredictorConfig {
    fn default() -> Self {
        // An array longer than MAX_RETRAIN_TIMES would not compile.
        let retrain_at_s = heapless::Vec::from_array([300, 1000, 2000, 6000, 10_000, 12_000, 16_000]);
        Self {
            kind: PredictorKind::Network,
            span_s: 100,
            sample_interval_s: 10,
            history_s: 100,
            retrain_at_s,
            retrain_every_s: 50,
            training_disturbance_m: 0.0,
            displacement_scale_m: 100.0,
            pair_memory_s: 300,
            pair_target: 256,
            pairing: Pairing::Nearest,
            pair_search_m: 300.0,
            train_on_predicted: false,
            cap_to_observed_spread: true,
            epochs: 8,
            min_gradients: 3000,
            batch_size: 16,
            learning_rate: 3e-3,
            holdback_every: 8,
            min_pairs: 32,
            adaptive_threshold_m: 60.0,
            adaptive_min_interval_s: 600,
        }
    }
}

impl PredictorConfig {
    /// The first impossible value, if any.
    ///
    /// # Errors
    /// [`Error`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        require("predictor.span_s", self.span_s > 0, Problem::MustBePositive)?;
        require("predictor.sample_interval_s", self.sample_interval_s > 0, Problem::MustBePositive)?;
        require(
            "predictor.history_s",
            self.history_s >= self.sample_interval_s,
            Problem::MustNotBeBelow("predictor.sample_interval_s"),
        )?;
        require(
            "predictor.history_s",
            self.history_s.is_multiple_of(self.sample_interval_s),
            Problem::NotAMultipleOf("predictor.sample_interval_s"),
        )?;
        require(
            "predictor.span_s",
            self.span_s.is_multiple_of(self.sample_interval_s),
            Problem::NotAMultipleOf("predictor.sample_interval_s"),
        )?;
        require(
            "predictor.retrain_at_s",
            self.retrain_at_s.windows(2).all(|w| matches!(w, [a, b] if a < b)),
            Problem::NotIncreasing,
        )?;
        non_negative("predictor.training_disturbance_m", self.training_disturbance_m)?;
        require(
            "predictor.history_s",
            self.history_s >= self.span_s,
            Problem::MustNotBeBelow("predictor.span_s"),
        )?;
        positive("predictor.displacement_scale_m", self.displacement_scale_m)?;
        positive("predictor.pair_search_m", self.pair_search_m)?;
        require("predictor.epochs", self.epochs >= 1, Problem::MustBePositive)?;
        require("predictor.batch_size", self.batch_size >= 1, Problem::MustBePositive)?;
        finite("predictor.learning_rate", self.learning_rate)?;
        require(
            "predictor.learning_rate",
            self.learning_rate > 0.0 && self.learning_rate <= 1.0,
            Problem::OutOfRange("(0, 1]"),
        )?;
        require("predictor.holdback_every", self.holdback_every >= 2, Problem::OutOfRange("[2, ∞)"))?;
        require("predictor.min_pairs", self.min_pairs >= 1, Problem::MustBePositive)?;
        non_negative("predictor.adaptive_threshold_m", self.adaptive_threshold_m)
    }
}

/// VFL-FE reduction (chapter 5).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ReduceConfig {
    /// Reduce when the map holds more points than this (§5.3).
    pub trigger_points: u32,
    /// Short lines per ring, S (§5.1).
    pub short_lines: u32,
}

impl Default for ReduceConfig {
    fn default() -> Self {
        Self { trigger_points: 300, short_lines: 100 }
    }
}

impl ReduceConfig {
    fn validate(&self) -> Result<(), Error> {
        require("reduce.trigger_points", self.trigger_points >= 3, Problem::OutOfRange("[3, ∞)"))?;
        require("reduce.short_lines", self.short_lines >= 1, Problem::MustBePositive)
    }
}

/// Literal equation forms, kept selectable to reproduce the dissertation's behaviour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Form {
    /// firetrack's corrected form (docs/architecture.md, "Where the printed equations are not
    /// taken literally").
    #[default]
    Intended,
    /// The equation as printed.
    Literal,
}

/// Tracking-cost weights (eq 26–44).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct CostConfig {
    /// Weight of stages 2..H against stage 1 (α, eq 27–29).
    pub alpha: f32,
    /// Reward constant for observed targets (c in `−c/r`, eq 35).
    pub observed_reward: f32,
    /// Growth per unit of staleness for unobserved targets (ω, eq 36).
    pub staleness_growth: f32,
    /// Time over which the staleness factor grows by `1 + ω`, s.
    pub staleness_unit_s: f32,
    /// Cap on the staleness factor, so no weight overflows `f32`.
    pub staleness_cap: f32,
    /// Peak in-view reward of a stale target (intended form of eq 35): `R·s·ρ/√(r² + ρ²)`,
    /// `s` its staleness share, `ρ` [`stale_reward_radius_m`](Self::stale_reward_radius_m), in
    /// the cost's units (metres of mean distance to unobserved targets).
    pub stale_reward: f32,
    /// Radius ρ of the stale-target reward, about the footprint's size: within it a target is
    /// as good as in view, m.
    pub stale_reward_radius_m: f32,
    /// A target unseen this long earns the full stale reward; one seen more recently earns
    /// its share of it, so a point just seen is worth nothing (intended form), s.
    pub stale_after_s: f32,
    /// Weight of the fire-line term against the mean distance to unobserved targets.
    pub line_weight: f32,
    /// Softness τ of the smooth minimum over fire-line edges, m.
    pub line_softness_m: f32,
    /// ε in the observed-target reward `−c/√(r² + ε²)`, m.
    pub observed_reward_floor_m: f32,
    /// Clearance d₀ kept from remembered obstacles, m.
    pub obstacle_clearance_m: f32,
    /// Minimum separation from teammates (d_s, eq 41), m.
    pub safe_distance_m: f32,
    /// Added to d_s where the collision term starts: the flown track lags the plan and a
    /// teammate's plan is a tick old, so a plan that keeps exactly d_s flies a few metres
    /// inside it (196 m with no margin on `three-zones`), and two UAVs closing head-on at the
    /// 11 m/s minimum need the term to start early enough to turn apart (183 m with 25 m on
    /// `two-zones-original`, 3 UAVs, seed 1; with the stale-fire reward pulling two UAVs to
    /// the same stretch, 178 m with 50 m on seed 9, ≥ 281 m over seeds 1–10 with 100 m), m.
    pub separation_margin_m: f32,
    /// The collision term repels a second time from each teammate's plan moved this far to
    /// the left of the line of sight to it (0 = off): head-on, a repulsion straight back only
    /// slows both UAVs down (or has them dash through); this one turns each to the right of
    /// the line joining them, the two in opposite ways (README), m.
    pub give_way_offset_m: f32,
    /// Collision penalty weight (μ, eq 42).
    pub collision_weight: f32,
    /// A zone no UAV has seen for this long draws the team's nearest UAV to it (0 = never;
    /// the dissertation has no such rule), s.
    pub relocate_after_s: f32,
    /// Obstacle penalty weight (λ, eq 43).
    pub obstacle_weight: f32,
    /// Within this distance of a remembered obstacle, and inside it, a second, steeper
    /// penalty: the clearance term alone prices a stage inside the polygon barely above one at
    /// its edge, so a fast pass through could cost less than a slow turn around it, m.
    pub obstacle_keep_out_m: f32,
    /// Weight of the keep-out penalty (0 = none; the dissertation has none).
    pub obstacle_keep_out_weight: f32,
    /// Weight of the zone with the most unobserved points (w1, eq 39).
    pub zone_weight_max: f32,
    /// Weight of the zones between (wγ, eq 39).
    pub zone_weight_mid: f32,
    /// Weight of the zone with the fewest unobserved points (w2, eq 39).
    pub zone_weight_min: f32,
    /// Fire-line attraction: per-edge excess with a smooth minimum, or eq 34's `2Σr − B_sum`.
    pub fire_line: Form,
    /// Staleness: by time unobserved, or eq 36's `(1+ω)^k` over the horizon index.
    pub staleness: Form,
    /// Obstacles: bounded repulsion, or eq 43's `−λ·Σ dist`.
    pub obstacle: Form,
}

impl Default for CostConfig {
    fn default() -> Self {
        Self {
            alpha: 0.9,
            observed_reward: 1.0,
            staleness_growth: 0.8,
            staleness_unit_s: 100.0,
            staleness_cap: 1.0e6,
            stale_reward: 2400.0,
            stale_reward_radius_m: 300.0,
            stale_after_s: 300.0,
            line_weight: 2.0,
            line_softness_m: 10.0,
            observed_reward_floor_m: 10.0,
            obstacle_clearance_m: 150.0,
            safe_distance_m: 200.0,
            separation_margin_m: 100.0,
            give_way_offset_m: 150.0,
            collision_weight: 10.0,
            relocate_after_s: 600.0,
            obstacle_weight: 50.0,
            obstacle_keep_out_m: 30.0,
            obstacle_keep_out_weight: 5000.0,
            zone_weight_max: 1.5,
            zone_weight_mid: 1.0,
            zone_weight_min: 0.5,
            fire_line: Form::Intended,
            staleness: Form::Intended,
            obstacle: Form::Intended,
        }
    }
}

impl CostConfig {
    fn validate(&self) -> Result<(), Error> {
        finite("cost.alpha", self.alpha)?;
        require("cost.alpha", self.alpha > 0.0 && self.alpha <= 1.0, Problem::OutOfRange("(0, 1]"))?;
        non_negative("cost.observed_reward", self.observed_reward)?;
        non_negative("cost.staleness_growth", self.staleness_growth)?;
        positive("cost.staleness_unit_s", self.staleness_unit_s)?;
        non_negative("cost.stale_reward", self.stale_reward)?;
        positive("cost.stale_reward_radius_m", self.stale_reward_radius_m)?;
        positive("cost.stale_after_s", self.stale_after_s)?;
        positive("cost.line_weight", self.line_weight)?;
        positive("cost.line_softness_m", self.line_softness_m)?;
        positive("cost.observed_reward_floor_m", self.observed_reward_floor_m)?;
        positive("cost.obstacle_clearance_m", self.obstacle_clearance_m)?;
        finite("cost.staleness_cap", self.staleness_cap)?;
        require("cost.staleness_cap", self.staleness_cap >= 1.0, Problem::OutOfRange("[1, f32::MAX]"))?;
        positive("cost.safe_distance_m", self.safe_distance_m)?;
        non_negative("cost.separation_margin_m", self.separation_margin_m)?;
        non_negative("cost.give_way_offset_m", self.give_way_offset_m)?;
        non_negative("cost.collision_weight", self.collision_weight)?;
        non_negative("cost.relocate_after_s", self.relocate_after_s)?;
        non_negative("cost.obstacle_weight", self.obstacle_weight)?;
        non_negative("cost.obstacle_keep_out_m", self.obstacle_keep_out_m)?;
        non_negative("cost.obstacle_keep_out_weight", self.obstacle_keep_out_weight)?;
        non_negative("cost.zone_weight_min", self.zone_weight_min)?;
        finite("cost.zone_weight_mid", self.zone_weight_mid)?;
        finite("cost.zone_weight_max", self.zone_weight_max)?;
        require(
            "cost.zone_weight_mid",
            self.zone_weight_mid > self.zone_weight_min,
            Problem::MustExceed("cost.zone_weight_min"),
        )?;
        require(
            "cost.zone_weight_max",
            self.zone_weight_max > self.zone_weight_mid,
            Problem::MustExceed("cost.zone_weight_mid"),
        )
    }
}

/// Receding-horizon planner bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PlannerConfig {
    /// Horizon H, steps of `uav.dt_s`.
    pub horizon_steps: u32,
    /// Solver iterations per tick (exactly this many in constant-work mode).
    pub iterations: u32,
    /// Line-search cost evaluations per iteration (exactly this many in constant-work mode).
    pub line_search_evaluations: u32,
    /// Constant work (flight) or early exit on convergence (host).
    pub work: Work,
    /// Early exit: stop when an iteration improves the cost by less than this fraction.
    pub tolerance: f32,
}

/// How much work the planner does per tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Work {
    /// Exactly `iterations` iterations of exactly `line_search_evaluations` trial steps:
    /// the step's work depends only on the buffer sizes.
    #[default]
    Constant,
    /// Stop early once converged; at most the constant-work amount.
    EarlyExit,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            horizon_steps: 10,
            iterations: 8,
            line_search_evaluations: 2,
            work: Work::Constant,
            tolerance: 1e-4,
        }
    }
}

impl PlannerConfig {
    fn validate(&self) -> Result<(), Error> {
        require(
            "planner.horizon_steps",
            self.horizon_steps >= 1 && self.horizon_steps as usize <= MAX_HORIZON,
            Problem::OutOfRange("[1, 32]"),
        )?;
        require("planner.iterations", self.iterations >= 1, Problem::MustBePositive)?;
        require(
            "planner.line_search_evaluations",
            (1..=MAX_LINE_SEARCH).contains(&(self.line_search_evaluations as usize)),
            Problem::OutOfRange("[1, 8]"),
        )?;
        require(
            "planner.iterations",
            self.iterations as usize <= MAX_ITERATIONS,
            Problem::OutOfRange("[1, 200]"),
        )?;
        non_negative("planner.tolerance", self.tolerance)
    }
}

/// The local controller that acts when an obstacle enters the footprint (§3.4).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ReflexConfig {
    /// Forward acceleration commanded (negative: slow down), m/s².
    pub accel_m_s2: f32,
    /// Bank angle magnitude, away from the obstacle's side, rad (clamped to the limits).
    pub bank_rad: f32,
}

impl Default for ReflexConfig {
    fn default() -> Self {
        Self { accel_m_s2: -5.0, bank_rad: core::f32::consts::FRAC_PI_4 }
    }
}

impl ReflexConfig {
    fn validate(&self, limits: &Limits) -> Result<(), Error> {
        finite("reflex.accel_m_s2", self.accel_m_s2)?;
        require("reflex.accel_m_s2", self.accel_m_s2 <= 0.0, Problem::MustNotBePositive)?;
        positive("reflex.bank_rad", self.bank_rad)?;
        require(
            "reflex.accel_m_s2",
            self.accel_m_s2 >= limits.accel_min_m_s2,
            Problem::MustNotBeBelow("uav.limits.accel_min_m_s2"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    #[test]
    fn defaults_are_the_dissertations_and_valid() {
        let c = Config::default();
        c.validate().unwrap();
        assert_eq!(c.cost.alpha, 0.9);
        assert_eq!(c.cost.observed_reward, 1.0);
        assert_eq!(c.cost.staleness_growth, 0.8);
        assert_eq!(c.cost.safe_distance_m, 200.0);
        assert_eq!(c.cost.collision_weight, 10.0);
        assert_eq!(c.cost.obstacle_weight, 50.0);
        assert_eq!(c.map.zone_distance_m, 500.0);
        assert_eq!(c.predictor.retrain_at_s.as_slice(), &[300, 1000, 2000, 6000, 10_000, 12_000, 16_000]);
        assert_eq!(
            (c.predictor.history_s, c.predictor.sample_interval_s, c.predictor.span_s),
            (100, 10, 100)
        );
        assert_eq!(c.reduce.trigger_points, 300);
        assert_eq!(c.reduce.short_lines, 100);
        assert_eq!(c.uav.limits, Limits::CHAPTERS_4_5);
        assert_eq!(c.camera, FootprintSpec::DISSERTATION);
        assert_eq!(c.reflex.accel_m_s2, -5.0);
    }

    fn rejects(mutate: impl FnOnce(&mut Config), field: &str, problem: Problem) {
        let mut c = Config::default();
        mutate(&mut c);
        let e = c.validate().unwrap_err();
        assert_eq!((e.field, e.problem), (field, problem));
    }

    #[test]
    fn impossible_values_are_rejected_by_name() {
        rejects(|c| c.uav.limits.speed_min_m_s = -1.0, "uav.limits.speed_min_m_s", Problem::MustBePositive);
        rejects(
            |c| c.uav.limits.accel_max_m_s2 = -1.0,
            "uav.limits.accel_max_m_s2",
            Problem::MustNotBeNegative,
        );
        rejects(|c| c.uav.dt_s = f32::NAN, "uav.dt_s", Problem::NotFinite);
        rejects(
            |c| c.cost.zone_weight_min = c.cost.zone_weight_max,
            "cost.zone_weight_mid",
            Problem::MustExceed("cost.zone_weight_min"),
        );
        rejects(
            |c| c.cost.zone_weight_max = 0.9,
            "cost.zone_weight_max",
            Problem::MustExceed("cost.zone_weight_mid"),
        );
        rejects(|c| c.cost.alpha = 1.5, "cost.alpha", Problem::OutOfRange("(0, 1]"));
        rejects(|c| c.cost.safe_distance_m = 0.0, "cost.safe_distance_m", Problem::MustBePositive);
        rejects(|c| c.cost.collision_weight = -10.0, "cost.collision_weight", Problem::MustNotBeNegative);
        rejects(|c| c.map.zone_distance_m = f32::INFINITY, "map.zone_distance_m", Problem::NotFinite);
        rejects(
            |c| c.predictor.history_s = 95,
            "predictor.history_s",
            Problem::NotAMultipleOf("predictor.sample_interval_s"),
        );
        rejects(
            |c| {
                c.predictor.retrain_at_s.clear();
                c.predictor.retrain_at_s.extend([300, 300]);
            },
            "predictor.retrain_at_s",
            Problem::NotIncreasing,
        );
        rejects(|c| c.planner.horizon_steps = 0, "planner.horizon_steps", Problem::OutOfRange("[1, 32]"));
        rejects(|c| c.planner.horizon_steps = 33, "planner.horizon_steps", Problem::OutOfRange("[1, 32]"));
        rejects(|c| c.reduce.trigger_points = 2, "reduce.trigger_points", Problem::OutOfRange("[3, ∞)"));
        rejects(|c| c.reflex.accel_m_s2 = 1.0, "reflex.accel_m_s2", Problem::MustNotBePositive);
        rejects(
            |c| c.camera = FootprintSpec::Camera { camera: Camera::DJI_PHANTOM_4, altitude_m: -200.0 },
            "camera.altitude_m",
            Problem::MustBePositive,
        );
    }

    #[test]
    fn errors_read_as_sentences() {
        let e = Error { field: "cost.zone_weight_max", problem: Problem::MustExceed("cost.zone_weight_mid") };
        assert_eq!(
            e.to_string(),
            "config field `cost.zone_weight_max` must be greater than `cost.zone_weight_mid`"
        );
    }
}
