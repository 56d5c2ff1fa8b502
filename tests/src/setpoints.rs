//! The autopilot setpoint streams (PX4 offboard and ArduPlane GUIDED) that the firmware and the
//! host both build from a replay's outputs, folded into a digest of every frame's bytes and send
//! time, so that the firmware's frames compare with the host's byte for byte in one line.

use core::fmt::Write;
use firetrack_core::autopilot::{Config, Kind, Sink, Stream};
use firetrack_core::mavlink::Frame;
use firetrack_core::uav::{Control, State};

/// Flight altitude of the recorded UAV (the dissertation's 200 m), m.
const ALTITUDE_M: f32 = 200.0;

/// Counts and a 64-bit FNV-1a hash of every frame's send time (its `f32` bits) and bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest {
    /// Frames sent.
    pub frames: u32,
    /// Their bytes.
    pub bytes: u32,
    /// FNV-1a of send times and bytes, in order.
    pub hash: u64,
}

impl Digest {
    const fn new() -> Self {
        Self { frames: 0, bytes: 0, hash: 0xcbf2_9ce4_8422_2325 }
    }

    fn fold(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.hash = (self.hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

impl Sink for Digest {
    fn send(&mut self, t_s: f32, frame: &Frame) {
        self.fold(&t_s.to_bits().to_le_bytes());
        self.fold(frame.as_bytes());
        self.frames += 1;
        self.bytes += frame.as_bytes().len() as u32;
    }
}

/// One UAV's two streams over a replay.
pub struct Setpoints {
    px4: Stream,
    arduplane: Stream,
    px4_sent: Digest,
    arduplane_sent: Digest,
    refused: u32,
}

impl Default for Setpoints {
    fn default() -> Self {
        Self {
            px4: Stream::new(Config::new(Kind::Px4, 1, ALTITUDE_M)),
            arduplane: Stream::new(Config::new(Kind::ArduPlane, 1, ALTITUDE_M)),
            px4_sent: Digest::new(),
            arduplane_sent: Digest::new(),
            refused: 0,
        }
    }
}

impl Setpoints {
    /// One tick of `dt_s` at `now_s`: the tick's input state and output control.
    pub fn tick(&mut self, now_s: f32, dt_s: f32, state: &State, control: Control) {
        let px4 = self.px4.tick(now_s, dt_s, state, control, &mut self.px4_sent);
        let ardu = self.arduplane.tick(now_s, dt_s, state, control, &mut self.arduplane_sent);
        self.refused += u32::from(px4.is_err()) + u32::from(ardu.is_err());
    }

    /// The line the firmware prints and the host test expects.
    ///
    /// # Errors
    /// The writer's.
    pub fn report(&self, out: &mut dyn Write) -> core::fmt::Result {
        let (p, a) = (self.px4_sent, self.arduplane_sent);
        writeln!(
            out,
            "setpoints px4 frames {} bytes {} fnv {:016x} arduplane frames {} bytes {} fnv {:016x} refused {}",
            p.frames, p.bytes, p.hash, a.frames, a.bytes, a.hash, self.refused
        )
    }
}
