//! A retraining, one bounded slice at a time: pairing, scoring the flying network, and epochs
//! of shuffle, train and validate.

use super::model::Model;
use super::{BUCKETS, End, NIL, Outcome, Pair, Predictor, Slice, Status, UNIT};
use crate::invariant;
use crate::map::FrameSum;
use crate::map::MAX_RINGS;
use crate::math;
use crate::nn::LANES;
use crate::nn::Net;

/// The work a [`Predictor::train_slice`] may still do, and has done.
struct Meter {
    /// Ticks the slice may spend.
    pub(super) allowance: u32,
    pub(super) ticks: u32,
    pub(super) gradients: u32,
}

impl Meter {
    /// Spends `ticks` if the allowance holds them.
    pub(super) fn take(&mut self, ticks: u32) -> bool {
        if self.ticks + ticks > self.allowance {
            return false;
        }
        self.ticks += ticks;
        true
    }
}

/// What one phase step of a retraining leaves to [`Predictor::train_slice`].
enum Step {
    /// Go on: the phase advanced or changed.
    Next,
    /// The slice's budget is spent.
    OutOfBudget,
    /// The retraining ends.
    End(End),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Phase {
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

/// ½‖net(x) − t‖² for one pair.
fn pair_loss(model: &Model, pair: &Pair) -> f32 {
    let y = model.net.forward(&pair.input);
    let (dx, dy) = (y[0] - pair.target[0], y[1] - pair.target[1]);
    0.5 * (dx * dx + dy * dy)
}

impl<const N: usize, const S: usize, const P: usize> Predictor<N, S, P> {
    /// Runs at most `budget` sample-gradient evaluations' worth of the running retraining
    /// (nothing when none runs). Deterministic: the same sequence of slices, whatever their
    /// sizes, gives the same networks bit for bit.
    pub fn train_slice(&mut self, budget: u32) -> Slice {
        let mut meter = Meter { allowance: budget.saturating_mul(UNIT), ticks: 0, gradients: 0 };
        loop {
            if self.job.is_none() {
                return Slice { gradients: meter.gradients, ticks: meter.ticks, status: Status::Idle };
            }
            let step = match self.phase {
                Phase::Idle => {
                    self.job = None;
                    Step::Next
                }
                Phase::Pairing { window, filed, cursor } => self.pair_some(window, filed, cursor, &mut meter),
                Phase::Baseline { cursor, sum } => self.score_flying(cursor, sum, &mut meter),
                Phase::Shuffle { epoch, done } => self.shuffle_some(epoch, done, &mut meter),
                Phase::Train { epoch, cursor, in_batch } => {
                    self.train_some(epoch, cursor, in_batch, &mut meter)
                }
                Phase::Validate { epoch, cursor, sum } => self.validate_some(epoch, cursor, sum, &mut meter),
            };
            match step {
                Step::Next => {}
                Step::OutOfBudget => break,
                Step::End(end) => return self.finish(end, meter.gradients, meter.ticks),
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
        Slice { gradients: meter.gradients, ticks: meter.ticks, status }
    }

    /// Pairing: files the earlier front of window entry `window` (8 points a tick), then pairs
    /// the later front's points one a tick; once every entry is done, orders the pairs
    /// (training first, then the held-back) and moves on to scoring the flying network.
    fn pair_some(&mut self, window: usize, filed: usize, cursor: usize, meter: &mut Meter) -> Step {
        let entry = self.job.as_ref().and_then(|j| j.window.get(..j.windows)).and_then(|w| w.get(window));
        let Some(&(later, earlier, ls, es)) = entry else {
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
                return Step::End(End::TooFewPairs);
            }
            self.phase = Phase::Baseline { cursor: 0, sum: 0.0 };
            return Step::Next;
        };
        let intact = self.history.get(later).is_some_and(|s| s.seq == ls)
            && self.history.get(earlier).is_some_and(|s| s.seq == es);
        if !intact {
            return Step::End(End::HistoryOverwritten);
        }
        let earlier_len = self.history.get(earlier).map_or(0, |s| s.len);
        if filed < earlier_len {
            if !meter.take(1) {
                return Step::OutOfBudget;
            }
            let upto = (filed + 8).min(earlier_len);
            if filed == 0 {
                self.heads = [NIL; BUCKETS];
                self.frames = [FrameSum::default(); MAX_RINGS];
            }
            self.file_points(earlier, filed, upto);
            self.phase = Phase::Pairing { window, filed: upto, cursor };
            return Step::Next;
        }
        let later_len = self.history.get(later).map_or(0, |s| s.len);
        if cursor >= later_len {
            self.phase = Phase::Pairing { window: window + 1, filed: 0, cursor: 0 };
            return Step::Next;
        }
        if !meter.take(1) {
            return Step::OutOfBudget;
        }
        self.pair_point(later, earlier, cursor);
        self.phase = Phase::Pairing { window, filed, cursor: cursor + 1 };
        Step::Next
    }

    /// Baseline: the flying network's loss on the held-back pairs, one pair a step; at the
    /// end, the epochs this retraining runs (at least `min_gradients` sample gradients).
    fn score_flying(&mut self, cursor: usize, sum: f32, meter: &mut Meter) -> Step {
        let Some(index) = self.held_index(cursor) else {
            let loss = sum / self.held_count().max(1) as f32;
            let (floor, n) = (self.config.min_gradients, self.train_count.max(1) as u32);
            if let Some(j) = self.job.as_mut() {
                j.flying_loss = loss;
                j.best_loss = loss;
                j.epochs = self.config.epochs.max(floor.div_ceil(n));
            }
            self.phase = Phase::Shuffle { epoch: 0, done: 0 };
            return Step::Next;
        };
        if !meter.take(3) {
            return Step::OutOfBudget;
        }
        // The shadow is still the flying network, in this retraining's units.
        let loss = self.pairs.get(index).map_or(0.0, |p| pair_loss(&self.shadow, p));
        self.phase = Phase::Baseline { cursor: cursor + 1, sum: sum + loss };
        Step::Next
    }

    /// Shuffle: the training order of epoch `epoch`, Fisher–Yates, 16 swaps a tick; the
    /// retraining completes after its last epoch.
    fn shuffle_some(&mut self, epoch: u32, done: usize, meter: &mut Meter) -> Step {
        if epoch >= self.job.as_ref().map_or(0, |j| j.epochs) {
            return Step::End(End::Completed);
        }
        if !meter.take(1) {
            return Step::OutOfBudget;
        }
        let n = self.train_count;
        let upto = (done + 16).min(n);
        for i in done..upto {
            let remaining = (n - i) as u64;
            let j = i + (rand_core::Rng::next_u64(&mut self.rng) % remaining.max(1)) as usize;
            self.order.swap(i.min(P - 1), j.min(P - 1));
        }
        self.phase = if upto >= n {
            self.grad = Net::ZERO;
            Phase::Train { epoch, cursor: 0, in_batch: 0 }
        } else {
            Phase::Shuffle { epoch, done: upto }
        };
        Step::Next
    }

    /// Train: sample gradients in the shuffled order, up to [`LANES`] side by side (never
    /// across a batch or the budget: the same bits as one at a time, whatever the slicing),
    /// an optimiser step per batch.
    fn train_some(&mut self, epoch: u32, cursor: usize, in_batch: u32, meter: &mut Meter) -> Step {
        if cursor >= self.train_count {
            if in_batch > 0 && !self.optimiser_step(in_batch) {
                return Step::End(End::Diverged);
            }
            self.phase = Phase::Validate { epoch, cursor: 0, sum: 0.0 };
            return Step::Next;
        }
        let count = LANES
            .min(self.train_count - cursor)
            .min((self.config.batch_size - in_batch) as usize)
            .min(((meter.allowance - meter.ticks) / UNIT) as usize);
        if count == 0 {
            return Step::OutOfBudget;
        }
        let (mut x, mut t) = ([[0.0f32; LANES]; 2], [[0.0f32; LANES]; 2]);
        let picked =
            invariant::slice(self.order.get(cursor..cursor + count), "cursor + count <= train_count <= P");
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
        meter.gradients += count as u32;
        meter.ticks += count as u32 * UNIT;
        let (cursor, in_batch) = (cursor + count, in_batch + count as u32);
        if in_batch >= self.config.batch_size {
            if !self.optimiser_step(in_batch) {
                return Step::End(End::Diverged);
            }
            self.phase = Phase::Train { epoch, cursor, in_batch: 0 };
        } else {
            self.phase = Phase::Train { epoch, cursor, in_batch };
        }
        Step::Next
    }

    /// Validate: the shadow's loss on the held-back pairs after epoch `epoch`, one pair a
    /// step; the best shadow so far is kept.
    fn validate_some(&mut self, epoch: u32, cursor: usize, sum: f32, meter: &mut Meter) -> Step {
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
            return Step::Next;
        };
        if !meter.take(3) {
            return Step::OutOfBudget;
        }
        let loss = self.pairs.get(index).map_or(0.0, |p| pair_loss(&self.shadow, p));
        self.phase = Phase::Validate { epoch, cursor: cursor + 1, sum: sum + loss };
        Step::Next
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
}
