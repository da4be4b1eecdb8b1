//! Normalisation into the paper's frame: centre the bounding box at the origin and scale
//! uniformly by half of its longest side, so the cloud fits [-1,1]^3 and the longest side spans
//! exactly [-1,1]. Noise levels and `d_max` are expressed in that frame.

use thiserror::Error;

/// Errors of normalisation.
#[derive(Debug, Error, PartialEq)]
pub enum NormalizeError {
    /// Nothing to normalise.
    #[error("cannot normalise an empty cloud")]
    Empty,
}

/// A similarity transform `normalised = (original - center) / scale`, kept in f64 so that
/// results map back to the user's coordinates without extra rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalization {
    /// Bounding-box centre in original units.
    pub center: [f64; 3],
    /// Half of the longest bounding-box side in original units (1 for a single point or a
    /// cloud of identical points, so the transform stays invertible).
    pub scale: f64,
}

impl Normalization {
    /// The identity transform.
    pub const IDENTITY: Normalization = Normalization { center: [0.0; 3], scale: 1.0 };

    /// The transform that puts `points` into [-1,1]^3.
    ///
    /// # Example
    /// ```
    /// let n = sfcnet::Normalization::fit(&[[0.0, 0.0, 0.0], [4.0, 2.0, 0.0]]).unwrap();
    /// assert_eq!(n.center, [2.0, 1.0, 0.0]);
    /// assert_eq!(n.scale, 2.0);
    /// assert_eq!(n.apply([4.0, 2.0, 0.0]), [1.0, 0.5, 0.0]);
    /// ```
    pub fn fit(points: &[[f32; 3]]) -> Result<Normalization, NormalizeError> {
        let first = points.first().ok_or(NormalizeError::Empty)?;
        let (mut lo, mut hi) = (*first, *first);
        for p in points {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        Ok(Normalization::from_bounds(lo, hi))
    }

    /// The transform that puts a cloud with bounding box `lo`..`hi` into [-1,1]^3: the same as
    /// [`Normalization::fit`] on the cloud, for a reader that knows the bounds without holding
    /// the points.
    pub fn from_bounds(lo: [f32; 3], hi: [f32; 3]) -> Normalization {
        let (lo, hi) = (lo.map(f64::from), hi.map(f64::from));
        let center = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let half = (0..3).map(|a| 0.5 * (hi[a] - lo[a])).fold(0.0, f64::max);
        Normalization { center, scale: if half > 0.0 { half } else { 1.0 } }
    }

    /// Maps an original point into the normalised frame.
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        [0, 1, 2].map(|a| ((p[a] as f64 - self.center[a]) / self.scale) as f32)
    }

    /// Maps a normalised point back to original coordinates.
    pub fn invert(&self, p: [f32; 3]) -> [f32; 3] {
        [0, 1, 2].map(|a| (p[a] as f64 * self.scale + self.center[a]) as f32)
    }

    /// Maps a normalised displacement (a vector, not a point) back to original units.
    pub fn invert_vector(&self, v: [f32; 3]) -> [f32; 3] {
        v.map(|c| (c as f64 * self.scale) as f32)
    }

    /// Maps a normalised length back to original units.
    pub fn invert_length(&self, d: f32) -> f32 {
        (d as f64 * self.scale) as f32
    }

    /// Applies the transform to many points.
    pub fn apply_all(&self, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
        points.iter().map(|&p| self.apply(p)).collect()
    }
}

/// Normalises `points`, returning the normalised copy and the transform.
pub fn normalize(points: &[[f32; 3]]) -> Result<(Vec<[f32; 3]>, Normalization), NormalizeError> {
    let n = Normalization::fit(points)?;
    Ok((n.apply_all(points), n))
}

/// The bounding-box diagonal of `points` (0 for an empty cloud): the reference of lengths given
/// as a percentage (the registry's `AbsPerc` parameters).
pub fn bbox_diagonal(points: &[[f32; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] as f64);
            hi[a] = hi[a].max(p[a] as f64);
        }
    }
    if points.is_empty() { 0.0 } else { (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt() }
}
