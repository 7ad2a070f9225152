//! `cargo +nightly fuzz run claims`: see [`subdiv_fuzz::claims`].
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| subdiv_fuzz::claims(data));
