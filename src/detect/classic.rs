//! The classic detector: covariance analysis of k-nearest neighbourhoods (Bazazian et al.,
//! DICTA 2015). For each point, the eigenvalues λ0 ≤ λ1 ≤ λ2 of its kNN covariance give the
//! surface variation σ = λ0 / (λ0 + λ1 + λ2) ∈ [0, 1/3]: ≈ 0 on a plane, larger across creases
//! and corners. The sharpness score is 3σ ∈ [0, 1].
//!
//! Two thresholds are offered:
//! - [`Threshold::Fixed`]: `sharp = score > t`;
//! - [`Threshold::Adaptive`]: `t = max(floor, median(score) + spread · 1.4826 · MAD(score))`, a
//!   robust outlier test. On CAD parts most points lie on smooth faces, so the median and MAD
//!   measure the noise floor of the score; creases are the upper outliers. This follows noise
//!   (a fixed threshold does not survive it, see `docs/classic-detector.md`) while `floor`
//!   stops a featureless cloud (a sphere) from being split in two.
//!
//! The defaults are the values measured best in `docs/classic-detector.md`.

use nalgebra::Matrix3;

use super::{DetectError, Detection, Detector};
use crate::geometry::neighbors::NeighborIndex;

/// How scores become labels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// `sharp = score > t`.
    Fixed(f32),
    /// `t = max(floor, median + spread · 1.4826 · MAD)`.
    Adaptive {
        /// Lowest threshold, so that featureless clouds get no sharp points.
        floor: f32,
        /// How many robust standard deviations above the median a sharp score lies.
        spread: f32,
    },
}

/// Default neighbourhood size.
pub const DEFAULT_K: usize = 24;
/// Default fixed threshold on the score.
pub const DEFAULT_FIXED: f32 = 0.15;
/// Default adaptive floor.
pub const DEFAULT_FLOOR: f32 = 0.15;
/// Default adaptive spread.
pub const DEFAULT_SPREAD: f32 = 1.0;

impl Default for Threshold {
    fn default() -> Self {
        Threshold::Adaptive { floor: DEFAULT_FLOOR, spread: DEFAULT_SPREAD }
    }
}

/// Parameters of [`ClassicDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicParams {
    /// Neighbours per point, the point itself included (clamped to the cloud size).
    pub k: usize,
    /// Labelling rule.
    pub threshold: Threshold,
}

impl Default for ClassicParams {
    fn default() -> Self {
        ClassicParams { k: DEFAULT_K, threshold: Threshold::default() }
    }
}

/// Covariance-analysis detector; it does not displace points.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClassicDetector {
    /// Its parameters.
    pub params: ClassicParams,
}

impl ClassicDetector {
    /// A detector with the given parameters.
    pub fn new(params: ClassicParams) -> Self {
        ClassicDetector { params }
    }

    fn validate(&self) -> Result<(), DetectError> {
        let bad = |name, reason: &str| Err(DetectError::Parameter { name, reason: reason.into() });
        if self.params.k < 3 {
            return bad("k", "needs at least 3 neighbours for a covariance");
        }
        match self.params.threshold {
            Threshold::Fixed(t) if !(0.0..=1.0).contains(&t) => bad("threshold", "must lie in [0, 1]"),
            Threshold::Adaptive { floor, .. } if !(0.0..=1.0).contains(&floor) => bad("floor", "must lie in [0, 1]"),
            Threshold::Adaptive { spread, .. } if !(spread.is_finite() && spread >= 0.0) => {
                bad("spread", "must be finite and ≥ 0")
            }
            _ => Ok(()),
        }
    }
}

/// Sharpness scores 3·λ0/(λ0+λ1+λ2) of every point's `k`-neighbourhood, in parallel. A
/// neighbourhood of identical points scores 0.
///
/// # Errors
/// An empty cloud, non-finite coordinates, or `k == 0`.
pub fn surface_variation_scores(points: &[[f32; 3]], k: usize) -> Result<Vec<f32>, DetectError> {
    let index = NeighborIndex::new(points)?;
    Ok(index.map_knn(points, k, |_, nb| score_of(points, nb))?)
}

fn score_of(points: &[[f32; 3]], nbrs: &[(u32, f32)]) -> f32 {
    let n = nbrs.len() as f64;
    let mut mean = [0f64; 3];
    for &(j, _) in nbrs {
        let p = points[j as usize];
        for a in 0..3 {
            mean[a] += p[a] as f64;
        }
    }
    mean = mean.map(|m| m / n);
    let mut c = Matrix3::<f64>::zeros();
    for &(j, _) in nbrs {
        let p = points[j as usize];
        let d = [p[0] as f64 - mean[0], p[1] as f64 - mean[1], p[2] as f64 - mean[2]];
        for r in 0..3 {
            for s in r..3 {
                c[(r, s)] += d[r] * d[s];
            }
        }
    }
    for r in 0..3 {
        for s in 0..r {
            c[(r, s)] = c[(s, r)];
        }
    }
    let ev = c.symmetric_eigenvalues();
    let sum = ev[0] + ev[1] + ev[2];
    if sum.is_nan() || sum <= 1e-30 {
        return 0.0;
    }
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min).max(0.0);
    ((3.0 * min / sum) as f32).clamp(0.0, 1.0)
}

/// The threshold that `rule` gives for `scores`.
pub fn threshold_for(scores: &[f32], rule: Threshold) -> f32 {
    match rule {
        Threshold::Fixed(t) => t,
        Threshold::Adaptive { floor, spread } => {
            let med = median(scores.to_vec());
            let mad = median(scores.iter().map(|s| (s - med).abs()).collect());
            floor.max(med + spread * 1.4826 * mad)
        }
    }
}

fn median(mut v: Vec<f32>) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f32::total_cmp);
    *m
}

impl Detector for ClassicDetector {
    fn name(&self) -> &str {
        "classic"
    }

    fn detect(&self, points: &[[f32; 3]]) -> Result<Detection, DetectError> {
        self.validate()?;
        if points.len() < 3 {
            return Err(DetectError::TooSmall { got: points.len(), need: 3 });
        }
        let score = surface_variation_scores(points, self.params.k)?;
        let t = threshold_for(&score, self.params.threshold);
        let sharp = score.iter().map(|&s| s > t).collect();
        Ok(Detection { sharp, score, displacement: vec![[0.0; 3]; points.len()] })
    }
}
