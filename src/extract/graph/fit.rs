//! Fitting one crease: a segment, a circle or arc, an ellipse or elliptic arc, or a cubic
//! B-spline, and the choice between them.
//!
//! The choice is a Bayesian information criterion with a noise floor:
//! `cost = n · ln(max(rms, σ)²) + k · ln(n)`, where `n` is the number of points, `k` the
//! number of free parameters of the type (segment 6, arc 8, circle 6, elliptic arc 10,
//! ellipse 8, B-spline 3 per pole) and `σ` the measured thickness of the crease band. The
//! floor is what makes the criterion usable on consolidated points: every type that fits down
//! to the band's own thickness explains the points equally well, so the simplest one wins,
//! and a richer type wins only when it removes error above the noise.

use nalgebra::{DMatrix, Matrix3};

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{BSpline, CircleArc, EllipseArc, Segment, V3};

/// A fitted crease.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    /// The curve.
    pub curve: SharpCurve,
    /// Root-mean-square distance of the points to it.
    pub rms: f64,
    /// The selection cost (lower is better).
    pub cost: f64,
}

/// Free parameters of an open B-spline per pole (a point in 3D).
const BSPLINE_PARAMS_PER_POLE: usize = 3;
/// The B-spline degree: cubic, the lowest with continuous curvature.
const DEGREE: usize = 3;
/// Fewest points per B-spline pole: more poles than this would fit the noise.
const POINTS_PER_POLE: usize = 4;
/// Most poles of one crease's B-spline.
const MAX_POLES: usize = 40;

/// The criterion of the module docs.
pub(crate) fn cost(n: usize, rms: f64, sigma: f64, params: usize) -> f64 {
    let n = n.max(2) as f64;
    let e = rms.max(sigma).max(1e-12);
    n * (e * e).ln() + params as f64 * n.ln()
}

/// Distances of `pts` to `curve`: exact for segments and circles (closed form); for ellipses
/// and B-splines, to a polyline through [`PROBE_SAMPLES`] points along the curve (its error,
/// the sagitta of one step, is far below any band), because their exact projection is an
/// iterative search per point.
pub(crate) fn distances(curve: &SharpCurve, pts: &[V3]) -> Vec<f64> {
    match curve {
        SharpCurve::Segment(_) | SharpCurve::Circle(_) => pts.iter().map(|p| curve.closest(p).distance).collect(),
        _ => {
            let c = curve.curve();
            let step = c.length() / PROBE_SAMPLES as f64;
            let poly = c.sample(step.max(1e-12));
            let mut poly = poly;
            if c.is_closed()
                && let Some(&f) = poly.first()
            {
                poly.push(f);
            }
            let probe = Probe::new(&poly);
            pts.iter().map(|p| probe.distance(p)).collect()
        }
    }
}

/// Points along an ellipse or B-spline for [`distances`].
const PROBE_SAMPLES: usize = 400;

/// Segments of a probe polyline per bounding ball of [`Probe`].
const PROBE_BLOCK: usize = 16;

/// A polyline with a bounding ball around every [`PROBE_BLOCK`] of its segments, so that a
/// point's distance visits only the blocks that can hold its nearest segment (exact: a segment
/// lies in any ball that holds both its ends).
struct Probe<'a> {
    poly: &'a [V3],
    /// `(centre, radius, first segment, end segment)`.
    blocks: Vec<(V3, f64, usize, usize)>,
}

impl<'a> Probe<'a> {
    fn new(poly: &'a [V3]) -> Probe<'a> {
        let segments = poly.len().saturating_sub(1);
        let blocks = (0..segments)
            .step_by(PROBE_BLOCK)
            .map(|first| {
                let end = (first + PROBE_BLOCK).min(segments);
                let v = &poly[first..=end];
                let centre = v.iter().sum::<V3>() / v.len() as f64;
                let radius = v.iter().map(|q| (q - centre).norm()).fold(0.0, f64::max);
                (centre, radius, first, end)
            })
            .collect();
        Probe { poly, blocks }
    }

    fn segment_d2(&self, k: usize, p: &V3) -> f64 {
        let (a, b) = (self.poly[k], self.poly[k + 1]);
        let d = b - a;
        let l2 = d.norm_squared();
        let t = if l2 > 0.0 { ((p - a).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (a + d * t - p).norm_squared()
    }

    fn block_d2(&self, b: usize, p: &V3) -> f64 {
        let (_, _, first, end) = self.blocks[b];
        (first..end).map(|k| self.segment_d2(k, p)).fold(f64::INFINITY, f64::min)
    }

    /// Distance of `p` to the polyline.
    fn distance(&self, p: &V3) -> f64 {
        if self.blocks.is_empty() {
            return self.poly.first().map_or(f64::INFINITY, |q| (q - p).norm());
        }
        // The block nearest by its bound first, then every other block its bound cannot rule
        // out (the bounds are recomputed rather than stored: a point's distance is the hot path).
        let lower = |b: &(V3, f64, usize, usize)| ((p - b.0).norm() - b.1).max(0.0);
        let (first, _) = self
            .blocks
            .iter()
            .map(lower)
            .enumerate()
            .fold((0, f64::INFINITY), |m, (b, lb)| if lb < m.1 { (b, lb) } else { m });
        let mut best = self.block_d2(first, p);
        for (b, block) in self.blocks.iter().enumerate() {
            let lb = lower(block);
            if b != first && lb * lb < best {
                best = best.min(self.block_d2(b, p));
            }
        }
        best.sqrt()
    }
}

/// Root-mean-square distance of `pts` to `curve` (see [`distances`]).
pub(crate) fn rms_of(curve: &SharpCurve, pts: &[V3]) -> f64 {
    if pts.is_empty() {
        return 0.0;
    }
    (distances(curve, pts).iter().map(|d| d * d).sum::<f64>() / pts.len() as f64).sqrt()
}

/// A fit is adequate when 95 % of its points lie within this many noise floors of the curve: a
/// root-mean-square alone lets one curve run past a short feature (a fillet between two lines)
/// that only a few points see.
pub const ADEQUATE_FLOORS: f64 = 3.0;
/// What an inadequate fit costs on top of its criterion (it is kept only when nothing else is
/// adequate).
const INADEQUATE: f64 = 1e6;

/// The criterion of a curve on `pts` with the adequacy penalty, and its RMS.
fn judged(curve: &SharpCurve, pts: &[V3], sigma: f64) -> (f64, f64) {
    let mut d = distances(curve, pts);
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt();
    let k = ((d.len() as f64 * 0.95).ceil() as usize).clamp(1, d.len().max(1)) - 1;
    let p95 = if d.is_empty() { 0.0 } else { *d.select_nth_unstable_by(k, f64::total_cmp).1 };
    let c = cost(pts.len(), rms, sigma, param_count(curve));
    (if p95 <= ADEQUATE_FLOORS * sigma { c } else { c + INADEQUATE }, rms)
}

/// Free parameters of a curve, for [`cost`].
pub(crate) fn param_count(curve: &SharpCurve) -> usize {
    match curve {
        SharpCurve::Segment(_) => 6,
        SharpCurve::Circle(c) => {
            if c.sweep >= std::f64::consts::TAU {
                6
            } else {
                8
            }
        }
        SharpCurve::Ellipse(e) => {
            if e.sweep >= std::f64::consts::TAU {
                8
            } else {
                10
            }
        }
        SharpCurve::BSpline(b) => BSPLINE_PARAMS_PER_POLE * b.poles().len(),
    }
}

/// The best curve through `pts`, ordered along the crease with parameters `param` (ascending
/// in [0, 1]; for a closed crease, the fraction of a turn), under the criterion of the module
/// docs with noise floor `sigma`. `None` for fewer than 3 points or degenerate input.
pub(crate) fn fit_best(pts: &[V3], param: &[f64], closed: bool, sigma: f64) -> Option<Fit> {
    fit_with(pts, param, closed, sigma, true)
}

/// [`fit_best`], the B-spline considered only when `bspline` is set.
pub(crate) fn fit_with(pts: &[V3], param: &[f64], closed: bool, sigma: f64, bspline: bool) -> Option<Fit> {
    if pts.len() < 3 || pts.len() != param.len() {
        return None;
    }
    let consider = |best: &mut Option<Fit>, curve: SharpCurve| consider(best, curve, pts, sigma);
    let mut best: Option<Fit> = None;
    if !closed && let Some(s) = fit_segment(pts) {
        consider(&mut best, SharpCurve::Segment(s));
    }
    // Each richer type only where it could cost less than the best so far (a circle has at
    // least 6 parameters, an ellipse 8; see `could_beat`).
    if could_beat(&best, pts.len(), sigma, 6)
        && let Some(c) = fit_circle(pts, closed)
    {
        consider(&mut best, SharpCurve::Circle(c));
        if could_beat(&best, pts.len(), sigma, 8)
            && let Some(e) = fit_ellipse(pts, &c, closed)
        {
            consider(&mut best, SharpCurve::Ellipse(e));
        }
    }
    // A B-spline only where the analytic types leave error above the noise floor.
    let above_floor = best.as_ref().is_none_or(|b| b.rms > 1.5 * sigma || b.cost >= INADEQUATE / 2.0);
    if bspline
        && above_floor
        && let Some(b) = fit_bspline_select(pts, param, closed, sigma)
    {
        consider(&mut best, SharpCurve::BSpline(b));
    }
    best
}

/// `curve` judged on `pts`, kept in `best` when it costs strictly less (so ties keep the type
/// tried first).
fn consider(best: &mut Option<Fit>, curve: SharpCurve, pts: &[V3], sigma: f64) {
    let (c, rms) = judged(&curve, pts, sigma);
    if rms.is_finite() && best.as_ref().is_none_or(|b| c < b.cost) {
        *best = Some(Fit { curve, rms, cost: c });
    }
}

/// Whether a curve type with at least `params` parameters could cost strictly less on `n`
/// points than `best`: its cost is at least [`cost`] at the noise floor, so when `best` already
/// costs no more than that, fitting the type cannot change the choice (ties keep the simpler
/// type, which is tried first).
fn could_beat(best: &Option<Fit>, n: usize, sigma: f64, params: usize) -> bool {
    best.as_ref().is_none_or(|b| b.cost > cost(n, 0.0, sigma, params))
}

/// The cheaper analytic fit (segment or arc) of ordered points, for [`segment_chain`].
fn fit_simple(pts: &[V3], sigma: f64) -> Option<Fit> {
    let mut best: Option<Fit> = None;
    let consider = |best: &mut Option<Fit>, curve: SharpCurve| consider(best, curve, pts, sigma);
    if let Some(s) = fit_segment(pts) {
        consider(&mut best, SharpCurve::Segment(s));
    }
    if could_beat(&best, pts.len(), sigma, 6)
        && let Some(c) = fit_circle(pts, false)
    {
        consider(&mut best, SharpCurve::Circle(c));
    }
    best
}

/// Most candidate break points along one chain (the dynamic programme is quadratic in them).
const MAX_BREAKS: usize = 24;

/// An open chain cut into segments and arcs where the criterion prefers several curves to one
/// (a line running tangentially into an arc, as B-rep edges do), by dynamic programming over
/// break points every few points; compared with the best single curve of any type (an ellipse
/// or B-spline included), and the cheaper kept. Returns `(first, last + 1, fit)` per piece.
pub(crate) fn segment_chain(pts: &[V3], param: &[f64], sigma: f64, min_points: usize) -> Vec<(usize, usize, Fit)> {
    let n = pts.len();
    let whole = fit_best(pts, param, false, sigma);
    let stride = (min_points / 2).max(2).max(n.div_ceil(MAX_BREAKS));
    let mut breaks: Vec<usize> = (0..n).step_by(stride).collect();
    if breaks.last() != Some(&n) {
        if n - breaks[breaks.len() - 1] < stride / 2 + 1 && breaks.len() > 1 {
            breaks.pop();
        }
        breaks.push(n);
    }
    let b = breaks.len();
    let mut best: Vec<Option<(f64, usize, Option<Fit>)>> = vec![None; b];
    best[0] = Some((0.0, 0, None));
    for j in 1..b {
        // Longest pieces last, ending at the first that is inadequate both as a line and as
        // an arc: a longer one holds all its points and is taken to be inadequate too. Not
        // exact (a short piece's arc can be unstable where a longer one's is not; where no
        // adequate piece reaches a break point, the chain may fall back to its single best
        // curve): on all 200 extruded test models curve precision and recall fell by 0.1
        // each (docs/results.md, "Time").
        for i in (0..j).rev() {
            let (lo, hi) = (breaks[i], breaks[j]);
            if hi - lo < min_points.max(3) {
                continue;
            }
            let Some(f) = fit_simple(&pts[lo..hi], sigma) else { continue };
            let inadequate = f.cost >= INADEQUATE / 2.0;
            let Some((base, _, _)) = best[i] else {
                if inadequate {
                    break;
                }
                continue;
            };
            let total = base + f.cost;
            if best[j].as_ref().is_none_or(|x| total < x.0) {
                best[j] = Some((total, i, Some(f)));
            }
            if inadequate {
                break;
            }
        }
    }
    let mut pieces = Vec::new();
    if let Some((total, _, _)) = &best[b - 1] {
        let split_cost = *total;
        let mut j = b - 1;
        while j > 0 {
            let Some((_, i, Some(f))) = best[j].clone() else { break };
            pieces.push((breaks[i], breaks[j], f));
            j = i;
        }
        pieces.reverse();
        refine_cuts(&mut pieces, pts, sigma, min_points.max(3), stride);
        tangent_cuts(&mut pieces, pts, sigma, min_points.max(3));
        let split_cost: f64 = pieces.iter().map(|p| p.2.cost).sum::<f64>().min(split_cost);
        let keep_split = pieces.len() > 1 && whole.as_ref().is_none_or(|w| split_cost < w.cost);
        if keep_split {
            return pieces;
        }
    }
    whole.map(|w| vec![(0, n, w)]).unwrap_or_default()
}

/// Moves each cut between consecutive pieces to the point within `stride` of it where the two
/// pieces cost least (the programme's break points lie on a grid).
fn refine_cuts(pieces: &mut [(usize, usize, Fit)], pts: &[V3], sigma: f64, min_points: usize, stride: usize) {
    for k in 1..pieces.len() {
        let (lo, hi) = (pieces[k - 1].0, pieces[k].1);
        let cut = pieces[k].0;
        let mut best: Option<(f64, usize, Fit, Fit)> = None;
        let from = cut.saturating_sub(stride).max(lo + min_points);
        let to = (cut + stride).min(hi.saturating_sub(min_points));
        for c in from..=to {
            let (Some(a), Some(b)) = (fit_simple(&pts[lo..c], sigma), fit_simple(&pts[c..hi], sigma)) else { continue };
            let total = a.cost + b.cost;
            if best.as_ref().is_none_or(|x| total < x.0) {
                best = Some((total, c, a, b));
            }
        }
        if let Some((total, c, a, b)) = best
            && total < pieces[k - 1].2.cost + pieces[k].2.cost
        {
            pieces[k - 1] = (lo, c, a);
            pieces[k] = (c, hi, b);
        }
    }
}

/// Largest angle between two consecutive pieces' directions at their cut for the cut to be
/// treated as a tangent join (a line running into an arc, or two arcs). Wide, because the
/// criterion's cut lets a line take the first part of the arc it runs into and so tilts it.
pub const TANGENT_DEG: f64 = 35.0;
/// Largest angle between a line and an arc's plane, or between two arcs' planes, of a tangent
/// join.
const COPLANAR_DEG: f64 = 15.0;
/// Rounds of moving a tangent join's cut to where the two fits touch.
const TANGENT_ROUNDS: usize = 10;

/// Where two tangent-continuous curves touch: the foot of an arc's centre on a segment's
/// line, or the point at the first arc's radius on the line through both centres (the one
/// nearer `guess`). `None` for other types, or when the pair is not tangent within a quarter
/// of the smaller radius (a line that misses the circle, arcs in different planes).
pub(crate) fn tangent_point(a: &SharpCurve, b: &SharpCurve, guess: V3) -> Option<V3> {
    let coplanar = |n1: V3, n2: V3| n1.cross(&n2).norm() <= COPLANAR_DEG.to_radians().sin();
    match (a, b) {
        (SharpCurve::Segment(s), SharpCurve::Circle(c)) | (SharpCurve::Circle(c), SharpCurve::Segment(s)) => {
            let d = (s.b - s.a).try_normalize(1e-12)?;
            let normal = c.x_axis.cross(&c.y_axis);
            let foot = s.a + d * (c.center - s.a).dot(&d);
            let off = (foot - c.center).norm();
            (d.dot(&normal).abs() <= COPLANAR_DEG.to_radians().sin() && (off - c.radius).abs() <= 0.25 * c.radius)
                .then_some(foot)
        }
        (SharpCurve::Circle(c1), SharpCurve::Circle(c2)) => {
            let (n1, n2) = (c1.x_axis.cross(&c1.y_axis), c2.x_axis.cross(&c2.y_axis));
            let gap = (c2.center - c1.center).norm();
            let tangent = (gap - (c1.radius + c2.radius)).abs().min((gap - (c1.radius - c2.radius).abs()).abs());
            if !coplanar(n1, n2) || tangent > 0.25 * c1.radius.min(c2.radius) {
                return None;
            }
            let u = (c2.center - c1.center).try_normalize(1e-12)?;
            let (p, q) = (c1.center + u * c1.radius, c1.center - u * c1.radius);
            Some(if (p - guess).norm() <= (q - guess).norm() { p } else { q })
        }
        _ => None,
    }
}

/// The fit of `pts` with the same type as `like` (a segment or an arc).
fn refit_as(like: &SharpCurve, pts: &[V3], sigma: f64) -> Option<Fit> {
    let curve = match like {
        SharpCurve::Segment(_) => SharpCurve::Segment(fit_segment(pts)?),
        SharpCurve::Circle(_) => SharpCurve::Circle(fit_circle(pts, false)?),
        _ => return None,
    };
    let (cost, rms) = judged(&curve, pts, sigma);
    rms.is_finite().then_some(Fit { curve, rms, cost })
}

/// Moves each tangent join's cut to where the two fits touch, and refits both pieces, a few
/// times. Where a line runs tangentially into an arc, the points within `√(2·r·σ)` of the join
/// fit either curve within the noise floor, so no criterion can place the cut there; the
/// fits of the two pieces' other points place it exactly.
fn tangent_cuts(pieces: &mut [(usize, usize, Fit)], pts: &[V3], sigma: f64, min_points: usize) {
    let cos_tangent = TANGENT_DEG.to_radians().cos();
    for k in 1..pieces.len() {
        for _ in 0..TANGENT_ROUNDS {
            let (lo, cut, hi) = (pieces[k - 1].0, pieces[k].0, pieces[k].1);
            let (a, b) = (&pieces[k - 1].2.curve, &pieces[k].2.curve);
            let (ea, da) = crate::extract::graph::corners::end_of(a, 1);
            let (eb, db) = crate::extract::graph::corners::end_of(b, 0);
            if -da.dot(&db) < cos_tangent {
                break;
            }
            let Some(x) = tangent_point(a, b, (ea + eb) / 2.0) else { break };
            // The first point past the join along the crease.
            let c = (lo + min_points..=hi.saturating_sub(min_points)).find(|&i| (pts[i] - x).dot(&da) > 0.0);
            let Some(c) = c.filter(|&c| c != cut) else { break };
            let (Some(fa), Some(fb)) = (refit_as(a, &pts[lo..c], sigma), refit_as(b, &pts[c..hi], sigma)) else {
                break;
            };
            pieces[k - 1] = (lo, c, fa);
            pieces[k] = (c, hi, fb);
        }
    }
}

/// Mean and scatter matrix.
fn scatter(q: &[V3]) -> (V3, Matrix3<f64>) {
    let mean = q.iter().sum::<V3>() / q.len().max(1) as f64;
    let mut cov = Matrix3::zeros();
    for p in q {
        let d = p - mean;
        cov += d * d.transpose();
    }
    (mean, cov)
}

/// Principal axes: (mean, largest, middle, smallest) directions.
pub(crate) fn principal(q: &[V3]) -> (V3, V3, V3, V3) {
    let (mean, cov) = scatter(q);
    let e = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let col = |i: usize| -> V3 { e.eigenvectors.column(order[i]).normalize() };
    (mean, col(0), col(1), col(2))
}

/// PCA line, from the smallest to the largest projection.
pub(crate) fn fit_segment(pts: &[V3]) -> Option<Segment> {
    let first = *pts.first()?;
    let (mean, d, _, _) = principal(pts);
    let t: Vec<f64> = pts.iter().map(|p| (p - mean).dot(&d)).collect();
    let (lo, hi) = t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    // Oriented with the crease's order: the first point nearer `a`.
    let (a, b) = (mean + d * lo, mean + d * hi);
    let seg = if (first - a).norm() <= (first - b).norm() { Segment { a, b } } else { Segment { a: b, b: a } };
    (hi > lo).then_some(seg)
}

/// Unwrapped angles of `pts` (in their order) about `c` in the frame (x, y).
fn unwrapped_angles(pts: &[V3], c: &V3, x: &V3, y: &V3, shape: impl Fn(f64, f64) -> (f64, f64)) -> Vec<f64> {
    let mut out = Vec::with_capacity(pts.len());
    let mut prev = 0.0;
    for (k, p) in pts.iter().enumerate() {
        let w = p - c;
        let (u, v) = shape(w.dot(x), w.dot(y));
        let a = v.atan2(u);
        let a = if k == 0 {
            a
        } else {
            let mut d = a - prev;
            d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
            prev + d
        };
        out.push(a);
        prev = a;
    }
    out
}

/// Angular range `(start, sweep)` of unwrapped angles, or the full turn when closed.
fn angular_range(ang: &[f64], closed: bool) -> (f64, f64) {
    if closed {
        return (0.0, std::f64::consts::TAU);
    }
    let (lo, hi) = ang.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    (lo, (hi - lo).clamp(1e-9, std::f64::consts::TAU))
}

/// An in-plane frame whose angles increase along the points' order.
fn oriented_frame(pts: &[V3], c: &V3, n: &V3) -> (V3, V3) {
    let helper = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
    let x = (helper - n * helper.dot(n)).normalize();
    let mut y = n.cross(&x);
    let ang = unwrapped_angles(pts, c, &x, &y, |u, v| (u, v));
    if ang.last().copied().unwrap_or(0.0) < ang[0] {
        y = -y;
    }
    (x, y)
}

/// Largest circle radius or ellipse semi-axis, as a multiple of the points' extent. Over a
/// circle that large the points bow from their chord by under a two-thousandth of their extent:
/// a segment fits them as well with fewer parameters, and a near-infinite radius would make
/// the curve's length (and every sampling of it) unbounded.
const MAX_RADIUS_TO_EXTENT: f64 = 1e3;

/// Largest distance of a point from the points' centroid.
fn extent(pts: &[V3]) -> f64 {
    let mean = pts.iter().sum::<V3>() / pts.len().max(1) as f64;
    pts.iter().map(|p| (p - mean).norm()).fold(0.0, f64::max)
}

/// Geometric circle fit (plane by PCA, algebraic fit refined by Gauss–Newton); the arc spans
/// the points' angles.
fn fit_circle(pts: &[V3], closed: bool) -> Option<CircleArc> {
    let (c, n, r) = crate::extract::fit_circle_parts(pts, MAX_RADIUS_TO_EXTENT * extent(pts))?;
    let (x, y) = oriented_frame(pts, &c, &n);
    let ang = unwrapped_angles(pts, &c, &x, &y, |u, v| (u, v));
    let (start, sweep) = angular_range(&ang, closed);
    Some(CircleArc { center: c, radius: r, x_axis: x, y_axis: y, start, sweep })
}

/// Ellipse fit from the circle fit: alternately the points' eccentric anomalies (through the
/// inverse of the current affine map) and the centre and conjugate semi-axes by linear least
/// squares in the plane; then the axes are the singular vectors of the semi-axis matrix.
fn fit_ellipse(pts: &[V3], circle: &CircleArc, closed: bool) -> Option<EllipseArc> {
    let (c0, x, y) = (circle.center, circle.x_axis, circle.y_axis);
    let uv: Vec<(f64, f64)> = pts.iter().map(|p| ((p - c0).dot(&x), (p - c0).dot(&y))).collect();
    // p ≈ c + A cos θ + B sin θ in the plane: m = [A B], c.
    let mut m = nalgebra::Matrix2::new(circle.radius, 0.0, 0.0, circle.radius);
    let mut c = nalgebra::Vector2::zeros();
    for _ in 0..30 {
        let inv = m.try_inverse()?;
        let mut ata = DMatrix::<f64>::zeros(3, 3);
        let mut atb = DMatrix::<f64>::zeros(3, 2);
        for &(u, v) in &uv {
            let q = inv * (nalgebra::Vector2::new(u, v) - c);
            let th = q.y.atan2(q.x);
            let row = [1.0, th.cos(), th.sin()];
            for i in 0..3 {
                for j in 0..3 {
                    ata[(i, j)] += row[i] * row[j];
                }
                atb[(i, 0)] += row[i] * u;
                atb[(i, 1)] += row[i] * v;
            }
        }
        let sol = ata.lu().solve(&atb)?;
        let next_c = nalgebra::Vector2::new(sol[(0, 0)], sol[(0, 1)]);
        let next_m = nalgebra::Matrix2::new(sol[(1, 0)], sol[(2, 0)], sol[(1, 1)], sol[(2, 1)]);
        let moved = (next_c - c).norm() + (next_m - m).norm();
        c = next_c;
        m = next_m;
        if moved < 1e-10 * circle.radius.max(1e-12) {
            break;
        }
    }
    let svd = m.svd(true, true);
    let (u, s) = (svd.u?, svd.singular_values);
    if !(s[0].is_finite() && s[1] > 0.0) {
        return None;
    }
    let (major, minor) = if s[0] >= s[1] { (0, 1) } else { (1, 0) };
    let ax = |k: usize| x * u[(0, k)] + y * u[(1, k)];
    let center = c0 + x * c.x + y * c.y;
    let n = x.cross(&y);
    let xa = ax(major).normalize();
    let mut ya = n.cross(&xa);
    let (a, b) = (s[major], s[minor]);
    if a > MAX_RADIUS_TO_EXTENT * extent(pts) {
        return None;
    }
    let shape = |p: f64, q: f64| (p / a, q / b);
    let ang = unwrapped_angles(pts, &center, &xa, &ya, shape);
    let flip = ang.last().copied().unwrap_or(0.0) < ang[0];
    if flip {
        ya = -ya;
    }
    let ang = unwrapped_angles(pts, &center, &xa, &ya, shape);
    let (start, sweep) = angular_range(&ang, closed);
    Some(EllipseArc { center, a, b, x_axis: xa, y_axis: ya, start, sweep })
}

/// Cubic B-spline basis at `u` on `knots`: the span `s` and the values of the basis functions
/// `s − 3 ..= s` (Cox–de Boor, the triangular scheme of The NURBS Book, A2.2).
fn basis(knots: &[f64], u: f64, first: usize, last: usize) -> (usize, [f64; DEGREE + 1]) {
    let s = (first + knots[first..=last].partition_point(|&k| k <= u)).saturating_sub(1).clamp(first, last);
    let mut n = [0.0; DEGREE + 1];
    let (mut left, mut right) = ([0.0; DEGREE + 1], [0.0; DEGREE + 1]);
    n[0] = 1.0;
    for j in 1..=DEGREE {
        left[j] = u - knots[s + 1 - j];
        right[j] = knots[s + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let den = right[r + 1] + left[j - r];
            let temp = if den != 0.0 { n[r] / den } else { 0.0 };
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    (s, n)
}

/// Knot layout of a cubic B-spline with `m` poles on [0, 1]: clamped (open) with uniform
/// interior knots, or uniform periodic (the extended vector the evaluator uses, and the
/// `m + 1` knots it is built from).
struct Knots {
    /// The vector the basis is evaluated on.
    ext: Vec<f64>,
    /// The vector `BSpline::new` takes.
    source: Vec<f64>,
    /// Valid spans `first ..= last` of `ext`.
    first: usize,
    last: usize,
    periodic: bool,
    m: usize,
}

impl Knots {
    fn new(m: usize, periodic: bool) -> Knots {
        if periodic {
            let ext: Vec<f64> = (0..m + 2 * DEGREE + 1).map(|i| (i as f64 - DEGREE as f64) / m as f64).collect();
            let source = (0..=m).map(|i| i as f64 / m as f64).collect();
            Knots { ext, source, first: DEGREE, last: DEGREE + m - 1, periodic, m }
        } else {
            let inner = m - DEGREE;
            let mut ext = vec![0.0; DEGREE + 1];
            ext.extend((1..inner).map(|i| i as f64 / inner as f64));
            ext.extend([1.0; DEGREE + 1]);
            Knots { source: ext.clone(), ext, first: DEGREE, last: m - 1, periodic, m }
        }
    }

    /// Pole indices and basis values at `u`.
    fn row(&self, u: f64) -> [(usize, f64); DEGREE + 1] {
        let u = if self.periodic { u.rem_euclid(1.0) } else { u.clamp(0.0, 1.0) };
        let (s, n) = basis(&self.ext, u, self.first, self.last);
        std::array::from_fn(|r| ((s - DEGREE + r) % self.m, n[r]))
    }
}

/// Least-squares poles for points at parameters (a small second-difference penalty keeps
/// spans without points well posed).
fn solve_poles(pts: &[V3], param: &[f64], k: &Knots) -> Option<Vec<V3>> {
    let m = k.m;
    let mut ata = DMatrix::<f64>::zeros(m, m);
    let mut atb = DMatrix::<f64>::zeros(m, 3);
    for (p, &u) in pts.iter().zip(param) {
        let row = k.row(u);
        for &(i, a) in &row {
            for &(j, b) in &row {
                ata[(i, j)] += a * b;
            }
            for c in 0..3 {
                atb[(i, c)] += a * p[c];
            }
        }
    }
    let lambda = 1e-6 * pts.len() as f64;
    let count = if k.periodic { m } else { m - 2 };
    for i in 0..count {
        let idx = [i, (i + 1) % m, (i + 2) % m];
        let w = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in 0..3 {
                ata[(idx[a], idx[b])] += lambda * w[a] * w[b];
            }
        }
    }
    let sol = ata.cholesky()?.solve(&atb);
    Some((0..m).map(|i| V3::new(sol[(i, 0)], sol[(i, 1)], sol[(i, 2)])).collect())
}

fn eval_poles(poles: &[V3], k: &Knots, u: f64) -> V3 {
    k.row(u).iter().map(|&(i, b)| poles[i] * b).sum()
}

/// Moves each parameter to the locally closest point (a few Newton steps on the squared
/// distance with central differences).
fn correct_params(pts: &[V3], param: &mut [f64], poles: &[V3], k: &Knots) {
    let h = 1e-4;
    for (p, u) in pts.iter().zip(param.iter_mut()) {
        for _ in 0..3 {
            let f = |t: f64| (eval_poles(poles, k, t) - p).norm_squared();
            let (a, b, c) = (f(*u - h), f(*u), f(*u + h));
            let d2 = (a - 2.0 * b + c) / (h * h);
            if d2 <= 0.0 {
                break;
            }
            let step = ((c - a) / (2.0 * h) / d2).clamp(-0.05, 0.05);
            *u = if k.periodic { (*u - step).rem_euclid(1.0) } else { (*u - step).clamp(0.0, 1.0) };
        }
    }
}

/// A cubic B-spline with `m` poles, its residual RMS (distance at each point's parameter).
fn fit_bspline(pts: &[V3], param: &[f64], m: usize, closed: bool) -> Option<(Vec<V3>, Knots, f64)> {
    let k = Knots::new(m, closed);
    let mut u = param.to_vec();
    let mut poles = solve_poles(pts, &u, &k)?;
    for _ in 0..2 {
        correct_params(pts, &mut u, &poles, &k);
        poles = solve_poles(pts, &u, &k)?;
    }
    let res = pts.iter().zip(&u).map(|(p, &t)| (eval_poles(&poles, &k, t) - p).norm_squared()).sum::<f64>();
    Some((poles, k, (res / pts.len() as f64).sqrt()))
}

/// The cubic B-spline whose pole count minimises the criterion (poles from 4, at most one per
/// [`POINTS_PER_POLE`] points; the search stops three counts past the best).
fn fit_bspline_select(pts: &[V3], param: &[f64], closed: bool, sigma: f64) -> Option<BSpline> {
    let most = (pts.len() / POINTS_PER_POLE).min(MAX_POLES);
    let least = DEGREE + 1;
    let mut best: Option<(f64, Vec<V3>, Knots)> = None;
    let mut since_best = 0;
    for m in least..=most {
        let Some((poles, k, rms)) = fit_bspline(pts, param, m, closed) else { continue };
        let c = cost(pts.len(), rms, sigma, BSPLINE_PARAMS_PER_POLE * m);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, poles, k));
            since_best = 0;
        } else {
            since_best += 1;
            if since_best >= 3 {
                break;
            }
        }
    }
    let (_, poles, k) = best?;
    BSpline::new(DEGREE, &k.source, &poles, None, closed).ok()
}

/// The clamped cubic B-spline with end poles moved to `start` / `end` (a clamped curve passes
/// through its end poles, so the ends land there exactly).
pub(crate) fn bspline_with_ends(b: &BSpline, start: Option<V3>, end: Option<V3>) -> Option<BSpline> {
    let mut poles = b.poles().to_vec();
    let last = poles.len() - 1;
    if let Some(s) = start {
        poles[0] = s;
    }
    if let Some(e) = end {
        poles[last] = e;
    }
    BSpline::new(b.degree(), b.source_knots(), &poles, None, b.is_periodic()).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::curves::Curve;

    #[test]
    fn no_segment_through_no_point_or_one() {
        assert!(fit_segment(&[]).is_none());
        assert!(fit_segment(&[V3::new(0.1, 0.2, 0.3)]).is_none());
        let s = fit_segment(&[V3::zeros(), V3::new(1.0, 0.0, 0.0)]).unwrap();
        assert_eq!((s.a, s.b), (V3::zeros(), V3::new(1.0, 0.0, 0.0)));
    }

    fn noisy(points: Vec<V3>, amp: f64, seed: u64) -> Vec<V3> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        points
            .into_iter()
            .map(|p| p + V3::new(rng.random_range(-amp..amp), rng.random_range(-amp..amp), rng.random_range(-amp..amp)))
            .collect()
    }

    fn params(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
    }

    #[test]
    fn a_line_running_into_an_arc_is_cut_where_they_touch() {
        // The line y = 0 from x = -0.6 to 0, then a quarter circle of radius 0.25 about
        // (0, 0.25, 0) from (0, 0, 0) to (0.25, 0.25, 0): the join is the origin by construction.
        // Points every 0.01 along both; a noise floor of 0.004, at which a line may take the
        // arc's first 0.045 (√(2 · 0.25 · 0.004)) within the floor.
        let r = 0.25;
        let mut pts: Vec<V3> = (0..60).map(|i| V3::new(-0.6 + 0.01 * i as f64, 0.0, 0.0)).collect();
        let m = (0.5 * std::f64::consts::PI * r / 0.01).round() as usize;
        pts.extend((0..=m).map(|i| {
            let a = 0.5 * std::f64::consts::PI * i as f64 / m as f64;
            V3::new(r * a.sin(), r - r * a.cos(), 0.0)
        }));
        let pts = noisy(pts, 0.001, 7);
        let n = pts.len();
        let pieces = segment_chain(&pts, &params(n), 0.004, 4);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        let (SharpCurve::Segment(s), SharpCurve::Circle(c)) = (&pieces[0].2.curve, &pieces[1].2.curve) else {
            panic!("expected a segment then an arc: {pieces:?}")
        };
        // The cut within 1.5 point spacings of the origin, on both pieces' ends.
        assert!(s.b.norm() < 0.015, "segment ends at {:?}", s.b);
        assert!(c.point(0.0).norm() < 0.015, "arc starts at {:?}", c.point(0.0));
        assert!((c.radius - r).abs() < 0.005, "radius {}", c.radius);
    }

    #[test]
    fn the_blocked_polyline_distance_is_the_brute_force_one() {
        // A wiggly closed-ish polyline and points around it: the bounded search must give
        // exactly the minimum over every segment.
        let poly: Vec<V3> = (0..=301)
            .map(|i| {
                let t = i as f64 * 0.021;
                V3::new(t.cos() * (1.0 + 0.2 * (5.0 * t).sin()), t.sin(), 0.1 * (3.0 * t).cos())
            })
            .collect();
        let brute = |poly: &[V3], q: &V3| {
            if poly.len() == 1 {
                return (poly[0] - q).norm();
            }
            poly.windows(2)
                .map(|w| {
                    let d = w[1] - w[0];
                    let l2 = d.norm_squared();
                    let t = if l2 > 0.0 { ((q - w[0]).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
                    (w[0] + d * t - q).norm()
                })
                .fold(f64::INFINITY, f64::min)
        };
        // Whole blocks and a partial last one, one full block and a last block of one segment,
        // a single segment, and a repeated vertex (a closed curve's sample ending where it
        // starts, then closed again).
        let mut repeated = poly[..40].to_vec();
        repeated.push(poly[39]);
        repeated.push(poly[0]);
        for (name, line) in [
            ("302", &poly[..]),
            ("18", &poly[..18]),
            ("17", &poly[..17]),
            ("2", &poly[..2]),
            ("repeated", &repeated[..]),
        ] {
            let probe = Probe::new(line);
            for q in noisy(poly.iter().step_by(7).copied().collect(), 0.3, 5) {
                assert_eq!(probe.distance(&q), brute(line, &q), "{name} vertices, at {q:?}");
            }
        }
        let far = V3::new(3.0, 4.0, 0.0);
        assert_eq!(Probe::new(&poly[..1]).distance(&far), (poly[0] - far).norm());
        assert_eq!(Probe::new(&[]).distance(&far), f64::INFINITY);
    }

    #[test]
    fn straight_points_give_a_segment() {
        let pts = noisy((0..60).map(|i| V3::new(i as f64 / 30.0, 0.5, 0.0)).collect(), 0.003, 1);
        let f = fit_best(&pts, &params(60), false, 0.003).unwrap();
        let SharpCurve::Segment(s) = f.curve else { panic!("expected a segment, got {:?}", f.curve) };
        assert!((s.a - V3::new(0.0, 0.5, 0.0)).norm() < 0.02, "{:?}", s.a);
        assert!((s.b - V3::new(59.0 / 30.0, 0.5, 0.0)).norm() < 0.02, "{:?}", s.b);
    }

    #[test]
    fn nearly_collinear_points_give_no_endless_circle() {
        // Points on a unit segment that bow from it by 1e-9 (a circle of radius about 5e8
        // through them): no circle or ellipse is fitted (a segment fits as well), and the
        // best curve is the segment, of the points' length.
        let pts: Vec<V3> = (0..40)
            .map(|i| {
                let x = i as f64 / 39.0;
                V3::new(x, 1e-9 * x * (1.0 - x), 0.0)
            })
            .collect();
        assert!(fit_circle(&pts, false).is_none());
        let par: Vec<f64> = (0..40).map(|i| i as f64 / 39.0).collect();
        let best = fit_best(&pts, &par, false, 1e-4).unwrap();
        assert!(matches!(best.curve, SharpCurve::Segment(_)), "{:?}", best.curve);
        assert!((best.curve.curve().length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn an_arc_gives_an_arc_with_its_radius_and_sweep() {
        // A quarter circle of radius 0.4 about (0.1, 0.2, 0.3) in the plane z = 0.3.
        let n = 80;
        let pts: Vec<V3> = (0..n)
            .map(|i| {
                let a = 0.5 * std::f64::consts::PI * i as f64 / (n - 1) as f64;
                V3::new(0.1 + 0.4 * a.cos(), 0.2 + 0.4 * a.sin(), 0.3)
            })
            .collect();
        let f = fit_best(&noisy(pts, 0.002, 2), &params(n), false, 0.002).unwrap();
        let SharpCurve::Circle(c) = f.curve else { panic!("expected an arc, got {:?}", f.curve) };
        assert!((c.radius - 0.4).abs() < 0.005, "{}", c.radius);
        assert!((c.center - V3::new(0.1, 0.2, 0.3)).norm() < 0.01);
        assert!((c.sweep - std::f64::consts::FRAC_PI_2).abs() < 0.05, "{}", c.sweep);
    }

    /// The analytic choice of [`fit_with`] made the long way: every type fitted and judged.
    fn every_analytic_type(pts: &[V3], closed: bool, sigma: f64) -> Option<(f64, &'static str)> {
        let mut cands: Vec<SharpCurve> = Vec::new();
        if !closed {
            cands.extend(fit_segment(pts).map(SharpCurve::Segment));
        }
        if let Some(c) = fit_circle(pts, closed) {
            cands.push(SharpCurve::Circle(c));
            cands.extend(fit_ellipse(pts, &c, closed).map(SharpCurve::Ellipse));
        }
        let mut best: Option<(f64, &'static str)> = None;
        for c in cands {
            let (cost, rms) = judged(&c, pts, sigma);
            if rms.is_finite() && best.is_none_or(|b| cost < b.0) {
                best = Some((cost, type_name(&c)));
            }
        }
        best
    }

    fn type_name(c: &SharpCurve) -> &'static str {
        match c {
            SharpCurve::Segment(_) => "segment",
            SharpCurve::Circle(_) => "circle",
            SharpCurve::Ellipse(_) => "ellipse",
            SharpCurve::BSpline(_) => "bspline",
        }
    }

    #[test]
    fn skipping_types_that_cannot_win_keeps_the_choice() {
        // Lines, arcs, ellipse arcs and an L, at noise below, at and above the floor: the pruned
        // choice is the one of fitting every type, cost for cost.
        let shapes: Vec<(Vec<V3>, bool)> = vec![
            ((0..40).map(|i| V3::new(i as f64 * 0.01, 0.0, 0.0)).collect(), false),
            (
                (0..60)
                    .map(|i| V3::from_fn(|k, _| [0.3 * (i as f64 * 0.03).cos(), 0.3 * (i as f64 * 0.03).sin(), 0.0][k]))
                    .collect(),
                false,
            ),
            (
                (0..80).map(|i| V3::new(0.5 * (i as f64 * 0.05).cos(), 0.0, 0.2 * (i as f64 * 0.05).sin())).collect(),
                false,
            ),
            (
                (0..100)
                    .map(|i| V3::new(0.5 * (i as f64 * 0.0628).cos(), 0.0, 0.2 * (i as f64 * 0.0628).sin()))
                    .collect(),
                true,
            ),
            (
                (0..50)
                    .map(|i| {
                        if i < 25 {
                            V3::new(i as f64 * 0.01, 0.0, 0.0)
                        } else {
                            V3::new(0.25, (i - 25) as f64 * 0.01, 0.0)
                        }
                    })
                    .collect(),
                false,
            ),
        ];
        let mut checked = 0;
        let mut skipped = [false; 2];
        for (k, (clean, closed)) in shapes.into_iter().enumerate() {
            for (j, amp) in [0.0005, 0.002, 0.006].into_iter().enumerate() {
                let pts = noisy(clean.clone(), amp, (10 * k + j) as u64);
                let sigma = 0.002;
                let fit = fit_with(&pts, &params(pts.len()), closed, sigma, false);
                let fast = fit.as_ref().map(|f| (f.cost, type_name(&f.curve)));
                let slow = every_analytic_type(&pts, closed, sigma);
                assert_eq!(fast, slow, "shape {k}, noise {amp}");
                // Whether the bound skipped the arc after a winning segment, or the ellipse
                // after a winning arc, in this case.
                match fast.map(|f| f.1) {
                    Some("segment") => skipped[0] |= !could_beat(&fit, pts.len(), sigma, 6),
                    Some("circle") => skipped[1] |= !could_beat(&fit, pts.len(), sigma, 8),
                    _ => {}
                }
                let simple = fit_simple(&pts, sigma).map(|f| f.cost);
                let slow_simple =
                    [fit_segment(&pts).map(SharpCurve::Segment), fit_circle(&pts, false).map(SharpCurve::Circle)]
                        .into_iter()
                        .flatten()
                        .map(|c| judged(&c, &pts, sigma))
                        .filter(|(_, rms)| rms.is_finite())
                        .map(|(c, _)| c)
                        .reduce(f64::min);
                if !closed {
                    assert_eq!(simple, slow_simple, "shape {k}, noise {amp} (segment or arc)");
                }
                checked += 1;
            }
        }
        assert_eq!(checked, 15);
        assert!(skipped[0] && skipped[1], "the cases skip neither the arc nor the ellipse: {skipped:?}");
    }

    #[test]
    fn a_closed_ellipse_gives_an_ellipse_with_its_axes() {
        let n = 200;
        let pts: Vec<V3> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                V3::new(0.6 * a.cos(), 0.0, 0.25 * a.sin())
            })
            .collect();
        let par: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let f = fit_best(&noisy(pts, 0.002, 3), &par, true, 0.002).unwrap();
        let SharpCurve::Ellipse(e) = f.curve else { panic!("expected an ellipse, got {:?}", f.curve) };
        assert!((e.a - 0.6).abs() < 0.005 && (e.b - 0.25).abs() < 0.005, "{} {}", e.a, e.b);
        assert!(e.x_axis.x.abs() > 0.999, "{:?}", e.x_axis);
    }

    #[test]
    fn a_free_form_crease_gives_a_bspline_near_the_curve() {
        // y = 0.3 sin(3x) on x ∈ [-1, 1]: no line, circle or ellipse fits it.
        let n = 150;
        let f_true = |x: f64| 0.3 * (3.0 * x).sin();
        let pts: Vec<V3> = (0..n)
            .map(|i| {
                let x = -1.0 + 2.0 * i as f64 / (n - 1) as f64;
                V3::new(x, f_true(x), 0.1)
            })
            .collect();
        let f = fit_best(&noisy(pts, 0.002, 4), &params(n), false, 0.002).unwrap();
        let SharpCurve::BSpline(b) = &f.curve else { panic!("expected a B-spline, got {:?}", f.curve) };
        assert!(f.rms < 0.004, "rms {}", f.rms);
        // Checked against the true curve, not against the fit's own points.
        for i in 0..=20 {
            let p = b.point(i as f64 / 20.0);
            assert!((p.y - f_true(p.x)).abs() < 0.01 && (p.z - 0.1).abs() < 0.01, "{p:?}");
        }
    }

    #[test]
    fn periodic_basis_matches_the_bspline_evaluator() {
        let m = 7;
        let k = Knots::new(m, true);
        let poles: Vec<V3> =
            (0..m).map(|i| V3::new((i as f64).cos(), (i as f64 * 1.3).sin(), i as f64 * 0.1)).collect();
        let b = BSpline::new(3, &k.source, &poles, None, true).unwrap();
        for i in 0..50 {
            let u = i as f64 / 50.0;
            assert!((eval_poles(&poles, &k, u) - b.eval(u)).norm() < 1e-12, "u {u}");
        }
        let k = Knots::new(m, false);
        let b = BSpline::new(3, &k.source, &poles, None, false).unwrap();
        for i in 0..=50 {
            let u = i as f64 / 50.0;
            assert!((eval_poles(&poles, &k, u) - b.eval(u)).norm() < 1e-12, "u {u}");
        }
    }
}
