//! MPS2-AN386 (Cortex-M4F) or AN500 (Cortex-M7) under QEMU: output over semihosting, counts
//! from SysTick under `-icount shift=0`, and an exit status QEMU passes on.

use core::fmt::Write;

use cortex_m::peripheral::{SYST, syst::SystClkSource};
use cortex_m_semihosting::{debug, hio};

/// What a count counts: with `-icount shift=0` one guest instruction takes 1 ns.
pub const UNIT: &str = "instructions";

/// With `-icount shift=0` SysTick runs at the 25 MHz SYSCLK: 40 instructions a tick.
const INSTRUCTIONS_PER_TICK: u32 = 40;

/// Collects one line and hands it to the host in a single semihosting call.
pub struct Console {
    host: hio::HostStream,
    buf: [u8; 160],
    len: usize,
}

/// The host's standard output.
pub fn open() -> Option<Console> {
    Some(Console { host: hio::hstdout().ok()?, buf: [0; 160], len: 0 })
}

impl Console {
    fn flush(&mut self) -> core::fmt::Result {
        let line = self.buf.get(..self.len).ok_or(core::fmt::Error)?;
        self.host.write_all(line).map_err(|()| core::fmt::Error)?;
        self.len = 0;
        Ok(())
    }
}

impl Write for Console {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            if self.len == self.buf.len() {
                self.flush()?;
            }
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
            if b == b'\n' {
                self.flush()?;
            }
        }
        Ok(())
    }
}

/// Instruction counts from SysTick: repeatable run after run under `-icount shift=0`.
pub struct Meter {
    syst: SYST,
    /// SysTick ticks of an empty measurement.
    overhead: u32,
}

impl Meter {
    /// SysTick counting down from its 24-bit reload, on the core clock.
    pub fn start(mut peripherals: cortex_m::Peripherals) -> Self {
        let syst = &mut peripherals.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00ff_ffff);
        syst.clear_current();
        syst.enable_counter();
        let mut meter = Self { syst: peripherals.SYST, overhead: 0 };
        meter.overhead = ticks(|| ());
        meter
    }

    /// Instructions spent in `f`.
    pub fn count(&self, f: impl FnOnce()) -> u32 {
        ticks(f).saturating_sub(self.overhead) * INSTRUCTIONS_PER_TICK
    }

    /// Stops the counter.
    pub fn stop(mut self) {
        self.syst.disable_counter();
    }
}

/// SysTick ticks spent in `f` (the counter counts down from its 24-bit reload).
#[inline(never)]
fn ticks(f: impl FnOnce()) -> u32 {
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    start.wrapping_sub(end) & 0x00ff_ffff
}

/// Ends the run with QEMU's exit status: 0, or 1 when anything failed.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::nop();
    }
}
