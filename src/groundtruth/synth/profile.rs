//! Closed 2D profiles made of lines, circular arcs, elliptic arcs and B-splines, from which the
//! generator extrudes prismatic layers. Profiles are counter-clockwise.

use nalgebra::{Matrix2, Vector2};

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{BSpline, CircleArc, Curve, EllipseArc, Segment, V3};

/// A 2D vector.
pub type V2 = Vector2<f64>;

/// One piece of a profile.
#[derive(Debug, Clone, PartialEq)]
pub enum Piece {
    /// A straight piece.
    Line(V2, V2),
    /// An elliptic (or, with `a == b` and `circle`, circular) arc:
    /// `c + a·cos θ·x + b·sin θ·y`, θ from `start` over `sweep` (negative sweeps run clockwise).
    Arc {
        /// Centre.
        c: V2,
        /// Radius along `x`.
        a: f64,
        /// Radius along `y`.
        b: f64,
        /// Unit direction of θ = 0.
        x: V2,
        /// Unit direction of θ = π/2 (orthogonal to `x`).
        y: V2,
        /// First angle.
        start: f64,
        /// Signed angular extent.
        sweep: f64,
        /// Whether it is written as a circle (a == b).
        circle: bool,
    },
    /// A periodic cubic B-spline through the whole loop (the only piece of its loop).
    Spline {
        /// Poles (the knot vector is uniform and periodic).
        poles: Vec<V2>,
    },
}

fn rot90(v: V2) -> V2 {
    V2::new(-v.y, v.x)
}

impl Piece {
    /// A circular arc.
    pub fn circle(c: V2, r: f64, start: f64, sweep: f64) -> Piece {
        Piece::Arc { c, a: r, b: r, x: V2::x(), y: V2::y(), start, sweep, circle: true }
    }

    /// The point at `t ∈ [0,1]`.
    pub fn at(&self, t: f64) -> V2 {
        match self {
            Piece::Line(a, b) => a + (b - a) * t,
            Piece::Arc { c, a, b, x, y, start, sweep, .. } => {
                let th = start + t * sweep;
                c + x * (a * th.cos()) + y * (b * th.sin())
            }
            Piece::Spline { .. } => {
                let s = self.spline3(0.0).expect("valid spline");
                let p = s.point(t);
                V2::new(p.x, p.y)
            }
        }
    }

    /// Unit tangent at `t ∈ {0, 1}` (direction of travel).
    pub fn tangent(&self, t: f64) -> V2 {
        match self {
            Piece::Line(a, b) => (b - a).normalize(),
            Piece::Arc { a, b, x, y, start, sweep, .. } => {
                let th = start + t * sweep;
                ((x * (-a * th.sin()) + y * (b * th.cos())) * sweep.signum()).normalize()
            }
            Piece::Spline { .. } => {
                let h = 1e-6;
                let (p, q) = if t < 0.5 { (self.at(0.0), self.at(h)) } else { (self.at(1.0 - h), self.at(1.0)) };
                (q - p).normalize()
            }
        }
    }

    fn spline3(&self, z: f64) -> Option<BSpline> {
        let Piece::Spline { poles } = self else { return None };
        let n = poles.len();
        let knots: Vec<f64> = (0..=n).map(|i| i as f64).collect();
        let p3: Vec<V3> = poles.iter().map(|p| V3::new(p.x, p.y, z)).collect();
        BSpline::new(3, &knots, &p3, None, true).ok()
    }

    /// Sample parameters for meshing: both ends, plus interior points on curved pieces at most
    /// `step` apart in length and 7.5° apart in angle.
    pub fn params(&self, step: f64) -> Vec<f64> {
        let n = match self {
            // Straight pieces are not subdivided: collinear cap vertices would make the
            // ear-clipping triangulation emit zero-area triangles.
            Piece::Line(..) => 1,
            Piece::Arc { a, b, sweep, .. } => {
                // The tangent turns up to max(a/b, b/a) times faster than the eccentric anomaly
                // (at the ends of the major axis), so flat ellipses get more points: facets then
                // meet at most 7.5° apart, well under any sharpness threshold.
                let ratio = (a / b).max(b / a);
                let by_angle = (sweep.abs() * ratio / 7.5f64.to_radians()).ceil();
                let by_len = (a.max(*b) * sweep.abs() / step).ceil();
                by_angle.max(by_len).max(2.0) as usize
            }
            Piece::Spline { poles } => 24 * poles.len(),
        };
        (0..=n).map(|i| i as f64 / n as f64).collect()
    }

    /// The piece under `diag(sx, sy)`: lines and splines map their points; arcs become arcs of
    /// the image ellipse in principal-axis form (an SVD of the linear part).
    pub fn scaled(&self, sx: f64, sy: f64) -> Piece {
        let s = |p: &V2| V2::new(p.x * sx, p.y * sy);
        match self {
            Piece::Line(a, b) => Piece::Line(s(a), s(b)),
            Piece::Spline { poles } => Piece::Spline { poles: poles.iter().map(s).collect() },
            Piece::Arc { c, a, b, x, y, start, sweep, circle } => {
                if (sx - sy).abs() < 1e-12 {
                    return Piece::Arc {
                        c: s(c),
                        a: a * sx,
                        b: b * sx,
                        x: *x,
                        y: *y,
                        start: *start,
                        sweep: *sweep,
                        circle: *circle,
                    };
                }
                // Image of (cos θ, sin θ) is M·(cos θ, sin θ) with M = S·[a·x, b·y].
                let m = Matrix2::new(sx, 0.0, 0.0, sy) * Matrix2::from_columns(&[x * *a, y * *b]);
                let svd = m.svd(true, true);
                let (mut u, mut vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
                let mut sig = svd.singular_values;
                if sig[0] < sig[1] {
                    sig.swap_rows(0, 1);
                    u.swap_columns(0, 1);
                    vt.swap_rows(0, 1);
                }
                // Make V a rotation by φ, so that Vᵀ(cos θ, sin θ) = (cos(θ−φ), sin(θ−φ)).
                if vt.determinant() < 0.0 {
                    vt.row_mut(1).neg_mut();
                    u.column_mut(1).neg_mut();
                }
                let phi = vt[(0, 1)].atan2(vt[(0, 0)]);
                Piece::Arc {
                    c: s(c),
                    a: sig[0],
                    b: sig[1],
                    x: u.column(0).into(),
                    y: u.column(1).into(),
                    start: start - phi,
                    sweep: *sweep,
                    circle: false,
                }
            }
        }
    }

    /// The piece lifted to height `z` as a ground-truth curve.
    pub fn lift(&self, z: f64) -> SharpCurve {
        let l = |p: &V2| V3::new(p.x, p.y, z);
        match self {
            Piece::Line(a, b) => SharpCurve::Segment(Segment { a: l(a), b: l(b) }),
            Piece::Arc { c, a, b, x, y, start, sweep, circle } => {
                // Curves run counter-clockwise in their own frame: flip y for negative sweeps.
                let (yy, st, sw) = if *sweep < 0.0 { (-y, -start, -sweep) } else { (*y, *start, *sweep) };
                let (x3, y3) = (V3::new(x.x, x.y, 0.0), V3::new(yy.x, yy.y, 0.0));
                if *circle {
                    SharpCurve::Circle(CircleArc {
                        center: l(c),
                        radius: *a,
                        x_axis: x3,
                        y_axis: y3,
                        start: st,
                        sweep: sw,
                    })
                } else if a >= b {
                    SharpCurve::Ellipse(EllipseArc {
                        center: l(c),
                        a: *a,
                        b: *b,
                        x_axis: x3,
                        y_axis: y3,
                        start: st,
                        sweep: sw,
                    })
                } else {
                    // Major axis along y: rotate the frame by 90° (θ' = θ − π/2).
                    let (nx, ny) = (y3, -x3);
                    SharpCurve::Ellipse(EllipseArc {
                        center: l(c),
                        a: *b,
                        b: *a,
                        x_axis: nx,
                        y_axis: ny,
                        start: st - std::f64::consts::FRAC_PI_2,
                        sweep: sw,
                    })
                }
            }
            Piece::Spline { .. } => SharpCurve::BSpline(self.spline3(z).expect("valid periodic spline")),
        }
    }
}

/// A closed, counter-clockwise loop of pieces (each piece ends where the next starts).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The pieces in order.
    pub pieces: Vec<Piece>,
}

impl Profile {
    /// Meshing polyline: `(point, piece index, parameter)` for every vertex, each piece's start
    /// included and its end left to the next piece.
    pub fn polyline(&self, step: f64) -> Vec<(V2, usize, f64)> {
        let mut out = Vec::new();
        for (i, p) in self.pieces.iter().enumerate() {
            let ts = p.params(step);
            for &t in &ts[..ts.len() - 1] {
                out.push((p.at(t), i, t));
            }
        }
        out
    }

    /// Exterior turn angle (radians, ≥ 0) at the start of piece `i`, between the previous
    /// piece's end tangent and this piece's start tangent.
    pub fn turn_at(&self, i: usize) -> f64 {
        let n = self.pieces.len();
        let prev = &self.pieces[(i + n - 1) % n];
        let (t0, t1) = (prev.tangent(1.0), self.pieces[i].tangent(0.0));
        t0.dot(&t1).clamp(-1.0, 1.0).acos()
    }

    /// Signed area (positive for counter-clockwise), from a fine polyline.
    pub fn area(&self, step: f64) -> f64 {
        let p = self.polyline(step);
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i].0, p[(i + 1) % p.len()].0);
                a.x * b.y - a.y * b.x
            })
            .sum::<f64>()
            / 2.0
    }

    /// The profile under `diag(sx, sy)`.
    pub fn scaled(&self, sx: f64, sy: f64) -> Profile {
        Profile { pieces: self.pieces.iter().map(|p| p.scaled(sx, sy)).collect() }
    }

    /// The profile moved by `d`.
    pub fn translated(&self, d: V2) -> Profile {
        self.rigid(|p| p + d, |v| v)
    }

    /// The profile under a rigid motion given by its action on points (`point`) and on
    /// directions (`dir`): arcs keep their radii, their axes turn with `dir`.
    pub fn rigid(&self, point: impl Fn(&V2) -> V2, dir: impl Fn(V2) -> V2) -> Profile {
        Profile {
            pieces: self
                .pieces
                .iter()
                .map(|q| match q {
                    Piece::Line(a, b) => Piece::Line(point(a), point(b)),
                    Piece::Arc { c, a, b, x, y, start, sweep, circle } => Piece::Arc {
                        c: point(c),
                        a: *a,
                        b: *b,
                        x: dir(*x),
                        y: dir(*y),
                        start: *start,
                        sweep: *sweep,
                        circle: *circle,
                    },
                    Piece::Spline { poles } => Piece::Spline { poles: poles.iter().map(&point).collect() },
                })
                .collect(),
        }
    }
}

/// Whether `p` is inside the closed polygon `poly` (even-odd rule).
pub fn inside(p: V2, poly: &[V2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            c = !c;
        }
    }
    c
}

/// Distance from `p` to the closed polyline `poly`.
pub fn distance_to(p: V2, poly: &[V2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
            (p - (a + ab * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// `rot90` for callers that build perpendicular frames.
pub fn perp(v: V2) -> V2 {
    rot90(v)
}
