//! The flight-computer facade: one [`Tracker`] per UAV, one [`Tracker::step`] per control tick.
//!
//! What a flight computer receives comes in through [`TickInput`]; what it would send goes out
//! in [`TickOutput`]. One step, in the order of docs/architecture.md's data flow:
//!
//! 1. validate the input (non-finite or out-of-envelope values → [`Error`], state untouched);
//!    decode teammates' datalink messages, dropping and counting corrupt, unauthenticated,
//!    unknown-sender, replayed or stale ones ([`LinkCounts`]);
//! 2. fold the UAV's own observations and its teammates' into the belief map;
//! 3. one predictor step (history every Δk, retraining when due, a bounded slice of training),
//!    then every Δk advance the unobserved points with the flying network, and resample;
//! 4. VFL-FE when the map holds more than the trigger: the planning targets;
//! 5. mode: obstacle reflex (an obstacle newly in the footprint), nearest-target (no UAV of the
//!    team has a target in its footprint, Algorithm 2) or tracking (Algorithm 1);
//! 6. plan over the horizon, warm-started; fly its first control;
//! 7. the message to broadcast: own state, plan, and the fire line seen this tick.
//!
//! After validation nothing fails: an internal problem (a planner that found no finite cost,
//! a map that had to be reduced) degrades the step and says so in [`Report`], and a control
//! within the limits is always returned.
//!
//! Geofences — no-fly polygons a ground station knows before flight, as PX4 and ArduPilot
//! fences — are held apart from the obstacles the camera has seen: set before the mission with
//! [`Tracker::set_geofences`] or over the datalink with [`Tracker::receive_fences`], never
//! forgotten by the camera's logic and never evicted by a new sighting. The cost and the
//! obstacle guard see both together; only the camera's sightings trigger the reflex.
//!
//! Teammates fly the same airframe and camera: a teammate's footprint is this UAV's footprint
//! placed at the teammate's broadcast state.

use core::mem::MaybeUninit;

use crate::camera::{Footprint, View};
use crate::config::Config;
use crate::cost::{self, MAX_OBSTACLES, Obstacle, Target};
use crate::geometry::Vec2;
use crate::link::{self, FenceMessage, Message, WIRE_LEN};
use crate::map::{self, Forecast, Ground, Line, Map, Persistence};
use crate::math;
use crate::plan::{self, Plan, Planner};
use crate::predict::{self, Forecaster, Predictor};
use crate::reduce;
use crate::reflex;
use crate::uav::{self, Control, GRAVITY_M_S2, Model, State};

mod decide;
mod obstacles;
use decide::Decision;
use obstacles::ObstacleMemory;

/// Teammates' messages older than this are stale, ms.
pub const MESSAGE_MAX_AGE_MS: u32 = 5_000;
/// A teammate silent this long is forgotten (it failed, or is out of range), ms: else its last
/// message would keep its footprint seeing and its position closest to its zone for ever, and
/// nobody would relocate to cover for it. Thirty lost messages in a row at a 20 % drop rate
/// happen once in 10²¹ ticks, so a lossy link does not make a flying teammate vanish.
pub const MATE_SILENT_MS: u32 = 30_000;
/// Farthest from the local frame's origin a position given to [`Tracker::step`] may lie, m
/// (each coordinate): far beyond any mission area (`map.width_m` ≤ 30 km), near enough that
/// every distance, squared distance and propagated state stays finite in `f32` (a position of
/// 3e38 m is finite, and one step of flight from it is not).
pub const MAX_COORDINATE_M: f32 = 1.0e7;
/// Largest heading magnitude [`Tracker::step`] accepts, rad: an unwrapped heading of a
/// whole day's flight, and far inside the range where `math::sin_cos` reduces its argument
/// exactly (at 1e30 rad it returns nonsense, and the UAV would be flown to infinity).
pub const MAX_HEADING_RAD: f32 = 1.0e4;
/// Obstacles the camera has seen that the tracker remembers at once; a new sighting beyond
/// them drops the oldest.
pub const MAX_REMEMBERED: usize = 4;
/// Geofences the tracker holds (the most a [`FenceMessage`] carries).
pub use crate::link::MAX_GEOFENCES;
// The cost evaluates the remembered obstacles and the geofences together.
const _: () = assert!(MAX_REMEMBERED + MAX_GEOFENCES <= MAX_OBSTACLES, "the cost has no slot for them all");
/// Most zones the zone weights distinguish; points of later zones weigh `wγ`.
pub const MAX_ZONES: usize = 64;
/// Sample-gradient evaluations of retraining per tick: a tick with a slice costs ≈ 2.4 M more
/// instructions on the M4F (median 4.45 M against 2.05 M, the firmware's replay), so a tick
/// stays far inside the 20 M budget; a 3000-gradient retraining spreads over 47 ticks.
pub const TRAIN_BUDGET: u32 = 64;

/// What the UAV's sensors and radio give the flight computer this tick.
#[derive(Clone, Copy, Debug)]
pub struct TickInput<'a> {
    /// Time since ignition, s (non-decreasing); resolved well enough up to
    /// [`crate::time::MAX_MISSION_S`].
    pub now_s: f32,
    /// The UAV's own state (navigation solution).
    pub state: State,
    /// The camera's frame; `None` in a camera dropout, which tells nothing about the
    /// footprint: the belief and the remembered obstacles stay as they were.
    pub camera: Option<CameraFrame<'a>>,
    /// Raw datalink messages received since the last tick.
    pub messages: &'a [[u8; WIRE_LEN]],
    /// The known front to start from (the dissertation assumes the first 300 s are known);
    /// given once, on the first tick.
    pub initial_front: Option<&'a [&'a [Vec2]]>,
}

/// What the camera saw in the footprint this tick: all of it. A frame with no fire line says
/// the footprint holds no fire line: the belief's line through it goes round it, on the side
/// its `ground` says.
#[derive(Clone, Copy, Debug, Default)]
pub struct CameraFrame<'a> {
    /// Fire lines traced in the footprint, counter-clockwise.
    pub seen: &'a [Line<'a>],
    /// Obstacle polygons in the footprint.
    pub obstacles: &'a [Obstacle],
    /// With no fire line in the footprint: whether its ground has burned (the fire line lies
    /// beyond it) or not (the fire has not reached it). Ignored when `seen` holds a line.
    pub ground: Ground,
}

impl CameraFrame<'_> {
    /// A frame with neither fire nor obstacles in the footprint, over unburned ground.
    pub const CLEAR: Self = CameraFrame { seen: &[], obstacles: &[], ground: Ground::Unburned };
}

/// How the control was chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Tracking the fire line (Algorithm 1).
    #[default]
    Track,
    /// No UAV of the team sees fire: flying to the nearest predicted point (Algorithm 2).
    Nearest,
    /// A zone nobody has seen for `cost.relocate_after_s`, and this UAV is the team's nearest
    /// to it: flying to its nearest predicted point.
    Relocate,
    /// An obstacle entered the footprint: the local reflex.
    Reflex,
    /// The map is empty: the search pattern ([`Search`]); or planning failed: straight and
    /// level, holding speed.
    Hold,
}

/// Where a UAV whose map is empty looks for fire: a spiral about the centre of the belief it
/// last held (the mission area's centre if it never held one), counter-clockwise, starting at
/// two turn radii (at the bank limit and the middle of the speed envelope) or one footprint
/// width if wider, and widening by one footprint width a lap, so that each lap sweeps the
/// ground next to the last; past 45 % of the mission area's shorter side it starts again. It
/// turns away from a teammate closer than twice the collision term's start
/// (`cost.safe_distance_m` + `cost.separation_margin_m`), more the closer. The UAV flies at the
/// middle of its speed envelope; the obstacle guard holds over it as over every control. Without it a UAV that lost its belief (a camera too noisy for the map, a
/// fire out of sight) flew straight and level out of the area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Search {
    /// The spiral's centre, m.
    pub centre: Vec2,
    /// Angle swept about the centre since the spiral began, rad.
    pub swept_rad: f32,
    /// The UAV's offset from the centre at the last tick.
    last_offset: Vec2,
}

/// How far ahead the search steers back onto its spiral, m: the distance over which a radial
/// error is halved.
const SEARCH_LOOKAHEAD_M: f32 = 200.0;

/// Datalink accounting, cumulative. A received message is checked in this order and counted
/// once, under the first check it fails: decoding with the checksum (`corrupt`), the tag under
/// the mission key (`bad_mac`), the sender (`unknown_sender`), the replay window (`replayed`),
/// the time (`stale`). Only an authenticated message reaches the last three, so they count what
/// a key holder sent, and a forgery can never move a sender's replay window.
///
/// A ground station's fence message ([`Tracker::receive_fences`]) is counted in the same
/// classes: `corrupt` (decoding, or a fence the tracker refuses), `bad_mac`, `replayed` (a
/// sequence not above the last accepted fence message's), `accepted`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct LinkCounts {
    /// Messages accepted.
    pub accepted: u32,
    /// Dropped: failed to decode (length, magic, version, checksum; or, from a key holder,
    /// counts, line ends, non-finite numbers).
    pub corrupt: u32,
    /// Dropped: intact, but its tag does not hold under the mission key (forged, or another
    /// mission's).
    pub bad_mac: u32,
    /// Dropped: older than [`MESSAGE_MAX_AGE_MS`] or more than 1 s from the future.
    pub stale: u32,
    /// Dropped: not newer than the last accepted one from that sender — an earlier time, or
    /// the same time and a sequence not above it.
    pub replayed: u32,
    /// Dropped: sender id is this UAV's or beyond the team.
    pub unknown_sender: u32,
}

impl LinkCounts {
    /// Adds `other`'s counts to these (a team's total).
    pub fn add(&mut self, other: &Self) {
        self.accepted += other.accepted;
        self.corrupt += other.corrupt;
        self.bad_mac += other.bad_mac;
        self.stale += other.stale;
        self.replayed += other.replayed;
        self.unknown_sender += other.unknown_sender;
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// How the control was chosen.
    pub mode: Mode,
    /// Points in the belief map.
    pub map_points: u32,
    /// Targets planned against.
    pub targets: u32,
    /// VFL-FE ran this tick.
    pub reduced: bool,
    /// The map was thinned, coarsened, or refused part of an observation this tick.
    pub map_degraded: bool,
    /// This tick's folds (own footprint and teammates'), summed: what was spliced, updated,
    /// refused or dropped.
    pub folds: map::FoldReport,
    /// The predictor's step.
    pub predictor: Option<predict::StepReport>,
    /// The map's advance by the predictor (every Δk; `None` on other ticks): points moved
    /// and held, rings that merged because their fires met, merges refused.
    pub advance: Option<map::AdvanceReport>,
    /// Lines seen this tick that the broadcast had no slot or room for (more than
    /// [`link::OBS_LINES`]): teammates do not get them.
    pub lines_not_broadcast: u8,
    /// The planner's status (`None` when the planner did not run: the reflex's reaction, the
    /// search, no finite cost). When the obstacle guard overrides a plan, the planner ran and
    /// this is its status.
    pub plan: Option<plan::Status>,
    /// What the cost preparation approximated.
    pub coverage: cost::Coverage,
    /// Datalink accounting so far.
    pub link: LinkCounts,
    /// Obstacles remembered (the camera's).
    pub obstacles: u8,
    /// Obstacles forgotten since the start because a newer sighting needed the slot (more
    /// than [`MAX_REMEMBERED`] at once).
    pub obstacles_forgotten: u32,
    /// Geofences held.
    pub geofences: u8,
}

/// What the flight computer sends out this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickOutput {
    /// The control to fly now (within the limits).
    pub control: Control,
    /// The planned trajectory (one stage in reflex and hold).
    pub plan: Plan,
    /// What the step did.
    pub report: Report,
    /// The datalink message to broadcast.
    pub message: [u8; WIRE_LEN],
}

/// Why a step was refused. The tracker is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// `now_s` is not finite, or earlier than the previous step's.
    Time,
    /// The UAV state is not finite, its position beyond [`MAX_COORDINATE_M`], its heading
    /// beyond [`MAX_HEADING_RAD`], or its speed outside the envelope.
    State,
    /// A seen fire point (or initial front point) is not finite or beyond [`MAX_COORDINATE_M`].
    Observation,
    /// An obstacle has fewer than 3 or more than the supported vertices, or one that is not
    /// finite or beyond [`MAX_COORDINATE_M`].
    Obstacle,
    /// The initial front was refused by the map.
    InitialFront(map::Error),
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Time => f.write_str("tracker: time is not finite or went backwards"),
            Self::State => f.write_str(
                "tracker: UAV state is not finite, beyond ±1e7 m or ±1e4 rad, or outside the speed limits",
            ),
            Self::Observation => {
                f.write_str("tracker: an observed fire point is not finite or beyond ±1e7 m")
            }
            Self::Obstacle => f.write_str("tracker: an obstacle polygon is malformed"),
            Self::InitialFront(e) => write!(f, "tracker: initial front refused: {e}"),
        }
    }
}

impl core::error::Error for Error {}

/// Why a set of geofences was refused. The tracker is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FenceError {
    /// More than [`MAX_GEOFENCES`] fences.
    TooMany,
    /// A fence has fewer than 3 or more than the supported vertices, or one that is not
    /// finite or beyond [`MAX_COORDINATE_M`].
    Malformed,
    /// The fence message failed to decode (its length, magic, version, checksum, tag or
    /// content).
    Link(link::DecodeError),
    /// The fence message's sequence is not above the last accepted one's.
    Replayed,
}

impl core::fmt::Display for FenceError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooMany => write!(f, "tracker: more than {MAX_GEOFENCES} geofences"),
            Self::Malformed => f.write_str("tracker: a geofence polygon is malformed"),
            Self::Link(e) => write!(f, "tracker: fence message refused: {e}"),
            Self::Replayed => f.write_str("tracker: fence message is not newer than the last accepted"),
        }
    }
}

impl core::error::Error for FenceError {}

/// What [`Tracker::update_belief`] did.
struct Belief {
    map_degraded: bool,
    folds: map::FoldReport,
    predictor: Option<predict::StepReport>,
    advance: Option<map::AdvanceReport>,
}

#[derive(Clone, Copy, Debug)]
struct Mate {
    last: Option<Message>,
}

/// One UAV's flight computer: belief map, predictor, planner, team state.
///
/// # Memory
/// `POINTS` fire points (map, predictor history and the planning targets) and `TEAM` teammate
/// slots, all inline: 186 280 bytes for the defaults on a 32-bit board (at most 184 KiB,
/// asserted at compile time), of which [`MAX_REMEMBERED`] remembered obstacles and
/// [`MAX_GEOFENCES`] geofences take 68 bytes each. On a board, build it in a `static` with
/// [`Tracker::new_in`]: a tick then needs about 37 KiB of stack.
pub struct Tracker<const POINTS: usize = 1024, const TEAM: usize = 3> {
    cfg: Config,
    key: link::Key,
    id: u8,
    team_size: u8,
    model: Model,
    footprint: Footprint,
    map: Map<POINTS>,
    /// As many training pairs as map points; 11 history snapshots, the ΔK/Δk + 1 the
    /// defaults need.
    predictor: Predictor<POINTS, 11, POINTS>,
    planner: Planner,
    mates: [Mate; TEAM],
    obstacles: ObstacleMemory,
    geofences: heapless::Vec<Obstacle, MAX_GEOFENCES>,
    /// The last accepted fence message's sequence.
    fence_sequence: Option<u32>,
    /// The guard's manoeuvre being flown, from the next tick on.
    escape: Option<reflex::Manoeuvre>,
    /// The search being flown while the map is empty.
    search: Option<Search>,
    /// Centre of the last non-empty belief's planning targets.
    last_belief_centre: Option<Vec2>,
    targets: [Target; POINTS],
    sequence: u32,
    last_now_s: f32,
    advanced_at_s: f32,
    link: LinkCounts,
}

/// The capacities for a board with 128 KiB of SRAM (an STM32F405's, the stack in its CCM):
/// 512 fire points and training pairs, a team of 3. 113 576 bytes on a 32-bit board.
pub type CompactTracker = Tracker<512, 3>;

// Each preset on the 32-bit flight boards: growing one past its bound is a change of the
// README's memory figures, to be made there too.
#[cfg(target_pointer_width = "32")]
const _: () = {
    assert!(core::mem::size_of::<Tracker>() <= 184 * 1024, "the default tracker outgrew 184 KiB");
    assert!(core::mem::size_of::<CompactTracker>() <= 112 * 1024, "the compact tracker outgrew 112 KiB");
};

/// Who a flight computer is in its mission's team: named fields, so that the two numbers
/// cannot be swapped unnoticed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    /// This UAV's id, `0..team_size`.
    pub id: u8,
    /// UAVs in the mission (`1..=TEAM`): a message from an id at or beyond it is from an
    /// unknown sender, even sealed under the mission key.
    pub team_size: u8,
}

impl<const POINTS: usize, const TEAM: usize> Tracker<POINTS, TEAM> {
    /// A tracker for team member `member` of a mission whose messages are sealed under `key`,
    /// with a predictor seeded by `seed`. The team is ids `0..member.team_size`; `TEAM` is
    /// only the capacity.
    ///
    /// The tracker is returned by value, so it passes through the stack: on a flight board
    /// build it in static storage with [`Tracker::new_in`].
    ///
    /// # Errors
    /// [`crate::Error::Config`] for an invalid configuration, a team size beyond `1..=TEAM`
    /// or an id beyond the team.
    pub fn new(cfg: &Config, key: &link::Key, member: Member, seed: u64) -> Result<Self, crate::Error> {
        crate::in_place::by_value(|slot| Self::new_in(slot, cfg, key, member, seed))
    }

    /// [`Tracker::new`] built in place in `slot` (a `static`, say): no tracker-sized value
    /// passes through the stack. The map and the predictor are built in place too; the
    /// other parts are a few kilobytes each.
    ///
    /// # Errors
    /// As [`Tracker::new`]; `slot` then holds no tracker to use (the configuration is
    /// checked whole first, so a refusal has written nothing).
    #[allow(unsafe_code)]
    pub fn new_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        cfg: &Config,
        key: &link::Key,
        member: Member,
        seed: u64,
    ) -> Result<&'s mut Self, crate::Error> {
        const { assert!(TEAM >= 1 && TEAM <= 8, "a team has 1 to 8 UAVs") };
        cfg.validate()?;
        let Member { id, team_size } = member;
        crate::validate::require(
            "team size",
            (1..=TEAM).contains(&usize::from(team_size)),
            crate::validate::Problem::OutOfRange("[1, TEAM]"),
        )?;
        crate::validate::require(
            "team id",
            id < team_size,
            crate::validate::Problem::OutOfRange("[0, team size)"),
        )?;
        let model = Model::new(cfg.uav.limits, cfg.uav.dt_s)?;
        let footprint = cfg.camera.footprint()?;
        let p = slot.as_mut_ptr();
        // SAFETY: `p` is valid for writes and aligned (it comes from a `&mut MaybeUninit`).
        // Each field is written once through a raw place, which makes no reference to the
        // uninitialised struct, the map and the predictor by their own `new_in` on their
        // field's storage (nothing else uses it meanwhile); the exhaustive pattern below
        // names every field, so a new one cannot be left out unnoticed.
        unsafe {
            Map::new_in(crate::in_place::slot_of(&raw mut (*p).map), &cfg.map)?;
            Predictor::new_in(
                crate::in_place::slot_of(&raw mut (*p).predictor),
                &cfg.predictor,
                &cfg.map,
                seed,
            )?;
            (&raw mut (*p).cfg).write(cfg.clone());
            (&raw mut (*p).key).write(key.clone());
            (&raw mut (*p).id).write(id);
            (&raw mut (*p).team_size).write(team_size);
            (&raw mut (*p).model).write(model);
            (&raw mut (*p).footprint).write(footprint);
            (&raw mut (*p).planner).write(Planner::new(cfg.planner));
            (&raw mut (*p).mates).write([Mate { last: None }; TEAM]);
            (&raw mut (*p).obstacles).write(ObstacleMemory::new());
            (&raw mut (*p).geofences).write(heapless::Vec::new());
            (&raw mut (*p).fence_sequence).write(None);
            (&raw mut (*p).escape).write(None);
            (&raw mut (*p).search).write(None);
            (&raw mut (*p).last_belief_centre).write(None);
            (&raw mut (*p).targets).write([Target::BLANK; POINTS]);
            (&raw mut (*p).sequence).write(0);
            (&raw mut (*p).last_now_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).advanced_at_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).link).write(LinkCounts::default());
        }
        let _every_field_written = |t: &Self| {
            let Self {
                cfg: _,
                key: _,
                id: _,
                team_size: _,
                model: _,
                footprint: _,
                map: _,
                predictor: _,
                planner: _,
                mates: _,
                obstacles: _,
                geofences: _,
                fence_sequence: _,
                escape: _,
                search: _,
                last_belief_centre: _,
                targets: _,
                sequence: _,
                last_now_s: _,
                advanced_at_s: _,
                link: _,
            } = t;
        };
        // SAFETY: every field was written above.
        Ok(unsafe { slot.assume_init_mut() })
    }

    /// The belief map.
    pub fn map(&self) -> &Map<POINTS> {
        &self.map
    }

    /// The predictor.
    pub fn predictor(&self) -> &Predictor<POINTS, 11, POINTS> {
        &self.predictor
    }

    /// This UAV's team id.
    pub fn id(&self) -> u8 {
        self.id
    }

    /// The geofences held.
    pub fn geofences(&self) -> &[Obstacle] {
        &self.geofences
    }

    /// Replaces the geofences with `fences` (none: clears them), each checked as a camera's
    /// obstacle is. Fences given here do not move the fence messages' replay window.
    ///
    /// # Errors
    /// [`FenceError::TooMany`] beyond [`MAX_GEOFENCES`]; [`FenceError::Malformed`] for a
    /// polygon of fewer than 3 or more than the supported vertices, or with a vertex that is
    /// not finite or beyond [`MAX_COORDINATE_M`]. The tracker is then unchanged.
    ///
    /// # Panics
    /// Never.
    pub fn set_geofences(&mut self, fences: &[Obstacle]) -> Result<(), FenceError> {
        if !fences.iter().all(well_formed) {
            return Err(FenceError::Malformed);
        }
        self.geofences = heapless::Vec::from_slice(fences).map_err(|_| FenceError::TooMany)?;
        Ok(())
    }

    /// Takes a ground station's fence message: checks its checksum and tag under the mission
    /// key, refuses a sequence not above the last accepted one's (a replay, or an older set),
    /// then replaces the geofences. Counted in [`LinkCounts`] either way.
    ///
    /// The window does not survive a restart of the flight computer: the ground station sends
    /// its current set again, with a sequence above every one before.
    ///
    /// # Errors
    /// [`FenceError::Link`] for a message that does not decode or authenticate,
    /// [`FenceError::Malformed`] for a fence [`Tracker::set_geofences`] refuses,
    /// [`FenceError::Replayed`]. Nothing but the counts then changes.
    ///
    /// # Panics
    /// Never.
    pub fn receive_fences(&mut self, bytes: &[u8]) -> Result<(), FenceError> {
        let msg = match FenceMessage::decode(bytes, &self.key) {
            Ok(m) => m,
            Err(e) => {
                if e == link::DecodeError::Mac {
                    self.link.bad_mac += 1;
                } else {
                    self.link.corrupt += 1;
                }
                return Err(FenceError::Link(e));
            }
        };
        if self.fence_sequence.is_some_and(|last| msg.sequence <= last) {
            self.link.replayed += 1;
            return Err(FenceError::Replayed);
        }
        if let Err(e) = self.set_geofences(msg.fences()) {
            self.link.corrupt += 1;
            return Err(e);
        }
        self.fence_sequence = Some(msg.sequence);
        self.link.accepted += 1;
        Ok(())
    }

    /// One control tick.
    ///
    /// # Errors
    /// [`Error`] for invalid input; the tracker is then unchanged.
    ///
    /// # Panics
    /// Never.
    pub fn step(&mut self, input: &TickInput<'_>) -> Result<TickOutput, Error> {
        self.validate(input)?;
        if let Some(front) = input.initial_front {
            self.map.load_front(input.now_s, front).map_err(Error::InitialFront)?;
        }
        let now_ms = (input.now_s.max(0.0) * 1000.0) as u32;
        let view = self.footprint.at(&input.state);
        let Belief { map_degraded, folds, predictor, advance } =
            self.update_belief(input, &view, now_ms, None::<fn(&Map<POINTS>) -> Persistence>);

        // 4: planning targets.
        let (targets, reduced) = self.targets(input.now_s);

        // Obstacles: remember what the camera sees.
        let new_obstacle = self.obstacles.observe(&view, input.camera, &self.geofences);
        let seen_obstacles = input.camera.unwrap_or_default().obstacles;

        // 5–6: mode and plan.
        let decision = self.decide(&input.state, &view, targets, new_obstacle, seen_obstacles);
        let Decision { control, plan, mode, status, coverage } = decision;

        // 7: the broadcast.
        let (message, lines_not_broadcast) = self.message(now_ms, &input.state, &plan, input.camera);
        let report = Report {
            mode,
            map_points: self.map.len() as u32,
            targets: targets as u32,
            reduced,
            map_degraded,
            folds,
            predictor,
            advance,
            lines_not_broadcast,
            plan: status,
            coverage,
            link: self.link,
            obstacles: self.obstacles.remembered().len() as u8,
            obstacles_forgotten: self.obstacles.forgotten(),
            geofences: self.geofences.len() as u8,
        };
        Ok(TickOutput { control, plan, report, message })
    }

    /// Steps 1–3 of [`Tracker::step`] without the predictor: observations folded, the map
    /// advanced by persistence (an unobserved point stays where it was last seen) and
    /// resampled; nothing is planned or broadcast. A twin tracker given the same inputs holds
    /// the belief *without* prediction that the host scores the predictor against.
    ///
    /// # Errors
    /// As [`Tracker::step`]; the tracker is then unchanged.
    pub fn step_unpredicted(&mut self, input: &TickInput<'_>) -> Result<(), Error> {
        let span_s = self.cfg.predictor.span_s as f32;
        self.step_forecast(input, Some(|_: &Map<POINTS>| Persistence { span_s }))
    }

    /// Steps 1–3 of [`Tracker::step`] with the tracker's own predictor: observations folded,
    /// the predictor stepped, every Δk the unobserved points advanced and resampled; nothing
    /// is planned or broadcast. A twin tracker configured with `predictor.kind =
    /// extrapolation` and given the same inputs holds the belief that last-displacement
    /// extrapolation would have kept.
    ///
    /// # Errors
    /// As [`Tracker::step`]; the tracker is then unchanged.
    pub fn step_belief(&mut self, input: &TickInput<'_>) -> Result<(), Error> {
        self.step_forecast(input, None::<fn(&Map<POINTS>) -> Persistence>)
    }

    /// Steps 1–3 of [`Tracker::step`], nothing planned or broadcast: with `baseline`, the
    /// forecast it builds from the folded map (called only at an advance) in the predictor's
    /// place; without, the predictor.
    ///
    /// # Errors
    /// As [`Tracker::step`]; the tracker is then unchanged.
    fn step_forecast<F: Forecast>(
        &mut self,
        input: &TickInput<'_>,
        baseline: Option<impl FnOnce(&Map<POINTS>) -> F>,
    ) -> Result<(), Error> {
        self.validate(input)?;
        if let Some(front) = input.initial_front {
            self.map.load_front(input.now_s, front).map_err(Error::InitialFront)?;
        }
        let now_ms = (input.now_s.max(0.0) * 1000.0) as u32;
        self.update_belief(input, &self.footprint.at(&input.state), now_ms, baseline);
        Ok(())
    }

    /// Steps 1–3: teammates' messages, every observation into the map, then the predictor
    /// (or, given `baseline`, no predictor and the forecast it builds), the advance every Δk
    /// and resampling.
    fn update_belief<F: Forecast>(
        &mut self,
        input: &TickInput<'_>,
        view: &View,
        now_ms: u32,
        baseline: Option<impl FnOnce(&Map<POINTS>) -> F>,
    ) -> Belief {
        self.last_now_s = input.now_s;
        let mut map_degraded = false;
        let mut folds = map::FoldReport::default();

        // 1–2: teammates' messages, then every observation into the map.
        for bytes in input.messages {
            self.receive(bytes, now_ms);
        }
        for m in &mut self.mates {
            if m.last.is_some_and(|last| last.time_ms.saturating_add(MATE_SILENT_MS) < now_ms) {
                m.last = None;
            }
        }
        if let Some(frame) = input.camera {
            map_degraded |= self.fold(input.now_s, view, frame.seen, frame.ground, &mut folds);
        }
        for k in 0..TEAM {
            let Some(msg) = self.mates.get(k).and_then(|m| m.last) else { continue };
            if msg.time_ms.saturating_add(1500) < now_ms || usize::from(msg.sender) == usize::from(self.id) {
                continue; // only fresh observations (this tick's or the last one's)
            }
            let mate_view = self.footprint.at(&msg.state);
            let mut lines: heapless::Vec<Line<'_>, { link::OBS_LINES }> = heapless::Vec::new();
            for (points, closed) in msg.lines() {
                let pushed = lines.push(Line { points, closed });
                debug_assert!(pushed.is_ok(), "a decoded message holds at most OBS_LINES lines");
            }
            if msg.camera_frame {
                map_degraded |= self.fold(input.now_s, &mate_view, &lines, msg.ground, &mut folds);
            }
            // Fold each message's observations once.
            if let Some(slot) = self.mates.get_mut(k).and_then(|m| m.last.as_mut()) {
                slot.observed_len = 0;
                slot.lines_len = 0;
                slot.camera_frame = false;
            }
        }

        // 3: predictor, advance every Δk, resample.
        let predictor = if baseline.is_none() {
            self.predictor.step(input.now_s, &self.map, TRAIN_BUDGET).ok()
        } else {
            None
        };
        let dk = self.cfg.predictor.sample_interval_s as f32;
        let mut advance = None;
        if !self.map.is_empty() && input.now_s - self.advanced_at_s >= dk {
            // The map advances by one span per call; the flying network forecasts Δp ahead,
            // so each Δk call moves the unobserved points by the Δk share of it.
            let moved = match baseline {
                // Matched, so that the network's advance is compiled for it alone.
                None => match self.predictor.forecaster(input.now_s) {
                    Forecaster::Network(model) => self.map.advance(model, input.now_s),
                    Forecaster::Extrapolation(e) => self.map.advance(&e, input.now_s),
                },
                Some(build) => {
                    let forecast = build(&self.map);
                    self.map.advance(&forecast, input.now_s)
                }
            };
            advance = moved.ok();
            self.advanced_at_s = input.now_s;
            map_degraded |= self.map.resample().coarsened;
        }
        Belief { map_degraded, folds, predictor, advance }
    }

    fn validate(&self, input: &TickInput<'_>) -> Result<(), Error> {
        if !input.now_s.is_finite() || input.now_s < self.last_now_s {
            return Err(Error::Time);
        }
        let s = &input.state;
        let lim = self.model.limits();
        let finite =
            within_range(s.position) && s.speed_m_s.is_finite() && s.heading_rad.abs() <= MAX_HEADING_RAD;
        if !finite || s.speed_m_s < lim.speed_min_m_s || s.speed_m_s > lim.speed_max_m_s {
            return Err(Error::State);
        }
        let frame = input.camera.unwrap_or_default();
        if frame.seen.iter().any(|l| l.points.iter().any(|p| !within_range(*p))) {
            return Err(Error::Observation);
        }
        if !frame.obstacles.iter().all(well_formed) {
            return Err(Error::Obstacle);
        }
        if let Some(front) = input.initial_front
            && front.iter().any(|r| r.iter().any(|p| !within_range(*p)))
        {
            return Err(Error::Observation);
        }
        Ok(())
    }

    /// Checks one message in [`LinkCounts`]' order; only an accepted one changes the team
    /// state (and so the sender's replay window: its last accepted time and sequence).
    ///
    /// The window orders messages by time, then sequence: a teammate whose flight computer
    /// restarts begins its sequence at 1 again but not its mission clock (GNSS time), so it is
    /// heard from its first message, where a sequence alone would refuse it until it fell
    /// silent for [`MATE_SILENT_MS`] — 30 s in which its teammates would plan against its
    /// last plan from before the restart. A replay is older than the window either way.
    fn receive(&mut self, bytes: &[u8; WIRE_LEN], now_ms: u32) {
        let msg = match Message::decode(bytes, &self.key) {
            Ok(m) => m,
            Err(link::DecodeError::Mac) => {
                self.link.bad_mac += 1;
                return;
            }
            Err(_) => {
                self.link.corrupt += 1;
                return;
            }
        };
        let sender = usize::from(msg.sender);
        let known = msg.sender != self.id && msg.sender < self.team_size;
        let Some(slot) = self.mates.get_mut(sender).filter(|_| known) else {
            self.link.unknown_sender += 1;
            return;
        };
        if slot.last.is_some_and(|last| (msg.time_ms, msg.sequence) <= (last.time_ms, last.sequence)) {
            self.link.replayed += 1;
            return;
        }
        if msg.time_ms > now_ms.saturating_add(1000)
            || msg.time_ms.saturating_add(MESSAGE_MAX_AGE_MS) < now_ms
        {
            self.link.stale += 1;
            return;
        }
        slot.last = Some(msg);
        self.link.accepted += 1;
    }

    fn fold(
        &mut self,
        now_s: f32,
        view: &View,
        lines: &[Line<'_>],
        ground: Ground,
        folds: &mut map::FoldReport,
    ) -> bool {
        match self.map.fold_observation(now_s, view, lines, ground) {
            Ok(report) => {
                self.predictor.note_fold(&report);
                folds.add(&report);
                report.degraded()
            }
            Err(_) => true,
        }
    }

    /// Fills the planning targets from the map (through VFL-FE above the trigger).
    fn targets(&mut self, now_s: f32) -> (usize, bool) {
        let points = self.map.points();
        let to_target = |p: &map::Point| Target {
            position: p.position,
            ring: p.ring,
            zone: p.zone,
            unobserved_s: (now_s - p.observed_s).max(0.0),
        };
        let mut n = 0usize;
        for (dst, p) in self.targets.iter_mut().zip(points) {
            *dst = to_target(p);
            n += 1;
        }
        if n <= self.cfg.reduce.trigger_points as usize {
            return (n, false);
        }
        let mut reduced = [Target::BLANK; POINTS];
        let all = crate::invariant::slice(self.targets.get(..n), "n counts the targets just written");
        let rep = reduce::reduce(
            all,
            self.cfg.reduce.short_lines,
            self.footprint.half_short_side_m(),
            &mut reduced,
        );
        let m = rep.output as usize;
        for (dst, src) in self.targets.iter_mut().zip(reduced.iter().take(m)) {
            *dst = *src;
        }
        (m, true)
    }

    /// The search pattern's control this tick ([`Search`]), advancing its spiral.
    fn search_control(&mut self, state: &State) -> Control {
        let limits = *self.model.limits();
        let area = Vec2::new(self.cfg.map.width_m, self.cfg.map.height_m);
        let centre = self.last_belief_centre.unwrap_or(area * 0.5);
        // Away from teammates closer than twice the collision term's start: teammates that
        // lost their belief together search about the same centre.
        let keep_m = 2.0 * (self.cfg.cost.safe_distance_m + self.cfg.cost.separation_margin_m);
        let mut away = Vec2::ZERO;
        for m in self.mates.iter().filter_map(|m| m.last) {
            let from_mate = state.position - m.state.position;
            let d = from_mate.norm();
            if d > 0.0 && d < keep_m {
                away = away + from_mate * (3.0 * (keep_m - d) / (keep_m * d));
            }
        }
        let offset = state.position - centre;
        let search = self.search.get_or_insert(Search { centre, swept_rad: 0.0, last_offset: offset });
        // The angle swept since the last tick: small, so its sine is the angle.
        let (a, b) = (search.last_offset, offset);
        let norms = a.norm() * b.norm();
        if norms > 0.0 {
            search.swept_rad += (a.cross(b) / norms).clamp(-1.0, 1.0);
        }
        search.last_offset = offset;
        let speed_m_s = 0.5 * (limits.speed_min_m_s + limits.speed_max_m_s);
        let turn_m = speed_m_s * speed_m_s / (GRAVITY_M_S2 * math::tan(limits.bank_max_rad).max(1e-3));
        let width_m = self.footprint.across_track_m();
        let start_m = (2.0 * turn_m).max(width_m);
        let widest_m = (0.45 * area.x.min(area.y)).max(start_m);
        let mut radius_m = start_m + width_m * search.swept_rad.max(0.0) / core::f32::consts::TAU;
        if radius_m > widest_m {
            search.swept_rad = 0.0;
            radius_m = start_m;
        }
        // Along the counter-clockwise tangent, steering back onto the spiral's radius.
        let r = offset.norm();
        let desired = if r > 1.0 {
            let out = offset * (1.0 / r);
            let tangent = Vec2::new(-out.y, out.x);
            tangent + out * ((radius_m - r) / SEARCH_LOOKAHEAD_M).clamp(-1.0, 1.0) + away
        } else {
            Vec2::new(1.0, 0.0) + away
        };
        let (sin_h, cos_h) = math::sin_cos(state.heading_rad);
        let heading = Vec2::new(cos_h, sin_h);
        let (cross, dot) = (heading.cross(desired), heading.dot(desired));
        // Heading error: its sine when ahead, a full turn's demand when behind.
        let error = if dot > 0.0 {
            cross / desired.norm()
        } else if cross >= 0.0 {
            1.0
        } else {
            -1.0
        };
        Control {
            accel_m_s2: (0.5 * (speed_m_s - state.speed_m_s))
                .clamp(limits.accel_min_m_s2, limits.accel_max_m_s2),
            bank_rad: (2.0 * error).clamp(-limits.bank_max_rad, limits.bank_max_rad),
        }
    }

    /// The geofences and the remembered obstacles, together: what the cost and the guard avoid.
    fn known_obstacles(&self) -> heapless::Vec<Obstacle, MAX_OBSTACLES> {
        let mut known = heapless::Vec::new();
        for ob in self.geofences.iter().chain(self.obstacles.remembered()) {
            let pushed = known.push(*ob);
            debug_assert!(pushed.is_ok(), "MAX_REMEMBERED + MAX_GEOFENCES ≤ MAX_OBSTACLES, asserted above");
        }
        known
    }

    /// The broadcast, and how many of the seen lines it could not carry.
    fn message(
        &mut self,
        now_ms: u32,
        state: &State,
        plan: &Plan,
        camera: Option<CameraFrame<'_>>,
    ) -> ([u8; WIRE_LEN], u8) {
        self.sequence = self.sequence.wrapping_add(1);
        let mut msg = Message::new(self.id, self.sequence, now_ms, *state);
        for (dst, src) in msg.plan.iter_mut().zip(plan.positions()) {
            *dst = *src;
        }
        msg.plan_len = plan.positions().len().min(link::PLAN_LEN) as u8;
        let seen = camera.map_or(&[][..], |frame| frame.seen);
        let carried = msg.push_lines(seen.iter().map(|line| (line.points, line.closed)));
        let lines = seen.iter().filter(|line| !line.points.is_empty()).count();
        // A frame whose lines all failed to fit would read as one without fire: say nothing.
        msg.camera_frame = camera.is_some() && (lines == 0 || carried > 0);
        if lines == 0 {
            msg.ground = camera.map_or(Ground::Unburned, |frame| frame.ground);
        }
        (msg.encode(&self.key), u8::try_from(lines.saturating_sub(carried)).unwrap_or(u8::MAX))
    }
}

impl From<Error> for crate::Error {
    fn from(e: Error) -> Self {
        crate::Error::Tracker(e)
    }
}

impl From<FenceError> for crate::Error {
    fn from(e: FenceError) -> Self {
        crate::Error::Fence(e)
    }
}

/// Keeps `uav` in the module graph for the docs' links.
#[allow(unused_imports)]
use uav as _;

/// Whether an obstacle or fence polygon has 3 to the supported vertices, each within range.
fn well_formed(ob: &Obstacle) -> bool {
    (3..=cost::MAX_OBSTACLE_VERTICES).contains(&usize::from(ob.len))
        && ob.vertices().iter().all(|v| within_range(*v))
}

/// Whether both coordinates are finite and within [`MAX_COORDINATE_M`].
fn within_range(p: Vec2) -> bool {
    p.x.abs() <= MAX_COORDINATE_M && p.y.abs() <= MAX_COORDINATE_M
}

#[cfg(test)]
mod tests;
