//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! - [`config`]: reading and writing the flight-computer configuration as TOML;
//! - [`fire`]: fire ground truth (arrival-time rasters, fronts, generator, replay).

pub mod config;
pub mod fire;
