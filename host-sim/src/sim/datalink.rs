//! The radio between the UAVs: every message broadcast in a tick reaches each teammate at the
//! next tick, unless the link drops, delays or corrupts it.
//!
//! Faults are drawn per message and receiver from the run's datalink stream, in a fixed order
//! (sender, then receiver), so a run is reproducible. A delayed message arrives `1 + delay +
//! jitter` ticks after it was sent, `jitter` uniform in `0..=jitter_ticks`: messages may arrive
//! out of order, and the receiving tracker drops the older one as a replay (it counts it). A
//! corrupted message has one random bit flipped; the receiver's checksum rejects it (counted
//! `corrupt`: CRC-32 catches every single-bit error, before the authentication tag is checked).
//!
//! Every message is sealed under the run's mission key ([`mission_key`]): the scenario's
//! `mission_key_hex`, or else a key derived from the seed. Either is a
//! simulation's key, known to whoever holds the scenario or the seed; a real mission loads a
//! key generated for it alone from a file provisioned on each flight computer.

use firetrack_core::link::{KEY_LEN, Key, WIRE_LEN};
use serde::{Deserialize, Deserializer, Serialize};

use super::rng::{SplitMix64, Stream};

/// The datalink's faults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkConfig {
    /// Probability that a message does not reach a receiver, in [0, 1].
    pub drop_rate: f64,
    /// Ticks every message is late beyond the next tick.
    pub delay_ticks: u32,
    /// Further random lateness, uniform in `0..=jitter_ticks` ticks per message and receiver.
    pub jitter_ticks: u32,
    /// Probability that a delivered message has one bit flipped, in [0, 1].
    pub corrupt_rate: f64,
}

/// A mission key as the scenario file gives it: 32 bytes in 64 hex digits.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct KeyHex(pub [u8; KEY_LEN]);

impl core::fmt::Debug for KeyHex {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("KeyHex(..)")
    }
}

/// Why a `mission_key_hex` is not a key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyHexError {
    /// It is not `2 · KEY_LEN` characters long.
    Length {
        /// Characters found.
        chars: usize,
    },
    /// A character that is not a hex digit.
    NotHex {
        /// Near this 1-based position (the first of its pair of digits).
        position: usize,
    },
}

impl core::fmt::Display for KeyHexError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::Length { chars } => write!(
                f,
                "`mission_key_hex` must be {} hex digits ({KEY_LEN} bytes), found {chars} characters",
                2 * KEY_LEN
            ),
            Self::NotHex { position } => {
                write!(
                    f,
                    "`mission_key_hex` has a character that is not a hex digit near position {position}"
                )
            }
        }
    }
}

impl std::error::Error for KeyHexError {}

impl std::str::FromStr for KeyHex {
    type Err = KeyHexError;

    fn from_str(text: &str) -> Result<Self, KeyHexError> {
        let digits = text.as_bytes();
        if digits.len() != 2 * KEY_LEN {
            return Err(KeyHexError::Length { chars: text.chars().count() });
        }
        let mut key = [0u8; KEY_LEN];
        for (k, (byte, pair)) in key.iter_mut().zip(digits.chunks(2)).enumerate() {
            let pair = std::str::from_utf8(pair).ok().and_then(|p| u8::from_str_radix(p, 16).ok());
            *byte = pair.ok_or(KeyHexError::NotHex { position: 2 * k + 1 })?;
        }
        Ok(Self(key))
    }
}

impl<'de> Deserialize<'de> for KeyHex {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?.parse().map_err(serde::de::Error::custom)
    }
}

impl LinkConfig {
    /// The first impossible value, as `(field, reason)`.
    ///
    /// # Errors
    /// The field's name under `datalink` and what is wrong with it.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let rate = |name: &'static str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err((name, format!("must lie in [0, 1], found {v}")))
            }
        };
        rate("datalink.drop_rate", self.drop_rate)?;
        rate("datalink.corrupt_rate", self.corrupt_rate)?;
        if self.delay_ticks > MAX_LATENESS_TICKS || self.jitter_ticks > MAX_LATENESS_TICKS {
            let field = if self.delay_ticks > MAX_LATENESS_TICKS {
                "datalink.delay_ticks"
            } else {
                "datalink.jitter_ticks"
            };
            return Err((field, format!("must be at most {MAX_LATENESS_TICKS} ticks")));
        }
        Ok(())
    }
}

/// The bytes of the run's mission key: the scenario's `mission_key_hex`, or else drawn from
/// the seed's mission-key stream.
pub fn mission_key_bytes(given: Option<&KeyHex>, seed: u64) -> [u8; KEY_LEN] {
    if let Some(KeyHex(bytes)) = given {
        return *bytes;
    }
    let mut rng = SplitMix64::stream(seed, Stream::MissionKey);
    let mut key = [0u8; KEY_LEN];
    for chunk in key.chunks_mut(8) {
        chunk.copy_from_slice(&rng.next_u64().to_le_bytes());
    }
    key
}

/// The run's mission key, every flight computer's.
pub fn mission_key(given: Option<&KeyHex>, seed: u64) -> Key {
    Key::new(&mission_key_bytes(given, seed))
}

/// Longest lateness accepted, ticks: ten minutes at 1 s (far beyond the tracker's 5 s staleness).
pub const MAX_LATENESS_TICKS: u32 = 600;

/// What the link did, over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LinkStats {
    /// Messages broadcast.
    pub sent: u64,
    /// Copies addressed to teammates (one per sender and receiver).
    pub addressed: u64,
    /// Copies dropped.
    pub dropped: u64,
    /// Copies delivered later than the next tick.
    pub delayed: u64,
    /// Copies delivered with a flipped bit.
    pub corrupted: u64,
    /// Copies handed to a receiver.
    pub delivered: u64,
    /// Copies still in flight at the end, or addressed to a UAV that had failed.
    pub undelivered: u64,
}

struct InFlight {
    due_tick: u64,
    to: usize,
    bytes: [u8; WIRE_LEN],
}

/// The link: messages in flight and the fault stream.
pub struct Datalink {
    config: LinkConfig,
    rng: SplitMix64,
    in_flight: Vec<InFlight>,
    stats: LinkStats,
}

impl Datalink {
    /// A link with these faults, drawing from `rng`.
    pub fn new(config: LinkConfig, rng: SplitMix64) -> Self {
        Self { config, rng, in_flight: Vec::new(), stats: LinkStats::default() }
    }

    /// Broadcasts `bytes` from UAV `from` at `tick` to the others of `team` UAVs that are `alive`.
    pub fn send(&mut self, from: usize, tick: u64, bytes: &[u8; WIRE_LEN], alive: &[bool]) {
        self.stats.sent += 1;
        for (to, _) in alive.iter().enumerate().filter(|(to, up)| *to != from && **up) {
            self.stats.addressed += 1;
            if self.rng.chance(self.config.drop_rate) {
                self.stats.dropped += 1;
                continue;
            }
            let jitter = if self.config.jitter_ticks > 0 {
                self.rng.below(u64::from(self.config.jitter_ticks) + 1)
            } else {
                0
            };
            let late = u64::from(self.config.delay_ticks) + jitter;
            if late > 0 {
                self.stats.delayed += 1;
            }
            let mut copy = *bytes;
            if self.rng.chance(self.config.corrupt_rate) {
                let bit = self.rng.below(WIRE_LEN as u64 * 8) as usize;
                copy[bit / 8] ^= 1 << (bit % 8);
                self.stats.corrupted += 1;
            }
            self.in_flight.push(InFlight { due_tick: tick + 1 + late, to, bytes: copy });
        }
    }

    /// The messages due at `tick` for UAV `to`, in the order they were sent, into `out`.
    pub fn receive(&mut self, to: usize, tick: u64, out: &mut Vec<[u8; WIRE_LEN]>) {
        out.clear();
        let mut k = 0;
        while k < self.in_flight.len() {
            let m = &self.in_flight[k];
            if m.to == to && m.due_tick <= tick {
                out.push(self.in_flight.remove(k).bytes);
            } else {
                k += 1;
            }
        }
        self.stats.delivered += out.len() as u64;
    }

    /// Forgets what is addressed to UAV `to` (it failed).
    pub fn drop_receiver(&mut self, to: usize) {
        let before = self.in_flight.len();
        self.in_flight.retain(|m| m.to != to);
        self.stats.undelivered += (before - self.in_flight.len()) as u64;
    }

    /// What the link did so far (messages still in flight count as undelivered).
    pub fn stats(&self) -> LinkStats {
        LinkStats { undelivered: self.stats.undelivered + self.in_flight.len() as u64, ..self.stats }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(b: u8) -> [u8; WIRE_LEN] {
        [b; WIRE_LEN]
    }

    #[test]
    fn a_perfect_link_delivers_next_tick_to_everyone_else() {
        let mut l = Datalink::new(LinkConfig::default(), SplitMix64::new(1));
        let alive = [true, true, true];
        l.send(0, 5, &msg(7), &alive);
        let mut out = Vec::new();
        l.receive(1, 5, &mut out);
        assert!(out.is_empty(), "not in the same tick");
        l.receive(0, 6, &mut out);
        assert!(out.is_empty(), "not to the sender");
        l.receive(1, 6, &mut out);
        assert_eq!(out, vec![msg(7)]);
        l.receive(2, 6, &mut out);
        assert_eq!(out.len(), 1);
        let s = l.stats();
        assert_eq!((s.sent, s.addressed, s.delivered, s.dropped, s.undelivered), (1, 2, 2, 0, 0));
    }

    #[test]
    fn faults_are_counted_and_reproducible() {
        let cfg = LinkConfig { drop_rate: 0.3, delay_ticks: 1, jitter_ticks: 2, corrupt_rate: 0.2 };
        let run = || {
            let mut l = Datalink::new(cfg, SplitMix64::new(9));
            let mut got = Vec::new();
            let mut out = Vec::new();
            for tick in 0..1000u64 {
                l.send(0, tick, &msg((tick % 251) as u8), &[true, true]);
                l.receive(1, tick, &mut out);
                got.extend(out.iter().map(|m| {
                    let v = if m[0] == m[1] { m[0] } else { m[2] };
                    (tick, v, m.iter().filter(|b| **b != v).count())
                }));
            }
            (got, l.stats())
        };
        let (a, stats) = run();
        assert_eq!(a, run().0);
        assert!((250..350).contains(&stats.dropped), "{stats:?}");
        assert_eq!(stats.delayed, stats.addressed - stats.dropped);
        assert_eq!(stats.delivered + stats.undelivered + stats.dropped, stats.addressed);
        assert!(a.iter().all(|(_, _, flipped)| *flipped <= 1));
        assert!(stats.corrupted > 80, "{stats:?}");
    }

    #[test]
    fn the_key_is_the_files_or_the_seeds_and_never_printed() {
        assert_eq!(mission_key_bytes(None, 1), mission_key_bytes(None, 1));
        assert_ne!(mission_key_bytes(None, 1), mission_key_bytes(None, 2));
        let hex = "00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF";
        let given: KeyHex = hex.parse().unwrap();
        assert_eq!(mission_key_bytes(Some(&given), 1)[..4], [0x00, 0x11, 0x22, 0x33]);
        assert_eq!(
            mission_key_bytes(Some(&given), 1),
            mission_key_bytes(Some(&given), 2),
            "a given key ignores the seed"
        );
        assert_eq!(mission_key_bytes(Some(&given), 1)[31], 0xff);
        assert!(!format!("{given:?}").to_lowercase().contains("aabbcc"));
        let short = "abc".parse::<KeyHex>().unwrap_err().to_string();
        assert!(short.contains("64 hex digits") && short.contains("found 3"), "{short}");
        let bad = format!("{}zz", &hex[..62]).parse::<KeyHex>().unwrap_err().to_string();
        assert!(bad.contains("not a hex digit near position 63"), "{bad}");
        let wide = format!("{}é", &hex[..62]);
        assert!(wide.parse::<KeyHex>().is_err(), "a 2-byte character is not two digits");
    }

    #[test]
    fn impossible_settings_name_their_field() {
        let bad = LinkConfig { drop_rate: 1.5, ..LinkConfig::default() };
        assert_eq!(bad.validate().unwrap_err().0, "datalink.drop_rate");
        let late = LinkConfig { jitter_ticks: 10_000, ..LinkConfig::default() };
        assert_eq!(late.validate().unwrap_err().0, "datalink.jitter_ticks");
    }
}
