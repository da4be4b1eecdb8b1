//! # sfcnet
//!
//! Sharp-feature detection and consolidation for raw 3D point clouds, after SFCNet. Every point
//! gets a sharp/smooth label and a sharpness score, and every sharp point a displacement that
//! moves it onto its crease.
//!
//! The crate follows the data flow read → normalise → neighbourhoods → detect → consolidate →
//! extract → hand off → write, one home per stage (the table below).
//!
//! ## Where each stage lives
//!
//! | stage | module |
//! |---|---|
//! | read and write files (PLY, PCD, XYZ, OBJ, LAS/LAZ, E57) | [`io`] |
//! | the cloud, meshes, the [-1,1]^3 frame, neighbourhoods, curves | [`geometry`] |
//! | detect (classic and learned) and consolidate | [`detect`] |
//! | extract primitives and the crease graph | [`extract`] |
//! | hand off to surface reconstruction | [`handoff`] |
//! | the annotated output cloud and pictures | [`output`] |
//! | ground truth: ABC models, generators, virtual scanner, oracle | [`groundtruth`] |
//! | metrics and the evaluation tables | [`eval`] |
//! | registry, MeshLab scripts, pipelines, C ABI, C++ API | [`frontends`] |
//!
//! `docs/architecture.md` has the same map with the files.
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

pub mod detect;
pub mod eval;
pub mod extract;
pub mod frontends;
pub mod geometry;
pub mod groundtruth;
pub mod handoff;
pub mod io;
pub mod output;
pub mod progress;

pub use geometry::cloud::{Attribute, PointCloud, Scalar};
pub use geometry::normalize::Normalization;

use thiserror::Error;

/// Any sfcnet error: every module's own error type converts into it with `?`, so code that
/// calls several stages (the C++ API, a user's tool) returns one type.
///
/// ```no_run
/// fn run() -> sfcnet::Result<()> {
///     let cloud = sfcnet::io::read_cloud("scan.pcd".as_ref(), None)?;
///     let detector = sfcnet::detect::DetectorConfig::default().build()?;
///     let features = sfcnet::detect::detect_cloud(cloud.positions(), detector.as_ref())?;
///     let annotated = sfcnet::output::annotate(&cloud, &features)?;
///     sfcnet::io::write_cloud("scan_features.ply".as_ref(), &annotated, None, Default::default())?;
///     Ok(())
/// }
/// ```
#[derive(Debug, Error)]
pub enum Error {
    /// Reading or writing a file.
    #[error(transparent)]
    Io(#[from] io::IoError),
    /// An inconsistent cloud.
    #[error(transparent)]
    Cloud(#[from] geometry::cloud::CloudError),
    /// Normalisation.
    #[error(transparent)]
    Normalize(#[from] geometry::normalize::NormalizeError),
    /// Neighbourhood queries.
    #[error(transparent)]
    Neighbors(#[from] geometry::neighbors::NeighborError),
    /// A B-spline's definition.
    #[error(transparent)]
    BSpline(#[from] geometry::curves::BSplineError),
    /// Detection.
    #[error(transparent)]
    Detect(#[from] detect::DetectError),
    /// A detector's configuration.
    #[error(transparent)]
    Config(#[from] detect::ConfigError),
    /// Features read back from a file's attributes or detected.
    #[error(transparent)]
    Features(#[from] detect::FeaturesError),
    /// The learned detector or its model file.
    #[error(transparent)]
    Learned(#[from] detect::learned::LearnedError),
    /// Writing a detection's results.
    #[error(transparent)]
    Output(#[from] output::DetectFileError),
    /// A picture.
    #[error(transparent)]
    Render(#[from] output::render::RenderError),
    /// The reconstruction hand-off.
    #[error(transparent)]
    Handoff(#[from] handoff::HandoffError),
    /// ABC-format ground truth.
    #[error(transparent)]
    Abc(#[from] groundtruth::abc::AbcError),
    /// The virtual scanner.
    #[error(transparent)]
    Scan(#[from] groundtruth::scan::ScanError),
    /// An evaluation.
    #[error(transparent)]
    Eval(#[from] eval::EvalError),
    /// A registry operation.
    #[error(transparent)]
    Op(#[from] frontends::ops::OpError),
    /// A MeshLab script.
    #[error(transparent)]
    Mlx(#[from] frontends::mlx::MlxError),
    /// A pipeline.
    #[error(transparent)]
    Pipeline(#[from] frontends::pipeline::PipelineError),
    /// An argument of a front end (the C++ API's inputs and options), named as the caller wrote it.
    #[error("{name}: {reason}")]
    Argument {
        /// The argument, as the front end names it (`xyz`, `config.k`).
        name: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
