//! Label metrics as in the paper: precision, recall, IoU, F1 and accuracy of predicted sharp
//! labels against true ones, per shape.
//!
//! Zero-division convention (as scikit-learn's `zero_division=0`, with one exception): when a
//! ratio's denominator is zero the ratio is 0, except that a shape with no true and no predicted
//! sharp point scores 1 on every metric (nothing to find, nothing wrongly found).

/// Label metrics of one shape.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LabelMetrics {
    /// TP / (TP + FP).
    pub precision: f64,
    /// TP / (TP + FN).
    pub recall: f64,
    /// TP / (TP + FP + FN).
    pub iou: f64,
    /// 2·P·R / (P + R).
    pub f1: f64,
    /// (TP + TN) / n.
    pub accuracy: f64,
}

/// Compares predicted with true labels (same length; extra entries of the longer are ignored).
///
/// # Example
/// ```
/// let m = sfcnet::eval::metrics::label_metrics(&[true, true, false, false], &[true, false, true, false]);
/// assert_eq!((m.precision, m.recall, m.accuracy), (0.5, 0.5, 0.5));
/// assert!((m.iou - 1.0 / 3.0).abs() < 1e-12);
/// ```
pub fn label_metrics(predicted: &[bool], truth: &[bool]) -> LabelMetrics {
    let (mut tp, mut fp, mut fneg, mut tn) = (0usize, 0usize, 0usize, 0usize);
    for (&p, &t) in predicted.iter().zip(truth) {
        match (p, t) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, true) => fneg += 1,
            (false, false) => tn += 1,
        }
    }
    let n = tp + fp + fneg + tn;
    if tp + fp + fneg == 0 {
        return LabelMetrics {
            precision: 1.0,
            recall: 1.0,
            iou: 1.0,
            f1: 1.0,
            accuracy: if n > 0 { 1.0 } else { 0.0 },
        };
    }
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let precision = ratio(tp, tp + fp);
    let recall = ratio(tp, tp + fneg);
    let f1 = if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 };
    LabelMetrics { precision, recall, iou: ratio(tp, tp + fp + fneg), f1, accuracy: ratio(tp + tn, n) }
}

/// The mean of per-shape metrics (the paper averages over shapes).
pub fn mean(ms: &[LabelMetrics]) -> LabelMetrics {
    let n = ms.len().max(1) as f64;
    let s = |f: fn(&LabelMetrics) -> f64| ms.iter().map(f).sum::<f64>() / n;
    LabelMetrics {
        precision: s(|m| m.precision),
        recall: s(|m| m.recall),
        iou: s(|m| m.iou),
        f1: s(|m| m.f1),
        accuracy: s(|m| m.accuracy),
    }
}

/// Spacing of the dense sampling of the true curves in the Chamfer distance (the paper's
/// evaluation code uses 0.002 in the normalised frame).
pub const CHAMFER_SPACING: f64 = 0.002;

/// PtF: the mean distance from each consolidated predicted sharp point to the true curves (exact
/// projection). `None` when there is no point or no curve.
pub fn ptf(points: &[[f32; 3]], curves: &crate::groundtruth::oracle::CurveIndex) -> Option<f64> {
    use rayon::prelude::*;
    if points.is_empty() || curves.curves().is_empty() {
        return None;
    }
    let sum: f64 = points
        .par_iter()
        .map(|p| {
            let q = crate::geometry::curves::V3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            curves.nearest(&q).map_or(0.0, |(_, pr)| pr.distance)
        })
        .sum();
    Some(sum / points.len() as f64)
}

/// Points on every curve at [`CHAMFER_SPACING`] (or `spacing`), for [`chamfer`].
pub fn curve_samples(curves: &[crate::geometry::curves::SharpCurve], spacing: f64) -> Vec<[f32; 3]> {
    curves.iter().flat_map(|c| c.curve().sample(spacing)).map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// Chamfer distance, non-squared: the mean distance from each predicted point to its nearest
/// curve sample plus the mean distance from each curve sample to its nearest predicted point.
/// `None` when either set is empty.
pub fn chamfer(points: &[[f32; 3]], samples: &[[f32; 3]]) -> Option<f64> {
    let a = crate::geometry::neighbors::NeighborIndex::new(points).ok()?;
    let b = crate::geometry::neighbors::NeighborIndex::new(samples).ok()?;
    let mean_nn = |from: &[[f32; 3]], to: &crate::geometry::neighbors::NeighborIndex| -> Option<f64> {
        let d = to.map_knn(from, 1, |_, nb| nb.first().map_or(0.0, |x| (x.1 as f64).sqrt())).ok()?;
        Some(d.iter().sum::<f64>() / from.len() as f64)
    };
    Some(mean_nn(points, &b)? + mean_nn(samples, &a)?)
}
