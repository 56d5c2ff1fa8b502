//! The tracker's control as autopilot setpoints: PX4 offboard and ArduPlane GUIDED, over
//! MAVLink 2.
//!
//! The tracker flies `[a, φ]` (forward acceleration, bank) from `[x, y, v, θ]`. An autopilot
//! does the flying; the companion computer streams it:
//!
//! - **[`Guidance`]** first, common to both: course (NED, from north, clockwise), lateral
//!   acceleration `g·tan φ` (FRD, positive right, so our positive left bank is negative),
//!   NED roll `−φ` and airspeed from the speed command `v + a·dt` (one tick ahead: what the
//!   UAV model reaches; the dissertation's speed is airspeed in still air), each clamped to the
//!   autopilot's [`Limits`]. This is what PX4's `FixedWingLateralSetpoint` (course, lateral
//!   acceleration) and `FixedWingLongitudinalSetpoint` (equivalent airspeed) carry.
//! - **PX4 offboard.** Those two are uORB/ROS 2 messages with no MAVLink counterpart (neither
//!   `common` nor `development` defines one). Over MAVLink, PX4's fixed-wing offboard mode
//!   takes `SET_POSITION_TARGET_LOCAL_NED` with a position *and* a velocity: it follows the path
//!   through the position tangent to the horizontal velocity, and the acceleration's component
//!   normal to the velocity is the path's curvature (PX4's offboard documentation,
//!   "MAVLink Offboard Control: Fixed-wing"; velocity-only and acceleration-only setpoints are
//!   not supported on fixed-wing). So: position = the UAV's, velocity = airspeed along the
//!   course, acceleration = the lateral acceleration along the right-hand normal; yaw and yaw
//!   rate ignored. Airspeed goes separately in `MAV_CMD_DO_CHANGE_SPEED` (airspeed type), which
//!   PX4's fixed-wing controller applies to its position setpoint; whether it holds across the
//!   setpoints of an offboard stream (each refreshes the setpoint) is not verified here (no
//!   SITL on this machine).
//! - **ArduPlane GUIDED.** `SET_ATTITUDE_TARGET` with `type_mask` [`ARDUPLANE_ROLL_ONLY_MASK`]:
//!   ArduPlane reads the rate-ignore bits as "which Euler angles of `q` to take" when the
//!   attitude-ignore bit is set, so this mask takes the roll alone, leaving pitch and throttle
//!   to TECS (ArduPlane's `handle_set_attitude_target`), and clamps it to `ROLL_LIMIT_DEG`.
//!   A generic MAVLink reader sees "attitude ignored, roll rate 0". Airspeed: the same
//!   `MAV_CMD_DO_CHANGE_SPEED`, which ArduPlane's TECS takes as its target airspeed.
//! - **Stream rate.** PX4 needs the setpoint stream above [`MIN_STREAM_HZ`] and for more than
//!   a second before it accepts the switch to offboard; ArduPlane drops an external roll after
//!   `GUID_TIMEOUT` (3 s by default). [`Stream`] sends at [`STREAM_HZ`], twice the minimum, the
//!   same setpoint repeated within a tick (a constant-bank tick is one constant-curvature arc,
//!   so the path through the tick's first position stays right for the whole tick), a
//!   `HEARTBEAT` each second, `DO_CHANGE_SPEED` when the airspeed command moves by
//!   [`SPEED_STEP_M_S`], and the mode switch (`MAV_CMD_DO_SET_MODE`: PX4 offboard, ArduPlane
//!   GUIDED) once [`SWITCH_AFTER_S`] of stream have gone out.
//!
//! Sinks in core, formats on the host: frames go to a [`Sink`] with their send time; the host
//! writes them to a telemetry log, the firmware to its output.

use core::f32::consts::PI;

use crate::frame::{Course, Ned, NedAcceleration, NedVelocity, roll_from_bank_rad};
use crate::math;
use crate::mavlink::{
    COMP_ID_AUTOPILOT, COMP_ID_ONBOARD_COMPUTER, CommandLong, Frame, Heartbeat, Sender, SetAttitudeTarget,
    SetPositionTargetLocalNed,
};
use crate::uav::{Control, GRAVITY_M_S2, State};

/// PX4 leaves offboard when setpoints come slower than this (and needs them above it for more
/// than a second before it will switch), Hz.
pub const MIN_STREAM_HZ: f32 = 2.0;
/// What [`Stream`] sends at: twice the minimum, so one lost frame keeps the rate above it, Hz.
pub const STREAM_HZ: u32 = 4;
/// Seconds of setpoint stream before the mode switch: PX4 wants more than one.
pub const SWITCH_AFTER_S: f32 = 2.0;
/// Most setpoints one tick sends (a 16 s tick at [`STREAM_HZ`]): bounds the work of a tick.
pub const MAX_SETPOINTS_PER_TICK: u32 = 64;
/// The airspeed command is resent when it moves by this much, m/s (a command, not a stream).
pub const SPEED_STEP_M_S: f32 = 0.1;

/// `SET_ATTITUDE_TARGET.type_mask` that makes ArduPlane take the roll of `q` and nothing else:
/// attitude ignored (bit 7, so the rate bits select angles), pitch and yaw rate ignored (bits
/// 1, 2: no pitch, no yaw), throttle ignored (bit 6: TECS keeps airspeed and height).
pub const ARDUPLANE_ROLL_ONLY_MASK: u8 = 0b1100_0110;
/// `SET_POSITION_TARGET_LOCAL_NED.type_mask` for PX4: position, velocity and acceleration
/// used, yaw (bit 10) and yaw rate (bit 11) ignored.
pub const PX4_PATH_MASK: u16 = 0x0C00;
/// `MAV_FRAME_LOCAL_NED`.
pub const MAV_FRAME_LOCAL_NED: u8 = 1;
/// `MAV_CMD_DO_SET_MODE`.
pub const MAV_CMD_DO_SET_MODE: u16 = 176;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = 178;
/// `MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`: `DO_SET_MODE`'s param 2 is the autopilot's own mode.
pub const MAV_MODE_FLAG_CUSTOM_MODE_ENABLED: f32 = 1.0;
/// PX4's main mode number of offboard (`PX4_CUSTOM_MAIN_MODE_OFFBOARD`).
pub const PX4_MAIN_MODE_OFFBOARD: f32 = 6.0;
/// ArduPlane's mode number of GUIDED.
pub const ARDUPLANE_MODE_GUIDED: f32 = 15.0;
/// PX4's main mode number of the automatic modes (`PX4_CUSTOM_MAIN_MODE_AUTO`).
pub const PX4_MAIN_MODE_AUTO: f32 = 4.0;
/// PX4's automatic sub-mode loiter (`PX4_CUSTOM_SUB_MODE_AUTO_LOITER`): with
/// [`PX4_MAIN_MODE_AUTO`], PX4's "Hold" mode, which circles where it is.
pub const PX4_SUB_MODE_AUTO_LOITER: f32 = 3.0;
/// ArduPlane's mode number of LOITER: it circles where it is at `WP_LOITER_RAD`.
pub const ARDUPLANE_MODE_LOITER: f32 = 12.0;

/// Which autopilot the companion talks to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Kind {
    /// PX4 in offboard mode.
    Px4,
    /// ArduPlane in GUIDED mode.
    ArduPlane,
}

/// The autopilot's envelope, in its own parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lowest airspeed it accepts, m/s (PX4 `FW_AIRSPD_MIN`, ArduPlane `AIRSPEED_MIN`).
    pub airspeed_min_m_s: f32,
    /// Highest airspeed it accepts, m/s (PX4 `FW_AIRSPD_MAX`, ArduPlane `AIRSPEED_MAX`).
    pub airspeed_max_m_s: f32,
    /// Largest roll it flies, rad (PX4 `FW_R_LIM`, ArduPlane `ROLL_LIMIT_DEG`).
    pub roll_max_rad: f32,
}

impl Limits {
    /// PX4's defaults: 10 … 20 m/s, 50°.
    pub const PX4: Self =
        Self { airspeed_min_m_s: 10.0, airspeed_max_m_s: 20.0, roll_max_rad: 50.0 * PI / 180.0 };
    /// ArduPlane's defaults: 9 … 22 m/s, 45°.
    pub const ARDUPLANE: Self =
        Self { airspeed_min_m_s: 9.0, airspeed_max_m_s: 22.0, roll_max_rad: 45.0 * PI / 180.0 };

    /// The defaults of `kind`.
    pub const fn of(kind: Kind) -> Self {
        match kind {
            Kind::Px4 => Self::PX4,
            Kind::ArduPlane => Self::ARDUPLANE,
        }
    }
}

/// Why a setpoint could not be made. Nothing is sent and the stream is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A state or control component is NaN or infinite, or the speed is not positive.
    BadInput,
    /// The limits are not finite, inverted, or the roll limit is outside (0, π/2).
    BadLimits,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::BadInput => "autopilot setpoint: state or control not finite, or speed not positive",
            Self::BadLimits => {
                "autopilot setpoint: limits not finite, inverted or roll limit outside (0, 90) degrees"
            }
        })
    }
}

impl core::error::Error for Error {}

/// The control as fixed-wing guidance, in the autopilot's conventions and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guidance {
    /// Course over ground (the UAV's heading as a course).
    pub course: Course,
    /// Lateral acceleration, m/s², body FRD (positive right): `g·tan(roll)`.
    pub lateral_accel_m_s2: f32,
    /// Roll, rad, NED (positive right wing down).
    pub roll_rad: f32,
    /// Airspeed command, m/s.
    pub airspeed_m_s: f32,
    /// Roll or airspeed had to be clamped to the autopilot's limits.
    pub clamped: bool,
}

impl Guidance {
    /// The guidance for `control` flown from `state`, the speed command one tick (`dt_s`) ahead.
    ///
    /// # Errors
    /// [`Error`] for non-finite input, a speed ≤ 0 or impossible limits.
    pub fn new(state: &State, control: Control, dt_s: f32, limits: &Limits) -> Result<Self, Error> {
        let finite = state.speed_m_s.is_finite()
            && state.heading_rad.is_finite()
            && control.accel_m_s2.is_finite()
            && control.bank_rad.is_finite()
            && dt_s.is_finite();
        if !finite || state.speed_m_s <= 0.0 || dt_s < 0.0 {
            return Err(Error::BadInput);
        }
        let l = limits;
        let limits_ok = l.airspeed_min_m_s.is_finite()
            && l.airspeed_max_m_s.is_finite()
            && l.airspeed_min_m_s > 0.0
            && l.airspeed_min_m_s <= l.airspeed_max_m_s
            && l.roll_max_rad > 0.0
            && l.roll_max_rad < core::f32::consts::FRAC_PI_2;
        if !limits_ok {
            return Err(Error::BadLimits);
        }
        let roll = roll_from_bank_rad(control.bank_rad);
        let roll_rad = roll.clamp(-l.roll_max_rad, l.roll_max_rad);
        let speed = state.speed_m_s + control.accel_m_s2 * dt_s;
        let airspeed_m_s = speed.clamp(l.airspeed_min_m_s, l.airspeed_max_m_s);
        Ok(Self {
            course: Course::from_heading_rad(state.heading_rad),
            lateral_accel_m_s2: GRAVITY_M_S2 * math::tan(roll_rad),
            roll_rad,
            airspeed_m_s,
            clamped: roll_rad != roll || airspeed_m_s != speed,
        })
    }

    /// PX4's path setpoint through `position` (the UAV's, in the autopilot's local NED frame):
    /// velocity along the course, the lateral acceleration along its right-hand normal.
    pub fn px4_setpoint(
        &self,
        position: Ned,
        time_boot_ms: u32,
        target_system: u8,
    ) -> SetPositionTargetLocalNed {
        let (s, c) = math::sin_cos(self.course.rad());
        let (v, a) = (self.airspeed_m_s, self.lateral_accel_m_s2);
        SetPositionTargetLocalNed {
            time_boot_ms,
            target_system,
            target_component: COMP_ID_AUTOPILOT,
            coordinate_frame: MAV_FRAME_LOCAL_NED,
            type_mask: PX4_PATH_MASK,
            position,
            velocity: NedVelocity { north_m_s: v * c, east_m_s: v * s, down_m_s: 0.0 },
            // Right of the course (north, east) = (cos χ, sin χ) is (−sin χ, cos χ).
            acceleration: NedAcceleration { north_m_s2: -a * s, east_m_s2: a * c, down_m_s2: 0.0 },
            yaw: 0.0,
            yaw_rate: 0.0,
        }
    }

    /// ArduPlane's roll setpoint: `q` is roll about the course (pitch 0); only the roll is read.
    pub fn arduplane_setpoint(&self, time_boot_ms: u32, target_system: u8) -> SetAttitudeTarget {
        SetAttitudeTarget {
            time_boot_ms,
            target_system,
            target_component: COMP_ID_AUTOPILOT,
            type_mask: ARDUPLANE_ROLL_ONLY_MASK,
            q: quaternion_roll_yaw(self.roll_rad, self.course.rad()),
            body_roll_rate: 0.0,
            body_pitch_rate: 0.0,
            body_yaw_rate: 0.0,
            thrust: 0.0,
            thrust_body: [0.0; 3],
        }
    }

    /// `MAV_CMD_DO_CHANGE_SPEED`: airspeed (type 0) to the command, throttle unchanged (−1).
    pub fn change_speed(&self, target_system: u8) -> CommandLong {
        CommandLong {
            target_system,
            target_component: COMP_ID_AUTOPILOT,
            command: MAV_CMD_DO_CHANGE_SPEED,
            confirmation: 0,
            params: [0.0, self.airspeed_m_s, -1.0, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

/// The quaternion (w, x, y, z) of ZYX Euler angles roll, pitch 0, yaw: NED to body FRD.
pub fn quaternion_roll_yaw(roll_rad: f32, yaw_rad: f32) -> [f32; 4] {
    let (sr, cr) = math::sin_cos(0.5 * roll_rad);
    let (sy, cy) = math::sin_cos(0.5 * yaw_rad);
    [cr * cy, sr * cy, sr * sy, cr * sy]
}

/// Where frames go, with their send time (s, the caller's clock).
pub trait Sink {
    /// One frame.
    fn send(&mut self, t_s: f32, frame: &Frame);
}

/// How one UAV's companion talks to its autopilot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The autopilot.
    pub kind: Kind,
    /// Its limits.
    pub limits: Limits,
    /// The vehicle's MAVLink system id (shared by the autopilot and its companion).
    pub system_id: u8,
    /// Flight altitude above the local origin, m.
    pub altitude_m: f32,
    /// Where the map's origin lies in the autopilot's local NED frame (its EKF origin), m.
    pub map_origin_ned: Ned,
}

impl Config {
    /// `kind` with its default limits, system `system_id`, at `altitude_m`, the autopilot's
    /// local origin at the map's origin.
    pub const fn new(kind: Kind, system_id: u8, altitude_m: f32) -> Self {
        Self {
            kind,
            limits: Limits::of(kind),
            system_id,
            altitude_m,
            map_origin_ned: Ned { north_m: 0.0, east_m: 0.0, down_m: 0.0 },
        }
    }
}

/// One UAV's setpoint stream: the sequence, the heartbeat and the switch into the mode.
///
/// # Memory
/// About 50 bytes; no buffers (frames go straight to the sink).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stream {
    cfg: Config,
    sender: Sender,
    started_s: Option<f32>,
    next_heartbeat_s: f32,
    switched: bool,
    last_airspeed_m_s: Option<f32>,
    /// The last tick's first setpoint: what [`Stream::hold`] repeats.
    last: Option<(Guidance, Ned)>,
}

/// What one [`Stream::tick`] sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sent {
    /// The guidance streamed.
    pub guidance: Guidance,
    /// Setpoint frames.
    pub setpoints: u32,
    /// Frames in all.
    pub frames: u32,
    /// The mode switch went out this tick.
    pub switched: bool,
}

impl Stream {
    /// A stream for `cfg`; nothing is sent until the first tick.
    pub fn new(cfg: Config) -> Self {
        Self {
            cfg,
            sender: Sender::new(cfg.system_id, COMP_ID_ONBOARD_COMPUTER),
            started_s: None,
            next_heartbeat_s: f32::NEG_INFINITY,
            switched: false,
            last_airspeed_m_s: None,
            last: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// One control tick at `now_s` lasting `dt_s`: the setpoints for `control` from `state`,
    /// [`STREAM_HZ`] a second, with the heartbeat, speed command and mode switch when due.
    ///
    /// # Errors
    /// [`Error`] from [`Guidance::new`]; nothing is sent.
    ///
    /// # Panics
    /// Never.
    pub fn tick(
        &mut self,
        now_s: f32,
        dt_s: f32,
        state: &State,
        control: Control,
        sink: &mut dyn Sink,
    ) -> Result<Sent, Error> {
        let guidance = Guidance::new(state, control, dt_s, &self.cfg.limits)?;
        if !now_s.is_finite() || !state.position.is_finite() {
            return Err(Error::BadInput);
        }
        let started = *self.started_s.get_or_insert(now_s);
        let sys = self.cfg.system_id;
        let mut frames = self.heartbeat_if_due(now_s, sink);
        let mut emit = |t: f32, frame: Frame| {
            sink.send(t, &frame);
            frames += 1;
        };
        if self.last_airspeed_m_s.is_none_or(|v| (v - guidance.airspeed_m_s).abs() >= SPEED_STEP_M_S) {
            let f = self.sender.frame(&guidance.change_speed(sys));
            emit(now_s, f);
            self.last_airspeed_m_s = Some(guidance.airspeed_m_s);
        }
        let o = self.cfg.map_origin_ned;
        let position = Ned {
            north_m: o.north_m + state.position.y,
            east_m: o.east_m + state.position.x,
            down_m: o.down_m - self.cfg.altitude_m,
        };
        // At least one setpoint per tick; STREAM_HZ a second over longer ticks, up to the cap.
        let per_tick = (libm::ceilf(dt_s * STREAM_HZ as f32).max(1.0) as u32).min(MAX_SETPOINTS_PER_TICK);
        self.last = Some((guidance, position));
        let mut switched_now = false;
        for i in 0..per_tick {
            let t = now_s + i as f32 / STREAM_HZ as f32;
            let ms = (t.max(0.0) * 1000.0) as u32;
            let f = match self.cfg.kind {
                Kind::Px4 => self.sender.frame(&guidance.px4_setpoint(position, ms, sys)),
                Kind::ArduPlane => self.sender.frame(&guidance.arduplane_setpoint(ms, sys)),
            };
            emit(t, f);
            if i == 0 && !self.switched && now_s - started >= SWITCH_AFTER_S {
                let f = self.sender.frame(&self.set_mode());
                emit(t, f);
                self.switched = true;
                switched_now = true;
            }
        }
        Ok(Sent { guidance, setpoints: per_tick, frames, switched: switched_now })
    }

    /// With no fresh state (telemetry lost), the last tick's setpoint again at `now_s`, with a
    /// new sequence number and time (and the heartbeat when due): the autopilot keeps flying
    /// the last tick's arc, and PX4's offboard and ArduPlane's `GUID_TIMEOUT` stay satisfied.
    /// Returns the frames sent: none before the first tick, or when `now_s` is not finite.
    pub fn hold(&mut self, now_s: f32, sink: &mut dyn Sink) -> u32 {
        let Some((guidance, position)) = self.last else { return 0 };
        if !now_s.is_finite() {
            return 0;
        }
        let mut frames = self.heartbeat_if_due(now_s, sink);
        let sys = self.cfg.system_id;
        let ms = (now_s.max(0.0) * 1000.0) as u32;
        let f = match self.cfg.kind {
            Kind::Px4 => self.sender.frame(&guidance.px4_setpoint(position, ms, sys)),
            Kind::ArduPlane => self.sender.frame(&guidance.arduplane_setpoint(ms, sys)),
        };
        sink.send(now_s, &f);
        frames += 1;
        frames
    }

    /// `MAV_CMD_DO_SET_MODE` into the autopilot's own loiter (PX4 Hold, ArduPlane LOITER),
    /// which circles where it is without the companion: what a companion asks for when it can
    /// no longer guide. After it, [`Stream::tick`] asks for the external mode again only after
    /// [`Stream::rearm`].
    pub fn loiter(&mut self, now_s: f32, sink: &mut dyn Sink) {
        let (main, sub) = match self.cfg.kind {
            Kind::Px4 => (PX4_MAIN_MODE_AUTO, PX4_SUB_MODE_AUTO_LOITER),
            Kind::ArduPlane => (ARDUPLANE_MODE_LOITER, 0.0),
        };
        let f = self.sender.frame(&self.mode_command(main, sub));
        sink.send(now_s, &f);
    }

    /// Streams afresh: the next [`Stream::tick`] starts the [`SWITCH_AFTER_S`] count again and
    /// then asks for the external mode (after a [`Stream::loiter`], say). The sequence
    /// numbers go on.
    pub fn rearm(&mut self) {
        self.started_s = None;
        self.switched = false;
    }

    /// A heartbeat at `now_s` if one is due; the frames sent (0 or 1).
    fn heartbeat_if_due(&mut self, now_s: f32, sink: &mut dyn Sink) -> u32 {
        if now_s < self.next_heartbeat_s {
            return 0;
        }
        let hb = Heartbeat { mav_type: 18, autopilot: 8, base_mode: 0, custom_mode: 0, system_status: 4 };
        let f = self.sender.frame(&hb);
        sink.send(now_s, &f);
        self.next_heartbeat_s = now_s + 1.0;
        1
    }

    /// `MAV_CMD_DO_SET_MODE` into the mode that takes external setpoints.
    fn set_mode(&self) -> CommandLong {
        match self.cfg.kind {
            Kind::Px4 => self.mode_command(PX4_MAIN_MODE_OFFBOARD, 0.0),
            Kind::ArduPlane => self.mode_command(ARDUPLANE_MODE_GUIDED, 0.0),
        }
    }

    /// `MAV_CMD_DO_SET_MODE` into custom mode `main` (PX4's main mode, ArduPlane's mode
    /// number) and PX4 sub-mode `sub`.
    fn mode_command(&self, main: f32, sub: f32) -> CommandLong {
        CommandLong {
            target_system: self.cfg.system_id,
            target_component: COMP_ID_AUTOPILOT,
            command: MAV_CMD_DO_SET_MODE,
            confirmation: 0,
            params: [MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_6};

    fn state(heading_rad: f32, speed_m_s: f32) -> State {
        State { position: Vec2::new(1000.0, 2000.0), speed_m_s, heading_rad }
    }

    struct Collect(Vec<(f32, Vec<u8>)>);
    impl Sink for Collect {
        fn send(&mut self, t_s: f32, frame: &Frame) {
            self.0.push((t_s, frame.as_bytes().to_vec()));
        }
    }

    #[test]
    fn left_bank_is_negative_roll_and_leftward_acceleration() {
        // Heading north (course 0), 18 m/s, bank 30° left, accelerating 1 m/s² for 1 s.
        let g = Guidance::new(
            &state(FRAC_PI_2, 18.0),
            Control { accel_m_s2: 1.0, bank_rad: FRAC_PI_6 },
            1.0,
            &Limits::ARDUPLANE,
        )
        .unwrap();
        assert!(g.course.rad().abs() < 1e-6);
        assert!((g.roll_rad + FRAC_PI_6).abs() < 1e-6);
        // g·tan 30° = 5.6638 m/s², to the left (negative in FRD).
        assert!((g.lateral_accel_m_s2 + 5.6638).abs() < 1e-3, "{}", g.lateral_accel_m_s2);
        assert_eq!(g.airspeed_m_s, 19.0);
        assert!(!g.clamped);
        // PX4: velocity north, the acceleration to the left of north is west (−east).
        let sp = g.px4_setpoint(Ned { north_m: 2000.0, east_m: 1000.0, down_m: -200.0 }, 5, 3);
        assert!((sp.velocity.north_m_s - 19.0).abs() < 1e-5 && sp.velocity.east_m_s.abs() < 1e-5);
        assert!((sp.acceleration.east_m_s2 + 5.6638).abs() < 1e-3 && sp.acceleration.north_m_s2.abs() < 1e-5);
        // The path's curvature radius v²/a matches the UAV model's turn radius v²/(g tan φ).
        let r = sp.velocity.north_m_s.powi(2) / sp.acceleration.east_m_s2.abs();
        assert!((r - 19.0f32.powi(2) / (9.81 * FRAC_PI_6.tan())).abs() < 0.01);
    }

    #[test]
    fn heading_east_turning_right() {
        // Heading east = course 90°; bank −20° (right turn): acceleration points south.
        let g = Guidance::new(
            &state(0.0, 15.0),
            Control { accel_m_s2: 0.0, bank_rad: -0.349_066 },
            1.0,
            &Limits::PX4,
        )
        .unwrap();
        assert!((g.course.rad() - FRAC_PI_2).abs() < 1e-6);
        let sp = g.px4_setpoint(Ned::default(), 0, 1);
        assert!((sp.velocity.east_m_s - 15.0).abs() < 1e-5);
        // 9.81·tan 20° = 3.5706 m/s² to the south.
        assert!((sp.acceleration.north_m_s2 + 3.5706).abs() < 1e-3 && sp.acceleration.east_m_s2.abs() < 1e-5);
    }

    #[test]
    fn limits_clamp_roll_and_airspeed() {
        // The dissertation's 26 m/s top speed and 60° bank exceed PX4's defaults (20 m/s, 50°).
        let g =
            Guidance::new(&state(0.0, 26.0), Control { accel_m_s2: 5.0, bank_rad: 1.047 }, 1.0, &Limits::PX4)
                .unwrap();
        assert!(g.clamped);
        assert_eq!(g.airspeed_m_s, 20.0);
        assert!((g.roll_rad + 50f32.to_radians()).abs() < 1e-6);
        let slow = Guidance::new(
            &state(0.0, 9.5),
            Control { accel_m_s2: -5.0, bank_rad: 0.0 },
            1.0,
            &Limits::ARDUPLANE,
        )
        .unwrap();
        assert_eq!(slow.airspeed_m_s, 9.0);
        let bad = Guidance::new(&state(0.0, f32::NAN), Control::default(), 1.0, &Limits::PX4);
        assert_eq!(bad, Err(Error::BadInput));
        let inverted = Limits { airspeed_min_m_s: 30.0, ..Limits::PX4 };
        assert_eq!(
            Guidance::new(&state(0.0, 15.0), Control::default(), 1.0, &inverted),
            Err(Error::BadLimits)
        );
    }

    #[test]
    fn quaternion_has_the_roll_and_yaw_it_was_given() {
        for (roll, yaw) in [(0.3f32, 0.0f32), (-0.5, 1.2), (0.2, -2.9)] {
            let [w, x, y, z] = quaternion_roll_yaw(roll, yaw);
            // ZYX Euler angles back from the quaternion.
            let r = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
            let p = (2.0 * (w * y - z * x)).asin();
            let yw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
            assert!((r - roll).abs() < 1e-5 && p.abs() < 1e-5 && (yw - yaw).abs() < 1e-5, "{r} {p} {yw}");
            assert!((w * w + x * x + y * y + z * z - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn stream_rate_heartbeat_speed_and_switch() {
        let mut s = Stream::new(Config::new(Kind::Px4, 4, 200.0));
        let mut sink = Collect(Vec::new());
        let c = Control { accel_m_s2: 0.0, bank_rad: 0.1 };
        for k in 0..4 {
            let sent = s.tick(300.0 + k as f32, 1.0, &state(0.0, 16.0), c, &mut sink).unwrap();
            assert_eq!(sent.setpoints, STREAM_HZ);
            assert_eq!(sent.switched, k == 2, "tick {k}");
        }
        let ids: Vec<u32> = sink.0.iter().map(|(_, b)| u32::from_le_bytes([b[7], b[8], b[9], 0])).collect();
        // Tick 0: heartbeat, speed, 4 setpoints; ticks 1, 3: heartbeat, 4 setpoints;
        // tick 2: heartbeat, setpoint, mode switch, 3 setpoints (speed unchanged: sent once).
        let expected: Vec<u32> = [
            vec![0, 76, 84, 84, 84, 84],
            vec![0, 84, 84, 84, 84],
            vec![0, 84, 76, 84, 84, 84],
            vec![0, 84, 84, 84, 84],
        ]
        .concat();
        assert_eq!(ids, expected);
        // Setpoints at 4 Hz: 0.25 s apart, never a gap above 1/MIN_STREAM_HZ.
        let times: Vec<f32> = sink.0.iter().filter(|(_, b)| b[7] == 84).map(|(t, _)| *t).collect();
        for w in times.windows(2) {
            assert!(w[1] - w[0] <= 1.0 / MIN_STREAM_HZ && (w[1] - w[0] - 0.25).abs() < 1e-3);
        }
        // Sequence numbers count every frame, from the companion (191) of system 4.
        for (i, (_, b)) in sink.0.iter().enumerate() {
            assert_eq!((b[4], b[5], b[6]), (i as u8, 4, COMP_ID_ONBOARD_COMPUTER));
        }
        // The mode switch is PX4 offboard: DO_SET_MODE(1, 6, 0).
        let (_, sw) = sink.0.iter().find(|(_, b)| b[7] == 76 && b[10 + 28] == 176).unwrap();
        let param =
            |i: usize| f32::from_le_bytes([sw[10 + 4 * i], sw[11 + 4 * i], sw[12 + 4 * i], sw[13 + 4 * i]]);
        assert_eq!((param(0), param(1)), (1.0, 6.0));
    }

    #[test]
    fn a_refused_tick_sends_nothing() {
        let mut s = Stream::new(Config::new(Kind::ArduPlane, 1, 200.0));
        let mut sink = Collect(Vec::new());
        let before = s;
        let bad = Control { accel_m_s2: f32::INFINITY, bank_rad: 0.0 };
        assert_eq!(s.tick(300.0, 1.0, &state(0.0, 16.0), bad, &mut sink), Err(Error::BadInput));
        assert!(sink.0.is_empty());
        assert_eq!(s, before);
    }

    #[test]
    fn hold_repeats_the_last_setpoint_and_loiter_asks_for_the_autopilots_own_mode() {
        let mut s = Stream::new(Config::new(Kind::ArduPlane, 2, 200.0));
        let mut out = Collect(Vec::new());
        // Nothing to hold before the first tick.
        assert_eq!(s.hold(0.0, &mut out), 0);
        assert!(out.0.is_empty());
        let control = Control { accel_m_s2: 0.0, bank_rad: 0.2 };
        s.tick(10.0, 1.0, &state(0.3, 18.0), control, &mut out).unwrap();
        let last_setpoint = out.0.last().unwrap().1.clone();
        out.0.clear();
        // 1.5 s later: heartbeat due, then the same attitude target with a new sequence and time.
        assert_eq!(s.hold(11.5, &mut out), 2);
        let held = &out.0[1].1;
        assert_eq!(held[7], 82, "SET_ATTITUDE_TARGET");
        assert_ne!(held[4], last_setpoint[4], "a new sequence number");
        // Time (first 4 payload bytes) moved on; q and the mask (bytes 14.. of the payload) did not.
        assert_eq!(u32::from_le_bytes(held[10..14].try_into().unwrap()), 11_500);
        assert_eq!(held[14..14 + 16], last_setpoint[14..14 + 16]);
        out.0.clear();
        s.loiter(12.0, &mut out);
        let cmd = &out.0[0].1;
        assert_eq!(u32::from_le_bytes([cmd[7], cmd[8], cmd[9], 0]), 76, "COMMAND_LONG");
        let param = |k: usize| f32::from_le_bytes(cmd[10 + 4 * k..14 + 4 * k].try_into().unwrap());
        assert_eq!((param(0), param(1)), (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, ARDUPLANE_MODE_LOITER));
        // Rearmed: the external mode is asked for again after SWITCH_AFTER_S of stream.
        s.rearm();
        let switched: Vec<bool> = (0..4)
            .map(|k| s.tick(20.0 + k as f32, 1.0, &state(0.3, 18.0), control, &mut out).unwrap().switched)
            .collect();
        assert_eq!(switched, [false, false, true, false]);
    }
}
