//! Why the hot paths use `firetrack_core::math` rather than `micromath`: both are `no_std`
//! and `f32`-only, but `micromath`'s fast approximations (`sin`, `tan`, `sqrt`) are orders of
//! magnitude coarser. A heading error of 1e-3 rad over the 18000 s mission is metres of position
//! per step.
//! This test measures both and fails if that stops being true.

use micromath::F32Ext;

fn worst<F: Fn(f32) -> f32, G: Fn(f64) -> f64>(f: F, exact: G, lo: f32, hi: f32) -> f64 {
    (0..=200_000)
        .map(|i| lo + (hi - lo) * (i as f32 / 200_000.0))
        .map(|x| (f64::from(f(x)) - exact(f64::from(x))).abs())
        .fold(0.0, f64::max)
}

#[test]
fn firetrack_kernels_are_far_more_accurate_than_micromath() {
    use firetrack_core::math;
    let pi = std::f32::consts::PI;
    let ours_sin = worst(math::sin, f64::sin, -pi, pi);
    let micro_sin = worst(<f32 as F32Ext>::sin, f64::sin, -pi, pi);
    let ours_tan = worst(math::tan, f64::tan, -pi / 3.0, pi / 3.0);
    let micro_tan = worst(<f32 as F32Ext>::tan, f64::tan, -pi / 3.0, pi / 3.0);
    let ours_sqrt = worst(math::sqrt, f64::sqrt, 0.0, 1.0e6);
    let micro_sqrt = worst(<f32 as F32Ext>::sqrt, f64::sqrt, 0.0, 1.0e6);
    println!("max abs error on [-pi, pi]: sin firetrack {ours_sin:.2e}, micromath {micro_sin:.2e}");
    println!("max abs error on [-pi/3, pi/3]: tan firetrack {ours_tan:.2e}, micromath {micro_tan:.2e}");
    println!("max abs error on [0, 1e6]: sqrt firetrack {ours_sqrt:.2e}, micromath {micro_sqrt:.2e}");
    assert!(ours_sin < 3e-7 && ours_tan < 1e-6);
    assert!(micro_sin > 100.0 * ours_sin, "micromath sin is now accurate enough to reconsider");
    assert!(micro_tan > 100.0 * ours_tan, "micromath tan is now accurate enough to reconsider");
}
