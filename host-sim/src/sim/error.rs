//! Why a run could not start or go on: each names the UAV and the time where there is one, in
//! one line.

use std::fmt;

use firetrack_core::tracker::{self, FenceError, MAX_GEOFENCES};
use firetrack_core::uav::{self, Control};
use firetrack_core::validate;

use super::observe::ObserverError;
use super::policy::{MAX_UAVS, Policy};
use super::{prediction, recording};

/// Why [`run`](super::run) stopped.
#[derive(Debug)]
pub enum Error {
    /// A team of no UAVs, or more than [`MAX_UAVS`].
    TeamSize {
        /// UAVs in the setup.
        uavs: usize,
    },
    /// The UAV model refused the flight limits or the tick.
    Model(validate::Error),
    /// The camera's footprint cannot be computed from its configuration.
    Footprint(validate::Error),
    /// A flight computer refused its configuration.
    Pilot {
        /// The UAV's number, from 1.
        uav: usize,
        /// Its refusal.
        source: firetrack_core::Error,
    },
    /// More geofences than one fence message holds ([`MAX_GEOFENCES`]).
    TooManyGeofences,
    /// A flight computer refused the fence message.
    Fences {
        /// The UAV's number, from 1.
        uav: usize,
        /// Its refusal.
        source: FenceError,
    },
    /// The twins that score the beliefs (unpredicted, extrapolated) could not be built or
    /// stepped.
    Scoring(prediction::Error),
    /// `--record-inputs` on a run with geofences, which a recording does not carry.
    RecordGeofences,
    /// `--record-inputs` with a policy whose control replaces the tracker's.
    RecordPolicy {
        /// UAV 1's policy.
        policy: Policy,
    },
    /// A flight computer refused its input.
    Step {
        /// The UAV's number, from 1.
        uav: usize,
        /// The tick's time, s.
        t_s: f64,
        /// Its refusal.
        source: tracker::Error,
    },
    /// A tick could not be recorded.
    Recording(recording::TickTooLarge),
    /// The UAV model cannot fly a control.
    Flight {
        /// The UAV's number, from 1.
        uav: usize,
        /// The tick's time, s.
        t_s: f64,
        /// The control.
        control: Control,
        /// The model's refusal.
        source: uav::Error,
    },
    /// An entry into an obstacle could not be judged avoidable or not.
    Avoidability {
        /// The UAV's number, from 1.
        uav: usize,
        /// The tick's time, s.
        t_s: f64,
        /// The obstacle's name.
        obstacle: String,
        /// The model's refusal of the look-ahead.
        source: uav::Error,
    },
    /// The observer stopped the run (an output could not be written).
    Observer(ObserverError),
    /// A flight computer in another process failed or did not answer (`sil`).
    Remote {
        /// The UAV, 1-based.
        uav: usize,
        /// The time, s.
        t_s: f64,
        /// What went wrong.
        source: super::remote::RemoteError,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TeamSize { uavs } => write!(f, "a team has 1 to {MAX_UAVS} UAVs, not {uavs}"),
            Self::Model(e) | Self::Footprint(e) => write!(f, "{e}"),
            Self::Pilot { uav, source } => write!(f, "uav{uav}: {source}"),
            Self::TooManyGeofences => write!(f, "more than {MAX_GEOFENCES} geofences"),
            Self::Fences { uav, source } => write!(f, "uav{uav}: geofences: {source}"),
            Self::Scoring(e) => write!(f, "{e}"),
            Self::RecordGeofences => f.write_str(
                "--record-inputs: a recording does not carry geofences, and its replay would fly without them; \
                 record a scenario without [[geofences]]",
            ),
            Self::RecordPolicy { policy } => write!(
                f,
                "--record-inputs records UAV 1's flight computer, whose control the {} policy replaces; use firetrack or literal",
                policy.name()
            ),
            Self::Step { uav, t_s, source } => write!(f, "uav{uav} at {t_s} s: {source}"),
            Self::Recording(e) => write!(f, "{e}"),
            Self::Flight { uav, t_s, control, source } => {
                write!(f, "uav{uav} at {t_s} s: control {control:?} cannot be flown: {source}")
            }
            Self::Avoidability { uav, t_s, obstacle, source } => {
                write!(f, "uav{uav} at {t_s} s: avoidability of {obstacle}: {source}")
            }
            Self::Observer(e) => write!(f, "{e}"),
            Self::Remote { uav, t_s, source } => write!(f, "uav{uav} at {t_s} s: {source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::TeamSize { .. }
            | Self::TooManyGeofences
            | Self::RecordGeofences
            | Self::RecordPolicy { .. } => None,
            Self::Model(e) | Self::Footprint(e) => Some(e),
            Self::Pilot { source, .. } => Some(source),
            Self::Fences { source, .. } => Some(source),
            Self::Scoring(e) => Some(e),
            Self::Step { source, .. } => Some(source),
            Self::Recording(e) => Some(e),
            Self::Flight { source, .. } | Self::Avoidability { source, .. } => Some(source),
            Self::Observer(e) | Self::Remote { source: e, .. } => Some(e.as_ref()),
        }
    }
}

impl From<prediction::Error> for Error {
    fn from(e: prediction::Error) -> Self {
        Self::Scoring(e)
    }
}

impl From<recording::TickTooLarge> for Error {
    fn from(e: recording::TickTooLarge) -> Self {
        Self::Recording(e)
    }
}
