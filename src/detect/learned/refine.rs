//! Band refinement: the sharp labels re-decided from the consolidated creases.
//!
//! A point is sharp when it lies within `d_max` of a crease (the oracle's definition). The
//! network answers that question twice: with a logit, and with a displacement whose end point
//! lies on the crease. Near the band's border the logit is the weaker answer (most errors of the
//! shipped model are points between 0.5 and 1.5 `d_max` from a crease), while the end points of
//! the confident neighbours, taken together, locate the crease itself. The refinement therefore
//! keeps the logit as a gate and re-decides the label as the distance test the label is defined
//! by: a point is sharp when its distance to the crease lines of the nearest consolidated
//! points is at most `d_max`. Measured in docs/results.md ("Band refinement"); every setting's
//! ablation is in `docs/learned-design.md`.
//!
//! The crease line of a consolidated point (a *target*) is the principal axis of the targets
//! within `radius · d_max` of it; a point's distance to the crease is the median of its
//! distances to the lines of its `votes` nearest targets within that radius, so that at a
//! corner the lines of the crease the point is nearest to decide, not a fit across two creases.
//! Where the deciding line's targets scatter (the network is unsure of that crease) the
//! network's own answer stands; a point under the threshold joins the band only if its own end
//! point lies on the line (so the fringe of a confident false detection does not grow).
//!
//! Density: a dense scan has many more targets per ball than a training cloud. The targets are
//! thinned with the same fraction as the network's subsample (each point kept when a hash of its
//! coordinates falls in the lowest `keep` of the range), so a 1M-point cloud votes with as many
//! targets per crease length as a 15k-point one.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::LearnedError;
use super::graph::point_kept;
use crate::geometry::neighbors::NeighborIndex;

/// Settings of the band refinement ([`refine_labels`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    /// Radius of the line fits and of the vote, in units of `d_max`.
    pub radius: f32,
    /// A point whose probability is at most `gate · threshold` stays smooth whatever its distance.
    pub gate: f32,
    /// Targets whose lines vote on a point's distance (the nearest ones).
    pub votes: usize,
    /// Fewest targets within the radius for a point to be sharp (fewer: an isolated detection).
    pub min_targets: usize,
    /// Largest RMS scatter of a line's targets about it, in units of `d_max`, for the line to
    /// decide; beyond it the network's own label and displacement stand.
    pub max_spread: f32,
    /// How near its line (units of `d_max`) the end point of a point under the threshold must
    /// lie for the point to be added to the band.
    pub agree: f32,
}

impl Default for Refinement {
    /// Radius 2 `d_max` (a crease segment about as long as the band is wide on each side), gate
    /// half the model's threshold, 7 votes, at least 2 targets, spread 0.3 `d_max`, agreement
    /// 0.25 `d_max`. Chosen on the validation split from a small grid (radius 1–4, gate 0.25
    /// and 0.5, votes 7 and 15, targets 1–3, spread 0.2–0.5, agreement 0.25 and 0.5), listed
    /// in `docs/learned-design.md`, "Band refinement".
    fn default() -> Refinement {
        Refinement { radius: 2.0, gate: 0.5, votes: 7, min_targets: 2, max_spread: 0.3, agree: 0.25 }
    }
}

impl Refinement {
    /// Checks that every setting is usable.
    ///
    /// # Errors
    /// A radius or spread that is not finite and positive, a gate or agreement that is negative
    /// or not finite, or zero votes or targets.
    pub fn validate(&self) -> Result<(), LearnedError> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(LearnedError::Config(format!("refinement radius {} must be positive", self.radius)));
        }
        if !(self.max_spread.is_finite() && self.max_spread > 0.0) {
            return Err(LearnedError::Config(format!("refinement max_spread {} must be positive", self.max_spread)));
        }
        if !(self.agree.is_finite() && self.agree >= 0.0) {
            return Err(LearnedError::Config(format!("refinement agree {} must be non-negative", self.agree)));
        }
        if !(self.gate.is_finite() && self.gate >= 0.0) {
            return Err(LearnedError::Config(format!("refinement gate {} must be non-negative", self.gate)));
        }
        if self.votes == 0 || self.min_targets == 0 {
            return Err(LearnedError::Config("refinement votes and min_targets must be at least 1".into()));
        }
        Ok(())
    }
}

/// Sharp labels re-decided by distance to the consolidated creases.
///
/// # Arguments
/// * `points` — the cloud (normalised frame, as the network saw it).
/// * `score` — each point's sharp probability.
/// * `displacement` — each point's predicted displacement (same frame).
/// * `threshold` — the probability above which a point's end point is a target.
/// * `d_max` — the band half-width the model was trained for (same frame).
/// * `keep` — the fraction of points eligible as targets (1 below the training density).
/// * `settings` — radius, gate, votes.
///
/// # Returns
/// One label per point, and for each sharp point the step onto its crease line.
///
/// # Errors
/// Mismatched lengths or invalid settings.
///
/// # Example
/// ```
/// use sfcnet::detect::learned::refine::{Refinement, refine_labels};
/// // Points along the x axis, all confidently sharp and already on the crease.
/// let mut pts: Vec<[f32; 3]> = (0..20).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
/// let mut disp = vec![[0.0; 3]; 20];
/// let mut score = vec![0.9; 20];
/// // Two unsure points whose displacements end on the crease, 0.02 and 0.05 from it.
/// pts.extend([[0.1, 0.02, 0.0], [0.1, 0.05, 0.0]]);
/// disp.extend([[0.0, -0.02, 0.0], [0.0, -0.05, 0.0]]);
/// score.extend([0.3, 0.3]);
/// let sharp = refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &Refinement::default()).unwrap().sharp;
/// assert!(sharp[..20].iter().all(|&s| s));
/// assert!(sharp[20] && !sharp[21]);
/// ```
pub fn refine_labels(
    points: &[[f32; 3]],
    score: &[f32],
    displacement: &[[f32; 3]],
    threshold: f32,
    d_max: f32,
    keep: f64,
    settings: &Refinement,
) -> Result<Refined, LearnedError> {
    if score.len() != points.len() || displacement.len() != points.len() {
        return Err(LearnedError::Config(format!(
            "refinement: {} points, {} scores, {} displacements",
            points.len(),
            score.len(),
            displacement.len()
        )));
    }
    let targets: Vec<[f32; 3]> = points
        .iter()
        .zip(score)
        .zip(displacement)
        .filter(|((p, s), _)| is_target(p, **s, threshold, keep))
        .map(|((p, _), d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        .collect();
    Ok(Creases::new(targets, threshold, d_max, settings)?.decide_all(points, score, displacement))
}

/// Whether point `p` of probability `s` is a target: confidently sharp and among the points
/// thinning keeps (the fraction `keep`).
pub(crate) fn is_target(p: &[f32; 3], s: f32, threshold: f32, keep: f64) -> bool {
    s > threshold && point_kept(p, keep)
}

/// The crease lines of a set of targets, ready to decide any point's label: the state of
/// [`refine_labels`] between its two halves. Each point's decision depends only on the point,
/// its probability and its displacement, so points can be decided in any grouping (a streamed
/// cloud's chunks) with the same answer.
pub(crate) struct Creases {
    /// The target index and each target's line; `None` with too few targets, where the
    /// network's answer stands.
    lines: Option<(NeighborIndex, Vec<Line>)>,
    threshold: f32,
    d_max: f32,
    settings: Refinement,
}

impl Creases {
    /// The lines of `targets` (end points of the confident points, in point order).
    ///
    /// # Errors
    /// Invalid settings or `d_max`.
    pub(crate) fn new(
        targets: Vec<[f32; 3]>,
        threshold: f32,
        d_max: f32,
        settings: &Refinement,
    ) -> Result<Creases, LearnedError> {
        settings.validate()?;
        if !(d_max.is_finite() && d_max > 0.0) {
            return Err(LearnedError::Config(format!("refinement d_max {d_max} must be positive")));
        }
        let mut creases = Creases { lines: None, threshold, d_max, settings: *settings };
        if targets.len() < settings.min_targets {
            return Ok(creases);
        }
        let index =
            NeighborIndex::new(&targets).map_err(|e| LearnedError::Config(format!("refinement targets: {e}")))?;
        let radius = settings.radius * d_max;
        let r2 = radius * radius;
        let lines: Vec<Line> = targets
            .par_iter()
            .map(|t| {
                let near = index.knn_within(t, LINE_TARGETS, r2);
                Line::fit(t, near.iter().map(|&(k, _)| &targets[k as usize]))
            })
            .collect();
        creases.lines = Some((index, lines));
        Ok(creases)
    }

    /// [`Creases::decide`] for every point (equal lengths).
    pub(crate) fn decide_all(&self, points: &[[f32; 3]], score: &[f32], displacement: &[[f32; 3]]) -> Refined {
        let out: Vec<Option<[f32; 3]>> =
            points.par_iter().zip(score).zip(displacement).map(|((q, &s), own)| self.decide(q, s, own)).collect();
        let sharp = out.iter().map(Option::is_some).collect();
        let displacement = out.into_iter().map(|o| o.unwrap_or([0.0; 3])).collect();
        Refined { sharp, displacement }
    }

    /// Point `q`'s label and step onto its crease: `Some(step)` when sharp.
    pub(crate) fn decide(&self, q: &[f32; 3], s: f32, own: &[f32; 3]) -> Option<[f32; 3]> {
        let Some((index, lines)) = &self.lines else {
            return (s > self.threshold).then_some(*own);
        };
        let settings = &self.settings;
        let d_max = self.d_max;
        let radius = settings.radius * d_max;
        let r2 = radius * radius;
        if s <= settings.gate * self.threshold {
            return None;
        }
        let near: Vec<u32> = index.knn_within(q, settings.votes, r2).into_iter().map(|(k, _)| k).collect();
        if near.len() < settings.min_targets.min(settings.votes) {
            return None;
        }
        let qv = Vector3::from(*q);
        let mut feet: Vec<(f32, Vector3<f32>, &Line)> = near
            .iter()
            .map(|&k| {
                let line = &lines[k as usize];
                let foot = line.foot(&qv);
                ((qv - foot).norm(), foot, line)
            })
            .collect();
        feet.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (d, foot, line) = feet[feet.len() / 2];
        if line.spread > settings.max_spread * d_max {
            // The end points around here do not line up (a crease the network is unsure of):
            // their line says nothing, the network's own answer stands.
            return (s > self.threshold).then_some(*own);
        }
        if s <= self.threshold {
            // An unsure point joins the band only if its own end point lies on the line too;
            // otherwise the fringe of a confident false detection would grow.
            let end = qv + Vector3::from(*own);
            if (end - line.foot(&end)).norm() > settings.agree * d_max {
                return None;
            }
        }
        (d <= d_max).then(|| [foot.x - q[0], foot.y - q[1], foot.z - q[2]])
    }
}

/// Most targets a line is fitted to (the nearest within the radius). A training-density cloud
/// has far fewer in a ball of 2 `d_max`; the cap bounds the cost when thinning is off on a dense
/// scan (every sharp point a target), where a few dozen nearest already fix the line.
pub const LINE_TARGETS: usize = 64;

/// The refinement's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// One label per point.
    pub sharp: Vec<bool>,
    /// For a sharp point, the step onto the crease line that decided it (zero otherwise).
    pub displacement: Vec<[f32; 3]>,
}

/// A target's local crease: the principal axis of the targets around it, through their
/// centroid (which averages the end points' scatter), with the RMS distance of those targets
/// from it; a lone target is a point.
struct Line {
    origin: Vector3<f32>,
    axis: Option<Vector3<f32>>,
    spread: f32,
}

impl Line {
    /// The line of `target` from its neighbourhood `near` (which includes it).
    fn fit<'a>(target: &[f32; 3], near: impl Iterator<Item = &'a [f32; 3]>) -> Line {
        let pts: Vec<Vector3<f64>> = near.map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
        let alone = Line { origin: Vector3::from(*target), axis: None, spread: 0.0 };
        if pts.len() < 2 {
            return alone;
        }
        let c = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
        let m = pts.iter().fold(Matrix3::zeros(), |m, p| m + (p - c) * (p - c).transpose());
        let e = m.symmetric_eigen();
        let i = e.eigenvalues.imax();
        if e.eigenvalues[i].is_nan() || e.eigenvalues[i] <= 0.0 {
            return alone;
        }
        let rest = (e.eigenvalues.sum() - e.eigenvalues[i]).max(0.0) / pts.len() as f64;
        Line {
            origin: c.cast::<f32>(),
            axis: Some(e.eigenvectors.column(i).into_owned().cast::<f32>().normalize()),
            spread: rest.sqrt() as f32,
        }
    }

    /// The point of the line nearest to `q`.
    fn foot(&self, q: &Vector3<f32>) -> Vector3<f32> {
        match self.axis {
            Some(u) => self.origin + u * (q - self.origin).dot(&u),
            None => self.origin,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force distance of `q` to the segment-free line through `a` along `u`.
    fn line_distance(q: [f32; 3], a: [f32; 3], u: [f32; 3]) -> f32 {
        let w = [q[0] - a[0], q[1] - a[1], q[2] - a[2]];
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let t = (w[0] * u[0] + w[1] * u[1] + w[2] * u[2]) / n;
        ((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) - t * t).max(0.0).sqrt()
    }

    #[test]
    fn points_are_labelled_by_their_distance_to_a_tilted_crease() {
        // A crease along (1, 2, 2)/3; targets slightly scattered across it, probes at known
        // distances in a perpendicular direction. Sparse targets (12 per ball) and dense ones
        // (240 per ball, beyond LINE_TARGETS) give the same labels.
        let u = [1.0f32 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
        let perp = [2.0f32 / 3.0, 1.0 / 3.0, -2.0 / 3.0];
        for spacing in [0.01f32, 0.0005] {
            let mut pts = Vec::new();
            let n = (0.6 / spacing) as usize;
            for i in 0..n {
                let t = -0.3 + i as f32 * spacing;
                let wobble = if i % 2 == 0 { 0.002 } else { -0.002 };
                pts.push([0, 1, 2].map(|a| u[a] * t + perp[a] * wobble));
            }
            let n_targets = pts.len();
            let probes = [0.0f32, 0.01, 0.025, 0.029, 0.031, 0.04, 0.08];
            let mut disp = vec![[0.0; 3]; n_targets];
            for &d in &probes {
                pts.push([0, 1, 2].map(|a| u[a] * 0.05 + perp[a] * d));
                disp.push(perp.map(|c| -c * d));
            }
            let mut score = vec![0.95; n_targets];
            score.extend(vec![0.3; probes.len()]);
            let sharp = refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &Refinement::default()).unwrap().sharp;
            for (j, &d) in probes.iter().enumerate() {
                let q = pts[n_targets + j];
                let truth = line_distance(q, [0.0; 3], u);
                assert!((truth - d).abs() < 1e-5);
                // 0.029 and 0.031 straddle d_max by less than the targets' wobble: skip them.
                if (truth - 0.03).abs() > 0.003 {
                    assert_eq!(sharp[n_targets + j], truth <= 0.03, "probe at {d}, spacing {spacing}");
                }
            }
        }
    }

    #[test]
    fn the_displacement_moves_targets_onto_the_crease() {
        // Sharp points beside the x axis whose displacements end on it: a probe 0.02 from the
        // axis is sharp, one 0.045 away is not, though both are 0.04 or more from the raw sharp
        // points; and every sharp point's step is the one onto the line the targets make, not
        // its own (which ends up to 0.004 off the axis).
        let mut pts = Vec::new();
        let mut disp = Vec::new();
        for i in 0..40 {
            // End points scattered 0.004 about the axis, alternately above and below it.
            pts.push([i as f32 * 0.01 - 0.2, 0.0, 0.02]);
            disp.push([0.0, 0.0, if i % 2 == 0 { -0.016 } else { -0.024 }]);
        }
        pts.push([0.0, 0.0, -0.02]);
        pts.push([0.0, 0.0, -0.045]);
        disp.extend([[0.0, 0.0, 0.022], [0.0, 0.0, 0.045]]);
        let mut score = vec![0.9; 40];
        score.extend([0.35, 0.35]);
        let r = refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &Refinement::default()).unwrap();
        assert!(r.sharp[40]);
        assert!(!r.sharp[41]);
        for (i, p) in pts.iter().enumerate().filter(|(i, _)| r.sharp[*i]) {
            let end = [0, 1, 2].map(|a| p[a] + r.displacement[i][a]);
            assert!(end[1].abs() < 2e-3 && end[2].abs() < 2e-3, "point {i} moved to {end:?}, off the axis");
        }
        assert_eq!(r.displacement[41], [0.0; 3], "a smooth point does not move");
    }

    #[test]
    fn the_gate_and_isolated_detections() {
        let mut pts: Vec<[f32; 3]> = (0..30).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        pts.push([0.15, 0.01, 0.0]); // near the crease but below the gate
        pts.push([0.9, 0.9, 0.9]); // a confident detection far from any other
        let mut score = vec![0.9; 30];
        score.extend([0.1, 0.99]);
        let mut disp = vec![[0.0; 3]; pts.len()];
        disp[30] = [0.0, -0.01, 0.0];
        let sharp = refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &Refinement::default()).unwrap().sharp;
        assert!(!sharp[30], "a probability under the gate stays smooth");
        assert!(!sharp[31], "an isolated detection has no crease to be near");
        // With the gate at zero the first is sharp.
        let open = Refinement { gate: 0.0, ..Refinement::default() };
        assert!(refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &open).unwrap().sharp[30]);
    }

    #[test]
    fn an_unsure_point_joins_only_if_its_own_end_point_is_on_the_crease() {
        // Two unsure points 0.02 from a crease of confident ones: the one whose displacement
        // ends on the crease is added, the one whose displacement points away is not; a
        // confident point keeps its label whatever its own displacement.
        let mut pts: Vec<[f32; 3]> = (0..30).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        let mut disp = vec![[0.0; 3]; 30];
        disp[10] = [0.0, 0.05, 0.0];
        pts.extend([[0.15, 0.02, 0.0], [0.15, 0.0, 0.02]]);
        disp.extend([[0.0, -0.02, 0.0], [0.0, 0.0, 0.03]]);
        let mut score = vec![0.9; 30];
        score.extend([0.3, 0.3]);
        let sharp = refine_labels(&pts, &score, &disp, 0.4, 0.03, 1.0, &Refinement::default()).unwrap().sharp;
        assert!(sharp[30] && !sharp[31]);
        assert!(sharp[10]);
    }

    #[test]
    fn bad_settings_and_lengths_are_refused() {
        let pts = vec![[0.0f32; 3]; 4];
        let d = vec![[0.0f32; 3]; 4];
        assert!(refine_labels(&pts, &[0.5; 3], &d, 0.4, 0.03, 1.0, &Refinement::default()).is_err());
        assert!(refine_labels(&pts, &[0.5; 4], &d, 0.4, 0.0, 1.0, &Refinement::default()).is_err());
        let bad = Refinement { radius: f32::NAN, ..Refinement::default() };
        assert!(refine_labels(&pts, &[0.5; 4], &d, 0.4, 0.03, 1.0, &bad).is_err());
        let bad = Refinement { votes: 0, ..Refinement::default() };
        assert!(refine_labels(&pts, &[0.5; 4], &d, 0.4, 0.03, 1.0, &bad).is_err());
    }
}
