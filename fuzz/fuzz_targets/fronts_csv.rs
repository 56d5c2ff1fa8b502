//! `cargo fuzz run fronts_csv`: see [`firetrack_fuzz::fronts_csv`] for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| firetrack_fuzz::fronts_csv(data));
