//! One detector configuration for every entry point: the CLI, the operation registry (and so
//! MeshLab scripts and pipelines), the C ABI, the C++ bridge and the PCL filters convert their
//! own parameters into a [`DetectorConfig`], and [`DetectorConfig::build`] is the only place a
//! detector is made from parameters. Its [`Default`] is every entry point's default: the
//! learned method with the embedded model.
//!
//! ```
//! use sfcnet::detect::{DetectorConfig, Method};
//! let cfg = DetectorConfig::default();
//! assert_eq!(cfg.method, Method::Learned);
//! let classic = DetectorConfig { method: Method::Classic, k: 16, ..Default::default() };
//! assert_eq!(classic.build().unwrap().name(), "classic");
//! ```

use std::path::PathBuf;

use thiserror::Error;

use super::{ClassicDetector, ClassicParams, Detector, Threshold, classic};
use crate::detect::learned::{self, LearnedDetector, LearnedError, refine::Refinement};

/// Which detector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The learned SFCNet model: labels, scores and displacements.
    #[default]
    Learned,
    /// Covariance analysis of k-neighbourhoods: labels and scores, no displacement.
    Classic,
}

impl Method {
    /// The name every interface uses (`learned`, `classic`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Learned => "learned",
            Method::Classic => "classic",
        }
    }
}

/// Where the learned method's weights come from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ModelSource {
    /// The model embedded in this build.
    #[default]
    Embedded,
    /// A model file.
    File(PathBuf),
}

/// How the learned method thins dense clouds before subsampling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Thinning {
    /// As if the model's mean training cloud size had been drawn (the default).
    #[default]
    Model,
    /// Every voxel: no thinning.
    Off,
    /// As if this many points had been drawn.
    To(usize),
}

impl Thinning {
    /// The signed encoding the registry and the C ABI use: negative for [`Thinning::Model`], 0
    /// for [`Thinning::Off`], a count otherwise.
    pub fn from_signed(n: i64) -> Thinning {
        match n {
            n if n < 0 => Thinning::Model,
            0 => Thinning::Off,
            n => Thinning::To(usize::try_from(n).unwrap_or(usize::MAX)),
        }
    }

    /// The inverse of [`Thinning::from_signed`].
    pub fn to_signed(self) -> i64 {
        match self {
            Thinning::Model => -1,
            Thinning::Off => 0,
            Thinning::To(n) => i64::try_from(n).unwrap_or(i64::MAX),
        }
    }
}

/// Every option of detection, with the defaults all entry points share.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorConfig {
    /// The detector.
    pub method: Method,
    /// Learned: the model.
    pub model: ModelSource,
    /// Learned: the tensor backend (`flex`; `ndarray` in builds with that feature).
    pub backend: String,
    /// Learned: test-time passes (1..=[`learned::MAX_PASSES`]).
    pub passes: usize,
    /// Learned: thinning of dense clouds.
    pub thinning: Thinning,
    /// Learned: the band refinement of the labels.
    pub refine: bool,
    /// Classic: neighbours per point.
    pub k: usize,
    /// A fixed threshold: the learned method's on the probability (in (0, 1)), the classic
    /// one's on the sharpness score (in [0, 1]); `None`: the model's own, or the classic
    /// adaptive rule.
    pub threshold: Option<f32>,
    /// Classic, adaptive rule: the lowest threshold.
    pub adaptive_floor: f32,
    /// Classic, adaptive rule: the spread factor.
    pub adaptive_spread: f32,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            method: Method::Learned,
            model: ModelSource::Embedded,
            backend: "flex".into(),
            passes: learned::DEFAULT_PASSES,
            thinning: Thinning::Model,
            refine: true,
            k: classic::DEFAULT_K,
            threshold: None,
            adaptive_floor: classic::DEFAULT_FLOOR,
            adaptive_spread: classic::DEFAULT_SPREAD,
        }
    }
}

/// Why a detector could not be built; entry points map each kind to their own status.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// An option is out of its range.
    #[error("invalid {name}: {reason}")]
    Invalid {
        /// The option.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The model could not be loaded (file, format, backend).
    #[error("model: {0}")]
    Model(LearnedError),
}

impl DetectorConfig {
    /// The learned method's threshold as a signed value (negative: the model's own), the
    /// encoding of the registry and the C ABI.
    pub fn with_signed_threshold(mut self, t: f64) -> Self {
        self.threshold = (t >= 0.0).then_some(t as f32);
        self
    }

    /// Builds the detector.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] for an option out of range, [`ConfigError::Model`] when the
    /// model cannot be loaded.
    pub fn build(&self) -> Result<Box<dyn Detector>, ConfigError> {
        let invalid = |name: &'static str, reason: String| ConfigError::Invalid { name, reason };
        match self.method {
            Method::Classic => {
                if self.k < 3 {
                    return Err(invalid("k", format!("{} neighbours; at least 3 are needed", self.k)));
                }
                let threshold = match self.threshold {
                    Some(t) if (0.0..=1.0).contains(&t) => Threshold::Fixed(t),
                    Some(t) => return Err(invalid("threshold", format!("{t} is outside [0, 1]"))),
                    None => Threshold::Adaptive { floor: self.adaptive_floor, spread: self.adaptive_spread },
                };
                Ok(Box::new(ClassicDetector::new(ClassicParams { k: self.k, threshold })))
            }
            Method::Learned => Ok(Box::new(self.build_learned()?)),
        }
    }

    /// The learned detector of this configuration, whatever [`DetectorConfig::method`] says
    /// (for what only it does, such as [`LearnedDetector::stream_sampler`]).
    ///
    /// # Errors
    /// As [`DetectorConfig::build`].
    pub fn build_learned(&self) -> Result<LearnedDetector, ConfigError> {
        let invalid = |name: &'static str, reason: String| ConfigError::Invalid { name, reason };
        let dev = learned::device(&self.backend).map_err(ConfigError::Model)?;
        let det = match &self.model {
            ModelSource::Embedded => LearnedDetector::embedded_on(dev),
            ModelSource::File(p) => LearnedDetector::from_file(p, dev),
        }
        .map_err(ConfigError::Model)?;
        let bad = |name| move |e: LearnedError| invalid(name, e.to_string());
        let det = det.with_passes(self.passes).map_err(bad("passes"))?;
        let det = match self.thinning {
            Thinning::Model => det,
            Thinning::Off => det.with_thinning(None).map_err(bad("thinning"))?,
            Thinning::To(n) => det.with_thinning(Some(n)).map_err(bad("thinning"))?,
        };
        let det = det.with_refinement(self.refine.then(Refinement::default)).map_err(bad("refine"))?;
        match self.threshold {
            Some(t) => det.with_threshold(t).map_err(bad("threshold")),
            None => Ok(det),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_thinning_round_trips() {
        for t in [Thinning::Model, Thinning::Off, Thinning::To(15_000)] {
            assert_eq!(Thinning::from_signed(t.to_signed()), t);
        }
        assert_eq!(Thinning::from_signed(-7), Thinning::Model);
    }

    fn error(cfg: DetectorConfig) -> ConfigError {
        match cfg.build() {
            Ok(d) => panic!("{cfg:?} built a {} detector", d.name()),
            Err(e) => e,
        }
    }

    #[test]
    fn out_of_range_options_name_themselves() {
        let e = error(DetectorConfig { passes: 0, ..Default::default() });
        assert!(matches!(e, ConfigError::Invalid { name: "passes", .. }), "{e}");
        let e = error(DetectorConfig { method: Method::Classic, k: 2, ..Default::default() });
        assert!(matches!(e, ConfigError::Invalid { name: "k", .. }), "{e}");
        let e = error(DetectorConfig { method: Method::Classic, threshold: Some(1.5), ..Default::default() });
        assert!(matches!(e, ConfigError::Invalid { name: "threshold", .. }), "{e}");
        let e = error(DetectorConfig { model: ModelSource::File("/nonexistent.sfm".into()), ..Default::default() });
        assert!(matches!(e, ConfigError::Model(_)), "{e}");
    }
}
