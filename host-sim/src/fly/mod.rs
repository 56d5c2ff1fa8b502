//! `firetrack fly`: one UAV's flight computer as a live process on its companion computer.
//!
//! ```text
//!  autopilot ──MAVLink 2 (UDP / serial)──► telemetry ─┐
//!  camera ────detections (JSON lines)─────► newest frame├─► Tracker::step ─► setpoints ──► autopilot
//!  teammates ─datalink (UDP, sealed)──────► inbox ─────┘                 └─► message ───► teammates
//! ```
//!
//! - **Clock.** The autopilot's telemetry drives the ticks: each `LOCAL_POSITION_NED` whose
//!   `time_boot_ms` is a tick (`flight.uav.dt_s`) past the last tick's is one. In flight that
//!   is real time; under `sil` the simulator sends one sample a tick and waits for the answer
//!   (lockstep). Mission time is `--mission-time-s` at the first sample, then the autopilot's
//!   clock.
//! - **A tick** takes the latest state ([`telemetry`]), the newest camera frame taken since the
//!   last tick ([`detections`]; none is a dropout), every datalink message received since
//!   ([`team`]) and, on the first tick, the known front if a frame carried one. The tracker
//!   steps; its message goes to the teammates and its control to the autopilot through core's
//!   [`Stream`] (PX4 offboard or ArduPlane GUIDED, [`firetrack_core::autopilot`]).
//! - **Setpoints** go out at their send times (4 Hz over a 1 s tick); in lockstep a tick's
//!   frames go at once, in one datagram.
//! - **Loss of telemetry** ([`Failsafe`]): with no position sample for `hold_after_s` the
//!   companion holds the last setpoint (re-sent at the stream's rate, so the autopilot keeps
//!   the external mode and flies the last arc); after `loiter_after_s` it asks for the
//!   autopilot's own loiter (PX4 Hold, ArduPlane LOITER) and repeats that request each second.
//!   When samples come back it streams again; after a loiter request it asks for the
//!   external mode again once the stream has run for 2 s.
//! - **Stopping** (SIGINT, SIGTERM, or a failure) while guiding sends one loiter request, so
//!   the aircraft circles on its own instead of taking the autopilot's offboard-loss action.
//! - **Loss of the datalink** needs nothing here: the tracker drops a teammate whose last
//!   message is stale and flies on alone; its report counts what arrived and what was refused.

pub mod detections;
pub mod endpoint;
pub mod team;
pub mod telemetry;

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use firetrack_core::Vec2;
use firetrack_core::autopilot::{self, Sink, Stream};
use firetrack_core::camera::Footprint;
use firetrack_core::config::Config;
use firetrack_core::link::{FenceMessage, Key, WIRE_LEN};
use firetrack_core::mavlink::Frame as MavFrame;
use firetrack_core::tracker::{self, Member, TickInput, TickOutput};
use firetrack_core::uav::State;
use serde::Serialize;

use crate::sim::policy::{Pilot, Policy};
use crate::sim::{Observer, Tick, UavTick};

use detections::Frame;
use telemetry::{Telemetry, TelemetryCounts};

/// When the companion gives up on a silent autopilot link, s of wall time without a position
/// sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Failsafe {
    /// Hold the last setpoint from then on.
    pub hold_after_s: f64,
    /// Ask for the autopilot's loiter from then on.
    pub loiter_after_s: f64,
}

impl Failsafe {
    /// In flight: hold after 1 s (a tick and more; PX4 and ArduPilot stream positions at
    /// 4 Hz or faster), loiter after 3 s (ArduPlane's `GUID_TIMEOUT`).
    pub const FLIGHT: Self = Self { hold_after_s: 1.0, loiter_after_s: 3.0 };
    /// In lockstep the simulator's clock stands still between samples: only a simulator
    /// gone for good (30 s, then 60 s) is a loss.
    pub const LOCKSTEP: Self = Self { hold_after_s: 30.0, loiter_after_s: 60.0 };
}

/// Everything a flight computer needs to fly, from the scenario and the command line.
#[derive(Clone, Debug)]
pub struct Mission {
    /// The flight configuration.
    pub flight: Config,
    /// This UAV in its team.
    pub member: Member,
    /// The tracker's seed (its network's initialisation).
    pub seed: u64,
    /// The mission key.
    pub key: Key,
    /// No-fly zones, sealed and given to the tracker before the first tick.
    pub geofences: Vec<firetrack_core::cost::Obstacle>,
    /// The autopilot link.
    pub autopilot: autopilot::Config,
    /// Which of the autopilot's messages gives the position.
    pub position: telemetry::PositionSource,
    /// Mission time (s since ignition) of the first position sample.
    pub mission_time_s: f64,
    /// Lockstep (under `sil`): a tick's frames go at once.
    pub lockstep: bool,
    /// When the autopilot link counts as lost.
    pub failsafe: Failsafe,
}

/// The autopilot's envelope for an airframe's: the tracker plans within the airframe's
/// limits, so the autopilot must accept them (PX4 `FW_AIRSPD_MIN`/`FW_AIRSPD_MAX`/`FW_R_LIM`,
/// ArduPlane `AIRSPEED_MIN`/`AIRSPEED_MAX`/`ROLL_LIMIT_DEG`); its setpoints are clamped to
/// them.
pub fn autopilot_limits(airframe: &firetrack_core::uav::Limits) -> autopilot::Limits {
    autopilot::Limits {
        airspeed_min_m_s: airframe.speed_min_m_s,
        airspeed_max_m_s: airframe.speed_max_m_s,
        roll_max_rad: airframe.bank_max_rad,
    }
}

/// Mission time of a sample at `ms` on the autopilot's clock, the first having been at
/// `first_ms` and mission time `at_first_s`: what both `fly` and `sil`'s mirror compute.
pub fn mission_time_s(at_first_s: f64, first_ms: u32, ms: u32) -> f32 {
    (at_first_s + f64::from(ms.wrapping_sub(first_ms)) / 1000.0) as f32
}

/// Why `fly` stopped.
#[derive(Debug)]
pub enum Error {
    /// The tracker refused its configuration or the geofences.
    Setup(String),
    /// The tracker refused a tick's input (not the initial front: that is noted and dropped).
    Step {
        /// The mission time, s.
        t_s: f32,
        /// Why.
        source: tracker::Error,
    },
    /// The log could not be written.
    Log(String),
    /// A link failed (not a timeout).
    Io {
        /// Which link.
        link: &'static str,
        /// Why.
        source: std::io::Error,
    },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Setup(e) => write!(f, "the flight computer refused its setup: {e}"),
            Self::Step { t_s, source } => write!(f, "the tracker refused its input at t = {t_s} s: {source}"),
            Self::Log(e) => write!(f, "the log: {e}"),
            Self::Io { link, source } => write!(f, "the {link} link: {source}"),
        }
    }
}

impl std::error::Error for Error {}

/// What a `fly` run did: printed at exit, and what its tests check.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Ticks stepped.
    pub ticks: u64,
    /// Camera frames accepted.
    pub camera_frames: u64,
    /// Camera frames refused (malformed).
    pub camera_refused: u64,
    /// Ticks with no fresh camera frame (dropouts).
    pub camera_dropouts: u64,
    /// Frames sent to the autopilot.
    pub frames_sent: u64,
    /// Setpoints re-sent while holding.
    pub held_setpoints: u64,
    /// Loiter requests sent.
    pub loiter_requests: u64,
    /// Times the link came back after a hold or loiter.
    pub recoveries: u64,
    /// Datalink messages the tracker accepted.
    pub link_accepted: u64,
    /// Datalink messages the tracker refused (corrupt, forged, replayed, stale, unknown).
    pub link_refused: u64,
    /// The autopilot link.
    pub telemetry: TelemetryCounts,
    /// The datalink socket.
    pub team: team::TeamCounts,
}

/// Where the companion is with its autopilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkState {
    /// No sample yet.
    Waiting,
    /// Samples arriving: ticking.
    Tracking,
    /// Silent for `hold_after_s`: holding the last setpoint.
    Holding,
    /// Silent for `loiter_after_s`: loiter requested.
    Loitering,
}

/// Frames bound for the autopilot, each with its mission send time.
#[derive(Default)]
pub struct Outbox(pub Vec<(f32, Vec<u8>)>);

impl Outbox {
    /// Every frame, one after another: a lockstep tick's one datagram.
    pub fn datagram(&self) -> Vec<u8> {
        self.0.iter().flat_map(|(_, f)| f.iter().copied()).collect()
    }
}

impl Sink for Outbox {
    fn send(&mut self, t_s: f32, frame: &MavFrame) {
        self.0.push((t_s, frame.as_bytes().to_vec()));
    }
}

/// One UAV's flight computer and its autopilot stream, with no sockets: [`run`] feeds it.
pub struct Companion {
    mission: Mission,
    pilot: Pilot,
    stream: Stream,
    footprint: Footprint,
    telemetry: Telemetry,
    deframer: telemetry::Deframer,
    first_ms: Option<u32>,
    last_tick_ms: Option<u32>,
    dt_ms: u32,
    camera: Option<Frame>,
    known_front: Option<Vec<Vec<Vec2>>>,
    /// When the last position sample came (wall time).
    heard_at: Option<Instant>,
    state: LinkState,
    next_failsafe_frame: Option<Instant>,
    counts: Counts,
    notes: Vec<String>,
}

impl Companion {
    /// The flight computer for `mission`, geofences given.
    ///
    /// # Errors
    /// [`Error::Setup`] when the tracker refuses the configuration or the fences.
    pub fn new(mission: Mission) -> Result<Self, Error> {
        let pilot =
            Pilot::new(Policy::Firetrack, &mission.flight, &mission.key, mission.member, mission.seed)
                .map_err(|e| Error::Setup(e.to_string()))?;
        let footprint = mission.flight.camera.footprint().map_err(|e| Error::Setup(e.to_string()))?;
        let mut c = Self {
            stream: Stream::new(mission.autopilot),
            telemetry: Telemetry::new(mission.autopilot.system_id, mission.position),
            deframer: telemetry::Deframer::default(),
            dt_ms: ((f64::from(mission.flight.uav.dt_s) * 1000.0).round() as u32).max(1),
            pilot,
            footprint,
            first_ms: None,
            last_tick_ms: None,
            camera: None,
            known_front: None,
            heard_at: None,
            state: LinkState::Waiting,
            next_failsafe_frame: None,
            counts: Counts::default(),
            notes: Vec::new(),
            mission,
        };
        if !c.mission.geofences.is_empty() {
            let mut m = FenceMessage::new(1);
            for g in &c.mission.geofences {
                m.push(*g).map_err(|_| Error::Setup("more geofences than a fence message holds".into()))?;
            }
            c.pilot.receive_fences(&m.encode(&c.mission.key)).map_err(|e| Error::Setup(e.to_string()))?;
        }
        Ok(c)
    }

    /// One camera datagram or line.
    pub fn camera_bytes(&mut self, bytes: &[u8]) {
        match Frame::parse(bytes) {
            Ok(f) => {
                self.counts.camera_frames += 1;
                if self.known_front.is_none()
                    && let Some(k) = f.known_front()
                {
                    self.known_front = Some(k.to_vec());
                }
                // The newest image wins; one from the future waits in place of an older one.
                if self.camera.as_ref().is_none_or(|c| f.t_ms >= c.t_ms) {
                    self.camera = Some(f);
                }
            }
            Err(e) => {
                self.counts.camera_refused += 1;
                if self.counts.camera_refused <= 10 {
                    self.notes.push(format!("camera frame refused: {e}"));
                }
            }
        }
    }

    /// Bytes from the autopilot at wall time `now`. Returns the tick's position sample time
    /// when a tick is due (the caller drains the datalink, then calls [`Companion::tick`]).
    pub fn autopilot_bytes(&mut self, bytes: &[u8], now: Instant) -> Option<u32> {
        let (mut due, mut sampled) = (None, false);
        let (last, dt) = (self.last_tick_ms, self.dt_ms);
        telemetry::decode_into(&mut self.deframer, bytes, &mut self.telemetry, &mut |_, ms| {
            sampled = true;
            // A sample a tick or more after the last tick (and not from before it).
            if last.is_none_or(|l| ms.wrapping_sub(l) >= dt && ms.wrapping_sub(l) < u32::MAX / 2) {
                due = Some(ms);
            }
        });
        if sampled {
            self.heard_at = Some(now);
            if matches!(self.state, LinkState::Holding | LinkState::Loitering) {
                self.counts.recoveries += 1;
                // After a hold the autopilot never left the external mode; after a loiter
                // request it did, and is asked back once the stream has run again.
                if self.state == LinkState::Loitering {
                    self.stream.rearm();
                }
                self.notes.push("autopilot telemetry back: streaming again".into());
                self.state = LinkState::Tracking;
            }
        }
        due
    }

    /// One tick at sample time `ms`, with the datalink's `inbox`: the tracker steps, and
    /// `out` gets the setpoint frames. Returns the step's input state and output (for the
    /// log), or `None` when the state is not known yet (no airspeed).
    ///
    /// # Errors
    /// [`Error::Step`] when the tracker refuses the input.
    pub fn tick(
        &mut self,
        ms: u32,
        inbox: &[[u8; WIRE_LEN]],
        out: &mut Outbox,
        log: Option<&mut dyn Observer>,
    ) -> Result<Option<TickOutput>, Error> {
        let Some(state) = self.telemetry.state(self.mission.autopilot.map_origin_ned) else {
            return Ok(None);
        };
        let first = *self.first_ms.get_or_insert(ms);
        let now_s = mission_time_s(self.mission.mission_time_s, first, ms);
        let since = self.last_tick_ms;
        let fresh = self.camera.take_if(|c| c.t_ms <= ms && since.is_none_or(|s| c.t_ms > s));
        let lines = fresh.as_ref().map(Frame::lines).unwrap_or_default();
        let camera = fresh.as_ref().map(|f| f.camera(&lines));
        if camera.is_none() {
            self.counts.camera_dropouts += 1;
        }
        let known: Vec<&[Vec2]> =
            self.known_front.as_ref().map(|k| k.iter().map(Vec::as_slice).collect()).unwrap_or_default();
        let first_tick = since.is_none();
        let mut input = TickInput {
            now_s,
            state,
            camera,
            messages: inbox,
            initial_front: (first_tick && self.known_front.is_some()).then_some(known.as_slice()),
        };
        let mut result = self.pilot.step(&input);
        if let Err(tracker::Error::InitialFront(e)) = result {
            self.notes.push(format!("the known front was refused ({e}): starting with an empty map"));
            input.initial_front = None;
            result = self.pilot.step(&input);
        }
        let output = result.map_err(|source| Error::Step { t_s: now_s, source })?;
        self.last_tick_ms = Some(ms);
        self.counts.ticks += 1;
        // The tracker's counts run from its start.
        let link = output.report.link;
        self.counts.link_accepted = u64::from(link.accepted);
        self.counts.link_refused =
            u64::from(link.corrupt + link.bad_mac + link.stale + link.replayed + link.unknown_sender);
        let dt_s = self.mission.flight.uav.dt_s;
        // A control the autopilot's setpoint refuses (not finite) sends nothing this tick: the
        // autopilot keeps the last one, as it would over a lost frame.
        if self.stream.tick(now_s, dt_s, &state, output.control, out).is_err() {
            self.notes.push(format!("t = {now_s} s: no setpoint for a control the autopilot cannot take"));
        }
        if self.state == LinkState::Waiting {
            self.state = LinkState::Tracking;
        }
        if let Some(log) = log {
            self.log(log, now_s, &state, fresh.as_ref(), &lines, &output)?;
        }
        Ok(Some(output))
    }

    /// The failsafe at wall time `now`: frames to send when the autopilot has gone silent.
    pub fn idle(&mut self, now: Instant, out: &mut Outbox) {
        let Some(heard) = self.heard_at else { return };
        let t_s = self.last_tick_s();
        let silent_s = now.duration_since(heard).as_secs_f64();
        let f = self.mission.failsafe;
        let due = self.next_failsafe_frame.is_none_or(|t| now >= t);
        let mission_now = t_s + silent_s as f32;
        if silent_s >= f.loiter_after_s {
            if self.state != LinkState::Loitering {
                self.notes.push(format!("no autopilot telemetry for {silent_s:.1} s: asking for its loiter"));
                self.state = LinkState::Loitering;
            }
            if due {
                self.stream.loiter(mission_now, out);
                self.counts.loiter_requests += 1;
                self.next_failsafe_frame = Some(now + Duration::from_secs(1));
            }
        } else if silent_s >= f.hold_after_s {
            if self.state != LinkState::Holding {
                self.notes
                    .push(format!("no autopilot telemetry for {silent_s:.1} s: holding the last setpoint"));
                self.state = LinkState::Holding;
            }
            if due {
                let sent = self.stream.hold(mission_now, out);
                self.counts.held_setpoints += u64::from(sent > 0);
                self.next_failsafe_frame =
                    Some(now + Duration::from_secs_f64(1.0 / f64::from(autopilot::STREAM_HZ)));
            }
        } else {
            self.next_failsafe_frame = None;
        }
    }

    fn log(
        &self,
        log: &mut dyn Observer,
        now_s: f32,
        state: &State,
        frame: Option<&Frame>,
        lines: &[firetrack_core::map::Line<'_>],
        output: &TickOutput,
    ) -> Result<(), Error> {
        let truth = crate::sim::truth::Frame::default();
        let seen_points = lines.iter().map(|l| l.points.len()).sum();
        let uav = UavTick {
            id: usize::from(self.mission.member.id),
            state: *state,
            sensed: *state,
            camera_out: frame.is_none(),
            output: *output,
            within_limits: true,
            footprint: self.footprint.at(state).corners(),
            seen_points,
            computer: self.pilot.computer(),
        };
        let t_s = f64::from(now_s);
        log.tick(&Tick {
            t_s,
            index: self.counts.ticks - 1,
            frame: &truth,
            frame_changed: false,
            obstacles: &[],
            uavs: std::slice::from_ref(&uav),
            freshness: None,
            fire_in_view: seen_points > 0,
            min_separation_m: None,
            no_fire_in_view_s: 0.0,
        })
        .map_err(|e| Error::Log(e.to_string()))
    }

    /// Mission time of the last tick (the mission's start before the first).
    fn last_tick_s(&self) -> f32 {
        match (self.first_ms, self.last_tick_ms) {
            (Some(first), Some(last)) => mission_time_s(self.mission.mission_time_s, first, last),
            _ => self.mission.mission_time_s as f32,
        }
    }

    /// Where it is with its autopilot.
    pub fn link_state(&self) -> LinkState {
        self.state
    }

    /// What it did so far.
    pub fn counts(&self) -> Counts {
        Counts { telemetry: self.telemetry.counts(), ..self.counts }
    }

    /// Notes since the last call (refused frames, failsafe transitions), for the operator.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }

    /// The flight computer.
    pub fn pilot(&self) -> &Pilot {
        &self.pilot
    }
}

/// The open links of one `fly` process.
pub struct Links {
    /// To the autopilot.
    pub autopilot: endpoint::Link,
    /// From the camera's detector.
    pub camera: endpoint::Link,
    /// The team's datalink.
    pub team: team::Team,
}

/// Flies until `stop()` says so: reads the autopilot (waiting at most [`endpoint::POLL`]),
/// takes the camera's frames and the datalink's messages, ticks, and sends.
///
/// # Errors
/// [`Error`]: a link failing, or the tracker refusing a tick.
pub fn run(
    companion: &mut Companion,
    links: &mut Links,
    log: Option<&mut dyn Observer>,
    stop: &dyn Fn() -> bool,
    notes: &mut dyn FnMut(&str),
) -> Result<(), Error> {
    let result = fly_until(companion, links, log, stop, notes);
    companion.counts.team = links.team.counts();
    // Stopped (SIGINT, or a failure) while guiding: leave the aircraft loitering on its own
    // rather than to the autopilot's offboard-loss action.
    if companion.state != LinkState::Waiting {
        let mut out = Outbox::default();
        let t_s = companion.last_tick_s();
        companion.stream.loiter(t_s, &mut out);
        companion.counts.loiter_requests += 1;
        for (_, f) in &out.0 {
            if links.autopilot.send(f).is_ok() {
                companion.counts.frames_sent += 1;
            }
        }
    }
    result
}

fn fly_until(
    companion: &mut Companion,
    links: &mut Links,
    mut log: Option<&mut dyn Observer>,
    stop: &dyn Fn() -> bool,
    notes: &mut dyn FnMut(&str),
) -> Result<(), Error> {
    let io = |link: &'static str| move |source| Error::Io { link, source };
    let mut buf = vec![0u8; 65_536];
    let mut inbox = Vec::new();
    let mut pending: VecDeque<(Instant, Vec<u8>)> = VecDeque::new();
    let lockstep = companion.mission.lockstep;
    while !stop() {
        // The camera first: a frame taken for the coming tick is there before its sample.
        take_camera(companion, &mut links.camera, &mut buf).map_err(io("camera"))?;
        let n = links.autopilot.read(&mut buf).map_err(io("autopilot"))?;
        let now = Instant::now();
        let mut out = Outbox::default();
        if n > 0
            && let Some(ms) = companion.autopilot_bytes(&buf[..n], now)
        {
            // Everything a camera or a teammate sent before this sample is queued by now.
            take_camera(companion, &mut links.camera, &mut buf).map_err(io("camera"))?;
            links.team.drain(&mut inbox);
            let log: Option<&mut dyn Observer> = match log {
                Some(ref mut l) => Some(&mut **l),
                None => None,
            };
            if let Some(output) = companion.tick(ms, &inbox, &mut out, log)? {
                links.team.send(&output.message);
            }
        }
        companion.idle(now, &mut out);
        if lockstep {
            let all = out.datagram();
            if !all.is_empty() {
                links.autopilot.send(&all).map_err(io("autopilot"))?;
                companion.counts.frames_sent += out.0.len() as u64;
            }
        } else {
            let t0 = out.0.first().map(|f| f.0);
            for (t, f) in out.0 {
                let after = t0.map_or(0.0, |t0| f64::from(t - t0).max(0.0));
                pending.push_back((now + Duration::from_secs_f64(after), f));
            }
        }
        while pending.front().is_some_and(|(due, _)| *due <= Instant::now()) {
            if let Some((_, f)) = pending.pop_front() {
                links.autopilot.send(&f).map_err(io("autopilot"))?;
                companion.counts.frames_sent += 1;
            }
        }
        for n in companion.take_notes() {
            notes(&n);
        }
    }
    Ok(())
}

/// Every camera datagram waiting, each line of it a frame, into `companion`.
fn take_camera(
    companion: &mut Companion,
    camera: &mut endpoint::Link,
    buf: &mut [u8],
) -> std::io::Result<()> {
    loop {
        let n = camera.read(buf)?;
        if n == 0 {
            return Ok(());
        }
        for line in buf[..n].split(|&b| b == b'\n').filter(|l| !l.iter().all(u8::is_ascii_whitespace)) {
            companion.camera_bytes(line);
        }
    }
}
