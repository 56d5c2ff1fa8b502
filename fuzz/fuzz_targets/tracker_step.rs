//! `cargo fuzz run tracker_step`: see [`firetrack_fuzz::tracker_step`] for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| firetrack_fuzz::tracker_step(data));
