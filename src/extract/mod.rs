//! Extraction: 3D line segments and circles/arcs fitted to the (consolidated) sharp points by
//! sequential RANSAC, so creases become parametric curves.
//!
//! For each primitive: hypotheses from minimal samples (2 points for a line, 3 for a circle)
//! drawn locally (the first point uniformly among the unexplained points, the others among its
//! neighbours within `sample_radius`, so small features are found among large ones); an
//! adaptive iteration count for `confidence`; least-squares refinement on the inliers (PCA line;
//! plane by PCA, then an algebraic circle fit refined by Gauss–Newton); then the inliers are
//! split into connected runs along the primitive wherever consecutive points are more than `gap`
//! apart, so two collinear edges become two segments. Runs with fewer than `min_inliers` points
//! are not primitives.
//!
//! Defaults follow the data (module docs of [`ExtractParams`]): no per-shape tuning.

pub mod graph;

use nalgebra::{Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::neighbors::NeighborIndex;

type V = Vector3<f64>;

/// Largest default inlier threshold, relative to the cloud's scale (the paper's d_max is 0.03:
/// a band of detected points is at most about that thick).
pub const MAX_THRESHOLD: f64 = 0.05;
/// Largest default gap, relative to the cloud's scale.
pub const MAX_GAP: f64 = 0.2;

/// Settings; `None` lengths are derived from the points (see each field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtractParams {
    /// Probability of drawing at least one all-inlier sample for the best model.
    pub confidence: f64,
    /// Inlier distance. Default: `max(2 · spacing, 3 · band)`, at most [`MAX_THRESHOLD`] ×
    /// scale, where `spacing` is the median nearest-neighbour distance and `band` the median
    /// spread of a point's 8 neighbours across their main direction (the thickness of the crease
    /// band the points form).
    pub threshold: Option<f32>,
    /// Largest gap inside one primitive. Default: `max(5 · spacing, 3 · threshold)`, at most
    /// [`MAX_GAP`] × scale.
    pub gap: Option<f32>,
    /// Radius of the local sampling neighbourhood. Default: `max(10 · spacing, 4 · threshold)`.
    pub sample_radius: Option<f32>,
    /// Fewest points of a primitive.
    pub min_inliers: usize,
    /// Cap on hypotheses per primitive and type.
    pub max_iterations: usize,
    /// Look for lines.
    pub lines: bool,
    /// Look for circles and arcs.
    pub circles: bool,
    /// Seed of the sampling.
    pub seed: u64,
}

impl Default for ExtractParams {
    fn default() -> Self {
        ExtractParams {
            confidence: 0.99,
            threshold: None,
            gap: None,
            sample_radius: None,
            min_inliers: 8,
            max_iterations: 300,
            lines: true,
            circles: true,
            seed: 0,
        }
    }
}

/// A fitted primitive.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Primitive {
    /// A segment between two end points.
    Segment {
        /// First end.
        start: [f64; 3],
        /// Second end.
        end: [f64; 3],
    },
    /// A circle or arc: angles are measured from `x_axis` towards `normal × x_axis`.
    Circle {
        /// Centre.
        center: [f64; 3],
        /// Unit normal of its plane.
        normal: [f64; 3],
        /// Unit in-plane direction of angle 0.
        x_axis: [f64; 3],
        /// Radius.
        radius: f64,
        /// First angle (radians).
        start_angle: f64,
        /// Last angle (radians, ≥ start_angle).
        end_angle: f64,
        /// Whether it goes all the way round.
        closed: bool,
    },
}

impl Primitive {
    /// The same primitive moved by `by` (from a cloud's local frame to its file coordinates).
    pub fn translated(&self, by: [f64; 3]) -> Primitive {
        let add = |p: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|a| p[a] + by[a]) };
        match self {
            Primitive::Segment { start, end } => Primitive::Segment { start: add(start), end: add(end) },
            Primitive::Circle { center, .. } => {
                let mut c = self.clone();
                if let Primitive::Circle { center: moved, .. } = &mut c {
                    *moved = add(center);
                }
                c
            }
        }
    }
}

/// One extracted primitive with its support.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Extracted {
    /// The primitive.
    #[serde(flatten)]
    pub primitive: Primitive,
    /// Indices of its inliers in the input.
    pub inliers: Vec<usize>,
    /// Root-mean-square distance of the inliers to it.
    pub rms: f64,
}

/// The result of [`extract`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Extraction {
    /// The primitives.
    pub primitives: Vec<Extracted>,
    /// For each input point, the primitive it belongs to.
    pub assignment: Vec<Option<usize>>,
    /// The inlier threshold used.
    pub threshold: f64,
    /// The gap used.
    pub gap: f64,
}

fn v(p: &[f32; 3]) -> V {
    V::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// An infinite line or a full circle, for hypotheses and refinement.
#[derive(Debug, Clone, Copy)]
enum Model {
    Line { p: V, d: V },
    Circle { c: V, n: V, r: f64 },
}

impl Model {
    fn distance(&self, q: &V) -> f64 {
        match *self {
            Model::Line { p, d } => {
                let w = q - p;
                (w - d * w.dot(&d)).norm()
            }
            Model::Circle { c, n, r } => {
                let w = q - c;
                let h = w.dot(&n);
                let radial = (w - n * h).norm() - r;
                (radial * radial + h * h).sqrt()
            }
        }
    }

    fn through2(a: &V, b: &V) -> Option<Model> {
        let d = b - a;
        let l = d.norm();
        (l > 1e-12).then(|| Model::Line { p: *a, d: d / l })
    }

    /// The circle through three points (None when they are nearly collinear).
    fn through3(a: &V, b: &V, c: &V, max_r: f64) -> Option<Model> {
        let (u, w) = (b - a, c - a);
        let n = u.cross(&w);
        let n2 = n.norm_squared();
        if n2 < 1e-18 * u.norm_squared() * w.norm_squared() {
            return None;
        }
        let center = a + (w * u.norm_squared() - u * w.norm_squared()).cross(&n) / (2.0 * n2);
        let r = (a - center).norm();
        (r < max_r).then(|| Model::Circle { c: center, n: n / n2.sqrt(), r })
    }
}

/// Median of a non-empty list.
pub(crate) fn median(mut x: Vec<f64>) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let m = x.len() / 2;
    *x.select_nth_unstable_by(m, f64::total_cmp).1
}

/// Median nearest-neighbour spacing and median cross-direction spread of 8-neighbourhoods.
pub(crate) fn spacing_and_band(pts: &[[f32; 3]], index: &NeighborIndex) -> (f64, f64) {
    let rows = index
        .map_knn(pts, 9, |_, nb| {
            let nn = nb.get(1).map_or(0.0, |x| (x.1 as f64).sqrt());
            let q: Vec<V> = nb.iter().map(|x| v(&pts[x.0 as usize])).collect();
            let (_, cov) = scatter(&q);
            let ev = (cov / q.len() as f64).symmetric_eigenvalues();
            let mut e = [ev[0].max(0.0), ev[1].max(0.0), ev[2].max(0.0)];
            e.sort_by(f64::total_cmp);
            (nn, (e[0] + e[1]).sqrt())
        })
        .unwrap_or_default();
    (median(rows.iter().map(|r| r.0).collect()), median(rows.iter().map(|r| r.1).collect()))
}

/// Mean and (unnormalised) scatter matrix of `q`.
fn scatter(q: &[V]) -> (V, Matrix3<f64>) {
    let mean = q.iter().sum::<V>() / q.len().max(1) as f64;
    let mut cov = Matrix3::zeros();
    for p in q {
        let d = p - mean;
        cov += d * d.transpose();
    }
    (mean, cov)
}

fn fit_line(q: &[V]) -> Option<Model> {
    let (mean, cov) = scatter(q);
    let e = cov.symmetric_eigen();
    let i = e.eigenvalues.imax();
    Some(Model::Line { p: mean, d: e.eigenvectors.column(i).normalize() })
}

fn fit_circle(q: &[V], max_r: f64) -> Option<Model> {
    fit_circle_parts(q, max_r).map(|(c, n, r)| Model::Circle { c, n, r })
}

/// Geometric circle fit: the plane by PCA, an algebraic (Kåsa) fit in it refined by
/// Gauss–Newton on the point-to-circle distance. Returns centre, unit normal and radius
/// (`None` for fewer than 3 points or a radius outside (0, `max_r`)).
pub(crate) fn fit_circle_parts(q: &[V], max_r: f64) -> Option<(V, V, f64)> {
    if q.len() < 3 {
        return None;
    }
    let (mean, cov) = scatter(q);
    let e = cov.symmetric_eigen();
    let n: V = e.eigenvectors.column(e.eigenvalues.imin()).normalize();
    let x: V = e.eigenvectors.column(e.eigenvalues.imax()).normalize();
    let y = n.cross(&x);
    // Algebraic (Kåsa) fit in the plane: x² + y² + D x + E y + F = 0.
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    let uv: Vec<(f64, f64)> = q.iter().map(|p| ((p - mean).dot(&x), (p - mean).dot(&y))).collect();
    for &(u, w) in &uv {
        let row = nalgebra::Vector3::new(u, w, 1.0);
        ata += row * row.transpose();
        atb += row * (-(u * u + w * w));
    }
    let sol = ata.lu().solve(&atb)?;
    let (mut cu, mut cw) = (-sol[0] / 2.0, -sol[1] / 2.0);
    let mut r = (cu * cu + cw * cw - sol[2]).max(0.0).sqrt();
    // Gauss–Newton on the geometric distance.
    for _ in 0..10 {
        let mut jtj = nalgebra::Matrix3::<f64>::zeros();
        let mut jtr = nalgebra::Vector3::<f64>::zeros();
        for &(u, w) in &uv {
            let (du, dw) = (u - cu, w - cw);
            let d = (du * du + dw * dw).sqrt().max(1e-12);
            let res = d - r;
            let j = nalgebra::Vector3::new(-du / d, -dw / d, -1.0);
            jtj += j * j.transpose();
            jtr += j * res;
        }
        let Some(step) = jtj.lu().solve(&(-jtr)) else { break };
        cu += step[0];
        cw += step[1];
        r += step[2];
        if step.norm() < 1e-12 {
            break;
        }
    }
    let c = mean + x * cu + y * cw;
    (r > 0.0 && r < max_r).then_some((c, n, r))
}

/// Primitives of the sharp points of a cloud in the user's coordinates (`points` and `sharp`
/// per point; `norm` the cloud's normalisation), with the default parameters: what pictures
/// and quick looks draw.
pub fn primitives_of_sharp(points: &[[f32; 3]], sharp: &[bool], norm: &crate::Normalization) -> Vec<Primitive> {
    let pts: Vec<[f32; 3]> = points.iter().zip(sharp).filter(|(_, s)| **s).map(|(p, _)| norm.apply(*p)).collect();
    extract(&pts, 1.0, &ExtractParams::default())
        .primitives
        .into_iter()
        .map(|e| e.primitive.denormalized(norm))
        .collect()
}

/// Fits primitives to the consolidated sharp points of a detection: the one path from a
/// cloud's features to its primitives, shared by every entry point.
///
/// The sharp points are normalised with the cloud's own normalisation (so defaults are
/// relative to the whole cloud), fitted by [`extract`], and everything is mapped back: the
/// primitives, `rms`, `threshold` and `gap` are in input units, `inliers` and `assignment`
/// index the cloud's points. Lengths in `params` are in input units too.
///
/// # Example
/// ```
/// use sfcnet::detect::{detect_cloud, ClassicDetector};
/// use sfcnet::extract::{extract_features, ExtractParams, Primitive};
/// // Two faces of a box meeting along the x axis.
/// let mut pts = Vec::new();
/// for i in 0..60 {
///     for j in 1..20 {
///         let (x, t) = (i as f32 / 30.0 - 1.0, j as f32 / 20.0);
///         pts.push([x, t, 0.0]);
///         pts.push([x, 0.0, t]);
///     }
///     pts.push([i as f32 / 30.0 - 1.0, 0.0, 0.0]);
/// }
/// let f = detect_cloud(&pts, &ClassicDetector::default()).unwrap();
/// let ex = extract_features(&f, &ExtractParams::default());
/// assert!(ex.primitives.iter().any(|e| matches!(e.primitive, Primitive::Segment { .. })));
/// assert_eq!(ex.assignment.len(), pts.len());
/// ```
pub fn extract_features(f: &crate::detect::Features, params: &ExtractParams) -> Extraction {
    let norm = &f.normalization;
    let idx: Vec<usize> = (0..f.detection.sharp.len()).filter(|&i| f.detection.sharp[i]).collect();
    let local: Vec<[f32; 3]> = idx.iter().map(|&i| norm.apply(f.consolidated[i])).collect();
    let to_local = |x: Option<f32>| x.map(|v| (v as f64 / norm.scale) as f32);
    let params = ExtractParams {
        threshold: to_local(params.threshold),
        gap: to_local(params.gap),
        sample_radius: to_local(params.sample_radius),
        ..*params
    };
    let ex = extract(&local, 1.0, &params);
    let mut assignment = vec![None; f.detection.sharp.len()];
    for (j, &i) in idx.iter().enumerate() {
        assignment[i] = ex.assignment[j];
    }
    let primitives = ex
        .primitives
        .into_iter()
        .map(|e| Extracted {
            primitive: e.primitive.denormalized(norm),
            inliers: e.inliers.iter().map(|&j| idx[j]).collect(),
            rms: e.rms * norm.scale,
        })
        .collect();
    Extraction { primitives, assignment, threshold: ex.threshold * norm.scale, gap: ex.gap * norm.scale }
}

/// Fits primitives to `points`.
///
/// # Arguments
/// - `points`: the sharp points, ideally consolidated onto their creases;
/// - `scale`: the length that maps the whole cloud into [-1,1]^3 (half its bounding box's
///   longest side), so that defaults are relative to the cloud, not to the sharp points;
/// - `params`: settings.
///
/// # Returns
/// The primitives, in the order found, and each point's primitive. Deterministic for a seed.
pub fn extract(points: &[[f32; 3]], scale: f64, params: &ExtractParams) -> Extraction {
    let n = points.len();
    let empty = |t: f64, g: f64| Extraction { primitives: Vec::new(), assignment: vec![None; n], threshold: t, gap: g };
    let Ok(index) = NeighborIndex::new(points) else { return empty(0.0, 0.0) };
    if n < params.min_inliers.max(3) {
        return empty(0.0, 0.0);
    }
    let (spacing, band) = spacing_and_band(points, &index);
    // Capped relative to the cloud: points that are not a thin band (volume noise) must not
    // inflate the threshold until everything fits.
    let thr = params
        .threshold
        .map_or(((2.0 * spacing).max(3.0 * band)).min(MAX_THRESHOLD * scale), |t| t as f64)
        .max(1e-9 * scale.max(1e-300));
    let gap = params.gap.map_or(((25.0 * spacing).max(3.0 * thr)).min(MAX_GAP * scale), |g| g as f64);
    let radius = params.sample_radius.map_or(((30.0 * spacing).max(4.0 * thr)).min(0.3 * scale), |r| r as f64);
    let max_r = 2.0 * scale.max(thr);
    let pts: Vec<V> = points.iter().map(v).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut free = vec![true; n];
    let mut remaining = n;
    let mut primitives: Vec<Extracted> = Vec::new();
    let mut assignment = vec![None; n];
    let mut failures = 0;
    while remaining >= params.min_inliers && failures < 10 {
        let free_idx: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        let count = |m: &Model| free_idx.par_iter().filter(|&&i| m.distance(&pts[i]) <= thr).count();
        let mut best: Option<(Model, usize)> = None;
        for (kind, sample_size, enabled) in [(0, 2usize, params.lines), (1, 3usize, params.circles)] {
            if !enabled {
                continue;
            }
            let mut best_kind: Option<(Model, usize)> = None;
            let mut needed = params.max_iterations;
            let mut it = 0;
            while it < needed.min(params.max_iterations) {
                it += 1;
                let a = free_idx[rng.random_range(0..free_idx.len())];
                let local: Vec<usize> = index
                    .radius(&points[a], radius as f32)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(j, _)| j as usize)
                    .filter(|&j| free[j] && j != a)
                    .collect();
                if local.len() < sample_size - 1 {
                    continue;
                }
                let b = local[rng.random_range(0..local.len())];
                let hyp = if kind == 0 {
                    Model::through2(&pts[a], &pts[b])
                } else {
                    let c = local[rng.random_range(0..local.len())];
                    if c == b {
                        continue;
                    }
                    Model::through3(&pts[a], &pts[b], &pts[c], max_r)
                };
                let Some(h) = hyp else { continue };
                let s = count(&h);
                if best_kind.is_none_or(|(_, bs)| s > bs) {
                    best_kind = Some((h, s));
                    // Adaptive count: the local sample's inlier ratio is at least the global one.
                    let w = (s as f64 / free_idx.len() as f64).clamp(1e-6, 1.0 - 1e-12);
                    let k = ((1.0 - params.confidence).ln() / (1.0 - w.powi(sample_size as i32)).ln()).ceil();
                    needed = if k.is_finite() { (k as usize).max(50) } else { params.max_iterations };
                }
            }
            // A circle must explain clearly more than the best line to be preferred.
            if let Some((m, s)) = best_kind {
                let better = match best {
                    None => true,
                    Some((_, bs)) => {
                        if kind == 1 {
                            s as f64 > 1.05 * bs as f64 + 2.0
                        } else {
                            s > bs
                        }
                    }
                };
                if better {
                    best = Some((m, s));
                }
            }
        }
        let Some((mut model, _)) = best else { break };
        // Refine: fit to the inliers, recompute them, three times.
        for _ in 0..3 {
            let q: Vec<V> = free_idx.iter().map(|&i| pts[i]).filter(|p| model.distance(p) <= thr).collect();
            if q.len() < 3 {
                break;
            }
            let refit = match model {
                Model::Line { .. } => fit_line(&q),
                Model::Circle { .. } => fit_circle(&q, max_r),
            };
            match refit {
                Some(m) => model = m,
                None => break,
            }
        }
        let inl: Vec<usize> = free_idx.iter().copied().filter(|&i| model.distance(&pts[i]) <= thr).collect();
        let runs = split_runs(&model, &inl, &pts, gap);
        let mut made = false;
        // A run must be dense: mean spacing along it at most a quarter of the gap (a tube
        // through volume noise catches a few far-apart points; a crease is covered densely).
        let dense = |r: &(Primitive, Vec<usize>)| {
            r.1.len() >= params.min_inliers && length(&r.0) / (r.1.len() - 1) as f64 <= gap / 4.0
        };
        for run in runs.into_iter().filter(dense) {
            let (prim, members) = run;
            let rms =
                (members.iter().map(|&i| model.distance(&pts[i]).powi(2)).sum::<f64>() / members.len() as f64).sqrt();
            let id = primitives.len();
            for &i in &members {
                free[i] = false;
                assignment[i] = Some(id);
            }
            remaining -= members.len();
            primitives.push(Extracted { primitive: prim, inliers: members, rms });
            made = true;
        }
        failures = if made { 0 } else { failures + 1 };
    }
    Extraction { primitives, assignment, threshold: thr, gap }
}

/// Length of a primitive (arc length for circles).
fn length(p: &Primitive) -> f64 {
    match p {
        Primitive::Segment { start, end } => ((0..3).map(|k| (end[k] - start[k]).powi(2)).sum::<f64>()).sqrt(),
        Primitive::Circle { radius, start_angle, end_angle, .. } => radius * (end_angle - start_angle),
    }
}

/// Splits the inliers of `model` into runs without gaps longer than `gap` (arc length).
fn split_runs(model: &Model, inl: &[usize], pts: &[V], gap: f64) -> Vec<(Primitive, Vec<usize>)> {
    let arr = |p: V| [p.x, p.y, p.z];
    match *model {
        Model::Line { p, d } => {
            let mut t: Vec<(f64, usize)> = inl.iter().map(|&i| ((pts[i] - p).dot(&d), i)).collect();
            t.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut out = Vec::new();
            let mut start = 0;
            for k in 1..=t.len() {
                if k == t.len() || t[k].0 - t[k - 1].0 > gap {
                    let run = &t[start..k];
                    let prim =
                        Primitive::Segment { start: arr(p + d * run[0].0), end: arr(p + d * run[run.len() - 1].0) };
                    out.push((prim, run.iter().map(|x| x.1).collect()));
                    start = k;
                }
            }
            out
        }
        Model::Circle { c, n, r } => {
            // A stable in-plane frame.
            let helper = if n.x.abs() < 0.9 { V::x() } else { V::y() };
            let x = (helper - n * helper.dot(&n)).normalize();
            let y = n.cross(&x);
            let mut a: Vec<(f64, usize)> = inl
                .iter()
                .map(|&i| {
                    let w = pts[i] - c;
                    (w.dot(&y).atan2(w.dot(&x)).rem_euclid(std::f64::consts::TAU), i)
                })
                .collect();
            if a.is_empty() {
                return Vec::new();
            }
            a.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
            let gap_angle = gap / r;
            let m = a.len();
            // Gaps between angular neighbours, the wrap-around one last.
            let gaps: Vec<usize> = (0..m)
                .filter(|&k| {
                    (if k + 1 < m { a[k + 1].0 - a[k].0 } else { a[0].0 + std::f64::consts::TAU - a[k].0 }) > gap_angle
                })
                .collect();
            let make = |first: usize, len: usize, closed: bool| {
                let idx: Vec<usize> = (0..len).map(|j| a[(first + j) % m].1).collect();
                let s = a[first].0;
                let mut e = a[(first + len - 1) % m].0;
                if e < s {
                    e += std::f64::consts::TAU;
                }
                let (s, e) = if closed { (0.0, std::f64::consts::TAU) } else { (s, e) };
                let prim = Primitive::Circle {
                    center: arr(c),
                    normal: arr(n),
                    x_axis: arr(x),
                    radius: r,
                    start_angle: s,
                    end_angle: e,
                    closed,
                };
                (prim, idx)
            };
            if gaps.is_empty() {
                return vec![make(0, m, true)];
            }
            // Each run starts after a gap and ends at the next gap.
            let mut out = Vec::new();
            for (g, &k) in gaps.iter().enumerate() {
                let next = gaps[(g + 1) % gaps.len()];
                let first = (k + 1) % m;
                let len = (next + m - k) % m;
                let len = if len == 0 { m } else { len };
                out.push(make(first, len, false));
            }
            out
        }
    }
}

impl Primitive {
    /// The primitive mapped from the normalised frame back to the input's coordinates.
    pub fn denormalized(&self, norm: &crate::geometry::normalize::Normalization) -> Primitive {
        let p = |q: &[f64; 3]| [0, 1, 2].map(|k| q[k] * norm.scale + norm.center[k]);
        match self {
            Primitive::Segment { start, end } => Primitive::Segment { start: p(start), end: p(end) },
            Primitive::Circle { center, normal, x_axis, radius, start_angle, end_angle, closed } => Primitive::Circle {
                center: p(center),
                normal: *normal,
                x_axis: *x_axis,
                radius: radius * norm.scale,
                start_angle: *start_angle,
                end_angle: *end_angle,
                closed: *closed,
            },
        }
    }

    /// Points at uniform arc-length spacing of at most `spacing` along the primitive (both ends
    /// of an open one included).
    pub fn sample(&self, spacing: f64) -> Vec<[f64; 3]> {
        let count =
            |len: f64| if spacing > 0.0 && len.is_finite() { (len / spacing).ceil().max(1.0) as usize } else { 1 };
        match self {
            Primitive::Segment { start, end } => {
                let n = count(((0..3).map(|k| (end[k] - start[k]).powi(2)).sum::<f64>()).sqrt());
                (0..=n).map(|i| [0, 1, 2].map(|k| start[k] + (end[k] - start[k]) * i as f64 / n as f64)).collect()
            }
            Primitive::Circle { center, normal, x_axis, radius, start_angle, end_angle, closed } => {
                let (n3, x) = (V::from(*normal), V::from(*x_axis));
                let y = n3.cross(&x);
                let sweep = end_angle - start_angle;
                let n = count(radius * sweep);
                let last = if *closed { n - 1 } else { n };
                (0..=last)
                    .map(|i| {
                        let a = start_angle + sweep * i as f64 / n as f64;
                        let q = V::from(*center) + (x * a.cos() + y * a.sin()) * *radius;
                        [q.x, q.y, q.z]
                    })
                    .collect()
            }
        }
    }
}

/// The primitives as Wavefront OBJ polylines (`v` lines and one `l` per primitive, circles at
/// 5° steps), which MeshLab and Blender open.
pub fn to_obj(primitives: &[Primitive]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("# sfcnet feature lines: one polyline per primitive\n");
    let mut next = 1usize;
    for (i, p) in primitives.iter().enumerate() {
        let pts = match p {
            Primitive::Segment { .. } => p.sample(f64::INFINITY),
            Primitive::Circle { radius, .. } => p.sample(radius * 5f64.to_radians()),
        };
        let closed = matches!(p, Primitive::Circle { closed: true, .. });
        let _ = writeln!(s, "o primitive_{i}");
        for q in &pts {
            let _ = writeln!(s, "v {} {} {}", q[0], q[1], q[2]);
        }
        let mut idx: Vec<String> = (next..next + pts.len()).map(|k| k.to_string()).collect();
        if closed {
            idx.push(next.to_string());
        }
        let _ = writeln!(s, "l {}", idx.join(" "));
        next += pts.len();
    }
    s
}
