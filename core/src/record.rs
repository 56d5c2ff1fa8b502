//! Recordings of a tracker's ticks: every [`TickInput`] it received and every [`TickOutput`]
//! it produced, in a compact little-endian form that `core` reads without allocation, so the
//! firmware can replay a host run and compare its outputs bit for bit.
//!
//! Layout: a 28-byte header — magic `b"FTREC"`, format version (`u8`), team id (`u8`), team
//! size (`u8`; reserved before version 4), the configuration's fingerprint (`u32`, [`fingerprint`]), the predictor
//! seed (`u64`; version 1 held its low 32 bits, too few to replay a simulator run), the
//! mission key's id (`u64`, [`Key::id`]; new in version 3) — then one record per tick: its
//! length (`u32`, the bytes after it), the input, the output.
//!
//! The recorded messages are sealed under the mission key, so a replay needs the key. A
//! recording names it by its id and does not carry it: a recording is a log, and a log that
//! held the key would let whoever reads it forge messages for the mission. The replayer is
//! given the key as the recorder's tracker was (the simulator derives it again from the run,
//! the firmware's replay uses a test key) and checks the id before the first tick.
//!
//! Input: `now_s`, state (`f32` × 5); the camera (`u8`: 1 a frame, 2 a frame over burned
//! ground (new in version 7), 0 a dropout, whose line and obstacle counts are then 0; new in
//! version 6); seen lines (`u16` count; per line a closed flag `u8`,
//! a `u16` point count, `f32` x, y per point); obstacles (`u8` count; per obstacle `u8`
//! length and [`MAX_OBSTACLE_VERTICES`] vertices); messages (`u8` count × [`WIRE_LEN`] bytes);
//! the initial front (`u16` ring count, 0 for none; per ring a `u16` point count and points).
//!
//! Output: control (`f32` × 2), plan (`u8` length, then `MAX_HORIZON` × (a, φ, x, y) `f32`),
//! report (mode `u8`, map points, targets `u32`, flags `u8`, rings merged and merges refused
//! by the tick's advance and lines not broadcast `u8` each (new in version 5), planner cost `f32`, cost and
//! gradient evaluations `u32`, link accepted, corrupt, bad MAC, stale, replayed, unknown
//! sender `u32`), the message ([`WIRE_LEN`] bytes).

use crate::config::{Config, MAX_HORIZON};
use crate::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use crate::geometry::Vec2;
use crate::invariant;
use crate::link::{Key, WIRE_LEN};
use crate::map::{Ground, Line};
use crate::tracker::{CameraFrame, Member, Mode, TickInput, TickOutput};
use crate::uav::State;

/// Magic bytes of a recording.
pub const MAGIC: [u8; 5] = *b"FTREC";
/// Format version written and read.
pub const VERSION: u8 = 7;
/// Header size, bytes.
pub const HEADER_LEN: usize = 28;
/// Size of an encoded [`TickOutput`], bytes.
pub const OUTPUT_LEN: usize = 8 + 1 + MAX_HORIZON * 16 + 1 + 4 + 4 + 1 + 3 + 4 + 4 + 4 + 6 * 4 + WIRE_LEN;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// CRC-32 of the configuration's `Debug` text: names the configuration a recording was made
/// with, identically on every target (float formatting in `core` is exact and portable).
pub fn fingerprint(cfg: &Config) -> u32 {
    struct Digest<'a>(crc::Digest<'a, u32>);
    impl core::fmt::Write for Digest<'_> {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    let mut d = Digest(CRC.digest());
    let written = core::fmt::write(&mut d, format_args!("{cfg:?}"));
    debug_assert!(written.is_ok(), "the digest takes every string, and derived Debug never fails");
    d.0.finalize()
}

/// A recording's header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// The recorded tracker's place in its team (id, team size).
    pub member: Member,
    /// [`fingerprint`] of its configuration.
    pub config: u32,
    /// Its predictor seed.
    pub seed: u64,
    /// [`Key::id`] of its mission key.
    pub key_id: u64,
}

impl Header {
    /// The header's bytes.
    pub fn encode(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        let mut w = Cursor { buf: &mut b, at: 0 };
        w.put(&MAGIC);
        w.put(&[VERSION, self.member.id, self.member.team_size]);
        w.put(&self.config.to_le_bytes());
        w.put(&self.seed.to_le_bytes());
        w.put(&self.key_id.to_le_bytes());
        b
    }

    /// True when `key` is the key this recording's messages are sealed under.
    pub fn sealed_under(&self, key: &Key) -> bool {
        self.key_id == key.id()
    }
}

/// Why a recording could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// Not a recording, or another format version.
    Header,
    /// A record runs past the end, or its fields disagree with its length.
    Truncated,
    /// A count exceeds the reader's buffers.
    Capacity,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Header => "recording: bad magic or unknown version",
            Self::Truncated => "recording: a record is truncated or inconsistent",
            Self::Capacity => "recording: a record holds more than the reader's buffers",
        })
    }
}

impl core::error::Error for Error {}

/// Writes records into a caller's buffer (the host gives a large one; nothing allocates).
pub struct Writer<'a> {
    cur: Cursor<'a>,
}

impl<'a> Writer<'a> {
    /// Starts a recording in `buf` with `header`.
    pub fn new(buf: &'a mut [u8], header: &Header) -> Self {
        let mut cur = Cursor { buf, at: 0 };
        cur.put(&header.encode());
        Self { cur }
    }

    /// Bytes written so far (a short write sets [`Writer::overflowed`]).
    pub fn len(&self) -> usize {
        self.cur.at.min(self.cur.buf.len())
    }

    /// True before any record.
    pub fn is_empty(&self) -> bool {
        self.len() <= HEADER_LEN
    }

    /// True when the buffer was too small: the recording is incomplete.
    pub fn overflowed(&self) -> bool {
        self.cur.at > self.cur.buf.len()
    }

    /// Appends one tick.
    pub fn push(&mut self, input: &TickInput<'_>, output: &TickOutput) {
        let len_at = self.cur.at;
        self.cur.put(&[0; 4]);
        let start = self.cur.at;
        encode_input(&mut self.cur, input);
        self.cur.put(&encode_output(output));
        let len = (self.cur.at - start) as u32;
        if let Some(slot) = self.cur.buf.get_mut(len_at..len_at + 4) {
            slot.copy_from_slice(&len.to_le_bytes());
        }
    }
}

/// The encoded form of an output: what the firmware compares bit for bit.
pub fn encode_output(out: &TickOutput) -> [u8; OUTPUT_LEN] {
    let mut b = [0u8; OUTPUT_LEN];
    let mut w = Cursor { buf: &mut b, at: 0 };
    w.f32(out.control.accel_m_s2);
    w.f32(out.control.bank_rad);
    w.put(&[out.plan.len]);
    for (u, p) in out.plan.controls.iter().zip(&out.plan.positions) {
        for v in [u.accel_m_s2, u.bank_rad, p.x, p.y] {
            w.f32(v);
        }
    }
    let r = &out.report;
    let mode = match r.mode {
        Mode::Track => 0,
        Mode::Nearest => 1,
        Mode::Reflex => 2,
        Mode::Hold => 3,
        Mode::Relocate => 4,
    };
    w.put(&[mode]);
    w.put(&r.map_points.to_le_bytes());
    w.put(&r.targets.to_le_bytes());
    let flags = u8::from(r.reduced) | u8::from(r.map_degraded) << 1 | u8::from(r.advance.is_some()) << 2;
    w.put(&[flags]);
    let merges = r.advance.map_or((0, 0), |a| (a.rings_merged, a.merges_refused));
    let small = |n: u32| u8::try_from(n).unwrap_or(u8::MAX);
    w.put(&[small(merges.0), small(merges.1), r.lines_not_broadcast]);
    let (cost, evals, grads) =
        r.plan.map_or((0.0, 0, 0), |s| (s.cost, s.cost_evaluations, s.gradient_evaluations));
    w.f32(cost);
    w.put(&evals.to_le_bytes());
    w.put(&grads.to_le_bytes());
    let l = &r.link;
    for v in [l.accepted, l.corrupt, l.bad_mac, l.stale, l.replayed, l.unknown_sender] {
        w.put(&v.to_le_bytes());
    }
    w.put(&out.message);
    b
}

fn encode_input(w: &mut Cursor<'_>, input: &TickInput<'_>) {
    w.f32(input.now_s);
    let s = &input.state;
    for v in [s.position.x, s.position.y, s.speed_m_s, s.heading_rad] {
        w.f32(v);
    }
    let frame = input.camera.unwrap_or_default();
    let camera = match input.camera {
        None => 0,
        Some(CameraFrame { ground: Ground::Unburned, .. }) => 1,
        Some(CameraFrame { ground: Ground::Burned, .. }) => 2,
    };
    w.put(&[camera]);
    w.put(&(frame.seen.len() as u16).to_le_bytes());
    for line in frame.seen {
        w.put(&[u8::from(line.closed)]);
        w.points(line.points);
    }
    w.put(&[frame.obstacles.len() as u8]);
    for ob in frame.obstacles {
        w.put(&[ob.len]);
        for v in &ob.vertices {
            w.f32(v.x);
            w.f32(v.y);
        }
    }
    w.put(&[input.messages.len() as u8]);
    for m in input.messages {
        w.put(m);
    }
    // An absent front and an empty one both record as 0 rings (the format's "none"), and
    // replay as absent.
    let rings = input.initial_front.unwrap_or(&[]);
    w.put(&(rings.len() as u16).to_le_bytes());
    for ring in rings {
        w.points(ring);
    }
}

struct Cursor<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Cursor<'_> {
    fn put(&mut self, b: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.at..self.at + b.len()) {
            dst.copy_from_slice(b);
        }
        self.at += b.len();
    }

    fn f32(&mut self, v: f32) {
        self.put(&v.to_le_bytes());
    }

    fn points(&mut self, pts: &[Vec2]) {
        self.put(&(pts.len() as u16).to_le_bytes());
        for p in pts {
            self.f32(p.x);
            self.f32(p.y);
        }
    }
}

/// Why a span of [`Buffers`]' points is in range: each was stored after its points were
/// read into them.
const A_SPAN: &str = "a span is stored only after its points fitted";

/// Why a count of [`Buffers`] is in range: each is stored only once it fits its buffer.
const A_COUNT: &str = "a count is stored only once it fits";

/// Fixed buffers a record is decoded into; sized by the caller.
pub struct Buffers<const POINTS: usize, const LINES: usize, const MSGS: usize, const RINGS: usize> {
    points: [Vec2; POINTS],
    camera: bool,
    ground: Ground,
    line_spans: [(usize, usize, bool); LINES],
    lines: usize,
    obstacles: [Obstacle; 4],
    n_obstacles: usize,
    messages: [[u8; WIRE_LEN]; MSGS],
    n_messages: usize,
    ring_spans: [(usize, usize); RINGS],
    rings: usize,
    state: State,
    now_s: f32,
}

impl<const POINTS: usize, const LINES: usize, const MSGS: usize, const RINGS: usize> Default
    for Buffers<POINTS, LINES, MSGS, RINGS>
{
    fn default() -> Self {
        Self {
            points: [Vec2::ZERO; POINTS],
            camera: false,
            ground: Ground::Unburned,
            line_spans: [(0, 0, false); LINES],
            lines: 0,
            obstacles: [Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: 0 }; 4],
            n_obstacles: 0,
            messages: [[0; WIRE_LEN]; MSGS],
            n_messages: 0,
            ring_spans: [(0, 0); RINGS],
            rings: 0,
            state: State { position: Vec2::ZERO, speed_m_s: 0.0, heading_rad: 0.0 },
            now_s: 0.0,
        }
    }
}

/// Reads a recording from a byte slice, one tick at a time.
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    /// The header.
    pub header: Header,
}

impl<'a> Reader<'a> {
    /// Opens a recording.
    ///
    /// # Errors
    /// [`Error::Header`] when it is not a recording of this version.
    pub fn new(bytes: &'a [u8]) -> Result<Self, Error> {
        let h = bytes.get(..HEADER_LEN).ok_or(Error::Header)?;
        if h.get(..5) != Some(&MAGIC[..]) || h.get(5) != Some(&VERSION) {
            return Err(Error::Header);
        }
        let word = |i: usize| h.get(i..i + 4).and_then(|w| w.try_into().ok()).map_or(0, u32::from_le_bytes);
        let long = |i: usize| h.get(i..i + 8).and_then(|w| w.try_into().ok()).map_or(0, u64::from_le_bytes);
        let header = Header {
            member: Member { id: h.get(6).copied().unwrap_or(0), team_size: h.get(7).copied().unwrap_or(0) },
            config: word(8),
            seed: long(12),
            key_id: long(20),
        };
        Ok(Self { bytes, at: HEADER_LEN, header })
    }

    /// Decodes the next tick into `buf`, returning the recorded output bytes; `None` at the end.
    ///
    /// # Errors
    /// [`Error::Truncated`] or [`Error::Capacity`]; the reader stops there.
    pub fn next_into<const P: usize, const L: usize, const M: usize, const R: usize>(
        &mut self,
        buf: &mut Buffers<P, L, M, R>,
    ) -> Option<Result<&'a [u8], Error>> {
        if self.at >= self.bytes.len() {
            return None;
        }
        let result = self.decode(buf);
        if result.is_err() {
            self.at = self.bytes.len();
        }
        Some(result)
    }

    fn decode<const P: usize, const L: usize, const M: usize, const R: usize>(
        &mut self,
        buf: &mut Buffers<P, L, M, R>,
    ) -> Result<&'a [u8], Error> {
        let mut r = Take { bytes: self.bytes, at: self.at };
        let len = r.u32()? as usize;
        let end = r.at.checked_add(len).filter(|e| *e <= self.bytes.len()).ok_or(Error::Truncated)?;
        buf.now_s = r.f32()?;
        buf.state =
            State { position: Vec2::new(r.f32()?, r.f32()?), speed_m_s: r.f32()?, heading_rad: r.f32()? };
        let mut used = 0usize;
        (buf.camera, buf.ground) = match r.u8()? {
            0 => (false, Ground::Unburned),
            1 => (true, Ground::Unburned),
            2 => (true, Ground::Burned),
            _ => return Err(Error::Truncated),
        };
        // Each count is stored only once it fits its buffer, so that even after a refused
        // record every count and span the buffers hold lies within them.
        let lines = usize::from(r.u16()?);
        if lines > L {
            return Err(Error::Capacity);
        }
        buf.lines = lines;
        for k in 0..buf.lines {
            let closed = r.u8()? != 0;
            let n = r.points_into(&mut buf.points, used)?;
            if let Some(span) = buf.line_spans.get_mut(k) {
                *span = (used, used + n, closed);
            }
            used += n;
        }
        let n_obstacles = usize::from(r.u8()?);
        if n_obstacles > buf.obstacles.len() {
            return Err(Error::Capacity);
        }
        buf.n_obstacles = n_obstacles;
        if !buf.camera && (buf.lines > 0 || buf.n_obstacles > 0) {
            return Err(Error::Truncated);
        }
        for ob in buf.obstacles.iter_mut().take(buf.n_obstacles) {
            ob.len = r.u8()?;
            for v in &mut ob.vertices {
                *v = Vec2::new(r.f32()?, r.f32()?);
            }
        }
        let n_messages = usize::from(r.u8()?);
        if n_messages > M {
            return Err(Error::Capacity);
        }
        buf.n_messages = n_messages;
        for m in buf.messages.iter_mut().take(buf.n_messages) {
            m.copy_from_slice(r.bytes(WIRE_LEN)?);
        }
        let rings = usize::from(r.u16()?);
        if rings > R {
            return Err(Error::Capacity);
        }
        buf.rings = rings;
        for k in 0..buf.rings {
            let n = r.points_into(&mut buf.points, used)?;
            if let Some(span) = buf.ring_spans.get_mut(k) {
                *span = (used, used + n);
            }
            used += n;
        }
        let out = r.bytes(OUTPUT_LEN)?;
        if r.at != end {
            return Err(Error::Truncated);
        }
        self.at = end;
        Ok(out)
    }
}

impl<const P: usize, const L: usize, const M: usize, const R: usize> Buffers<P, L, M, R> {
    /// Runs `f` with the decoded tick's input.
    pub fn with_input<T>(&self, f: impl FnOnce(&TickInput<'_>) -> T) -> T {
        let mut lines = [Line { points: &[], closed: false }; L];
        for (line, &(a, b, closed)) in lines.iter_mut().zip(self.line_spans.iter().take(self.lines)) {
            *line = Line { points: invariant::slice(self.points.get(a..b), A_SPAN), closed };
        }
        let mut rings: [&[Vec2]; R] = [&[]; R];
        for (ring, &(a, b)) in rings.iter_mut().zip(self.ring_spans.iter().take(self.rings)) {
            *ring = invariant::slice(self.points.get(a..b), A_SPAN);
        }
        let input = TickInput {
            now_s: self.now_s,
            state: self.state,
            camera: self.camera.then(|| CameraFrame {
                seen: invariant::slice(lines.get(..self.lines), A_COUNT),
                obstacles: invariant::slice(self.obstacles.get(..self.n_obstacles), A_COUNT),
                ground: self.ground,
            }),
            messages: invariant::slice(self.messages.get(..self.n_messages), A_COUNT),
            initial_front: if self.rings > 0 { rings.get(..self.rings) } else { None },
        };
        f(&input)
    }
}

struct Take<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Take<'a> {
    fn bytes(&mut self, n: usize) -> Result<&'a [u8], Error> {
        let b = self.bytes.get(self.at..self.at + n).ok_or(Error::Truncated)?;
        self.at += n;
        Ok(b)
    }

    fn u8(&mut self) -> Result<u8, Error> {
        Ok(self.bytes(1)?.first().copied().unwrap_or(0))
    }

    fn u16(&mut self) -> Result<u16, Error> {
        let b = self.bytes(2)?.try_into().map_err(|_| Error::Truncated)?;
        Ok(u16::from_le_bytes(b))
    }

    fn u32(&mut self) -> Result<u32, Error> {
        let b = self.bytes(4)?.try_into().map_err(|_| Error::Truncated)?;
        Ok(u32::from_le_bytes(b))
    }

    fn f32(&mut self) -> Result<f32, Error> {
        Ok(f32::from_bits(self.u32()?))
    }

    fn points_into(&mut self, dst: &mut [Vec2], at: usize) -> Result<usize, Error> {
        let n = usize::from(self.u16()?);
        let slots = dst.get_mut(at..at + n).ok_or(Error::Capacity)?;
        for p in slots {
            *p = Vec2::new(self.f32()?, self.f32()?);
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracker::Tracker;

    fn ring(r: f32) -> Vec<Vec2> {
        (0..120)
            .map(|i| {
                let a = i as f32 / 120.0 * core::f32::consts::TAU;
                Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin())
            })
            .collect()
    }

    /// Records a short flight, reads it back, and replays it through a fresh tracker: every
    /// output must come out byte for byte as recorded (what the firmware checks on target).
    #[test]
    fn record_read_back_and_replay_bit_for_bit() {
        let cfg = Config::default();
        let key = Key::new(&[3; crate::link::KEY_LEN]);
        let mut live =
            Box::new(Tracker::<1024, 3>::new(&cfg, &key, Member { id: 0, team_size: 3 }, 11).unwrap());
        let model = crate::uav::Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
        let fp = cfg.camera.footprint().unwrap();
        let mut buf = vec![0u8; 4 << 20];
        let header = Header {
            member: Member { id: 0, team_size: 3 },
            config: fingerprint(&cfg),
            seed: 11,
            key_id: key.id(),
        };
        let mut w = Writer::new(&mut buf, &header);
        let mut state = State { position: Vec2::new(3000.0, 3500.0), speed_m_s: 18.0, heading_rad: 0.0 };
        let mut teammate = crate::link::Message::new(1, 0, 0, state);
        let mut ob = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: 3 };
        ob.vertices[..3].copy_from_slice(&[
            Vec2::new(3500.0, 3400.0),
            Vec2::new(3560.0, 3400.0),
            Vec2::new(3530.0, 3460.0),
        ]);
        for t in 300..420 {
            let truth = ring(400.0 + 0.5 * (t as f32 - 300.0));
            let view = fp.at(&state);
            let seen: Vec<Vec2> = truth.iter().copied().filter(|p| view.contains(*p)).collect();
            let lines = if seen.len() >= 2 { vec![Line { points: &seen, closed: false }] } else { vec![] };
            teammate.sequence += 1;
            teammate.time_ms = t * 1000;
            let msgs = [teammate.encode(&key)];
            let initial = [&truth[..]];
            let obstacles = if (350..360).contains(&t) { vec![ob] } else { vec![] };
            let input = TickInput {
                now_s: t as f32,
                state,
                // Every 37th tick a dropout, recorded as one.
                camera: (t % 37 != 0).then_some(CameraFrame {
                    seen: &lines,
                    obstacles: &obstacles,
                    ground: Ground::Unburned,
                }),
                messages: &msgs,
                initial_front: (t == 300).then_some(&initial[..]),
            };
            let out = live.step(&input).unwrap();
            w.push(&input, &out);
            state = model.step(&state, out.control).unwrap();
        }
        assert!(!w.overflowed());
        let len = w.len();
        let bytes = &buf[..len];

        let mut reader = Reader::new(bytes).unwrap();
        assert_eq!(reader.header, header);
        assert!(reader.header.sealed_under(&key));
        assert!(!reader.header.sealed_under(&Key::new(&[4; crate::link::KEY_LEN])));
        let mut replay =
            Box::new(Tracker::<1024, 3>::new(&cfg, &key, Member { id: 0, team_size: 3 }, 11).unwrap());
        let mut b: Box<Buffers<2048, 16, 4, 4>> = Box::default();
        let mut ticks = 0;
        while let Some(rec) = reader.next_into(&mut b) {
            let recorded = rec.unwrap();
            let out = b.with_input(|input| replay.step(input).unwrap());
            assert_eq!(&encode_output(&out)[..], recorded, "tick {ticks}");
            ticks += 1;
        }
        assert_eq!(ticks, 120);
        // A truncated recording is an error, not a panic.
        let mut short = Reader::new(&bytes[..len - 7]).unwrap();
        let mut last = None;
        while let Some(r) = short.next_into(&mut b) {
            last = Some(r.map(|_| ()));
        }
        assert_eq!(last, Some(Err(Error::Truncated)));
        assert_eq!(Reader::new(b"nope").err(), Some(Error::Header));
    }
}
