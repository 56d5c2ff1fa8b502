//! Shared material of firetrack's integration tests, `no_std` so that the firmware example
//! links the same code the host tests run.
//!
//! - [`parity`]: the fixed sequence that the host and the Cortex-M firmware both run, compared
//!   bit for bit by `tests/firmware.rs`;
//! - [`setpoints`]: the autopilot setpoint streams built from a replay's outputs, digested so the
//!   firmware's frames compare with the host's;
//! - [`link`]: the test key the firmware's replay is sealed under, and the message it times;
//! - [`replay`]: the configurations its recordings are made and replayed under.
#![no_std]

pub mod link;
pub mod parity;
pub mod replay;
pub mod setpoints;
