//! `summary.json`: what a run was and how it went.
//!
//! The headline figures are top-level keys (`policy`, `sim_time_s`, `wall_time_s`,
//! `real_time_factor`, `min_separation_m`, `obstacle_incursions` (avoidable ones),
//! `obstacle_incursions_unavoidable`, `geofence_entries`, `control_limit_violations`,
//! `no_fire_in_view_s`, `non_finite_controls`, `front_freshness`, `prediction`, `planner`,
//! `datalink`, `faults`), the detail
//! beside them. Everything except `wall_time_s`, `real_time_factor` and `timings` depends only
//! on the scenario and the seed, so two runs with the same inputs write the same file apart
//! from those.

use serde::Serialize;

use firetrack_core::tracker::LinkCounts;

use crate::sim::datalink::{self, LinkConfig, LinkStats};
use crate::sim::faults::{FaultStats, Faults};
use crate::sim::metrics::{TeamMetrics, UavStats};
use crate::sim::{LocalFrame, LoopTimings, Outcome, Setup, camera};

/// The file's top level.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The simulator's version.
    pub firetrack: &'static str,
    /// What was run.
    pub scenario: ScenarioInfo,
    /// The seed of every random draw.
    pub seed: u64,
    /// The team's policy (`mixed` when the UAVs fly different ones).
    pub policy: String,
    /// Simulated time, s: from the first tick to the last one run.
    pub sim_time_s: f64,
    /// The time of the last tick run, s since ignition (`scenario.start_s + sim_time_s`): where
    /// an interrupted run stopped, as the console says.
    pub last_tick_s: f64,
    /// The run was stopped (Ctrl-C) before `scenario.end_s`: the metrics cover
    /// `scenario.ticks` ticks.
    pub interrupted: bool,
    /// Wall time of the whole command, s (differs from run to run).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second, the whole command (differs from run to run).
    pub real_time_factor: f64,
    /// The team's metrics.
    #[serde(flatten)]
    pub metrics: TeamMetrics,
    /// Each UAV's record.
    pub uavs: Vec<UavStats>,
    /// The datalink.
    pub datalink: DatalinkInfo,
    /// The injected faults and what each did.
    pub faults: FaultsInfo,
    /// Problems that did not stop the run.
    pub notes: Vec<String>,
    /// Where the wall time went (differs from run to run).
    pub timings: Timings,
    /// Under `sil`: what the flight computers' processes and their simulated autopilots did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub in_the_loop: Option<crate::sil::Report>,
}

/// What was run.
#[derive(Clone, Debug, Serialize)]
pub struct ScenarioInfo {
    /// Its name.
    pub name: String,
    /// The fire source: `builtin NAME`, `asc FILE` or `fronts FILE`.
    pub fire: String,
    /// Time between true fronts, s.
    pub frame_interval_s: f64,
    /// The fire's horizon, s.
    pub fire_horizon_s: f64,
    /// First tick, s.
    pub start_s: f64,
    /// Last tick, s.
    pub end_s: f64,
    /// Control period, s.
    pub dt_s: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Team size.
    pub uavs: usize,
    /// Each UAV's policy.
    pub policies: Vec<String>,
    /// The fire detector's errors (`[sensor]`).
    pub sensor: camera::Detector,
    /// The obstacles' names and windows: `name from_s–to_s`.
    pub obstacles: Vec<String>,
    /// The geofences' names and vertex counts: `name (n vertices)`.
    pub geofences: Vec<String>,
    /// The footprint, m: along and across the track.
    pub footprint_m: [f64; 2],
    /// The run's local frame: every position in the outputs is relative to its origin, given
    /// in the fire source's coordinates.
    pub frame: LocalFrame,
}

/// The datalink: its faults, what it did, what the receivers made of it.
#[derive(Clone, Debug, Serialize)]
pub struct DatalinkInfo {
    /// The faults configured (the mission key is never written out).
    pub config: LinkConfig,
    /// The mission key's id ([`firetrack_core::link::Key::id`], 16 hex digits): names the key
    /// without revealing it, as a recording of the run does.
    pub key_id: String,
    /// What the link did.
    pub link: LinkStats,
    /// What the receivers accepted and dropped, summed over the team.
    pub received: LinkCounts,
}

/// The injected faults: configured, and counted.
#[derive(Clone, Debug, Serialize)]
pub struct FaultsInfo {
    /// The camera, GNSS and obstacle faults configured (the datalink's are under `datalink`).
    pub config: Faults,
    /// What they did.
    #[serde(flatten)]
    pub counts: FaultStats,
    /// The datalink's counts (as under `datalink.link`), for one place to read every fault.
    pub datalink: LinkStats,
}

/// Where the wall time went, s.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    /// Generating or reading the fire.
    pub fire_s: f64,
    /// The simulation loop, and its parts.
    #[serde(flatten)]
    pub run: LoopTimings,
    /// Finishing the MCAP log.
    pub log_finish_s: f64,
    /// Drawing the plots.
    pub plots_s: f64,
    /// Fronts contoured from the raster.
    pub fronts_extracted: u64,
    /// Simulated seconds per wall second, the loop alone.
    pub real_time_factor_loop: f64,
}

impl Summary {
    /// The summary of `outcome`, a run of `setup` on a fire known to `fire_horizon_s` that
    /// took `wall_time_s` in all.
    pub fn new(
        setup: &Setup,
        outcome: &Outcome,
        fire_horizon_s: f64,
        frame_interval_s: f64,
        wall_time_s: f64,
        timings: Timings,
    ) -> Self {
        let fp = setup.flight.camera.footprint().ok();
        let scenario = ScenarioInfo {
            name: setup.name.clone(),
            fire: setup.source.describe(),
            frame_interval_s,
            fire_horizon_s,
            start_s: setup.start_s,
            end_s: setup.end_s,
            dt_s: f64::from(setup.flight.uav.dt_s),
            ticks: outcome.ticks,
            uavs: setup.uavs.len(),
            policies: setup.uavs.iter().map(|u| u.policy.name().to_owned()).collect(),
            sensor: setup.sensor,
            obstacles: setup
                .obstacles
                .iter()
                .map(|o| format!("{} {}–{} s", o.name, o.from_s, o.to_s))
                .collect(),
            geofences: setup
                .geofences
                .iter()
                .map(|g| format!("{} ({} vertices)", g.name, g.vertices.len()))
                .collect(),
            footprint_m: fp
                .map_or([0.0; 2], |f| [f64::from(f.along_track_m()), f64::from(f.across_track_m())]),
            frame: setup.frame,
        };
        let mut policies = scenario.policies.clone();
        policies.dedup();
        let policy = if policies.len() == 1 { policies.swap_remove(0) } else { "mixed".to_owned() };
        let interrupted = outcome.ticks < setup.ticks();
        let sim_time_s = simulated_s(setup, outcome);
        Self {
            firetrack: env!("CARGO_PKG_VERSION"),
            scenario,
            seed: setup.seed,
            policy,
            sim_time_s,
            last_tick_s: setup.start_s + sim_time_s,
            interrupted,
            wall_time_s,
            real_time_factor: sim_time_s / wall_time_s.max(1e-9),
            metrics: outcome.team.clone(),
            uavs: outcome.uavs.clone(),
            datalink: DatalinkInfo {
                config: setup.datalink,
                key_id: format!(
                    "{:016x}",
                    datalink::mission_key(setup.mission_key_hex.as_ref(), setup.seed).id()
                ),
                link: outcome.link,
                received: outcome.received,
            },
            faults: FaultsInfo {
                config: setup.faults.clone(),
                counts: outcome.faults.clone(),
                datalink: outcome.link,
            },
            notes: outcome.notes.clone(),
            timings,
            in_the_loop: None,
        }
    }
}

/// Simulated time from the first tick to the last one run, s.
pub fn simulated_s(setup: &Setup, outcome: &Outcome) -> f64 {
    if outcome.ticks < setup.ticks() {
        outcome.ticks.saturating_sub(1) as f64 * f64::from(setup.flight.uav.dt_s)
    } else {
        setup.end_s - setup.start_s
    }
}
