//! Wider vectors where the host has them: on an x86-64 whose CPU has AVX2, the network's
//! batched inference runs in 256-bit registers. The operations and their order are the same
//! (Rust never fuses a multiply and an add), so the bits are the same as the baseline
//! x86-64's and the firmware's; only the speed differs (BENCHMARKS.md: 1000 points in 73–101
//! µs against 162–217 µs on the development machine).
//!
//! `core` cannot ask the CPU itself (detection needs the operating system's word that it
//! saves the wider registers): the host asks (`std::is_x86_feature_detected!("avx2")`) and
//! says so once with [`assume_avx2`]. On every other target nothing here exists.

use core::sync::atomic::{AtomicBool, Ordering};

static AVX2: AtomicBool = AtomicBool::new(false);

/// From now on, batched inference uses AVX2.
///
/// # Safety
/// The CPU running this program supports AVX2 and the operating system saves its registers:
/// `std::is_x86_feature_detected!("avx2")` said so.
#[allow(unsafe_code, reason = "the caller's promise is what makes the AVX2 path sound")]
pub unsafe fn assume_avx2() {
    AVX2.store(true, Ordering::Relaxed);
}

/// Whether [`assume_avx2`] was called.
#[inline]
pub(crate) fn avx2() -> bool {
    AVX2.load(Ordering::Relaxed)
}
