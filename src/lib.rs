//! # sfcnet
//!
//! Sharp-feature detection and consolidation for raw 3D point clouds, after SFCNet. Every point
//! gets a sharp/smooth label and a sharpness score, and every sharp point a displacement that
//! moves it onto its crease.
//!
//! The crate follows the data flow, one module per stage:
//! [`io`] (read) → [`normalize`] → [`neighbors`] → [`detect`] → [`consolidate`] → write.
//!
//! ```
//! use sfcnet::{detect::{detect_cloud, ClassicDetector}, PointCloud};
//! // A folded sheet: two planes meeting at a right-angle crease along x = 0.
//! let mut pts = Vec::new();
//! for i in 0..40 { for j in 0..20 {
//!     let (u, v) = (i as f32 / 20.0 - 1.0, j as f32 / 20.0);
//!     pts.push(if u < 0.0 { [u, v, 0.0] } else { [0.0, v, u] });
//! }}
//! let f = detect_cloud(&pts, &ClassicDetector::default()).unwrap();
//! assert!(f.detection.sharp_count() > 0);
//! ```
#![warn(missing_docs)]

pub mod abc;
pub mod cloud;
pub mod consolidate;
pub mod curves;
pub mod cxx_bridge;
pub mod detect;
pub mod eval;
pub mod extract;
pub mod ffi;
pub mod graph;
pub mod handoff;
pub mod io;
pub mod learned;
pub mod mesh;
pub mod metrics;
pub mod mlx;
pub mod neighbors;
pub mod normalize;
pub mod ops;
pub mod oracle;
pub mod output;
pub mod pipeline;
pub mod progress;
pub mod render;
pub mod sampling;
pub mod scan;
pub mod shapes;
pub mod synth;

pub use cloud::{Attribute, PointCloud, Scalar};
pub use normalize::Normalization;

use thiserror::Error;

/// Any sfcnet error.
#[derive(Debug, Error)]
pub enum Error {
    /// Reading or writing a file.
    #[error(transparent)]
    Io(#[from] io::IoError),
    /// An inconsistent cloud.
    #[error(transparent)]
    Cloud(#[from] cloud::CloudError),
    /// Normalisation.
    #[error(transparent)]
    Normalize(#[from] normalize::NormalizeError),
    /// Neighbourhood queries.
    #[error(transparent)]
    Neighbors(#[from] neighbors::NeighborError),
    /// Detection.
    #[error(transparent)]
    Detect(#[from] detect::DetectError),
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
