//! The datalink message each UAV broadcasts once per tick, and its fixed-size, authenticated
//! wire format.
//!
//! A message carries what teammates need: the sender's state (for the collision term and to
//! place its footprint), its planned trajectory (eq 41–42 against each stage) and a bounded
//! batch of the fire line it observed this tick (folded into the teammates' belief maps).
//!
//! Wire format, version 4, little-endian, exactly [`WIRE_LEN`] bytes:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–1 | magic `b"FT"` |
//! | 2 | version (4) |
//! | 3 | sender id |
//! | 4–7 | sequence number (`u32`, +1 per message) |
//! | 8–11 | send time, ms since ignition (`u32`) |
//! | 12–27 | state: x, y, speed, heading (`f32` × 4) |
//! | 28 | plan length `n ≤ PLAN_LEN` |
//! | 29 … | plan positions (`f32` x, y) × `PLAN_LEN` (unused slots zero) |
//! | … | observed point count `m ≤ OBS_LEN`, line count `l ≤ OBS_LINES`, closed-line bit mask, flags (bit 0: [`Message::camera_frame`]; bit 1: [`Message::ground`] burned, only in a frame without lines; the others zero) |
//! | … | observed points (`f32` x, y) × `OBS_LEN`, line ends (`u8`, exclusive) × `OBS_LINES` |
//! | next [`TAG_LEN`] | tag: HMAC-SHA256 under the mission [`Key`] of every byte before it, its leftmost 16 bytes |
//! | last 4 | CRC-32 (IEEE) of every byte before it, the tag included |
//!
//! The tag proves a message was written by a holder of the mission key; the CRC stays so
//! that a receiver tells a message damaged in transit ([`DecodeError::Checksum`], counted
//! *corrupt*) from one that arrived intact but was not sealed under its key
//! ([`DecodeError::Mac`], counted as a forgery), for four bytes and a table lookup per byte.
//! The tag is half of the hash, the shortest RFC 2104 §5 recommends: a forger's chance per
//! attempt is 2⁻¹²⁸. It is compared in constant time (`hmac`'s `verify_truncated_left`).
//!
//! A ground station uploads no-fly zones (geofences, as PX4 and ArduPilot fences) in a second
//! kind of message, the [`FenceMessage`], version 1, exactly [`FENCE_WIRE_LEN`] bytes, sealed
//! and checked the same way under the same key:
//!
//! | bytes | field |
//! | --- | --- |
//! | 0–1 | magic `b"FG"` ([`FENCE_MAGIC`]) |
//! | 2 | version (1) |
//! | 3 | fence count `n ≤ MAX_GEOFENCES` (0 clears the fences) |
//! | 4–7 | sequence number (`u32`, above the last one accepted) |
//! | 8 … | per fence slot × [`MAX_GEOFENCES`]: vertex count (`u8`, 3 to [`MAX_OBSTACLE_VERTICES`] in the first `n` slots), vertices (`f32` x, y) × [`MAX_OBSTACLE_VERTICES`] (unused slots and vertices zero) |
//! | next [`TAG_LEN`] | tag: HMAC-SHA256 under the mission [`Key`] of every byte before it, its leftmost 16 bytes |
//! | last 4 | CRC-32 (IEEE) of every byte before it, the tag included |
//!
//! Its own magic and length keep the two kinds apart: a fence message handed to
//! [`Message::decode`] fails on its length, a broadcast handed to [`FenceMessage::decode`]
//! likewise, and the magic is under the tag, so no sealed bytes of one kind are a valid tag's
//! input for the other. A fence message carries no sender and no time: fences are the ground
//! station's, and hold until the next set replaces them; its sequence number alone orders them
//! (see [`crate::tracker::Tracker::receive_fences`]).
//!
//! Decoding checks everything and returns a typed [`DecodeError`]; a message is never half
//! trusted. Whether the sender belongs to the team, and replay protection (a time and sequence
//! number newer than the sender's last accepted ones), are the receiver's: see
//! [`crate::tracker::LinkCounts`]. The key is shared by the team, so the tag authenticates
//! "a team member", not which one: a compromised UAV could speak for its teammates.

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;
use zeroize::Zeroize;

use crate::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use crate::geometry::Vec2;
use crate::invariant;
use crate::map::Ground;
use crate::uav::State;

/// Magic bytes that open every message.
pub const MAGIC: [u8; 2] = *b"FT";
/// Wire-format version this build writes and reads.
pub const VERSION: u8 = 4;
/// Planned positions carried.
pub const PLAN_LEN: usize = 16;
/// Observed fire points carried.
pub const OBS_LEN: usize = 48;
/// Observed fire lines carried.
pub const OBS_LINES: usize = 8;
/// Bytes of the authentication tag: the leftmost half of HMAC-SHA256's output.
pub const TAG_LEN: usize = 16;
/// Bytes of a mission key.
pub const KEY_LEN: usize = 32;
/// Bytes the tag covers: everything before it.
const SEALED_LEN: usize = 12 + 16 + 1 + PLAN_LEN * 8 + 4 + OBS_LEN * 8 + OBS_LINES;
/// Size of a message on the wire, bytes.
pub const WIRE_LEN: usize = SEALED_LEN + TAG_LEN + 4;

/// Magic bytes that open every fence message: not [`MAGIC`], so that neither kind can be read
/// as the other.
pub const FENCE_MAGIC: [u8; 2] = *b"FG";
/// Fence wire-format version this build writes and reads.
pub const FENCE_VERSION: u8 = 1;
/// Geofences one fence message carries (and a tracker holds).
pub const MAX_GEOFENCES: usize = 4;
/// Bytes of one fence slot: vertex count and every vertex slot.
const FENCE_SLOT_LEN: usize = 1 + MAX_OBSTACLE_VERTICES * 8;
/// Bytes the fence message's tag covers.
const FENCE_SEALED_LEN: usize = 8 + MAX_GEOFENCES * FENCE_SLOT_LEN;
/// Size of a fence message on the wire, bytes.
pub const FENCE_WIRE_LEN: usize = FENCE_SEALED_LEN + TAG_LEN + 4;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The per-mission key every message is sealed and checked under.
///
/// It keeps only HMAC-SHA256's state after the key's inner and outer blocks (so each message
/// costs two compressions fewer), never the key's bytes, and prints as `Key(..)`: a key
/// cannot reach a log through `Debug`. [`Key::id`] names it without revealing it. Those
/// states are as good as the key to a forger, so they are wiped when the `Key` is dropped
/// (`hmac` and `sha2` built with `zeroize`), and so are the padded bytes [`Key::new`] made.
///
/// # Memory
/// `size_of::<Key>()`: two SHA-256 states and a block buffer, about 200 bytes.
#[derive(Clone)]
pub struct Key {
    keyed: Hmac<Sha256>,
}

impl Key {
    /// The key made of these 32 bytes (HMAC pads them to SHA-256's 64-byte block with
    /// zeros, as RFC 2104 does for any shorter key).
    pub fn new(bytes: &[u8; KEY_LEN]) -> Self {
        let mut block = hmac::digest::Key::<Hmac<Sha256>>::default();
        for (dst, src) in block.iter_mut().zip(bytes) {
            *dst = *src;
        }
        let key = Self { keyed: Hmac::<Sha256>::new(&block) };
        block.as_mut_slice().zeroize();
        key
    }

    /// An identifier of the key that does not reveal it (the first 8 bytes of its HMAC of
    /// `b"firetrack key id"`, little-endian): what a recording stores to say which key it
    /// needs.
    pub fn id(&self) -> u64 {
        let full = self.mac(b"firetrack key id");
        let mut word = [0u8; 8];
        for (dst, src) in word.iter_mut().zip(full.iter()) {
            *dst = *src;
        }
        u64::from_le_bytes(word)
    }

    fn mac(&self, data: &[u8]) -> [u8; 32] {
        let mut mac = self.keyed.clone();
        mac.update(data);
        mac.finalize().into_bytes().into()
    }

    fn tag(&self, sealed: &[u8]) -> [u8; TAG_LEN] {
        let mut tag = [0u8; TAG_LEN];
        for (dst, src) in tag.iter_mut().zip(self.mac(sealed).iter()) {
            *dst = *src;
        }
        tag
    }

    /// Constant-time check of a truncated tag.
    fn verify(&self, sealed: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.keyed.clone();
        mac.update(sealed);
        mac.verify_truncated_left(tag).is_ok()
    }
}

impl core::fmt::Debug for Key {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("Key(..)")
    }
}

/// One broadcast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Message {
    /// Sender's id (its index in the team).
    pub sender: u8,
    /// Sequence number, one more than the sender's previous message.
    pub sequence: u32,
    /// Send time, ms since ignition.
    pub time_ms: u32,
    /// Sender's state.
    pub state: State,
    /// Planned positions, stages 1..=plan_len.
    pub plan: [Vec2; PLAN_LEN],
    /// Valid planned positions.
    pub plan_len: u8,
    /// Observed fire points, lines one after another.
    pub observed: [Vec2; OBS_LEN],
    /// Valid observed points.
    pub observed_len: u8,
    /// Exclusive end of each line in `observed`.
    pub line_ends: [u8; OBS_LINES],
    /// Valid lines.
    pub lines_len: u8,
    /// Bit `k` set: line `k` is a whole ring seen at once.
    pub closed_mask: u8,
    /// The sender's camera delivered this tick's frame: the lines are all the fire it saw, and
    /// with none its footprint held no fire line. False in a camera dropout, which tells nothing.
    pub camera_frame: bool,
    /// In a frame without lines: the footprint's ground (see [`crate::tracker::CameraFrame`]).
    pub ground: Ground,
}

impl Message {
    /// A message with no plan and no observations.
    pub fn new(sender: u8, sequence: u32, time_ms: u32, state: State) -> Self {
        Self {
            sender,
            sequence,
            time_ms,
            state,
            plan: [Vec2::ZERO; PLAN_LEN],
            plan_len: 0,
            observed: [Vec2::ZERO; OBS_LEN],
            observed_len: 0,
            line_ends: [0; OBS_LINES],
            lines_len: 0,
            closed_mask: 0,
            camera_frame: false,
            ground: Ground::Unburned,
        }
    }

    /// The valid planned positions: none when `plan_len` exceeds [`PLAN_LEN`] (a message
    /// [`Message::decode`] refuses, [`DecodeError::Count`]).
    pub fn plan(&self) -> &[Vec2] {
        self.plan.get(..usize::from(self.plan_len)).unwrap_or(&[])
    }

    /// The observed lines: `(points, closed)`. Counts beyond their capacity, or line ends out
    /// of order, read as no line or an empty one: a message [`Message::decode`] refuses
    /// ([`DecodeError::Count`], [`DecodeError::Lines`]).
    pub fn lines(&self) -> impl Iterator<Item = (&[Vec2], bool)> + '_ {
        let ends = self.line_ends.get(..usize::from(self.lines_len)).unwrap_or(&[]);
        ends.iter().enumerate().map(move |(k, &end)| {
            let start = if k == 0 { 0 } else { ends.get(k - 1).copied().unwrap_or(0) };
            let pts = self.observed.get(usize::from(start)..usize::from(end)).unwrap_or(&[]);
            (pts, self.closed_mask & (1 << k) != 0)
        })
    }

    /// Appends an observed line, evenly thinned to fit what is left of the batch, and marks
    /// the message as carrying a camera frame. Returns `false` (and appends nothing) when no
    /// line slot or point room is left.
    pub fn push_line(&mut self, points: &[Vec2], closed: bool) -> bool {
        self.push_line_at_most(points, closed, OBS_LEN)
    }

    /// Appends a frame's observed lines, sharing the batch among them: each keeps its two
    /// ends and the rest of the room goes to the lines in proportion to their point counts,
    /// so that a long line does not crowd out the ones after it (a receiver folds the lines
    /// as the whole frame, and would take a crowded-out line's fire for gone). Returns how
    /// many lines were appended: all of them, up to [`OBS_LINES`].
    pub fn push_lines<'a>(&mut self, lines: impl Iterator<Item = (&'a [Vec2], bool)> + Clone) -> usize {
        let room = OBS_LEN.saturating_sub(usize::from(self.observed_len));
        let slots = OBS_LINES.saturating_sub(usize::from(self.lines_len));
        let lines = lines.filter(|(points, _)| !points.is_empty()).take(slots);
        let ends = |n: usize| n.min(2);
        let (total, reserved) = lines.clone().fold((0usize, 0usize), |(t, r), (p, _)| {
            (t.saturating_add(p.len()), r.saturating_add(ends(p.len())))
        });
        let mut pushed = 0;
        for (points, closed) in lines {
            let n = points.len();
            // Σ budgets ≤ reserved + (room − reserved) = room; when every point fits, each
            // budget is at least its line's length.
            let share = (n - ends(n)).saturating_mul(room.saturating_sub(reserved));
            let budget = ends(n) + share / total.saturating_sub(reserved).max(1);
            if !self.push_line_at_most(points, closed, budget) {
                break;
            }
            pushed += 1;
        }
        pushed
    }

    fn push_line_at_most(&mut self, points: &[Vec2], closed: bool, at_most: usize) -> bool {
        let used = usize::from(self.observed_len);
        let room = OBS_LEN.saturating_sub(used).min(at_most);
        if points.is_empty() || room < 2.min(points.len()) || usize::from(self.lines_len) >= OBS_LINES {
            return false;
        }
        let take = points.len().min(room);
        for k in 0..take {
            // Evenly spread picks that always keep both ends.
            let i = if take == 1 { 0 } else { k * (points.len() - 1) / (take - 1) };
            if let (Some(dst), Some(src)) = (self.observed.get_mut(used + k), points.get(i)) {
                *dst = *src;
            }
        }
        self.observed_len = (used + take) as u8;
        if let Some(end) = self.line_ends.get_mut(usize::from(self.lines_len)) {
            *end = self.observed_len;
        }
        if closed {
            self.closed_mask |= 1 << self.lines_len;
        }
        self.lines_len += 1;
        self.camera_frame = true;
        true
    }

    /// The message on the wire, sealed under `key`.
    pub fn encode(&self, key: &Key) -> [u8; WIRE_LEN] {
        let mut w = Writer { buf: [0; WIRE_LEN], at: 0 };
        w.bytes(&MAGIC);
        w.bytes(&[VERSION, self.sender]);
        w.bytes(&self.sequence.to_le_bytes());
        w.bytes(&self.time_ms.to_le_bytes());
        for v in [self.state.position.x, self.state.position.y, self.state.speed_m_s, self.state.heading_rad]
        {
            w.f32(v);
        }
        w.bytes(&[self.plan_len]);
        for p in &self.plan {
            w.f32(p.x);
            w.f32(p.y);
        }
        let burned = u8::from(self.ground == Ground::Burned) << 1;
        w.bytes(&[self.observed_len, self.lines_len, self.closed_mask, u8::from(self.camera_frame) | burned]);
        for p in &self.observed {
            w.f32(p.x);
            w.f32(p.y);
        }
        w.bytes(&self.line_ends);
        let tag = key.tag(invariant::slice(w.buf.get(..SEALED_LEN), "SEALED_LEN < WIRE_LEN"));
        w.bytes(&tag);
        let crc = CRC.checksum(invariant::slice(w.buf.get(..WIRE_LEN - 4), "a constant inside WIRE_LEN"));
        w.bytes(&crc.to_le_bytes());
        w.buf
    }

    /// Reads and checks a message sealed under `key`.
    ///
    /// # Errors
    /// [`DecodeError`] for a wrong length, magic or version, a bad checksum, a tag that does
    /// not hold under `key`, a count beyond its capacity, line ends out of order, a
    /// non-finite number, or a flag bit this version does not define. The checksum is checked before the tag, the fields only after both.
    pub fn decode(bytes: &[u8], key: &Key) -> Result<Self, DecodeError> {
        if bytes.len() != WIRE_LEN {
            return Err(DecodeError::Length);
        }
        let (body, tail) = bytes.split_at(WIRE_LEN - 4);
        let (sealed, tag) = body.split_at(SEALED_LEN);
        let mut r = Reader { buf: bytes, at: 0 };
        if r.array::<2>() != MAGIC {
            return Err(DecodeError::Magic);
        }
        if r.u8() != VERSION {
            return Err(DecodeError::Version);
        }
        let expected = u32::from_le_bytes([
            tail.first().copied().unwrap_or(0),
            tail.get(1).copied().unwrap_or(0),
            tail.get(2).copied().unwrap_or(0),
            tail.get(3).copied().unwrap_or(0),
        ]);
        if CRC.checksum(body) != expected {
            return Err(DecodeError::Checksum);
        }
        if !key.verify(sealed, tag) {
            return Err(DecodeError::Mac);
        }
        let sender = r.u8();
        let sequence = u32::from_le_bytes(r.array());
        let time_ms = u32::from_le_bytes(r.array());
        let state = State { position: Vec2::new(r.f32(), r.f32()), speed_m_s: r.f32(), heading_rad: r.f32() };
        let mut m = Message::new(sender, sequence, time_ms, state);
        m.plan_len = r.u8();
        for p in &mut m.plan {
            *p = Vec2::new(r.f32(), r.f32());
        }
        m.observed_len = r.u8();
        m.lines_len = r.u8();
        m.closed_mask = r.u8();
        let flags = r.u8();
        if flags & !3 != 0 {
            return Err(DecodeError::Flags);
        }
        m.camera_frame = flags & 1 != 0;
        m.ground = if flags & 2 != 0 { Ground::Burned } else { Ground::Unburned };
        // The ground is a frame's without lines; anywhere else the bit contradicts the message.
        if m.ground == Ground::Burned && (!m.camera_frame || m.lines_len > 0) {
            return Err(DecodeError::Flags);
        }
        for p in &mut m.observed {
            *p = Vec2::new(r.f32(), r.f32());
        }
        m.line_ends = r.array();
        m.check()?;
        Ok(m)
    }

    fn check(&self) -> Result<(), DecodeError> {
        if usize::from(self.plan_len) > PLAN_LEN
            || usize::from(self.observed_len) > OBS_LEN
            || usize::from(self.lines_len) > OBS_LINES
        {
            return Err(DecodeError::Count);
        }
        let s = &self.state;
        let finite = s.position.is_finite() && s.speed_m_s.is_finite() && s.heading_rad.is_finite();
        if !finite || !self.plan().iter().all(|p| p.is_finite()) {
            return Err(DecodeError::NonFinite);
        }
        // The counts were checked against their capacities above.
        let ends =
            invariant::slice(self.line_ends.get(..usize::from(self.lines_len)), "lines_len <= OBS_LINES");
        let ordered = ends.windows(2).all(|w| matches!(w, [a, b] if a < b));
        if !ordered
            || ends.last().is_some_and(|e| *e != self.observed_len)
            || (ends.is_empty() && self.observed_len > 0)
            || (!self.camera_frame && self.lines_len > 0)
        {
            return Err(DecodeError::Lines);
        }
        let observed =
            invariant::slice(self.observed.get(..usize::from(self.observed_len)), "observed_len <= OBS_LEN");
        if !observed.iter().all(|p| p.is_finite()) {
            return Err(DecodeError::NonFinite);
        }
        Ok(())
    }
}

/// A ground station's set of geofences: no-fly polygons that replace the receiver's whole set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FenceMessage {
    /// Sequence number: a receiver accepts only one above the last it accepted.
    pub sequence: u32,
    /// The fences, `fences_len` of them first.
    pub fences: [Obstacle; MAX_GEOFENCES],
    /// Valid fences.
    pub fences_len: u8,
}

impl FenceMessage {
    const EMPTY: Obstacle = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: 0 };

    /// A message with no fences (which, accepted, clears the receiver's).
    pub fn new(sequence: u32) -> Self {
        Self { sequence, fences: [Self::EMPTY; MAX_GEOFENCES], fences_len: 0 }
    }

    /// The valid fences: none when `fences_len` exceeds [`MAX_GEOFENCES`] (a message
    /// [`FenceMessage::decode`] refuses, [`DecodeError::Count`]).
    pub fn fences(&self) -> &[Obstacle] {
        self.fences.get(..usize::from(self.fences_len)).unwrap_or(&[])
    }

    /// Appends a fence; a full message hands it back.
    ///
    /// # Errors
    /// The fence, when the message already carries [`MAX_GEOFENCES`].
    pub fn push(&mut self, fence: Obstacle) -> Result<(), Obstacle> {
        match self.fences.get_mut(usize::from(self.fences_len)) {
            Some(slot) => {
                *slot = fence;
                self.fences_len += 1;
                Ok(())
            }
            None => Err(fence),
        }
    }

    /// The message on the wire, sealed under `key`.
    pub fn encode(&self, key: &Key) -> [u8; FENCE_WIRE_LEN] {
        let mut w = Writer { buf: [0; FENCE_WIRE_LEN], at: 0 };
        w.bytes(&FENCE_MAGIC);
        w.bytes(&[FENCE_VERSION, self.fences_len]);
        w.bytes(&self.sequence.to_le_bytes());
        for fence in &self.fences {
            w.bytes(&[fence.len]);
            for v in &fence.vertices {
                w.f32(v.x);
                w.f32(v.y);
            }
        }
        let tag =
            key.tag(invariant::slice(w.buf.get(..FENCE_SEALED_LEN), "FENCE_SEALED_LEN < FENCE_WIRE_LEN"));
        w.bytes(&tag);
        let crc = CRC
            .checksum(invariant::slice(w.buf.get(..FENCE_WIRE_LEN - 4), "a constant inside FENCE_WIRE_LEN"));
        w.bytes(&crc.to_le_bytes());
        w.buf
    }

    /// Reads and checks a fence message sealed under `key`.
    ///
    /// # Errors
    /// [`DecodeError`] for a wrong length, magic or version, a bad checksum, a tag that does
    /// not hold under `key` (checked in that order), then a fence count beyond
    /// [`MAX_GEOFENCES`] or a fence of fewer than 3 or more than [`MAX_OBSTACLE_VERTICES`]
    /// vertices ([`DecodeError::Count`]), or a vertex that is not finite.
    pub fn decode(bytes: &[u8], key: &Key) -> Result<Self, DecodeError> {
        if bytes.len() != FENCE_WIRE_LEN {
            return Err(DecodeError::Length);
        }
        let (body, tail) = bytes.split_at(FENCE_WIRE_LEN - 4);
        let (sealed, tag) = body.split_at(FENCE_SEALED_LEN);
        let mut r = Reader { buf: bytes, at: 0 };
        if r.array::<2>() != FENCE_MAGIC {
            return Err(DecodeError::Magic);
        }
        if r.u8() != FENCE_VERSION {
            return Err(DecodeError::Version);
        }
        if CRC.checksum(body) != u32::from_le_bytes(tail.try_into().unwrap_or_default()) {
            return Err(DecodeError::Checksum);
        }
        if !key.verify(sealed, tag) {
            return Err(DecodeError::Mac);
        }
        let fences_len = r.u8();
        let mut m = Self::new(u32::from_le_bytes(r.array()));
        m.fences_len = fences_len;
        for fence in &mut m.fences {
            fence.len = r.u8();
            for v in &mut fence.vertices {
                *v = Vec2::new(r.f32(), r.f32());
            }
        }
        if usize::from(m.fences_len) > MAX_GEOFENCES {
            return Err(DecodeError::Count);
        }
        for fence in m.fences() {
            if !(3..=MAX_OBSTACLE_VERTICES).contains(&usize::from(fence.len)) {
                return Err(DecodeError::Count);
            }
            if !fence.vertices().iter().all(|v| v.is_finite()) {
                return Err(DecodeError::NonFinite);
            }
        }
        Ok(m)
    }
}

/// Why a received message was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// Not [`WIRE_LEN`] bytes.
    Length,
    /// Does not start with [`MAGIC`].
    Magic,
    /// A version this build does not read.
    Version,
    /// The CRC does not match: corrupted in transit.
    Checksum,
    /// Intact, but the tag does not hold under the receiver's key: forged, or sealed under
    /// another mission's key.
    Mac,
    /// A count exceeds its capacity (or, in a fence message, a fence has fewer than 3 or more
    /// than [`MAX_OBSTACLE_VERTICES`] vertices).
    Count,
    /// Line ends are out of order or disagree with the point count, or lines come without a
    /// camera frame.
    Lines,
    /// A NaN or infinite number.
    NonFinite,
    /// A flag bit this version does not define is set, or burned ground outside a camera
    /// frame without lines.
    Flags,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Length => "datalink message has the wrong length",
            Self::Magic => "datalink message has the wrong magic bytes",
            Self::Version => "datalink message has an unknown version",
            Self::Checksum => "datalink message fails its checksum",
            Self::Mac => "datalink message fails its authentication (forged, or another mission's key)",
            Self::Count => {
                "datalink message has a count beyond its capacity (or a fence of too few vertices)"
            }
            Self::Lines => "datalink message has inconsistent observed lines",
            Self::NonFinite => "datalink message carries a non-finite number",
            Self::Flags => {
                "datalink message sets an undefined flag bit, or burned ground outside a frame without lines"
            }
        })
    }
}

impl core::error::Error for DecodeError {}

struct Writer<const N: usize> {
    buf: [u8; N],
    at: usize,
}

impl<const N: usize> Writer<N> {
    fn bytes(&mut self, b: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.at..self.at + b.len()) {
            dst.copy_from_slice(b);
        }
        self.at += b.len();
    }

    fn f32(&mut self, v: f32) {
        self.bytes(&v.to_le_bytes());
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn array<const K: usize>(&mut self) -> [u8; K] {
        let mut out = [0u8; K];
        if let Some(src) = self.buf.get(self.at..self.at + K) {
            out.copy_from_slice(src);
        }
        self.at += K;
        out
    }

    fn u8(&mut self) -> u8 {
        self.array::<1>()[0]
    }

    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.array())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KEY: [u8; KEY_LEN] = [7; KEY_LEN];

    fn key() -> Key {
        Key::new(&KEY)
    }

    fn sample() -> Message {
        let state = State { position: Vec2::new(4000.0, 5000.0), speed_m_s: 18.0, heading_rad: 0.314 };
        let mut m = Message::new(2, 41, 300_000, state);
        for (j, p) in m.plan.iter_mut().take(10).enumerate() {
            *p = Vec2::new(4000.0 + 18.0 * j as f32, 5000.0);
        }
        m.plan_len = 10;
        let line: Vec<Vec2> = (0..30).map(|i| Vec2::new(3900.0 + 10.0 * i as f32, 4950.0)).collect();
        assert!(m.push_line(&line, false));
        let ring: Vec<Vec2> = (0..8).map(|i| Vec2::new(4100.0 + i as f32, 5100.0 - i as f32)).collect();
        assert!(m.push_line(&ring, true));
        m.camera_frame = true;
        m
    }

    /// The CRC over everything before it, recomputed: what a forger who knows the format
    /// (but not the key) can always do.
    fn reseal_crc(mut b: [u8; WIRE_LEN]) -> [u8; WIRE_LEN] {
        let crc = CRC.checksum(&b[..WIRE_LEN - 4]);
        b[WIRE_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// Tag and CRC recomputed under the right key: a key holder's malformed message.
    fn reseal(mut b: [u8; WIRE_LEN]) -> [u8; WIRE_LEN] {
        let tag = key().tag(&b[..SEALED_LEN]);
        b[SEALED_LEN..SEALED_LEN + TAG_LEN].copy_from_slice(&tag);
        reseal_crc(b)
    }

    #[test]
    fn round_trip_is_exact() {
        let m = sample();
        let wire = m.encode(&key());
        assert_eq!(wire.len(), WIRE_LEN);
        assert_eq!(WIRE_LEN, 573);
        assert_eq!(&wire[..3], b"FT\x04");
        let back = Message::decode(&wire, &key()).unwrap();
        assert_eq!(back, m);
        let lines: Vec<(usize, bool)> = back.lines().map(|(p, c)| (p.len(), c)).collect();
        assert_eq!(lines, vec![(30, false), (8, true)]);
    }

    #[test]
    fn crc_is_the_standard_crc32() {
        // The check value of CRC-32/ISO-HDLC (zlib's crc32) for "123456789".
        assert_eq!(CRC.checksum(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn the_tag_is_rfc_4231_hmac_sha256_truncated() {
        // RFC 4231 test case 2: key "Jefe" (HMAC zero-pads it, as it does our 32 bytes).
        let mut jefe = [0u8; KEY_LEN];
        jefe[..4].copy_from_slice(b"Jefe");
        let tag = Key::new(&jefe).tag(b"what do ya want for nothing?");
        let expected =
            [0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24, 0x26, 0x08, 0x95, 0x75, 0xc7];
        assert_eq!(tag, expected);
        // RFC 4231 test case 1: key 0x0b × 20, "Hi There".
        let mut k = [0u8; KEY_LEN];
        k[..20].fill(0x0b);
        let tag = Key::new(&k).tag(b"Hi There");
        let expected =
            [0xb0, 0x34, 0x4c, 0x61, 0xd8, 0xdb, 0x38, 0x53, 0x5c, 0xa8, 0xaf, 0xce, 0xaf, 0x0b, 0xf1, 0x2b];
        assert_eq!(tag, expected);
    }

    #[test]
    fn the_key_never_prints_and_its_id_differs_per_key() {
        assert_eq!(format!("{:?}", key()), "Key(..)");
        assert_eq!(key().id(), key().id());
        assert_ne!(key().id(), Key::new(&[8; KEY_LEN]).id());
        assert!(!format!("{:x}", key().id()).contains("0707070707"));
    }

    #[test]
    fn every_single_bit_flip_fails_the_checksum() {
        let wire = sample().encode(&key());
        for byte in 0..WIRE_LEN {
            for bit in 0..8 {
                let mut bad = wire;
                bad[byte] ^= 1 << bit;
                let e = Message::decode(&bad, &key()).unwrap_err();
                // Magic and version are read first; every other flip is the CRC's.
                let expected = match byte {
                    0 | 1 => DecodeError::Magic,
                    2 => DecodeError::Version,
                    _ => DecodeError::Checksum,
                };
                assert_eq!(e, expected, "flip of byte {byte} bit {bit}");
            }
        }
    }

    #[test]
    fn a_frames_lines_share_the_batch_and_keep_their_ends() {
        let line = |n: usize, y: f32| -> Vec<Vec2> { (0..n).map(|k| Vec2::new(k as f32, y)).collect() };
        let (long, short) = (line(100, 0.0), line(10, 5.0));
        let mut m = Message::new(1, 1, 0, sample().state);
        // One line at a time, the long one takes the whole batch and the short one is lost.
        assert!(m.push_line(&long, false));
        assert!(!m.push_line(&short, false));
        // As a frame, both fit: 42 and 5 of the 48 points, each with its two ends.
        let mut m = Message::new(1, 1, 0, sample().state);
        assert_eq!(m.push_lines([(&long[..], false), (&short[..], true)].into_iter()), 2);
        let got: Vec<(&[Vec2], bool)> = m.lines().collect();
        assert_eq!(got.iter().map(|(p, _)| p.len()).collect::<Vec<_>>(), [42, 5]);
        for ((points, closed), (input, was_closed)) in got.iter().zip([(&long, false), (&short, true)]) {
            assert_eq!(
                (points[0], points[points.len() - 1], *closed),
                (input[0], input[input.len() - 1], was_closed)
            );
        }
        // Lines that fit as they are keep every point; beyond the eight slots, none is taken.
        let mut m = Message::new(1, 1, 0, sample().state);
        let small = line(3, 1.0);
        assert_eq!(m.push_lines(core::iter::repeat_n((&small[..], false), 10)), OBS_LINES);
        assert_eq!(usize::from(m.observed_len), 3 * OBS_LINES);
    }

    #[test]
    fn a_forgery_with_a_valid_checksum_fails_the_tag() {
        let m = sample();
        // Sealed under another key.
        let other = m.encode(&Key::new(&[8; KEY_LEN]));
        assert_eq!(Message::decode(&other, &key()), Err(DecodeError::Mac));
        // A genuine message with its content changed and the CRC made to match.
        let mut moved = m.encode(&key());
        moved[12..16].copy_from_slice(&100.0f32.to_le_bytes());
        assert_eq!(Message::decode(&reseal_crc(moved), &key()), Err(DecodeError::Mac));
        // A tag changed in any single bit, the CRC made to match.
        let wire = m.encode(&key());
        for bit in 0..TAG_LEN * 8 {
            let mut bad = wire;
            bad[SEALED_LEN + bit / 8] ^= 1 << (bit % 8);
            assert_eq!(Message::decode(&reseal_crc(bad), &key()), Err(DecodeError::Mac), "tag bit {bit}");
        }
        // An all-zero tag.
        let mut zero = wire;
        zero[SEALED_LEN..SEALED_LEN + TAG_LEN].fill(0);
        assert_eq!(Message::decode(&reseal_crc(zero), &key()), Err(DecodeError::Mac));
    }

    #[test]
    fn malformed_messages_are_typed_errors() {
        let wire = sample().encode(&key());
        assert_eq!(Message::decode(&wire[..WIRE_LEN - 1], &key()), Err(DecodeError::Length));
        let mut v = wire;
        v[2] = 1;
        assert_eq!(Message::decode(&reseal(v), &key()), Err(DecodeError::Version), "version 1 is gone");
        v[2] = 2;
        assert_eq!(Message::decode(&reseal(v), &key()), Err(DecodeError::Version), "version 2 had no flags");
        let mut c = wire;
        c[28] = PLAN_LEN as u8 + 1;
        assert_eq!(Message::decode(&reseal(c), &key()), Err(DecodeError::Count));
        let mut n = wire;
        n[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(Message::decode(&reseal(n), &key()), Err(DecodeError::NonFinite));
        let mut l = wire;
        let lines_at = 12 + 16 + 1 + PLAN_LEN * 8 + 1;
        l[lines_at] = 1; // one line, but the points run to 38
        assert_eq!(Message::decode(&reseal(l), &key()), Err(DecodeError::Lines));
        let mut f = wire;
        assert_eq!(f[lines_at + 2], 1, "the camera-frame flag");
        f[lines_at + 2] = 0b101;
        assert_eq!(Message::decode(&reseal(f), &key()), Err(DecodeError::Flags));
        // Burned ground is a frame's without lines: with lines it contradicts them.
        f[lines_at + 2] = 0b11;
        assert_eq!(Message::decode(&reseal(f), &key()), Err(DecodeError::Flags));
    }

    #[test]
    fn a_frame_without_lines_carries_its_ground() {
        let state = State { position: Vec2::new(10.0, 20.0), speed_m_s: 18.0, heading_rad: 0.5 };
        let mut m = Message::new(1, 7, 9000, state);
        m.camera_frame = true;
        m.ground = Ground::Burned;
        let d = Message::decode(&m.encode(&key()), &key()).unwrap();
        assert_eq!((d.camera_frame, d.lines_len, d.ground), (true, 0, Ground::Burned));
        // In a dropout there is no ground to tell.
        m.camera_frame = false;
        assert_eq!(Message::decode(&m.encode(&key()), &key()), Err(DecodeError::Flags));
    }

    #[test]
    fn lines_without_a_camera_frame_are_refused() {
        let mut m = sample();
        m.camera_frame = false;
        assert_eq!(Message::decode(&m.encode(&key()), &key()), Err(DecodeError::Lines));
        m.lines_len = 0;
        m.observed_len = 0;
        assert_eq!(
            Message::decode(&m.encode(&key()), &key()).map(|d| d.camera_frame),
            Ok(false),
            "a dropout"
        );
    }

    #[test]
    fn a_long_line_is_thinned_keeping_its_ends_and_a_full_batch_refuses() {
        let state = State { position: Vec2::ZERO, speed_m_s: 18.0, heading_rad: 0.0 };
        let mut m = Message::new(0, 0, 0, state);
        let long: Vec<Vec2> = (0..200).map(|i| Vec2::new(i as f32, 0.0)).collect();
        assert!(m.push_line(&long, false));
        assert_eq!(usize::from(m.observed_len), OBS_LEN);
        assert_eq!(m.observed[0], long[0]);
        assert_eq!(m.observed[OBS_LEN - 1], long[199]);
        assert!(!m.push_line(&long, false), "no room left");
    }
    fn fence(centre: Vec2, n: usize, radius_m: f32) -> Obstacle {
        let mut ob = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: n as u8 };
        for (k, v) in ob.vertices.iter_mut().take(n).enumerate() {
            let a = k as f32 * core::f32::consts::TAU / n as f32;
            *v = centre + Vec2::new(libm::cosf(a), libm::sinf(a)) * radius_m;
        }
        ob
    }

    fn fences() -> FenceMessage {
        let mut m = FenceMessage::new(9);
        m.push(fence(Vec2::new(3000.0, 4000.0), 4, 300.0)).unwrap();
        m.push(fence(Vec2::new(5000.0, 2000.0), MAX_OBSTACLE_VERTICES, 150.0)).unwrap();
        m
    }

    /// Tag and CRC of a fence message recomputed under the right key.
    fn reseal_fences(mut b: [u8; FENCE_WIRE_LEN]) -> [u8; FENCE_WIRE_LEN] {
        let tag = key().tag(&b[..FENCE_SEALED_LEN]);
        b[FENCE_SEALED_LEN..FENCE_SEALED_LEN + TAG_LEN].copy_from_slice(&tag);
        let crc = CRC.checksum(&b[..FENCE_WIRE_LEN - 4]);
        b[FENCE_WIRE_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
        b
    }

    #[test]
    fn a_fence_message_round_trips_exactly_and_a_full_one_hands_the_fence_back() {
        let m = fences();
        let wire = m.encode(&key());
        assert_eq!(FENCE_WIRE_LEN, 288);
        assert_eq!(&wire[..4], b"FG\x01\x02");
        assert_eq!(&wire[4..8], &9u32.to_le_bytes());
        let back = FenceMessage::decode(&wire, &key()).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.fences().iter().map(|f| f.len).collect::<Vec<_>>(), [4, 8]);
        let mut full = fences();
        full.push(m.fences[0]).unwrap();
        full.push(m.fences[1]).unwrap();
        assert_eq!(full.push(m.fences[0]), Err(m.fences[0]));
        assert_eq!(full.fences().len(), MAX_GEOFENCES);
        // No fences: a message that clears them.
        let none = FenceMessage::new(10);
        assert_eq!(FenceMessage::decode(&none.encode(&key()), &key()).unwrap().fences(), &[]);
    }

    #[test]
    fn neither_message_kind_reads_as_the_other() {
        let broadcast = sample().encode(&key());
        let fence = fences().encode(&key());
        assert_eq!(FenceMessage::decode(&broadcast, &key()), Err(DecodeError::Length));
        assert_eq!(Message::decode(&fence, &key()), Err(DecodeError::Length));
        // A fence message given the broadcast's magic and version, sealed by a key holder.
        let mut relabelled = fence;
        relabelled[..3].copy_from_slice(b"FT\x04");
        assert_eq!(FenceMessage::decode(&reseal_fences(relabelled), &key()), Err(DecodeError::Magic));
        assert_ne!(FENCE_MAGIC, MAGIC);
    }

    #[test]
    fn every_single_bit_flip_of_a_fence_message_fails_and_a_forgery_fails_the_tag() {
        let wire = fences().encode(&key());
        for byte in 0..FENCE_WIRE_LEN {
            for bit in 0..8 {
                let mut bad = wire;
                bad[byte] ^= 1 << bit;
                let expected = match byte {
                    0 | 1 => DecodeError::Magic,
                    2 => DecodeError::Version,
                    _ => DecodeError::Checksum,
                };
                assert_eq!(FenceMessage::decode(&bad, &key()), Err(expected), "byte {byte} bit {bit}");
            }
        }
        let other = fences().encode(&Key::new(&[8; KEY_LEN]));
        assert_eq!(FenceMessage::decode(&other, &key()), Err(DecodeError::Mac));
        let mut moved = wire;
        moved[9..13].copy_from_slice(&100.0f32.to_le_bytes());
        let crc = CRC.checksum(&moved[..FENCE_WIRE_LEN - 4]);
        moved[FENCE_WIRE_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(FenceMessage::decode(&moved, &key()), Err(DecodeError::Mac));
    }

    #[test]
    fn malformed_fence_messages_from_a_key_holder_are_typed_errors() {
        let wire = fences().encode(&key());
        assert_eq!(FenceMessage::decode(&wire[..FENCE_WIRE_LEN - 1], &key()), Err(DecodeError::Length));
        let mut v = wire;
        v[2] = 2;
        assert_eq!(FenceMessage::decode(&reseal_fences(v), &key()), Err(DecodeError::Version));
        let mut c = wire;
        c[3] = MAX_GEOFENCES as u8 + 1;
        assert_eq!(FenceMessage::decode(&reseal_fences(c), &key()), Err(DecodeError::Count));
        // The first fence's vertex count: 2, and one beyond the slots.
        for n in [0u8, 2, MAX_OBSTACLE_VERTICES as u8 + 1] {
            let mut short = wire;
            short[8] = n;
            assert_eq!(FenceMessage::decode(&reseal_fences(short), &key()), Err(DecodeError::Count), "{n}");
        }
        // An unused fence slot is not read: a count of 1 leaves the second fence out.
        let mut one = wire;
        one[3] = 1;
        assert_eq!(FenceMessage::decode(&reseal_fences(one), &key()).unwrap().fences().len(), 1);
        let mut nan = wire;
        nan[9..13].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(FenceMessage::decode(&reseal_fences(nan), &key()), Err(DecodeError::NonFinite));
    }
}
