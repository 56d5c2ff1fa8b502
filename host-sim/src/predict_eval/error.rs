//! Why a replay could not be set up or run: one line naming the fire, the field or the time.

use std::fmt;

use firetrack_core::{config, map, predict};

use super::MAX_TIME_S;
use crate::fire::contour;
use crate::input::bounded_number;
use crate::plot::format_time_s;
use crate::sim::MAX_TICKS;

/// Why [`Truth`](super::Truth), [`check`](super::check), [`run`](super::run) or
/// [`advance_front`](super::advance_front) failed. `name` fields hold the fire as messages
/// name it.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The raster never burns.
    NeverBurns {
        /// The fire.
        name: String,
    },
    /// The raster cannot be contoured.
    Contour {
        /// The fire.
        name: String,
        /// The extractor's refusal.
        source: contour::Error,
    },
    /// The raster's grid starts west or south of the mission area's origin.
    GridOutside {
        /// The fire.
        name: String,
        /// The grid's south-west corner, m.
        origin_m: (f64, f64),
    },
    /// No frame of the fronts file holds a ring.
    NoRing {
        /// The fire.
        name: String,
    },
    /// The recorded fire reaches west or south of the mission area's origin.
    FireOutside {
        /// The fire.
        name: String,
        /// The south-west corner of its rings' bounding box, m.
        lo_m: (f64, f64),
    },
    /// The fronts file has no frame at a Δk the replay needs.
    NoFrame {
        /// The fire.
        name: String,
        /// The time, s.
        t_s: f64,
    },
    /// The predictor's or the map's configuration is impossible.
    Config(config::Error),
    /// The belief map refused a front or a forecast.
    Map(map::Error),
    /// The predictor could not be built.
    Predictor(firetrack_core::Error),
    /// The predictor refused a step.
    Step(predict::Error),
    /// `tick_s` or `eval_every_s` is 0.
    ZeroInterval,
    /// Δk is not a whole number of ticks.
    TickMismatch {
        /// Δk (`predictor.sample_interval_s`), s.
        dk_s: u64,
        /// The tick, s.
        tick_s: u32,
    },
    /// The replay would end before the fire's first front.
    EndBeforeStart {
        /// The fire.
        name: String,
        /// The end, s.
        end_s: f64,
        /// The first front's time, s.
        start_s: f64,
    },
    /// The replay would be longer than [`MAX_TICKS`].
    TooManyTicks {
        /// The fire.
        name: String,
        /// Its first tick, s.
        start_s: f64,
        /// Its last, s.
        end_s: f64,
        /// The tick, s.
        tick_s: f64,
    },
    /// The replay would reach beyond [`MAX_TIME_S`].
    BeyondClock {
        /// The fire.
        name: String,
        /// Its end, s.
        end_s: f64,
    },
}

/// A time from a file as messages print it: short, even for 1e300 s.
fn time(t_s: f64) -> String {
    bounded_number(format_time_s(t_s), t_s)
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NeverBurns { name } => {
                write!(f, "{name}: no cell ever burns: there is no front to predict")
            }
            Self::Contour { name, source } => write!(f, "{name}: {source}"),
            Self::GridOutside { name, origin_m: (x0, y0) } => write!(
                f,
                "{name}: the grid starts at ({x0}, {y0}) m; the predictor's mission area starts at (0, 0) m \
                 (shift the grid's corner to x, y ≥ 0)"
            ),
            Self::NoRing { name } => write!(f, "{name}: no frame holds a ring: there is no front to predict"),
            Self::FireOutside { name, lo_m: (x0, y0) } => write!(
                f,
                "{name}: the fire reaches ({x0:.1}, {y0:.1}) m; the predictor's mission area starts at \
                 (0, 0) m (shift the coordinates to x, y ≥ 0)"
            ),
            Self::NoFrame { name, t_s } => write!(
                f,
                "{name}: no frame at {} s: predict-eval needs a frame every Δk (predictor.sample_interval_s)",
                format_time_s(*t_s)
            ),
            Self::Config(e) => write!(f, "{e}"),
            Self::Map(e) => write!(f, "{e}"),
            Self::Predictor(e) => write!(f, "{e}"),
            Self::Step(e) => write!(f, "{e}"),
            Self::ZeroInterval => {
                f.write_str("predict-eval: the tick and the evaluation interval must be at least 1 s")
            }
            Self::TickMismatch { dk_s, tick_s } => write!(
                f,
                "predict-eval: Δk = {dk_s} s (predictor.sample_interval_s) is not a whole number of {tick_s} s ticks"
            ),
            Self::EndBeforeStart { name, end_s, start_s } => write!(
                f,
                "predict-eval: the end, {} s, is before the first front of {name} ({} s)",
                time(*end_s),
                time(*start_s)
            ),
            Self::TooManyTicks { name, start_s, end_s, tick_s } => write!(
                f,
                "predict-eval: {name}: a replay from {} s to {} s is more than {} million ticks of {tick_s} s \
                 (give an earlier --end-s)",
                time(*start_s),
                time(*end_s),
                MAX_TICKS / 1_000_000
            ),
            Self::BeyondClock { name, end_s } => write!(
                f,
                "predict-eval: {name}: the replay reaches {} s, beyond {MAX_TIME_S} s, the last whole second \
                 the predictor's clock holds",
                time(*end_s)
            ),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Contour { source, .. } => Some(source),
            Self::Config(e) => Some(e),
            Self::Map(e) => Some(e),
            Self::Predictor(e) => Some(e),
            Self::Step(e) => Some(e),
            Self::NeverBurns { .. }
            | Self::GridOutside { .. }
            | Self::NoRing { .. }
            | Self::FireOutside { .. }
            | Self::NoFrame { .. }
            | Self::ZeroInterval
            | Self::TickMismatch { .. }
            | Self::EndBeforeStart { .. }
            | Self::TooManyTicks { .. }
            | Self::BeyondClock { .. } => None,
        }
    }
}
