//! How close the team's beliefs are to the fire (eq 15), with and without prediction:
//! `summary.json`'s `prediction`.
//!
//! Every [`EVERY_S`] from [`FROM_S`] on, each flying UAV's own belief map is compared with the
//! true front at that time: accuracy = 1 − area(belief Δ truth) / area(truth). Each UAV folds
//! its teammates' broadcast observations as well as its own, but a dropped message or a
//! failed teammate leaves the maps apart, so every member is scored and a score reports their
//! mean and the worst. Next to each, the same belief *without* prediction: a twin flight
//! computer that gets that UAV's inputs tick by tick
//! ([`Tracker::step_unpredicted`](firetrack_core::tracker::Tracker::step_unpredicted)), so its
//! unobserved points stay where they were last seen; and the same belief *extrapolated*: a
//! second twin flying `predictor.kind = extrapolation`
//! ([`Tracker::step_belief`](firetrack_core::tracker::Tracker::step_belief)), whose
//! unobserved points move every Δk as they moved from its own belief one span earlier: the
//! predictor's baseline without learning. The twins plan nothing and send nothing; the run is
//! the same with or without them. A UAV that fails is no longer scored.

use std::fmt;

use firetrack_core::config::{Config, PredictorKind};
use firetrack_core::link::Key;
use firetrack_core::tracker::{self, Member, TickInput};
use serde::Serialize;

use super::policy::{Belief, Computer};
use super::truth::Frame;
use crate::predict_eval::accuracy;
use crate::predict_eval::{belief_rings, region};

/// First scored time, s.
pub const FROM_S: f64 = 600.0;
/// Time between scores, s.
pub const EVERY_S: f64 = 100.0;

/// One score of the team.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// When, s.
    pub t_s: f64,
    /// The scored UAVs' mean belief accuracy (eq 15).
    pub accuracy: f64,
    /// The lowest of them.
    pub worst_accuracy: f64,
    /// The scored UAVs' mean accuracy of the same beliefs without prediction.
    pub unpredicted_accuracy: f64,
    /// The lowest of those.
    pub unpredicted_worst_accuracy: f64,
    /// The scored UAVs' mean accuracy of the same beliefs extrapolated instead of predicted.
    pub extrapolated_accuracy: f64,
    /// The lowest of those.
    pub extrapolated_worst_accuracy: f64,
    /// Each scored UAV's.
    pub uavs: Vec<UavSample>,
}

/// One UAV's score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct UavSample {
    /// Team id.
    pub id: usize,
    /// Its belief's accuracy (eq 15).
    pub accuracy: f64,
    /// The accuracy of the same belief without prediction.
    pub unpredicted_accuracy: f64,
    /// Points in its belief.
    pub points: usize,
    /// Points in the belief without prediction.
    pub unpredicted_points: usize,
    /// The accuracy of the same belief extrapolated instead of predicted.
    pub extrapolated_accuracy: f64,
    /// Points in the extrapolated belief.
    pub extrapolated_points: usize,
}

/// From when the belief scores are summed up, s: the first 2000 s are the fire's first
/// sightings, whose score says little about the tracker.
pub const FIGURES_FROM_S: f64 = 2000.0;

/// The scores from [`FIGURES_FROM_S`] in a few figures, over every scored UAV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeliefFigures {
    /// Mean of the scores' team means.
    pub mean: f64,
    /// The lowest UAV's mean over its scores.
    pub worst_uav_mean: f64,
    /// The lowest single UAV score.
    pub lowest: f64,
    /// Mean of the scores' team means without prediction.
    pub unpredicted_mean: f64,
    /// UAV scores (one UAV at one time).
    pub scores: usize,
    /// UAV scores below the same UAV's belief without prediction.
    pub below_unpredicted: usize,
    /// Mean of the scores' team means extrapolated instead of predicted.
    pub extrapolated_mean: f64,
    /// UAV scores below the same UAV's extrapolated belief.
    pub below_extrapolated: usize,
}

impl BeliefFigures {
    /// The figures of `samples` from [`FIGURES_FROM_S`]; `None` when none is that late.
    pub fn from_2000_s(samples: &[Sample]) -> Option<Self> {
        let later: Vec<&Sample> = samples.iter().filter(|p| p.t_s >= FIGURES_FROM_S).collect();
        if later.is_empty() {
            return None;
        }
        let n = later.len() as f64;
        let mut per_uav: std::collections::BTreeMap<usize, (f64, usize)> = std::collections::BTreeMap::new();
        for u in later.iter().flat_map(|p| &p.uavs) {
            let e = per_uav.entry(u.id).or_default();
            e.0 += u.accuracy;
            e.1 += 1;
        }
        let uav_scores = || later.iter().flat_map(|p| &p.uavs);
        Some(Self {
            mean: later.iter().map(|p| p.accuracy).sum::<f64>() / n,
            worst_uav_mean: per_uav
                .values()
                .map(|(sum, k)| sum / *k as f64)
                .reduce(f64::min)
                .unwrap_or(f64::NAN),
            lowest: uav_scores().map(|u| u.accuracy).reduce(f64::min).unwrap_or(f64::NAN),
            unpredicted_mean: later.iter().map(|p| p.unpredicted_accuracy).sum::<f64>() / n,
            scores: uav_scores().count(),
            below_unpredicted: uav_scores().filter(|u| u.accuracy < u.unpredicted_accuracy).count(),
            extrapolated_mean: later.iter().map(|p| p.extrapolated_accuracy).sum::<f64>() / n,
            below_extrapolated: uav_scores().filter(|u| u.accuracy < u.extrapolated_accuracy).count(),
        })
    }
}

/// Why the scoring twins could not be built or stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// More UAVs than a team id holds.
    TeamTooLarge,
    /// A twin refused its configuration.
    Twin {
        /// The UAV's number, from 1.
        uav: usize,
        /// The flight computer's refusal.
        source: firetrack_core::Error,
    },
    /// A twin refused an input its original accepted.
    TwinStep {
        /// The UAV's number, from 1.
        uav: usize,
        /// The tick's time, s.
        t_s: f32,
        /// The flight computer's refusal.
        source: tracker::Error,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TeamTooLarge => f.write_str("a team of more than 255 UAVs"),
            Self::Twin { uav, source } => write!(f, "the scoring twin of uav{uav}: {source}"),
            Self::TwinStep { uav, t_s, source } => {
                write!(f, "the scoring twin of uav{uav} at {t_s} s: {source}")
            }
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::TeamTooLarge => None,
            Self::Twin { source, .. } => Some(source),
            Self::TwinStep { source, .. } => Some(source),
        }
    }
}

/// The twins and the scores so far.
pub struct Scorer {
    twins: Vec<Box<Computer>>,
    extrapolated: Vec<Box<Computer>>,
    next_s: f64,
    samples: Vec<Sample>,
}

impl Scorer {
    /// Twins of the team's flight computers: `members[k]` is UAV `k`'s configuration and
    /// seed, in the mission sealed under `key`; scoring from [`FROM_S`].
    ///
    /// # Errors
    /// [`Error::TeamTooLarge`], or [`Error::Twin`]: a flight computer's refusal of its
    /// configuration, naming the UAV.
    pub fn new(members: &[(Config, u64)], key: &Key) -> Result<Self, Error> {
        let team_size = u8::try_from(members.len()).map_err(|_| Error::TeamTooLarge)?;
        let twin = |flight: &Config, seed: u64, id: u8| {
            Computer::new(flight, key, Member { id, team_size }, seed)
                .map(Box::new)
                .map_err(|source| Error::Twin { uav: usize::from(id) + 1, source })
        };
        let twins = members
            .iter()
            .zip(0u8..)
            .map(|((flight, seed), id)| twin(flight, *seed, id))
            .collect::<Result<_, _>>()?;
        let extrapolated = members
            .iter()
            .zip(0u8..)
            .map(|((flight, seed), id)| {
                let mut flight = flight.clone();
                flight.predictor.kind = PredictorKind::Extrapolation;
                twin(&flight, *seed, id)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { twins, extrapolated, next_s: FROM_S, samples: Vec::new() })
    }

    /// Gives UAV `k`'s twin the input its original was given (after the original accepted it).
    ///
    /// # Errors
    /// [`Error::TwinStep`]: the twin's refusal, which its original accepted, naming the UAV
    /// and time.
    pub fn observe(&mut self, k: usize, input: &TickInput<'_>) -> Result<(), Error> {
        let refused = |source| Error::TwinStep { uav: k + 1, t_s: input.now_s, source };
        if let Some(twin) = self.twins.get_mut(k) {
            twin.step_unpredicted(input).map_err(refused)?;
        }
        if let Some(twin) = self.extrapolated.get_mut(k) {
            twin.step_belief(input).map_err(refused)?;
        }
        Ok(())
    }

    /// Scores each flying UAV's belief (`beliefs[k]`, `None` for one that failed) and its
    /// twin's against `truth` when a score is due at `t_s`.
    pub fn score(&mut self, t_s: f64, beliefs: &[Option<&Belief>], truth: &Frame) {
        if t_s + 1e-9 < self.next_s {
            return;
        }
        self.next_s += EVERY_S;
        let true_rings: Vec<Vec<(f64, f64)>> =
            truth.rings().map(|r| r.iter().map(|p| (f64::from(p.x), f64::from(p.y))).collect()).collect();
        let true_region = region(&true_rings);
        // Only eq 15's area score is reported: the overlay for the symmetric difference alone,
        // not the zones, intersection and cell scores of a full `accuracy::compare`.
        let score = |map: &Belief| {
            let r = region(&belief_rings(map));
            accuracy::accuracy(accuracy::symmetric_difference_m2(&r, &true_region), &true_region)
        };
        let uavs: Vec<UavSample> = beliefs
            .iter()
            .zip(self.twins.iter().zip(&self.extrapolated))
            .enumerate()
            .filter_map(|(id, (belief, (twin, extrapolated)))| {
                let belief = (*belief)?;
                Some(UavSample {
                    id,
                    accuracy: score(belief),
                    unpredicted_accuracy: score(twin.map()),
                    points: belief.len(),
                    unpredicted_points: twin.map().len(),
                    extrapolated_accuracy: score(extrapolated.map()),
                    extrapolated_points: extrapolated.map().len(),
                })
            })
            .collect();
        if uavs.is_empty() {
            return;
        }
        let n = uavs.len() as f64;
        let mean = |f: fn(&UavSample) -> f64| uavs.iter().map(f).sum::<f64>() / n;
        let worst = |f: fn(&UavSample) -> f64| uavs.iter().map(f).reduce(f64::min).unwrap_or(f64::NAN);
        self.samples.push(Sample {
            t_s,
            accuracy: mean(|u| u.accuracy),
            worst_accuracy: worst(|u| u.accuracy),
            unpredicted_accuracy: mean(|u| u.unpredicted_accuracy),
            unpredicted_worst_accuracy: worst(|u| u.unpredicted_accuracy),
            extrapolated_accuracy: mean(|u| u.extrapolated_accuracy),
            extrapolated_worst_accuracy: worst(|u| u.extrapolated_accuracy),
            uavs,
        });
    }

    /// The scores.
    pub fn finish(self) -> Vec<Sample> {
        self.samples
    }
}
