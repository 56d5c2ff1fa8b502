//! `cargo fuzz run asc`: see [`firetrack_fuzz::asc`] for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| firetrack_fuzz::asc(data));
