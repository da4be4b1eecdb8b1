//! The multi-task loss `w_c · BCEWithLogits + w_d · masked MSE` and its two-phase weight
//! schedule.
//!
//! burn's binary cross-entropy takes integer targets and probabilities, so the numerically
//! stable form on logits is written here: `max(x, 0) − x·y + log(1 + e^{−|x|})`. The MSE is the
//! squared length of the displacement error (voxel units), averaged over the points the oracle
//! labels sharp only: smooth points have no crease to move to, and their displacement is never
//! applied.

use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

/// Mean of `weight · BCE(logit, target)` over `weight`'s sum (weights are 0 or 1: points inside
/// the training crop).
pub fn bce_with_logits(logit: Tensor<1>, target: Tensor<1>, weight: Tensor<1>) -> Tensor<1> {
    focal_bce_with_logits(logit, target, weight, 0.0)
}

/// The focal loss of Lin et al. (2017): each point's BCE scaled by `(1 − p_t)^γ`, `p_t` the
/// probability the network gives the true label (`p_t = e^{−BCE}`, exactly), averaged as
/// [`bce_with_logits`]; `γ = 0` is plain BCE. It shifts the gradient from the many points the
/// network already gets right (flat faces, right-angle creases) to the hard ones: creases of
/// 30–60° that the generator marks sharp are a small share of the sharp points, and a BCE
/// network labels well under half of them (`benches/recall_by_curve.py`).
pub fn focal_bce_with_logits(logit: Tensor<1>, target: Tensor<1>, weight: Tensor<1>, gamma: f64) -> Tensor<1> {
    let per = logit.clone().clamp_min(0.0) - logit.clone() * target + logit.abs().neg().exp().log1p();
    let per =
        if gamma > 0.0 { per.clone() * (per.neg().exp().neg() + 1.0).clamp_min(0.0).powf_scalar(gamma) } else { per };
    let denom = weight.clone().sum().clamp_min(1.0);
    (per * weight).sum() / denom
}

/// Mean over points with `mask = 1` of `|pred − target|²` (`[n, 3]` tensors).
pub fn masked_mse(pred: Tensor<2>, target: Tensor<2>, mask: Tensor<1>) -> Tensor<1> {
    let n = mask.dims()[0];
    let per = (pred - target).powi_scalar(2).sum_dim(1).reshape([n]);
    let denom = mask.clone().sum().clamp_min(1.0);
    (per * mask).sum() / denom
}

/// The weight schedule: classification first, then displacement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    /// Epochs of the first, classification-heavy phase.
    pub phase1_epochs: usize,
    /// `(w_c, w_d)` in the first phase.
    pub phase1: (f64, f64),
    /// `(w_c, w_d)` afterwards.
    pub phase2: (f64, f64),
}

/// Epochs of the classification-heavy phase by default.
pub const DEFAULT_PHASE1_EPOCHS: usize = 2;

impl Default for Schedule {
    /// Paper-style: the first epochs mostly on labels (the displacement head already learns a
    /// little), then a displacement-heavy phase that keeps some classification weight so that the
    /// labels do not drift while the vectors are refined; 2 of the default 5 epochs, the shipped
    /// model's recipe.
    fn default() -> Self {
        Schedule { phase1_epochs: DEFAULT_PHASE1_EPOCHS, phase1: (1.0, 0.1), phase2: (0.3, 1.0) }
    }
}

impl Schedule {
    /// `(w_c, w_d)` at `epoch` (0-based).
    pub fn weights(&self, epoch: usize) -> (f64, f64) {
        if epoch < self.phase1_epochs { self.phase1 } else { self.phase2 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn t1(v: Vec<f32>, d: &Device) -> Tensor<1> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [n]), d)
    }

    #[test]
    fn bce_matches_the_textbook_formula() {
        let d = Device::flex();
        let x = [-30.0f32, -2.0, 0.0, 0.7, 25.0];
        let y = [0.0f32, 1.0, 1.0, 0.0, 1.0];
        let w = [1.0f32, 1.0, 0.0, 1.0, 1.0];
        let got: f32 = bce_with_logits(t1(x.to_vec(), &d), t1(y.to_vec(), &d), t1(w.to_vec(), &d)).into_scalar();
        // −[y log σ(x) + (1−y) log(1−σ(x))], in f64.
        let mut sum = 0.0f64;
        for i in 0..5 {
            let s = 1.0 / (1.0 + (-(x[i] as f64)).exp());
            let l = -(y[i] as f64 * s.ln() + (1.0 - y[i] as f64) * (1.0 - s).max(1e-300).ln());
            sum += w[i] as f64 * l;
        }
        assert!((got as f64 - sum / 4.0).abs() < 1e-5, "{got} vs {}", sum / 4.0);
    }

    #[test]
    fn focal_loss_matches_the_textbook_formula() {
        let d = Device::flex();
        let x = [-3.0f32, -0.4, 0.0, 0.7, 4.0, 12.0];
        let y = [0.0f32, 1.0, 1.0, 0.0, 1.0, 0.0];
        let w = [1.0f32, 1.0, 1.0, 0.0, 1.0, 1.0];
        for gamma in [0.0, 1.0, 2.0] {
            let got: f32 =
                focal_bce_with_logits(t1(x.to_vec(), &d), t1(y.to_vec(), &d), t1(w.to_vec(), &d), gamma).into_scalar();
            // −(1 − p_t)^γ log p_t with p_t = σ(x) for y = 1 and 1 − σ(x) for y = 0, in f64.
            let mut sum = 0.0f64;
            for i in 0..x.len() {
                let s = 1.0 / (1.0 + (-(x[i] as f64)).exp());
                let pt = if y[i] == 1.0 { s } else { 1.0 - s };
                sum += w[i] as f64 * -(1.0 - pt).powf(gamma) * pt.ln();
            }
            let want = sum / 5.0;
            assert!((got as f64 - want).abs() < 1e-5 * want.max(1.0), "gamma {gamma}: {got} vs {want}");
        }
    }

    #[test]
    fn mse_only_counts_sharp_points() {
        let d = Device::flex();
        let p =
            Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 0.0, 0.0, 5.0, 5.0, 5.0, 0.0, 2.0, 0.0], [3, 3]), &d);
        let t = Tensor::<2>::zeros([3, 3], &d);
        let got: f32 = masked_mse(p, t, t1(vec![1.0, 0.0, 1.0], &d)).into_scalar();
        assert!((got - (1.0 + 4.0) / 2.0).abs() < 1e-6);
    }
}
