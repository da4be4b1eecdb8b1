//! Parametric sharp curves and their exact closest points: the ground truth of the
//! point-to-feature oracle. Line segments and circles/circular arcs are projected in closed form;
//! ellipses by a dense seed followed by Newton refinement; B-splines likewise (`bspline`).
//!
//! Every curve is parametrised on `t ∈ [0, 1]` and computed in f64.

mod bspline;
mod circle;
mod ellipse;
mod segment;

pub use bspline::{BSpline, BSplineError};
pub use circle::CircleArc;
pub use ellipse::EllipseArc;
pub use segment::Segment;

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
    ///
    /// The default suits curves whose parameter is proportional to arc length (segments,
    /// circles); others override it with [`sample_by_arc_length`].
    fn sample(&self, spacing: f64) -> Vec<V3> {
        let n = interval_count(self.length(), spacing);
        let last = if self.is_closed() { n - 1 } else { n };
        (0..=last).map(|i| self.point(i as f64 / n as f64)).collect()
    }
}

/// How many equal intervals of at most `spacing` cover `length` (at least 1).
fn interval_count(length: f64, spacing: f64) -> usize {
    if spacing > 0.0 && length.is_finite() { (length / spacing).ceil().max(1.0) as usize } else { 1 }
}

/// Points at uniform arc-length spacing for a curve whose parameter is not arc length: a dense
/// table of the cumulative chord length over `table` parameter steps is inverted by linear
/// interpolation (error below (length/table)² curvature terms, far under the spacing).
pub fn sample_by_arc_length(point: impl Fn(f64) -> V3, closed: bool, spacing: f64, table: usize) -> Vec<V3> {
    let m = table.max(16);
    let nodes: Vec<V3> = (0..=m).map(|i| point(i as f64 / m as f64)).collect();
    let mut cum = Vec::with_capacity(m + 1);
    cum.push(0.0);
    for i in 1..=m {
        cum.push(cum[i - 1] + (nodes[i] - nodes[i - 1]).norm());
    }
    let len = cum[m];
    let n = interval_count(len, spacing);
    let last = if closed { n - 1 } else { n };
    let mut j = 0;
    (0..=last)
        .map(|i| {
            let target = len * i as f64 / n as f64;
            while j + 1 < m && cum[j + 1] < target {
                j += 1;
            }
            let span = cum[j + 1] - cum[j];
            let f = if span > 0.0 { ((target - cum[j]) / span).clamp(0.0, 1.0) } else { 0.0 };
            point((j as f64 + f) / m as f64)
        })
        .collect()
}

/// Minimises |P(u) - q|² over `u ∈ [lo, hi]` (wrapping when `closed`) by Newton's method on
/// g(u) = (P - q)·P' from the seed `u0`, with derivatives `d1`, `d2`. Returns the parameter,
/// never worse than the seed.
pub(crate) fn newton_refine(
    q: &V3,
    u0: f64,
    (lo, hi): (f64, f64),
    closed: bool,
    p: impl Fn(f64) -> V3,
    d1: impl Fn(f64) -> V3,
    d2: impl Fn(f64) -> V3,
) -> f64 {
    let dist = |u: f64| (p(u) - q).norm_squared();
    let mut u = u0;
    for _ in 0..50 {
        let r = p(u) - q;
        let (t1, t2) = (d1(u), d2(u));
        let dg = t1.norm_squared() + r.dot(&t2);
        if dg <= 0.0 {
            break; // not locally convex: keep what we have
        }
        let mut next = u - r.dot(&t1) / dg;
        next = if closed { lo + (next - lo).rem_euclid(hi - lo) } else { next.clamp(lo, hi) };
        let moved = (next - u).abs() * t1.norm();
        u = next;
        if moved < NEWTON_TOL {
            break;
        }
    }
    if dist(u) <= dist(u0) { u } else { u0 }
}

/// Newton stops when a step moves the point by less than this: far below the 1e-7 that the
/// unit-scale normalised frame needs, because going further is cheap.
const NEWTON_TOL: f64 = 1e-10;

/// Any one curve: a sharp curve of a model, or a crease the graph fitted.
#[derive(Debug, Clone, PartialEq)]
pub enum SharpCurve {
    /// A line segment.
    Segment(Segment),
    /// A circle or arc.
    Circle(CircleArc),
    /// An ellipse or elliptic arc.
    Ellipse(EllipseArc),
    /// A B-spline.
    BSpline(BSpline),
}

impl SharpCurve {
    /// The curve as a trait object.
    pub fn curve(&self) -> &dyn Curve {
        match self {
            SharpCurve::Segment(c) => c,
            SharpCurve::Circle(c) => c,
            SharpCurve::Ellipse(c) => c,
            SharpCurve::BSpline(c) => c,
        }
    }

    /// ABC's name of the type.
    pub fn kind(&self) -> &'static str {
        match self {
            SharpCurve::Segment(_) => "Line",
            SharpCurve::Circle(_) => "Circle",
            SharpCurve::Ellipse(_) => "Ellipse",
            SharpCurve::BSpline(_) => "BSpline",
        }
    }

    /// The closest point to `q`.
    pub fn closest(&self, q: &V3) -> Projection {
        self.curve().closest(q)
    }

    /// The curve under a rotation about the origin.
    pub fn rotated(&self, r: &nalgebra::Rotation3<f64>) -> SharpCurve {
        match self {
            SharpCurve::Segment(s) => SharpCurve::Segment(Segment { a: r * s.a, b: r * s.b }),
            SharpCurve::Circle(c) => {
                SharpCurve::Circle(CircleArc { center: r * c.center, x_axis: r * c.x_axis, y_axis: r * c.y_axis, ..*c })
            }
            SharpCurve::Ellipse(e) => SharpCurve::Ellipse(EllipseArc {
                center: r * e.center,
                x_axis: r * e.x_axis,
                y_axis: r * e.y_axis,
                ..*e
            }),
            SharpCurve::BSpline(b) => SharpCurve::BSpline(b.map_poles(|p| r * p)),
        }
    }

    /// Applies `p ↦ (p − center) / scale` to the curve (the normalisation of the foundation).
    pub fn normalized(&self, center: &V3, scale: f64) -> SharpCurve {
        let f = |p: &V3| (p - center) / scale;
        match self {
            SharpCurve::Segment(s) => SharpCurve::Segment(Segment { a: f(&s.a), b: f(&s.b) }),
            SharpCurve::Circle(c) => {
                SharpCurve::Circle(CircleArc { center: f(&c.center), radius: c.radius / scale, ..*c })
            }
            SharpCurve::Ellipse(e) => {
                SharpCurve::Ellipse(EllipseArc { center: f(&e.center), a: e.a / scale, b: e.b / scale, ..*e })
            }
            SharpCurve::BSpline(b) => SharpCurve::BSpline(b.map_poles(|p| f(&p))),
        }
    }
}
