//! The host side of firetrack: everything around the flight computer that needs `std`.
//!
//! The modules follow a run from the files it reads to the files it writes:
//!
//! - [`input`]: the bounds every reader of a user's file keeps, and how its errors quote the
//!   file;
//! - [`config`]: reading and writing the flight-computer configuration as TOML;
//! - [`fire`]: fire ground truth (arrival-time rasters, fronts, generator, replay);
//! - [`scenario`]: scenario files, and a file with the command line's overrides resolved into
//!   a run ([`sim::Setup`]) and its fire;
//! - [`sim`]: the simulation: several UAVs, each with its own flight computer, the datalink,
//!   faults and metrics, stepped tick by tick and shown to an [`sim::Observer`];
//! - [`output`]: what a run writes: the MCAP log and its map channels, the autopilots'
//!   telemetry log, `summary.json`;
//! - [`sweep`]: many runs of one scenario in parallel, merged into one table;
//! - [`predict_eval`]: prediction accuracy (eq 15) under full observation, the predictor
//!   against its baselines;
//! - [`plot`]: PNG and SVG plots, text drawn with an embedded font;
//! - [`fly`]: one UAV's flight computer as a live process: MAVLink 2 to its autopilot, the
//!   camera's detections, the team's datalink over UDP;
//! - [`sil`]: software in the loop: a run whose flight computers are `fly` processes, the
//!   simulator playing their autopilots, cameras and radio over real sockets.

pub mod config;
pub mod fire;
pub mod fly;
pub mod input;
pub mod output;
pub mod plot;
pub mod predict_eval;
pub mod scenario;
pub mod sil;
pub mod sim;
pub mod sweep;

/// Lets `core` use the CPU's wider vectors where it has them ([`firetrack_core::simd`]: AVX2 on
/// x86-64, for the network's batched inference): the same bits, faster. Returns whether it
/// could. Call once, at the start; `firetrack` does.
pub fn use_cpu_features() -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU and the operating system were just asked.
        #[allow(unsafe_code, reason = "core's promise: AVX2 detected")]
        unsafe {
            firetrack_core::simd::assume_avx2();
        }
        return true;
    }
    false
}
