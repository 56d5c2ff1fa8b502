//! What advances the map every Δk (`predictor.kind`): the flying network, or last-displacement
//! extrapolation of the predictor's own history.

use super::{Model, Predictor};
use crate::config::PredictorKind;
use crate::geometry::Vec2;
use crate::map::FrameSum;
use crate::map::{Forecast, Frame};

/// What the map advances with ([`Predictor::forecaster`]). It is a [`Forecast`] itself, but
/// the tracker matches it and advances with the [`Model`] directly, so that the network's
/// advance is compiled for it alone (through the enum, the M4F's advance tick took 51 k more
/// instructions).
#[derive(Clone, Copy, Debug)]
pub enum Forecaster<'a, const N: usize, const S: usize, const P: usize> {
    /// The flying network.
    Network(&'a Model),
    /// Last-displacement extrapolation.
    Extrapolation(Extrapolation<'a, N, S, P>),
}

/// Last-displacement extrapolation: a point at `p` whose nearest point (edges included)
/// on the belief one span earlier is `q` moves to `p + (p − q)·span/dt`, `dt` the time
/// between the two, when `q` is at a vertex observed in the Δk before that belief, or
/// next to one. A point with nothing there within `predictor.pair_search_m` (a new ring)
/// or only a predicted one stays, as does every point before the history holds an
/// earlier belief: a move measured from a predicted belief repeats the forecast's own
/// error, and a point corrected by an observation would keep the correction's jump as
/// its speed until it is seen again (three-zones, 2 UAVs, extrapolating predicted points
/// too: the belief at 56 % from 2000 s, against 95.8 % observed ones only).
#[derive(Clone, Copy, Debug)]
pub struct Extrapolation<'a, const N: usize, const S: usize, const P: usize> {
    /// The predictor whose history holds the earlier belief, filed in its spatial hash.
    predictor: &'a Predictor<N, S, P>,
    /// The history slot of the earlier belief, `None` without one.
    earlier: Option<usize>,
    /// `span / dt`.
    scale: f32,
}

impl<const N: usize, const S: usize, const P: usize> Extrapolation<'_, N, S, P> {
    /// Whether the history held a belief to extrapolate from (without one, every point stays).
    pub fn has_earlier(&self) -> bool {
        self.earlier.is_some()
    }
}

impl<const N: usize, const S: usize, const P: usize> Forecast for Extrapolation<'_, N, S, P> {
    fn span_s(&self) -> f32 {
        self.predictor.config.span_s as f32
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        let Some(slot) = self.earlier else { return p };
        match self.predictor.nearest_source(slot, p) {
            Some((q, vertex)) if self.predictor.observed(slot, vertex) => p + (p - q) * self.scale,
            _ => p,
        }
    }
}

impl<const N: usize, const S: usize, const P: usize> Forecast for Forecaster<'_, N, S, P> {
    fn span_s(&self) -> f32 {
        match self {
            Self::Network(model) => model.span_s(),
            Self::Extrapolation(e) => e.span_s(),
        }
    }

    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2 {
        match self {
            Self::Network(model) => model.forecast(frame, p),
            Self::Extrapolation(e) => e.forecast(frame, p),
        }
    }

    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        match self {
            Self::Network(model) => model.forecast_batch(frame, points),
            Self::Extrapolation(e) => e.forecast_batch(frame, points),
        }
    }
}

impl<const N: usize, const S: usize, const P: usize> Predictor<N, S, P> {
    /// What advances the map at `now_s` (call it after [`Predictor::step`] recorded that
    /// tick's snapshot): the flying network, or with `predictor.kind = extrapolation` the
    /// history's belief nearest one span before `now_s` (at least Δk/2 before it), filed in
    /// the spatial hash for the forecast's nearest-point searches.
    pub fn forecaster(&mut self, now_s: f32) -> Forecaster<'_, N, S, P> {
        if self.config.kind == PredictorKind::Network {
            return Forecaster::Network(&self.flying);
        }
        let span = self.config.span_s as f32;
        let half_dk = 0.5 * self.config.sample_interval_s as f32;
        let mut earlier: Option<(usize, f32)> = None;
        for slot in self.slots_newest_first() {
            let Some(s) = self.history.get(slot) else { continue };
            let off = (now_s - span - s.t_s).abs();
            if s.t_s < now_s - half_dk && earlier.is_none_or(|(_, best)| off < best) {
                earlier = Some((slot, off));
            }
        }
        let earlier = earlier.map(|(slot, _)| slot);
        let mut scale = 1.0;
        if let Some(slot) = earlier {
            let (t_s, len) = self.history.get(slot).map_or((now_s, 0), |s| (s.t_s, s.len));
            scale = span / (now_s - t_s);
            self.heads = [super::NIL; super::BUCKETS];
            self.frames = [FrameSum::ZERO; crate::map::MAX_RINGS];
            self.file_points(slot, 0, len);
        }
        Forecaster::Extrapolation(Extrapolation { predictor: self, earlier, scale })
    }
}
