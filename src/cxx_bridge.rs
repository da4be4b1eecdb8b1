//! The C++ API through `cxx`: `sfcnet::rs::detect(xyz, k, threshold)` returns an owned
//! `Detection` (a `rust::Box`, freed by its destructor) or throws `rust::Error` with the
//! library's message. Include `sfcnet/src/cxx_bridge.rs.h` (installed by the CMake package).

use crate::detect::{ClassicDetector, ClassicParams, Threshold, detect_cloud};

#[cxx::bridge(namespace = "sfcnet::rs")]
mod bridge {
    extern "Rust" {
        /// The result of one detection.
        type Detection;

        /// Detects sharp features in packed `x y z` floats (length a multiple of 3) with the
        /// classic detector: `k` neighbours, a fixed `threshold` in [0,1] or the adaptive one
        /// when negative.
        fn detect(xyz: &[f32], k: u32, threshold: f32) -> Result<Box<Detection>>;
        /// Number of points.
        fn size(self: &Detection) -> usize;
        /// Number of sharp points.
        fn sharp_count(self: &Detection) -> usize;
        /// 1 for sharp, 0 for smooth, one per point.
        fn labels(self: &Detection) -> &[u8];
        /// Sharpness scores in [0,1].
        fn scores(self: &Detection) -> &[f32];
        /// Consolidated positions, packed `x y z`.
        fn consolidated(self: &Detection) -> &[f32];
        /// The library version.
        fn version() -> &'static str;
    }
}

/// The result of one detection, owned by C++ through `rust::Box`.
pub struct Detection {
    labels: Vec<u8>,
    scores: Vec<f32>,
    consolidated: Vec<f32>,
}

fn detect(xyz: &[f32], k: u32, threshold: f32) -> Result<Box<Detection>, String> {
    if !xyz.len().is_multiple_of(3) {
        return Err(format!("xyz has {} floats, not a multiple of 3", xyz.len()));
    }
    let pts: Vec<[f32; 3]> = xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(format!("point {i} has a NaN or infinite coordinate"));
    }
    let rule = if threshold < 0.0 { Threshold::default() } else { Threshold::Fixed(threshold) };
    let det = ClassicDetector::new(ClassicParams { k: k as usize, threshold: rule });
    let f = detect_cloud(&pts, &det).map_err(|e| e.to_string())?;
    Ok(Box::new(Detection {
        labels: f.detection.sharp.iter().map(|&s| s as u8).collect(),
        scores: f.detection.score,
        consolidated: f.consolidated.iter().flatten().copied().collect(),
    }))
}

impl Detection {
    fn size(&self) -> usize {
        self.labels.len()
    }

    fn sharp_count(&self) -> usize {
        self.labels.iter().filter(|&&l| l == 1).count()
    }

    fn labels(&self) -> &[u8] {
        &self.labels
    }

    fn scores(&self) -> &[f32] {
        &self.scores
    }

    fn consolidated(&self) -> &[f32] {
        &self.consolidated
    }
}

fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
