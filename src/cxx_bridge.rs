//! The C++ API through `cxx`: `sfcnet::rs::detect(xyz, config)` returns an owned `Detection`
//! (a `rust::Box`, freed by its destructor) or throws `rust::Error` with the library's message.
//! `sfcnet::rs::default_config()` is every interface's default ([`DetectorConfig::default`]:
//! the learned method with the embedded model). Include `sfcnet/src/cxx_bridge.rs.h`
//! (installed by the CMake package).

use crate::detect::{DetectorConfig, Method, Thinning, detect_cloud};

#[cxx::bridge(namespace = "sfcnet::rs")]
mod bridge {
    /// Detection options, as the library's `DetectorConfig` (the model is the embedded one).
    #[derive(Debug, Clone, Copy)]
    struct Config {
        /// 0: classic, 1: learned.
        method: u32,
        /// Classic: neighbours per point (≥ 3).
        k: u32,
        /// A fixed threshold (learned: probability in (0,1); classic: score in [0,1]);
        /// negative: the model's own, or the classic adaptive rule.
        threshold: f32,
        /// Learned: test-time passes (1 to 16).
        passes: u32,
        /// Learned: thinning of dense clouds (-1: the model's training size, 0: none, N points).
        thin: i64,
        /// Learned: the band refinement of the labels.
        refine: bool,
    }

    extern "Rust" {
        /// The result of one detection.
        type Detection;

        /// Every interface's default options.
        fn default_config() -> Config;
        /// Detects sharp features in packed `x y z` floats (length a multiple of 3).
        fn detect(xyz: &[f32], config: &Config) -> Result<Box<Detection>>;
        /// Number of points.
        fn size(self: &Detection) -> usize;
        /// Number of sharp points.
        fn sharp_count(self: &Detection) -> usize;
        /// 1 for sharp, 0 for smooth, one per point.
        fn labels(self: &Detection) -> &[u8];
        /// Sharpness scores in [0,1].
        fn scores(self: &Detection) -> &[f32];
        /// Displacements onto the crease (input units; zero for smooth points), packed `x y z`.
        fn displacements(self: &Detection) -> &[f32];
        /// Consolidated positions, packed `x y z`.
        fn consolidated(self: &Detection) -> &[f32];
        /// The library version.
        fn version() -> &'static str;
    }
}

use bridge::Config;

/// The result of one detection, owned by C++ through `rust::Box`.
pub struct Detection {
    labels: Vec<u8>,
    scores: Vec<f32>,
    displacements: Vec<f32>,
    consolidated: Vec<f32>,
}

fn default_config() -> Config {
    let d = DetectorConfig::default();
    Config {
        method: u32::from(d.method == Method::Learned),
        k: d.k as u32,
        threshold: d.threshold.unwrap_or(-1.0),
        passes: d.passes as u32,
        thin: d.thinning.to_signed(),
        refine: d.refine,
    }
}

fn config_of(c: &Config) -> Result<DetectorConfig, String> {
    let method = match c.method {
        0 => Method::Classic,
        1 => Method::Learned,
        m => return Err(format!("unknown method {m} (known: 0 = classic, 1 = learned)")),
    };
    Ok(DetectorConfig {
        method,
        k: c.k as usize,
        passes: c.passes as usize,
        thinning: Thinning::from_signed(c.thin),
        refine: c.refine,
        ..DetectorConfig::default()
    }
    .with_signed_threshold(c.threshold as f64))
}

fn detect(xyz: &[f32], config: &Config) -> Result<Box<Detection>, String> {
    if !xyz.len().is_multiple_of(3) {
        return Err(format!("xyz has {} floats, not a multiple of 3", xyz.len()));
    }
    let pts: Vec<[f32; 3]> = xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(format!("point {i} has a NaN or infinite coordinate"));
    }
    let det = config_of(config)?.build().map_err(|e| e.to_string())?;
    let f = detect_cloud(&pts, det.as_ref()).map_err(|e| e.to_string())?;
    Ok(Box::new(Detection {
        labels: f.detection.sharp.iter().map(|&s| s as u8).collect(),
        scores: f.detection.score,
        displacements: f.detection.displacement.iter().flatten().copied().collect(),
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

    fn displacements(&self) -> &[f32] {
        &self.displacements
    }

    fn consolidated(&self) -> &[f32] {
        &self.consolidated
    }
}

fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
