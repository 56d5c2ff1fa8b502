//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! - [`config`]: reading and writing the flight-computer configuration as TOML.

pub mod config;
