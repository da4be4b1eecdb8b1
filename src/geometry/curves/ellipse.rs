//! Ellipses and elliptic arcs: dense seed, then Newton.

use super::{Curve, Projection, V3, newton_refine, sample_by_arc_length};

/// Seeds per full turn for the ellipse's closest-point search: enough that the best seed lies
/// in the basin of the true minimum for axis ratios up to 1:50.
const ELLIPSE_SEEDS: usize = 256;

/// An ellipse or elliptic arc: `center + a·cos θ·x_axis + b·sin θ·y_axis` for θ in
/// `start .. start + sweep` (`sweep ≥ 2π` is closed). `x_axis` is the major direction when
/// `a ≥ b`; the axes are orthonormal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipseArc {
    /// Centre.
    pub center: V3,
    /// Radius along `x_axis`.
    pub a: f64,
    /// Radius along `y_axis`.
    pub b: f64,
    /// Unit vector to θ = 0.
    pub x_axis: V3,
    /// Unit vector to θ = π/2.
    pub y_axis: V3,
    /// First angle.
    pub start: f64,
    /// Angular extent in (0, 2π].
    pub sweep: f64,
}

impl EllipseArc {
    fn sweep_c(&self) -> f64 {
        self.sweep.min(std::f64::consts::TAU)
    }

    fn at(&self, th: f64) -> V3 {
        self.center + self.x_axis * (self.a * th.cos()) + self.y_axis * (self.b * th.sin())
    }

    fn d1(&self, th: f64) -> V3 {
        self.x_axis * (-self.a * th.sin()) + self.y_axis * (self.b * th.cos())
    }

    fn d2(&self, th: f64) -> V3 {
        self.x_axis * (-self.a * th.cos()) + self.y_axis * (-self.b * th.sin())
    }

    /// Arc length from `start` to `start + u`, by composite Simpson's rule on 2048 intervals
    /// per full turn (error far below 1e-9 for the ellipses of CAD parts).
    fn length_to(&self, u: f64) -> f64 {
        let n = ((2048.0 * u.abs() / std::f64::consts::TAU).ceil() as usize).max(2) & !1usize;
        let h = u / n as f64;
        let speed = |k: usize| self.d1(self.start + k as f64 * h).norm();
        let mut acc = speed(0) + speed(n);
        for k in 1..n {
            acc += speed(k) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        acc * h / 3.0
    }
}

impl Curve for EllipseArc {
    fn point(&self, t: f64) -> V3 {
        self.at(self.start + t * self.sweep_c())
    }

    fn length(&self) -> f64 {
        self.length_to(self.sweep_c())
    }

    fn is_closed(&self) -> bool {
        self.sweep >= std::f64::consts::TAU
    }

    fn closest(&self, q: &V3) -> Projection {
        let sweep = self.sweep_c();
        let closed = self.is_closed();
        let seeds = ((ELLIPSE_SEEDS as f64 * sweep / std::f64::consts::TAU).ceil() as usize).max(8);
        let dist = |u: f64| (self.at(self.start + u) - q).norm_squared();
        // Dense seed over the angular range (end points included for arcs).
        let (mut best_u, mut best_d) = (0.0, dist(0.0));
        for i in 1..=seeds {
            let u = sweep * i as f64 / seeds as f64;
            let d = dist(u);
            if d < best_d {
                (best_u, best_d) = (u, d);
            }
        }
        let s0 = self.start;
        let u = newton_refine(
            q,
            best_u,
            (0.0, sweep),
            closed,
            |u| self.at(s0 + u),
            |u| self.d1(s0 + u),
            |u| self.d2(s0 + u),
        );
        let t = if sweep > 0.0 { (u / sweep).clamp(0.0, 1.0) } else { 0.0 };
        let point = self.point(t);
        Projection { t, point, distance: (q - point).norm() }
    }

    fn sample(&self, spacing: f64) -> Vec<V3> {
        sample_by_arc_length(|t| self.point(t), self.is_closed(), spacing, 8192)
    }
}
