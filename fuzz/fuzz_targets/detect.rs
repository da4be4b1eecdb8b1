#![no_main]
//! Fuzzes detection on any finite point set, degenerate ones included (see `targets::detect`).

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|input: targets::CloudInput| targets::detect(input));
