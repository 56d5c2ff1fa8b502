//! The fire-spread predictor and its on-board retraining (chapter 2, §2.4, Table 1).
//!
//! A [`Predictor`] owns three networks of the dissertation's shape ([`nn::Net`](crate::nn::Net)): the *flying*
//! one that advances the map, a *shadow* one being trained, and the best shadow seen so far.
//! Training never touches the flying network; when a retraining ends, its best shadow replaces
//! the flying network only if it predicts the held-back pairs better (double buffering).
//!
//! - **Model.** A fire point's position in, its position one span Δp later out, as
//!   `p + s·net((p − c)/r)`: the input is the point in its zone's [`Frame`](crate::map::Frame) (centre `c`, RMS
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
//!   the network [`LANES`](crate::nn::LANES) at a time, with the same bits as one at a time.
//!   [`Predictor::train_slice`] does a bounded slice of this work, so one retraining spreads
//!   across control ticks.
//! - **Schedule.** A retraining starts at each `predictor.retrain_at_s` time (deferred until
//!   the history holds a span), every `predictor.retrain_every_s`, and adaptively when the
//!   folds' smoothed disagreement between observed points and the predicted belief exceeds
//!   `predictor.adaptive_threshold_m`.
//! - **Kind.** With `predictor.kind = extrapolation` nothing is retrained, and the map
//!   advances by last-displacement extrapolation of the history instead of the network
//!   ([`Forecaster`], [`Predictor::forecaster`]).
//!
//! One tick of the tracker: fold observations into the map, then [`Predictor::step`] (records
//! a snapshot every Δk — *before* the map is advanced, so that the snapshot still knows which
//! points were observed — starts a due retraining and runs one slice), then
//! [`Map::advance`](crate::map::Map::advance) with [`Predictor::forecaster`] every Δk.
//!
//! # Memory
//! `size_of::<Predictor<1024, 11, 1024>>()`: history 11 × 5136 bytes, pairs 1024 × 24, shuffle
//! order 1024 × 2, three models and the gradient 4 × 4168, Adam 2 × 4168, a spatial hash for
//! the earlier front 2·1024 + 2·1024 bytes, its rings' frame sums 64 × 24, the lane trace
//! 3200, and a few scalars: 121 056 bytes on x86-64 in all (printed by `benches/benches/predictor.rs`). No heap.
//!
//! # Panics
//! Never.

mod forecaster;
mod model;
mod pairing;
#[cfg(test)]
mod tests;
mod train;

use crate::config::MapConfig;
use crate::config::PredictorConfig;
use crate::config::PredictorKind;
use crate::geometry::Vec2;
use crate::map;
use crate::map::FoldReport;
use crate::map::FrameSum;
use crate::map::MAX_RINGS;
use crate::map::Map;
use crate::nn::Adam;
use crate::nn::Net;
use crate::nn::SplitMix64;
use crate::nn::TraceLanes;
use core::mem::MaybeUninit;
pub use forecaster::{Extrapolation, Forecaster};
pub use model::{FixedFrame, FixedModel, Model};
use train::Phase;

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
    /// `predictor.kind` is extrapolation: there is no network to retrain.
    NoNetwork,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFiniteTime => "predictor: time is not finite",
            Self::TimeWentBackwards => "predictor: time is earlier than the previous call's",
            Self::Busy => "predictor: a retraining is already running",
            Self::NotEnoughHistory => "predictor: no front one span before the latest snapshot",
            Self::HistoryCapacity => "predictor: the history window needs more snapshots than it holds",
            Self::NoNetwork => "predictor: predictor.kind is extrapolation, which has no network to retrain",
        })
    }
}

impl core::error::Error for Error {}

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

impl<const N: usize> Snapshot<N> {
    /// Never taken.
    const EMPTY: Self = Self {
        t_s: f32::NEG_INFINITY,
        seq: 0,
        len: 0,
        x: [0; N],
        y: [0; N],
        flags: [0; N],
        rings: heapless::Vec::new(),
    };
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

fn quantise(v: f32) -> u16 {
    // `as` saturates into [0, 65535] and maps NaN to 0.
    (v + 0.5) as u16
}

impl<const N: usize, const S: usize, const P: usize> Predictor<N, S, P> {
    /// A predictor whose flying network is a fresh one drawn from `seed` (persistence until
    /// the first retraining swaps in a better one).
    ///
    /// # Errors
    /// [`crate::Error::Config`] for a bad configuration, [`Error::HistoryCapacity`] when the
    /// window needs more than `S` snapshots.
    pub fn new(config: &PredictorConfig, map: &MapConfig, seed: u64) -> Result<Self, crate::Error> {
        crate::in_place::by_value(|slot| Self::new_in(slot, config, map, seed))
    }

    /// [`Predictor::new`] built in place in `slot`: no predictor-sized value passes through
    /// the stack.
    ///
    /// # Errors
    /// As [`Predictor::new`]; `slot` is then untouched.
    #[allow(unsafe_code)]
    pub fn new_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        config: &PredictorConfig,
        map: &MapConfig,
        seed: u64,
    ) -> Result<&'s mut Self, crate::Error> {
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
        let p = slot.as_mut_ptr();
        // SAFETY: `p` is valid for writes and aligned (it comes from a `&mut MaybeUninit`).
        // Each field is written once through a raw place, which makes no reference to the
        // uninitialised struct (the history one snapshot at a time, within the array); the
        // exhaustive pattern below names every field, so a new one cannot be left out
        // unnoticed.
        unsafe {
            (&raw mut (*p).config).write(config.clone());
            (&raw mut (*p).quant).write(Vec2::new(map.width_m / 65_535.0, map.height_m / 65_535.0));
            (&raw mut (*p).flying).write(flying);
            (&raw mut (*p).shadow).write(flying);
            (&raw mut (*p).best).write(flying);
            (&raw mut (*p).grad).write(Net::ZERO);
            (&raw mut (*p).adam).write(Adam::NEW);
            (&raw mut (*p).trace).write(TraceLanes::ZERO);
            (&raw mut (*p).rng).write(rng);
            let history = (&raw mut (*p).history).cast::<Snapshot<N>>();
            for k in 0..S {
                history.add(k).write(Snapshot::EMPTY);
            }
            (&raw mut (*p).history_next).write(0);
            (&raw mut (*p).history_count).write(0);
            (&raw mut (*p).history_seq).write(0);
            (&raw mut (*p).pairs).write(heapless::Vec::new());
            (&raw mut (*p).order).write([0; P]);
            (&raw mut (*p).train_count).write(0);
            (&raw mut (*p).pair_serial).write(0);
            (&raw mut (*p).heads).write([NIL; BUCKETS]);
            (&raw mut (*p).next).write([NIL; N]);
            (&raw mut (*p).frames).write([FrameSum::ZERO; MAX_RINGS]);
            (&raw mut (*p).cell_m).write((0.25 * config.pair_search_m).max(1.0));
            (&raw mut (*p).phase).write(Phase::Idle);
            (&raw mut (*p).job).write(None);
            (&raw mut (*p).schedule_next).write(0);
            (&raw mut (*p).disagreement_m).write(None);
            (&raw mut (*p).last_adaptive_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).last_start_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).last_now_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).last_outcome).write(None);
            (&raw mut (*p).reach_m).write(None);
        }
        let _every_field_written = |predictor: &Self| {
            let Self {
                config: _,
                quant: _,
                flying: _,
                shadow: _,
                best: _,
                grad: _,
                adam: _,
                trace: _,
                rng: _,
                history: _,
                history_next: _,
                history_count: _,
                history_seq: _,
                pairs: _,
                order: _,
                train_count: _,
                pair_serial: _,
                heads: _,
                next: _,
                frames: _,
                cell_m: _,
                phase: _,
                job: _,
                schedule_next: _,
                disagreement_m: _,
                last_adaptive_s: _,
                last_start_s: _,
                last_now_s: _,
                last_outcome: _,
                reach_m: _,
            } = predictor;
        };
        // SAFETY: every field was written above.
        Ok(unsafe { slot.assume_init_mut() })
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
            let pushed = snap.rings.push((start as u16, end as u16));
            debug_assert!(pushed.is_ok(), "a map holds at most MAX_RINGS rings, the snapshot's capacity");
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

    /// Which retraining is due at `now_s`, if any (scheduled first; never with
    /// `predictor.kind = extrapolation`).
    pub fn due(&self, now_s: f32) -> Option<Trigger> {
        if self.config.kind == PredictorKind::Extrapolation {
            return None;
        }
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
    /// before the latest snapshot; [`Error::NoNetwork`] with `predictor.kind = extrapolation`.
    pub fn start_retrain(&mut self) -> Result<(), Error> {
        let now = self.latest().map_or(f32::NEG_INFINITY, |s| s.t_s);
        self.start(now, Trigger::Manual)
    }

    fn start(&mut self, now_s: f32, trigger: Trigger) -> Result<(), Error> {
        if self.config.kind == PredictorKind::Extrapolation {
            return Err(Error::NoNetwork);
        }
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
            .iter()
            .take(windows)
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

    /// Whether point `k` of snapshot `slot` was observed in the Δk before it.
    fn observed(&self, slot: usize, k: usize) -> bool {
        self.history.get(slot).and_then(|s| s.flags.get(k)).is_some_and(|f| f & OBSERVED != 0)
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
}
