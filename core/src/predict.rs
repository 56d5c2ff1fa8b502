//! The fire-spread predictor and its on-board retraining (chapter 2, §2.4, Table 1).
//!
//! A [`Predictor`] owns three networks of the dissertation's shape ([`nn::Net`]): the *flying*
//! one that advances the map, a *shadow* one being trained, and the best shadow seen so far.
//! Training never touches the flying network; when a retraining ends, its best shadow replaces
//! the flying network only if it predicts the held-back pairs better (double buffering).
//!
//! - **Model.** A fire point's position in, its position one span Δp later out, as
//!   `p + s·net((p − c)/r)`: the input is the point in its zone's [`Frame`] (centre `c`, RMS
//!   radius `r`), the output a displacement in units of `s` (`predictor.displacement_scale_m`).
//!   Spread depends on which way the front faces far more than on where it is, so in zone
//!   frames every zone, small or large, looks alike, and a fire a tenth of the mission area
//!   still spans the network's input range (normalised to the mission area, the network did
//!   no better than persistence on `three-zones`). A fresh network outputs zero: persistence.
//! - **History.** Every Δk (`predictor.sample_interval_s`) [`Predictor::record`] keeps a
//!   quantised snapshot of the map (positions on a 16-bit grid over the mission area, 0.09 m
//!   for 6 km; whether each point was observed during the last Δk). ΔK/Δk + 1 snapshots cover
//!   the window ΔK (`predictor.history_s`).
//! - **Pairs.** Each observed point of a later front (every snapshot τ of the window with a
//!   snapshot at τ − Δp) is paired with its source on the front Δp earlier: the nearest point
//!   of that front, or the one back along the later point's outward normal
//!   (`predictor.pairing`), refined onto the front's edges; sources farther than
//!   `predictor.pair_search_m` make no pair; the input is the source in the frame of its
//!   ring on the earlier front. Inputs may be disturbed uniformly within
//!   `predictor.training_disturbance_m`. One pair in `predictor.holdback_every` is held back
//!   (flagged when made). Pairs of the last `predictor.pair_memory_s` top a retraining's own
//!   up to `predictor.pair_target` (a UAV sees ~20 front points per Δk, too few alone).
//! - **Training.** Adam on `½‖net(x) − t‖²` over shuffled mini-batches for
//!   `predictor.epochs` passes, more when needed for `predictor.min_gradients`; after every
//!   pass the shadow is scored on the held-back pairs and the best kept. Samples go through
//!   the network [`LANES`] at a time, with the same bits as one at a time.
//!   [`Predictor::train_slice`] does a bounded slice of this work, so one retraining spreads
//!   across control ticks.
//! - **Schedule.** A retraining starts at each `predictor.retrain_at_s` time (deferred until
//!   the history holds a span), every `predictor.retrain_every_s`, and adaptively when the
//!   folds' smoothed disagreement between observed points and the predicted belief exceeds
//!   `predictor.adaptive_threshold_m`.
//!
//! One tick of the tracker: fold observations into the map, then [`Predictor::step`] (records
//! a snapshot every Δk — *before* the map is advanced, so that the snapshot still knows which
//! points were observed — starts a due retraining and runs one slice), then
//! [`Map::advance`](crate::map::Map::advance) with [`Predictor::flying`] every Δk.
//!
//! # Memory
//! `size_of::<Predictor<1024, 11, 1024>>()`: history 11 × 5136 bytes, pairs 1024 × 24, shuffle
//! order 1024 × 2, three models and the gradient 4 × 4168, Adam 2 × 4168, a spatial hash for
//! the earlier front 2·1024 + 2·1024 bytes, its rings' frame sums 64 × 24, the lane trace
//! 3200, and a few scalars: 121 056 bytes on x86-64 in all (printed by `benches/benches/predictor.rs`). No heap.
//!
//! # Panics
//! Never.

#[cfg(test)]
use crate::config;
use crate::config::{MapConfig, Pairing, PredictorConfig};
use crate::geometry::Vec2;
use crate::map::{self, FoldReport, Forecast, Frame, FrameSum, MAX_RINGS, Map};
use crate::math;
use crate::nn::{self, Adam, FixedMlp, LANES, Net, SplitMix64, TraceLanes};

/// Work units a slice's budget counts in: one sample-gradient evaluation (forward and
/// backward through [`Net`], about 4 500 flops) is [`UNIT`] ticks; one source search of a
/// training pair 1 tick, one held-back forward pass 3 ticks, filing 8 points of a front in the
/// spatial hash 1 tick, 16 swaps of a shuffle 1 tick.
pub const UNIT: u32 = 8;

/// Buckets of the spatial hash over the earlier front.
const BUCKETS: usize = 1024;
const NIL: u16 = u16::MAX;
const OBSERVED: u8 = 1;
/// Weight of a new fold's disagreement in the smoothed one.
const DISAGREEMENT_GAIN: f32 = 0.25;
/// Folds with fewer compared points do not move the smoothed disagreement.
const MIN_DISAGREEMENT_POINTS: u32 = 3;

/// Why the predictor refused a call. Its state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// `now_s` is NaN or infinite.
    NonFiniteTime,
    /// `now_s` is earlier than the previous call's.
    TimeWentBackwards,
    /// A retraining is already running.
    Busy,
    /// The history holds no front one span before the latest snapshot.
    NotEnoughHistory,
    /// The history window needs more snapshots than the predictor holds (`S`).
    HistoryCapacity,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFiniteTime => "predictor: time is not finite",
            Self::TimeWentBackwards => "predictor: time is earlier than the previous call's",
            Self::Busy => "predictor: a retraining is already running",
            Self::NotEnoughHistory => "predictor: no front one span before the latest snapshot",
            Self::HistoryCapacity => "predictor: the history window needs more snapshots than it holds",
        })
    }
}

impl core::error::Error for Error {}

/// A network with its output unit: a [`Forecast`] of one span. A point `p` of a zone with
/// frame `f` moves to `p + s·net((p − c)/r)`: the input is the point in its zone's frame
/// ([`Frame::input`]), the output a displacement in units of `s`
/// (`predictor.displacement_scale_m`), shortened to `reach_m` when longer. A fresh network
/// outputs zero: persistence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// The network.
    pub net: Net,
    /// Displacement per output unit, m.
    pub scale_m: f32,
    /// The span it predicts, s.
    pub span_s: f32,
    /// Farthest a point moves in one span, m: the spread envelope ([`Predictor::reach_m`]).
    /// Infinite until a spread has been measured.
    pub reach_m: f32,
}

impl Model {
    /// The same model in Q16.16 ([`FixedModel`]).
    pub fn fixed(&self) -> FixedModel {
        FixedModel {
            net: FixedMlp::from_f32(&self.net),
            scale_q: nn::to_q(self.scale_m),
            span_s: self.span_s,
            reach_q: if self.reach_m.is_finite() { i64::from(nn::to_q(self.reach_m)) } else { i64::MAX },
        }
    }

    /// Network target for a move from `from` to `to`.
    #[inline]
    fn target(&self, from: Vec2, to: Vec2) -> [f32; 2] {
        let d = (to - from) * (1.0 / self.scale_m);
        [d.x, d.y]
    }

    /// Position one span after `p` given the network's output `y`: the displacement, no
    /// longer than `reach_m`. (A non-finite one stays so: the map refuses the move.)
    #[inline]
    fn output(&self, p: Vec2, y: [f32; 2]) -> Vec2 {
        let [dx, dy] = y;
        let d = Vec2::new(dx, dy) * self.scale_m;
        let len_sq = d.norm_sq();
        if len_sq > self.reach_m * self.reach_m { p + d * (self.reach_m / math::sqrt(len_sq)) } else { p + d }
    }
}

impl Forecast for Model {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    #[inline]
    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2 {
        self.output(p, self.net.forward(&frame.input(p)))
    }

    /// [`LANES`] points at a time through [`nn::Mlp::forward_lanes`]: the same bits as
    /// [`Forecast::forecast`], several times faster.
    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        // Frame::input's reciprocal, once: the same operations, so the same bits.
        let inv = 1.0 / frame.radius_m;
        for chunk in points.chunks_mut(LANES) {
            let mut x = [[0.0; LANES]; 2];
            let [xs, ys] = &mut x;
            for ((p, a), b) in chunk.iter().zip(xs.iter_mut()).zip(ys.iter_mut()) {
                let u = (*p - frame.centre) * inv;
                [*a, *b] = [u.x, u.y];
            }
            let [yx, yy] = self.net.forward_lanes(&x);
            for ((p, dx), dy) in chunk.iter_mut().zip(yx).zip(yy) {
                *p = self.output(*p, [dx, dy]);
            }
        }
    }
}

/// A [`Model`] in Q16.16: positions in metres as Q16.16 (±32 km), the frame in integers (a
/// Q16.32 reciprocal of the radius), the network in [`FixedMlp`]. Its gap to the `f32` model
/// is tested on a trained network over a realistic front (≤ 0.5 m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedModel {
    net: FixedMlp,
    scale_q: i32,
    span_s: f32,
    /// [`Model::reach_m`] in Q16.16 m (`i64::MAX` for none).
    reach_q: i64,
}

/// A [`Frame`] in integers for [`FixedModel::forecast_q`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedFrame {
    /// The centre, Q16.16 m.
    pub centre_q: [i32; 2],
    /// 2³² / radius, radius in metres.
    pub inv_radius_q32: i64,
}

impl FixedFrame {
    /// The frame in integers: the radius rounded to Q16.16, its reciprocal by integer division.
    pub fn new(frame: &Frame) -> Self {
        let r_q = i64::from(nn::to_q(frame.radius_m)).max(1);
        Self {
            centre_q: [nn::to_q(frame.centre.x), nn::to_q(frame.centre.y)],
            inv_radius_q32: (1i64 << 48) / r_q,
        }
    }
}

impl FixedModel {
    /// Position one span after `p` of the zone `frame`, both in Q16.16 metres, integers only.
    pub fn forecast_q(&self, frame: &FixedFrame, p: [i32; 2]) -> [i32; 2] {
        let u = [0, 1].map(|k| {
            let (pk, ck) = (p.get(k).copied().unwrap_or(0), frame.centre_q.get(k).copied().unwrap_or(0));
            let d = i64::from(pk) - i64::from(ck);
            let u = d.saturating_mul(frame.inv_radius_q32).saturating_add(1 << 31) >> 32;
            u.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
        });
        let y = self.net.forward(&u);
        let mut d = [0, 1].map(|k| {
            let yk = i64::from(y.get(k).copied().unwrap_or(0));
            yk.saturating_mul(i64::from(self.scale_q)).saturating_add(1 << 15) >> 16
        });
        // Shorten to the reach: d·reach/|d|, |d| by an integer square root.
        let len_sq = d.iter().map(|&dk| i128::from(dk) * i128::from(dk)).sum::<i128>();
        let reach = i128::from(self.reach_q);
        if len_sq > reach.saturating_mul(reach) {
            let len = (len_sq as u128).isqrt() as i128;
            for dk in &mut d {
                *dk = (i128::from(*dk) * reach / len.max(1)) as i64;
            }
        }
        [0, 1].map(|k| {
            let dk = d.get(k).copied().unwrap_or(0);
            let out = i64::from(p.get(k).copied().unwrap_or(0)).saturating_add(dk);
            out.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
        })
    }
}

impl Forecast for FixedModel {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2 {
        let [x, y] = self.forecast_q(&FixedFrame::new(frame), [nn::to_q(p.x), nn::to_q(p.y)]);
        Vec2::new(nn::from_q(x), nn::from_q(y))
    }

    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        let frame = FixedFrame::new(frame);
        for p in points {
            let [x, y] = self.forecast_q(&frame, [nn::to_q(p.x), nn::to_q(p.y)]);
            *p = Vec2::new(nn::from_q(x), nn::from_q(y));
        }
    }
}

/// A training pair in network units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pair {
    /// Source position in its zone's frame (disturbed when configured).
    pub input: [f32; 2],
    /// Displacement to the later point, in output units.
    pub target: [f32; 2],
    /// Time of the later front, s.
    pub t_s: f32,
    /// Held back to judge networks, never trained on.
    pub held: bool,
}

/// Why a retraining started.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trigger {
    /// A scheduled time, s.
    Schedule {
        /// The `predictor.retrain_at_s` entry.
        at_s: u32,
    },
    /// The smoothed disagreement exceeded the threshold.
    Disagreement {
        /// The smoothed disagreement, m.
        error_m: f32,
    },
    /// `predictor.retrain_every_s` had passed since the last retraining started.
    Periodic {
        /// The period, s.
        every_s: u32,
    },
    /// [`Predictor::start_retrain`] was called directly.
    Manual,
}

/// How a retraining ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// All epochs ran.
    Completed,
    /// Fewer training pairs than `predictor.min_pairs`: nothing trained.
    TooFewPairs,
    /// A gradient or loss became non-finite: training stopped, the best shadow so far is judged.
    Diverged,
    /// A snapshot the pairs came from was overwritten before the pairs were built.
    HistoryOverwritten,
}

/// The result of one retraining.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Why it ran.
    pub trigger: Trigger,
    /// When it started, s.
    pub started_s: f32,
    /// How it ended.
    pub end: End,
    /// Pairs trained on.
    pub pairs: u32,
    /// Pairs held back.
    pub held_back: u32,
    /// Mean prediction error of the flying network on the held-back pairs, m.
    pub flying_error_m: f32,
    /// The same for the best shadow, m.
    pub shadow_error_m: f32,
    /// The best shadow replaced the flying network.
    pub swapped: bool,
    /// Epochs completed.
    pub epochs: u32,
}

/// What the retraining is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// No retraining.
    Idle,
    /// Building training pairs from the history.
    Pairing,
    /// Scoring the flying network on the held-back pairs.
    Baseline,
    /// Training, in this epoch.
    Training {
        /// Current epoch, from 0.
        epoch: u32,
    },
    /// This slice ended the retraining.
    Finished(Outcome),
}

/// What one [`Predictor::train_slice`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// Sample-gradient evaluations done.
    pub gradients: u32,
    /// Work done, in ticks ([`UNIT`] per sample gradient).
    pub ticks: u32,
    /// Where the retraining stands.
    pub status: Status,
}

/// What one [`Predictor::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// A history snapshot was taken.
    pub sampled: bool,
    /// A retraining started.
    pub started: Option<Trigger>,
    /// The training slice.
    pub slice: Slice,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Idle,
    /// Pairs from window entry `window`; `grid` once the earlier front is filed, `cursor`
    /// into the later snapshot.
    Pairing {
        window: usize,
        filed: usize,
        cursor: usize,
    },
    Baseline {
        cursor: usize,
        sum: f32,
    },
    Shuffle {
        epoch: u32,
        done: usize,
    },
    Train {
        epoch: u32,
        cursor: usize,
        in_batch: u32,
    },
    Validate {
        epoch: u32,
        cursor: usize,
        sum: f32,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Job {
    trigger: Trigger,
    started_s: f32,
    /// (later slot, earlier slot, later seq, earlier seq) per window entry.
    window: [(usize, usize, u32, u32); MAX_WINDOW],
    windows: usize,
    stride: usize,
    candidate: usize,
    flying_loss: f32,
    best_loss: f32,
    epochs_done: u32,
    /// Passes this retraining makes (set once the pairs are built).
    epochs: u32,
    /// Longest move of a pair observed at both ends, m (`None`: no such pair).
    reach_m: Option<f32>,
}

/// Most (later, earlier) snapshot pairs in one window.
const MAX_WINDOW: usize = 32;

#[derive(Clone, Debug)]
struct Snapshot<const N: usize> {
    t_s: f32,
    seq: u32,
    len: usize,
    x: [u16; N],
    y: [u16; N],
    flags: [u8; N],
    /// (start, end) of each ring.
    rings: heapless::Vec<(u16, u16), { map::MAX_RINGS }>,
}

/// The fire-spread predictor: see the [module](self) docs. `N` is the map's capacity, `S` the
/// history snapshots (ΔK/Δk + 1 are needed), `P` the training pairs kept.
///
/// # Errors
/// [`Error`] for a refused call (state unchanged); [`crate::config::Error`] for a bad configuration.
///
/// # Panics
/// Never.
///
/// # Memory
/// 121 056 bytes for `Predictor<1024, 11, 1024>`; see the [module](self) docs.
#[derive(Clone, Debug)]
pub struct Predictor<const N: usize = 1024, const S: usize = 11, const P: usize = 1024> {
    config: PredictorConfig,
    quant: Vec2,
    flying: Model,
    shadow: Model,
    best: Model,
    grad: Net,
    adam: Adam<2, 10, 9, 2>,
    trace: TraceLanes<10, 9>,
    rng: SplitMix64,
    history: [Snapshot<N>; S],
    history_next: usize,
    history_count: usize,
    history_seq: u32,
    pairs: heapless::Vec<Pair, P>,
    order: [u16; P],
    train_count: usize,
    /// Pairs made so far: every `holdback_every`-th is held back.
    pair_serial: u32,
    heads: [u16; BUCKETS],
    next: [u16; N],
    /// Frames of the rings of the earlier front being paired, summed as its points are filed.
    frames: [FrameSum; MAX_RINGS],
    cell_m: f32,
    phase: Phase,
    job: Option<Job>,
    schedule_next: usize,
    disagreement_m: Option<f32>,
    last_adaptive_s: f32,
    last_start_s: f32,
    last_now_s: f32,
    last_outcome: Option<Outcome>,
    reach_m: Option<f32>,
}

impl<const N: usize, const S: usize, const P: usize> Predictor<N, S, P> {
    /// A predictor whose flying network is a fresh one drawn from `seed` (persistence until
    /// the first retraining swaps in a better one).
    ///
    /// # Errors
    /// [`crate::Error::Config`] for a bad configuration, [`Error::HistoryCapacity`] when the
    /// window needs more than `S` snapshots.
    pub fn new(config: &PredictorConfig, map: &MapConfig, seed: u64) -> Result<Self, crate::Error> {
        const {
            assert!(N < NIL as usize && P >= 1 && P <= NIL as usize && S >= 2, "capacities out of range");
        }
        config.validate()?;
        map.validate()?;
        if (config.history_s / config.sample_interval_s) as usize + 1 > S {
            return Err(Error::HistoryCapacity.into());
        }
        let mut rng = SplitMix64::new(seed);
        let flying = Model {
            net: Net::init(&mut rng),
            scale_m: config.displacement_scale_m,
            span_s: config.span_s as f32,
            reach_m: f32::INFINITY,
        };
        let empty = Snapshot {
            t_s: f32::NEG_INFINITY,
            seq: 0,
            len: 0,
            x: [0; N],
            y: [0; N],
            flags: [0; N],
            rings: heapless::Vec::new(),
        };
        Ok(Self {
            config: config.clone(),
            quant: Vec2::new(map.width_m / 65_535.0, map.height_m / 65_535.0),
            flying,
            shadow: flying,
            best: flying,
            grad: Net::ZERO,
            adam: Adam::NEW,
            trace: TraceLanes::ZERO,
            rng,
            history: core::array::from_fn(|_| empty.clone()),
            history_next: 0,
            history_count: 0,
            history_seq: 0,
            pairs: heapless::Vec::new(),
            order: [0; P],
            train_count: 0,
            pair_serial: 0,
            heads: [NIL; BUCKETS],
            next: [NIL; N],
            frames: [FrameSum::default(); MAX_RINGS],
            cell_m: (0.25 * config.pair_search_m).max(1.0),
            phase: Phase::Idle,
            job: None,
            schedule_next: 0,
            disagreement_m: None,
            last_adaptive_s: f32::NEG_INFINITY,
            last_start_s: f32::NEG_INFINITY,
            last_now_s: f32::NEG_INFINITY,
            last_outcome: None,
            reach_m: None,
        })
    }

    /// The network that advances the map.
    pub fn flying(&self) -> &Model {
        &self.flying
    }

    /// Replaces the flying network (e.g. one trained on the host before take-off); the
    /// spread envelope stays.
    pub fn set_flying(&mut self, net: Net) {
        self.flying.net = net;
    }

    /// The spread envelope, m per span: the longest move of a training pair whose two ends
    /// were both observed (the later point, and its source's vertex within the Δk before
    /// the earlier snapshot), over every retraining so far; `None` before the first. With
    /// `predictor.cap_to_observed_spread` the flying network's moves are shortened to it
    /// ([`Model::reach_m`]). Without that, a belief left unobserved for long drifts outward
    /// ever faster: its pairs then mostly pair observed points with *predicted* sources, so
    /// the network learns the belief's own error as spread, and predicts it (measured on
    /// `three-zones` in the README).
    pub fn reach_m(&self) -> Option<f32> {
        self.reach_m
    }

    /// The smoothed disagreement of observations with the predicted belief, m.
    pub fn disagreement_m(&self) -> Option<f32> {
        self.disagreement_m
    }

    /// The last retraining's result.
    pub fn last_outcome(&self) -> Option<Outcome> {
        self.last_outcome
    }

    /// Whether a retraining is running.
    pub fn is_training(&self) -> bool {
        self.job.is_some()
    }

    /// One tick: records a snapshot when Δk has passed since the last one, starts a due
    /// retraining (scheduled or adaptive) at a snapshot, and runs one slice of at most
    /// `budget` sample-gradient evaluations. Call it before advancing the map.
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`], [`Error::TimeWentBackwards`]; nothing is changed.
    pub fn step(&mut self, now_s: f32, map: &Map<N>, budget: u32) -> Result<StepReport, Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if now_s < self.last_now_s {
            return Err(Error::TimeWentBackwards);
        }
        self.last_now_s = now_s;
        let sampled = self.sample_due(now_s);
        if sampled {
            self.record(now_s, map)?;
        }
        let mut started = None;
        if sampled
            && self.job.is_none()
            && let Some(trigger) = self.due(now_s)
            && self.start(now_s, trigger).is_ok()
        {
            started = Some(trigger);
            if let Trigger::Schedule { .. } = trigger {
                while self.config.retrain_at_s.get(self.schedule_next).is_some_and(|&t| t as f32 <= now_s) {
                    self.schedule_next += 1;
                }
            } else if let Trigger::Disagreement { .. } = trigger {
                self.last_adaptive_s = now_s;
            }
        }
        Ok(StepReport { sampled, started, slice: self.train_slice(budget) })
    }

    /// True when a snapshot is due at `now_s` (Δk since the last one, or none yet).
    pub fn sample_due(&self, now_s: f32) -> bool {
        self.latest().is_none_or(|s| now_s - s.t_s >= self.config.sample_interval_s as f32 - 1e-3)
    }

    /// Keeps a snapshot of `map` at `now_s` in the history (overwriting the oldest).
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`]; [`Error::TimeWentBackwards`] before the latest snapshot.
    pub fn record(&mut self, now_s: f32, map: &Map<N>) -> Result<(), Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if self.latest().is_some_and(|s| now_s < s.t_s) {
            return Err(Error::TimeWentBackwards);
        }
        let fresh_after = now_s - self.config.sample_interval_s as f32;
        let (qx, qy) = (1.0 / self.quant.x, 1.0 / self.quant.y);
        self.history_seq = self.history_seq.wrapping_add(1);
        let seq = self.history_seq;
        let Some(snap) = self.history.get_mut(self.history_next) else { return Ok(()) };
        snap.t_s = now_s;
        snap.seq = seq;
        snap.len = map.len();
        snap.rings.clear();
        let mut start = 0;
        for ring in map.rings() {
            let end = start + ring.len();
            // A map holds at most MAX_RINGS rings: the push cannot fail.
            let _ = snap.rings.push((start as u16, end as u16));
            start = end;
        }
        for (k, p) in map.points().iter().enumerate() {
            let (Some(x), Some(y), Some(f)) = (snap.x.get_mut(k), snap.y.get_mut(k), snap.flags.get_mut(k))
            else {
                break;
            };
            *x = quantise(p.position.x * qx);
            *y = quantise(p.position.y * qy);
            *f = u8::from(p.observed && p.observed_s > fresh_after) * OBSERVED;
        }
        self.history_next = (self.history_next + 1) % S;
        self.history_count = (self.history_count + 1).min(S);
        Ok(())
    }

    /// Takes a fold's report into the smoothed disagreement that triggers adaptive retraining.
    pub fn note_fold(&mut self, report: &FoldReport) {
        if report.disagreement_count < MIN_DISAGREEMENT_POINTS {
            return;
        }
        let Some(d) = report.disagreement_mean_m() else { return };
        self.disagreement_m = Some(match self.disagreement_m {
            Some(old) => old + DISAGREEMENT_GAIN * (d - old),
            None => d,
        });
    }

    /// Which retraining is due at `now_s`, if any (scheduled first).
    pub fn due(&self, now_s: f32) -> Option<Trigger> {
        if let Some(&at_s) = self.config.retrain_at_s.get(self.schedule_next)
            && at_s as f32 <= now_s
        {
            return Some(Trigger::Schedule { at_s });
        }
        let every_s = self.config.retrain_every_s;
        if every_s > 0 && now_s - self.last_start_s >= every_s as f32 - 1e-3 {
            return Some(Trigger::Periodic { every_s });
        }
        let threshold = self.config.adaptive_threshold_m;
        match self.disagreement_m {
            Some(error_m)
                if threshold > 0.0
                    && error_m > threshold
                    && now_s - self.last_adaptive_s >= self.config.adaptive_min_interval_s as f32 =>
            {
                Some(Trigger::Disagreement { error_m })
            }
            _ => None,
        }
    }

    /// Starts a retraining on the history ending at the latest snapshot.
    ///
    /// # Errors
    /// [`Error::Busy`] while one runs; [`Error::NotEnoughHistory`] without a front one span
    /// before the latest snapshot.
    pub fn start_retrain(&mut self) -> Result<(), Error> {
        let now = self.latest().map_or(f32::NEG_INFINITY, |s| s.t_s);
        self.start(now, Trigger::Manual)
    }

    fn start(&mut self, now_s: f32, trigger: Trigger) -> Result<(), Error> {
        if self.job.is_some() {
            return Err(Error::Busy);
        }
        let span = self.config.span_s as f32;
        let tol = 0.5 * self.config.sample_interval_s as f32;
        let latest = self.latest().map_or(f32::NEG_INFINITY, |s| s.t_s);
        let mut window = [(0, 0, 0, 0); MAX_WINDOW];
        let mut windows = 0;
        // Later fronts from the latest snapshot back, while their earlier fronts are kept.
        for later in self.slots_newest_first() {
            let Some(l) = self.history.get(later) else { continue };
            if latest - l.t_s > self.config.history_s as f32 - span + tol {
                break;
            }
            let earlier = self
                .slots_newest_first()
                .find(|&e| self.history.get(e).is_some_and(|s| (l.t_s - span - s.t_s).abs() <= tol));
            if let (Some(e), Some(slot)) = (earlier, window.get_mut(windows)) {
                let es = self.history.get(e).map_or(0, |s| s.seq);
                *slot = (later, e, l.seq, es);
                windows += 1;
            }
        }
        if windows == 0 {
            return Err(Error::NotEnoughHistory);
        }
        // Thin evenly when there are more candidate targets than pairs kept.
        let candidates: usize = window
            .get(..windows)
            .unwrap_or(&[])
            .iter()
            .map(|&(l, ..)| {
                self.history.get(l).map_or(0, |s| (0..s.len).filter(|&k| self.is_target(s, k)).count())
            })
            .sum();
        let stride = candidates.div_ceil(P).max(1);
        self.last_start_s = now_s;
        // Pairs of the last `pair_memory_s` top this window's up to `pair_target` (their inputs
        // are in the frames they were made in, so they stay valid), the oldest dropped first:
        // recent pairs predict better, but a UAV sees too few points in one window.
        let cutoff = now_s - self.config.pair_memory_s as f32;
        self.pairs.retain(|p| p.t_s >= cutoff);
        let incoming = candidates.div_ceil(stride);
        let target = incoming.max(self.config.pair_target as usize).min(P);
        let excess = (self.pairs.len() + incoming).saturating_sub(target).min(self.pairs.len());
        let keep = self.pairs.len() - excess;
        self.pairs.copy_within(excess.., 0);
        self.pairs.truncate(keep);
        self.train_count = 0;
        self.shadow = self.flying;
        self.best = self.shadow;
        self.adam.reset();
        self.job = Some(Job {
            trigger,
            started_s: now_s,
            window,
            windows,
            stride,
            candidate: 0,
            flying_loss: f32::INFINITY,
            best_loss: f32::INFINITY,
            epochs_done: 0,
            epochs: self.config.epochs,
            reach_m: None,
        });
        self.phase = Phase::Pairing { window: 0, filed: 0, cursor: 0 };
        Ok(())
    }

    /// Runs at most `budget` sample-gradient evaluations' worth of the running retraining
    /// (nothing when none runs). Deterministic: the same sequence of slices, whatever their
    /// sizes, gives the same networks bit for bit.
    pub fn train_slice(&mut self, budget: u32) -> Slice {
        let allowance = budget.saturating_mul(UNIT);
        let mut ticks = 0u32;
        let mut gradients = 0u32;
        loop {
            if self.job.is_none() {
                return Slice { gradients, ticks, status: Status::Idle };
            }
            match self.phase {
                Phase::Idle => {
                    self.job = None;
                }
                Phase::Pairing { window, filed, cursor } => {
                    let entry =
                        self.job.as_ref().and_then(|j| j.window.get(..j.windows)).and_then(|w| w.get(window));
                    let Some(&(later, earlier, ls, es)) = entry else {
                        // All pairs built: training pairs first in `order`, then the held-back.
                        let mut n = 0;
                        for held in [false, true] {
                            for (i, pair) in self.pairs.iter().enumerate() {
                                if pair.held == held {
                                    if let Some(slot) = self.order.get_mut(n) {
                                        *slot = i as u16;
                                    }
                                    n += 1;
                                }
                            }
                            if !held {
                                self.train_count = n;
                            }
                        }
                        if (self.train_count as u32) < self.config.min_pairs {
                            return self.finish(End::TooFewPairs, gradients, ticks);
                        }
                        self.phase = Phase::Baseline { cursor: 0, sum: 0.0 };
                        continue;
                    };
                    let intact = self.history.get(later).is_some_and(|s| s.seq == ls)
                        && self.history.get(earlier).is_some_and(|s| s.seq == es);
                    if !intact {
                        return self.finish(End::HistoryOverwritten, gradients, ticks);
                    }
                    let earlier_len = self.history.get(earlier).map_or(0, |s| s.len);
                    if filed < earlier_len {
                        if ticks + 1 > allowance {
                            break;
                        }
                        let upto = (filed + 8).min(earlier_len);
                        if filed == 0 {
                            self.heads = [NIL; BUCKETS];
                            self.frames = [FrameSum::default(); MAX_RINGS];
                        }
                        self.file_points(earlier, filed, upto);
                        self.phase = Phase::Pairing { window, filed: upto, cursor };
                        ticks += 1;
                        continue;
                    }
                    let later_len = self.history.get(later).map_or(0, |s| s.len);
                    if cursor >= later_len {
                        self.phase = Phase::Pairing { window: window + 1, filed: 0, cursor: 0 };
                        continue;
                    }
                    if ticks + 1 > allowance {
                        break;
                    }
                    self.pair_point(later, earlier, cursor);
                    self.phase = Phase::Pairing { window, filed, cursor: cursor + 1 };
                    ticks += 1;
                }
                Phase::Baseline { cursor, sum } => {
                    let Some(index) = self.held_index(cursor) else {
                        let loss = sum / self.held_count().max(1) as f32;
                        let (floor, n) = (self.config.min_gradients, self.train_count.max(1) as u32);
                        if let Some(j) = self.job.as_mut() {
                            j.flying_loss = loss;
                            j.best_loss = loss;
                            j.epochs = self.config.epochs.max(floor.div_ceil(n));
                        }
                        self.phase = Phase::Shuffle { epoch: 0, done: 0 };
                        continue;
                    };
                    if ticks + 3 > allowance {
                        break;
                    }
                    // The shadow is still the flying network, in this retraining's units.
                    let loss = self.pairs.get(index).map_or(0.0, |p| pair_loss(&self.shadow, p));
                    self.phase = Phase::Baseline { cursor: cursor + 1, sum: sum + loss };
                    ticks += 3;
                }
                Phase::Shuffle { epoch, done } => {
                    if epoch >= self.job.as_ref().map_or(0, |j| j.epochs) {
                        return self.finish(End::Completed, gradients, ticks);
                    }
                    if ticks + 1 > allowance {
                        break;
                    }
                    // Fisher–Yates, 16 swaps per tick.
                    let n = self.train_count;
                    let upto = (done + 16).min(n);
                    for i in done..upto {
                        let remaining = (n - i) as u64;
                        let j = i + (rand_core::Rng::next_u64(&mut self.rng) % remaining.max(1)) as usize;
                        self.order.swap(i.min(P - 1), j.min(P - 1));
                    }
                    ticks += 1;
                    self.phase = if upto >= n {
                        self.grad = Net::ZERO;
                        Phase::Train { epoch, cursor: 0, in_batch: 0 }
                    } else {
                        Phase::Shuffle { epoch, done: upto }
                    };
                }
                Phase::Train { epoch, cursor, in_batch } => {
                    if cursor >= self.train_count {
                        if in_batch > 0 && !self.optimiser_step(in_batch) {
                            return self.finish(End::Diverged, gradients, ticks);
                        }
                        self.phase = Phase::Validate { epoch, cursor: 0, sum: 0.0 };
                        continue;
                    }
                    // Up to LANES samples side by side, never across a batch or the budget:
                    // the same bits as one at a time, whatever the slicing.
                    let count = LANES
                        .min(self.train_count - cursor)
                        .min((self.config.batch_size - in_batch) as usize)
                        .min(((allowance - ticks) / UNIT) as usize);
                    if count == 0 {
                        break;
                    }
                    let (mut x, mut t) = ([[0.0f32; LANES]; 2], [[0.0f32; LANES]; 2]);
                    let picked = self.order.get(cursor..cursor + count).unwrap_or(&[]);
                    for (l, &index) in picked.iter().enumerate() {
                        let pair = self.pairs.get(usize::from(index)).copied().unwrap_or_default();
                        let lanes = x.iter_mut().zip(t.iter_mut());
                        for ((xk, tk), (&input, &target)) in lanes.zip(pair.input.iter().zip(&pair.target)) {
                            if let (Some(a), Some(b)) = (xk.get_mut(l), tk.get_mut(l)) {
                                (*a, *b) = (input, target);
                            }
                        }
                    }
                    let mut dy = self.shadow.net.forward_trace_lanes(&x, &mut self.trace);
                    for (d, tk) in dy.iter_mut().zip(&t) {
                        for (v, target) in d.iter_mut().zip(tk) {
                            *v -= target;
                        }
                    }
                    self.shadow.net.backward_lanes(&x, &self.trace, &dy, count, &mut self.grad);
                    gradients += count as u32;
                    ticks += count as u32 * UNIT;
                    let (cursor, in_batch) = (cursor + count, in_batch + count as u32);
                    if in_batch >= self.config.batch_size {
                        if !self.optimiser_step(in_batch) {
                            return self.finish(End::Diverged, gradients, ticks);
                        }
                        self.phase = Phase::Train { epoch, cursor, in_batch: 0 };
                    } else {
                        self.phase = Phase::Train { epoch, cursor, in_batch };
                    }
                }
                Phase::Validate { epoch, cursor, sum } => {
                    let Some(index) = self.held_index(cursor) else {
                        let loss = sum / self.held_count().max(1) as f32;
                        if let Some(j) = self.job.as_mut() {
                            j.epochs_done = epoch + 1;
                            if loss.is_finite() && loss < j.best_loss {
                                j.best_loss = loss;
                                self.best = self.shadow;
                            }
                        }
                        self.phase = Phase::Shuffle { epoch: epoch + 1, done: 0 };
                        continue;
                    };
                    if ticks + 3 > allowance {
                        break;
                    }
                    let loss = self.pairs.get(index).map_or(0.0, |p| pair_loss(&self.shadow, p));
                    self.phase = Phase::Validate { epoch, cursor: cursor + 1, sum: sum + loss };
                    ticks += 3;
                }
            }
        }
        let status = match self.phase {
            Phase::Idle => Status::Idle,
            Phase::Pairing { .. } => Status::Pairing,
            Phase::Baseline { .. } => Status::Baseline,
            Phase::Shuffle { epoch, .. } | Phase::Train { epoch, .. } | Phase::Validate { epoch, .. } => {
                Status::Training { epoch }
            }
        };
        Slice { gradients, ticks, status }
    }

    /// Ends the retraining: swaps the best shadow in when it beat the flying network.
    fn finish(&mut self, end: End, gradients: u32, ticks: u32) -> Slice {
        let Some(job) = self.job.take() else {
            self.phase = Phase::Idle;
            return Slice { gradients, ticks, status: Status::Idle };
        };
        self.phase = Phase::Idle;
        let trained = matches!(end, End::Completed | End::Diverged);
        let swapped = trained && job.best_loss < job.flying_loss;
        if swapped {
            core::mem::swap(&mut self.flying, &mut self.best);
        }
        if end != End::HistoryOverwritten
            && let Some(r) = job.reach_m
        {
            self.reach_m = Some(self.reach_m.map_or(r, |old| old.max(r)));
        }
        if self.config.cap_to_observed_spread
            && let Some(reach) = self.reach_m
        {
            self.flying.reach_m = reach;
        }
        let to_m = |loss: f32| math::sqrt(2.0 * loss) * self.flying.scale_m;
        let outcome = Outcome {
            trigger: job.trigger,
            started_s: job.started_s,
            end,
            pairs: self.train_count as u32,
            held_back: self.held_count() as u32,
            flying_error_m: to_m(job.flying_loss),
            shadow_error_m: to_m(job.best_loss),
            swapped,
            epochs: job.epochs_done,
        };
        self.last_outcome = Some(outcome);
        Slice { gradients, ticks, status: Status::Finished(outcome) }
    }

    /// One Adam step with the batch's mean gradient; false when it is not finite.
    fn optimiser_step(&mut self, in_batch: u32) -> bool {
        self.grad.scale(1.0 / in_batch as f32);
        if !self.grad.is_finite() {
            return false;
        }
        self.adam.step(&mut self.shadow.net, &self.grad, self.config.learning_rate);
        self.grad = Net::ZERO;
        self.shadow.net.is_finite()
    }

    fn holdback_every(&self) -> usize {
        (self.config.holdback_every as usize).max(2)
    }

    fn held_count(&self) -> usize {
        self.pairs.len() - self.train_count
    }

    /// Index of the `k`-th held-back pair.
    fn held_index(&self, k: usize) -> Option<usize> {
        let at = self.train_count + k;
        (at < self.pairs.len()).then(|| self.order.get(at).map(|&i| usize::from(i))).flatten()
    }

    fn latest(&self) -> Option<&Snapshot<N>> {
        (self.history_count > 0).then(|| self.history.get((self.history_next + S - 1) % S)).flatten()
    }

    fn slots_newest_first(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.history_count).map(move |k| (self.history_next + S - 1 - k) % S)
    }

    fn is_target(&self, snap: &Snapshot<N>, k: usize) -> bool {
        self.config.train_on_predicted || snap.flags.get(k).is_some_and(|f| f & OBSERVED != 0)
    }

    fn position(&self, slot: usize, k: usize) -> Vec2 {
        self.history.get(slot).map_or(Vec2::ZERO, |s| {
            let (x, y) = (s.x.get(k).copied().unwrap_or(0), s.y.get(k).copied().unwrap_or(0));
            Vec2::new(f32::from(x) * self.quant.x, f32::from(y) * self.quant.y)
        })
    }

    /// Neighbours (previous, next) of point `k` on its ring in snapshot `slot`.
    fn neighbours(&self, slot: usize, k: usize) -> (usize, usize) {
        let table = self.history.get(slot).map_or(&[][..], |s| s.rings.as_slice());
        let Some(&(start, end)) = table.get(self.ring_of(slot, k)) else { return (k, k) };
        let (start, end) = (usize::from(start), usize::from(end));
        let prev = if k <= start { end.saturating_sub(1) } else { k - 1 };
        let next = if k + 1 >= end { start } else { k + 1 };
        (prev, next)
    }

    fn cell(&self, p: Vec2) -> (i32, i32) {
        ((p.x / self.cell_m) as i32, (p.y / self.cell_m) as i32)
    }

    fn bucket(c: (i32, i32)) -> usize {
        let h = (c.0 as u32).wrapping_mul(0x9E37_79B1) ^ (c.1 as u32).wrapping_mul(0x85EB_CA77);
        (h >> 22) as usize % BUCKETS
    }

    /// Index of the ring of snapshot `slot` that point `k` lies on.
    fn ring_of(&self, slot: usize, k: usize) -> usize {
        let table = self.history.get(slot).map_or(&[][..], |s| s.rings.as_slice());
        table.partition_point(|&(s, _)| usize::from(s) <= k).saturating_sub(1)
    }

    /// Files points `from..upto` of snapshot `slot` in the spatial hash and their rings' frames.
    fn file_points(&mut self, slot: usize, from: usize, upto: usize) {
        for k in from..upto {
            let p = self.position(slot, k);
            let ring = self.ring_of(slot, k);
            if let Some(sum) = self.frames.get_mut(ring) {
                sum.add(p);
            }
            let b = Self::bucket(self.cell(p));
            if let (Some(head), Some(next)) = (self.heads.get_mut(b), self.next.get_mut(k)) {
                *next = *head;
                *head = k as u16;
            }
        }
    }

    /// Makes the training pair of point `k` of the later snapshot, if it is a target, kept by
    /// the stride, and has a source within reach.
    fn pair_point(&mut self, later: usize, earlier: usize, k: usize) {
        let Some(snap) = self.history.get(later) else { return };
        if !self.is_target(snap, k) {
            return;
        }
        let Some(job) = self.job.as_mut() else { return };
        let take = job.candidate % job.stride == 0;
        job.candidate += 1;
        if !take || self.pairs.is_full() {
            return;
        }
        let every = self.holdback_every() as u32;
        self.pair_serial = self.pair_serial.wrapping_add(1);
        let held = self.pair_serial.is_multiple_of(every);
        let p = self.position(later, k);
        let source = match self.config.pairing {
            Pairing::Nearest => self.nearest_source(earlier, p),
            Pairing::Normal => {
                let (prev, next) = self.neighbours(later, k);
                let d = self.position(later, next) - self.position(later, prev);
                let len = d.norm();
                if len > 0.0 {
                    self.normal_source(earlier, p, Vec2::new(d.y, -d.x) * (1.0 / len))
                } else {
                    self.nearest_source(earlier, p)
                }
            }
        };
        let Some((mut source, vertex)) = source else { return };
        // The source's zone frame, before the disturbance: where the point really is.
        let Some(frame) = self.frames.get(self.ring_of(earlier, vertex)).map(FrameSum::frame) else { return };
        let observed = |slot: usize, k: usize| {
            self.history.get(slot).and_then(|s| s.flags.get(k)).is_some_and(|f| f & OBSERVED != 0)
        };
        if observed(later, k)
            && observed(earlier, vertex)
            && let Some(job) = self.job.as_mut()
        {
            let d = p.distance(source);
            job.reach_m = Some(job.reach_m.map_or(d, |r| r.max(d)));
        }
        let radius = self.config.training_disturbance_m;
        if radius > 0.0 {
            let r = radius * math::sqrt(nn::unit(&mut self.rng));
            let (s, c) = math::sin_cos(core::f32::consts::TAU * nn::unit(&mut self.rng));
            source = source + Vec2::new(c, s) * r;
        }
        let t_s = snap.t_s;
        let pair = Pair { input: frame.input(source), target: self.flying.target(source, p), t_s, held };
        let _ = self.pairs.push(pair);
    }

    /// Earlier-front points within `pair_search_m` of `p`, by index.
    fn candidates(&self, p: Vec2, mut f: impl FnMut(usize)) {
        let reach = (self.config.pair_search_m / self.cell_m) as i32 + 1;
        let (cx, cy) = self.cell(p);
        for dx in -reach..=reach {
            for dy in -reach..=reach {
                let mut t = self.heads.get(Self::bucket((cx.wrapping_add(dx), cy.wrapping_add(dy)))).copied();
                let mut guard = 0;
                while let Some(k) = t.filter(|&k| k != NIL && guard <= N) {
                    f(usize::from(k));
                    t = self.next.get(usize::from(k)).copied();
                    guard += 1;
                }
            }
        }
    }

    fn nearest_source(&self, earlier: usize, p: Vec2) -> Option<(Vec2, usize)> {
        let reach_sq = self.config.pair_search_m * self.config.pair_search_m;
        let mut best: Option<(f32, usize)> = None;
        self.candidates(p, |k| {
            let d = (self.position(earlier, k) - p).norm_sq();
            if d <= reach_sq && best.is_none_or(|(bd, bk)| d < bd || (d == bd && k < bk)) {
                best = Some((d, k));
            }
        });
        let (_, k) = best?;
        // Refine onto the two edges at the nearest vertex.
        let (prev, next) = self.neighbours(earlier, k);
        let q = self.position(earlier, k);
        let mut out = q;
        let mut out_d = (q - p).norm_sq();
        for other in [prev, next] {
            let r = closest_on_segment(p, q, self.position(earlier, other));
            let d = (r - p).norm_sq();
            if d < out_d {
                out = r;
                out_d = d;
            }
        }
        Some((out, k))
    }

    /// The earlier front's crossing of the ray from `p` back along `-n` (outward normal `n`),
    /// searched on the edges at the candidate vertex most in line with the ray.
    fn normal_source(&self, earlier: usize, p: Vec2, n: Vec2) -> Option<(Vec2, usize)> {
        let reach = self.config.pair_search_m;
        let mut best: Option<(f32, usize)> = None;
        self.candidates(p, |k| {
            let d = p - self.position(earlier, k);
            let along = d.dot(n);
            let lateral = n.cross(d).abs();
            if along >= -1.0
                && d.norm_sq() <= reach * reach
                && best.is_none_or(|(b, bk)| lateral < b || (lateral == b && k < bk))
            {
                best = Some((lateral, k));
            }
        });
        let (_, k) = best?;
        let (prev, next) = self.neighbours(earlier, k);
        let q = self.position(earlier, k);
        for other in [prev, next] {
            if let Some(hit) = ray_hits_segment(p, -n, q, self.position(earlier, other))
                && hit.distance(p) <= reach
            {
                return Some((hit, k));
            }
        }
        Some((q, k))
    }
}

fn quantise(v: f32) -> u16 {
    // `as` saturates into [0, 65535] and maps NaN to 0.
    (v + 0.5) as u16
}

/// ½‖net(x) − t‖² for one pair.
fn pair_loss(model: &Model, pair: &Pair) -> f32 {
    let y = model.net.forward(&pair.input);
    let (dx, dy) = (y[0] - pair.target[0], y[1] - pair.target[1]);
    0.5 * (dx * dx + dy * dy)
}

fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let d = b - a;
    let len_sq = d.norm_sq();
    let t = if len_sq > 0.0 { ((p - a).dot(d) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
    a + d * t
}

/// Where the ray `o + s·dir` (s ≥ 0) meets segment ab, if it does.
fn ray_hits_segment(o: Vec2, dir: Vec2, a: Vec2, b: Vec2) -> Option<Vec2> {
    let e = b - a;
    let denom = dir.cross(e);
    if denom == 0.0 {
        return None;
    }
    let w = a - o;
    let s = w.cross(e) / denom;
    let u = w.cross(dir) / denom;
    (s >= 0.0 && (0.0..=1.0).contains(&u)).then(|| o + dir * s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Persistence;

    /// A synthetic fire: an ellipse drifting east, growing 0.6 m/s along x and 0.35 m/s along y.
    fn fire(t: f64, n: usize) -> Vec<Vec2> {
        let (cx, cy) = (2500.0 + 0.25 * t, 3000.0);
        let (a, b) = (1200.0 + 0.6 * t, 800.0 + 0.35 * t);
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                Vec2::new((cx + a * th.cos()) as f32, (cy + b * th.sin()) as f32)
            })
            .collect()
    }

    fn distance_to_polyline(p: Vec2, ring: &[Vec2]) -> f32 {
        (0..ring.len())
            .map(|k| p.distance(closest_on_segment(p, ring[k], ring[(k + 1) % ring.len()])))
            .fold(f32::INFINITY, f32::min)
    }

    fn mean_error(forecast: &impl Forecast, from: &[Vec2], truth: &[Vec2]) -> f32 {
        let frame = Frame::of(from.iter().copied());
        from.iter().map(|p| distance_to_polyline(forecast.forecast(&frame, *p), truth)).sum::<f32>()
            / from.len() as f32
    }

    type Big = Predictor<1024, 11, 1024>;

    fn predictor(config: &PredictorConfig, seed: u64) -> Box<Big> {
        Box::new(Big::new(config, &MapConfig::default(), seed).unwrap())
    }

    fn map() -> Box<Map> {
        Box::new(Map::new(&MapConfig::default()).unwrap())
    }

    /// Records the fire at `t - span` and `t` and starts a retraining.
    fn trained_history(p: &mut Big, t: f64, n: usize) {
        let mut m = map();
        for time in [t - 100.0, t] {
            m.load_front(time as f32, &[&fire(time, n)]).unwrap();
            p.record(time as f32, &m).unwrap();
        }
        p.start_retrain().unwrap();
    }

    fn run_to_end(p: &mut Big, budget: u32) -> (Outcome, u32) {
        let mut slices = 0;
        loop {
            slices += 1;
            let s = p.train_slice(budget);
            assert!(s.ticks <= budget * UNIT, "slice over budget: {} ticks", s.ticks);
            assert!(s.gradients <= budget);
            if let Status::Finished(o) = s.status {
                return (o, slices);
            }
            assert!(slices < 1_000_000);
        }
    }

    #[test]
    fn retraining_beats_persistence_on_a_growing_ellipse() {
        let config = PredictorConfig::default();
        let mut p = predictor(&config, 1);
        trained_history(&mut p, 2000.0, 700);
        let (outcome, _) = run_to_end(&mut p, 64);
        println!("{outcome:?}");
        assert_eq!(outcome.end, End::Completed);
        assert!(outcome.swapped);
        assert!(outcome.pairs > 600 && outcome.held_back > 80, "{outcome:?}");
        // Persistence errs by the whole displacement on the held-back pairs (35–60 m).
        assert!(outcome.flying_error_m > 30.0, "{outcome:?}");
        assert!(outcome.shadow_error_m < 0.3 * outcome.flying_error_m, "{outcome:?}");
        // On the next span, from the front at 2000 s to the true front at 2100 s.
        let (from, truth) = (fire(2000.0, 700), fire(2100.0, 2000));
        let persistence = mean_error(&Persistence { span_s: 100.0 }, &from, &truth);
        let trained = mean_error(p.flying(), &from, &truth);
        println!("mean error 100 s ahead: persistence {persistence:.1} m, trained {trained:.1} m");
        assert!(trained < 0.3 * persistence, "trained {trained} m vs persistence {persistence} m");
        // Fixed point: within 0.5 m of f32 on every point of the front.
        let fixed = p.flying().fixed();
        let frame = Frame::of(from.iter().copied());
        let gap = from
            .iter()
            .map(|q| fixed.forecast(&frame, *q).distance(p.flying().forecast(&frame, *q)))
            .fold(0.0f32, f32::max);
        println!("fixed-point gap: {gap:.4} m");
        assert!(gap <= 0.5, "fixed-point gap {gap} m");
        // Batched inference gives the same bits as one point at a time.
        let mut batch = from.clone();
        p.flying().forecast_batch(&frame, &mut batch);
        for (b, q) in batch.iter().zip(&from) {
            assert_eq!(*b, p.flying().forecast(&frame, *q));
        }
    }

    #[test]
    fn the_spread_envelope_is_the_longest_move_observed_at_both_ends() {
        // Measured either way; the flying network is held to it only when configured.
        let mut off =
            predictor(&PredictorConfig { cap_to_observed_spread: false, ..PredictorConfig::default() }, 1);
        trained_history(&mut off, 2000.0, 700);
        run_to_end(&mut off, 64);
        assert!(off.reach_m().is_some());
        assert_eq!(off.flying().reach_m, f32::INFINITY);
        let mut p =
            predictor(&PredictorConfig { cap_to_observed_spread: true, ..PredictorConfig::default() }, 1);
        assert_eq!(p.reach_m(), None);
        assert_eq!(p.flying().reach_m, f32::INFINITY);
        trained_history(&mut p, 2000.0, 700);
        let (outcome, _) = run_to_end(&mut p, 64);
        assert!(outcome.swapped, "{outcome:?}");
        // The ellipse's east end moves farthest in a span: the centre 25 m and the semi-axis
        // 60 m. Pairs are thinned and refined onto the earlier front's edges: a little less.
        let reach = p.reach_m().unwrap();
        println!("reach {reach:.2} m");
        assert!((80.0..=85.5).contains(&reach), "reach {reach} m");
        assert_eq!(p.flying().reach_m, reach);
        // No forecast goes farther, in f32 or in fixed point (its rounding aside).
        let from = fire(2000.0, 700);
        let frame = Frame::of(from.iter().copied());
        let fixed = p.flying().fixed();
        for q in &from {
            // Within a rounding of the position (km-scale f32).
            assert!(p.flying().forecast(&frame, *q).distance(*q) <= reach + 1e-3);
            assert!(fixed.forecast(&frame, *q).distance(*q) <= reach + 1e-3);
        }
    }

    #[test]
    fn moves_from_predicted_points_do_not_widen_the_envelope() {
        let mut p = predictor(&PredictorConfig::default(), 1);
        let mut m = map();
        m.load_front(1900.0, &[&fire(1900.0, 700)]).unwrap();
        // Advanced once: every point of the earlier front is predicted.
        m.advance(&Persistence { span_s: 100.0 }, 1900.5).unwrap();
        p.record(1900.5, &m).unwrap();
        m.load_front(2000.5, &[&fire(2000.0, 700)]).unwrap();
        p.record(2000.5, &m).unwrap();
        p.start_retrain().unwrap();
        let (outcome, _) = run_to_end(&mut p, 64);
        assert!(outcome.pairs > 600, "{outcome:?}");
        assert_eq!(p.reach_m(), None);
    }

    #[test]
    fn a_forecast_longer_than_the_reach_is_shortened_along_its_way() {
        let mut net = Net::ZERO;
        // Output (0.3, 0.4) units of 100 m: a 50 m move.
        net.output.b = [0.3, 0.4];
        let model = Model { net, scale_m: 100.0, span_s: 100.0, reach_m: 10.0 };
        let frame = Frame::of([Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0), Vec2::new(0.0, 10.0)].into_iter());
        let p = Vec2::new(1000.0, 2000.0);
        let q = model.forecast(&frame, p);
        assert!((q.x - 1006.0).abs() < 1e-3 && (q.y - 2008.0).abs() < 1e-3, "{q:?}");
        let f = model.fixed().forecast(&frame, p);
        assert!(f.distance(q) < 1e-3, "fixed {f:?} vs {q:?}");
        // Within reach: unchanged.
        let free = Model { reach_m: 60.0, ..model };
        let q = free.forecast(&frame, p);
        assert!((q.x - 1030.0).abs() < 1e-3 && (q.y - 2040.0).abs() < 1e-3, "{q:?}");
        assert!(free.fixed().forecast(&frame, p).distance(q) < 1e-3);
    }

    #[test]
    fn slices_of_any_size_give_the_same_network() {
        let config = PredictorConfig { epochs: 2, ..PredictorConfig::default() };
        let mut a = predictor(&config, 9);
        let mut b = predictor(&config, 9);
        trained_history(&mut a, 1500.0, 300);
        trained_history(&mut b, 1500.0, 300);
        let (oa, slices_a) = run_to_end(&mut a, 1);
        let (ob, slices_b) = run_to_end(&mut b, 100_000);
        assert!(slices_a > 500 && slices_b == 1, "{slices_a} and {slices_b} slices");
        assert_eq!(oa, ob);
        assert_eq!(a.flying().net, b.flying().net);
    }

    #[test]
    fn the_shadow_is_swapped_in_only_when_it_beats_the_flying_network() {
        // A front that does not move: persistence is exact and cannot be beaten.
        let config = PredictorConfig { epochs: 2, ..PredictorConfig::default() };
        let mut p = predictor(&config, 2);
        let mut m = map();
        let still = fire(1000.0, 300);
        m.load_front(900.0, &[&still]).unwrap();
        p.record(900.0, &m).unwrap();
        m.load_front(1000.0, &[&still]).unwrap();
        p.record(1000.0, &m).unwrap();
        let before = p.flying().net;
        p.start_retrain().unwrap();
        assert_eq!(p.start_retrain(), Err(Error::Busy));
        let (o, _) = run_to_end(&mut p, 500);
        assert!(o.flying_error_m < 0.01, "{o:?}");
        assert!(!o.swapped);
        assert_eq!(p.flying().net, before);
    }

    #[test]
    fn pairs_follow_the_front_radially_on_concentric_circles() {
        for pairing in [Pairing::Nearest, Pairing::Normal] {
            let config = PredictorConfig { pairing, ..PredictorConfig::default() };
            let mut p = predictor(&config, 4);
            let mut m = map();
            let c = Vec2::new(3000.0, 3000.0);
            let circle = |r: f64, n: usize| -> Vec<Vec2> {
                (0..n)
                    .map(|k| {
                        let th = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
                        Vec2::new((3000.0 + r * th.cos()) as f32, (3000.0 + r * th.sin()) as f32)
                    })
                    .collect()
            };
            m.load_front(900.0, &[&circle(1000.0, 210)]).unwrap();
            p.record(900.0, &m).unwrap();
            m.load_front(1000.0, &[&circle(1050.0, 220)]).unwrap();
            p.record(1000.0, &m).unwrap();
            p.start_retrain().unwrap();
            // Build the pairs only: every point's source-search and filing, no gradient.
            while matches!(p.phase, Phase::Pairing { .. }) {
                p.train_slice(1);
            }
            assert_eq!(p.pairs.len(), 220);
            // The inner circle's frame: its centre, its radius.
            let f = p.frames[0].frame();
            assert!(f.centre.distance(c) < 0.05 && (f.radius_m - 1000.0).abs() < 0.5, "{f:?}");
            let mut worst = 0.0f32;
            for pair in &p.pairs {
                let source = f.centre + Vec2::new(pair.input[0], pair.input[1]) * f.radius_m;
                let later = source + Vec2::new(pair.target[0], pair.target[1]) * p.flying.scale_m;
                // Sources lie on the inner polygon (within its 0.11 m sag), 50 m inward, radially.
                let r = (source - c).norm();
                assert!((r - 1000.0).abs() < 0.5, "{pairing:?}: source radius {r}");
                assert!(((later - source).norm() - 50.0).abs() < 0.6, "{pairing:?}");
                let radial = (later - c) * (1.0 / (later - c).norm());
                let along = (later - source) * (1.0 / (later - source).norm());
                // Along the normal: radial. Nearest: perpendicular to the inner polygon's edge,
                // off radial by at most half its angular step, π/210.
                // Both are blurred by the history's 0.09 m quantisation over 30 m edges (3e-3).
                let tolerance = if pairing == Pairing::Normal { 6e-3 } else { 0.016 };
                worst = worst.max(radial.cross(along).abs());
                assert!(radial.cross(along).abs() < tolerance, "{pairing:?}: not radial");
            }
            println!("{pairing:?}: worst sine of the angle to radial {worst:.2e}");
        }
    }

    #[test]
    fn disturbance_moves_inputs_within_its_radius() {
        let config = PredictorConfig { training_disturbance_m: 200.0, ..PredictorConfig::default() };
        let mut quiet = predictor(&PredictorConfig::default(), 5);
        let mut noisy = predictor(&config, 5);
        for p in [&mut quiet, &mut noisy] {
            trained_history(p, 1200.0, 300);
            while matches!(p.phase, Phase::Pairing { .. }) {
                p.train_slice(1);
            }
        }
        assert_eq!(quiet.frames, noisy.frames);
        let h = quiet.frames[0].frame().radius_m;
        let mut farthest = 0.0f32;
        for (a, b) in quiet.pairs.iter().zip(&noisy.pairs) {
            let d = Vec2::new(a.input[0] - b.input[0], a.input[1] - b.input[1]).norm() * h;
            assert!(d <= 200.01, "disturbance {d} m");
            farthest = farthest.max(d);
            // The target still points at the same later point.
            let later = |q: &Pair| {
                Vec2::new(q.input[0], q.input[1]) * h
                    + Vec2::new(q.target[0], q.target[1]) * quiet.flying.scale_m
            };
            assert!(later(a).distance(later(b)) < 0.05);
        }
        assert!(farthest > 150.0);
    }

    #[test]
    fn schedule_waits_for_history_and_adaptive_trigger_fires() {
        let config = PredictorConfig { epochs: 1, retrain_every_s: 0, ..PredictorConfig::default() };
        let mut p = predictor(&config, 6);
        let mut m = map();
        let mut started = Vec::new();
        for t in (300..=420).step_by(1) {
            let t = t as f32;
            m.load_front(t, &[&fire(f64::from(t), 300)]).unwrap();
            let r = p.step(t, &m, 10_000).unwrap();
            assert_eq!(r.sampled, (t as u32).is_multiple_of(10), "t = {t}");
            if let Some(trigger) = r.started {
                started.push((t, trigger));
            }
        }
        // Due at 300 s, but the first front one span back is there only at 400 s.
        assert_eq!(started, vec![(400.0, Trigger::Schedule { at_s: 300 })]);
        assert!(p.last_outcome().is_some_and(|o| o.swapped));
        assert_eq!(p.due(999.0), None);
        assert_eq!(p.due(1000.0), Some(Trigger::Schedule { at_s: 1000 }));
        // Observations 80 m from the predicted belief: above the 60 m threshold.
        let report = FoldReport { disagreement_sum_m: 400.0, disagreement_count: 5, ..FoldReport::default() };
        p.note_fold(&report);
        assert_eq!(p.disagreement_m(), Some(80.0));
        assert_eq!(p.due(500.0), Some(Trigger::Disagreement { error_m: 80.0 }));
        let calm = FoldReport { disagreement_sum_m: 0.0, disagreement_count: 5, ..FoldReport::default() };
        p.note_fold(&calm);
        assert_eq!(p.disagreement_m(), Some(60.0));
        assert_eq!(p.due(500.0), None);
        // Refused calls change nothing.
        assert_eq!(p.step(f32::NAN, &m, 1), Err(Error::NonFiniteTime));
        assert_eq!(p.step(100.0, &m, 1), Err(Error::TimeWentBackwards));
        // Periodic: due once the period has passed since the last start, whatever its trigger.
        let every = PredictorConfig { retrain_every_s: 50, retrain_at_s: heapless::Vec::new(), ..config };
        let mut p = predictor(&every, 6);
        let mut started = Vec::new();
        for t in 300..=560 {
            let t = t as f32;
            m.load_front(t, &[&fire(f64::from(t), 300)]).unwrap();
            if let Some(trigger) = p.step(t, &m, 10_000).unwrap().started {
                started.push((t, trigger));
            }
        }
        let periodic = Trigger::Periodic { every_s: 50 };
        assert_eq!(started, vec![(400.0, periodic), (450.0, periodic), (500.0, periodic), (550.0, periodic)]);
    }

    #[test]
    fn construction_checks_capacity_and_config() {
        let long = PredictorConfig { history_s: 200, ..PredictorConfig::default() };
        let e = Predictor::<1024, 11, 1024>::new(&long, &MapConfig::default(), 0).unwrap_err();
        assert_eq!(e, crate::Error::Predict(Error::HistoryCapacity));
        assert!(Predictor::<1024, 21, 1024>::new(&long, &MapConfig::default(), 0).is_ok());
        let bad = PredictorConfig { learning_rate: 0.0, ..PredictorConfig::default() };
        let e = Predictor::<64, 11, 64>::new(&bad, &MapConfig::default(), 0).unwrap_err();
        assert!(matches!(e, crate::Error::Config(c) if c.field == "predictor.learning_rate"));
        let short = PredictorConfig { history_s: 50, ..PredictorConfig::default() };
        assert_eq!(
            short.validate().unwrap_err().problem,
            config::Problem::MustNotBeBelow("predictor.span_s")
        );
        let map = MapConfig { width_m: -1.0, ..MapConfig::default() };
        assert_eq!(map.validate().unwrap_err().field, "map.width_m");
        let mut p = predictor(&PredictorConfig::default(), 0);
        assert_eq!(p.start_retrain(), Err(Error::NotEnoughHistory));
        // The fresh flying network is persistence.
        let q = Vec2::new(1234.0, 4321.0);
        assert_eq!(p.flying().forecast(&Frame::of(core::iter::once(q)), q), q);
    }
}
