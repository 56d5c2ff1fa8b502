//! Prediction accuracy under full observation (chapter 2's setting), the predictor against its
//! baselines: what `firetrack predict-eval` runs.
//!
//! - [`accuracy`]: the burned regions of two fronts compared (eq 15), per zone and in total,
//!   with the Jaccard index and the critical success index on cells.
//! - [`baselines`]: expansion and last-displacement extrapolation as
//!   [`Forecast`]s (persistence is `core`'s [`Persistence`]).
//! - [`Truth`]: the true fire, from an arrival-time raster (a built-in scenario or an `.asc`)
//!   or a fronts CSV, as the front at any Δk.
//! - [`run`]: the replay.
//!
//! # The replay
//!
//! Time runs in ticks of [`Options::tick_s`] (1 s, the tracker's control period) from 0 s (or
//! the first Δk of a fronts file) to the end. Every Δk (`predictor.sample_interval_s`) the
//! belief map is **replaced by the true front** with [`Map::load_front`]: every point observed,
//! none predicted. (A fold with a footprint covering the map would end in the same belief but
//! could refuse a splice where rings merge; the load is exact.) Every tick,
//! [`Predictor::step`] records the history every Δk, starts a retraining when the schedule
//! (`predictor.retrain_at_s`) or the adaptive trigger says so, and runs one slice of at most
//! [`Options::train_budget`] sample gradients (the tracker's budget per tick), so a retraining
//! takes the simulated seconds it would take on board and the flying network changes only
//! when it ends.
//!
//! **Evaluation** as the dissertation does it: the prediction for time `t` is made at
//! `t − Δp` from the true front at `t − Δp`, by the network flying at `t − Δp`: a copy of the
//! belief is advanced by one span ([`Map::advance`], so the §2.4 rules apply: no point moves
//! back toward its zone centre, no ring crosses itself) and its rings are compared with the
//! true front at `t`. The three baselines advance the same copy the same way; expansion and
//! extrapolation are built from the true fronts at `t − 2Δp` and `t − Δp`. Evaluations run
//! every [`Options::eval_every_s`] from [`Options::eval_from_s`] on.
//!
//! **Adaptive retraining** needs the disagreement between observations and the predicted
//! belief, which a belief replaced every Δk never has. The replay gives the predictor the
//! disagreement over one span instead: every Δk, the mean distance from the true front's
//! points to the network's span-ahead prediction made Δp earlier, through
//! [`Predictor::note_fold`] (with at least 3 points, as a fold would).
//!
//! # Panics
//! Never.

pub mod accuracy;
pub mod baselines;
mod error;

pub use error::Error;

use std::collections::VecDeque;
use std::time::Instant;

use firetrack_core::config::{Config, MapConfig, PredictorKind};
use firetrack_core::geometry::Vec2;
use firetrack_core::map::{self, FoldReport, Forecast, Map, Persistence};
use firetrack_core::predict::{End, Outcome, Predictor, Status, Trigger};
use firetrack_core::tracker::TRAIN_BUDGET;
use serde::Serialize;

use crate::fire::contour::{self, Extractor};
use crate::fire::{Front, Raster, Ring};
use accuracy::{Grid, Region, Score};
use baselines::{Expansion, Extrapolation};

/// A front's rings as point lists, m.
type Rings = Vec<Vec<(f64, f64)>>;

/// Fronts of a fronts file within this of a requested time are taken for it, s.
const FRAME_TOLERANCE_S: f64 = 1e-3;

/// The true fire: its front at any time the replay asks for.
#[derive(Clone, Debug)]
pub struct Truth {
    name: String,
    source: Source,
    /// Where the fire is: the mission area's extent the predictor normalises to.
    extent_m: (f64, f64),
    cell_m: f64,
    anchor_m: (f64, f64),
    first_s: f64,
    end_s: f64,
}

#[derive(Clone, Debug)]
enum Source {
    Raster(Box<Extractor>),
    Fronts(Vec<Front>),
}

impl Truth {
    /// Fronts contoured from an arrival-time raster. `horizon_s` is the time up to which the
    /// raster is complete (a scenario's horizon; `None`: its last arrival, rounded up to a
    /// whole 10 s).
    ///
    /// # Errors
    /// [`Error`] naming `name` when the raster cannot be contoured, never burns or starts west
    /// or south of (0, 0) m.
    pub fn from_raster(raster: &Raster, horizon_s: Option<f64>, name: &str) -> Result<Self, Error> {
        let last = raster.last_arrival_s().ok_or_else(|| Error::NeverBurns { name: name.to_owned() })?;
        let end_s = horizon_s.unwrap_or_else(|| (last / 10.0 - 1e-9).ceil() * 10.0).max(last);
        let options = contour::Options { horizon_s: Some(end_s), ..contour::Options::default() };
        let extractor = Extractor::new(raster, &options)
            .map_err(|source| Error::Contour { name: name.to_owned(), source })?;
        let (x0, y0) = raster.origin_m;
        if x0 < 0.0 || y0 < 0.0 {
            return Err(Error::GridOutside { name: name.to_owned(), origin_m: (x0, y0) });
        }
        let extent_m = (x0 + raster.cols as f64 * raster.cell_m, y0 + raster.rows as f64 * raster.cell_m);
        Ok(Self {
            name: name.to_owned(),
            source: Source::Raster(Box::new(extractor)),
            extent_m,
            cell_m: raster.cell_m,
            anchor_m: raster.origin_m,
            first_s: 0.0,
            end_s,
        })
    }

    /// Fronts read from a fronts file (frames in non-decreasing time).
    ///
    /// # Errors
    /// [`Error`] naming `name` when there is no frame with a ring, or the fire lies west or
    /// south of (0, 0) m.
    pub fn from_fronts(fronts: Vec<Front>, name: &str) -> Result<Self, Error> {
        let bounds =
            crate::plot::fronts_bounds(&fronts).ok_or_else(|| Error::NoRing { name: name.to_owned() })?;
        let ((x0, y0), (x1, y1)) = bounds;
        if x0 < 0.0 || y0 < 0.0 {
            return Err(Error::FireOutside { name: name.to_owned(), lo_m: (x0, y0) });
        }
        let (first_s, end_s) = (fronts.first().map_or(0.0, |f| f.t_s), fronts.last().map_or(0.0, |f| f.t_s));
        // The mission area: whole kilometres around the fire, at least the default 6 km.
        let side = |v: f64| ((v * 1.1) / 1000.0).ceil().max(6.0) * 1000.0;
        Ok(Self {
            name: name.to_owned(),
            source: Source::Fronts(fronts),
            extent_m: (side(x1), side(y1)),
            cell_m: 30.0,
            anchor_m: (0.0, 0.0),
            first_s,
            end_s,
        })
    }

    /// The name messages use.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Time of the first front known, s.
    pub fn first_s(&self) -> f64 {
        self.first_s
    }

    /// Time of the last front known, s.
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// East and north extent of the area the fire lies in, from (0, 0), m.
    pub fn extent_m(&self) -> (f64, f64) {
        self.extent_m
    }

    /// The true front at `t_s` and its holes (a fronts file has none).
    ///
    /// # Errors
    /// [`Error::NoFrame`] for a fronts file without a frame at `t_s`.
    pub fn front(&mut self, t_s: f64) -> Result<(Front, Vec<Ring>), Error> {
        let at = self.frame_index(t_s)?;
        match &mut self.source {
            Source::Raster(extractor) => Ok(extractor.front_and_holes(t_s)),
            Source::Fronts(frames) => Ok((frames.get(at).cloned().unwrap_or_default(), Vec::new())),
        }
    }

    /// For a fronts file, the index of the frame at `t_s` (0 for a raster).
    ///
    /// # Errors
    /// [`Error::NoFrame`] naming the file and the time when it has no frame there.
    fn frame_index(&self, t_s: f64) -> Result<usize, Error> {
        let Source::Fronts(frames) = &self.source else { return Ok(0) };
        let at = frames.partition_point(|f| f.t_s < t_s - FRAME_TOLERANCE_S);
        match frames.get(at) {
            Some(f) if (f.t_s - t_s).abs() <= FRAME_TOLERANCE_S => Ok(at),
            _ => Err(Error::NoFrame { name: self.name.clone(), t_s }),
        }
    }

    /// The cell grid the critical success index counts on: the raster's, or 30 m cells
    /// anchored at (0, 0) m, covering both regions.
    pub fn grid(&self, a: &Region, b: &Region) -> Grid {
        Grid::covering(a, b, self.cell_m, self.anchor_m)
    }
}

/// How the replay runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The flight-computer configuration: its `map` and `predictor` sections are used. The
    /// map's extent is widened to the fire's area when that is larger.
    pub config: Config,
    /// Seed of the predictor's network and shuffles.
    pub seed: u64,
    /// Last time replayed, s (`None`: the truth's end).
    pub end_s: Option<f64>,
    /// First evaluation, s.
    pub eval_from_s: u32,
    /// Time between evaluations, s.
    pub eval_every_s: u32,
    /// The control tick: how often the predictor steps (and runs a training slice), s.
    pub tick_s: u32,
    /// Sample gradients per training slice (the tracker's [`TRAIN_BUDGET`]).
    pub train_budget: u32,
    /// How the baselines pair fronts.
    pub baselines: baselines::Options,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            config: Config::default(),
            seed: 1,
            end_s: None,
            eval_from_s: 600,
            eval_every_s: 100,
            tick_s: 1,
            train_budget: TRAIN_BUDGET,
            baselines: baselines::Options::default(),
        }
    }
}

/// One method's score at one evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodScore {
    /// `1 − area(pred Δ true) / area(true)` (eq 15).
    pub accuracy: f64,
    /// `1 − accuracy`: the prediction error of the dissertation's Chart 1.
    pub error: f64,
    /// Area of the symmetric difference, m².
    pub symmetric_difference_m2: f64,
    /// Predicted burned area, m².
    pub predicted_area_m2: f64,
    /// Intersection over union.
    pub jaccard: f64,
    /// Critical success index on cells.
    pub csi: f64,
    /// Cells burned in both, in truth only, in the prediction only.
    pub cells: [u64; 3],
    /// Per true zone: accuracy, true area (m²) and symmetric difference (m²).
    pub zones: Vec<ZoneScore>,
    /// Predicted area overlapping no true zone, m².
    pub unmatched_predicted_m2: f64,
}

/// One true zone's score.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ZoneScore {
    /// `1 − symmetric difference / true area`.
    pub accuracy: f64,
    /// The zone's true area, m².
    pub true_area_m2: f64,
    /// Symmetric difference with the predicted zones matched to it, m².
    pub symmetric_difference_m2: f64,
}

impl From<&Score> for MethodScore {
    fn from(s: &Score) -> Self {
        Self {
            accuracy: s.accuracy,
            error: s.error(),
            symmetric_difference_m2: s.symmetric_difference_m2,
            predicted_area_m2: s.predicted_area_m2,
            jaccard: s.jaccard,
            csi: s.cells.csi,
            cells: [s.cells.hits, s.cells.misses, s.cells.false_alarms],
            zones: s
                .zones
                .iter()
                .map(|z| ZoneScore {
                    accuracy: z.accuracy,
                    true_area_m2: z.true_area_m2,
                    symmetric_difference_m2: z.symmetric_difference_m2,
                })
                .collect(),
            unmatched_predicted_m2: s.unmatched_predicted_m2,
        }
    }
}

/// The four methods' scores at one time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Methods {
    /// The flying network.
    pub nn: MethodScore,
    /// No movement.
    pub persistence: MethodScore,
    /// Constant-rate radial expansion.
    pub expansion: MethodScore,
    /// Last-displacement extrapolation.
    pub extrapolation: MethodScore,
}

/// One evaluation: the predictions for `t_s` made at `t_s − Δp`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// The time predicted, s.
    pub t_s: f64,
    /// The network's accuracy.
    pub accuracy: f64,
    /// Persistence's.
    pub persistence_accuracy: f64,
    /// Constant-rate expansion's.
    pub expansion_accuracy: f64,
    /// Last-displacement extrapolation's.
    pub extrapolation_accuracy: f64,
    /// Fire points the prediction started from (the belief at `t_s − Δp`).
    pub points: usize,
    /// True burned area at `t_s`, m².
    pub true_area_m2: f64,
    /// True zones at `t_s`.
    pub true_zones: usize,
    /// When the flying network's retraining started (`None`: the untrained network).
    pub network_from_s: Option<f64>,
    /// The predictor's smoothed disagreement when the prediction was made (the adaptive
    /// trigger's input: the network's span-ahead miss, mean over the true points), m.
    pub disagreement_m: Option<f64>,
    /// Every score in full.
    pub methods: Methods,
}

/// One retraining.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainRecord {
    /// When it started, s.
    pub t_s: f64,
    /// When it ended, s.
    pub finished_s: f64,
    /// `schedule`, `disagreement` or `manual`.
    pub trigger: String,
    /// The scheduled time, or the disagreement (m) that triggered it.
    pub trigger_value: f64,
    /// `completed`, `too_few_pairs`, `diverged` or `history_overwritten`.
    pub end: String,
    /// Pairs trained on.
    pub pairs: u32,
    /// Pairs held back.
    pub held_back: u32,
    /// The flying network's RMS error on the held-back pairs before, m.
    pub loss_before_m: f32,
    /// The best shadow's, m.
    pub loss_after_m: f32,
    /// The shadow replaced the flying network.
    pub swapped: bool,
    /// Epochs run.
    pub epochs: u32,
    /// Wall time of the predictor steps from its start to its end, ms.
    pub wall_ms: f64,
}

/// Mean errors over the evaluations from [`Summary::from_s`] on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Means {
    /// The network's.
    pub nn: f64,
    /// Persistence's.
    pub persistence: f64,
    /// Expansion's.
    pub expansion: f64,
    /// Extrapolation's.
    pub extrapolation: f64,
}

/// The figures the targets are stated in (docs/architecture.md, "Budgets").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Means are over evaluations from this time on, s.
    pub from_s: f64,
    /// Evaluations averaged.
    pub evaluations: usize,
    /// Mean prediction error (1 − accuracy).
    pub mean_error: Means,
    /// The network's mean error over persistence's (target ≤ 0.3).
    pub nn_over_persistence: f64,
    /// Extrapolation's mean error over persistence's.
    pub extrapolation_over_persistence: f64,
    /// The network's mean error over extrapolation's (the design asks ≤ 0.8; not one of
    /// [`Summary::targets_met`]'s).
    pub nn_over_extrapolation: f64,
    /// The network's accuracy at 2000 s (target ≥ 0.95), if evaluated.
    pub nn_accuracy_at_2000_s: Option<f64>,
    /// The network's lowest accuracy from 3000 s on (target ≥ 0.97), if evaluated.
    pub nn_min_accuracy_from_3000_s: Option<f64>,
    /// Every target met.
    pub targets_met: bool,
}

/// What the replay found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The fire.
    pub fire: String,
    /// Seed of the predictor.
    pub seed: u64,
    /// What the predictor forecasts with (`predictor.kind`): the network, or the on-board
    /// last-displacement extrapolation (its figures are then the `nn` ones).
    pub predictor: PredictorKind,
    /// Δp, s.
    pub span_s: u32,
    /// Δk, s.
    pub sample_interval_s: u32,
    /// Replayed up to, s.
    pub end_s: f64,
    /// The mission area the predictor normalised to, m.
    pub map_extent_m: (f32, f32),
    /// True fronts whose rings the map refused (dropped from the belief) or thinned.
    pub fronts_degraded: usize,
    /// Every evaluation.
    pub evaluations: Vec<Evaluation>,
    /// Every retraining that ended.
    pub train: Vec<TrainRecord>,
    /// The target figures.
    pub summary: Summary,
}

/// A front's rings as the map takes them.
fn map_rings(front: &Front) -> Vec<Vec<Vec2>> {
    front
        .rings
        .iter()
        .map(|r| r.points_m.iter().map(|&(x, y)| Vec2::new(x as f32, y as f32)).collect())
        .collect()
}

/// Loads `front` into `map`; rings the map refuses are dropped (largest rings first, at most
/// [`map::MAX_RINGS`]). True when anything was dropped or thinned.
fn load(map: &mut Map, t_s: f64, front: &Front) -> bool {
    let rings = map_rings(front);
    let all: Vec<&[Vec2]> = rings.iter().map(Vec::as_slice).collect();
    match map.load_front(t_s as f32, &all) {
        Ok(report) => report.reduced,
        Err(_) => {
            let mut kept: Vec<&[Vec2]> = Vec::new();
            for ring in all.iter().take(map::MAX_RINGS) {
                let mut trial = kept.clone();
                trial.push(ring);
                if map.load_front(t_s as f32, &trial).is_ok() {
                    kept = trial;
                }
            }
            // The last successful trial is loaded; reload it when the last ring failed.
            let _ = map.load_front(t_s as f32, &kept);
            true
        }
    }
}

/// A map's rings as point lists, m.
pub(crate) fn belief_rings<const N: usize>(map: &Map<N>) -> Rings {
    map.rings()
        .map(|r| r.iter().map(|p| (f64::from(p.position.x), f64::from(p.position.y))).collect())
        .collect()
}

/// The belief advanced by one span with `forecast`: a copy of `map`, so `map` is untouched.
fn predict(map: &Map, forecast: &dyn Forecast, to_s: f64) -> Rings {
    let mut copy = map.clone();
    match copy.advance(forecast, to_s as f32) {
        Ok(_) => belief_rings(&copy),
        Err(_) => belief_rings(map),
    }
}

/// `rings`, the front at `t_s`, loaded into a belief map of `config` and advanced to `to_s`
/// by `forecast` with [`Map::advance`] (every point moves by its forecast's share of the span,
/// none back toward its zone's centre, no ring crossing itself): how the replay applies the
/// network and the baselines alike.
///
/// # Errors
/// The map's refusal (a bad configuration, a ring that is not simple and counter-clockwise,
/// more than [`map::MAX_RINGS`] rings, a bad span or time): [`Error::Config`] or
/// [`Error::Map`].
pub fn advance_front(
    config: &MapConfig,
    rings: &[Ring],
    t_s: f64,
    forecast: &dyn Forecast,
    to_s: f64,
) -> Result<Vec<Ring>, Error> {
    let mut m: Box<Map> = Box::new(Map::new(config).map_err(Error::Config)?);
    let points = map_rings(&Front { t_s, rings: rings.to_vec() });
    let all: Vec<&[Vec2]> = points.iter().map(Vec::as_slice).collect();
    m.load_front(t_s as f32, &all).map_err(Error::Map)?;
    m.advance(forecast, to_s as f32).map_err(Error::Map)?;
    Ok(belief_rings(&m).into_iter().map(Ring::new).collect())
}

/// The burned region of a front's point lists.
pub(crate) fn region(rings: &[Vec<(f64, f64)>]) -> Region {
    Region::from_point_rings(rings.iter().map(Vec::as_slice))
}

struct Pending {
    t_s: f64,
    points: usize,
    network_from_s: Option<f64>,
    disagreement_m: Option<f64>,
    nn: Rings,
    persistence: Rings,
    expansion: Rings,
    extrapolation: Rings,
}

fn trigger_text(t: Trigger) -> (String, f64) {
    match t {
        Trigger::Schedule { at_s } => ("schedule".to_owned(), f64::from(at_s)),
        Trigger::Disagreement { error_m } => ("disagreement".to_owned(), f64::from(error_m)),
        Trigger::Periodic { every_s } => ("periodic".to_owned(), f64::from(every_s)),
        Trigger::Manual => ("manual".to_owned(), 0.0),
    }
}

fn end_text(e: End) -> String {
    match e {
        End::Completed => "completed",
        End::TooFewPairs => "too_few_pairs",
        End::Diverged => "diverged",
        End::HistoryOverwritten => "history_overwritten",
    }
    .to_owned()
}

fn train_record(o: &Outcome, finished_s: f64, wall_ms: f64) -> TrainRecord {
    let (trigger, trigger_value) = trigger_text(o.trigger);
    TrainRecord {
        t_s: f64::from(o.started_s),
        finished_s,
        trigger,
        trigger_value,
        end: end_text(o.end),
        pairs: o.pairs,
        held_back: o.held_back,
        loss_before_m: o.flying_error_m,
        loss_after_m: o.shadow_error_m,
        swapped: o.swapped,
        epochs: o.epochs,
        wall_ms,
    }
}

/// What a replay of a truth with given options will do, once both are known to be good.
struct Plan {
    /// The map's configuration, widened to the fire's area.
    mc: MapConfig,
    /// Δk and Δp, s.
    dk: u64,
    span: u64,
    /// First and last tick, s.
    start: u64,
    end: u64,
}

/// The last whole second the predictor's `f32` clock holds exactly (2²⁴ s, 194 days): a
/// replay beyond it would score fronts at times the predictor cannot tell apart.
pub const MAX_TIME_S: f64 = 16_777_216.0;

/// Checks, before anything runs, that `truth` can be replayed with `options` and scored in
/// bounded time: the configuration, the tick, at most [`crate::sim::MAX_TICKS`] ticks (the
/// rule `simulate` keeps), times the predictor's clock holds, and for a fronts file a frame at
/// every Δk. [`run`] checks the same; a caller checks first to make its outputs only for a
/// replay that will run.
///
/// # Errors
/// As [`run`]: an [`Error`] naming the field, the fire or the time.
pub fn check(truth: &Truth, options: &Options) -> Result<(), Error> {
    plan(truth, options).map(|_| ())
}

fn plan(truth: &Truth, options: &Options) -> Result<Plan, Error> {
    let pc = &options.config.predictor;
    pc.validate().map_err(Error::Config)?;
    let (extent_x, extent_y) = truth.extent_m();
    let mc = MapConfig {
        width_m: options.config.map.width_m.max(extent_x as f32),
        height_m: options.config.map.height_m.max(extent_y as f32),
        ..options.config.map
    };
    mc.validate().map_err(Error::Config)?;
    if options.tick_s == 0 || options.eval_every_s == 0 {
        return Err(Error::ZeroInterval);
    }
    let dk = u64::from(pc.sample_interval_s);
    let span = u64::from(pc.span_s);
    if !dk.is_multiple_of(u64::from(options.tick_s)) {
        return Err(Error::TickMismatch { dk_s: dk, tick_s: options.tick_s });
    }
    let end_s = options.end_s.unwrap_or(truth.end_s()).min(truth.end_s());
    let start = ((truth.first_s().max(0.0) / dk as f64 - 1e-9).ceil() as u64).saturating_mul(dk);
    let start_s = start as f64;
    let name = || truth.name().to_owned();
    if end_s < start_s {
        return Err(Error::EndBeforeStart { name: name(), end_s, start_s });
    }
    let tick_s = f64::from(options.tick_s);
    if !crate::sim::ticks_within_limit(start_s, end_s, tick_s) {
        return Err(Error::TooManyTicks { name: name(), start_s, end_s, tick_s });
    }
    if end_s > MAX_TIME_S {
        return Err(Error::BeyondClock { name: name(), end_s });
    }
    let end = end_s.floor() as u64;
    if let Source::Fronts(_) = truth.source {
        let mut t = start;
        while t <= end {
            truth.frame_index(t as f64)?;
            t += dk;
        }
    }
    Ok(Plan { mc, dk, span, start, end })
}

/// Replays `truth` under full observation and evaluates the predictor and the baselines: see
/// the [module](self) docs. `progress` is told of each retraining as it ends.
///
/// # Errors
/// [`Error`], one line: a bad configuration (naming the field), a replay longer than
/// [`crate::sim::MAX_TICKS`] ticks or past [`MAX_TIME_S`], a fronts file without a frame at a
/// Δk, an end before the first front (all found by [`check`] before the replay starts).
pub fn run(
    truth: &mut Truth,
    options: &Options,
    mut progress: impl FnMut(&TrainRecord),
) -> Result<Report, Error> {
    let Plan { mc, dk, span, start, end } = plan(truth, options)?;
    let pc = &options.config.predictor;

    let mut predictor: Box<Predictor> =
        Box::new(Predictor::new(pc, &mc, options.seed).map_err(Error::Predictor)?);
    let mut belief: Box<Map> = Box::new(Map::new(&mc).map_err(Error::Config)?);
    let persistence = Persistence { span_s: pc.span_s as f32 };
    // Fronts of the last span, oldest first: (time, front).
    let mut recent: VecDeque<(u64, Front)> = VecDeque::new();
    // Span-ahead network predictions for the disagreement: (target time, rings).
    let mut ahead: VecDeque<(u64, Rings)> = VecDeque::new();
    let mut pending: VecDeque<Pending> = VecDeque::new();
    let mut evaluations = Vec::new();
    let mut train = Vec::new();
    let mut training_wall_s = 0.0;
    let mut network_from_s: Option<f64> = None;
    let mut fronts_degraded = 0;

    let mut t = start;
    while t <= end {
        let at_sample = (t - start).is_multiple_of(dk);
        if at_sample {
            let (front, holes) = truth.front(t as f64)?;
            // Due evaluations: the predictions made a span ago against this front.
            while pending.front().is_some_and(|p| p.t_s <= t as f64) {
                let Some(p) = pending.pop_front() else { break };
                if (p.t_s - t as f64).abs() < 0.5 {
                    evaluations.push(evaluate(truth, &front, &holes, p));
                }
            }
            note_disagreement(&mut predictor, &mut ahead, &front, t);
            if load(&mut belief, t as f64, &front) {
                fronts_degraded += 1;
            }
            recent.push_back((t, front));
            while recent.front().is_some_and(|(at, _)| *at + span < t) {
                recent.pop_front();
            }
        }

        let clock = Instant::now();
        let was_training = predictor.is_training();
        let step = predictor.step(t as f32, &belief, options.train_budget).map_err(Error::Step)?;
        if was_training || step.started.is_some() || predictor.is_training() {
            training_wall_s += clock.elapsed().as_secs_f64();
        }
        if let Status::Finished(outcome) = step.slice.status {
            if outcome.swapped {
                network_from_s = Some(f64::from(outcome.started_s));
            }
            let record = train_record(&outcome, t as f64, training_wall_s * 1e3);
            progress(&record);
            train.push(record);
            training_wall_s = 0.0;
        }

        if at_sample && !belief.is_empty() {
            let target = t + span;
            if target <= end {
                ahead.push_back((target, predict(&belief, &predictor.forecaster(t as f32), target as f64)));
            }
            let eval_due = target >= u64::from(options.eval_from_s)
                && (target - u64::from(options.eval_from_s)).is_multiple_of(u64::from(options.eval_every_s))
                && target <= end;
            if eval_due {
                let nn = ahead.back().map(|(_, r)| r.clone()).unwrap_or_default();
                let now = recent.back().map(|(_, f)| f.rings.clone()).unwrap_or_default();
                // The front one span back, or the oldest kept while the replay is younger.
                let (then_s, then) =
                    recent.front().map(|(at, f)| (*at, f.rings.clone())).unwrap_or((t, now.clone()));
                let dt = (t - then_s) as f64;
                let span_s = pc.span_s as f32;
                let expansion = Expansion::new(&then, &now, dt, span_s, &options.baselines);
                let extrapolation = Extrapolation::new(&then, &now, dt, span_s, &options.baselines);
                pending.push_back(Pending {
                    t_s: target as f64,
                    points: belief.len(),
                    network_from_s,
                    disagreement_m: predictor.disagreement_m().map(f64::from),
                    nn,
                    persistence: predict(&belief, &persistence, target as f64),
                    expansion: predict(&belief, &expansion, target as f64),
                    extrapolation: predict(&belief, &extrapolation, target as f64),
                });
            }
        }
        t += u64::from(options.tick_s);
    }

    let summary = summarise(&evaluations);
    Ok(Report {
        fire: truth.name().to_owned(),
        seed: options.seed,
        predictor: pc.kind,
        span_s: pc.span_s,
        sample_interval_s: pc.sample_interval_s,
        end_s: end as f64,
        map_extent_m: (mc.width_m, mc.height_m),
        fronts_degraded,
        evaluations,
        train,
        summary,
    })
}

/// The adaptive trigger's disagreement: the front at `t` against the span-ahead prediction
/// made for `t`, given to the predictor as a fold would give it; older predictions dropped.
fn note_disagreement(predictor: &mut Predictor, ahead: &mut VecDeque<(u64, Rings)>, front: &Front, t: u64) {
    while ahead.front().is_some_and(|(at, _)| *at < t) {
        ahead.pop_front();
    }
    if let Some((at, rings)) = ahead.front()
        && *at == t
    {
        let predicted: Vec<Ring> = rings.iter().map(|r| Ring::new(r.clone())).collect();
        let (sum, max, count) = baselines::distances(&front.rings, &predicted);
        let report = FoldReport {
            disagreement_sum_m: sum as f32,
            disagreement_max_m: max as f32,
            disagreement_count: count,
            ..FoldReport::default()
        };
        predictor.note_fold(&report);
        ahead.pop_front();
    }
}

fn evaluate(truth: &Truth, front: &Front, holes: &[Ring], p: Pending) -> Evaluation {
    let true_region = Region::from_rings(&front.rings, holes);
    let score = |rings: &[Vec<(f64, f64)>]| {
        let r = region(rings);
        let grid = truth.grid(&r, &true_region);
        MethodScore::from(&accuracy::compare(&r, &true_region, &grid))
    };
    let methods = Methods {
        nn: score(&p.nn),
        persistence: score(&p.persistence),
        expansion: score(&p.expansion),
        extrapolation: score(&p.extrapolation),
    };
    Evaluation {
        t_s: p.t_s,
        accuracy: methods.nn.accuracy,
        persistence_accuracy: methods.persistence.accuracy,
        expansion_accuracy: methods.expansion.accuracy,
        extrapolation_accuracy: methods.extrapolation.accuracy,
        points: p.points,
        true_area_m2: true_region.area_m2(),
        true_zones: true_region.zones().len(),
        network_from_s: p.network_from_s,
        disagreement_m: p.disagreement_m,
        methods,
    }
}

/// Means from 2000 s on, and the target figures.
pub fn summarise(evaluations: &[Evaluation]) -> Summary {
    const FROM_S: f64 = 2000.0;
    let used: Vec<&Evaluation> = evaluations.iter().filter(|e| e.t_s >= FROM_S - 0.5).collect();
    let mean = |f: &dyn Fn(&Evaluation) -> f64| {
        if used.is_empty() { f64::NAN } else { used.iter().map(|e| f(e)).sum::<f64>() / used.len() as f64 }
    };
    let mean_error = Means {
        nn: mean(&|e| 1.0 - e.accuracy),
        persistence: mean(&|e| 1.0 - e.persistence_accuracy),
        expansion: mean(&|e| 1.0 - e.expansion_accuracy),
        extrapolation: mean(&|e| 1.0 - e.extrapolation_accuracy),
    };
    let at_2000 = evaluations.iter().find(|e| (e.t_s - 2000.0).abs() < 0.5).map(|e| e.accuracy);
    let from_3000: Vec<f64> = evaluations.iter().filter(|e| e.t_s >= 2999.5).map(|e| e.accuracy).collect();
    let min_3000 = from_3000.iter().copied().reduce(f64::min);
    let nn_over_persistence = mean_error.nn / mean_error.persistence;
    let targets_met = at_2000.is_some_and(|a| a >= 0.95)
        && min_3000.is_some_and(|a| a >= 0.97)
        && nn_over_persistence <= 0.3;
    Summary {
        from_s: FROM_S,
        evaluations: used.len(),
        extrapolation_over_persistence: mean_error.extrapolation / mean_error.persistence,
        nn_over_extrapolation: mean_error.nn / mean_error.extrapolation,
        mean_error,
        nn_over_persistence,
        nn_accuracy_at_2000_s: at_2000,
        nn_min_accuracy_from_3000_s: min_3000,
        targets_met,
    }
}
