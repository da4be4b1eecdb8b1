//! B-spline curves of any degree, rational or not, with clamped, open (unclamped) or periodic
//! knot vectors. Evaluation by de Boor's algorithm in homogeneous coordinates; closest point by
//! a dense seed (32 samples per knot span) followed by Newton refinement with central-difference
//! derivatives. Degree 1 is a polyline through the poles and is projected exactly.

use thiserror::Error;

use super::{Curve, Projection, Segment, V3, newton_refine, sample_by_arc_length};

/// Why a B-spline definition is invalid.
#[derive(Debug, Error, PartialEq)]
pub enum BSplineError {
    /// Degree 0.
    #[error("degree must be at least 1")]
    Degree,
    /// Too few poles for the degree.
    #[error("{poles} poles are too few for degree {degree} (need at least {})", degree + 1)]
    TooFewPoles {
        /// Poles given.
        poles: usize,
        /// The degree.
        degree: usize,
    },
    /// The knot vector does not fit the poles.
    #[error(
        "{knots} knots do not fit {poles} poles of degree {degree} (need poles + degree + 1, or poles + 1 for a periodic curve)"
    )]
    KnotCount {
        /// Knots given.
        knots: usize,
        /// Poles given.
        poles: usize,
        /// The degree.
        degree: usize,
    },
    /// Knots decrease, are not finite, or span an empty domain.
    #[error("knots must be finite, non-decreasing and span a non-empty domain")]
    Knots,
    /// Weights are missing, of the wrong count, or not positive.
    #[error("weights must be positive and one per pole")]
    Weights,
    /// A pole is not finite.
    #[error("pole {0} is not finite")]
    Pole(usize),
}

/// A B-spline curve, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    knots: Vec<f64>,
    /// Homogeneous poles (w·x, w·y, w·z, w).
    poles: Vec<[f64; 4]>,
    lo: f64,
    hi: f64,
    periodic: bool,
    closed: bool,
    /// The poles and knots as given (before periodic wrapping), for writing the curve back.
    source_poles: Vec<V3>,
    source_knots: Vec<f64>,
}

impl BSpline {
    /// Builds a B-spline.
    ///
    /// # Arguments
    /// - `degree` ≥ 1;
    /// - `knots`: `poles + degree + 1` values (clamped or open), or `poles + 1` values for a
    ///   periodic curve (the knot vector and poles are then wrapped);
    /// - `weights`: `None` for a polynomial curve, else one positive weight per pole;
    /// - `periodic`: whether the curve is periodic (wraps around).
    ///
    /// # Errors
    /// [`BSplineError`] naming what does not fit.
    pub fn new(
        degree: usize,
        knots: &[f64],
        poles: &[V3],
        weights: Option<&[f64]>,
        periodic: bool,
    ) -> Result<Self, BSplineError> {
        if degree == 0 {
            return Err(BSplineError::Degree);
        }
        let n = poles.len();
        if n < 2 || (!periodic && n < degree + 1) {
            return Err(BSplineError::TooFewPoles { poles: n, degree });
        }
        if let Some(i) = poles.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(BSplineError::Pole(i));
        }
        if knots.iter().any(|k| !k.is_finite()) || knots.windows(2).any(|w| w[1] < w[0]) {
            return Err(BSplineError::Knots);
        }
        let w: Vec<f64> = match weights {
            Some(w) if w.len() == n && w.iter().all(|&x| x.is_finite() && x > 0.0) => w.to_vec(),
            Some(_) => return Err(BSplineError::Weights),
            None => vec![1.0; n],
        };
        let hom = |i: usize| [poles[i].x * w[i], poles[i].y * w[i], poles[i].z * w[i], w[i]];
        let src_knots = knots.to_vec();
        let (knots, hpoles, lo, hi) = if knots.len() == n + degree + 1 {
            (knots.to_vec(), (0..n).map(hom).collect::<Vec<_>>(), knots[degree], knots[n])
        } else if periodic && knots.len() == n + 1 {
            // Unclamped periodic: poles wrap by `degree`, knots continue with the period.
            let period = knots[n] - knots[0];
            let at = |j: isize| {
                let (q, r) = (j.div_euclid(n as isize), j.rem_euclid(n as isize) as usize);
                knots[r] + q as f64 * period
            };
            let ext: Vec<f64> = (0..(n + 2 * degree + 1) as isize).map(|i| at(i - degree as isize)).collect();
            let hp: Vec<[f64; 4]> = (0..n + degree).map(|i| hom(i % n)).collect();
            (ext, hp, knots[0], knots[n])
        } else {
            return Err(BSplineError::KnotCount { knots: knots.len(), poles: n, degree });
        };
        if hi <= lo {
            return Err(BSplineError::Knots);
        }
        let mut s = BSpline {
            degree,
            knots,
            poles: hpoles,
            lo,
            hi,
            periodic,
            closed: periodic,
            source_poles: poles.to_vec(),
            source_knots: src_knots,
        };
        let gap = (s.eval(lo) - s.eval(hi)).norm();
        let scale = poles.iter().map(|p| (p - poles[0]).norm()).fold(0.0, f64::max).max(1e-300);
        s.closed = periodic || gap <= 1e-9 * scale;
        Ok(s)
    }

    /// The same curve with every pole mapped by `f` (exact for affine maps, rational curves
    /// included, since the weights stay with their poles).
    pub fn map_poles(&self, f: impl Fn(V3) -> V3) -> BSpline {
        let poles = self
            .poles
            .iter()
            .map(|h| {
                let w = h[3];
                let q = f(V3::new(h[0] / w, h[1] / w, h[2] / w));
                [q.x * w, q.y * w, q.z * w, w]
            })
            .collect();
        let source_poles = self.source_poles.iter().map(|&p| f(p)).collect();
        BSpline { poles, source_poles, ..self.clone() }
    }

    /// The poles as given.
    pub fn poles(&self) -> &[V3] {
        &self.source_poles
    }

    /// The knots as given.
    pub fn source_knots(&self) -> &[f64] {
        &self.source_knots
    }

    /// Whether the curve was built periodic.
    pub fn is_periodic(&self) -> bool {
        self.periodic
    }

    /// The parameter domain `[lo, hi]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The knot span index k with `knots[k] ≤ u < knots[k+1]`, clamped to the valid spans.
    fn span(&self, u: f64) -> usize {
        let p = self.degree;
        let last = self.poles.len() - 1;
        // Largest k in [p, last] with knots[k] <= u.
        let k = p + self.knots[p..=last].partition_point(|&x| x <= u);
        k.saturating_sub(1).clamp(p, last)
    }

    /// de Boor at parameter `u` (extrapolating the end spans outside the domain).
    pub fn eval(&self, u: f64) -> V3 {
        let p = self.degree;
        let k = self.span(u);
        let mut d: Vec<[f64; 4]> = (0..=p).map(|j| self.poles[j + k - p]).collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let a = self.knots[j + k - p];
                let b = self.knots[j + 1 + k - r];
                let alpha = if b > a { (u - a) / (b - a) } else { 0.0 };
                let (prev, cur) = (d[j - 1], d[j]);
                d[j] = std::array::from_fn(|c| (1.0 - alpha) * prev[c] + alpha * cur[c]);
            }
        }
        let h = d[p];
        V3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3])
    }

    fn wrap(&self, u: f64) -> f64 {
        if self.periodic { self.lo + (u - self.lo).rem_euclid(self.hi - self.lo) } else { u }
    }

    fn step(&self) -> f64 {
        1e-5 * (self.hi - self.lo)
    }

    fn d1(&self, u: f64) -> V3 {
        let h = self.step();
        (self.eval(self.wrap(u + h)) - self.eval(self.wrap(u - h))) / (2.0 * h)
    }

    fn d2(&self, u: f64) -> V3 {
        let h = self.step() * 10.0;
        (self.eval(self.wrap(u + h)) - self.eval(u) * 2.0 + self.eval(self.wrap(u - h))) / (h * h)
    }

    /// Parameters of the non-empty knot spans inside the domain, as `(start, end)`.
    fn spans(&self) -> Vec<(f64, f64)> {
        self.knots.windows(2).map(|w| (w[0].max(self.lo), w[1].min(self.hi))).filter(|(a, b)| b > a).collect()
    }

    fn u_of(&self, t: f64) -> f64 {
        self.lo + t * (self.hi - self.lo)
    }

    fn project_polyline(&self, q: &V3) -> Projection {
        // Degree 1: the curve is the polyline through the poles; span i joins poles i and i+1.
        let mut best: Option<Projection> = None;
        for (a, b) in self.spans() {
            let (pa, pb) = (self.eval(a), self.eval(b));
            let pr = Segment { a: pa, b: pb }.closest(q);
            let u = a + pr.t * (b - a);
            let cand = Projection { t: (u - self.lo) / (self.hi - self.lo), point: pr.point, distance: pr.distance };
            if best.is_none_or(|b| cand.distance < b.distance) {
                best = Some(cand);
            }
        }
        best.unwrap_or_else(|| {
            let point = self.eval(self.lo);
            Projection { t: 0.0, point, distance: (q - point).norm() }
        })
    }
}

impl Curve for BSpline {
    fn point(&self, t: f64) -> V3 {
        self.eval(self.u_of(t.clamp(0.0, 1.0)))
    }

    fn length(&self) -> f64 {
        if self.degree == 1 {
            return self.spans().into_iter().map(|(a, b)| (self.eval(b) - self.eval(a)).norm()).sum();
        }
        // 5-point Gauss–Legendre on 16 pieces per span; nodes are interior, so kinks at knots
        // never fall inside a derivative stencil.
        const X: [f64; 5] =
            [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
        const W: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let mut total = 0.0;
        for (a, b) in self.spans() {
            let pieces = 16;
            let w = (b - a) / pieces as f64;
            let h = 1e-7 * w;
            for i in 0..pieces {
                let mid = a + (i as f64 + 0.5) * w;
                for (x, wt) in X.iter().zip(W) {
                    let u = mid + 0.5 * w * x;
                    let speed = ((self.eval(u + h) - self.eval(u - h)) / (2.0 * h)).norm();
                    total += 0.5 * w * wt * speed;
                }
            }
        }
        total
    }

    fn is_closed(&self) -> bool {
        self.closed
    }

    fn closest(&self, q: &V3) -> Projection {
        if self.degree == 1 {
            return self.project_polyline(q);
        }
        let (mut best_u, mut best_d) = (self.lo, f64::INFINITY);
        for (a, b) in self.spans() {
            for i in 0..=32 {
                let u = a + (b - a) * i as f64 / 32.0;
                let d = (self.eval(u) - q).norm_squared();
                if d < best_d {
                    (best_u, best_d) = (u, d);
                }
            }
        }
        let u = newton_refine(
            q,
            best_u,
            (self.lo, self.hi),
            self.periodic,
            |u| self.eval(u),
            |u| self.d1(u),
            |u| self.d2(u),
        );
        let t = ((u - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0);
        let point = self.eval(u);
        Projection { t, point, distance: (q - point).norm() }
    }

    fn sample(&self, spacing: f64) -> Vec<V3> {
        let table = 256 * self.spans().len().max(1);
        sample_by_arc_length(|t| self.point(t), self.is_closed(), spacing, table)
    }
}
