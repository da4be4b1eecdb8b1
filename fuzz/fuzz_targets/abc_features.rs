#![no_main]
//! Fuzzes `targets::abc_features` (see `fuzz/targets.rs`).

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::abc_features(data));
