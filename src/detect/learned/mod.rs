//! The learned detector (SFCNet): a network on `burn` that labels every point sharp or smooth
//! and regresses its displacement onto the crease, trained with the point-to-feature oracle.
//!
//! Data flow inside the detector: normalised points → canonical-density voxel subsample and its
//! k-d-tree graphs ([`graph`], [`input`]) → backbone descriptors per subsample point, tile by
//! tile with an exact halo ([`network`]) → query layer and heads for every original point, in
//! chunks → labels, scores and displacements.
//!
//! The shipped model is embedded in the library ([`LearnedDetector::embedded`]); any other model
//! file loads with [`LearnedDetector::from_file`]. Design decisions are in
//! `docs/learned-design.md`.

pub mod file;
pub mod graph;
pub mod host;
pub mod input;
pub mod loss;
pub mod network;
pub mod plot;
pub mod refine;
pub mod stream;
pub mod train;

use std::path::Path;

/// The tensor device that models run on ([`device`] makes one by name).
pub use burn::tensor::Device;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::detect::{DetectError, Detection, Detector};
use crate::geometry::neighbors::NeighborError;
pub use file::ModelMeta;
pub use network::{SfcNet, Widths};

/// Errors of the learned detector and its training.
#[derive(Debug, Error, PartialEq)]
pub enum LearnedError {
    /// The cloud has no point.
    #[error("the cloud has no point")]
    Empty,
    /// A coordinate is NaN or infinite.
    #[error("point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// An invalid configuration value.
    #[error("invalid model configuration: {0}")]
    Config(String),
    /// A model file that cannot be used (what and where is in the message).
    #[error("model: {0}")]
    Model(String),
    /// The tensor backend failed.
    #[error("tensor backend: {0}")]
    Backend(String),
    /// Neighbourhoods could not be built.
    #[error(transparent)]
    Neighbors(#[from] NeighborError),
    /// Training failed (data, checkpoint, log).
    #[error("training: {0}")]
    Train(String),
}

impl From<LearnedError> for DetectError {
    fn from(e: LearnedError) -> DetectError {
        match e {
            LearnedError::Neighbors(n) => DetectError::Neighbors(n),
            other => DetectError::Parameter { name: "learned", reason: other.to_string() },
        }
    }
}

/// Which backbone a model uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backbone {
    /// Factorised EdgeConv layers on the subsample's kNN graph, with a local context max.
    Dgcnn,
    /// A PointNet over each subsample point's local patch.
    PcpNet,
}

impl std::str::FromStr for Backbone {
    type Err = LearnedError;
    fn from_str(s: &str) -> Result<Backbone, LearnedError> {
        match s {
            "dgcnn" => Ok(Backbone::Dgcnn),
            "pcpnet" => Ok(Backbone::PcpNet),
            _ => Err(LearnedError::Config(format!("unknown backbone {s:?} (dgcnn, pcpnet)"))),
        }
    }
}

/// Architecture and input settings of a model (stored in the model file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// The backbone.
    pub backbone: Backbone,
    /// Side of the canonical-density voxel, normalised frame.
    pub voxel: f32,
    /// Neighbours of the EdgeConv graph (the point included).
    pub k: usize,
    /// Neighbours of the context max (DGCNN).
    pub k_ctx: usize,
    /// Points per PCPNet patch.
    pub k_patch: usize,
    /// Subsample points each original point is answered from.
    pub k_query: usize,
    /// Rotate PCPNet patches into their principal frame.
    pub pca_align: bool,
    /// Layer widths.
    pub widths: Widths,
    /// Whether the displacement head was trained; a model trained without it (the ablation)
    /// predicts zero displacement instead of its untrained head's output. Files written before
    /// the field existed have `true`.
    #[serde(default = "trained_displacement")]
    pub displacement: bool,
}

fn trained_displacement() -> bool {
    true
}

impl ModelConfig {
    /// The defaults of a backbone, the shipped model's architecture for DGCNN (128 channels
    /// with shape features; 64 plain channels for PCPNet, which takes no shape features). See
    /// `docs/learned-design.md` for how they were chosen.
    pub fn new(backbone: Backbone) -> ModelConfig {
        let dgcnn = backbone == Backbone::Dgcnn;
        ModelConfig {
            backbone,
            voxel: DEFAULT_VOXEL,
            k: 16,
            k_ctx: 32,
            k_patch: 32,
            k_query: 8,
            pca_align: false,
            widths: Widths {
                channels: if dgcnn { 128 } else { 64 },
                context: 64,
                query: 128,
                head: 64,
                shape_features: dgcnn,
                query_planes: 0,
            },
            displacement: true,
        }
    }

    /// Checks ranges.
    ///
    /// # Errors
    /// [`LearnedError::Config`] naming the value.
    pub fn validate(&self) -> Result<(), LearnedError> {
        let bad = |m: String| Err(LearnedError::Config(m));
        if !(self.voxel.is_finite() && self.voxel > 1e-4 && self.voxel < 1.0) {
            return bad(format!("voxel {} must lie in (1e-4, 1)", self.voxel));
        }
        for (name, v) in [("k", self.k), ("k_ctx", self.k_ctx), ("k_patch", self.k_patch), ("k_query", self.k_query)] {
            if !(1..=256).contains(&v) {
                return bad(format!("{name} = {v} must lie in 1..=256"));
            }
        }
        let w = &self.widths;
        for (name, v) in [("channels", w.channels), ("context", w.context), ("query", w.query), ("head", w.head)] {
            if !(2..=4096).contains(&v) {
                return bad(format!("width {name} = {v} must lie in 2..=4096"));
            }
        }
        if w.query_planes > 64 {
            return bad(format!("query_planes = {} must lie in 0..=64", w.query_planes));
        }
        if w.shape_features && self.backbone == Backbone::PcpNet {
            return bad("shape features are an input of the DGCNN backbone only".into());
        }
        Ok(())
    }
}

/// Default canonical voxel side, finer than the point spacing of a 10k-point training cloud, so
/// that the subsample keeps nearly every point of such a cloud and two creases 0.02–0.04 apart
/// (a step, a groove, a chamfer band) are better separated than at the earlier 0.045; 0.025 is
/// better only on the real ABC models and worse on the generated parts (the ablation is in
/// `docs/learned-design.md`, "Resolution for close creases").
pub const DEFAULT_VOXEL: f32 = 0.03;

/// Most test-time passes [`LearnedDetector::with_passes`] accepts (more only costs time).
pub const MAX_PASSES: usize = 16;

/// Test-time passes of a detector built without [`LearnedDetector::with_passes`], and of every
/// interface's default (CLI, operations, C ABI, PCL filters).
///
/// Two: the second pass (a turned view on a shifted voxel grid) raises test F1 by about one
/// point (docs/results.md, Table 2), a third by 0.2–1.0 more with the model shipped 2026-12-24
/// (docs/results.md, its section) for half as much time again. Three
/// were the default while the subsample's voxel was 0.045; at the finer voxel 0.03 a pass costs
/// more, and two passes keep the default call's time near what three took before, at F1 within
/// 0.35 of three on the test splits (docs/learned-design.md, "Test-time passes"). The passes of
/// a cloud of moderate size run side by side ([`input::PARALLEL_PASSES_MAX_POINTS`]).
/// `with_passes(1)` is the plain network.
pub const DEFAULT_PASSES: usize = 2;

/// Default number of subsample points per tile (before the halo).
pub const DEFAULT_TILE_POINTS: usize = 60_000;

/// The CPU device of a backend name (`flex`, or `ndarray` when built with that feature).
///
/// # Errors
/// An unknown or not-compiled-in backend.
pub fn device(name: &str) -> Result<Device, LearnedError> {
    match name {
        "flex" => Ok(Device::flex()),
        #[cfg(feature = "ndarray")]
        #[allow(deprecated)]
        "ndarray" => Ok(Device::ndarray()),
        _ => Err(LearnedError::Config(format!(
            "unknown backend {name:?}; this build has: flex{}",
            if cfg!(feature = "ndarray") { ", ndarray" } else { "" }
        ))),
    }
}

/// The shipped model's bytes, embedded at build time.
#[cfg(sfcnet_embedded_model)]
pub const EMBEDDED_MODEL: Option<&[u8]> =
    Some(include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sfcnet-dgcnn.sfm")));
/// The shipped model's bytes (this build has none: `models/sfcnet-dgcnn.sfm` was missing).
#[cfg(not(sfcnet_embedded_model))]
pub const EMBEDDED_MODEL: Option<&[u8]> = None;

/// The learned detector: a trained network and its settings.
pub struct LearnedDetector {
    net: SfcNet,
    meta: ModelMeta,
    device: Device,
    threshold: f32,
    tile_points: usize,
    passes: usize,
    thin_to: Option<usize>,
    refine: Option<refine::Refinement>,
}

/// Training cloud size assumed for a model whose record names none: the mean of the default
/// training range (10 000 to 20 000 points).
pub const DEFAULT_TRAINING_POINTS: usize = 15_000;

/// Band half-width assumed for a model whose record names none (the training default).
pub const DEFAULT_TRAINING_D_MAX: f32 = 0.03;

/// The band half-width `d_max` (normalised units) a model was trained to label, from its
/// metadata, or [`DEFAULT_TRAINING_D_MAX`].
pub fn training_d_max(meta: &ModelMeta) -> f32 {
    match meta.training["config"]["d_max"].as_f64() {
        Some(d) if d.is_finite() && d > 0.0 => d as f32,
        _ => DEFAULT_TRAINING_D_MAX,
    }
}

/// The mean training cloud size (`--points MIN MAX`) recorded in a model's metadata, or
/// [`DEFAULT_TRAINING_POINTS`].
pub fn training_points(meta: &ModelMeta) -> usize {
    let p = &meta.training["config"]["points"];
    match (p[0].as_u64(), p[1].as_u64()) {
        (Some(a), Some(b)) if a > 0 && b >= a => ((a + b) / 2) as usize,
        _ => DEFAULT_TRAINING_POINTS,
    }
}

impl LearnedDetector {
    /// Wraps a network.
    pub fn new(net: SfcNet, meta: ModelMeta, device: Device) -> LearnedDetector {
        let threshold = meta.threshold;
        let thin_to = Some(training_points(&meta));
        let refine = Some(refine::Refinement::default());
        LearnedDetector {
            net,
            meta,
            device,
            threshold,
            tile_points: DEFAULT_TILE_POINTS,
            passes: DEFAULT_PASSES,
            thin_to,
            refine,
        }
    }

    /// The model embedded in the library, on the default (flex) device.
    ///
    /// # Errors
    /// A build without the embedded model, or a damaged one.
    pub fn embedded() -> Result<LearnedDetector, LearnedError> {
        Self::embedded_on(Device::flex())
    }

    /// The embedded model on `device`.
    ///
    /// # Errors
    /// As [`LearnedDetector::embedded`].
    pub fn embedded_on(device: Device) -> Result<LearnedDetector, LearnedError> {
        let bytes = EMBEDDED_MODEL.ok_or_else(|| {
            LearnedError::Model(
                "this build has no embedded model (models/sfcnet-dgcnn.sfm was missing at build time); pass --model"
                    .into(),
            )
        })?;
        let (net, meta) = file::from_bytes(bytes, "embedded model", &device)?;
        Ok(LearnedDetector::new(net, meta, device))
    }

    /// A model file.
    ///
    /// # Errors
    /// Unreadable, truncated, corrupted or incompatible file.
    pub fn from_file(path: &Path, device: Device) -> Result<LearnedDetector, LearnedError> {
        let (net, meta) = file::load(path, &device)?;
        Ok(LearnedDetector::new(net, meta, device))
    }

    /// Overrides the probability threshold.
    ///
    /// # Errors
    /// A threshold outside (0, 1).
    pub fn with_threshold(mut self, t: f32) -> Result<LearnedDetector, LearnedError> {
        if !(t > 0.0 && t < 1.0) {
            return Err(LearnedError::Config(format!("threshold {t} must lie in (0, 1)")));
        }
        self.threshold = t;
        Ok(self)
    }

    /// Sets the subsample points per tile (smaller bounds memory; the answer does not change).
    pub fn with_tile_points(mut self, n: usize) -> LearnedDetector {
        self.tile_points = n.max(1);
        self
    }

    /// Sets the number of test-time passes, each on a turned view and a shifted voxel grid, whose outputs are
    /// averaged (1 is the plain network, [`DEFAULT_PASSES`] the default; `n` passes cost `n`× the time).
    ///
    /// # Errors
    /// Zero passes, or more than [`MAX_PASSES`].
    pub fn with_passes(mut self, n: usize) -> Result<LearnedDetector, LearnedError> {
        if n == 0 || n > MAX_PASSES {
            return Err(LearnedError::Config(format!("passes {n} must lie in 1..={MAX_PASSES}")));
        }
        self.passes = n;
        Ok(self)
    }

    /// Sets the cloud size whose voxel occupancy the network sees at most: a cloud of more
    /// points is subsampled as if `n` of its points had been drawn at random (every point is
    /// still answered). `None` subsamples every occupied voxel.
    ///
    /// The default is the model's mean training cloud size ([`training_points`]). Why: a voxel
    /// subsample of a dense scan fills every voxel the surface touches, slivers included,
    /// which no training cloud of 10k–20k points does; its graph neighbourhoods are then
    /// smaller, and some parts were answered differently (on 20 test parts at 10k and 1M
    /// points, 16 were within 0.03 in F1 without thinning, 19 with it, at the same mean; see
    /// docs/learned-detector.md, density). [`crate::detect::learned::graph::voxel_subsample_thinned`] says
    /// why the thinned subsample is distributed as a sparser cloud's.
    ///
    /// # Errors
    /// `Some(0)`.
    pub fn with_thinning(mut self, n: Option<usize>) -> Result<LearnedDetector, LearnedError> {
        if n == Some(0) {
            return Err(LearnedError::Config("thinning to 0 points: pass a positive cloud size, or none".into()));
        }
        self.thin_to = n;
        Ok(self)
    }

    /// Sets the band refinement ([`refine::refine_labels`]): the labels re-decided as the
    /// distance test they are defined by, against the crease lines of the consolidated
    /// points. On by default with [`refine::Refinement::default`]; `None` labels by the
    /// network's probability alone.
    ///
    /// # Errors
    /// Invalid settings ([`refine::Refinement::validate`]).
    pub fn with_refinement(mut self, r: Option<refine::Refinement>) -> Result<LearnedDetector, LearnedError> {
        if let Some(r) = &r {
            r.validate()?;
        }
        self.refine = r;
        Ok(self)
    }

    /// The refinement [`LearnedDetector::with_refinement`] set (`None`: off).
    pub fn refinement(&self) -> Option<refine::Refinement> {
        self.refine
    }

    /// The cloud size [`LearnedDetector::with_thinning`] set (`None`: no thinning).
    pub fn thinning(&self) -> Option<usize> {
        self.thin_to
    }

    /// The model's metadata.
    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// The network.
    pub fn net(&self) -> &SfcNet {
        &self.net
    }

    /// Raw network output for normalised points (logits, displacements).
    ///
    /// # Errors
    /// As [`input::infer`].
    pub fn raw(&self, points: &[[f32; 3]]) -> Result<input::RawOutput, LearnedError> {
        input::infer_thinned(
            &self.net,
            &self.meta.config,
            points,
            self.tile_points,
            self.passes,
            self.keep(points),
            &self.device,
        )
    }

    /// The fraction of a cloud's points thinning keeps (≥ 1: a cloud no larger than the target).
    fn keep(&self, points: &[[f32; 3]]) -> f64 {
        self.thin_to.map_or(1.0, |n| n as f64 / points.len().max(1) as f64)
    }

    /// Labels and displacements of normalised points: the network, then the refinement.
    ///
    /// # Errors
    /// As [`input::infer`].
    pub fn detect_normalized(&self, points: &[[f32; 3]]) -> Result<Detection, LearnedError> {
        let raw = self.raw(points)?;
        let mut det = detection_of(&raw, self.threshold);
        if let Some(r) = &self.refine {
            let d_max = training_d_max(&self.meta);
            let refined = refine::refine_labels(
                points,
                &det.score,
                &raw.displacement,
                self.threshold,
                d_max,
                self.keep(points),
                r,
            )?;
            det.sharp = refined.sharp;
            det.displacement = refined.displacement;
        }
        Ok(det)
    }
}

/// Logistic function.
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Labels from raw output at probability threshold `t`.
pub fn detection_of(raw: &input::RawOutput, t: f32) -> Detection {
    let score: Vec<f32> = raw.logits.iter().map(|&l| sigmoid(l)).collect();
    let sharp: Vec<bool> = score.iter().map(|&s| s > t).collect();
    let displacement = raw.displacement.iter().zip(&sharp).map(|(d, &s)| if s { *d } else { [0.0; 3] }).collect();
    Detection { sharp, score, displacement }
}

impl Detector for LearnedDetector {
    fn name(&self) -> &str {
        "learned"
    }

    fn detect(&self, points: &[[f32; 3]]) -> Result<Detection, DetectError> {
        Ok(self.detect_normalized(points)?)
    }

    fn as_learned(&self) -> Option<&LearnedDetector> {
        Some(self)
    }
}
