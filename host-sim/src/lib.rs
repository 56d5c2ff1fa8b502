//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! - [`config`]: reading and writing the flight-computer configuration as TOML;
//! - [`fire`]: fire ground truth (arrival-time rasters, fronts, generator, replay);
//! - [`plot`]: PNG and SVG plots, text drawn with an embedded font;
//! - [`sim`]: the simulation: several UAVs, each with its own flight computer, the datalink,
//!   metrics and the MCAP log.

pub mod config;
pub mod fire;
pub mod plot;
pub mod sim;
