//! `cargo +nightly fuzz run csv`: see [`subdiv_fuzz::csv`].
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| subdiv_fuzz::csv(data));
