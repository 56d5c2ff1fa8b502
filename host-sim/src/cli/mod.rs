//! The `firetrack` subcommands other than `config`, one module per command group.
//!
//! Each command returns `Result<(), String>`: the error is the one line `main` prints after
//! `firetrack: ` before exiting with a failure status, and names what was wrong and where
//! (the file and line, or the flag).

pub mod fire;
pub mod interfaces;
pub mod output;
pub mod predict_eval;
pub mod scenario;
pub mod simulate;
pub mod sweep;
