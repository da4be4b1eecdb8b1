#![no_main]
//! Fuzzes `targets::pipeline_json` (see `fuzz/targets.rs`).

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::pipeline_json(data));
