//! The crate's one error: every module's error converts into it with `From`, so a caller
//! that drives several modules can use `?` throughout and still match on where it failed.

use crate::{autopilot, config, cost, geo, link, map, plan, predict, record, tracker, uav};

/// Every failure of the flight computer, by the module that refused.
///
/// Each variant wraps that module's own error, which [`core::error::Error::source`] returns
/// and [`Display`](core::fmt::Display) prints. New modules add variants, so a match outside
/// this crate needs a wildcard arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is impossible.
    Config(config::Error),
    /// A geographic origin was refused.
    Geo(geo::Error),
    /// The UAV model refused its input.
    Uav(uav::Error),
    /// The belief map refused an input.
    Map(map::Error),
    /// The predictor refused a call.
    Predict(predict::Error),
    /// The tracking cost could not be prepared.
    Cost(cost::Error),
    /// The planner refused to plan.
    Plan(plan::Error),
    /// A datalink or fence message failed to decode.
    Link(link::DecodeError),
    /// The tracker refused a tick's input.
    Tracker(tracker::Error),
    /// The tracker refused a set of geofences.
    Fence(tracker::FenceError),
    /// An autopilot setpoint could not be made.
    Autopilot(autopilot::Error),
    /// A recording could not be read.
    Record(record::Error),
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Config(e) => e.fmt(f),
            Self::Geo(e) => e.fmt(f),
            Self::Uav(e) => e.fmt(f),
            Self::Map(e) => e.fmt(f),
            Self::Predict(e) => e.fmt(f),
            Self::Cost(e) => e.fmt(f),
            Self::Plan(e) => e.fmt(f),
            Self::Link(e) => e.fmt(f),
            Self::Tracker(e) => e.fmt(f),
            Self::Fence(e) => e.fmt(f),
            Self::Autopilot(e) => e.fmt(f),
            Self::Record(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for Error {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Config(e) => Some(e),
            Self::Geo(e) => Some(e),
            Self::Uav(e) => Some(e),
            Self::Map(e) => Some(e),
            Self::Predict(e) => Some(e),
            Self::Cost(e) => Some(e),
            Self::Plan(e) => Some(e),
            Self::Link(e) => Some(e),
            Self::Tracker(e) => Some(e),
            Self::Fence(e) => Some(e),
            Self::Autopilot(e) => Some(e),
            Self::Record(e) => Some(e),
        }
    }
}

/// `From` for each module error whose conversion lives here (the tracker's two sit beside
/// their types in [`tracker`]).
macro_rules! from_module_error {
    ($($variant:ident($source:ty)),* $(,)?) => {
        $(
            impl From<$source> for Error {
                fn from(e: $source) -> Self {
                    Self::$variant(e)
                }
            }
        )*
    };
}

from_module_error! {
    Config(config::Error),
    Geo(geo::Error),
    Uav(uav::Error),
    Map(map::Error),
    Predict(predict::Error),
    Cost(cost::Error),
    Plan(plan::Error),
    Link(link::DecodeError),
    Autopilot(autopilot::Error),
    Record(record::Error),
}

#[cfg(test)]
mod tests {
    use super::Error;
    use crate::{autopilot, config, cost, geo, link, map, plan, predict, record, tracker, uav};
    use core::error::Error as _;

    /// Each module error converts, prints as itself and is the source.
    fn converts<E: core::error::Error + Copy + Into<Error> + 'static>(e: E) -> Error {
        let top: Error = e.into();
        assert_eq!(top.to_string(), e.to_string());
        let source = top.source().and_then(|s| s.downcast_ref::<E>());
        assert!(source.is_some(), "{top:?} does not give its module error as the source");
        top
    }

    #[test]
    fn every_module_error_converts_with_its_message_and_source() {
        let field = config::Error { field: "map.zone_distance_m", problem: config::Problem::NotFinite };
        assert_eq!(converts(field), Error::Config(field));
        assert_eq!(converts(geo::Error::NotFinite), Error::Geo(geo::Error::NotFinite));
        assert_eq!(converts(uav::Error::NonFiniteState), Error::Uav(uav::Error::NonFiniteState));
        assert_eq!(converts(map::Error::NotSimple), Error::Map(map::Error::NotSimple));
        assert_eq!(converts(predict::Error::Busy), Error::Predict(predict::Error::Busy));
        assert_eq!(converts(cost::Error::NoTargets), Error::Cost(cost::Error::NoTargets));
        assert_eq!(converts(plan::Error::BadState), Error::Plan(plan::Error::BadState));
        assert_eq!(converts(link::DecodeError::Mac), Error::Link(link::DecodeError::Mac));
        assert_eq!(converts(tracker::Error::Time), Error::Tracker(tracker::Error::Time));
        assert_eq!(converts(tracker::FenceError::Replayed), Error::Fence(tracker::FenceError::Replayed));
        assert_eq!(converts(autopilot::Error::BadInput), Error::Autopilot(autopilot::Error::BadInput));
        assert_eq!(converts(record::Error::Truncated), Error::Record(record::Error::Truncated));
    }

    #[test]
    fn question_mark_lifts_a_module_error() {
        fn decode(bytes: &[u8]) -> Result<link::Message, Error> {
            Ok(link::Message::decode(bytes, &link::Key::new(&[7; 32]))?)
        }
        assert_eq!(decode(&[0; 3]), Err(Error::Link(link::DecodeError::Length)));
    }
}
