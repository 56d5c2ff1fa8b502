//! A fixed input sequence that the host and the Cortex-M firmware both run through
//! `firetrack-core`, written in one text form so their outputs compare line by line.
//!
//! Every float is printed as its IEEE-754 bits in hex: the comparison is bit for bit, and the
//! firmware needs no float formatting (≈ 8 KB of flash). The sequence exercises the kernels in
//! `math`, clamped and unclamped UAV steps, rejected inputs, and footprint queries at many
//! headings, for both footprint kinds.

use core::fmt::Write;
use firetrack_core::camera::{Camera, Footprint, FootprintSpec};
use firetrack_core::uav::{Control, Limits, Model, State};
use firetrack_core::{Vec2, config, math};

/// UAV steps in the sequence.
pub const STEPS: u32 = 240;

/// Footprint probe points per step.
pub const PROBES: u32 = 16;

/// A tiny deterministic generator (xorshift32): the same numbers on every target.
struct Xorshift(u32);

impl Xorshift {
    fn next_u32(&mut self) -> u32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        x
    }

    /// Uniform in [lo, hi), from the top 24 bits (exact in `f32`).
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0);
        lo + (hi - lo) * unit
    }
}

/// The model, start state and control whose single step the firmware times.
///
/// # Errors
/// Never for these constants; the type says so only because [`Model::new`] validates.
pub fn timed_step() -> Result<(Model, State, Control), config::Error> {
    let model = Model::new(Limits::CHAPTER_3, 1.0)?;
    let state = State { position: Vec2::new(4000.0, 5000.0), speed_m_s: 18.0, heading_rad: 0.314_159_27 };
    Ok((model, state, Control { accel_m_s2: 3.0, bank_rad: 0.2 }))
}

fn bits(x: f32) -> u32 {
    x.to_bits()
}

/// Runs the whole sequence, writing one line per result.
///
/// # Errors
/// Whatever `out` returns.
pub fn run<W: Write>(out: &mut W) -> core::fmt::Result {
    let mut rng = Xorshift(0x2545_f491);

    for i in 0..64 {
        let x = rng.uniform(-40.0, 40.0) + i as f32 * 0.01;
        let (s, c) = math::sin_cos(x);
        let r = rng.uniform(0.0, 1.0e6);
        writeln!(
            out,
            "math {:08x} {:08x} {:08x} {:08x} {:08x}",
            bits(x),
            bits(s),
            bits(c),
            bits(math::tan(x * 0.035)),
            bits(math::sqrt(r))
        )?;
    }

    let footprints =
        [FootprintSpec::DISSERTATION.footprint(), Footprint::from_camera(&Camera::DJI_PHANTOM_4, 200.0)];
    for (k, fp) in footprints.iter().enumerate() {
        match fp {
            Ok(fp) => writeln!(
                out,
                "footprint {k} {:08x} {:08x}",
                bits(fp.along_track_m()),
                bits(fp.across_track_m())
            )?,
            Err(e) => writeln!(out, "footprint {k} error {e}")?,
        }
    }

    let (model, mut state, _) = match timed_step() {
        Ok(t) => t,
        Err(e) => return writeln!(out, "model error {e}"),
    };
    for k in 0..STEPS {
        // Every 40th step feeds a non-finite control: it must be refused and change nothing.
        let control = if k % 40 == 39 {
            Control { accel_m_s2: f32::NAN, bank_rad: 0.0 }
        } else {
            Control { accel_m_s2: rng.uniform(-7.0, 7.0), bank_rad: rng.uniform(-1.3, 1.3) }
        };
        match model.step(&state, control) {
            Ok(next) => state = next,
            Err(e) => writeln!(out, "reject {k} {e}")?,
        }
        let p = state.position;
        writeln!(
            out,
            "uav {k} {:08x} {:08x} {:08x} {:08x}",
            bits(p.x),
            bits(p.y),
            bits(state.speed_m_s),
            bits(state.heading_rad)
        )?;

        for (f, fp) in footprints.iter().enumerate() {
            let Ok(fp) = fp else { continue };
            let view = fp.at(&state);
            let mut mask = 0u32;
            for j in 0..PROBES {
                let probe = p + Vec2::new(rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0));
                if view.contains(probe) {
                    mask |= 1 << j;
                }
            }
            let b = view.to_body(p + Vec2::new(100.0, -50.0));
            writeln!(out, "fov {k} {f} {mask:04x} {:08x} {:08x}", bits(b.x), bits(b.y))?;
        }
    }
    writeln!(out, "end")
}
