//! What a run leaves behind: the observers that write it as it flies and the summary written
//! at its end.
//!
//! - [`mcap`]: the MCAP log for Foxglove (an [`Observer`](crate::sim::Observer)), and the
//!   recovery of a log cut off mid-run;
//! - [`map`]: the log's map channels (WGS84 fixes and GeoJSON) for a run with a geographic
//!   origin;
//! - [`tlog`]: each UAV's setpoint stream to its autopilot as a MAVLink telemetry log (an
//!   observer);
//! - [`summary`]: `summary.json`, from the run's [`Outcome`](crate::sim::Outcome).
//!
//! Each reads the run only through what [`crate::sim`] hands out; none of them steers it.

pub mod map;
pub mod mcap;
pub mod summary;
pub mod tlog;
