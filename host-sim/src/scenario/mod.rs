//! Scenario files: a whole run as TOML — fire, UAVs, datalink, obstacles and the flight
//! computers' configuration — as `firetrack scenario show NAME` prints and `firetrack simulate
//! --config FILE` reads.
//!
//! ```toml
//! name = "three-zones"
//! seed = 1
//! start_s = 300.0
//! end_s = 18000.0
//!
//! [fire]
//! builtin = "three-zones"     # or: asc = "fire.asc", or: fronts = "fronts.csv.gz"
//! frame_interval_s = 10.0
//!
//! [sensor]                   # the fire detector's errors: see `crate::sim::camera::Detector`
//! disturbance_m = 0.0         # each point, uniformly within this radius
//! frame_bias_m = 0.0          # each frame's common offset, uniformly within this radius
//! missed_share = 0.0          # points not reported, one by one
//! smoke_share = 0.0           # frames with a stretch of every line hidden ...
//! smoke_stretch_m = 300.0     # ... this long
//! false_alarm_every_frames = 0.0  # mean frames between false alarms (0: none) ...
//! false_alarm_length_m = 100.0    # ... each a straight line this long in the footprint
//!
//! [faults]                   # every injected fault: see `crate::sim::faults`
//! camera_dropout_rate = 0.0
//!
//! [faults.gnss]
//! position_sigma_m = 0.0
//!
//! [faults.datalink]
//! drop_rate = 0.0
//! delay_ticks = 0
//! jitter_ticks = 0
//! corrupt_rate = 0.0
//!
//! [[uav]]
//! x_m = 4000.0
//! y_m = 5000.0
//! speed_m_s = 18.0
//! heading_rad = 0.3141592653589793
//! policy = "firetrack"
//!
//! [[obstacles]]
//! name = "triangle"
//! vertices = [[3000.0, 4600.0], [2948.0, 4510.0], [3052.0, 4510.0]]
//! from_s = 6000.0
//! to_s = 7000.0
//!
//! [[geofences]]               # no-fly zones known before flight: always active, at most 4
//! name = "school"
//! vertices = [[3400.0, 3900.0], [3800.0, 3900.0], [3800.0, 4200.0], [3400.0, 4200.0]]
//!
//! [flight.cost]                # the flight computer's Config, as `firetrack config defaults`
//! alpha = 0.9
//! ```
//!
//! Every field may be left out: it takes its default (the fire then comes from the command
//! line; the UAVs and the obstacles from the built-in scenario whose fire it is, its team and
//! its obstacles' window, or on a replayed fire from §3.4's; `[flight]` from `firetrack config
//! defaults`, which is not every built-in's own: `scenario show` writes that out, and
//! `simulate --scenario NAME` without a file flies it).
//! An unknown field is an error naming it and its line; an impossible value is an error naming
//! the file and the field (`flight.cost.alpha`, `uav[2].speed_m_s`, `geofences[1]`). Relative paths are read
//! from the scenario file's directory.
//!
//! The datalink's faults and UAV failures were once a top-level `[datalink]` table and a
//! `fail_at_s` in `[[uav]]`; both spellings are still read, and giving one fault in both places
//! is an error.
//!
//! The module follows a file to a run: the file's tables here, [`parse`] and [`load`]; the
//! built-ins written out as files (`builtin`); [`resolve`] filling in and checking every value
//! (`resolve`), the UAVs' starting rules (`start`) and the fire loaded into the run's local
//! frame (`frame`).

mod builtin;
mod error;
mod frame;
mod resolve;
mod start;

pub use builtin::{builtin, builtin_defaults, builtin_toml};
pub use error::{Error, FrameError};
pub use frame::local_frame;
pub use resolve::resolve;
pub use start::{REPLAY_START_EDGE_M, REPLAY_START_OFFSET_M, default_start, replay_start};

use std::path::{Path, PathBuf};

use firetrack_core::config::Config;
use serde::{Deserialize, Serialize};

use crate::config::toml_error;
use crate::input;
use crate::sim::Setup;
use crate::sim::datalink::{KeyHex, LinkConfig};
use crate::sim::faults::Faults;
use crate::sim::obstacles::{Geofence, TimedObstacle};
use crate::sim::policy::Policy;
use crate::sim::truth::{Source, Truth};

/// Largest side of a mission area, m: what a flight computer's map holds (`map.width_m`,
/// `map.height_m` ≤ 30 km; its 16-bit history grid is 0.46 m there).
pub const MAX_AREA_M: f64 = 30_000.0;
/// Room kept about a recorded fire's rings when the mission area is fitted to them, m: the
/// UAVs start and turn outside the front.
pub const FRONTS_MARGIN_M: f64 = 1_000.0;

/// When a run starts by default, s: the dissertation assumes the first 300 s of fire are known.
pub const DEFAULT_START_S: f64 = 300.0;
/// The seed of a run that names none.
pub const DEFAULT_SEED: u64 = 1;
/// UAVs in a run that names no number.
pub const DEFAULT_UAVS: usize = 2;
/// Time between the true fronts contoured from a raster, s.
pub const DEFAULT_FRAME_INTERVAL_S: f64 = 10.0;

/// A scenario file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioFile {
    /// The scenario's name (default: the built-in fire's name, or the fire file's stem).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The seed of every random draw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// First tick, s (default 300: the dissertation assumes the first 300 s are known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_s: Option<f64>,
    /// Last tick, s (default: the fire's horizon).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
    /// Where the fire comes from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fire: Option<FireTable>,
    /// The datalink's mission key, 64 hex digits; left out: derived from the seed. Never
    /// written out (`summary.json`, `scenario show` and `Debug` leave it out). Not a fault:
    /// `--faults` leaves it as it is.
    #[serde(skip_serializing)]
    pub mission_key_hex: Option<KeyHex>,
    /// The cameras.
    pub sensor: SensorTable,
    /// The older spelling of `[faults.datalink]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub datalink: Option<LinkConfig>,
    /// Injected faults: camera, GNSS, obstacles, datalink, failures.
    pub faults: Faults,
    /// The UAVs, in team order (`[[uav]]`).
    pub uav: Vec<UavTable>,
    /// Obstacles (`[[obstacles]]`); left out: the built-in placement; `obstacles = []`: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<TimedObstacle>>,
    /// No-fly zones (`[[geofences]]`), always active, given to every flight computer at the
    /// start over the datalink's fence message; at most
    /// [`MAX_GEOFENCES`](firetrack_core::tracker::MAX_GEOFENCES).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub geofences: Vec<Geofence>,
    /// The flight computers' configuration.
    pub flight: Config,
}

/// The `[fire]` table: exactly one of `builtin`, `asc`, `fronts`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FireTable {
    /// A built-in scenario's fire, generated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// An arrival-time raster (ESRI ASCII grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub asc: Option<PathBuf>,
    /// A fronts CSV, plain or gzipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fronts: Option<PathBuf>,
    /// Time between the fronts contoured from a raster, s.
    pub frame_interval_s: f64,
}

impl Default for FireTable {
    fn default() -> Self {
        Self { builtin: None, asc: None, fronts: None, frame_interval_s: DEFAULT_FRAME_INTERVAL_S }
    }
}

/// The `[sensor]` table: the fire detector's errors.
pub type SensorTable = crate::sim::camera::Detector;

/// One `[[uav]]`: fields left out take the starting-state rule's values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavTable {
    /// Start east, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// Start north, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_m: Option<f64>,
    /// Start speed, m/s (within the flight limits).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// Start heading from east, counter-clockwise, rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_rad: Option<f64>,
    /// Its policy (default `firetrack`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy: Option<Policy>,
    /// When it fails, s (the older spelling of `[[faults.uav_failure]]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fail_at_s: Option<f64>,
}

/// What the command line sets over a scenario file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// The fire.
    pub source: Option<Source>,
    /// Team size.
    pub uavs: Option<usize>,
    /// Last tick, s.
    pub end_s: Option<f64>,
    /// The seed.
    pub seed: Option<u64>,
    /// Every UAV's policy.
    pub policy: Option<Policy>,
    /// The faults, in place of the file's (`--faults`): its datalink faults and failures, when
    /// given, replace the file's in either spelling.
    pub faults: Option<Faults>,
}

/// A resolved run: the setup, its truth, and how long loading the fire took.
pub struct Resolved {
    /// The run.
    pub setup: Setup,
    /// The fire.
    pub truth: Truth,
    /// Wall time to generate or read the fire, s.
    pub fire_s: f64,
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

/// Parses a scenario file's text; `path` names it in errors.
///
/// # Errors
/// [`Error::Toml`], one line: `FILE:LINE:COLUMN: reason (the line)` for bad TOML, unknown fields
/// and values of the wrong type.
pub fn parse(text: &str, path: &Path) -> Result<ScenarioFile, Error> {
    toml::from_str(text).map_err(|e| {
        let section = crate::config::unknown_field(&e)
            .filter(|f| crate::config::is_flight_section(f))
            .map(str::to_owned);
        let mut error = toml(path, text, e);
        if let (Some(section), Error::Toml { message, .. }) = (section, &mut error) {
            message.push_str(&format!(
                "; in a scenario file the flight configuration's sections go under [flight]: [flight.{section}]"
            ));
        }
        error
    })
}

/// The parser's error on `text`, read from `path`, as one line naming the file.
fn toml(path: &Path, text: &str, source: toml::de::Error) -> Error {
    Error::Toml { path: path.to_owned(), message: toml_error(path, text, &source), source: Box::new(source) }
}

/// Reads a scenario file.
///
/// # Errors
/// [`Error::Read`] or [`Error::Toml`], naming the file and what is wrong.
pub fn load(path: &Path) -> Result<ScenarioFile, Error> {
    let text = input::read_text_file(path, input::MAX_TOML_BYTES).map_err(Error::Read)?;
    parse(&text, path)
}

/// A faults file: only a `[faults]` table, as `--faults FILE` reads it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultsFile {
    #[serde(default)]
    faults: Faults,
}

/// Reads a faults file (a TOML file holding only a `[faults]` table).
///
/// # Errors
/// [`Error::Read`] or [`Error::Toml`], naming the file, and its line for bad TOML or unknown
/// fields.
pub fn load_faults(path: &Path) -> Result<Faults, Error> {
    let text = input::read_text_file(path, input::MAX_TOML_BYTES).map_err(Error::Read)?;
    let file: FaultsFile = toml::from_str(&text).map_err(|e| toml(path, &text, e))?;
    Ok(file.faults)
}

/// The file as TOML, with a comment saying what it is.
///
/// # Errors
/// [`Error::Serialise`] (not expected).
pub fn to_toml(file: &ScenarioFile) -> Result<String, Error> {
    let body = toml::to_string(file).map_err(Error::Serialise)?;
    // Escaped: a name holding a line break would otherwise end the comment and turn the rest
    // of the name into TOML.
    let name = file.name.as_deref().unwrap_or("scenario").escape_debug();
    Ok(format!(
        "# firetrack scenario `{name}`: edit, then run it with `firetrack simulate --config FILE`.\n\
         # Fields left out take their defaults; units are in the names (s, m, m_s, rad).\n\n{body}"
    ))
}

#[cfg(test)]
mod tests;
