//! How close the team's belief is to the fire (eq 15), with and without prediction:
//! `summary.json`'s `prediction`.
//!
//! Every [`EVERY_S`] from [`FROM_S`] on, UAV 1's belief map — it folds its teammates'
//! observations as well as its own, so it is the team's belief — is compared with the true
//! front at that time: accuracy = 1 − area(belief Δ truth) / area(truth). Next to it, the same
//! belief *without* prediction: a twin flight computer that gets UAV 1's inputs tick by tick
//! ([`Tracker::step_unpredicted`](firetrack_core::tracker::Tracker::step_unpredicted)), so its
//! unobserved points stay where they were last seen. The twin plans nothing and sends
//! nothing; the run is the same with or without it. Scoring stops if UAV 1 fails.

use firetrack_core::config::Config;
use firetrack_core::link::Key;
use firetrack_core::map::Map;
use firetrack_core::tracker::{Member, TickInput};
use serde::Serialize;

use super::policy::Computer;
use super::truth::Frame;
use crate::predict_eval::accuracy;
use crate::predict_eval::{belief_rings, region};

/// First scored time, s.
pub const FROM_S: f64 = 600.0;
/// Time between scores, s.
pub const EVERY_S: f64 = 100.0;

/// One score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// When, s.
    pub t_s: f64,
    /// The belief's accuracy (eq 15).
    pub accuracy: f64,
    /// The accuracy of the same belief without prediction.
    pub unpredicted_accuracy: f64,
    /// Points in the belief.
    pub points: usize,
    /// Points in the belief without prediction.
    pub unpredicted_points: usize,
}

/// The twin and the scores so far.
pub struct Scorer {
    twin: Box<Computer>,
    next_s: f64,
    samples: Vec<Sample>,
}

impl Scorer {
    /// A twin of the flight computer `member` of `flight` in the mission sealed under `key`,
    /// scoring from [`FROM_S`].
    ///
    /// # Errors
    /// The flight computer's refusal of the configuration.
    pub fn new(flight: &Config, key: &Key, member: Member, seed: u64) -> Result<Self, String> {
        let twin = Box::new(Computer::new(flight, key, member, seed).map_err(|e| e.to_string())?);
        Ok(Self { twin, next_s: FROM_S, samples: Vec::new() })
    }

    /// Gives the twin the input its original was given (after the original accepted it).
    ///
    /// # Errors
    /// The twin's refusal, which its original accepted: a message naming the time.
    pub fn observe(&mut self, input: &TickInput<'_>) -> Result<(), String> {
        self.twin
            .step_unpredicted(input)
            .map_err(|e| format!("the unpredicted twin of uav1 at {} s: {e}", input.now_s))
    }

    /// Scores `belief` and the twin's against `truth` when a score is due at `t_s`.
    pub fn score(&mut self, t_s: f64, belief: &Map<1024>, truth: &Frame) {
        if t_s + 1e-9 < self.next_s {
            return;
        }
        self.next_s += EVERY_S;
        let true_rings: Vec<Vec<(f64, f64)>> =
            truth.rings().map(|r| r.iter().map(|p| (f64::from(p.x), f64::from(p.y))).collect()).collect();
        let true_region = region(&true_rings);
        // Only eq 15's area score is reported: the overlay for the symmetric difference alone,
        // not the zones, intersection and cell scores of a full `accuracy::compare`.
        let score = |map: &Map<1024>| {
            let r = region(&belief_rings(map));
            accuracy::accuracy(accuracy::symmetric_difference_m2(&r, &true_region), &true_region)
        };
        self.samples.push(Sample {
            t_s,
            accuracy: score(belief),
            unpredicted_accuracy: score(self.twin.map()),
            points: belief.len(),
            unpredicted_points: self.twin.map().len(),
        });
    }

    /// The scores.
    pub fn finish(self) -> Vec<Sample> {
        self.samples
    }
}
