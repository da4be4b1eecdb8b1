//! Detection of a cloud that is read in chunks and never held whole: the same answer as
//! [`LearnedDetector::detect_normalized`] on the whole cloud, in memory bounded by the
//! subsample, not by the cloud.
//!
//! Why it can be exact: every choice the detector makes about the cloud as a whole is a
//! function of single points. A pass's subsample keeps, per voxel, the point of smallest
//! coordinate hash, and thinning keeps a voxel only when that hash is in the lowest fraction of
//! the range, so only the points under that limit can be representatives, and a first read
//! collects them per voxel (about as many as the training clouds have points, whatever the
//! cloud's size). The refinement's targets are the points that a second hash keeps and the
//! network finds sharp: as few again. Once the passes' descriptors and the targets' lines
//! exist, each point's label and displacement depend only on the point itself, so a second
//! read answers the cloud chunk by chunk.
//!
//! ```no_run
//! # fn chunks() -> Vec<Vec<[f32; 3]>> { Vec::new() }
//! use sfcnet::detect::learned::LearnedDetector;
//! let det = LearnedDetector::embedded()?;
//! let n: usize = chunks().iter().map(Vec::len).sum();
//! // First read: every chunk of normalised points, in order.
//! let mut sampler = det.stream_sampler(n)?;
//! for c in chunks() {
//!     sampler.push(&c)?;
//! }
//! let streamed = sampler.finish()?;
//! // Second read: the same chunks, answered one at a time.
//! for c in chunks() {
//!     let detection = streamed.detect_chunk(&c)?;
//!     assert_eq!(detection.len(), c.len());
//! }
//! # Ok::<(), sfcnet::detect::learned::LearnedError>(())
//! ```

use std::collections::HashMap;

use nalgebra::Matrix3;

use super::graph::{VoxelPick, keep_limit, point_kept};
use super::input::{PassModel, RawOutput, add_pass, average_passes, pass_rotation, rotate, subsample_input_of};
use super::refine::{Creases, is_target};
use super::{LearnedDetector, LearnedError, detection_of, sigmoid, training_d_max};
use crate::detect::Detection;

/// One pass's candidate representatives while the cloud is read.
struct Candidates {
    pick: VoxelPick,
    /// The pass's turn (`None` for pass 0, which sees the cloud as it is).
    rot: Option<Matrix3<f32>>,
    /// Per voxel: the smallest `(hash, index)` seen under the limit and the point as the
    /// pass sees it.
    best: HashMap<[i32; 3], (u64, usize, [f32; 3])>,
}

/// The first read of a streamed detection ([`LearnedDetector::stream_sampler`]): collects each
/// pass's subsample and the refinement's candidate targets.
pub struct StreamSampler<'a> {
    det: &'a LearnedDetector,
    n: usize,
    keep: f64,
    limit: u64,
    seen: usize,
    passes: Vec<Candidates>,
    /// Points thinning keeps as candidate targets, in point order.
    kept: Vec<[f32; 3]>,
}

/// A streamed detection ready to answer chunks ([`StreamSampler::finish`]).
pub struct StreamedDetector<'a> {
    det: &'a LearnedDetector,
    models: Vec<PassModel<'a>>,
    creases: Option<Creases>,
    subsample: usize,
}

impl LearnedDetector {
    /// Starts the streamed detection of a cloud of `n` points (see [`self`]).
    ///
    /// # Errors
    /// An empty cloud, or thinning switched off ([`LearnedDetector::with_thinning`]`(None)`) on
    /// a cloud larger than the thinning target would keep every point as a target.
    pub fn stream_sampler(&self, n: usize) -> Result<StreamSampler<'_>, LearnedError> {
        if n == 0 {
            return Err(LearnedError::Empty);
        }
        if self.thin_to.is_none() {
            return Err(LearnedError::Config(
                "a streamed detection needs thinning (the default); without it every sharp point is held".into(),
            ));
        }
        let keep = self.thin_to.map_or(1.0, |t| t as f64 / n as f64);
        let voxel = self.meta.config.voxel;
        let passes = (0..self.passes as u32)
            .map(|p| {
                Ok(Candidates {
                    pick: VoxelPick::new(voxel, p)?,
                    rot: (p != 0).then(|| pass_rotation(p)),
                    best: HashMap::new(),
                })
            })
            .collect::<Result<_, LearnedError>>()?;
        Ok(StreamSampler { det: self, n, keep, limit: keep_limit(keep)?, seen: 0, passes, kept: Vec::new() })
    }
}

impl<'a> StreamSampler<'a> {
    /// Reads the next chunk of points (normalised frame, in cloud order).
    ///
    /// # Errors
    /// A non-finite point (named by its index in the cloud), or more points than announced.
    pub fn push(&mut self, chunk: &[[f32; 3]]) -> Result<(), LearnedError> {
        if self.seen + chunk.len() > self.n {
            return Err(LearnedError::Config(format!("the stream has more points than the {} announced", self.n)));
        }
        if let Some(i) = chunk.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(LearnedError::NonFinite(self.seen + i));
        }
        for c in &mut self.passes {
            for (j, p) in chunk.iter().enumerate() {
                let v = match &c.rot {
                    Some(r) => rotate(r, p),
                    None => *p,
                };
                let h = c.pick.hash(&v);
                if h > self.limit {
                    continue;
                }
                let i = self.seen + j;
                c.best
                    .entry(c.pick.key(&v))
                    .and_modify(|e| {
                        if (h, i) < (e.0, e.1) {
                            *e = (h, i, v)
                        }
                    })
                    .or_insert((h, i, v));
            }
        }
        self.kept.extend(chunk.iter().filter(|p| point_kept(p, self.keep)));
        self.seen += chunk.len();
        Ok(())
    }

    /// Builds the passes' descriptors and the refinement's crease lines.
    ///
    /// # Errors
    /// Fewer points than announced, or a backend failure.
    pub fn finish(self) -> Result<StreamedDetector<'a>, LearnedError> {
        if self.seen != self.n {
            return Err(LearnedError::Config(format!(
                "the stream ended after {} of the {} points announced",
                self.seen, self.n
            )));
        }
        let det = self.det;
        let cfg = &det.meta.config;
        let mut models = Vec::with_capacity(self.passes.len());
        for (pass, c) in self.passes.into_iter().enumerate() {
            let mut picked: Vec<(usize, [f32; 3])> = c.best.into_values().map(|(_, i, v)| (i, v)).collect();
            picked.sort_unstable_by_key(|&(i, _)| i);
            let (ascending, chosen): (Vec<usize>, Vec<[f32; 3]>) = picked.into_iter().unzip();
            let (input, index) = subsample_input_of(&ascending, &chosen, cfg)?;
            models.push(PassModel::new(&det.net, cfg, &input, index, det.tile_points, pass as u32, &det.device)?);
        }
        let subsample = models.first().map_or(0, |m| m.subsample);
        let mut streamed = StreamedDetector { det, models, creases: None, subsample };
        if let Some(r) = &det.refine {
            let raw = streamed.raw(&self.kept)?;
            let targets: Vec<[f32; 3]> = self
                .kept
                .iter()
                .zip(&raw.logits)
                .zip(&raw.displacement)
                .filter(|((p, l), _)| is_target(p, sigmoid(**l), det.threshold, self.keep))
                .map(|((p, _), d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
                .collect();
            streamed.creases = Some(Creases::new(targets, det.threshold, training_d_max(&det.meta), r)?);
        }
        Ok(streamed)
    }
}

impl StreamedDetector<'_> {
    /// The averaged output of the passes for `points`, summed in pass order as
    /// [`super::input::infer_thinned`] sums them.
    fn raw(&self, points: &[[f32; 3]]) -> Result<RawOutput, LearnedError> {
        let mut out = RawOutput { logits: Vec::new(), displacement: Vec::new(), subsample: self.subsample, tiles: 0 };
        for (pass, m) in self.models.iter().enumerate() {
            let (logits, displacement) = m.answer(points)?;
            let more = RawOutput { logits, displacement, subsample: m.subsample, tiles: m.tiles };
            if pass == 0 {
                out = RawOutput { subsample: self.subsample, ..more };
            } else {
                add_pass(&mut out, &more);
            }
        }
        average_passes(&mut out, self.models.len());
        Ok(out)
    }

    /// Labels, scores and displacements (normalised frame) of the next chunk: what
    /// [`LearnedDetector::detect_normalized`] gives these points when run on the whole cloud.
    ///
    /// # Errors
    /// A non-finite point (named by its index in the chunk), or a backend failure.
    pub fn detect_chunk(&self, chunk: &[[f32; 3]]) -> Result<Detection, LearnedError> {
        if chunk.is_empty() {
            return Ok(Detection { sharp: Vec::new(), score: Vec::new(), displacement: Vec::new() });
        }
        if let Some(i) = chunk.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(LearnedError::NonFinite(i));
        }
        let raw = self.raw(chunk)?;
        let mut det = detection_of(&raw, self.det.threshold);
        if let Some(creases) = &self.creases {
            let refined = creases.decide_all(chunk, &det.score, &raw.displacement);
            det.sharp = refined.sharp;
            det.displacement = refined.displacement;
        }
        Ok(det)
    }

    /// Size of the first pass's subsample.
    pub fn subsample(&self) -> usize {
        self.subsample
    }
}
