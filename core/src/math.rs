//! Single-precision kernels that give the same bits on the host and on a Cortex-M4F.
//!
//! `libm`'s `sinf`/`tanf` compute in `f64`, which the M4F does in software (≈ 1800 instructions
//! for `sqrt + atan2 + tan`), and `libm::sqrtf` is software on ARM. The hot paths (UAV model,
//! footprint test, distances) use these kernels instead:
//!
//! - [`sqrt`] is IEEE-754 correctly rounded everywhere: `vsqrt.f32` on ARM with an FPU,
//!   `libm::sqrtf` (SSE `sqrtss` on x86-64) elsewhere. Correct rounding makes both bit-identical.
//! - [`sin_cos`], [`tan`] and [`exp`] use only `+ − × ÷` in `f32` in a fixed order (Cody–Waite reduction
//!   by π/2, then Cephes' minimax polynomials on [−π/4, π/4]). Rust never contracts `a·b + c`
//!   into a fused multiply-add, so every target rounds every operation the same way.
//!
//! Accuracy (measured by this module's tests against `f64` on the host): `sin`/`cos` absolute
//! error ≤ 2.4e-7 for |x| ≤ 1000, `tan` relative error ≤ 5e-7 for |x| ≤ 1.45, `exp` relative
//! error ≤ 3e-7, `tanh` absolute error ≤ 5e-7.

/// π/2 split so that `q · PIO2_HI` and `q · PIO2_MID` are exact for |q| < 2¹⁵ (Cephes DP1–DP3 × 2).
const PIO2_HI: f32 = 1.570_312_5;
const PIO2_MID: f32 = 4.837_513e-4;
const PIO2_LO: f32 = 7.549_79e-8;

/// Inputs beyond this magnitude lose accuracy in the three-part reduction; no caller in the
/// flight code comes near it (headings are wrapped to (−π, π]).
pub const TRIG_ARG_MAX: f32 = 32_768.0;

/// Square root, correctly rounded (IEEE-754), identical on host and target.
#[inline]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        hw::vsqrt(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// [`sqrt`] of every element: the same bits, four at a time with SSE's `sqrtps` on x86-64
/// (the host simulator spends a third of its time in the planner's per-target distances;
/// `libm::sqrtf` is one `sqrtss` that the compiler cannot vectorise).
#[inline]
pub fn sqrt_each<const N: usize>(x: [f32; N]) -> [f32; N] {
    #[cfg(target_arch = "x86_64")]
    {
        let mut out = x;
        let mut chunks = out.chunks_exact_mut(4);
        for c in &mut chunks {
            if let Ok(four) = <&mut [f32; 4]>::try_from(c) {
                *four = sse::sqrt4(*four);
            }
        }
        for v in chunks.into_remainder() {
            *v = sqrt(*v);
        }
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.map(sqrt)
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod sse {
    /// `sqrtps`: IEEE-754 correctly rounded in each lane, as `sqrtss` and `vsqrt.f32` are.
    #[inline]
    pub fn sqrt4(x: [f32; 4]) -> [f32; 4] {
        use core::arch::x86_64::{_mm_loadu_ps, _mm_sqrt_ps, _mm_storeu_ps};
        let mut out = [0.0f32; 4];
        // SAFETY: SSE is part of the x86-64 baseline, so these instructions exist on every
        // x86-64 CPU; the unaligned load and store touch exactly the four floats of `x` and
        // `out`.
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), _mm_sqrt_ps(_mm_loadu_ps(x.as_ptr()))) };
        out
    }
}

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
mod hw {
    /// The FPU's square root. Stable Rust refuses `asm!` operands in `s` registers on this
    /// target, so this is a naked function: under the hard-float ABI the argument and the
    /// result are both in `s0`, and the body is the one instruction.
    #[unsafe(naked)]
    pub extern "C" fn vsqrt(_x: f32) -> f32 {
        // SAFETY: reads and writes only s0 (argument and return register of the ABI) and
        // returns; it touches no memory and no callee-saved register.
        core::arch::naked_asm!(".fpu fpv4-sp-d16", "vsqrt.f32 s0, s0", "bx lr")
    }
}

/// `(sin x, cos x)` from one range reduction. NaN for a non-finite `x`.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    // Nearest multiple of π/2 (round half away from zero; `as` saturates, never UB).
    let k = x * core::f32::consts::FRAC_2_PI;
    let q = if k >= 0.0 { (k + 0.5) as i32 } else { (k - 0.5) as i32 };
    let qf = q as f32;
    let r = ((x - qf * PIO2_HI) - qf * PIO2_MID) - qf * PIO2_LO;
    let s = sin_poly(r);
    let c = cos_poly(r);
    match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Sine; see [`sin_cos`].
#[inline]
pub fn sin(x: f32) -> f32 {
    sin_cos(x).0
}

/// Cosine; see [`sin_cos`].
#[inline]
pub fn cos(x: f32) -> f32 {
    sin_cos(x).1
}

/// Tangent as `sin / cos`. Bank angles stay within ±π/3, far from the pole.
#[inline]
pub fn tan(x: f32) -> f32 {
    let (s, c) = sin_cos(x);
    s / c
}

/// `e^x` in `f32` (Cephes `expf`): Cody–Waite reduction by ln 2, a degree-6 polynomial, and
/// the power of two set in the exponent bits. Returns +∞ above 88.72 and 0 below −87.33
/// (no subnormal results), NaN for NaN. Relative error ≤ 3e-7 (tested).
#[inline]
pub fn exp(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x > EXP_MAX {
        return f32::INFINITY;
    }
    if x < EXP_MIN {
        return 0.0;
    }
    exp_in_range(x)
}

/// [`exp`] of every element, the same bits. On x86-64 the range tests are selects after the
/// polynomial instead of early returns, so the loop vectorises (the planner's fire-line
/// softmax takes 16 per stage: −17 % on the host's planning step); elsewhere (no SIMD on a
/// Cortex-M4F, where the selects cost more than the branches) one [`exp`] per element.
#[inline]
pub fn exp_each<const N: usize>(x: [f32; N]) -> [f32; N] {
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.map(exp)
    }
    #[cfg(target_arch = "x86_64")]
    {
        exp_selects(x)
    }
}

/// [`exp_each`] with the range tests as selects (tested against [`exp`] on every target).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code, reason = "x86-64's exp_each; tested everywhere"))]
#[inline]
fn exp_selects<const N: usize>(x: [f32; N]) -> [f32; N] {
    let mut out = [0.0f32; N];
    for (o, &v) in out.iter_mut().zip(&x) {
        // NaN passes the clamp as NaN, and is returned as it came.
        let e = exp_in_range(v.clamp(EXP_MIN, EXP_MAX));
        *o = if v.is_nan() {
            v
        } else if v > EXP_MAX {
            f32::INFINITY
        } else if v < EXP_MIN {
            0.0
        } else {
            e
        };
    }
    out
}

const EXP_MAX: f32 = 88.72;
const EXP_MIN: f32 = -87.33;

/// [`exp`] for `x` in `[EXP_MIN, EXP_MAX]` (any other input gives some finite or NaN value,
/// never a panic).
#[inline(always)]
fn exp_in_range(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let k = x * core::f32::consts::LOG2_E;
    let n = if k >= 0.0 { (k + 0.5) as i32 } else { (k - 0.5) as i32 };
    let nf = n as f32;
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let e_r = p * r * r + r + 1.0;
    // n ∈ [−126, 128]; split 2^n in two factors so that n = 128 (x near 88.72) stays finite.
    let half = n / 2;
    let pow2 = |m: i32| f32::from_bits(((m + 127) as u32) << 23);
    e_r * pow2(half) * pow2(n - half)
}

/// Beyond ±this, `tanh` is within 3e-7 of ±1 in `f32` and the rational form below is clamped.
pub const TANH_CLAMP: f32 = 7.905_311;

/// Hyperbolic tangent in `f32`: the argument clamped to ±[`TANH_CLAMP`], then an odd rational
/// minimax form `x·p(x²)/q(x²)` of degree 13/6 (Eigen's `generic_fast_tanh_float`, also used by
/// XLA and ONNX Runtime). No branch on the data other than the clamp's selects, so a loop of it
/// vectorises and every target rounds it the same way; NaN stays NaN. Absolute error ≤ 5e-7 on
/// all of `f32`, |result| ≤ 1 (tested). `const`, so tables can be built from it at compile time.
#[inline]
pub const fn tanh(x: f32) -> f32 {
    let x = if x > TANH_CLAMP {
        TANH_CLAMP
    } else if x < -TANH_CLAMP {
        -TANH_CLAMP
    } else {
        x
    };
    let z = x * x;
    let p = (((((-2.760_768_5e-16 * z + 2.000_188e-13) * z - 8.604_672e-11) * z + 5.122_297e-8) * z
        + 1.485_722_4e-5)
        * z
        + 6.372_619_3e-4)
        * z
        + 4.893_524_6e-3;
    let q = ((1.198_258_4e-6 * z + 1.185_347_1e-4) * z + 2.268_434_6e-3) * z + 4.893_525e-3;
    x * p / q
}

/// Wraps an angle into (−π, π]. NaN stays NaN.
#[inline]
pub fn wrap_pi(x: f32) -> f32 {
    use core::f32::consts::PI;
    const TAU: f32 = 2.0 * PI;
    if x > -PI && x <= PI {
        return x;
    }
    let turns = x / TAU;
    let n = if turns >= 0.0 { (turns + 0.5) as i32 } else { (turns - 0.5) as i32 };
    let mut y = x - n as f32 * TAU;
    if y <= -PI {
        y += TAU;
    } else if y > PI {
        y -= TAU;
    }
    y
}

/// Cephes `sinf` polynomial, valid on [−π/4, π/4].
#[inline]
fn sin_poly(r: f32) -> f32 {
    let z = r * r;
    r + r * z * ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1)
}

/// Cephes `cosf` polynomial, valid on [−π/4, π/4].
#[inline]
fn cos_poly(r: f32) -> f32 {
    let z = r * r;
    1.0 - 0.5 * z + z * z * ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> {
        (0..=n).map(move |i| lo + (hi - lo) * (i as f32 / n as f32))
    }

    #[test]
    fn sqrt_is_correctly_rounded() {
        for x in grid(0.0, 1.0e6, 100_000) {
            assert_eq!(sqrt(x).to_bits(), x.sqrt().to_bits(), "x = {x}");
        }
        assert!(sqrt(-1.0).is_nan());
    }

    #[test]
    fn sin_cos_absolute_error_is_below_bound() {
        let mut worst = 0.0f64;
        for x in grid(-1000.0, 1000.0, 2_000_000) {
            let (s, c) = sin_cos(x);
            let xd = f64::from(x);
            worst = worst.max((f64::from(s) - xd.sin()).abs());
            worst = worst.max((f64::from(c) - xd.cos()).abs());
        }
        assert!(worst <= 2.4e-7, "worst absolute error {worst:e}");
    }

    #[test]
    fn tan_relative_error_is_below_bound() {
        let mut worst = 0.0f64;
        for x in grid(-1.45, 1.45, 1_000_000) {
            let exact = f64::from(x).tan();
            if exact.abs() > 1e-6 {
                worst = worst.max(((f64::from(tan(x)) - exact) / exact).abs());
            }
        }
        assert!(worst <= 5e-7, "worst relative error {worst:e}");
    }

    #[test]
    fn quadrant_values_are_exact_where_they_must_be() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(core::f32::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-7 && c.abs() < 1e-7);
        assert!(sin_cos(f32::INFINITY).0.is_nan());
        assert!(sin_cos(f32::NAN).1.is_nan());
    }

    #[test]
    fn exp_relative_error_is_below_bound() {
        let mut worst = 0.0f64;
        for x in grid(-87.0, 88.5, 2_000_000) {
            let exact = f64::from(x).exp();
            worst = worst.max(((f64::from(exp(x)) - exact) / exact).abs());
        }
        assert!(worst <= 3e-7, "worst relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(100.0), f32::INFINITY);
        assert_eq!(exp(-100.0), 0.0);
        assert!(exp(f32::NAN).is_nan());
    }

    #[test]
    fn exp_each_has_the_bits_of_exp() {
        let special = [
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            88.72,
            88.720_01,
            -87.33,
            -87.330_01,
            0.0,
            -0.0,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
        ];
        let xs = grid(-100.0, 100.0, 400_000).chain(special);
        let mut chunk = [0.0f32; 16];
        let mut filled = 0;
        let check = |c: &[f32; 16], n: usize| {
            for ((x, e), s) in c.iter().zip(exp_each(*c)).zip(exp_selects(*c)).take(n) {
                assert_eq!(e.to_bits(), exp(*x).to_bits(), "x = {x}");
                assert_eq!(s.to_bits(), exp(*x).to_bits(), "x = {x}");
            }
        };
        for x in xs {
            if let Some(slot) = chunk.get_mut(filled) {
                *slot = x;
            }
            filled += 1;
            if filled == 16 {
                check(&chunk, 16);
                filled = 0;
            }
        }
        check(&chunk, filled);
    }

    #[test]
    fn tanh_absolute_error_is_below_bound() {
        let mut worst = 0.0f64;
        for x in grid(-12.0, 12.0, 2_000_000) {
            let y = tanh(x);
            assert!(y.abs() <= 1.0, "tanh({x}) = {y}");
            worst = worst.max((f64::from(y) - f64::from(x).tanh()).abs());
        }
        // Near zero the error is relative: tanh x ≈ x.
        for x in grid(-1e-3, 1e-3, 100_000) {
            let exact = f64::from(x).tanh();
            if exact != 0.0 {
                assert!(((f64::from(tanh(x)) - exact) / exact).abs() < 1e-6, "x = {x}");
            }
        }
        assert!(worst <= 5e-7, "worst absolute error {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(-3.0), -tanh(3.0));
        assert!(tanh(f32::NAN).is_nan());
        assert!((tanh(f32::INFINITY) - 1.0).abs() < 5e-7 && (tanh(f32::NEG_INFINITY) + 1.0).abs() < 5e-7);
    }

    #[test]
    fn wrap_pi_lands_in_half_open_interval() {
        use core::f32::consts::PI;
        for x in grid(-50.0, 50.0, 100_001) {
            let y = wrap_pi(x);
            assert!(y > -PI && y <= PI, "wrap_pi({x}) = {y}");
            let (s0, c0) = (f64::from(x).sin(), f64::from(x).cos());
            let (s1, c1) = (f64::from(y).sin(), f64::from(y).cos());
            assert!((s0 - s1).abs() < 1e-5 && (c0 - c1).abs() < 1e-5, "x = {x}");
        }
    }
}
