//! `cargo +nightly fuzz run npy`: see [`subdiv_fuzz::npy`].
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| subdiv_fuzz::npy(data));
