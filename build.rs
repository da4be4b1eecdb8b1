//! Generates and compiles the C++ side of the `cxx` bridge (src/cxx_bridge.rs). The generated
//! headers land in `target/cxxbridge/` (`sfcnet/src/cxx_bridge.rs.h` and `rust/cxx.h`); the
//! CMake package installs them, so C++ users need no Rust tooling beyond cargo.
fn main() {
    cxx_build::bridge("src/cxx_bridge.rs").std("c++17").compile("sfcnet-cxxbridge");
    println!("cargo:rerun-if-changed=src/cxx_bridge.rs");
}
