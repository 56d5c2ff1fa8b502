//! firetrack's core on a Cortex-M4F (MPS2-AN386) under QEMU.
//!
//! Runs the fixed sequence of `firetrack_tests::parity` (UAV model, footprint, planning) through
//! `firetrack-core` and prints its results over semihosting, in the same text form the host
//! produces, so the integration test can compare them bit for bit. Then prints instruction
//! counts (SysTick under `-icount shift=0`: repeatable run after run) of one UAV-model step,
//! of each planning tick and of sealing and checking one datalink message, the flash and
//! static RAM it occupies (from the linker's symbols) and the stack it used (painted window),
//! and exits with status 0, or 1 when anything failed.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;

use core::mem::MaybeUninit;

use cortex_m::peripheral::{SYST, syst::SystClkSource};
use firetrack_core::tracker::Tracker;
use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::{debug, hio};

/// With `-icount shift=0` a guest instruction takes 1 ns; SysTick runs at the 25 MHz SYSCLK.
const INSTRUCTIONS_PER_TICK: u32 = 40;

/// Timed repetitions of the single step: all must agree.
const REPEATS: u32 = 5;

/// Bytes below the stack pointer painted before the run and scanned after it.
const STACK_WINDOW: usize = 1024 * 1024;
const PAINT: u32 = 0xdead_beef;

/// Collects one line and hands it to the host in a single semihosting call.
struct LineWriter {
    host: hio::HostStream,
    buf: [u8; 160],
    len: usize,
}

impl LineWriter {
    fn flush(&mut self) -> core::fmt::Result {
        let line = self.buf.get(..self.len).ok_or(core::fmt::Error)?;
        self.host.write_all(line).map_err(|()| core::fmt::Error)?;
        self.len = 0;
        Ok(())
    }
}

impl Write for LineWriter {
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

#[entry]
fn main() -> ! {
    // The tracker lives in static RAM (`.bss`: no flash), built there in place by
    // `Tracker::new_in`; `cortex-m-rt` hands this function the only reference to it.
    static mut TRACKER: MaybeUninit<Tracker> = MaybeUninit::uninit();
    let ok = paint_stack().is_some() && run(TRACKER).is_ok();
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::nop();
    }
}

fn run(tracker: &mut MaybeUninit<Tracker>) -> Result<(), core::fmt::Error> {
    let host = hio::hstdout().map_err(|()| core::fmt::Error)?;
    let mut out = LineWriter { host, buf: [0; 160], len: 0 };
    writeln!(out, "firetrack firmware-example")?;
    firetrack_tests::parity::run(&mut out)?;

    let mut syst = cortex_m::Peripherals::take().ok_or(core::fmt::Error)?.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00ff_ffff);
    syst.clear_current();
    syst.enable_counter();

    let (model, state, control) = firetrack_tests::parity::timed_step().map_err(|_| core::fmt::Error)?;
    let overhead = ticks(|| ());
    for _ in 0..REPEATS {
        let t = ticks(|| {
            let _ = black_box(model.step(black_box(&state), black_box(control)));
        });
        writeln!(out, "timing uav_step_instructions {}", t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK)?;
    }
    let t = ticks(|| {
        let mut s = state;
        for _ in 0..1000 {
            if let Ok(next) = model.step(black_box(&s), black_box(control)) {
                s = next;
            }
        }
        black_box(s);
    });
    writeln!(
        out,
        "timing uav_1000_steps_instructions {}",
        t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK
    )?;
    time_planning(&mut out, overhead)?;
    time_link(&mut out, overhead)?;
    let before_replay = stack_used();
    let tick_stack = replay(&mut out, overhead, tracker)?;
    syst.disable_counter();

    let m = memory();
    writeln!(
        out,
        "memory flash_bytes {} static_ram_bytes {} stack_bytes {} tick_stack_bytes {tick_stack}",
        m.flash,
        m.static_ram,
        before_replay.max(stack_used()),
    )?;
    writeln!(out, "done")
}

/// Instruction counts of the parity sequence's planning ticks: one cost preparation and one
/// constant-work plan over 300 targets, a teammate and an obstacle, H = 10.
fn time_planning(out: &mut LineWriter, overhead: u32) -> core::fmt::Result {
    use firetrack_core::camera::FootprintSpec;
    use firetrack_core::config::PlannerConfig;
    use firetrack_core::cost::Target;
    use firetrack_core::plan::Planner;
    use firetrack_core::uav::{Limits, Model};
    use firetrack_tests::parity;

    let mut targets = [Target { position: firetrack_core::Vec2::ZERO, ring: 0, zone: 0, unobserved_s: 0.0 };
        parity::PLAN_TARGETS];
    let (mut state, teammate, obstacle) = parity::plan_problem(&mut targets);
    let model = Model::new(Limits::CHAPTERS_4_5, 1.0).map_err(|_| core::fmt::Error)?;
    let footprint = FootprintSpec::DISSERTATION.footprint().map_err(|_| core::fmt::Error)?;
    let mut planner = Planner::new(PlannerConfig::default());
    for k in 0..parity::PLAN_TICKS {
        let mut result = None;
        let t = ticks(|| {
            result = Some(parity::plan_tick(
                &mut planner,
                &model,
                &footprint,
                &state,
                &targets,
                &teammate,
                &obstacle,
            ));
        });
        let Some(Ok((plan, _))) = result else { return Err(core::fmt::Error) };
        writeln!(
            out,
            "timing plan_step_instructions {k} {}",
            t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK
        )?;
        state = model.step(&state, plan.first()).map_err(|_| core::fmt::Error)?;
    }
    Ok(())
}

/// Instruction counts of sealing one full datalink message and of checking it: genuine,
/// forged (sealed under another key: the whole tag is computed, then refused) and corrupted
/// (refused by the CRC before the tag).
fn time_link(out: &mut LineWriter, overhead: u32) -> core::fmt::Result {
    use firetrack_core::link::{KEY_LEN, Key, Message, WIRE_LEN};

    let key = Key::new(&firetrack_tests::link::REPLAY_KEY);
    let msg = firetrack_tests::link::timed_message();
    let mut wire = [0u8; WIRE_LEN];
    let t = ticks(|| wire = black_box(&msg).encode(black_box(&key)));
    writeln!(out, "timing link_seal_instructions {}", t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK)?;
    let forged = msg.encode(&Key::new(&[0; KEY_LEN]));
    let mut corrupt = wire;
    if let Some(b) = corrupt.get_mut(100) {
        *b ^= 1;
    }
    for (name, bytes, accept) in
        [("check", &wire, true), ("check_forged", &forged, false), ("check_corrupt", &corrupt, false)]
    {
        let mut accepted = false;
        let t = ticks(|| accepted = Message::decode(black_box(bytes), black_box(&key)).is_ok());
        if accepted != accept {
            return writeln!(out, "link error {name}");
        }
        writeln!(
            out,
            "timing link_{name}_instructions {}",
            t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK
        )?;
    }
    Ok(())
}

/// The host's recording of one tracker's ticks (see `build.rs`); empty when none was given.
static RECORDING: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/recording.bin"));

/// Most ticks whose instruction counts are kept for the median.
const MAX_TICKS: usize = 1024;

/// Replays [`RECORDING`] through a `Tracker` built in `slot` with the default configuration,
/// comparing every output with the host's bit for bit, and prints the mismatches and
/// per-mode counts. Returns the deepest stack below the replay loop's frame: a tick's own.
fn replay(out: &mut LineWriter, overhead: u32, slot: &mut MaybeUninit<Tracker>) -> Result<usize, core::fmt::Error> {
    use firetrack_core::config::Config;
    use firetrack_core::record::{self, Buffers, Reader};
    use firetrack_core::tracker::Mode;

    if RECORDING.is_empty() {
        writeln!(out, "replay none")?;
        return Ok(0);
    }
    let cfg = Config::default();
    let key = firetrack_core::link::Key::new(&firetrack_tests::link::REPLAY_KEY);
    let mut reader = Reader::new(RECORDING).map_err(|_| core::fmt::Error)?;
    if reader.header.config != record::fingerprint(&cfg) {
        writeln!(out, "replay error config fingerprint {:08x}", reader.header.config)?;
        return Ok(0);
    }
    if !reader.header.sealed_under(&key) {
        writeln!(out, "replay error key id {:016x}", reader.header.key_id)?;
        return Ok(0);
    }
    let tracker = Tracker::new_in(slot, &cfg, &key, reader.header.member, reader.header.seed)
        .map_err(|_| core::fmt::Error)?;
    let mut buf: Buffers<2048, 16, 8, 8> = Buffers::default();
    // Per tick: (mode, and whether it ran a training slice; instructions).
    let mut counts = [(0u8, 0u32); MAX_TICKS];
    let (mut n_ticks, mut mismatches) = (0usize, 0usize);
    let (mut training_ticks, mut most_gradients) = (0usize, 0u32);
    // The setpoints this UAV's companion would stream to PX4 and ArduPlane.
    let mut setpoints = firetrack_tests::setpoints::Setpoints::default();
    // From here the painted window measures the ticks alone.
    let loop_frame = stack_depth();
    paint_stack().ok_or(core::fmt::Error)?;
    while let Some(rec) = reader.next_into(&mut buf) {
        let Ok(recorded) = rec else {
            writeln!(out, "replay error record {n_ticks}")?;
            return Ok(0);
        };
        let mut result = None;
        let t = ticks(|| result = Some(buf.with_input(|input| tracker.step(input))));
        let Some(Ok(output)) = result else {
            writeln!(out, "replay error step {n_ticks}")?;
            return Ok(0);
        };
        if record::encode_output(&output)[..] != *recorded {
            mismatches += 1;
            if mismatches <= 3 {
                writeln!(out, "replay mismatch tick {n_ticks}")?;
            }
        }
        let (now_s, state) = buf.with_input(|input| (input.now_s, input.state));
        setpoints.tick(now_s, cfg.uav.dt_s, &state, output.control);
        let gradients = output.report.predictor.map_or(0, |p| p.slice.gradients);
        if gradients > 0 {
            training_ticks += 1;
            most_gradients = most_gradients.max(gradients);
        }
        let mode = match output.report.mode {
            Mode::Track => 0,
            Mode::Nearest => 2,
            Mode::Reflex => 4,
            Mode::Hold => 6,
            Mode::Relocate => 8,
        } + u8::from(gradients > 0);
        if let Some(slot) = counts.get_mut(n_ticks) {
            *slot = (mode, t.saturating_sub(overhead) * INSTRUCTIONS_PER_TICK);
        }
        n_ticks += 1;
    }
    let tick_stack = stack_used().saturating_sub(loop_frame);
    writeln!(out, "replay ticks {n_ticks} mismatches {mismatches}")?;
    writeln!(out, "replay_training ticks {training_ticks} most_gradients {most_gradients}")?;
    setpoints.report(out)?;
    let kinds = [
        (0u8, "track"),
        (1, "track_training"),
        (2, "nearest"),
        (3, "nearest_training"),
        (4, "reflex"),
        (5, "reflex_training"),
        (6, "hold"),
        (7, "hold_training"),
        (8, "relocate"),
        (9, "relocate_training"),
    ];
    for (mode, name) in kinds {
        let mut these = [0u32; MAX_TICKS];
        let mut n = 0usize;
        for &(m, c) in counts.iter().take(n_ticks.min(MAX_TICKS)) {
            if m == mode
                && let Some(slot) = these.get_mut(n)
            {
                *slot = c;
                n += 1;
            }
        }
        let Some(these) = these.get_mut(..n) else { continue };
        if these.is_empty() {
            continue;
        }
        these.sort_unstable();
        let (min, med, max) = (these.first(), these.get(n / 2), these.last());
        if let (Some(min), Some(med), Some(max)) = (min, med, max) {
            writeln!(out, "replay_instructions {name} ticks {n} min {min} median {med} max {max}")?;
        }
    }
    writeln!(out, "memory tracker_bytes {}", core::mem::size_of::<Tracker>())?;
    Ok(tick_stack)
}

/// SysTick ticks spent in `f` (the counter counts down from its 24-bit reload).
#[inline(never)]
fn ticks(f: impl FnOnce()) -> u32 {
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    start.wrapping_sub(end) & 0x00ff_ffff
}

struct Memory {
    flash: u32,
    static_ram: u32,
}

#[allow(unsafe_code)]
fn memory() -> Memory {
    unsafe extern "C" {
        static __sidata: u8;
        static __sdata: u8;
        static __edata: u8;
        static __sheap: u8;
    }
    // Only the addresses of the linker's symbols are taken; nothing is read.
    let (sidata, sdata, edata, sheap) = (
        &raw const __sidata as u32,
        &raw const __sdata as u32,
        &raw const __edata as u32,
        &raw const __sheap as u32,
    );
    // Flash starts at 0: vector table, text, rodata, then the .data image.
    Memory { flash: sidata + (edata - sdata), static_ram: sheap - sdata }
}

/// Fills the window below the current stack pointer with a pattern.
#[allow(unsafe_code)]
fn paint_stack() -> Option<()> {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = sp.checked_sub(STACK_WINDOW)?;
    // Leave 256 bytes below this frame alone: paint_stack's own frame and its callee.
    let mut p = bottom;
    while p < sp - 256 {
        // SAFETY: [bottom, sp) is unused stack inside RAM (4 MiB, the stack at its top);
        // writing it before anything lives there cannot corrupt state.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    Some(())
}

/// Stack in use now, bytes below the top.
#[allow(unsafe_code)]
fn stack_depth() -> usize {
    unsafe extern "C" {
        static _stack_start: u32;
    }
    (&raw const _stack_start as usize).saturating_sub(cortex_m::register::msp::read() as usize)
}

/// Deepest stack use since [`paint_stack`], bytes (from the top of the painted window).
#[allow(unsafe_code)]
fn stack_used() -> usize {
    unsafe extern "C" {
        static _stack_start: u32;
    }
    let top = &raw const _stack_start as usize;
    let bottom = top - STACK_WINDOW;
    let mut p = bottom;
    // SAFETY: reads of words inside RAM, in the painted window below the stack's top.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

#[exception]
#[allow(unsafe_code)]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::nop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::nop();
    }
}
