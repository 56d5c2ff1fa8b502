//! `cargo fuzz run link_decode`: see [`firetrack_fuzz::link_decode`] for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| firetrack_fuzz::link_decode(data));
