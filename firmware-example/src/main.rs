//! firetrack's core on a Cortex-M board: by default MPS2-AN386 (Cortex-M4F) under QEMU, or
//! with a board feature (`stm32h743`, `stm32f765`, `stm32f405`) a real flight board, whose
//! memory layout the link proves (`boards/`).
//!
//! Runs the fixed sequence of `firetrack_tests::parity` (UAV model, footprint, planning) through
//! `firetrack-core` and prints its results in the same text form the host produces, so the
//! integration test can compare them bit for bit. Then prints counts of one UAV-model step, of
//! each planning tick, of sealing and checking one datalink message and of each replayed
//! tracker tick (instructions under QEMU, repeatable run after run; cycles on a board), the
//! flash and static RAM it occupies (from the linker's symbols) and the stack it used (painted
//! window). Under QEMU it prints over semihosting and exits with status 0, or 1 when anything
//! failed; on a board it prints over RTT and idles.
#![no_std]
#![no_main]

#[cfg(any(
    all(feature = "stm32h743", feature = "stm32f765"),
    all(feature = "stm32h743", feature = "stm32f405"),
    all(feature = "stm32f765", feature = "stm32f405"),
))]
compile_error!("choose at most one board feature");

#[cfg(feature = "hardware")]
mod hardware;
#[cfg(not(feature = "hardware"))]
mod qemu;

#[cfg(feature = "hardware")]
use hardware as board;
#[cfg(not(feature = "hardware"))]
use qemu as board;

use core::fmt::Write;
use core::hint::black_box;
use core::mem::MaybeUninit;

use board::{Meter, UNIT};
use cortex_m_rt::{ExceptionFrame, entry, exception};

/// The tracker this board flies: the default capacities, or the compact ones (512 fire
/// points, for the STM32F405's 128 KiB of SRAM).
#[cfg(not(feature = "compact"))]
type Preset = firetrack_core::tracker::Tracker;
#[cfg(feature = "compact")]
type Preset = firetrack_core::tracker::CompactTracker;

/// Timed repetitions of the single step: all must agree.
const REPEATS: u32 = 5;

const PAINT: u32 = 0xdead_beef;

/// The tracker's storage: static RAM (`.bss`, no flash; on the STM32H743 the AXI SRAM), built
/// in place by `Tracker::new_in`.
#[cfg_attr(feature = "stm32h743", unsafe(link_section = ".axisram"))]
static mut TRACKER: MaybeUninit<Preset> = MaybeUninit::uninit();

#[entry]
#[allow(unsafe_code)]
fn main() -> ! {
    let storage = &raw mut TRACKER;
    // SAFETY: `main` runs once and never returns, and nothing else names `TRACKER`: this is
    // the only reference to it.
    let tracker = unsafe { &mut *storage };
    let ok = paint_stack().is_some() && run(tracker).is_ok();
    board::exit(ok)
}

fn run(tracker: &mut MaybeUninit<Preset>) -> Result<(), core::fmt::Error> {
    let mut out = board::open().ok_or(core::fmt::Error)?;
    writeln!(out, "firetrack firmware-example")?;
    firetrack_tests::parity::run(&mut out)?;

    let meter = Meter::start(cortex_m::Peripherals::take().ok_or(core::fmt::Error)?);
    let (model, state, control) = firetrack_tests::parity::timed_step().map_err(|_| core::fmt::Error)?;
    for _ in 0..REPEATS {
        let n = meter.count(|| {
            let _ = black_box(model.step(black_box(&state), black_box(control)));
        });
        writeln!(out, "timing uav_step_{UNIT} {n}")?;
    }
    let n = meter.count(|| {
        let mut s = state;
        for _ in 0..1000 {
            if let Ok(next) = model.step(black_box(&s), black_box(control)) {
                s = next;
            }
        }
        black_box(s);
    });
    writeln!(out, "timing uav_1000_steps_{UNIT} {n}")?;
    time_planning(&mut out, &meter)?;
    time_link(&mut out, &meter)?;
    let before_replay = stack_used();
    let tick_stack = replay(&mut out, &meter, tracker)?;
    meter.stop();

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
fn time_planning(out: &mut impl Write, meter: &Meter) -> core::fmt::Result {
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
        let n = meter.count(|| {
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
        writeln!(out, "timing plan_step_{UNIT} {k} {n}")?;
        state = model.step(&state, plan.first()).map_err(|_| core::fmt::Error)?;
    }
    Ok(())
}

/// Instruction counts of sealing one full datalink message and of checking it: genuine,
/// forged (sealed under another key: the whole tag is computed, then refused) and corrupted
/// (refused by the CRC before the tag).
fn time_link(out: &mut impl Write, meter: &Meter) -> core::fmt::Result {
    use firetrack_core::link::{KEY_LEN, Key, Message, WIRE_LEN};

    let key = Key::new(&firetrack_tests::link::REPLAY_KEY);
    let msg = firetrack_tests::link::timed_message();
    let mut wire = [0u8; WIRE_LEN];
    let n = meter.count(|| wire = black_box(&msg).encode(black_box(&key)));
    writeln!(out, "timing link_seal_{UNIT} {n}")?;
    let forged = msg.encode(&Key::new(&[0; KEY_LEN]));
    let mut corrupt = wire;
    if let Some(b) = corrupt.get_mut(100) {
        *b ^= 1;
    }
    for (name, bytes, accept) in
        [("check", &wire, true), ("check_forged", &forged, false), ("check_corrupt", &corrupt, false)]
    {
        let mut accepted = false;
        let n = meter.count(|| accepted = Message::decode(black_box(bytes), black_box(&key)).is_ok());
        if accepted != accept {
            return writeln!(out, "link error {name}");
        }
        writeln!(out, "timing link_{name}_{UNIT} {n}")?;
    }
    Ok(())
}

/// The host's recording of one tracker's ticks (see `build.rs`); empty when none was given.
static RECORDING: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/recording.bin"));

/// Most ticks whose counts are kept for the median (the recording has 180): small, so the
/// example's stack fits a 64 KiB CCM with room to spare.
const MAX_TICKS: usize = 256;

/// The predictor the recording was made with: the network, or with the `extrapolation`
/// feature the on-board extrapolation.
const PREDICTOR: firetrack_core::config::PredictorKind = if cfg!(feature = "extrapolation") {
    firetrack_core::config::PredictorKind::Extrapolation
} else {
    firetrack_core::config::PredictorKind::Network
};

/// Replays [`RECORDING`] through a `Tracker` built in `slot` with the default configuration
/// flying [`PREDICTOR`], comparing every output with the host's bit for bit, and prints the
/// mismatches and per-mode counts. Returns the deepest stack below the replay loop's frame: a tick's own.
fn replay(
    out: &mut impl Write,
    meter: &Meter,
    slot: &mut MaybeUninit<Preset>,
) -> Result<usize, core::fmt::Error> {
    use firetrack_core::record::{self, Buffers, Reader};
    use firetrack_core::tracker::Mode;

    if RECORDING.is_empty() {
        writeln!(out, "replay none")?;
        return Ok(0);
    }
    let cfg = firetrack_tests::replay::config(PREDICTOR);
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
    let tracker = Preset::new_in(slot, &cfg, &key, reader.header.member, reader.header.seed)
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
        let n = meter.count(|| result = Some(buf.with_input(|input| tracker.step(input))));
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
            *slot = (mode, n);
        }
        n_ticks += 1;
    }
    let tick_stack = stack_used().saturating_sub(loop_frame);
    writeln!(out, "replay ticks {n_ticks} mismatches {mismatches}")?;
    if n_ticks > MAX_TICKS {
        writeln!(out, "replay_{UNIT} counted the first {MAX_TICKS} of {n_ticks} ticks")?;
    }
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
            writeln!(out, "replay_{UNIT} {name} ticks {n} min {min} median {med} max {max}")?;
        }
    }
    writeln!(out, "memory tracker_bytes {}", core::mem::size_of::<Preset>())?;
    Ok(tick_stack)
}

struct Memory {
    flash: u32,
    static_ram: u32,
}

#[allow(unsafe_code)]
fn memory() -> Memory {
    unsafe extern "C" {
        static __vector_table: u8;
        static __sidata: u8;
        static __sdata: u8;
        static __edata: u8;
        static __sheap: u8;
    }
    // Only the addresses of the linker's symbols are taken; nothing is read.
    let (flash_start, sidata, sdata, edata, sheap) = (
        &raw const __vector_table as u32,
        &raw const __sidata as u32,
        &raw const __sdata as u32,
        &raw const __edata as u32,
        &raw const __sheap as u32,
    );
    // Flash from its start: vector table, text, rodata, then the .data image. Static RAM:
    // `.data`, `.bss` and `.uninit` in the RAM region (not the H743's AXI SRAM).
    Memory { flash: sidata + (edata - sdata) - flash_start, static_ram: sheap - sdata }
}

/// The stack's region: from its lowest address (`_stack_end`: the statics' end, or another
/// region's start where the board's memory file says so) to its top (`_stack_start`).
#[allow(unsafe_code)]
fn stack_region() -> (usize, usize) {
    unsafe extern "C" {
        static _stack_end: u32;
        static _stack_start: u32;
    }
    // Only the addresses of the linker's symbols are taken; nothing is read.
    (&raw const _stack_end as usize, &raw const _stack_start as usize)
}

/// Fills the stack's unused region below the current stack pointer with a pattern.
#[allow(unsafe_code)]
fn paint_stack() -> Option<()> {
    let sp = cortex_m::register::msp::read() as usize;
    let (bottom, _) = stack_region();
    // Leave 256 bytes below this frame alone: paint_stack's own frame and its callee.
    let end = sp.checked_sub(256)?;
    let mut p = bottom;
    while p < end {
        // SAFETY: [bottom, sp) is the stack's region below its pointer, which nothing uses
        // (there is no heap); writing it before anything lives there cannot corrupt state.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    Some(())
}

/// Stack in use now, bytes below the top.
fn stack_depth() -> usize {
    stack_region().1.saturating_sub(cortex_m::register::msp::read() as usize)
}

/// Deepest stack use since [`paint_stack`], bytes (from the top of the stack's region).
#[allow(unsafe_code)]
fn stack_used() -> usize {
    let (bottom, top) = stack_region();
    let mut p = bottom;
    // SAFETY: reads of words inside the stack's region, below its top.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// A fault or a panic ends the run as a failure (under QEMU: exit status 1).
#[exception]
#[allow(unsafe_code)]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    board::exit(false)
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    board::exit(false)
}
