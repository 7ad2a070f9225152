//! `cargo +nightly fuzz run mask_json`: see [`subdiv_fuzz::mask_json`].
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| subdiv_fuzz::mask_json(data));
