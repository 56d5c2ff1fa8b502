//! `cargo fuzz run scenario_toml`: see [`firetrack_fuzz::scenario_toml`] for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| firetrack_fuzz::scenario_toml(data));
