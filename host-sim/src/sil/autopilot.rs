//! The autopilot `sil` plays for each UAV: it reports the simulated aircraft's state as PX4
//! or ArduPlane would over MAVLink 2, takes the companion's setpoints and commands, and turns
//! them into the control the simulated aircraft flies for the tick.
//!
//! - **Telemetry**, one datagram a tick, the position sample last (it is the one that drives
//!   the companion's tick): `HEARTBEAT` (fixed wing; `custom_mode` the mode it was last put in),
//!   `ATTITUDE` (roll from the bank, yaw from the heading), `VFR_HUD` (airspeed), any
//!   `COMMAND_ACK` due, then `LOCAL_POSITION_NED` (its local origin at the map's origin;
//!   velocity along the heading at the airspeed, as in still air).
//! - **Flying a tick.** Bank: from the tick's first setpoint, PX4's path setpoint through its
//!   lateral acceleration (`atan(a/g)` about the velocity's right-hand normal), ArduPlane's
//!   attitude target through its roll. Speed: toward the last `DO_CHANGE_SPEED` airspeed, at
//!   the acceleration the airframe allows, over one tick. No setpoint this tick: the last
//!   bank is held. It flies the setpoints from the first tick on: the mode switch (acked) is
//!   recorded, not waited for.
//! - **Commands.** `DO_SET_MODE` and `DO_CHANGE_SPEED` are acked accepted; anything else is
//!   acked unsupported.

use firetrack_core::frame::{Course, bank_from_roll_rad, roll_from_bank_rad};
use firetrack_core::mavlink::COMP_ID_AUTOPILOT;
use firetrack_core::uav::{Control, GRAVITY_M_S2, Limits, State};
use mavlink::MavHeader;
use mavlink::dialects::common::{
    ATTITUDE_DATA, COMMAND_ACK_DATA, HEARTBEAT_DATA, LOCAL_POSITION_NED_DATA, MavAutopilot, MavCmd,
    MavMessage, MavModeFlag, MavResult, MavState, MavType, VFR_HUD_DATA,
};
use serde::Serialize;

use firetrack_core::autopilot::Kind;

/// What one simulated autopilot saw of its companion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct AutopilotCounts {
    /// Frames received, every one decoded by the `mavlink` crate.
    pub frames: u64,
    /// Byte runs that were not a frame (bad checksum, unknown message, garbage).
    pub undecodable: u64,
    /// Setpoints (path or attitude targets).
    pub setpoints: u64,
    /// `DO_SET_MODE` commands.
    pub mode_commands: u64,
    /// `DO_CHANGE_SPEED` commands.
    pub speed_commands: u64,
    /// Other commands (acked unsupported).
    pub other_commands: u64,
    /// Heartbeats.
    pub heartbeats: u64,
    /// Ticks in which no setpoint came (the bank held).
    pub ticks_without_setpoint: u64,
}

/// One simulated autopilot.
pub struct Autopilot {
    kind: Kind,
    system_id: u8,
    sequence: u8,
    custom_mode: u32,
    airspeed_target_m_s: Option<f32>,
    bank_rad: f32,
    setpoint_this_tick: Option<f32>,
    acks: Vec<COMMAND_ACK_DATA>,
    counts: AutopilotCounts,
}

impl Autopilot {
    /// An autopilot of `kind`, system `system_id`.
    pub fn new(kind: Kind, system_id: u8) -> Self {
        Self {
            kind,
            system_id,
            sequence: 0,
            custom_mode: 0,
            airspeed_target_m_s: None,
            bank_rad: 0.0,
            setpoint_this_tick: None,
            acks: Vec::new(),
            counts: AutopilotCounts::default(),
        }
    }

    fn put(&mut self, out: &mut Vec<u8>, msg: &MavMessage) {
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: COMP_ID_AUTOPILOT,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        // Writing to a Vec cannot fail.
        let _ = mavlink::write_v2_msg(out, header, msg);
    }

    /// The tick's telemetry datagram for `state` at `time_boot_ms`, `altitude_m` up.
    pub fn telemetry(&mut self, time_boot_ms: u32, state: &State, altitude_m: f32) -> Vec<u8> {
        let mut out = Vec::with_capacity(256);
        let autopilot = match self.kind {
            Kind::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
            Kind::ArduPlane => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        };
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.custom_mode,
            mavtype: MavType::MAV_TYPE_FIXED_WING,
            autopilot,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        self.put(&mut out, &hb);
        let course = Course::from_heading_rad(state.heading_rad).rad();
        let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms,
            roll: roll_from_bank_rad(self.bank_rad),
            yaw: course,
            ..ATTITUDE_DATA::default()
        });
        self.put(&mut out, &att);
        let hud = MavMessage::VFR_HUD(VFR_HUD_DATA {
            airspeed: state.speed_m_s,
            groundspeed: state.speed_m_s,
            alt: altitude_m,
            heading: (course.to_degrees().rem_euclid(360.0)) as i16,
            ..VFR_HUD_DATA::default()
        });
        self.put(&mut out, &hud);
        for ack in std::mem::take(&mut self.acks) {
            self.put(&mut out, &MavMessage::COMMAND_ACK(ack));
        }
        let (s, c) = course.sin_cos();
        let pos = MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms,
            x: state.position.y,
            y: state.position.x,
            z: -altitude_m,
            vx: state.speed_m_s * c,
            vy: state.speed_m_s * s,
            vz: 0.0,
        });
        self.put(&mut out, &pos);
        out
    }

    /// Takes one decoded frame from the companion.
    pub fn take(&mut self, msg: &MavMessage) {
        self.counts.frames += 1;
        match msg {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => {
                self.counts.setpoints += 1;
                let chi = sp.vy.atan2(sp.vx);
                let (s, c) = chi.sin_cos();
                // The acceleration along the right-hand normal (−sin χ, cos χ) of the course.
                let lateral = -sp.afx * s + sp.afy * c;
                let roll = (lateral / GRAVITY_M_S2).atan();
                self.setpoint_this_tick.get_or_insert(bank_from_roll_rad(roll));
            }
            MavMessage::SET_ATTITUDE_TARGET(sp) => {
                self.counts.setpoints += 1;
                let [w, x, y, z] = sp.q;
                let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
                self.setpoint_this_tick.get_or_insert(bank_from_roll_rad(roll));
            }
            MavMessage::COMMAND_LONG(cmd) => {
                let result = match cmd.command {
                    MavCmd::MAV_CMD_DO_SET_MODE => {
                        self.counts.mode_commands += 1;
                        self.custom_mode = match self.kind {
                            // PX4 packs main mode and sub-mode into bytes 2 and 3 of custom_mode.
                            Kind::Px4 => ((cmd.param2 as u32) << 16) | ((cmd.param3 as u32) << 24),
                            Kind::ArduPlane => cmd.param2 as u32,
                        };
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
                        self.counts.speed_commands += 1;
                        self.airspeed_target_m_s = Some(cmd.param2);
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    _ => {
                        self.counts.other_commands += 1;
                        MavResult::MAV_RESULT_UNSUPPORTED
                    }
                };
                self.acks.push(COMMAND_ACK_DATA { command: cmd.command, result });
            }
            MavMessage::HEARTBEAT(_) => self.counts.heartbeats += 1,
            _ => {}
        }
    }

    /// Counts bytes that were not a frame.
    pub fn undecodable(&mut self) {
        self.counts.undecodable += 1;
    }

    /// The control it flies over the tick from `state`, `dt_s` long, within the airframe's
    /// `limits`: the tick's bank, and the acceleration toward the airspeed target.
    pub fn control(&mut self, state: &State, dt_s: f32, limits: &Limits) -> Control {
        match self.setpoint_this_tick.take() {
            Some(bank) => self.bank_rad = bank,
            None => self.counts.ticks_without_setpoint += 1,
        }
        let target = self.airspeed_target_m_s.unwrap_or(state.speed_m_s);
        let accel = if dt_s > 0.0 { (target - state.speed_m_s) / dt_s } else { 0.0 };
        limits.clamp(Control { accel_m_s2: accel, bank_rad: self.bank_rad })
    }

    /// Its custom mode (what the companion last put it in).
    pub fn custom_mode(&self) -> u32 {
        self.custom_mode
    }

    /// What it saw.
    pub fn counts(&self) -> AutopilotCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fly::telemetry::{Deframer, Telemetry, decode_into};
    use firetrack_core::Vec2;
    use firetrack_core::autopilot::{Config, Guidance, Sink, Stream};
    use firetrack_core::frame::Ned;

    struct Bytes(Vec<u8>);
    impl Sink for Bytes {
        fn send(&mut self, _: f32, frame: &firetrack_core::mavlink::Frame) {
            self.0.extend_from_slice(frame.as_bytes());
        }
    }

    #[test]
    fn its_telemetry_reads_back_as_the_state_flown() {
        let mut ap = Autopilot::new(Kind::Px4, 2);
        let state = State { position: Vec2::new(1500.25, 2200.5), speed_m_s: 17.5, heading_rad: 2.0 };
        let bytes = ap.telemetry(42_000, &state, 200.0);
        let mut t = Telemetry::new(2, crate::fly::telemetry::PositionSource::Local);
        let mut at = None;
        decode_into(&mut Deframer::default(), &bytes, &mut t, &mut |_, ms| at = Some(ms));
        assert_eq!(at, Some(42_000));
        let back = t.state(Ned::default()).unwrap();
        assert_eq!(back.position, state.position);
        assert_eq!(back.speed_m_s, state.speed_m_s);
        assert!((back.heading_rad - state.heading_rad).abs() < 1e-5, "{}", back.heading_rad);
        assert_eq!(t.counts().undecodable, 0);
    }

    #[test]
    fn it_flies_the_bank_and_speed_core_streams() {
        let limits = Limits::CHAPTER_3;
        for kind in [Kind::Px4, Kind::ArduPlane] {
            let mut ap = Autopilot::new(kind, 1);
            let mut cfg = Config::new(kind, 1, 200.0);
            cfg.limits = firetrack_core::autopilot::Limits {
                airspeed_min_m_s: limits.speed_min_m_s,
                airspeed_max_m_s: limits.speed_max_m_s,
                roll_max_rad: limits.bank_max_rad,
            };
            let mut stream = Stream::new(cfg);
            let state = State { position: Vec2::new(100.0, 200.0), speed_m_s: 18.0, heading_rad: 0.7 };
            let control = Control { accel_m_s2: 1.5, bank_rad: -0.4 };
            let mut out = Bytes(Vec::new());
            stream.tick(3.0, 1.0, &state, control, &mut out).unwrap();
            let mut d = Deframer::default();
            d.push(&out.0, &mut |_, m| match m {
                Some((_, msg)) => ap.take(&msg),
                None => ap.undecodable(),
            });
            let flown = ap.control(&state, 1.0, &limits);
            assert!((flown.bank_rad - control.bank_rad).abs() < 1e-5, "{kind:?}: {flown:?}");
            assert!((flown.accel_m_s2 - control.accel_m_s2).abs() < 1e-4, "{kind:?}: {flown:?}");
            let c = ap.counts();
            assert_eq!(
                (c.undecodable, c.setpoints, c.speed_commands, c.heartbeats),
                (0, 4, 1, 1),
                "{kind:?}"
            );
            // The next tick without a setpoint holds the bank.
            let held = ap.control(&state, 1.0, &limits);
            assert_eq!(held.bank_rad, flown.bank_rad);
            assert_eq!(ap.counts().ticks_without_setpoint, 1);
        }
        // Guidance's roll and the ArduPlane quaternion agree (sign conventions).
        let g = Guidance::new(
            &State { position: Vec2::ZERO, speed_m_s: 15.0, heading_rad: 0.0 },
            Control { accel_m_s2: 0.0, bank_rad: 0.3 },
            1.0,
            &firetrack_core::autopilot::Limits::ARDUPLANE,
        )
        .unwrap();
        assert!((g.roll_rad + 0.3).abs() < 1e-6);
    }
}
