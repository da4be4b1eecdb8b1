//! Circles and circular arcs, projected in closed form.

use super::{Curve, Projection, V3};

/// A circle or circular arc: centre, radius, an orthonormal in-plane frame `(x_axis, y_axis)`,
/// and the angular range `start .. start + sweep` (radians, counter-clockwise about
/// `x_axis × y_axis`). `sweep ≥ 2π` is a full circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleArc {
    /// Centre.
    pub center: V3,
    /// Radius (> 0).
    pub radius: f64,
    /// Unit vector to angle 0.
    pub x_axis: V3,
    /// Unit vector to angle π/2, orthogonal to `x_axis`.
    pub y_axis: V3,
    /// First angle.
    pub start: f64,
    /// Angular extent in (0, 2π].
    pub sweep: f64,
}

impl CircleArc {
    /// A full circle.
    pub fn full(center: V3, radius: f64, x_axis: V3, y_axis: V3) -> Self {
        CircleArc { center, radius, x_axis, y_axis, start: 0.0, sweep: std::f64::consts::TAU }
    }

    fn at_angle(&self, a: f64) -> V3 {
        self.center + (self.x_axis * a.cos() + self.y_axis * a.sin()) * self.radius
    }
}

impl Curve for CircleArc {
    fn point(&self, t: f64) -> V3 {
        self.at_angle(self.start + t * self.sweep.min(std::f64::consts::TAU))
    }

    fn length(&self) -> f64 {
        self.radius * self.sweep.min(std::f64::consts::TAU)
    }

    fn is_closed(&self) -> bool {
        self.sweep >= std::f64::consts::TAU
    }

    fn closest(&self, q: &V3) -> Projection {
        let d = q - self.center;
        let (u, v) = (d.dot(&self.x_axis), d.dot(&self.y_axis));
        // On the axis every circle point is equally near: take the start, deterministically.
        let angle = if u * u + v * v > 0.0 { v.atan2(u) } else { self.start };
        let sweep = self.sweep.min(std::f64::consts::TAU);
        let rel = (angle - self.start).rem_euclid(std::f64::consts::TAU);
        let make = |t: f64| {
            let point = self.point(t);
            Projection { t, point, distance: (q - point).norm() }
        };
        if self.is_closed() || rel <= sweep {
            return make(if sweep > 0.0 { (rel / sweep).min(1.0) } else { 0.0 });
        }
        // Outside the arc, distance grows with the angular gap, so the nearer end point wins.
        let (s, e) = (make(0.0), make(1.0));
        if s.distance <= e.distance { s } else { e }
    }
}
