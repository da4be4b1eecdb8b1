//! Parametric sharp curves and their exact closest points: the ground truth of the
//! point-to-feature oracle. This part covers line segments and circles/circular arcs in closed
//! form; ellipses and B-splines follow (issue 3).
//!
//! Every curve is parametrised on `t ∈ [0, 1]` and computed in f64.

use nalgebra::Vector3;

/// A 3D vector in f64.
pub type V3 = Vector3<f64>;

/// The closest point of a curve to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Parameter in [0, 1].
    pub t: f64,
    /// The point on the curve.
    pub point: V3,
    /// Distance from the query.
    pub distance: f64,
}

/// What every sharp curve provides.
pub trait Curve {
    /// The point at parameter `t ∈ [0, 1]`.
    fn point(&self, t: f64) -> V3;
    /// Arc length.
    fn length(&self) -> f64;
    /// Whether the curve closes on itself (then `t = 1` is `t = 0`).
    fn is_closed(&self) -> bool;
    /// The closest point to `q`.
    fn closest(&self, q: &V3) -> Projection;

    /// Points at uniform arc-length spacing of at most `spacing` (the end point is included for
    /// open curves and left out for closed ones, where it repeats the start).
    fn sample(&self, spacing: f64) -> Vec<V3> {
        let len = self.length();
        let n = if spacing > 0.0 && len.is_finite() { (len / spacing).ceil().max(1.0) as usize } else { 1 };
        let last = if self.is_closed() { n - 1 } else { n };
        (0..=last).map(|i| self.point(i as f64 / n as f64)).collect()
    }
}

/// A straight segment from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start.
    pub a: V3,
    /// End.
    pub b: V3,
}

impl Curve for Segment {
    fn point(&self, t: f64) -> V3 {
        self.a + (self.b - self.a) * t
    }

    fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }

    fn is_closed(&self) -> bool {
        false
    }

    fn closest(&self, q: &V3) -> Projection {
        let ab = self.b - self.a;
        let l2 = ab.norm_squared();
        // A degenerate segment is its start point.
        let t = if l2 > 0.0 { ((q - self.a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let point = self.point(t);
        Projection { t, point, distance: (q - point).norm() }
    }
}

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
