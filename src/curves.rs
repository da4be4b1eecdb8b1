//! Parametric sharp curves and their exact closest points: the ground truth of the
//! point-to-feature oracle. Line segments and circles/circular arcs are projected in closed form;
//! ellipses by a dense seed followed by Newton refinement. B-splines follow (issue 3).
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

/// Seeds per full turn for the ellipse's closest-point search: enough that the best seed lies
/// in the basin of the true minimum for axis ratios up to 1:50.
const ELLIPSE_SEEDS: usize = 256;
/// Newton stops when the angle step is below this (radians), i.e. well under 1e-7 in length
/// for the unit-scale curves of the normalised frame.
const NEWTON_TOL: f64 = 1e-10;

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
        // Newton on g(u) = (P - q)·P' = 0, kept inside the range for arcs.
        let mut u = best_u;
        for _ in 0..50 {
            let th = self.start + u;
            let r = self.at(th) - q;
            let (p1, p2) = (self.d1(th), self.d2(th));
            let g = r.dot(&p1);
            let dg = p1.norm_squared() + r.dot(&p2);
            if dg <= 0.0 {
                break; // not locally convex here: keep the seed
            }
            let mut next = u - g / dg;
            if closed {
                next = next.rem_euclid(std::f64::consts::TAU);
            } else {
                next = next.clamp(0.0, sweep);
            }
            let step = (next - u).abs();
            u = next;
            if step < NEWTON_TOL {
                break;
            }
        }
        if dist(u) > best_d {
            u = best_u;
        }
        let t = if sweep > 0.0 { (u / sweep).clamp(0.0, 1.0) } else { 0.0 };
        let point = self.point(t);
        Projection { t, point, distance: (q - point).norm() }
    }

    fn sample(&self, spacing: f64) -> Vec<V3> {
        // Invert the arc-length table so that samples are uniform in length, not in angle.
        let sweep = self.sweep_c();
        let m = 4096usize;
        let mut cum = Vec::with_capacity(m + 1);
        cum.push(0.0);
        for i in 1..=m {
            let (u0, u1) = (sweep * (i - 1) as f64 / m as f64, sweep * i as f64 / m as f64);
            let mid = self.d1(self.start + 0.5 * (u0 + u1)).norm();
            let ends = self.d1(self.start + u0).norm() + self.d1(self.start + u1).norm();
            cum.push(cum[i - 1] + (u1 - u0) * (4.0 * mid + ends) / 6.0);
        }
        let len = cum[m];
        let n = if spacing > 0.0 && len.is_finite() { (len / spacing).ceil().max(1.0) as usize } else { 1 };
        let last = if self.is_closed() { n - 1 } else { n };
        let mut j = 0;
        (0..=last)
            .map(|i| {
                let target = len * i as f64 / n as f64;
                while j + 1 < m && cum[j + 1] < target {
                    j += 1;
                }
                let span = cum[j + 1] - cum[j];
                let f = if span > 0.0 { ((target - cum[j]) / span).clamp(0.0, 1.0) } else { 0.0 };
                self.at(self.start + sweep * (j as f64 + f) / m as f64)
            })
            .collect()
    }
}
