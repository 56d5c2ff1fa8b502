//! The flight computer of a fixed-wing UAV that tracks a spreading wildfire front.
//!
//! `#![no_std]`, no allocator, no panics: every buffer has a capacity fixed at compile time,
//! every failure is a typed error of the module that refused (each converts into the crate's
//! [`Error`] with `From`), and a rejected input leaves state untouched. There is no clock
//! inside: callers pass the time ([`time`]), so a replay is deterministic and the firmware
//! honest.
//!
//! The modules follow the data flow of one control tick:
//!
//! - [`time`]: time is `f32` seconds since ignition, given at every step; the longest mission
//!   it resolves (12 h) and which tick periods keep it exact;
//! - [`math`]: single-precision kernels (`sqrt`, `sin_cos`, `tan`) that give the same bits on
//!   the host and on a Cortex-M4F;
//! - [`geometry`]: points and vectors in the local ENU ground frame;
//! - [`frame`]: ENU (ours) and NED (the autopilots') as distinct types; heading ↔ course;
//! - [`geo`]: WGS84 latitude/longitude ↔ the local frame about a chosen origin;
//! - [`camera`]: the camera footprint and the field-of-view test (eq 21–25);
//! - [`uav`]: the UAV kinematics (eq 16–20);
//! - [`map`]: the fire belief map: rings of fire points, observations folded in, zones (eq 38);
//! - [`nn`]: the predictor's multilayer perceptron, `f32` and Q16.16, with its optimiser;
//! - [`predict`]: the fire-spread predictor: history, training pairs, sliced retraining (§2.4);
//! - [`reduce`]: VFL-FE, the vertex-based reduction of the fire line (chapter 5);
//! - [`reflex`]: the local obstacle reflex;
//! - [`cost`]: the tracking cost of one planning stage and its gradient (eq 26–44);
//! - [`plan`]: the bounded-iteration receding-horizon planner;
//! - [`link`]: the datalink message, the ground station's fence message, and their checked
//!   wire formats;
//! - [`tracker`]: the flight-computer facade, one `step` per control tick;
//! - [`autopilot`]: the tick's control as PX4 offboard and ArduPlane GUIDED setpoints, streamed;
//! - [`mavlink`]: the MAVLink 2 frames those setpoints travel in;
//! - [`record`]: recordings of a tracker's ticks, replayed bit for bit on the firmware;
//! - [`config`]: every parameter, with the dissertation's values as defaults.
//!
//! # Panics
//! Never, in non-test code: the crate denies `unwrap`, `expect`, `panic!` and slice indexing.
#![cfg_attr(not(test), no_std)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

// The configuration's serde form holds internally tagged enums (`kind = "extents"`), which serde
// deserializes only with an allocator: the feature is for the host's files.
#[cfg(all(feature = "serde", target_os = "none"))]
compile_error!(
    "firetrack-core's `serde` feature is for the host: its internally tagged enums need serde's `alloc`; build bare-metal targets without it"
);

pub mod autopilot;
pub mod camera;
pub mod config;
pub mod cost;
mod error;
pub mod frame;
pub mod geo;
pub mod geometry;
mod in_place;
mod invariant;
pub mod link;
pub mod map;
pub mod math;
pub mod mavlink;
pub mod nn;
pub mod plan;
pub mod predict;
pub mod record;
pub mod reduce;
pub mod reflex;
#[cfg(target_arch = "x86_64")]
pub mod simd;
pub mod time;
pub mod tracker;
pub mod uav;
pub mod validate;

pub use error::Error;
pub use geometry::Vec2;

/// The README's firmware example, compiled and run as a doctest of [`tracker::Tracker`].
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeExample;
