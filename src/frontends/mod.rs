//! The ways into the library besides Rust calls: the operation registry and what is built on
//! it (MeshLab scripts, YAML/JSON pipelines), the C ABI and the C++ API. Every one of them
//! builds its detector from [`crate::detect::DetectorConfig`], so all share one set of defaults.

#[cfg(feature = "cxx")]
pub mod cxx_bridge;
pub mod ffi;
pub mod mlx;
pub mod ops;
pub mod pipeline;
