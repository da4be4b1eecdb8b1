#![no_main]
//! Fuzzes the C ABI as a careless caller would use it (see `targets::c_abi`).

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|call: targets::AbiCall| targets::c_abi(call));
