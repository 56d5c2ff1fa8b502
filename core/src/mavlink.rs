//! MAVLink 2 frames for the few messages a companion computer sends its autopilot.
//!
//! Hand-written rather than through the `mavlink` crate (rust-mavlink): that crate builds
//! `no_std` only with its `embedded` feature, which it refuses to combine with `std` in one
//! build, so the host could not decode with it in the same workspace build; it generates and
//! compiles a whole dialect (1.6 MB of Rust for `common`) for the four messages here; and its
//! generated code is outside this crate's no-panic guarantee. The host tests decode every frame
//! this module writes with that crate, an implementation independent of this one.
//!
//! A frame (no signing, no incompatibility flags):
//!
//! | bytes | field |
//! | --- | --- |
//! | 0 | `0xFD` (MAVLink 2) |
//! | 1 | payload length, after trailing zero bytes are dropped (at least 1) |
//! | 2, 3 | incompatibility and compatibility flags (0) |
//! | 4 | sequence (per sender, wrapping) |
//! | 5, 6 | system and component id of the sender |
//! | 7–9 | message id, 24-bit little-endian |
//! | … | payload: fields little-endian, largest type first, extensions last |
//! | last 2 | CRC-16/MCRF4XX of bytes 1… of header and payload, then the message's `CRC_EXTRA` |
//!
//! `CRC_EXTRA` seeds the checksum with the message's definition, so a receiver with a different
//! idea of a message's layout rejects it; the tests derive each one from the field list of
//! `common.xml`.

use crate::frame::{NedAcceleration, NedVelocity};
use crate::invariant;

/// First byte of a MAVLink 2 frame.
pub const STX: u8 = 0xFD;
/// Header bytes before the payload.
pub const HEADER_LEN: usize = 10;
/// Longest payload MAVLink 2 carries.
pub const MAX_PAYLOAD_LEN: usize = 255;
/// Longest unsigned frame.
pub const MAX_FRAME_LEN: usize = HEADER_LEN + MAX_PAYLOAD_LEN + 2;

/// `MAV_COMP_ID_AUTOPILOT1`: the flight controller, the target of every setpoint.
pub const COMP_ID_AUTOPILOT: u8 = 1;
/// `MAV_COMP_ID_ONBOARD_COMPUTER`: the companion computer firetrack runs on.
pub const COMP_ID_ONBOARD_COMPUTER: u8 = 191;

const CRC: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_MCRF4XX);

/// A message this module can put in a frame.
pub trait Message {
    /// Message id.
    const ID: u32;
    /// The checksum seed of the message's definition.
    const CRC_EXTRA: u8;
    /// Payload length before truncation (base fields and extensions).
    const LEN: usize;
    /// Writes the payload, fields in wire order, into `out` (at least [`Message::LEN`] bytes).
    fn write(&self, out: &mut [u8]);
}

/// One encoded frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    buf: [u8; MAX_FRAME_LEN],
    len: usize,
}

impl Frame {
    /// The frame's bytes.
    pub fn as_bytes(&self) -> &[u8] {
        invariant::slice(self.buf.get(..self.len), "a frame's length is at most MAX_FRAME_LEN")
    }
}

/// A sender: its system and component id and its sequence counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sender {
    /// System id (one per vehicle: the autopilot and its companion share it).
    pub system_id: u8,
    /// Component id of the sender.
    pub component_id: u8,
    sequence: u8,
}

impl Sender {
    /// A sender whose first frame carries sequence 0.
    pub const fn new(system_id: u8, component_id: u8) -> Self {
        Self { system_id, component_id, sequence: 0 }
    }

    /// The sequence number the next frame will carry.
    pub fn sequence(&self) -> u8 {
        self.sequence
    }

    /// `msg` as a frame from this sender; the sequence advances (wrapping).
    ///
    /// # Panics
    /// Never.
    pub fn frame<M: Message>(&mut self, msg: &M) -> Frame {
        const { assert!(M::LEN >= 1 && M::LEN <= MAX_PAYLOAD_LEN) };
        let mut payload = [0u8; MAX_PAYLOAD_LEN];
        msg.write(&mut payload);
        // MAVLink 2 drops trailing zero bytes of the payload, keeping at least one.
        let full =
            invariant::slice(payload.get(..M::LEN), "M::LEN <= MAX_PAYLOAD_LEN is asserted at compile time");
        let len = full.iter().rposition(|&b| b != 0).map_or(1, |i| i + 1);
        let id = M::ID.to_le_bytes();
        let mut buf = [0u8; MAX_FRAME_LEN];
        let header =
            [STX, len as u8, 0, 0, self.sequence, self.system_id, self.component_id, id[0], id[1], id[2]];
        put(&mut buf, 0, &header);
        // `len` is at most M::LEN, and so at most MAX_PAYLOAD_LEN.
        put(&mut buf, HEADER_LEN, invariant::slice(payload.get(..len), "len <= M::LEN"));
        let mut digest = CRC.digest();
        digest.update(invariant::slice(buf.get(1..HEADER_LEN + len), "len <= MAX_PAYLOAD_LEN"));
        digest.update(&[M::CRC_EXTRA]);
        put(&mut buf, HEADER_LEN + len, &digest.finalize().to_le_bytes());
        self.sequence = self.sequence.wrapping_add(1);
        Frame { buf, len: HEADER_LEN + len + 2 }
    }
}

/// Writes `bytes` at `at`.
fn put(buf: &mut [u8], at: usize, bytes: &[u8]) {
    let dst = buf.get_mut(at..at + bytes.len());
    debug_assert!(dst.is_some(), "a frame's fields lie within MAX_FRAME_LEN");
    if let Some(dst) = dst {
        dst.copy_from_slice(bytes);
    }
}

/// Writes fields one after another.
struct Fields<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    fn new(out: &'a mut [u8]) -> Self {
        Self { out, at: 0 }
    }
    fn bytes(&mut self, b: &[u8]) -> &mut Self {
        put(self.out, self.at, b);
        self.at += b.len();
        self
    }
    fn u8(&mut self, v: u8) -> &mut Self {
        self.bytes(&[v])
    }
    fn u16(&mut self, v: u16) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }
    fn f32(&mut self, v: f32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }
}

/// `HEARTBEAT` (#0): who the sender is; autopilots drop a link without one at 1 Hz.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heartbeat {
    /// `MAV_TYPE` (18: onboard controller).
    pub mav_type: u8,
    /// `MAV_AUTOPILOT` (8: invalid, i.e. not a flight controller).
    pub autopilot: u8,
    /// `MAV_MODE_FLAG` bits.
    pub base_mode: u8,
    /// Autopilot-specific mode.
    pub custom_mode: u32,
    /// `MAV_STATE` (4: active).
    pub system_status: u8,
}

impl Message for Heartbeat {
    const ID: u32 = 0;
    const CRC_EXTRA: u8 = 50;
    const LEN: usize = 9;
    fn write(&self, out: &mut [u8]) {
        // The protocol version field is fixed at 3 by the protocol.
        Fields::new(out)
            .u32(self.custom_mode)
            .u8(self.mav_type)
            .u8(self.autopilot)
            .u8(self.base_mode)
            .u8(self.system_status)
            .u8(3);
    }
}

/// `COMMAND_LONG` (#76): a `MAV_CMD` with seven float parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandLong {
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// `MAV_CMD`.
    pub command: u16,
    /// 0 for the first transmission.
    pub confirmation: u8,
    /// Parameters 1–7.
    pub params: [f32; 7],
}

impl Message for CommandLong {
    const ID: u32 = 76;
    const CRC_EXTRA: u8 = 152;
    const LEN: usize = 33;
    fn write(&self, out: &mut [u8]) {
        let mut f = Fields::new(out);
        for p in self.params {
            f.f32(p);
        }
        f.u16(self.command).u8(self.target_system).u8(self.target_component).u8(self.confirmation);
    }
}

/// `SET_ATTITUDE_TARGET` (#82): attitude quaternion, body rates and thrust.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetAttitudeTarget {
    /// Sender's time since boot, ms.
    pub time_boot_ms: u32,
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// `ATTITUDE_TARGET_TYPEMASK`: set bits are ignored.
    pub type_mask: u8,
    /// Attitude (w, x, y, z), NED to body FRD.
    pub q: [f32; 4],
    /// Body roll rate, rad/s.
    pub body_roll_rate: f32,
    /// Body pitch rate, rad/s.
    pub body_pitch_rate: f32,
    /// Body yaw rate, rad/s.
    pub body_yaw_rate: f32,
    /// Collective thrust, 0 … 1.
    pub thrust: f32,
    /// Extension: 3-D thrust in body FRD, −1 … 1.
    pub thrust_body: [f32; 3],
}

impl Message for SetAttitudeTarget {
    const ID: u32 = 82;
    const CRC_EXTRA: u8 = 49;
    const LEN: usize = 51;
    fn write(&self, out: &mut [u8]) {
        let mut f = Fields::new(out);
        f.u32(self.time_boot_ms);
        for v in self.q {
            f.f32(v);
        }
        f.f32(self.body_roll_rate).f32(self.body_pitch_rate).f32(self.body_yaw_rate).f32(self.thrust);
        f.u8(self.target_system).u8(self.target_component).u8(self.type_mask);
        for v in self.thrust_body {
            f.f32(v);
        }
    }
}

/// `SET_POSITION_TARGET_LOCAL_NED` (#84): position, velocity and acceleration in a local NED
/// frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetPositionTargetLocalNed {
    /// Sender's time since boot, ms.
    pub time_boot_ms: u32,
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// `MAV_FRAME` (1: `MAV_FRAME_LOCAL_NED`).
    pub coordinate_frame: u8,
    /// `POSITION_TARGET_TYPEMASK`: set bits are ignored.
    pub type_mask: u16,
    /// Position, m.
    pub position: crate::frame::Ned,
    /// Velocity, m/s.
    pub velocity: NedVelocity,
    /// Acceleration, m/s².
    pub acceleration: NedAcceleration,
    /// Yaw, rad.
    pub yaw: f32,
    /// Yaw rate, rad/s.
    pub yaw_rate: f32,
}

impl Message for SetPositionTargetLocalNed {
    const ID: u32 = 84;
    const CRC_EXTRA: u8 = 143;
    const LEN: usize = 53;
    fn write(&self, out: &mut [u8]) {
        let (p, v, a) = (self.position, self.velocity, self.acceleration);
        Fields::new(out)
            .u32(self.time_boot_ms)
            .f32(p.north_m)
            .f32(p.east_m)
            .f32(p.down_m)
            .f32(v.north_m_s)
            .f32(v.east_m_s)
            .f32(v.down_m_s)
            .f32(a.north_m_s2)
            .f32(a.east_m_s2)
            .f32(a.down_m_s2)
            .f32(self.yaw)
            .f32(self.yaw_rate)
            .u16(self.type_mask)
            .u8(self.target_system)
            .u8(self.target_component)
            .u8(self.coordinate_frame);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `CRC_EXTRA` as the MAVLink generator computes it: CRC-16/MCRF4XX over
    /// `"NAME "`, then `"type name "` of each base field in wire order (an array's element
    /// type, then its length as one byte), folded to 8 bits. Extensions do not count.
    fn crc_extra(name: &str, fields: &[(&str, &str, u8)]) -> u8 {
        let mut d = CRC.digest();
        d.update(name.as_bytes());
        d.update(b" ");
        for (ty, field, array) in fields {
            d.update(ty.as_bytes());
            d.update(b" ");
            d.update(field.as_bytes());
            d.update(b" ");
            if *array > 0 {
                d.update(&[*array]);
            }
        }
        let c = d.finalize();
        ((c & 0xFF) ^ (c >> 8)) as u8
    }

    #[test]
    fn crc_is_mcrf4xx() {
        // The catalogue check value of CRC-16/MCRF4XX (MAVLink's X.25) for "123456789".
        assert_eq!(CRC.checksum(b"123456789"), 0x6F91);
    }

    #[test]
    fn crc_extra_follows_from_the_definitions_in_common_xml() {
        // Field lists in wire order (sorted by type size, stable), from common.xml.
        let heartbeat = [
            ("uint32_t", "custom_mode", 0),
            ("uint8_t", "type", 0),
            ("uint8_t", "autopilot", 0),
            ("uint8_t", "base_mode", 0),
            ("uint8_t", "system_status", 0),
            ("uint8_t", "mavlink_version", 0),
        ];
        assert_eq!(crc_extra("HEARTBEAT", &heartbeat), Heartbeat::CRC_EXTRA);
        let mut command: Vec<(&str, &str, u8)> =
            ["param1", "param2", "param3", "param4", "param5", "param6", "param7"]
                .iter()
                .map(|p| ("float", *p, 0))
                .collect();
        command.extend([
            ("uint16_t", "command", 0),
            ("uint8_t", "target_system", 0),
            ("uint8_t", "target_component", 0),
            ("uint8_t", "confirmation", 0),
        ]);
        assert_eq!(crc_extra("COMMAND_LONG", &command), CommandLong::CRC_EXTRA);
        let attitude = [
            ("uint32_t", "time_boot_ms", 0),
            ("float", "q", 4),
            ("float", "body_roll_rate", 0),
            ("float", "body_pitch_rate", 0),
            ("float", "body_yaw_rate", 0),
            ("float", "thrust", 0),
            ("uint8_t", "target_system", 0),
            ("uint8_t", "target_component", 0),
            ("uint8_t", "type_mask", 0),
        ];
        assert_eq!(crc_extra("SET_ATTITUDE_TARGET", &attitude), SetAttitudeTarget::CRC_EXTRA);
        let mut position: Vec<(&str, &str, u8)> = vec![("uint32_t", "time_boot_ms", 0)];
        for f in ["x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz", "yaw", "yaw_rate"] {
            position.push(("float", f, 0));
        }
        position.extend([
            ("uint16_t", "type_mask", 0),
            ("uint8_t", "target_system", 0),
            ("uint8_t", "target_component", 0),
            ("uint8_t", "coordinate_frame", 0),
        ]);
        assert_eq!(
            crc_extra("SET_POSITION_TARGET_LOCAL_NED", &position),
            SetPositionTargetLocalNed::CRC_EXTRA
        );
    }

    #[test]
    fn heartbeat_frame_by_hand() {
        let mut s = Sender::new(7, COMP_ID_ONBOARD_COMPUTER);
        let hb = Heartbeat { mav_type: 18, autopilot: 8, base_mode: 0, custom_mode: 0, system_status: 4 };
        let f = s.frame(&hb);
        let b = f.as_bytes();
        // Header: STX, 9-byte payload (its last byte, the version 3, is not zero), flags,
        // sequence 0, system 7, component 191, id 0.
        assert_eq!(&b[..10], &[0xFD, 9, 0, 0, 0, 7, 191, 0, 0, 0]);
        assert_eq!(&b[10..19], &[0, 0, 0, 0, 18, 8, 0, 4, 3]);
        assert_eq!(b.len(), 21);
        let mut d = CRC.digest();
        d.update(&b[1..19]);
        d.update(&[50]);
        assert_eq!(u16::from_le_bytes([b[19], b[20]]), d.finalize());
        // The sequence advances and wraps.
        for _ in 0..255 {
            s.frame(&hb);
        }
        assert_eq!(s.sequence(), 0);
    }

    #[test]
    fn trailing_zeros_are_truncated_but_one_byte_stays() {
        let mut s = Sender::new(1, 191);
        let mut cmd = CommandLong {
            target_system: 0,
            target_component: 0,
            command: 0,
            confirmation: 0,
            params: [0.0; 7],
        };
        // All zero: one payload byte.
        assert_eq!(s.frame(&cmd).as_bytes()[1], 1);
        assert_eq!(s.frame(&cmd).as_bytes().len(), 10 + 1 + 2);
        // The last non-zero byte is the target system at offset 30: 31 bytes.
        cmd.target_system = 3;
        assert_eq!(s.frame(&cmd).as_bytes()[1], 31);
        // The attitude target's empty extension is dropped: 39 of 51 bytes.
        let att = SetAttitudeTarget {
            time_boot_ms: 1,
            target_system: 1,
            target_component: 1,
            type_mask: 198,
            q: [1.0, 0.0, 0.0, 0.0],
            body_roll_rate: 0.0,
            body_pitch_rate: 0.0,
            body_yaw_rate: 0.0,
            thrust: 0.0,
            thrust_body: [0.0; 3],
        };
        assert_eq!(s.frame(&att).as_bytes()[1], 39);
    }

    #[test]
    fn fields_land_at_their_wire_offsets() {
        let mut s = Sender::new(2, 191);
        let sp = SetPositionTargetLocalNed {
            time_boot_ms: 0x0102_0304,
            target_system: 2,
            target_component: 1,
            coordinate_frame: 1,
            type_mask: 0x0C00,
            position: crate::frame::Ned { north_m: 1.0, east_m: 2.0, down_m: -200.0 },
            velocity: NedVelocity { north_m_s: 3.0, east_m_s: 4.0, down_m_s: 0.0 },
            acceleration: NedAcceleration { north_m_s2: 5.0, east_m_s2: 6.0, down_m_s2: 0.0 },
            yaw: 0.0,
            yaw_rate: 0.0,
        };
        let f = s.frame(&sp);
        let p = &f.as_bytes()[10..];
        let at = |i: usize| f32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]);
        assert_eq!(&p[..4], &[4, 3, 2, 1]);
        assert_eq!((at(4), at(8), at(12)), (1.0, 2.0, -200.0));
        assert_eq!((at(16), at(20), at(28), at(32)), (3.0, 4.0, 5.0, 6.0));
        assert_eq!(&p[48..53], &[0x00, 0x0C, 2, 1, 1]);
        assert_eq!(f.as_bytes()[7..10], [84, 0, 0]);
    }
}
