//! A real flight board: output over RTT (read by a debug probe; without one the lines are
//! dropped, never waited for), counts from the DWT cycle counter, and at the end an idle loop.

use cortex_m::peripheral::DWT;

/// What a count counts: core clock cycles.
pub const UNIT: &str = "cycles";

/// The RTT up channel the report is written to.
pub type Console = rtt_target::UpChannel;

/// RTT, set up once: a line that does not fit in the buffer is skipped, so the board never
/// blocks on a probe that is not there (semihosting would halt it).
pub fn open() -> Option<Console> {
    let channels = rtt_target::rtt_init! {
        up: {
            0: {
                size: 1024,
                mode: rtt_target::ChannelMode::NoBlockSkip,
                name: "firetrack"
            }
        }
    };
    Some(channels.up.0)
}

/// Cycle counts from the DWT.
pub struct Meter {
    /// Cycles of an empty measurement.
    overhead: u32,
}

impl Meter {
    /// The cycle counter enabled (through the DCB's trace enable; unlocked first on the M7).
    pub fn start(mut peripherals: cortex_m::Peripherals) -> Self {
        peripherals.DCB.enable_trace();
        DWT::unlock();
        peripherals.DWT.enable_cycle_counter();
        let mut meter = Self { overhead: 0 };
        meter.overhead = cycles(|| ());
        meter
    }

    /// Cycles spent in `f`.
    pub fn count(&self, f: impl FnOnce()) -> u32 {
        cycles(f).saturating_sub(self.overhead)
    }

    /// Nothing to stop: the counter runs on.
    pub fn stop(self) {}
}

#[inline(never)]
fn cycles(f: impl FnOnce()) -> u32 {
    let start = DWT::cycle_count();
    f();
    DWT::cycle_count().wrapping_sub(start)
}

/// Ends the run: the report is in the RTT buffer, the core idles.
pub fn exit(_ok: bool) -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
