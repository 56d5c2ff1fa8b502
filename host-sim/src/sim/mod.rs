//! `firetrack simulate`: a team of UAVs, each with its own flight computer, tracking a fire.
//!
//! One tick (`flight.uav.dt_s`, 1 s by default), in order:
//!
//! 1. the true front at `t` ([`truth`]: a raster contoured every 10 s, or recorded fronts);
//! 2. per flying UAV, in id order: its camera sees the true front points inside its footprint
//!    as lines ([`camera`]), optionally disturbed; the active obstacles overlapping its
//!    footprint ([`obstacles`]); the datalink hands it the teammates' messages due now
//!    ([`datalink`]: last tick's, unless dropped, delayed or corrupted). Those, its own state
//!    (as its GNSS gives it) and — on the first tick — the true front at the start (the
//!    dissertation assumes the first 300 s are known) are its whole [`TickInput`](firetrack_core::tracker::TickInput); its
//!    [`policy::Pilot`] returns the control, which core's UAV model integrates, and the
//!    message it broadcasts;
//! 3. the metrics ([`metrics`]) and the observer (the MCAP log) see the tick: among them each
//!    entry of a UAV into a geofence (a no-fly zone known before flight, which every flight
//!    computer gets over the datalink's fence message before the first tick). An entry into an
//!    obstacle is judged avoidable or not from the UAV's state when its camera first saw the
//!    obstacle ([`avoidability`]).
//!
//! Injected faults ([`faults`]) act at their places in this order: a failed UAV is skipped
//! from its failure on, an obstacle spawned ahead exists from the tick it is due, a camera in
//! dropout delivers nothing, GNSS noise changes the state handed to the tracker (never the
//! state flown). A control that is not finite is counted and replaced by straight and level.
//!
//! Nothing else passes between the simulator and a flight computer: the host never reads a
//! tracker's internals to steer it (the metrics and the log read its belief map for display).
//! A run is deterministic for its seed: every random draw comes from a [`rng`] stream derived
//! from it.

pub mod avoidability;
pub mod camera;
pub mod datalink;
pub mod faults;
pub mod map_out;
pub mod mcap_out;
pub mod metrics;
pub mod obstacles;
pub mod policy;
pub mod prediction;
pub mod recording;
pub mod rng;
pub mod scenario_toml;
pub mod summary;
pub mod sweep;
pub mod tlog;
pub mod truth;
mod world;

use world::World;

use std::time::Instant;

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::tracker::{LinkCounts, TickOutput};
use firetrack_core::uav::{Control, Limits, State};
use serde::Serialize;

use datalink::{LinkConfig, LinkStats};
use faults::{FaultStats, Faults};
use metrics::{TeamMetrics, UavStats};
use obstacles::{Geofence, TimedObstacle};
use policy::{Computer, Policy};
use truth::{Frame, Source, Truth};

/// When a run starts by default, s: the dissertation assumes the first 300 s of fire are known.
pub const DEFAULT_START_S: f64 = 300.0;

/// Most ticks a run (or a `predict-eval` replay) may have: 115 days at 1 s, far beyond any
/// fire, and a bound on how long a command runs when a file's horizon is wrong (a raster
/// with one cell burning at 1e12 s is refused instead of running for ever).
pub const MAX_TICKS: u64 = 10_000_000;

/// Whether ticks of `dt_s` from `start_s` to `end_s` are at most [`MAX_TICKS`].
pub fn ticks_within_limit(start_s: f64, end_s: f64, dt_s: f64) -> bool {
    (end_s - start_s) / dt_s <= MAX_TICKS as f64
}

/// One UAV of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UavSetup {
    /// Its state at the start.
    pub start: State,
    /// How it chooses its control.
    pub policy: Policy,
    /// When it fails (stops flying and sending), s, if it does.
    pub fail_at_s: Option<f64>,
}

/// A run, resolved: everything it needs besides the fire itself.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// The scenario's name.
    pub name: String,
    /// Where the fire comes from.
    pub source: Source,
    /// First tick, s.
    pub start_s: f64,
    /// Last tick at or before this, s.
    pub end_s: f64,
    /// The run's seed.
    pub seed: u64,
    /// The UAVs, in team-id order.
    pub uavs: Vec<UavSetup>,
    /// The datalink's faults.
    pub datalink: LinkConfig,
    /// The mission key the scenario gives (else the seed's, [`datalink::mission_key`]).
    pub mission_key_hex: Option<datalink::KeyHex>,
    /// The fire detector's errors (all off: it reports the true lines).
    pub sensor: camera::Detector,
    /// Obstacles and when they exist.
    pub obstacles: Vec<TimedObstacle>,
    /// No-fly zones, always active: every flight computer gets them at the start.
    pub geofences: Vec<Geofence>,
    /// The injected faults (the datalink's are in [`Setup::datalink`], failures in
    /// [`UavSetup::fail_at_s`]).
    pub faults: Faults,
    /// The flight computers' configuration.
    pub flight: Config,
    /// Record UAV 1's ticks ([`recording`]) into [`Outcome::recording`].
    pub record_inputs: bool,
    /// Where the run's coordinates lie in the fire source's.
    pub frame: LocalFrame,
}

/// The run's local frame: every position of a run (the truth, the UAVs, obstacles, outputs) is
/// relative to `origin_m`, the south-west corner of the mission area, so the flight computers'
/// `f32` positions keep their precision wherever the fire source lies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocalFrame {
    /// The local origin in the fire source's coordinates, m (0, 0 for a fire flown where it
    /// is).
    pub origin_m: [f64; 2],
    /// The mission area's east–west extent from the origin, m (`flight.map.width_m`).
    pub width_m: f64,
    /// Its north–south extent, m.
    pub height_m: f64,
}

/// An axis-aligned bounding box, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// South-west corner.
    pub lo: (f64, f64),
    /// North-east corner.
    pub hi: (f64, f64),
}

impl Extent {
    /// The box about `points` (inverted, lo > hi, when there are none).
    pub fn of<'a>(points: impl IntoIterator<Item = &'a (f64, f64)>) -> Self {
        let mut e = Self { lo: (f64::INFINITY, f64::INFINITY), hi: (f64::NEG_INFINITY, f64::NEG_INFINITY) };
        for &(x, y) in points {
            e.lo = (e.lo.0.min(x), e.lo.1.min(y));
            e.hi = (e.hi.0.max(x), e.hi.1.max(y));
        }
        e
    }
}

impl Setup {
    /// The tick times: `start_s`, `start_s + dt`, … up to `end_s`.
    pub fn ticks(&self) -> u64 {
        let dt = f64::from(self.flight.uav.dt_s);
        ((self.end_s - self.start_s) / dt + 1e-9).floor() as u64 + 1
    }
}

/// The starting state of UAV `k` of a team of `n` on a built-in larger than the
/// dissertation's teams (each built-in names its own starts for up to 3): evenly on a circle of
/// 2500 m (at most 45 % of the shorter map side) about the centre of the `width × height` map,
/// the first due east, counter-clockwise, each heading along the circle (counter-clockwise), at
/// 16 m/s.
pub fn default_start(k: usize, n: usize, width_m: f32, height_m: f32) -> State {
    let a = k as f32 / n as f32 * std::f32::consts::TAU;
    let r = 2500.0f32.min(0.45 * width_m.min(height_m));
    let centre = Vec2::new(0.5 * width_m, 0.5 * height_m);
    State {
        position: centre + Vec2::new(r * a.cos(), r * a.sin()),
        speed_m_s: 16.0,
        heading_rad: firetrack_core::math::wrap_pi(a + 0.5 * std::f32::consts::PI),
    }
}

/// How far outside the first known front a UAV starts on a replayed fire, m: about two
/// footprint lengths, so its camera meets the front within a minute.
pub const REPLAY_START_OFFSET_M: f32 = 500.0;
/// How far inside the mission area's edge a start is kept, m.
pub const REPLAY_START_EDGE_M: f32 = 100.0;

/// The starting state of UAV `k` of a team of `n` on a replayed fire, in the run's local frame:
/// evenly on a circle about the centre of `first` (the bounding box of the front known at the
/// start; the mission area's centre when there is none), of radius half its diagonal plus
/// [`REPLAY_START_OFFSET_M`], the first due east, counter-clockwise; each heading toward the
/// centre, at the middle of the speed envelope. A start beyond the `area` is moved to
/// [`REPLAY_START_EDGE_M`] inside it. A `[[uav]]` in the scenario file overrides any of it.
pub fn replay_start(k: usize, n: usize, first: Option<Extent>, area: (f32, f32), limits: &Limits) -> State {
    let (centre, r) = match first {
        Some(Extent { lo, hi }) => {
            let centre = Vec2::new((0.5 * (lo.0 + hi.0)) as f32, (0.5 * (lo.1 + hi.1)) as f32);
            let half_diagonal = (0.5 * (hi.0 - lo.0).hypot(hi.1 - lo.1)) as f32;
            (centre, half_diagonal + REPLAY_START_OFFSET_M)
        }
        None => (Vec2::new(0.5 * area.0, 0.5 * area.1), REPLAY_START_OFFSET_M),
    };
    let a = k as f32 / n as f32 * std::f32::consts::TAU;
    let edge = REPLAY_START_EDGE_M;
    let p = centre + Vec2::new(r * a.cos(), r * a.sin());
    let position =
        Vec2::new(p.x.clamp(edge, (area.0 - edge).max(edge)), p.y.clamp(edge, (area.1 - edge).max(edge)));
    let to_centre = centre - position;
    let heading_rad = if to_centre.norm_sq() > 0.0 {
        to_centre.y.atan2(to_centre.x)
    } else {
        firetrack_core::math::wrap_pi(a + std::f32::consts::PI)
    };
    State { position, speed_m_s: 0.5 * (limits.speed_min_m_s + limits.speed_max_m_s), heading_rad }
}

/// Warnings for UAVs the fire known at the start is out of reach of: one that cannot fly to
/// its nearest point within the run at `speed_max_m_s` (it contributes nothing), or only after
/// more than half of it. `run_s` is the run's length, `rings` the front at its start (none:
/// the fire ignites later, and nothing is said).
pub fn reach_notes(starts: &[Vec2], rings: &[&[Vec2]], speed_max_m_s: f32, run_s: f64) -> Vec<String> {
    let mut notes = Vec::new();
    for (k, &p) in starts.iter().enumerate() {
        let distance_m = rings
            .iter()
            .flat_map(|ring| ring.iter().zip(ring.iter().cycle().skip(1)))
            .map(|(&a, &b)| f64::from(firetrack_core::geometry::distance_to_segment(p, a, b)))
            .fold(f64::INFINITY, f64::min);
        if !distance_m.is_finite() || speed_max_m_s <= 0.0 {
            continue;
        }
        let arrive_s = distance_m / f64::from(speed_max_m_s);
        let fix = "move its start ([[uav]] position) or lengthen the run";
        if arrive_s > run_s {
            notes.push(format!(
                "uav{} starts {distance_m:.0} m from the fire: at its top speed of {speed_max_m_s} m/s it \
                 cannot reach it in the run's {run_s:.0} s ({fix})",
                k + 1
            ));
        } else if arrive_s > 0.5 * run_s {
            notes.push(format!(
                "uav{} starts {distance_m:.0} m from the fire: at its top speed of {speed_max_m_s} m/s it \
                 reaches it only after {arrive_s:.0} s, more than half of the run's {run_s:.0} s ({fix})",
                k + 1
            ));
        }
    }
    notes
}

/// One flying UAV in one tick, as the observer sees it.
pub struct UavTick<'a> {
    /// Team id.
    pub id: usize,
    /// Its state at the tick (before the control is flown).
    pub state: State,
    /// Its state as its tracker got it (GNSS noise).
    pub sensed: State,
    /// Its camera delivered nothing this tick.
    pub camera_out: bool,
    /// What its flight computer returned (the control is the policy's).
    pub output: TickOutput,
    /// The control was within the limits.
    pub within_limits: bool,
    /// Its footprint's corners.
    pub footprint: [Vec2; 4],
    /// True front points in its footprint.
    pub seen_points: usize,
    /// Its flight computer (for its belief map).
    pub computer: &'a Computer,
}

/// One tick of the run, as the observer sees it.
pub struct Tick<'a> {
    /// Time, s.
    pub t_s: f64,
    /// Index of the tick, from 0.
    pub index: u64,
    /// The true front.
    pub frame: &'a Frame,
    /// A new frame of the truth began at this tick.
    pub frame_changed: bool,
    /// The obstacles that exist now, and the geofences (always).
    pub obstacles: &'a [TimedObstacle],
    /// The flying UAVs.
    pub uavs: &'a [UavTick<'a>],
    /// The front freshness, sampled at each new frame.
    pub freshness: Option<f64>,
    /// Some UAV saw fire this tick.
    pub fire_in_view: bool,
    /// The least separation so far, m.
    pub min_separation_m: Option<f64>,
    /// Seconds without fire in view so far.
    pub no_fire_in_view_s: f64,
}

/// Sees every tick of a run (the MCAP log, progress).
pub trait Observer {
    /// Called once per tick, after every UAV has stepped.
    ///
    /// # Errors
    /// A message that stops the run.
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), String>;

    /// Asked after every tick: `true` ends the run there, with the outcome of the ticks run so
    /// far ([`Outcome::ticks`] then counts fewer than [`Setup::ticks`]). A Ctrl-C stops
    /// `simulate` this way.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that does nothing.
pub struct Nothing;

impl Observer for Nothing {
    fn tick(&mut self, _: &Tick<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// One UAV's state and control at one tick, for the plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Time, s.
    pub t_s: f64,
    /// State at the tick.
    pub state: State,
    /// The control flown from it.
    pub control: Control,
}

/// Where the run's wall time went, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LoopTimings {
    /// The whole loop.
    pub loop_s: f64,
    /// Inside the flight computers' steps.
    pub trackers_s: f64,
    /// The truth: contouring the raster (or picking the recorded frame) and converting it.
    pub truth_s: f64,
    /// Cameras and obstacle tests.
    pub camera_s: f64,
    /// Following the true front from frame to frame for the freshness metric.
    pub metrics_s: f64,
    /// The observer (writing the log).
    pub observer_s: f64,
    /// Longest single flight-computer step, s.
    pub step_max_s: f64,
    /// Mean flight-computer step, s.
    pub step_mean_s: f64,
}

/// What a run produced.
pub struct Outcome {
    /// The team's metrics.
    pub team: TeamMetrics,
    /// Each UAV's record.
    pub uavs: Vec<UavStats>,
    /// What the datalink did.
    pub link: LinkStats,
    /// What the injected faults did.
    pub faults: FaultStats,
    /// What the receivers accepted and dropped, summed.
    pub received: LinkCounts,
    /// Each UAV's track.
    pub tracks: Vec<Vec<TrackPoint>>,
    /// Where the time went.
    pub timings: LoopTimings,
    /// Problems that did not stop the run (e.g. a tracker refusing the initial front).
    pub notes: Vec<String>,
    /// Ticks run: [`Setup::ticks`], or fewer when the observer stopped the run.
    pub ticks: u64,
    /// UAV 1's recorded ticks, when [`Setup::record_inputs`] asked for them.
    pub recording: Option<Vec<u8>>,
}

/// Runs `setup` against `truth`, calling `observer` every tick and `progress(t_s)` as it goes.
///
/// # Errors
/// A one-line message naming the UAV and time when a flight computer refuses its input or
/// returns an impossible control, or the observer's message.
pub fn run(
    setup: &Setup,
    truth: &mut Truth,
    observer: &mut dyn Observer,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, String> {
    let mut world = World::new(setup)?;
    let started = Instant::now();
    let mut ticks_run = 0;
    for index in 0..setup.ticks() {
        let t_s = world.tick(index, truth, observer)?;
        progress(t_s);
        ticks_run = index + 1;
        if observer.stop_requested() {
            break;
        }
    }
    Ok(world.finish(ticks_run, started.elapsed().as_secs_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fire_out_of_reach_is_named() {
        let ring = [Vec2::new(1000.0, 1000.0), Vec2::new(2000.0, 1000.0), Vec2::new(2000.0, 2000.0)];
        let rings: [&[Vec2]; 1] = [&ring];
        // 1000 m from the ring's first edge (its nearest vertex is 1118 m away): 50 s at 20 m/s.
        let starts = [Vec2::new(1500.0, 0.0), Vec2::new(1500.0, 990.0)];
        assert!(reach_notes(&starts, &rings, 20.0, 101.0).is_empty());
        let half = reach_notes(&starts, &rings, 20.0, 99.0);
        assert_eq!(half.len(), 1, "{half:?}");
        assert!(half[0].starts_with("uav1 starts 1000 m from the fire"), "{}", half[0]);
        assert!(half[0].contains("only after 50 s, more than half of the run's 99 s"), "{}", half[0]);
        let never = reach_notes(&starts, &rings, 20.0, 49.0);
        assert_eq!(never.len(), 1, "{never:?}");
        assert!(never[0].contains("cannot reach it in the run's 49 s"), "{}", never[0]);
        // No fire at the start: nothing to say.
        assert!(reach_notes(&starts, &[], 20.0, 1.0).is_empty());
    }

    #[test]
    fn on_a_replayed_fire_the_team_starts_round_its_first_front_heading_in() {
        let limits = Limits::CHAPTERS_4_5;
        let front = Extent { lo: (2000.0, 2500.0), hi: (2600.0, 3300.0) };
        let centre = Vec2::new(2300.0, 2900.0);
        // Half the diagonal (500 m) and the offset.
        let r = 500.0 + REPLAY_START_OFFSET_M;
        for n in 1..=8 {
            for k in 0..n {
                let s = replay_start(k, n, Some(front), (6000.0, 6000.0), &limits);
                assert!((s.position.distance(centre) - r).abs() < 1e-2, "{k}/{n}: {s:?}");
                let bearing = (centre - s.position).y.atan2((centre - s.position).x);
                assert!(
                    firetrack_core::math::wrap_pi(bearing - s.heading_rad).abs() < 1e-5,
                    "{k}/{n}: {s:?}"
                );
                assert_eq!(s.speed_m_s, 0.5 * (limits.speed_min_m_s + limits.speed_max_m_s));
            }
        }
        // The first due east; a start beyond the area is kept inside it.
        let east = replay_start(0, 2, Some(front), (6000.0, 6000.0), &limits);
        assert!((east.position.x - (2300.0 + r)).abs() < 1e-2 && (east.position.y - 2900.0).abs() < 1e-2);
        let edge = replay_start(0, 1, Some(front), (3000.0, 6000.0), &limits);
        assert_eq!(edge.position.x, 3000.0 - REPLAY_START_EDGE_M);
        // No front known: about the area's centre.
        let none = replay_start(0, 1, None, (6000.0, 4000.0), &limits);
        assert!((none.position.distance(Vec2::new(3000.0, 2000.0)) - REPLAY_START_OFFSET_M).abs() < 1e-3);
    }
}
