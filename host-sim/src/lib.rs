//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! - [`config`]: reading and writing the flight-computer configuration as TOML;
//! - [`fire`]: fire ground truth (arrival-time rasters, fronts, generator, replay);
//! - [`plot`]: PNG and SVG plots, text drawn with an embedded font.

pub mod config;
pub mod fire;
pub mod plot;
