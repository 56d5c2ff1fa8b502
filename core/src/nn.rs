//! The predictor's network: a small multilayer perceptron whose shapes are in its type (§2.1–2.2).
//!
//! [`Mlp<IN, H, D, OUT>`](Mlp) is `IN` inputs, `D + 1` hidden layers of `H` tanh neurons (one
//! `IN → H` layer, then `D` layers `H → H`) and a linear `H → OUT` output. The dissertation's
//! network is [`Net`] = `Mlp<2, 10, 9, 2>`: 10 hidden layers of 10 neurons. Each layer is a
//! [`Dense<IN, OUT>`](Dense) over fixed arrays, so a layer that does not fit the next is a type
//! error and inference needs no `Result`.
//!
//! - Inference in `f32`: [`Mlp::forward`] for one input, [`Mlp::forward_lanes`] for [`LANES`]
//!   inputs side by side. Both add the products of a neuron in the same order (`Σ wᵢxᵢ` from
//!   `i = 0`, then the bias), so the batched form gives the same bits as the scalar one while
//!   vectorising across inputs; `tanh` is [`math::tanh`].
//! - Training: [`Mlp::forward_trace_lanes`] keeps the activations of [`LANES`] samples,
//!   [`Mlp::backward_lanes`] accumulates the gradient of `½‖y − t‖²` into a network-shaped
//!   buffer with the same bits as one sample at a time (the one-sample forms are the tests'
//!   reference), [`Adam`] steps with fixed memory.
//! - Initialisation from a seed: [`Mlp::init`] draws Glorot-uniform weights from any
//!   [`rand_core::Rng`] ([`SplitMix64`] is provided) and zeroes the output layer, so a fresh
//!   network predicts zero displacement — persistence — until it is trained.
//! - Fixed-point inference: [`FixedMlp`], Q16.16 weights and activations with 64-bit
//!   accumulators and a table `tanh` ([`tanh_q`], error ≤ [`TANH_Q_ERROR`]).
//!
//! # Memory
//! `size_of::<Net>()` is 1042 `f32` = 4168 bytes; [`TraceLanes`] of `Net` 800 `f32`; [`Adam`] of
//! `Net` two networks plus 12 bytes; [`FixedMlp`] of `Net` 4168 bytes. The `tanh` table is
//! 513 `i32` in flash.
//!
//! # Panics
//! Never.

use crate::invariant;
use crate::math;
use rand_core::Rng;

/// True when no element is NaN or infinite: every element is tested (no early exit), so the
/// loop vectorises; the trainer asks this of the whole network twice per optimiser step.
#[inline]
fn all_finite(x: &[f32]) -> bool {
    const EXPONENT: u32 = 0x7f80_0000;
    x.iter().fold(0u32, |bad, v| bad | u32::from(v.to_bits() & EXPONENT == EXPONENT)) == 0
}

/// Inputs evaluated side by side by [`Mlp::forward_lanes`].
pub const LANES: usize = 8;

/// The dissertation's network: 2 inputs, 10 hidden layers of 10 tanh neurons, 2 linear outputs.
pub type Net = Mlp<2, 10, 9, 2>;

/// A fully connected layer `y = W·x + b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<const IN: usize, const OUT: usize> {
    /// Weights, one row per output neuron.
    pub w: [[f32; IN]; OUT],
    /// Biases.
    pub b: [f32; OUT],
}

impl<const IN: usize, const OUT: usize> Dense<IN, OUT> {
    /// All zeros.
    pub const ZERO: Self = Self { w: [[0.0; IN]; OUT], b: [0.0; OUT] };

    /// `W·x + b`, each row summed from `i = 0`, then the bias added.
    #[inline]
    pub fn affine(&self, x: &[f32; IN]) -> [f32; OUT] {
        let mut y = self.b;
        for (yj, row) in y.iter_mut().zip(&self.w) {
            let mut acc = 0.0;
            for (w, xi) in row.iter().zip(x) {
                acc += w * xi;
            }
            *yj += acc;
        }
        y
    }

    /// [`Dense::affine`] for [`LANES`] inputs at once (`x[i][lane]`), same order per lane.
    /// The loop over inputs is outermost, so the `OUT × LANES` sums advance side by side (no
    /// chain of dependent additions) while each still adds its products from `i = 0`.
    // Inlined whole on x86-64, so an AVX2 caller (`crate::simd`) compiles it in 256-bit
    // registers; elsewhere the compiler chooses, as the firmware's instruction counts were
    // measured.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    #[cfg_attr(not(target_arch = "x86_64"), inline)]
    pub fn affine_lanes(&self, x: &[[f32; LANES]; IN]) -> [[f32; LANES]; OUT] {
        let mut acc = [[0.0f32; LANES]; OUT];
        for (i, xi) in x.iter().enumerate() {
            for (aj, row) in acc.iter_mut().zip(&self.w) {
                if let Some(w) = row.get(i) {
                    for (a, v) in aj.iter_mut().zip(xi) {
                        *a += w * v;
                    }
                }
            }
        }
        for (aj, bj) in acc.iter_mut().zip(&self.b) {
            for a in aj.iter_mut() {
                *a += bj; // IEEE addition commutes: the same bits as the scalar `b + Σ`
            }
        }
        acc
    }

    /// Backward pass of the affine map: adds `dz·xᵀ` and `dz` to `grad`, returns `Wᵀ·dz`.
    /// One sample at a time: the reference [`Dense::backward_lanes`] is tested against.
    #[cfg(test)]
    #[inline]
    pub fn backward(&self, x: &[f32; IN], dz: &[f32; OUT], grad: &mut Self) -> [f32; IN] {
        let mut dx = [0.0; IN];
        for (((row, grow), gb), d) in self.w.iter().zip(&mut grad.w).zip(&mut grad.b).zip(dz) {
            *gb += d;
            for (((w, gw), xi), dxi) in row.iter().zip(grow.iter_mut()).zip(x).zip(dx.iter_mut()) {
                *gw += d * xi;
                *dxi += w * d;
            }
        }
        dx
    }

    /// True when no weight or bias is NaN or infinite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        all_finite(self.w.as_flattened()) & all_finite(&self.b)
    }

    /// Multiplies every weight and bias by `k`.
    #[inline]
    pub fn scale(&mut self, k: f32) {
        // Two plain loops: a chained iterator stays scalar.
        for p in self.w.as_flattened_mut() {
            *p *= k;
        }
        for p in &mut self.b {
            *p *= k;
        }
    }

    /// The backward pass for the first `count` of [`LANES`] samples side by side: each
    /// gradient entry adds the lanes' terms in lane order and each `Wᵀ·dz` sums rows in row
    /// order, so the result has the same bits as `count` one-sample passes in turn.
    ///
    /// Laid out for vectorising: the gradient rows advance a whole row per lane (`x`
    /// transposed first), and `Wᵀ·dz` runs over all [`LANES`] (lanes past `count` hold
    /// whatever their inputs give and are never read into the gradient).
    #[inline]
    pub fn backward_lanes(
        &self,
        x: &[[f32; LANES]; IN],
        dz: &[[f32; LANES]; OUT],
        count: usize,
        grad: &mut Self,
    ) -> [[f32; LANES]; IN] {
        let count = count.min(LANES);
        let mut xt = [[0.0f32; IN]; LANES];
        for (i, xi) in x.iter().enumerate() {
            for (row, v) in xt.iter_mut().zip(xi) {
                if let Some(slot) = row.get_mut(i) {
                    *slot = *v;
                }
            }
        }
        let xt = invariant::slice(xt.get(..count), "count is clamped to LANES, the rows of xt");
        let mut dx = [[0.0f32; LANES]; IN];
        for (((row, grow), gb), d) in self.w.iter().zip(&mut grad.w).zip(&mut grad.b).zip(dz) {
            for (v, xl) in d.iter().zip(xt) {
                *gb += v;
                for (gw, xli) in grow.iter_mut().zip(xl) {
                    *gw += v * xli;
                }
            }
            for (w, dxi) in row.iter().zip(dx.iter_mut()) {
                for (dl, v) in dxi.iter_mut().zip(d) {
                    *dl += w * v;
                }
            }
        }
        dx
    }

    /// Glorot-uniform weights `U(±√(6 / (IN + OUT)))`, zero biases.
    pub fn init<R: Rng + ?Sized>(rng: &mut R) -> Self {
        let limit = math::sqrt(6.0 / (IN + OUT) as f32);
        let mut layer = Self::ZERO;
        for w in layer.w.as_flattened_mut() {
            *w = limit * (2.0 * unit(rng) - 1.0);
        }
        layer
    }

    fn params(&self) -> impl Iterator<Item = &f32> {
        self.w.as_flattened().iter().chain(&self.b)
    }

    fn params_mut(&mut self) -> impl Iterator<Item = &mut f32> {
        self.w.as_flattened_mut().iter_mut().chain(&mut self.b)
    }
}

/// `IN` inputs, `D + 1` hidden tanh layers of `H` neurons, a linear output of `OUT`.
///
/// # Errors
/// None: shapes are checked at compile time, inference cannot fail (a non-finite input gives
/// a non-finite output; [`Mlp::is_finite`] checks the parameters).
///
/// # Panics
/// Never.
///
/// # Memory
/// [`Mlp::PARAMS`] `f32` inline (4168 bytes for [`Net`]); inference uses `2·H` `f32` of stack
/// (`2·H·LANES` batched), training a [`TraceLanes`] of `(D + 1)·H·LANES` `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mlp<const IN: usize = 2, const H: usize = 10, const D: usize = 9, const OUT: usize = 2> {
    /// First hidden layer, `IN → H`.
    pub input: Dense<IN, H>,
    /// The other hidden layers, `H → H`.
    pub hidden: [Dense<H, H>; D],
    /// Linear output layer, `H → OUT`.
    pub output: Dense<H, OUT>,
}

/// The hidden activations of one forward pass, kept for the backward pass (the one-sample
/// reference of [`TraceLanes`]).
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trace<const H: usize, const D: usize> {
    /// Output of the first hidden layer.
    pub first: [f32; H],
    /// Outputs of the other hidden layers.
    pub rest: [[f32; H]; D],
}

#[cfg(test)]
impl<const H: usize, const D: usize> Trace<H, D> {
    /// All zeros.
    pub const ZERO: Self = Self { first: [0.0; H], rest: [[0.0; H]; D] };
}

/// The hidden activations of [`LANES`] forward passes side by side (`[neuron][lane]`), kept
/// for the backward pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceLanes<const H: usize, const D: usize> {
    /// Output of the first hidden layer.
    pub first: [[f32; LANES]; H],
    /// Outputs of the other hidden layers.
    pub rest: [[[f32; LANES]; H]; D],
}

impl<const H: usize, const D: usize> TraceLanes<H, D> {
    /// All zeros.
    pub const ZERO: Self = Self { first: [[0.0; LANES]; H], rest: [[[0.0; LANES]; H]; D] };
}

impl<const IN: usize, const H: usize, const D: usize, const OUT: usize> Mlp<IN, H, D, OUT> {
    /// All zeros (also the zero gradient).
    pub const ZERO: Self = Self { input: Dense::ZERO, hidden: [Dense::ZERO; D], output: Dense::ZERO };

    /// Number of weights and biases.
    pub const PARAMS: usize = IN * H + H + D * (H * H + H) + H * OUT + OUT;

    /// Glorot-uniform hidden layers drawn from `rng` in layer order, zero output layer: the
    /// fresh network's output is exactly zero for every input.
    pub fn init<R: Rng + ?Sized>(rng: &mut R) -> Self {
        let input = Dense::init(rng);
        let mut hidden = [Dense::ZERO; D];
        for layer in &mut hidden {
            *layer = Dense::init(rng);
        }
        Self { input, hidden, output: Dense::ZERO }
    }

    /// The network's output for one input.
    #[inline]
    pub fn forward(&self, x: &[f32; IN]) -> [f32; OUT] {
        let mut h = self.input.affine(x).map(math::tanh);
        for layer in &self.hidden {
            h = layer.affine(&h).map(math::tanh);
        }
        self.output.affine(&h)
    }

    /// [`Mlp::forward`] for [`LANES`] inputs side by side (`x[i][lane]`); the same bits per lane.
    // Inlined whole on x86-64, so an AVX2 caller (`crate::simd`) compiles it in 256-bit
    // registers; elsewhere the compiler chooses, as the firmware's instruction counts were
    // measured.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    #[cfg_attr(not(target_arch = "x86_64"), inline)]
    pub fn forward_lanes(&self, x: &[[f32; LANES]; IN]) -> [[f32; LANES]; OUT] {
        let mut h = self.input.affine_lanes(x);
        tanh_lanes(&mut h);
        for layer in &self.hidden {
            h = layer.affine_lanes(&h);
            tanh_lanes(&mut h);
        }
        self.output.affine_lanes(&h)
    }

    /// [`Mlp::forward`], keeping the hidden activations in `trace` (same bits).
    #[cfg(test)]
    #[inline]
    pub fn forward_trace(&self, x: &[f32; IN], trace: &mut Trace<H, D>) -> [f32; OUT] {
        trace.first = self.input.affine(x).map(math::tanh);
        let mut h = trace.first;
        for (layer, out) in self.hidden.iter().zip(trace.rest.iter_mut()) {
            h = layer.affine(&h).map(math::tanh);
            *out = h;
        }
        self.output.affine(&h)
    }

    /// Adds to `grad` the gradient of a loss whose derivative with respect to the output is
    /// `dy`, at the input `x` whose forward pass filled `trace`: one sample at a time, the
    /// reference [`Mlp::backward_lanes`] (what training runs) is tested against.
    #[cfg(test)]
    pub fn backward(&self, x: &[f32; IN], trace: &Trace<H, D>, dy: &[f32; OUT], grad: &mut Self) {
        let last = trace.rest.last().unwrap_or(&trace.first);
        let mut dh = self.output.backward(last, dy, &mut grad.output);
        for l in (0..D).rev() {
            let (Some(layer), Some(g), Some(out)) =
                (self.hidden.get(l), grad.hidden.get_mut(l), trace.rest.get(l))
            else {
                continue;
            };
            let input = l.checked_sub(1).and_then(|k| trace.rest.get(k)).unwrap_or(&trace.first);
            let dz = tanh_backward(&dh, out);
            dh = layer.backward(input, &dz, g);
        }
        let dz = tanh_backward(&dh, &trace.first);
        self.input.backward(x, &dz, &mut grad.input);
    }

    /// [`Mlp::forward_lanes`], keeping the hidden activations in `trace` (the same bits as
    /// a one-sample pass per lane).
    #[inline]
    pub fn forward_trace_lanes(
        &self,
        x: &[[f32; LANES]; IN],
        trace: &mut TraceLanes<H, D>,
    ) -> [[f32; LANES]; OUT] {
        let mut h = self.input.affine_lanes(x);
        tanh_lanes(&mut h);
        trace.first = h;
        for (layer, out) in self.hidden.iter().zip(trace.rest.iter_mut()) {
            h = layer.affine_lanes(&h);
            tanh_lanes(&mut h);
            *out = h;
        }
        self.output.affine_lanes(&h)
    }

    /// Adds to `grad` the gradient of a loss whose derivative with respect to the output is
    /// `dy`, for the first `count` lanes of a [`Mlp::forward_trace_lanes`] pass: the same bits
    /// as `count` one-sample passes, lane after lane.
    pub fn backward_lanes(
        &self,
        x: &[[f32; LANES]; IN],
        trace: &TraceLanes<H, D>,
        dy: &[[f32; LANES]; OUT],
        count: usize,
        grad: &mut Self,
    ) {
        let last = trace.rest.last().unwrap_or(&trace.first);
        let mut dh = self.output.backward_lanes(last, dy, count, &mut grad.output);
        for l in (0..D).rev() {
            let (Some(layer), Some(g), Some(out)) =
                (self.hidden.get(l), grad.hidden.get_mut(l), trace.rest.get(l))
            else {
                continue;
            };
            let input = l.checked_sub(1).and_then(|k| trace.rest.get(k)).unwrap_or(&trace.first);
            let dz = tanh_backward_lanes(&dh, out);
            dh = layer.backward_lanes(input, &dz, count, g);
        }
        let dz = tanh_backward_lanes(&dh, &trace.first);
        self.input.backward_lanes(x, &dz, count, &mut grad.input);
    }

    /// Every weight and bias, in layer order.
    pub fn params(&self) -> impl Iterator<Item = &f32> {
        self.input.params().chain(self.hidden.iter().flat_map(Dense::params)).chain(self.output.params())
    }

    /// Every weight and bias, mutably, in layer order.
    pub fn params_mut(&mut self) -> impl Iterator<Item = &mut f32> {
        self.input
            .params_mut()
            .chain(self.hidden.iter_mut().flat_map(Dense::params_mut))
            .chain(self.output.params_mut())
    }

    /// True when no parameter is NaN or infinite.
    pub fn is_finite(&self) -> bool {
        self.hidden.iter().fold(self.input.is_finite() & self.output.is_finite(), |ok, l| ok & l.is_finite())
    }

    /// Multiplies every parameter by `k`.
    pub fn scale(&mut self, k: f32) {
        self.input.scale(k);
        for layer in &mut self.hidden {
            layer.scale(k);
        }
        self.output.scale(k);
    }
}

#[cfg_attr(target_arch = "x86_64", inline(always))]
#[cfg_attr(not(target_arch = "x86_64"), inline)]
fn tanh_lanes<const H: usize>(h: &mut [[f32; LANES]; H]) {
    for v in h.as_flattened_mut() {
        *v = math::tanh(*v);
    }
}

/// `dh ⊙ (1 − y²)`: tanh's derivative from its output.
#[cfg(test)]
#[inline]
fn tanh_backward<const H: usize>(dh: &[f32; H], y: &[f32; H]) -> [f32; H] {
    let mut dz = [0.0; H];
    for ((z, d), v) in dz.iter_mut().zip(dh).zip(y) {
        *z = d * (1.0 - v * v);
    }
    dz
}

/// `dh ⊙ (1 − y²)` lane by lane: tanh's derivative from its output.
#[inline]
fn tanh_backward_lanes<const H: usize>(dh: &[[f32; LANES]; H], y: &[[f32; LANES]; H]) -> [[f32; LANES]; H] {
    let mut dz = [[0.0; LANES]; H];
    for ((z, d), v) in dz.as_flattened_mut().iter_mut().zip(dh.as_flattened()).zip(y.as_flattened()) {
        *z = d * (1.0 - v * v);
    }
    dz
}

/// A uniform draw in [0, 1) with 24 random bits.
#[inline]
pub fn unit<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Adam (Kingma & Ba) with its two moment buffers shaped like the network: fixed memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adam<const IN: usize, const H: usize, const D: usize, const OUT: usize> {
    m: Mlp<IN, H, D, OUT>,
    v: Mlp<IN, H, D, OUT>,
    beta1_t: f32,
    beta2_t: f32,
    steps: u32,
}

impl<const IN: usize, const H: usize, const D: usize, const OUT: usize> Adam<IN, H, D, OUT> {
    /// First-moment decay.
    pub const BETA1: f32 = ADAM_BETA1;
    /// Second-moment decay.
    pub const BETA2: f32 = ADAM_BETA2;
    /// Denominator floor.
    pub const EPSILON: f32 = ADAM_EPSILON;

    /// Zero moments.
    pub const NEW: Self = Self { m: Mlp::ZERO, v: Mlp::ZERO, beta1_t: 1.0, beta2_t: 1.0, steps: 0 };

    /// Forgets the moments (a new training sequence).
    pub fn reset(&mut self) {
        *self = Self::NEW;
    }

    /// Steps taken since the last reset.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// One step of size `rate` along the gradient `grad` (already averaged over the batch).
    pub fn step(&mut self, net: &mut Mlp<IN, H, D, OUT>, grad: &Mlp<IN, H, D, OUT>, rate: f32) {
        self.beta1_t *= Self::BETA1;
        self.beta2_t *= Self::BETA2;
        self.steps = self.steps.saturating_add(1);
        let step = rate * math::sqrt(1.0 - self.beta2_t) / (1.0 - self.beta1_t);
        // Layer by layer over flat slices (the loops vectorise; one iterator chain over all
        // parameters did not): the same operations per parameter, so the same bits.
        adam_dense(&mut net.input, &grad.input, &mut self.m.input, &mut self.v.input, step);
        let hidden = net.hidden.iter_mut().zip(&grad.hidden);
        for ((p, g), (m, v)) in hidden.zip(self.m.hidden.iter_mut().zip(self.v.hidden.iter_mut())) {
            adam_dense(p, g, m, v, step);
        }
        adam_dense(&mut net.output, &grad.output, &mut self.m.output, &mut self.v.output, step);
    }
}

fn adam_dense<const IN: usize, const OUT: usize>(
    p: &mut Dense<IN, OUT>,
    g: &Dense<IN, OUT>,
    m: &mut Dense<IN, OUT>,
    v: &mut Dense<IN, OUT>,
    step: f32,
) {
    adam_slice(
        p.w.as_flattened_mut(),
        g.w.as_flattened(),
        m.w.as_flattened_mut(),
        v.w.as_flattened_mut(),
        step,
    );
    adam_slice(&mut p.b, &g.b, &mut m.b, &mut v.b, step);
}

const ADAM_BETA1: f32 = 0.9;
const ADAM_BETA2: f32 = 0.999;
const ADAM_EPSILON: f32 = 1e-8;

/// The moments first, then the parameters [`LANES`] at a time: the square roots go through
/// [`math::sqrt_each`], which vectorises where a call per element does not; the operations
/// per parameter are the same, so the bits are.
#[inline]
fn adam_slice(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], step: f32) {
    for ((g, m), v) in g.iter().zip(m.iter_mut()).zip(v.iter_mut()) {
        *m = ADAM_BETA1 * *m + (1.0 - ADAM_BETA1) * g;
        *v = ADAM_BETA2 * *v + (1.0 - ADAM_BETA2) * (g * g);
    }
    for ((p, m), v) in p.chunks_mut(LANES).zip(m.chunks(LANES)).zip(v.chunks(LANES)) {
        let mut root = [0.0f32; LANES];
        for (r, v) in root.iter_mut().zip(v) {
            *r = *v;
        }
        let root = math::sqrt_each(root);
        for ((p, m), r) in p.iter_mut().zip(m).zip(&root) {
            *p -= step * *m / (r + ADAM_EPSILON);
        }
    }
}

/// SplitMix64 (Steele, Lea & Flood): a tiny, fast generator, ample for initialisation,
/// shuffling and training noise. Not for cryptography.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

/// SplitMix64's increment: 2⁶⁴ over the golden ratio.
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective mix of 64 bits (also a good hash of a seed).
#[inline]
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// A generator from its seed.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        mix(self.state)
    }
}

impl rand_core::TryRng for SplitMix64 {
    type Error = core::convert::Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok((SplitMix64::next_u64(self) >> 32) as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(SplitMix64::next_u64(self))
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in dst.chunks_mut(8) {
            for (d, s) in chunk.iter_mut().zip(SplitMix64::next_u64(self).to_le_bytes()) {
                *d = s;
            }
        }
        Ok(())
    }
}

/// Fractional bits of the Q16.16 format.
pub const FRAC_BITS: u32 = 16;

/// 1.0 in Q16.16.
pub const Q_ONE: i32 = 1 << FRAC_BITS;

/// `x` in Q16.16, rounded to nearest, saturating at the format's range (±32768).
#[inline]
pub fn to_q(x: f32) -> i32 {
    let y = x * Q_ONE as f32;
    // `as` saturates and maps NaN to 0.
    if y >= 0.0 { (y + 0.5) as i32 } else { (y - 0.5) as i32 }
}

/// A Q16.16 value as `f32` (exact for |q| < 2²⁴).
#[inline]
pub fn from_q(q: i32) -> f32 {
    q as f32 * (1.0 / Q_ONE as f32)
}

/// `tanh` table step is 2^−TANH_STEP_BITS = 1/64.
const TANH_STEP_BITS: u32 = 6;
const TANH_TABLE_LEN: usize = (8 << TANH_STEP_BITS) + 1;

/// `tanh(k/64)` for k = 0..=512 in Q16.16, built at compile time from [`math::tanh`].
static TANH_TABLE: [i32; TANH_TABLE_LEN] = tanh_table();

#[allow(clippy::indexing_slicing)] // evaluated at compile time: an index out of range fails the build
const fn tanh_table() -> [i32; TANH_TABLE_LEN] {
    let mut table = [0; TANH_TABLE_LEN];
    let mut k = 0;
    while k < TANH_TABLE_LEN {
        let y = math::tanh(k as f32 / (1 << TANH_STEP_BITS) as f32) * Q_ONE as f32;
        table[k] = (y + 0.5) as i32;
        k += 1;
    }
    table
}

/// Bound on `|tanh_q(x) − tanh(x)|` for every Q16.16 `x`, in real units (tested exhaustively
/// on [−9, 9]): linear interpolation between table points 1/64 apart errs by at most
/// `h²/8 · max|tanh''| = 2.35e-5`, the table's rounding by 7.7e-6, the interpolation's by
/// 7.6e-6 — 3.9e-5 in all.
pub const TANH_Q_ERROR: f32 = 3.9e-5;

/// `tanh` in Q16.16: odd, linear interpolation in a 513-entry table over [0, 8], ±`tanh 8`
/// beyond (within 2.3e-7 of ±1).
#[inline]
pub fn tanh_q(x: i32) -> i32 {
    const FRAC_MASK: u32 = (1 << (FRAC_BITS - TANH_STEP_BITS)) - 1;
    const HALF: i64 = 1 << (FRAC_BITS - TANH_STEP_BITS - 1);
    let a = x.unsigned_abs();
    let index = (a >> (FRAC_BITS - TANH_STEP_BITS)) as usize;
    let y = match (TANH_TABLE.get(index), TANH_TABLE.get(index + 1)) {
        (Some(&lo), Some(&hi)) => {
            let frac = i64::from(a & FRAC_MASK);
            lo + ((i64::from(hi - lo) * frac + HALF) >> (FRAC_BITS - TANH_STEP_BITS)) as i32
        }
        _ => TANH_TABLE.last().copied().unwrap_or(Q_ONE),
    };
    if x < 0 { -y } else { y }
}

/// A [`Dense`] layer in Q16.16.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedDense<const IN: usize, const OUT: usize> {
    /// Weights, one row per output neuron, Q16.16.
    pub w: [[i32; IN]; OUT],
    /// Biases, Q16.16.
    pub b: [i32; OUT],
}

impl<const IN: usize, const OUT: usize> FixedDense<IN, OUT> {
    /// `layer` rounded to Q16.16.
    pub fn from_f32(layer: &Dense<IN, OUT>) -> Self {
        Self { w: layer.w.map(|row| row.map(to_q)), b: layer.b.map(to_q) }
    }

    /// `W·x + b`: products summed exactly in 64 bits (Q32.32), one rounding at the end,
    /// saturated to the Q16.16 range.
    #[inline]
    pub fn affine(&self, x: &[i32; IN]) -> [i32; OUT] {
        let mut y = [0; OUT];
        for ((yj, row), b) in y.iter_mut().zip(&self.w).zip(&self.b) {
            let mut acc = i64::from(*b) << FRAC_BITS;
            for (w, xi) in row.iter().zip(x) {
                acc = acc.saturating_add(i64::from(*w) * i64::from(*xi));
            }
            let rounded = acc.saturating_add(1 << (FRAC_BITS - 1)) >> FRAC_BITS;
            *yj = rounded.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
        }
        y
    }
}

/// An [`Mlp`] in Q16.16 with [`tanh_q`]: integer-only inference for boards without an FPU,
/// and a cross-check of the `f32` path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedMlp<const IN: usize = 2, const H: usize = 10, const D: usize = 9, const OUT: usize = 2> {
    /// First hidden layer.
    pub input: FixedDense<IN, H>,
    /// The other hidden layers.
    pub hidden: [FixedDense<H, H>; D],
    /// Linear output layer.
    pub output: FixedDense<H, OUT>,
}

impl<const IN: usize, const H: usize, const D: usize, const OUT: usize> FixedMlp<IN, H, D, OUT> {
    /// `net` with every parameter rounded to Q16.16.
    pub fn from_f32(net: &Mlp<IN, H, D, OUT>) -> Self {
        Self {
            input: FixedDense::from_f32(&net.input),
            hidden: net.hidden.map(|l| FixedDense::from_f32(&l)),
            output: FixedDense::from_f32(&net.output),
        }
    }

    /// The network's output for one Q16.16 input.
    #[inline]
    pub fn forward(&self, x: &[i32; IN]) -> [i32; OUT] {
        let mut h = self.input.affine(x).map(tanh_q);
        for layer in &self.hidden {
            h = layer.affine(&h).map(tanh_q);
        }
        self.output.affine(&h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One 2 → 2 tanh layer, values small enough to compute by hand.
    const LAYER: Dense<2, 2> = Dense { w: [[0.5, -0.25], [1.0, 2.0]], b: [0.1, -0.3] };

    #[test]
    fn one_layer_forward_and_backward_by_hand() {
        let x = [2.0, 4.0];
        // z0 = 0.5·2 − 0.25·4 + 0.1 = 0.1; z1 = 1·2 + 2·4 − 0.3 = 9.7.
        let z = LAYER.affine(&x);
        assert!((z[0] - 0.1).abs() < 1e-6 && (z[1] - 9.7).abs() < 1e-5, "{z:?}");
        let mut g = Dense::ZERO;
        let dz = [1.0, -2.0];
        let dx = LAYER.backward(&x, &dz, &mut g);
        // dW = dz·xᵀ, db = dz, dx = Wᵀ·dz = [0.5 − 2, −0.25 − 4].
        assert_eq!(g.w, [[2.0, 4.0], [-4.0, -8.0]]);
        assert_eq!(g.b, [1.0, -2.0]);
        assert_eq!(dx, [-1.5, -4.25]);
        // A 2 → 2 → 1 network: tanh then a linear output 1·h0 − 1·h1.
        let net: Mlp<2, 2, 0, 1> =
            Mlp { input: LAYER, hidden: [], output: Dense { w: [[1.0, -1.0]], b: [0.0] } };
        let y = net.forward(&x);
        let expected = 0.1f64.tanh() - 9.7f64.tanh();
        assert!((f64::from(y[0]) - expected).abs() < 1e-6, "{y:?} vs {expected}");
    }

    /// Loss ½‖y − t‖² in f64 from the f32 parameters, an independent reference.
    fn loss_f64<const IN: usize, const H: usize, const D: usize, const OUT: usize>(
        net: &Mlp<IN, H, D, OUT>,
        x: &[f32; IN],
        t: &[f32; OUT],
    ) -> f64 {
        fn layer<const I: usize, const O: usize>(l: &Dense<I, O>, x: &[f64]) -> Vec<f64> {
            l.w.iter()
                .zip(&l.b)
                .map(|(row, b)| {
                    f64::from(*b) + row.iter().zip(x).map(|(w, xi)| f64::from(*w) * xi).sum::<f64>()
                })
                .collect()
        }
        let mut h: Vec<f64> = layer(&net.input, &x.map(f64::from)).into_iter().map(f64::tanh).collect();
        for l in &net.hidden {
            h = layer(l, &h).into_iter().map(f64::tanh).collect();
        }
        let y = layer(&net.output, &h);
        0.5 * y.iter().zip(t).map(|(y, t)| (y - f64::from(*t)).powi(2)).sum::<f64>()
    }

    #[test]
    fn backprop_matches_central_differences() {
        let mut rng = SplitMix64::new(7);
        let mut net = Net::init(&mut rng);
        // A trained network has a non-zero output layer: give it one.
        net.output = Dense::init(&mut rng);
        let x = [0.3, -0.6];
        let t = [0.2, 0.5];
        let mut trace = Trace::ZERO;
        let y = net.forward_trace(&x, &mut trace);
        assert_eq!(y, net.forward(&x));
        let mut grad = Net::ZERO;
        net.backward(&x, &trace, &[y[0] - t[0], y[1] - t[1]], &mut grad);

        let analytic: Vec<f64> = grad.params().map(|g| f64::from(*g)).collect();
        let mut numeric = Vec::new();
        let params: Vec<f32> = net.params().copied().collect();
        for (k, &original) in params.iter().enumerate() {
            // Perturb in f64 through a scaled copy: evaluate the f64 loss at p ± h.
            let h = 1e-3f64;
            let eval = |delta: f64| {
                let mut probe = net;
                let p = probe.params_mut().nth(k).unwrap();
                // The f64 loss reads f32 parameters: perturb by an f32-representable step.
                *p = (f64::from(*p) + delta) as f32;
                let actual = f64::from(*p) - f64::from(original);
                (loss_f64(&probe, &x, &t), actual)
            };
            let (lp, dp) = eval(h);
            let (lm, dm) = eval(-h);
            numeric.push((lp - lm) / (dp - dm));
        }
        let diff: f64 = analytic.iter().zip(&numeric).map(|(a, n)| (a - n).powi(2)).sum::<f64>().sqrt();
        let norm: f64 = numeric.iter().map(|n| n * n).sum::<f64>().sqrt();
        let rel = diff / norm;
        println!("gradient check: ‖backprop − central differences‖ / ‖central differences‖ = {rel:.2e}");
        assert!(rel <= 1e-3, "relative gradient error {rel:e}");
        // And element by element where the gradient is not tiny.
        let scale = numeric.iter().fold(0.0f64, |m, n| m.max(n.abs()));
        for (k, (a, n)) in analytic.iter().zip(&numeric).enumerate() {
            assert!((a - n).abs() <= 1e-3 * n.abs().max(1e-2 * scale), "parameter {k}: {a} vs {n}");
        }
    }

    #[test]
    fn batched_inference_gives_the_same_bits() {
        let mut rng = SplitMix64::new(11);
        let mut net = Net::init(&mut rng);
        net.output = Dense::init(&mut rng);
        let x: [[f32; LANES]; 2] =
            core::array::from_fn(|_| core::array::from_fn(|_| unit(&mut rng) * 2.0 - 1.0));
        let y = net.forward_lanes(&x);
        for lane in 0..LANES {
            let s = net.forward(&[x[0][lane], x[1][lane]]);
            assert_eq!(s[0].to_bits(), y[0][lane].to_bits());
            assert_eq!(s[1].to_bits(), y[1][lane].to_bits());
        }
    }

    #[test]
    fn batched_training_gives_the_same_bits_as_one_sample_at_a_time() {
        let mut rng = SplitMix64::new(12);
        let mut net = Net::init(&mut rng);
        net.output = Dense::init(&mut rng);
        let x: [[f32; LANES]; 2] =
            core::array::from_fn(|_| core::array::from_fn(|_| unit(&mut rng) * 2.0 - 1.0));
        let dy: [[f32; LANES]; 2] = core::array::from_fn(|_| core::array::from_fn(|_| unit(&mut rng) - 0.5));
        for count in [1, 5, LANES] {
            let mut trace = TraceLanes::ZERO;
            let y = net.forward_trace_lanes(&x, &mut trace);
            let mut lanes = Net::ZERO;
            net.backward_lanes(&x, &trace, &dy, count, &mut lanes);
            let mut one = Net::ZERO;
            for lane in 0..count {
                let mut t = Trace::ZERO;
                let ys = net.forward_trace(&[x[0][lane], x[1][lane]], &mut t);
                assert_eq!([ys[0].to_bits(), ys[1].to_bits()], [y[0][lane].to_bits(), y[1][lane].to_bits()]);
                net.backward(&[x[0][lane], x[1][lane]], &t, &[dy[0][lane], dy[1][lane]], &mut one);
            }
            let bits = |n: &Net| n.params().map(|p| p.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&lanes), bits(&one), "{count} lanes");
            assert!(lanes.params().any(|p| *p != 0.0));
        }
    }

    #[test]
    fn initialisation_is_deterministic_and_starts_at_zero_output() {
        let a = Net::init(&mut SplitMix64::new(42));
        let b = Net::init(&mut SplitMix64::new(42));
        let c = Net::init(&mut SplitMix64::new(43));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.forward(&[0.4, -0.2]), [0.0, 0.0]);
        assert_eq!(Net::PARAMS, 1042);
        assert_eq!(a.params().count(), Net::PARAMS);
        let limit = (6.0f32 / 20.0).sqrt();
        assert!(a.hidden[3].w.as_flattened().iter().all(|w| w.abs() <= limit));
        // SplitMix64's published first output for seed 0 (Vigna's reference splitmix64.c).
        assert_eq!(rand_core::Rng::next_u64(&mut SplitMix64::new(0)), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn adam_fits_a_line() {
        // y = 0.5·x − 0.2 through a 1 → 4 → 1 network: the loss must fall by 100×.
        let mut rng = SplitMix64::new(3);
        let mut net: Mlp<1, 4, 0, 1> = Mlp::init(&mut rng);
        let mut adam = Adam::NEW;
        let loss = |net: &Mlp<1, 4, 0, 1>| {
            (0..21)
                .map(|i| -1.0 + 0.1 * i as f32)
                .map(|x| (net.forward(&[x])[0] - (0.5 * x - 0.2)).powi(2))
                .sum::<f32>()
        };
        let before = loss(&net);
        for _ in 0..2000 {
            let mut grad = Mlp::ZERO;
            for i in 0..21 {
                let x = -1.0 + 0.1 * i as f32;
                let mut trace = Trace::ZERO;
                let y = net.forward_trace(&[x], &mut trace);
                net.backward(&[x], &trace, &[(y[0] - (0.5 * x - 0.2)) / 21.0], &mut grad);
            }
            adam.step(&mut net, &grad, 0.01);
        }
        let after = loss(&net);
        assert!(after < before / 100.0, "loss {before} → {after}");
        assert_eq!(adam.steps(), 2000);
    }

    #[test]
    fn fixed_tanh_error_is_below_its_bound() {
        let mut worst = 0.0f64;
        // Every Q16.16 value in [−9, 9].
        for q in -9 * Q_ONE..=9 * Q_ONE {
            let exact = (f64::from(q) / 65536.0).tanh();
            worst = worst.max((f64::from(tanh_q(q)) / 65536.0 - exact).abs());
        }
        println!("tanh_q worst error {worst:.3e} (bound {TANH_Q_ERROR:e})");
        assert!(worst <= f64::from(TANH_Q_ERROR), "worst {worst:e}");
        assert_eq!(tanh_q(0), 0);
        assert_eq!(tanh_q(i32::MIN), -tanh_q(i32::MAX));
        assert!(tanh_q(i32::MAX) <= Q_ONE);
    }

    #[test]
    fn fixed_inference_tracks_f32() {
        let mut rng = SplitMix64::new(5);
        let mut net = Net::init(&mut rng);
        net.output = Dense::init(&mut rng);
        let fixed = FixedMlp::from_f32(&net);
        let mut worst = 0.0f32;
        for _ in 0..1000 {
            let x = [unit(&mut rng) * 2.0 - 1.0, unit(&mut rng) * 2.0 - 1.0];
            let y = net.forward(&x);
            let q = fixed.forward(&x.map(to_q));
            for (a, b) in y.iter().zip(q) {
                worst = worst.max((a - from_q(b)).abs());
            }
        }
        assert!(worst < 2e-3, "worst output gap {worst}");
        assert_eq!(to_q(1.5), 3 << 15);
        assert_eq!(to_q(-1.5), -(3 << 15));
        assert_eq!(to_q(1e9), i32::MAX);
        assert_eq!(from_q(to_q(0.25)), 0.25);
    }
}
