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
//!
//! What a run reads comes from [`crate::scenario`] (a [`Setup`] and its [`Truth`]); what it
//! writes goes through an [`Observer`] to [`crate::output`].

pub mod avoidability;
pub mod camera;
pub mod datalink;
mod error;
pub mod faults;
pub mod metrics;
mod observe;
pub mod obstacles;
pub mod policy;
pub mod prediction;
pub mod recording;
pub mod remote;
pub mod rng;
pub mod truth;
mod world;

pub use error::Error;
pub use observe::{Both, Nothing, Observer, ObserverError, Tick, UavTick};
use world::World;

use std::time::Instant;

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::tracker::LinkCounts;
use firetrack_core::uav::{Control, State};
use serde::Serialize;

use datalink::{LinkConfig, LinkStats};
use faults::{FaultStats, Faults};
use metrics::{TeamMetrics, UavStats};
use obstacles::{Geofence, TimedObstacle};
use policy::Policy;
use truth::{Source, Truth};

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

impl Setup {
    /// The tick times: `start_s`, `start_s + dt`, … up to `end_s`.
    pub fn ticks(&self) -> u64 {
        let dt = f64::from(self.flight.uav.dt_s);
        ((self.end_s - self.start_s) / dt + 1e-9).floor() as u64 + 1
    }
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
/// [`Error`], one line naming the UAV and time when a flight computer refuses its input or
/// returns an impossible control; or the observer's error.
pub fn run(
    setup: &Setup,
    truth: &mut Truth,
    observer: &mut dyn Observer,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, Error> {
    run_with(setup, truth, observer, progress, None)
}

/// [`run`], the flight computers in other processes when `remote` is given ([`remote`]).
///
/// # Errors
/// As [`run`], and [`Error::Remote`] when a process fails or does not answer.
pub fn run_with<'a>(
    setup: &'a Setup,
    truth: &mut Truth,
    observer: &mut dyn Observer,
    progress: &mut dyn FnMut(f64),
    remote: Option<&'a mut dyn remote::Remote>,
) -> Result<Outcome, Error> {
    let mut world = World::new(setup, remote)?;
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
}
