//! Line segments.

use super::{Curve, Projection, V3};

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
