//! What the autopilot tells its companion over MAVLink 2, read into the state the tracker
//! steps from.
//!
//! The companion keeps the latest of each message from its own autopilot (system
//! `system_id`, component 1); messages from anyone else are counted and ignored:
//!
//! - `LOCAL_POSITION_NED`: the position (north, east of the autopilot's EKF origin) and the
//!   velocity over ground. Its `time_boot_ms` is the clock that drives the ticks
//!   ([`super::mission_time_s`]); each one is a state sample.
//! - or, given the map origin's latitude and longitude ([`PositionSource::Global`]),
//!   `GLOBAL_POSITION_INT` in its place: latitude and longitude (1e-7°, about a centimetre)
//!   through [`firetrack_core::geo`] into the map's frame, the velocity in cm/s.
//! - `VFR_HUD`: the airspeed, the model's speed (the dissertation's speed is airspeed in still
//!   air; in wind the ground track is the velocity's).
//! - `ATTITUDE`: the yaw, the heading when the UAV is too slow over ground for a course.
//! - `HEARTBEAT`: the autopilot's mode (`custom_mode`), for the log.
//! - `COMMAND_ACK`: counted, accepted or not.
//!
//! The heading the tracker gets is the course over ground, `atan2(v_east, v_north)` turned
//! into the map's convention (from east, counter-clockwise); the position is the NED position
//! less where the map's origin lies in that frame ([`firetrack_core::autopilot::Config`]'s
//! `map_origin_ned`).

use firetrack_core::Vec2;
use firetrack_core::frame::{Course, Ned};
use firetrack_core::geo::{Geodetic, Origin};
use firetrack_core::mavlink::COMP_ID_AUTOPILOT;
use firetrack_core::uav::State;
use mavlink::MavHeader;
use mavlink::dialects::common::{
    ATTITUDE_DATA, GLOBAL_POSITION_INT_DATA, HEARTBEAT_DATA, LOCAL_POSITION_NED_DATA, MavMessage, MavResult,
    VFR_HUD_DATA,
};
use serde::Serialize;

/// Below this ground speed the course is not defined well enough: the yaw is used, m/s.
pub const MIN_COURSE_SPEED_M_S: f32 = 1.0;

/// What the companion received from the autopilot link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TelemetryCounts {
    /// Frames decoded from the autopilot.
    pub frames: u64,
    /// `LOCAL_POSITION_NED` samples.
    pub positions: u64,
    /// `COMMAND_ACK`s accepting a command.
    pub acks_accepted: u64,
    /// `COMMAND_ACK`s refusing one (any result but accepted or in progress).
    pub acks_refused: u64,
    /// Frames from another system or component, ignored.
    pub foreign: u64,
    /// Bytes that were not a valid MAVLink 2 frame (bad checksum, unknown message, cut off).
    pub undecodable: u64,
}

/// Which message gives the position (and drives the ticks).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PositionSource {
    /// `LOCAL_POSITION_NED`, less where the map's origin lies in the autopilot's local frame.
    #[default]
    Local,
    /// `GLOBAL_POSITION_INT`, the map's origin (0, 0) m being at this geodetic point.
    Global(Origin),
}

/// The autopilot's latest messages.
#[derive(Clone, Debug, Default)]
pub struct Telemetry {
    system_id: u8,
    source: PositionSource,
    position: Option<LOCAL_POSITION_NED_DATA>,
    global: Option<GLOBAL_POSITION_INT_DATA>,
    attitude: Option<ATTITUDE_DATA>,
    hud: Option<VFR_HUD_DATA>,
    heartbeat: Option<HEARTBEAT_DATA>,
    counts: TelemetryCounts,
}

impl Telemetry {
    /// Telemetry from the autopilot of system `system_id`, its position from `source`.
    pub fn new(system_id: u8, source: PositionSource) -> Self {
        Self { system_id, source, ..Self::default() }
    }

    /// Takes one decoded frame; returns the sample time (ms since the autopilot booted) when it
    /// was a position sample from our autopilot.
    pub fn apply(&mut self, header: &MavHeader, msg: &MavMessage) -> Option<u32> {
        self.counts.frames += 1;
        if header.system_id != u32::from(self.system_id) || header.component_id != COMP_ID_AUTOPILOT {
            self.counts.foreign += 1;
            return None;
        }
        match msg {
            MavMessage::LOCAL_POSITION_NED(p) => {
                self.position = Some(p.clone());
                if self.source == PositionSource::Local {
                    self.counts.positions += 1;
                    return Some(p.time_boot_ms);
                }
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                self.global = Some(p.clone());
                if matches!(self.source, PositionSource::Global(_)) {
                    self.counts.positions += 1;
                    return Some(p.time_boot_ms);
                }
            }
            MavMessage::ATTITUDE(a) => self.attitude = Some(a.clone()),
            MavMessage::VFR_HUD(h) => self.hud = Some(h.clone()),
            MavMessage::HEARTBEAT(h) => self.heartbeat = Some(h.clone()),
            MavMessage::COMMAND_ACK(a) => match a.result {
                MavResult::MAV_RESULT_ACCEPTED | MavResult::MAV_RESULT_IN_PROGRESS => {
                    self.counts.acks_accepted += 1;
                }
                _ => self.counts.acks_refused += 1,
            },
            _ => {}
        }
        None
    }

    /// Counts bytes that did not decode.
    pub fn undecodable(&mut self) {
        self.counts.undecodable += 1;
    }

    /// The state in the map's frame, once position and airspeed have both arrived.
    pub fn state(&self, map_origin_ned: Ned) -> Option<State> {
        let speed_m_s = self.hud.as_ref()?.airspeed;
        let (position, v_north, v_east) = match &self.source {
            PositionSource::Local => {
                let p = self.position.as_ref()?;
                (Vec2::new(p.y - map_origin_ned.east_m, p.x - map_origin_ned.north_m), p.vx, p.vy)
            }
            PositionSource::Global(origin) => {
                let p = self.global.as_ref()?;
                // The ground point below the aircraft: its height would lean it off the
                // tangent plane by height × distance / R (7 cm at 200 m up, 2 km out).
                let at = Geodetic {
                    lat_deg: f64::from(p.lat) * 1e-7,
                    lon_deg: f64::from(p.lon) * 1e-7,
                    alt_m: 0.0,
                };
                let (x, y) = origin.to_local(at);
                (Vec2::new(x as f32, y as f32), f32::from(p.vx) * 0.01, f32::from(p.vy) * 0.01)
            }
        };
        // libm, not the platform's: a companion on aarch64 reads the same bits as `sil`'s mirror.
        let ground = libm::hypotf(v_north, v_east);
        let course = if ground >= MIN_COURSE_SPEED_M_S {
            Course::from_rad(libm::atan2f(v_east, v_north))
        } else {
            Course::from_rad(self.attitude.as_ref()?.yaw)
        };
        Some(State { position, speed_m_s, heading_rad: course.heading_rad() })
    }

    /// The autopilot's last `custom_mode`, if it sent a heartbeat.
    pub fn custom_mode(&self) -> Option<u32> {
        self.heartbeat.as_ref().map(|h| h.custom_mode)
    }

    /// What was received.
    pub fn counts(&self) -> TelemetryCounts {
        self.counts
    }
}

/// Splits a byte stream into MAVLink 2 frames and decodes each on its own with the `mavlink`
/// crate (its CRC and CRC_EXTRA, its message layouts), so that a bad frame is seen as one, not
/// skipped by a reader's resynchronisation. A frame cut across reads (a serial link) waits for
/// its rest.
#[derive(Clone, Debug, Default)]
pub struct Deframer {
    carry: Vec<u8>,
}

/// A frame decoded: who sent it, and what.
pub type Decoded = (MavHeader, MavMessage);

/// Most bytes kept waiting for the rest of a frame: two of the longest frames.
const MAX_CARRY: usize = 2 * 280;

impl Deframer {
    /// Takes `bytes` and calls `frame` for each complete frame: its bytes and its decoding, or
    /// `None` when it does not decode (bad checksum, unknown message). Bytes before a start
    /// byte are skipped; each run of them is one `None`.
    pub fn push(&mut self, bytes: &[u8], frame: &mut dyn FnMut(&[u8], Option<Decoded>)) {
        self.carry.extend_from_slice(bytes);
        let mut at = 0;
        let buf = &self.carry;
        while at < buf.len() {
            let Some(start) = buf[at..].iter().position(|&b| b == firetrack_core::mavlink::STX) else {
                frame(&buf[at..], None);
                at = buf.len();
                break;
            };
            if start > 0 {
                frame(&buf[at..at + start], None);
                at += start;
            }
            let rest = &buf[at..];
            if rest.len() < firetrack_core::mavlink::HEADER_LEN {
                break;
            }
            let signed = rest[2] & 1 != 0;
            let len =
                firetrack_core::mavlink::HEADER_LEN + usize::from(rest[1]) + 2 + if signed { 13 } else { 0 };
            if rest.len() < len {
                break;
            }
            match decode_frame(&rest[..len]) {
                Some(m) => {
                    frame(&rest[..len], Some(m));
                    at += len;
                }
                None => {
                    // Not a frame here: resynchronise on the next start byte.
                    frame(&rest[..1], None);
                    at += 1;
                }
            }
        }
        self.carry.drain(..at);
        if self.carry.len() > MAX_CARRY {
            let cut = self.carry.len() - MAX_CARRY;
            self.carry.drain(..cut);
        }
    }
}

/// One whole frame decoded, if its checksum holds and its message is known.
pub fn decode_frame(frame: &[u8]) -> Option<Decoded> {
    use mavlink::Message as _;
    let signed = frame.get(2)? & 1 != 0;
    let crc_end = frame.len().checked_sub(2 + if signed { 13 } else { 0 })?;
    let id = u32::from_le_bytes([*frame.get(7)?, *frame.get(8)?, *frame.get(9)?, 0]);
    // Unknown ids have no CRC_EXTRA: the crate says so by failing to parse below.
    let crc = mavlink::calculate_crc(frame.get(1..crc_end)?, MavMessage::extra_crc(id));
    if crc != u16::from_le_bytes([*frame.get(crc_end)?, *frame.get(crc_end + 1)?]) {
        return None;
    }
    mavlink::MavlinkReader::new(frame).read_message::<MavMessage>(mavlink::MavlinkVersion::V2).ok()
}

/// Decodes the frames `deframer` completes with `bytes` into `telemetry`, calling
/// `sample(time_boot_ms)` after each position sample.
pub fn decode_into(
    deframer: &mut Deframer,
    bytes: &[u8],
    telemetry: &mut Telemetry,
    sample: &mut dyn FnMut(&Telemetry, u32),
) {
    deframer.push(bytes, &mut |_, decoded| match decoded {
        Some((header, msg)) => {
            if let Some(t) = telemetry.apply(&header, &msg) {
                sample(telemetry, t);
            }
        }
        None => telemetry.undecodable(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavAutopilot, MavModeFlag, MavState, MavType};

    fn header(system_id: u8, component_id: u8) -> MavHeader {
        MavHeader { system_id: u32::from(system_id), component_id, sequence: 0 }
    }

    fn frame(h: MavHeader, msg: &MavMessage) -> Vec<u8> {
        let mut out = Vec::new();
        mavlink::write_v2_msg(&mut out, h, msg).unwrap();
        out
    }

    fn position(t: u32, north: f32, east: f32, vn: f32, ve: f32) -> MavMessage {
        MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: t,
            x: north,
            y: east,
            z: -200.0,
            vx: vn,
            vy: ve,
            vz: 0.0,
        })
    }

    fn hud(airspeed: f32) -> MavMessage {
        MavMessage::VFR_HUD(VFR_HUD_DATA { airspeed, ..VFR_HUD_DATA::default() })
    }

    #[test]
    fn the_state_is_the_map_frame_position_airspeed_and_course() {
        let mut t = Telemetry::new(3, PositionSource::Local);
        let mut bytes = frame(header(3, 1), &hud(18.0));
        // Flying north-east (course 45°): 10 m/s north and east over ground.
        bytes.extend(frame(header(3, 1), &position(5_000, 1200.0, 800.0, 10.0, 10.0)));
        let mut samples = Vec::new();
        decode_into(&mut Deframer::default(), &bytes, &mut t, &mut |_, ms| samples.push(ms));
        assert_eq!(samples, [5_000]);
        let origin = Ned { north_m: 200.0, east_m: -100.0, down_m: 0.0 };
        let s = t.state(origin).unwrap();
        // East 800 − (−100) = 900, north 1200 − 200 = 1000; course 45° is heading 45° from east.
        assert_eq!(s.position, Vec2::new(900.0, 1000.0));
        assert_eq!(s.speed_m_s, 18.0);
        assert!((s.heading_rad - core::f32::consts::FRAC_PI_4).abs() < 1e-6, "{}", s.heading_rad);
    }

    #[test]
    fn slow_over_ground_the_yaw_gives_the_heading() {
        let mut t = Telemetry::new(1, PositionSource::Local);
        let yaw =
            MavMessage::ATTITUDE(ATTITUDE_DATA { yaw: core::f32::consts::PI, ..ATTITUDE_DATA::default() });
        let mut bytes = frame(header(1, 1), &yaw);
        bytes.extend(frame(header(1, 1), &hud(12.0)));
        bytes.extend(frame(header(1, 1), &position(0, 0.0, 0.0, 0.1, 0.0)));
        decode_into(&mut Deframer::default(), &bytes, &mut t, &mut |_, _| {});
        // Yaw 180° (south) is heading −90° (or 270°) from east.
        let h = t.state(Ned::default()).unwrap().heading_rad;
        assert!((h.sin() + 1.0).abs() < 1e-6, "{h}");
    }

    #[test]
    fn strangers_and_garbage_are_counted_not_taken() {
        let mut t = Telemetry::new(1, PositionSource::Local);
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 7,
            mavtype: MavType::MAV_TYPE_FIXED_WING,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        let mut bytes = frame(header(2, 1), &position(0, 1.0, 1.0, 0.0, 0.0));
        bytes.extend(frame(header(1, 191), &hud(15.0)));
        let mut bad = frame(header(1, 1), &hb);
        let n = bad.len();
        bad[n - 1] ^= 0xFF; // checksum
        bytes.extend(bad);
        bytes.extend(frame(header(1, 1), &hb));
        decode_into(&mut Deframer::default(), &bytes, &mut t, &mut |_, _| panic!("no sample of ours"));
        let c = t.counts();
        assert_eq!((c.frames, c.foreign, c.positions), (3, 2, 0), "{c:?}");
        assert!(c.undecodable >= 1, "{c:?}");
        // A frame cut in two arrives whole.
        let mut d = Deframer::default();
        let whole = frame(header(1, 1), &hud(15.0));
        let mut got = 0;
        d.push(&whole[..7], &mut |_, m| got += usize::from(m.is_some()));
        assert_eq!(got, 0);
        d.push(&whole[7..], &mut |_, m| got += usize::from(m.is_some()));
        assert_eq!(got, 1);
        assert_eq!(t.custom_mode(), Some(7));
        assert!(t.state(Ned::default()).is_none());
    }

    #[test]
    fn global_positions_land_in_the_map_frame() {
        // The map's origin on the ellipsoid; a sample 1 km east and 2 km north of it.
        let origin = Origin::new(Geodetic { lat_deg: 42.3, lon_deg: 9.15, alt_m: 0.0 }, (0.0, 0.0)).unwrap();
        let there = origin.to_wgs84(1000.0, 2000.0);
        let mut t = Telemetry::new(1, PositionSource::Global(origin));
        let global = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: 9_000,
            lat: (there.lat_deg * 1e7).round() as i32,
            lon: (there.lon_deg * 1e7).round() as i32,
            alt: 200_000,
            relative_alt: 200_000,
            vx: 0,
            vy: -1500,
            vz: 0,
            hdg: 27_000,
        });
        let mut bytes = frame(header(1, 1), &hud(15.0));
        // A local sample is kept but does not drive the ticks.
        bytes.extend(frame(header(1, 1), &position(8_000, 0.0, 0.0, 1.0, 0.0)));
        bytes.extend(frame(header(1, 1), &global));
        let mut samples = Vec::new();
        decode_into(&mut Deframer::default(), &bytes, &mut t, &mut |_, ms| samples.push(ms));
        assert_eq!(samples, [9_000]);
        let s = t.state(Ned::default()).unwrap();
        // 1e-7° is 1.1 cm of latitude.
        assert!(s.position.distance(Vec2::new(1000.0, 2000.0)) < 0.02, "{:?}", s.position);
        // 15 m/s west: heading π from east.
        assert!((s.heading_rad.abs() - core::f32::consts::PI).abs() < 1e-6, "{}", s.heading_rad);
    }
}
