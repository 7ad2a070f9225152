//! `cargo +nightly fuzz run scheme_args`: see [`subdiv_fuzz::scheme_args`].
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| subdiv_fuzz::scheme_args(data));
