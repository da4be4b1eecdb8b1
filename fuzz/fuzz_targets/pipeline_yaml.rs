#![no_main]
//! Fuzzes `targets::pipeline_yaml` (see `fuzz/targets.rs`).

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::pipeline_yaml(data));
