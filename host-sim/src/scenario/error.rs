//! Why a scenario file, or the run it resolves to, was refused: one line naming the file and
//! the field, the flag, or the fire file and its problem.

use std::fmt;
use std::path::PathBuf;

use firetrack_core::tracker::MAX_GEOFENCES;

use crate::fire::scenario::Scenario;
use crate::fire::spread::SpreadError;
use crate::fire::{asc, fronts};
use crate::input::TextError;
use crate::sim::obstacles::Problem;
use crate::sim::policy::MAX_UAVS;
use crate::sim::truth;

use super::MAX_AREA_M;

/// Why [`parse`](super::parse), [`load`](super::load), a built-in or [`resolve`](super::resolve)
/// failed.
///
/// `file` fields hold the scenario file as messages name it (`scenario` for one not read from
/// a file); `what` fields the value as they name it, the flag (`--end-s`) or `FILE: key`.
#[derive(Debug)]
pub enum Error {
    /// The file could not be read.
    Read(TextError),
    /// Bad TOML, an unknown field, a value of the wrong type.
    Toml {
        /// The file.
        path: PathBuf,
        /// One line: `FILE:LINE:COLUMN: reason (in `the line`)`.
        message: String,
        /// The parser's error (boxed: it is large, and rare).
        source: Box<toml::de::Error>,
    },
    /// The file could not be written as TOML (not expected).
    Serialise(toml::ser::Error),
    /// No built-in scenario has this name.
    UnknownScenario {
        /// The name asked for.
        name: String,
    },
    /// A built-in's fire could not be generated (never for the built-ins).
    Generate {
        /// The built-in's name.
        name: String,
        /// The generator's refusal.
        source: SpreadError,
    },
    /// A field holds an impossible value.
    Field {
        /// The scenario file.
        file: String,
        /// The field's path (`fire.frame_interval_s`, `uav[2].speed_m_s`).
        field: String,
        /// What is wrong with it.
        why: String,
    },
    /// An obstacle is impossible.
    Obstacle {
        /// The scenario file.
        file: String,
        /// Its place in `[[obstacles]]`, from 1.
        index: usize,
        /// What is wrong with it.
        source: Problem,
    },
    /// A geofence is impossible.
    Geofence {
        /// The scenario file.
        file: String,
        /// Its place in `[[geofences]]`, from 1.
        index: usize,
        /// Its name (may be empty).
        name: String,
        /// What is wrong with it.
        source: Problem,
    },
    /// More geofences than a flight computer holds ([`MAX_GEOFENCES`]).
    TooManyGeofences {
        /// The scenario file.
        file: String,
        /// Geofences given.
        count: usize,
    },
    /// The flight computers' configuration is impossible; its field names are given under
    /// `flight.`.
    Flight {
        /// The scenario file.
        file: String,
        /// Whether it is the configuration with its mission area fitted to the fire.
        fitted: bool,
        /// `core`'s refusal.
        source: firetrack_core::config::Error,
    },
    /// Neither the command line nor the file names a fire.
    NoFire {
        /// The scenario file, if there is one.
        path: Option<PathBuf>,
    },
    /// `--end-s` is not a time an `f32` holds.
    EndNotFinite {
        /// The time given, s.
        end_s: f64,
    },
    /// The run would end before it starts.
    EndBeforeStart {
        /// The end as messages name it.
        what: String,
        /// Its end, s.
        end_s: f64,
        /// Its start, s.
        start_s: f64,
    },
    /// The run would be longer than [`MAX_TICKS`](crate::sim::MAX_TICKS).
    TooManyTicks {
        /// Its start, s.
        start_s: f64,
        /// Its end, s.
        end_s: f64,
        /// The tick, s.
        dt_s: f64,
    },
    /// The run would end after the fire is known.
    BeyondHorizon {
        /// The end as messages name it.
        what: String,
        /// Its end, s.
        end_s: f64,
        /// The fire's horizon, s.
        horizon_s: f64,
        /// The fire's source as a summary names it.
        fire: String,
    },
    /// A team of no UAVs, or more than [`MAX_UAVS`].
    TeamSize {
        /// The team's size as messages name it: `--uavs` or `FILE: [[uav]]`.
        what: String,
        /// UAVs asked for.
        uavs: usize,
    },
    /// The `.asc` raster could not be read.
    Asc(asc::ReadError),
    /// The fronts CSV could not be read.
    Fronts(fronts::ReadError),
    /// The raster never burns.
    NeverBurns {
        /// The raster file.
        path: PathBuf,
    },
    /// The fronts file holds no ring.
    NoRing {
        /// The fronts file.
        path: PathBuf,
    },
    /// The fire does not fit a mission area.
    Frame(FrameError),
    /// The fire cannot be a run's truth.
    Truth {
        /// The fire's source as messages name it; none for a built-in written out as a file.
        fire: Option<String>,
        /// Why.
        source: truth::Error,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Read(e) => write!(f, "{e}"),
            Self::Toml { message, .. } => f.write_str(message),
            Self::Serialise(e) => write!(f, "{e}"),
            Self::UnknownScenario { name } => {
                write!(f, "no built-in scenario `{name}` (there are: {})", Scenario::names().join(", "))
            }
            Self::Generate { name, source } => write!(f, "scenario {name}: {source}"),
            Self::Field { file, field, why } => write!(f, "{file}: field `{field}` {why}"),
            Self::Obstacle { file, index, source } => {
                write!(f, "{file}: field `obstacles[{index}]` {source}")
            }
            Self::Geofence { file, index, name, source } if name.is_empty() => {
                write!(f, "{file}: field `geofences[{index}]` {source}")
            }
            Self::Geofence { file, index, name, source } => {
                write!(f, "{file}: field `geofences[{index}]` (`{name}`) {source}")
            }
            Self::TooManyGeofences { file, count } => write!(
                f,
                "{file}: field `geofences` has {count} entries; a flight computer holds at most {MAX_GEOFENCES}"
            ),
            Self::Flight { file, fitted, source } => {
                let fitted = if *fitted { " (its mission area fitted to the fire)" } else { "" };
                write!(f, "{file}{fitted}: ")?;
                // The message names fields between backticks; every one of them is a Config path.
                for (i, part) in source.to_string().split('`').enumerate() {
                    if i > 0 {
                        f.write_str("`")?;
                    }
                    if i % 2 == 1 {
                        f.write_str("flight.")?;
                    }
                    f.write_str(part)?;
                }
                Ok(())
            }
            Self::NoFire { path: Some(p) } => write!(
                f,
                "no fire: give --scenario NAME, --fire FILE.asc or --fronts FILE.csv, or a [fire] table in {}",
                p.display()
            ),
            Self::NoFire { path: None } => {
                f.write_str("no fire: give --scenario NAME, --fire FILE.asc or --fronts FILE.csv")
            }
            Self::EndNotFinite { end_s } => {
                write!(f, "--end-s {end_s} is not a finite time the flight computer can hold")
            }
            Self::EndBeforeStart { what, end_s, start_s } => {
                write!(f, "{what} {end_s} s is before the start, {start_s} s")
            }
            Self::TooManyTicks { start_s, end_s, dt_s } => {
                write!(f, "a run from {start_s} s to {end_s} s is more than 10 million ticks of {dt_s} s")
            }
            Self::BeyondHorizon { what, end_s, horizon_s, fire } => write!(
                f,
                "{what} {end_s} s is beyond the fire's horizon, {horizon_s} s: {fire} describes the fire only to there"
            ),
            Self::TeamSize { what, uavs } => write!(f, "{what}: a team has 1 to {MAX_UAVS} UAVs, not {uavs}"),
            Self::Asc(e) => write!(f, "{e}"),
            Self::Fronts(e) => write!(f, "{e}"),
            Self::NeverBurns { path } => {
                write!(f, "{}: no cell ever burns: there is no fire to track", path.display())
            }
            Self::NoRing { path } => {
                write!(f, "{}: holds no ring: there is no fire to track", path.display())
            }
            Self::Frame(e) => write!(f, "{e}"),
            Self::Truth { fire: Some(fire), source } => write!(f, "{fire}: {source}"),
            Self::Truth { fire: None, source } => write!(f, "{source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Read(e) => Some(e),
            Self::Toml { source, .. } => Some(source),
            Self::Serialise(e) => Some(e),
            Self::Generate { source, .. } => Some(source),
            Self::Obstacle { source, .. } | Self::Geofence { source, .. } => Some(source),
            Self::Flight { source, .. } => Some(source),
            Self::Asc(e) => Some(e),
            Self::Fronts(e) => Some(e),
            Self::Frame(e) => Some(e),
            Self::Truth { source, .. } => Some(source),
            Self::UnknownScenario { .. }
            | Self::Field { .. }
            | Self::TooManyGeofences { .. }
            | Self::NoFire { .. }
            | Self::EndNotFinite { .. }
            | Self::EndBeforeStart { .. }
            | Self::TooManyTicks { .. }
            | Self::BeyondHorizon { .. }
            | Self::TeamSize { .. }
            | Self::NeverBurns { .. }
            | Self::NoRing { .. } => None,
        }
    }
}

impl From<FrameError> for Error {
    fn from(e: FrameError) -> Self {
        Self::Frame(e)
    }
}

/// Why a fire cannot be flown in a local frame ([`local_frame`](super::local_frame)); `what`
/// names the fire's source.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameError {
    /// The source's extent is not finite, or empty.
    NotFinite {
        /// The fire's source.
        what: String,
    },
    /// The source is larger than [`MAX_AREA_M`] on a side.
    TooLarge {
        /// The fire's source.
        what: String,
        /// Its east–west extent, m.
        width_m: f64,
        /// Its north–south extent, m.
        height_m: f64,
    },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite { what } => write!(f, "{what}: covers no finite area"),
            Self::TooLarge { what, width_m, height_m } => write!(
                f,
                "{what}: the fire covers {width_m:.0} × {height_m:.0} m; the largest mission area a flight \
                 computer holds is {MAX_AREA_M:.0} × {MAX_AREA_M:.0} m (crop the source, or split the fire \
                 between missions)"
            ),
        }
    }
}

impl std::error::Error for FrameError {}
