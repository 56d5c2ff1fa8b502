//! The forecast models: a network with its output unit ([`Model`]) and the same model in
//! Q16.16 ([`FixedModel`]).

use crate::geometry::Vec2;
use crate::map::Forecast;
use crate::map::Frame;
use crate::math;
use crate::nn;
use crate::nn::FixedMlp;
use crate::nn::LANES;
use crate::nn::Net;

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
    /// Farthest a point moves in one span, m: the spread envelope ([`Predictor::reach_m`](super::Predictor::reach_m)).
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
    pub(super) fn target(&self, from: Vec2, to: Vec2) -> [f32; 2] {
        let d = (to - from) * (1.0 / self.scale_m);
        [d.x, d.y]
    }

    /// Position one span after `p` given the network's output `y`: the displacement, no
    /// longer than `reach_m`. (A non-finite one stays so: the map refuses the move.)
    #[inline]
    pub(super) fn output(&self, p: Vec2, y: [f32; 2]) -> Vec2 {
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
    /// [`Forecast::forecast`], several times faster (and faster again in AVX2 registers on an
    /// x86-64 host that has them, [`crate::simd`]).
    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            // SAFETY: `simd::assume_avx2`'s caller promised that this CPU has AVX2.
            #[allow(unsafe_code, reason = "a target-feature function, called once the host detected it")]
            unsafe {
                batch_avx2(self, frame, points);
            }
            return;
        }
        batch(self, frame, points);
    }
}

/// [`batch`] compiled for AVX2: the same operations in 256-bit registers, the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn batch_avx2(model: &Model, frame: &Frame, points: &mut [Vec2]) {
    batch(model, frame, points);
}

/// [`Model`]'s batched forecast.
#[inline(always)]
fn batch(model: &Model, frame: &Frame, points: &mut [Vec2]) {
    // Frame::input's reciprocal, once: the same operations, so the same bits.
    let inv = 1.0 / frame.radius_m;
    for chunk in points.chunks_mut(LANES) {
        let mut x = [[0.0; LANES]; 2];
        let [xs, ys] = &mut x;
        for ((p, a), b) in chunk.iter().zip(xs.iter_mut()).zip(ys.iter_mut()) {
            let u = (*p - frame.centre) * inv;
            [*a, *b] = [u.x, u.y];
        }
        let [yx, yy] = model.net.forward_lanes(&x);
        for ((p, dx), dy) in chunk.iter_mut().zip(yx).zip(yy) {
            *p = model.output(*p, [dx, dy]);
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
