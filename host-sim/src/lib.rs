//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! - [`input`]: the bounds every reader of a user's file keeps, and how its errors quote the
//!   file;
//! - [`config`]: reading and writing the flight-computer configuration as TOML;
//! - [`fire`]: fire ground truth (arrival-time rasters, fronts, generator, replay);
//! - [`plot`]: PNG and SVG plots, text drawn with an embedded font;
//! - [`predict_eval`]: prediction accuracy (eq 15) under full observation, the predictor
//!   against its baselines;
//! - [`sim`]: the simulation: several UAVs, each with its own flight computer, the datalink,
//!   metrics and the MCAP log.

pub mod config;
pub mod fire;
pub mod input;
pub mod plot;
pub mod predict_eval;
pub mod sim;
