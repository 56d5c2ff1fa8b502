//! `simulate --record-inputs`: UAV 1's ticks — every input its flight computer received and
//! every output it produced — in `core`'s recording format ([`firetrack_core::record`]), which
//! the firmware replays without allocation and compares bit for bit.

use firetrack_core::config::Config;
use firetrack_core::link::Key;
use firetrack_core::record::{HEADER_LEN, Header, Writer, fingerprint};
use firetrack_core::tracker::{Member, TickInput, TickOutput};

/// Largest encoded tick accepted: far above a tick's seen lines, messages and initial front.
pub const MAX_TICK_BYTES: usize = 1 << 20;

/// A tick too large to record (beyond [`MAX_TICK_BYTES`] encoded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickTooLarge {
    /// The tick's time, s.
    pub t_s: f32,
}

impl std::fmt::Display for TickTooLarge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "recording: the tick at {} s exceeds {MAX_TICK_BYTES} bytes", self.t_s)
    }
}

impl std::error::Error for TickTooLarge {}

/// A recording being built in memory.
pub struct Recorder {
    header: Header,
    bytes: Vec<u8>,
    scratch: Vec<u8>,
}

impl Recorder {
    /// A recording of team member `member` flying `cfg` with predictor seed `seed`, its
    /// messages sealed under `key` (the recording names the key by its id; it does not carry
    /// it).
    pub fn new(cfg: &Config, member: Member, seed: u64, key: &Key) -> Self {
        let header = Header { member, config: fingerprint(cfg), seed, key_id: key.id() };
        Self { header, bytes: header.encode().to_vec(), scratch: vec![0; MAX_TICK_BYTES] }
    }

    /// Appends one tick.
    ///
    /// # Errors
    /// [`TickTooLarge`] for a tick whose encoding exceeds 1 MiB.
    pub fn push(&mut self, input: &TickInput<'_>, output: &TickOutput) -> Result<(), TickTooLarge> {
        // core's writer starts every buffer with a header: encode the tick after one, keep the tick.
        let mut w = Writer::new(&mut self.scratch, &self.header);
        w.push(input, output);
        if w.overflowed() {
            return Err(TickTooLarge { t_s: input.now_s });
        }
        let end = w.len();
        self.bytes.extend_from_slice(&self.scratch[HEADER_LEN..end]);
        Ok(())
    }

    /// The recording's bytes.
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}
