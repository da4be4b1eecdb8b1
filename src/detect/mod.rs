//! Sharp-feature detectors and the interface they share.
//!
//! A [`Detector`] works in the normalised frame (see [`crate::geometry::normalize`]): it receives points in
//! [-1,1]^3 and returns, per point, a sharp label, a sharpness score in [0,1] and a displacement
//! towards the crease (zero for detectors that do not displace). [`detect_cloud`] wraps any
//! detector so that callers pass and receive the user's own coordinates.

pub mod classic;
pub mod config;
pub mod consolidate;
pub mod learned;

use thiserror::Error;

use crate::detect::consolidate::consolidate;
use crate::geometry::neighbors::NeighborError;
use crate::geometry::normalize::{Normalization, NormalizeError};

pub use classic::{ClassicDetector, ClassicParams, Threshold};
pub use config::{ConfigError, DetectorConfig, Method, ModelSource, Thinning};

/// Errors of detection.
#[derive(Debug, Error, PartialEq)]
pub enum DetectError {
    /// Neighbourhoods could not be built.
    #[error(transparent)]
    Neighbors(#[from] NeighborError),
    /// The cloud could not be normalised.
    #[error(transparent)]
    Normalize(#[from] NormalizeError),
    /// A parameter is out of its range.
    #[error("invalid parameter {name}: {reason}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The cloud is too small for the method.
    #[error("the cloud has {got} points; the method needs at least {need}")]
    TooSmall {
        /// Points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
}

/// Per-point output of a detector.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detection {
    /// Whether each point is near a sharp feature.
    pub sharp: Vec<bool>,
    /// Sharpness in [0,1] (higher is sharper); `sharp` is this score against a threshold.
    pub score: Vec<f32>,
    /// Displacement that moves a sharp point onto its crease; zero for smooth points.
    pub displacement: Vec<[f32; 3]>,
}

impl Detection {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.sharp.len()
    }

    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.sharp.is_empty()
    }

    /// Number of sharp points.
    pub fn sharp_count(&self) -> usize {
        self.sharp.iter().filter(|&&s| s).count()
    }
}

/// A sharp-feature detector working on normalised points.
pub trait Detector: Sync {
    /// A short name for logs and metadata (`classic`, `learned`).
    fn name(&self) -> &str;

    /// Labels, scores and displaces `points`, which are in the normalised frame.
    ///
    /// # Errors
    /// [`DetectError`] for clouds the method cannot handle or invalid parameters.
    fn detect(&self, points: &[[f32; 3]]) -> Result<Detection, DetectError>;

    /// This detector as the learned one, for what only it does (a streamed detection,
    /// [`crate::output::stream`]); `None` for every other method.
    fn as_learned(&self) -> Option<&learned::LearnedDetector> {
        None
    }
}

/// A detection expressed in the user's coordinates, with the consolidated positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    /// Labels, scores and displacements (displacements in input units).
    pub detection: Detection,
    /// Every input point, sharp ones moved by their displacement (input units).
    pub consolidated: Vec<[f32; 3]>,
    /// The transform that was used to normalise the input.
    pub normalization: Normalization,
}

/// Normalises `points`, runs `detector`, and maps the answer back to the input's coordinates.
///
/// # Example
/// ```
/// use sfcnet::detect::{detect_cloud, ClassicDetector};
/// let pts: Vec<[f32; 3]> = (0..200).map(|i| [(i % 20) as f32, (i / 20) as f32, 0.0]).collect();
/// let f = detect_cloud(&pts, &ClassicDetector::default()).unwrap();
/// assert_eq!(f.detection.len(), 200);
/// assert_eq!(f.consolidated.len(), 200);
/// ```
pub fn detect_cloud(points: &[[f32; 3]], detector: &dyn Detector) -> Result<Features, DetectError> {
    let norm = Normalization::fit(points)?;
    let local = norm.apply_all(points);
    let mut detection = detector.detect(&local)?;
    for (d, &s) in detection.displacement.iter_mut().zip(&detection.sharp) {
        *d = if s { norm.invert_vector(*d) } else { [0.0; 3] };
    }
    let consolidated = consolidate(points, &detection);
    Ok(Features { detection, consolidated, normalization: norm })
}

/// The features a cloud already carries, as `sfcnet detect` and `sfcnet data label` write
/// them: a `sharp` attribute, `dx dy dz` displacements (zero where missing) and a `sharpness`
/// score (the label where missing). `None` when the cloud has no `sharp` attribute.
///
/// # Errors
/// When the cloud cannot be normalised (no finite point).
pub fn features_from_attributes(cloud: &crate::PointCloud) -> Option<Result<Features, DetectError>> {
    let sharp = cloud.attribute("sharp")?;
    let norm = match Normalization::fit(cloud.positions()) {
        Ok(n) => n,
        Err(e) => return Some(Err(e.into())),
    };
    let n = cloud.len();
    let d: Vec<Vec<f64>> = ["dx", "dy", "dz"]
        .iter()
        .map(|c| cloud.attribute(c).map(|x| x.to_f64()).unwrap_or_else(|| vec![0.0; n]))
        .collect();
    let sharp: Vec<bool> = (0..n).map(|i| sharp.get(i) != 0.0).collect();
    let displacement: Vec<[f32; 3]> =
        (0..n).map(|i| if sharp[i] { [d[0][i] as f32, d[1][i] as f32, d[2][i] as f32] } else { [0.0; 3] }).collect();
    let score = cloud.attribute("sharpness").map_or_else(
        || sharp.iter().map(|&s| s as u8 as f32).collect(),
        |a| a.to_f64().iter().map(|&x| x as f32).collect(),
    );
    let detection = Detection { sharp, score, displacement };
    let consolidated = consolidate(cloud.positions(), &detection);
    Some(Ok(Features { detection, consolidated, normalization: norm }))
}

/// Why [`features_of`] failed.
#[derive(Debug, Error)]
pub enum FeaturesError {
    /// The detector could not be built.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Detection failed.
    #[error(transparent)]
    Detect(#[from] DetectError),
}

/// The features of `cloud`: those it carries ([`features_from_attributes`]), else detected
/// with the detector `config` builds. What every entry point that consolidates, extracts or
/// hands off calls, so that a detected cloud is never detected again.
///
/// # Errors
/// [`FeaturesError`] when the detector cannot be built or detection fails.
pub fn features_of(cloud: &crate::PointCloud, config: &DetectorConfig) -> Result<Features, FeaturesError> {
    if let Some(f) = features_from_attributes(cloud) {
        return Ok(f?);
    }
    Ok(detect_cloud(cloud.positions(), config.build()?.as_ref())?)
}
