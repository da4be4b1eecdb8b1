//! The point-to-feature oracle: for every (noisy) point, the nearest ground-truth sharp curve,
//! its exact projection there, the label `distance ≤ d_max` and the displacement
//! `projection − point`. Fresh uniform noise U(−n, n) per coordinate is drawn from a seed.
//!
//! Speed without approximation: every curve is sampled at spacing `h`; a k-d tree over the
//! samples gives the distance `d_s` to the nearest sample. The true distance is at most `d_s`,
//! and every curve that could be nearer has a sample within `d_s + h`, so exact projection runs
//! only on the curves found by that radius query.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{Projection, V3};
use crate::geometry::neighbors::NeighborIndex;

/// Default noise half-width in the normalised frame (the paper's 0.01).
pub const DEFAULT_NOISE: f32 = 0.01;
/// Default label threshold in the normalised frame (the paper's 0.03).
pub const DEFAULT_DMAX: f32 = 0.03;
/// Spacing of the curve samples behind the candidate search.
pub const INDEX_SPACING: f64 = 0.01;

/// A search structure over a model's sharp curves.
pub struct CurveIndex {
    curves: Vec<SharpCurve>,
    samples: Option<NeighborIndex>,
    owner: Vec<u32>,
    spacing: f64,
}

impl CurveIndex {
    /// Indexes `curves` (any frame; `spacing` in the same units).
    pub fn new(curves: Vec<SharpCurve>, spacing: f64) -> Self {
        let mut pts = Vec::new();
        let mut owner = Vec::new();
        for (i, c) in curves.iter().enumerate() {
            for p in c.curve().sample(spacing) {
                pts.push([p.x as f32, p.y as f32, p.z as f32]);
                owner.push(i as u32);
            }
        }
        let samples = NeighborIndex::new(&pts).ok();
        CurveIndex { curves, samples, owner, spacing }
    }

    /// The indexed curves.
    pub fn curves(&self) -> &[SharpCurve] {
        &self.curves
    }

    /// The nearest curve to `p` and the exact projection on it; `None` without curves.
    pub fn nearest(&self, p: &V3) -> Option<(usize, Projection)> {
        let samples = self.samples.as_ref()?;
        let q = [p.x as f32, p.y as f32, p.z as f32];
        let (_, d2) = *samples.knn_one(&q, 1).first()?;
        // f32 samples: pad the radius by their rounding as well as by the spacing.
        let r = d2.sqrt() + self.spacing as f32 * 1.01 + 1e-5 * (1.0 + d2.sqrt());
        let mut cands: Vec<u32> =
            samples.radius(&q, r).ok()?.into_iter().map(|(i, _)| self.owner[i as usize]).collect();
        cands.sort_unstable();
        cands.dedup();
        cands
            .into_iter()
            .map(|c| (c as usize, self.curves[c as usize].closest(p)))
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance).then(a.0.cmp(&b.0)))
    }
}

/// Labels and displacements of a cloud.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Labels {
    /// `distance ≤ d_max`.
    pub sharp: Vec<bool>,
    /// Projection onto the nearest curve minus the point (zero when there is no curve).
    pub displacement: Vec<[f32; 3]>,
    /// Distance to the nearest curve (infinite when there is none).
    pub distance: Vec<f32>,
}

/// Labels every point against the indexed curves, in parallel.
pub fn label(points: &[[f32; 3]], index: &CurveIndex, d_max: f32) -> Labels {
    let rows: Vec<(bool, [f32; 3], f32)> = points
        .par_iter()
        .map(|p| {
            let q = V3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            match index.nearest(&q) {
                Some((_, pr)) => {
                    let d = pr.point - q;
                    (pr.distance <= d_max as f64, [d.x as f32, d.y as f32, d.z as f32], pr.distance as f32)
                }
                None => (false, [0.0; 3], f32::INFINITY),
            }
        })
        .collect();
    Labels {
        sharp: rows.iter().map(|r| r.0).collect(),
        displacement: rows.iter().map(|r| r.1).collect(),
        distance: rows.iter().map(|r| r.2).collect(),
    }
}

/// `points` with fresh uniform noise U(−noise, noise) on each coordinate, deterministic for `seed`.
pub fn add_noise(points: &[[f32; 3]], noise: f32, seed: u64) -> Vec<[f32; 3]> {
    if noise <= 0.0 {
        return points.to_vec();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    points.iter().map(|p| p.map(|c| c + noise * (2.0 * rng.random::<f32>() - 1.0))).collect()
}
