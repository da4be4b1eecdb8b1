//! Embeds the shipped model, and (feature `cxx`) generates and compiles the C++ side of the `cxx`
//! bridge (src/frontends/cxx_bridge.rs). The generated headers land in `target/cxxbridge/`
//! (`sfcnet/src/frontends/cxx_bridge.rs.h` and `rust/cxx.h`); the CMake package installs them,
//! so C++ users need no Rust tooling beyond cargo.
fn main() {
    #[cfg(feature = "cxx")]
    {
        cxx_build::bridge("src/frontends/cxx_bridge.rs").std("c++17").compile("sfcnet-cxxbridge");
        println!("cargo:rerun-if-changed=src/frontends/cxx_bridge.rs");
    }
    // The shipped model is embedded when present (src/detect/learned/mod.rs); a checkout without
    // it still builds, and `LearnedDetector::embedded` then says so.
    println!("cargo::rustc-check-cfg=cfg(sfcnet_embedded_model)");
    println!("cargo:rerun-if-changed=models/sfcnet-dgcnn.sfm");
    if std::path::Path::new("models/sfcnet-dgcnn.sfm").exists() {
        println!("cargo:rustc-cfg=sfcnet_embedded_model");
    }
}
