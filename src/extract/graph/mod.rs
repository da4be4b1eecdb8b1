//! The crease graph: consolidated sharp points grouped into crease instances, each fitted with
//! the simplest adequate curve, joined at corners that the curves share exactly.
//!
//! The stages, each in its own module:
//! 1. [`chains`]: points → ordered chains, one per crease, cut at corners;
//! 2. [`fit`](self#fitting): each chain → a segment, arc or circle, elliptic arc or ellipse, or
//!    a cubic B-spline, by a stated criterion (fit error against complexity);
//! 3. [`corners`](self#corners): broken creases merged, corners where two or more ends meet (at
//!    the least-squares meeting point of their end lines), open ends that point at a corner
//!    joined to it, T-junctions (a segment or arc that another crease meets is split there),
//!    corners of two segments whose points lie on a round turned into an arc between two
//!    corners, and every end snapped onto its corner;
//! 4. open ends of segments and arcs run on over the junction points ahead of them;
//! 5. the points that no chain took (junction points) join the curve they lie on.
//!
//! All lengths default to multiples of the whole cloud's point spacing (median
//! nearest-neighbour distance), so the defaults follow the sampling, not the shape:
//! - link radius `2.5 · spacing` (a point's crease neighbourhood, and the reach of a link), or
//!   1.5 times the median distance of a sharp point to its 6th nearest where the sharp points
//!   lie sparser along their creases than that;
//! - band tolerance `max(3 · band, 0.3 · spacing)`, where `band` is the measured thickness of
//!   the consolidated points (median spread of 8-neighbourhoods across their direction);
//! - corner radius `2 · link radius` (ends of creases gathered at one corner).
//!
//! # Fitting
//! See [`fit`]'s criterion: `n · ln(max(rms, band)²) + k · ln(n)`.
//!
//! # Corners
//! A corner's position minimises the squared distances to the lines along its curves' end
//! directions (plus a small pull towards the ends themselves for nearly parallel lines).
//! Segments take it as an end, B-splines as an end pole, arcs and ellipses move by the
//! similarity that takes their ends there.
//!
//! # Example
//! ```
//! use sfcnet::extract::graph::{crease_graph, CurveKind, GraphParams};
//! // The three edges of a box corner at the origin, points every 0.01 along each.
//! let mut pts = Vec::new();
//! for i in 0..60 {
//!     let t = i as f32 * 0.01;
//!     pts.extend([[t, 0.0, 0.0], [0.0, t, 0.0], [0.0, 0.0, t]]);
//! }
//! let g = crease_graph(&pts, 0.01, &GraphParams::default());
//! assert_eq!(g.curves.len(), 3);
//! assert!(g.curves.iter().all(|c| c.kind() == CurveKind::Segment));
//! assert_eq!(g.corners.len(), 1);
//! assert_eq!(g.corners[0].curves.len(), 3);
//! ```

mod chains;
mod corners;
mod fit;
pub mod score;

use serde_json::{Value, json};

use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::V3;
use crate::geometry::neighbors::NeighborIndex;
use corners::{Node, Piece};

pub use chains::{JUNCTION_RATIO, LINK_ANGLE_DEG, LINK_NEIGHBOURS, NEIGHBOURS, TURN_DEG};
pub use corners::CONTINUE_DEG;

/// Link radius as a multiple of the cloud's point spacing.
pub const LINK_RADIUS_FACTOR: f64 = 2.5;
/// Least noise floor of the fit criterion, as a multiple of the cloud's point spacing.
pub const NOISE_FLOOR_FACTOR: f64 = 0.3;
/// Corner radius as a multiple of the link radius.
pub const CORNER_RADIUS_FACTOR: f64 = 2.0;

/// Settings; `None` lengths are derived from the points (module docs). Lengths are in the
/// units of the points given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphParams {
    /// Neighbourhood and link radius.
    pub link_radius: Option<f32>,
    /// Reach within which crease ends gather at one corner.
    pub corner_radius: Option<f32>,
    /// Fewest points of a crease.
    pub min_points: usize,
}

impl Default for GraphParams {
    fn default() -> Self {
        GraphParams { link_radius: None, corner_radius: None, min_points: 8 }
    }
}

/// A curve's type, as the JSON names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CurveKind {
    /// A line segment.
    Segment,
    /// A circular arc.
    Arc,
    /// A full circle.
    Circle,
    /// An ellipse or elliptic arc.
    Ellipse,
    /// A cubic B-spline.
    BSpline,
}

impl CurveKind {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            CurveKind::Segment => "segment",
            CurveKind::Arc => "arc",
            CurveKind::Circle => "circle",
            CurveKind::Ellipse => "ellipse",
            CurveKind::BSpline => "bspline",
        }
    }
}

/// A corner: where two or more creases meet.
#[derive(Debug, Clone, PartialEq)]
pub struct Corner {
    /// Position.
    pub position: [f64; 3],
    /// The curves that meet here (each once), ascending.
    pub curves: Vec<usize>,
}

/// One crease.
#[derive(Debug, Clone, PartialEq)]
pub struct Crease {
    /// Its curve; a snapped end lies exactly on its corner.
    pub curve: SharpCurve,
    /// The corners at its start and end (`None`: an open end, or a closed curve).
    pub ends: [Option<usize>; 2],
    /// Indices of its points (into the points given).
    pub inliers: Vec<usize>,
    /// Root-mean-square distance of the inliers to the curve.
    pub rms: f64,
}

impl Crease {
    /// Its type.
    pub fn kind(&self) -> CurveKind {
        match &self.curve {
            SharpCurve::Segment(_) => CurveKind::Segment,
            SharpCurve::Circle(c) if c.sweep >= std::f64::consts::TAU => CurveKind::Circle,
            SharpCurve::Circle(_) => CurveKind::Arc,
            SharpCurve::Ellipse(_) => CurveKind::Ellipse,
            SharpCurve::BSpline(_) => CurveKind::BSpline,
        }
    }
}

/// The result of [`crease_graph`].
#[derive(Debug, Clone, PartialEq)]
pub struct CreaseGraph {
    /// The corners.
    pub corners: Vec<Corner>,
    /// The creases.
    pub curves: Vec<Crease>,
    /// For each point given, its crease.
    pub assignment: Vec<Option<usize>>,
    /// The link radius used.
    pub link_radius: f64,
    /// The corner radius used.
    pub corner_radius: f64,
}

fn v3(p: &[f32; 3]) -> V3 {
    V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Median nearest-neighbour distance of `points` (0 for fewer than 2).
pub fn point_spacing(points: &[[f32; 3]]) -> f64 {
    let Ok(index) = NeighborIndex::new(points) else { return 0.0 };
    if points.len() < 2 {
        return 0.0;
    }
    let d = index.map_knn(points, 2, |_, nb| nb.get(1).map_or(0.0, |x| (x.1 as f64).sqrt())).unwrap_or_default();
    crate::extract::median(d)
}

/// Neighbours that a crease point's neighbourhood should hold at the least.
pub const MIN_NEIGHBOURS: usize = 6;

/// The default link radius: `2.5 · spacing`, or more where the sharp points lie sparser along
/// their creases than that holds: 1.5 times the median distance of a sharp point to its
/// [`MIN_NEIGHBOURS`]-th nearest.
fn default_radius(points: &[[f32; 3]], spacing: f64) -> f64 {
    let base = LINK_RADIUS_FACTOR * spacing;
    let Ok(index) = NeighborIndex::new(points) else { return base };
    if points.len() <= MIN_NEIGHBOURS {
        return base;
    }
    let d = index
        .map_knn(points, MIN_NEIGHBOURS + 1, |_, nb| nb.last().map_or(0.0, |x| (x.1 as f64).sqrt()))
        .unwrap_or_default();
    base.max(1.5 * crate::extract::median(d))
}

/// The crease graph of `points`, the consolidated sharp points of a cloud whose point spacing
/// is `spacing` (see [`point_spacing`]; the defaults scale with it). Deterministic.
pub fn crease_graph(points: &[[f32; 3]], spacing: f64, params: &GraphParams) -> CreaseGraph {
    let n = points.len();
    let radius = params.link_radius.map_or_else(|| default_radius(points, spacing), |r| r as f64);
    let reach = params.corner_radius.map_or(CORNER_RADIUS_FACTOR * radius, |r| r as f64);
    let empty = CreaseGraph {
        corners: Vec::new(),
        curves: Vec::new(),
        assignment: vec![None; n],
        link_radius: radius,
        corner_radius: reach,
    };
    if n < params.min_points.max(3) || !(radius > 0.0 && radius.is_finite()) {
        return empty;
    }
    let Ok(index) = NeighborIndex::new(points) else { return empty };
    let (_, band) = crate::extract::spacing_and_band(points, &index);
    // The noise floor of the fit criterion: the band's own thickness, but at least
    // NOISE_FLOOR_FACTOR times the point spacing. Consolidated points stray from their crease
    // by more over a whole crease (a slight bow) than across a neighbourhood, and a floor at
    // the local thickness alone would cut a straight edge in two to follow that bow.
    let sigma = band.max(NOISE_FLOOR_FACTOR * spacing).max(1e-6 * radius);
    let len = chains::Lengths { radius, tau: (3.0 * band).max(0.3 * spacing), min_points: params.min_points.max(3) };
    let pts: Vec<V3> = points.iter().map(v3).collect();
    let mut pieces: Vec<Piece> = Vec::new();
    for c in chains::chains(points, &index, &len) {
        let q: Vec<V3> = c.idx.iter().map(|&i| pts[i]).collect();
        if c.closed {
            pieces.extend(fit_loop(&q, &c, sigma, len.min_points));
            continue;
        }
        for (lo, hi, fit) in fit::segment_chain(&q, &c.param, sigma, len.min_points) {
            pieces.push(Piece { fit, members: c.idx[lo..hi].to_vec() });
        }
    }
    pieces = corners::merge_broken(pieces, &pts, sigma, 2.0 * reach);
    pieces = corners::drop_debris(pieces, reach);
    let mut nodes = corners::cluster_corners(&pieces, reach);
    corners::attach_aimed(&pieces, &mut nodes, reach);
    corners::t_junctions(&mut pieces, &mut nodes, &pts, reach, sigma);
    corners::round_corners(&mut pieces, &mut nodes, &pts, sigma, reach);
    assemble(pieces, &nodes, &pts, len.tau, radius, reach)
}

/// A loop's pieces: one closed curve (a hole's rim), or the loop cut into segments and arcs (a
/// rounded pocket), whichever the criterion prefers. The loop is opened twice: first where its
/// order starts, then again in the middle of the longest piece that cut gave, so that the seam
/// lies inside a long curve and not at a short one (whose halves the neighbouring pieces would
/// swallow); the two pieces either side of that seam are one curve when one fit is cheaper.
fn fit_loop(q: &[V3], c: &chains::Chain, sigma: f64, min_points: usize) -> Vec<Piece> {
    let n = q.len();
    let closed =
        fit::fit_best(q, &c.param, true, sigma).map(|fit| (fit.cost, vec![Piece { fit, members: c.idx.clone() }]));
    let open_at = |roll: usize| -> Vec<(Vec<usize>, fit::Fit)> {
        let idx: Vec<usize> = (0..n).map(|k| (k + roll) % n).collect();
        let rq: Vec<V3> = idx.iter().map(|&k| q[k]).collect();
        let par = corners::chord_params(&(0..n).collect::<Vec<_>>(), &rq);
        fit::segment_chain(&rq, &par, sigma, min_points)
            .into_iter()
            .map(|(lo, hi, f)| (idx[lo..hi].to_vec(), f))
            .collect()
    };
    let first = open_at(0);
    let Some(longest) = first.iter().max_by_key(|p| p.0.len()) else { return closed.map(|b| b.1).unwrap_or_default() };
    let mut cut = open_at(longest.0[longest.0.len() / 2]);
    if cut.is_empty() {
        return closed.map(|b| b.1).unwrap_or_default();
    }
    if cut.len() >= 2 {
        let (head, tail) = (&cut[0], &cut[cut.len() - 1]);
        let members: Vec<usize> = tail.0.iter().chain(&head.0).copied().collect();
        let jq: Vec<V3> = members.iter().map(|&k| q[k]).collect();
        let par = corners::chord_params(&(0..jq.len()).collect::<Vec<_>>(), &jq);
        if let Some(f) = fit::fit_with(&jq, &par, false, sigma, false)
            && f.cost < head.1.cost + tail.1.cost
        {
            cut.pop();
            cut[0] = (members, f);
        }
    }
    let total: f64 = cut.iter().map(|p| p.1.cost).sum();
    let open = cut.into_iter().map(|(m, fit)| Piece { fit, members: m.iter().map(|&k| c.idx[k]).collect() }).collect();
    match closed {
        Some((cost, pieces)) if cost <= total => pieces,
        _ => open,
    }
}

/// Snaps the ends, gathers the leftover points, and writes the graph.
fn assemble(mut pieces: Vec<Piece>, nodes: &[Node], pts: &[V3], tau: f64, radius: f64, reach: f64) -> CreaseGraph {
    let mut targets: Vec<[Option<(V3, usize)>; 2]> = vec![[None, None]; pieces.len()];
    let mut corners = Vec::new();
    for (k, node) in nodes.iter().enumerate() {
        for &(c, s) in &node.ends {
            targets[c][s] = Some((node.position, k));
        }
        let mut curves: Vec<usize> = node.ends.iter().map(|e| e.0).chain(node.through.iter().copied()).collect();
        curves.sort_unstable();
        curves.dedup();
        corners.push(Corner { position: [node.position.x, node.position.y, node.position.z], curves });
    }
    for (p, t) in pieces.iter_mut().zip(&targets) {
        p.fit.curve = corners::snapped(&p.fit.curve, [t[0].map(|x| x.0), t[1].map(|x| x.0)]);
    }
    let mut assignment: Vec<Option<usize>> = vec![None; pts.len()];
    for (c, p) in pieces.iter().enumerate() {
        for &i in &p.members {
            assignment[i] = Some(c);
        }
    }
    let tol = 2.0 * tau;
    // Open ends run on over the junction points ahead of them: where a corner's other creases
    // were not found, no corner takes the end to where its points end.
    let free: Vec<V3> = pts.iter().zip(&assignment).filter(|(_, a)| a.is_none()).map(|(p, _)| *p).collect();
    let open: Vec<[bool; 2]> = targets
        .iter()
        .zip(&pieces)
        .map(|(t, p)| [t[0].is_none(), t[1].is_none()].map(|o| o && corners::is_open(&p.fit.curve)))
        .collect();
    corners::run_on_open_ends(&mut pieces, &open, &free, tol, radius, reach);
    // Points that no chain took join the crease they lie on (within the band tolerance).
    let samples: Vec<Vec<V3>> = pieces.iter().map(|p| p.fit.curve.curve().sample(radius)).collect();
    for i in 0..pts.len() {
        if assignment[i].is_some() {
            continue;
        }
        let mut best: Option<(f64, usize)> = None;
        for (c, p) in pieces.iter().enumerate() {
            if !samples[c].iter().any(|s| (s - pts[i]).norm() <= tol + radius) {
                continue;
            }
            let d = p.fit.curve.closest(&pts[i]).distance;
            if d <= tol && best.is_none_or(|b| d < b.0) {
                best = Some((d, c));
            }
        }
        if let Some((_, c)) = best {
            assignment[i] = Some(c);
        }
    }
    let mut inliers: Vec<Vec<usize>> = vec![Vec::new(); pieces.len()];
    for (i, a) in assignment.iter().enumerate() {
        if let Some(c) = a {
            inliers[*c].push(i);
        }
    }
    let curves = pieces
        .into_iter()
        .zip(inliers)
        .zip(&targets)
        .map(|((p, inl), t)| {
            let q: Vec<V3> = inl.iter().map(|&i| pts[i]).collect();
            let rms = fit::rms_of(&p.fit.curve, &q);
            Crease { curve: p.fit.curve, ends: [t[0].map(|x| x.1), t[1].map(|x| x.1)], inliers: inl, rms }
        })
        .collect();
    CreaseGraph { corners, curves, assignment, link_radius: radius, corner_radius: reach }
}

/// The crease graph of a detection: its consolidated sharp points, normalised with the cloud's
/// own normalisation (so the defaults are relative to the whole cloud's spacing), the result
/// mapped back to input units; `inliers` and `assignment` index the cloud's points. Lengths in
/// `params` are in input units.
///
/// # Example
/// ```
/// use sfcnet::detect::{detect_cloud, ClassicDetector};
/// use sfcnet::extract::graph::{graph_features, GraphParams};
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
/// let g = graph_features(&f, &GraphParams::default());
/// // One entry per input point; every inlier index is a sharp point of the detection.
/// assert_eq!(g.assignment.len(), pts.len());
/// assert!(g.curves.iter().flat_map(|c| &c.inliers).all(|&i| f.detection.sharp[i]));
/// ```
pub fn graph_features(f: &crate::detect::Features, params: &GraphParams) -> CreaseGraph {
    let norm = &f.normalization;
    let all: Vec<[f32; 3]> = norm.apply_all(&f.consolidated);
    let spacing = point_spacing(&norm.apply_all(&input_positions(f)));
    let idx: Vec<usize> = (0..f.detection.sharp.len()).filter(|&i| f.detection.sharp[i]).collect();
    let local: Vec<[f32; 3]> = idx.iter().map(|&i| all[i]).collect();
    let to_local = |x: Option<f32>| x.map(|v| (v as f64 / norm.scale) as f32);
    let p = GraphParams {
        link_radius: to_local(params.link_radius),
        corner_radius: to_local(params.corner_radius),
        ..*params
    };
    let g = crease_graph(&local, spacing, &p);
    let c = V3::new(norm.center[0], norm.center[1], norm.center[2]);
    let mut out = g.mapped(|x| x * norm.scale + c, norm.scale);
    for cr in &mut out.curves {
        for i in &mut cr.inliers {
            *i = idx[*i];
        }
    }
    let mut assignment = vec![None; f.detection.sharp.len()];
    for (j, &i) in idx.iter().enumerate() {
        assignment[i] = g.assignment[j];
    }
    out.assignment = assignment;
    out
}

/// The input positions of a detection (consolidated minus displacement).
fn input_positions(f: &crate::detect::Features) -> Vec<[f32; 3]> {
    f.consolidated.iter().zip(&f.detection.displacement).map(|(p, d)| [p[0] - d[0], p[1] - d[1], p[2] - d[2]]).collect()
}

/// A curve in brief, as the C and C++ APIs hand it over (the full parameters are in the JSON).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSummary {
    /// Its type.
    pub kind: CurveKind,
    /// The point at its start (for a closed curve, where it starts and ends).
    pub start: [f64; 3],
    /// The point at its end.
    pub end: [f64; 3],
    /// The corners at its start and end, −1 for none (as the C and C++ APIs count).
    pub ends: [i64; 2],
    /// Number of inliers.
    pub inliers: usize,
    /// Root-mean-square distance of the inliers.
    pub rms: f64,
}

impl CreaseGraph {
    /// Every curve in brief; a start or end at a corner is the corner's position.
    pub fn summaries(&self) -> Vec<CurveSummary> {
        self.curves
            .iter()
            .map(|c| {
                let at = |side: usize| -> [f64; 3] {
                    match c.ends[side] {
                        Some(k) => self.corners[k].position,
                        None => {
                            let p = c.curve.curve().point(side as f64);
                            [p.x, p.y, p.z]
                        }
                    }
                };
                let end = |e: Option<usize>| e.map_or(-1, |k| k as i64);
                CurveSummary {
                    kind: c.kind(),
                    start: at(0),
                    end: at(1),
                    ends: [end(c.ends[0]), end(c.ends[1])],
                    inliers: c.inliers.len(),
                    rms: c.rms,
                }
            })
            .collect()
    }

    /// What the C and C++ APIs hand over: the curves in brief, the corner positions, the
    /// per-point curve index (−1 for none) and the JSON document (compact).
    pub fn brief(&self) -> (Vec<CurveSummary>, Vec<[f64; 3]>, Vec<i64>, String) {
        let assignment = self.assignment.iter().map(|a| a.map_or(-1, |c| c as i64)).collect();
        let corners = self.corners.iter().map(|c| c.position).collect();
        (self.summaries(), corners, assignment, self.to_json().to_string())
    }

    /// The graph with its point indices mapped through `map` (inliers and assignment index the
    /// points given; after this, the points of a larger cloud of `n` points that `map` indexes).
    pub fn reindexed(mut self, map: &[usize], n: usize) -> CreaseGraph {
        for c in &mut self.curves {
            for i in &mut c.inliers {
                *i = map[*i];
            }
        }
        let mut assignment = vec![None; n];
        for (j, a) in self.assignment.iter().enumerate() {
            assignment[map[j]] = *a;
        }
        self.assignment = assignment;
        self
    }

    /// The graph under `x ↦ f(x)`, a similarity that scales lengths by `scale` (normalised frame
    /// to input units, or local frame to file coordinates).
    pub fn mapped(&self, f: impl Fn(V3) -> V3, scale: f64) -> CreaseGraph {
        let inv_center = f(V3::zeros());
        // f(x) = scale·x + f(0): the curve types' own normalisation with centre −f(0)/scale and
        // scale 1/scale is exactly this map.
        let center = -inv_center / scale;
        let corners = self
            .corners
            .iter()
            .map(|c| {
                let p = f(V3::new(c.position[0], c.position[1], c.position[2]));
                Corner { position: [p.x, p.y, p.z], curves: c.curves.clone() }
            })
            .collect();
        let curves = self
            .curves
            .iter()
            .map(|c| Crease { curve: c.curve.normalized(&center, 1.0 / scale), rms: c.rms * scale, ..c.clone() })
            .collect();
        let mut g = CreaseGraph {
            corners,
            curves,
            assignment: self.assignment.clone(),
            link_radius: self.link_radius * scale,
            corner_radius: self.corner_radius * scale,
        };
        g.resnap();
        g
    }

    /// Puts the ends of segments and B-splines back exactly on their corners (a map of curve
    /// and corner alike rounds them differently).
    fn resnap(&mut self) {
        for c in &mut self.curves {
            let at = |e: Option<usize>| e.map(|k| V3::from(self.corners[k].position));
            let (t0, t1) = (at(c.ends[0]), at(c.ends[1]));
            match &mut c.curve {
                SharpCurve::Segment(s) => {
                    s.a = t0.unwrap_or(s.a);
                    s.b = t1.unwrap_or(s.b);
                }
                SharpCurve::BSpline(b) => {
                    if let Some(snapped) = fit::bspline_with_ends(b, t0, t1) {
                        *b = snapped;
                    }
                }
                _ => {}
            }
        }
    }

    /// The graph moved by `by` (from a cloud's local frame to its file coordinates).
    pub fn translated(&self, by: [f64; 3]) -> CreaseGraph {
        let b = V3::new(by[0], by[1], by[2]);
        self.mapped(|x| x + b, 1.0)
    }

    /// How many curves of each type, in [`CurveKind`] order.
    pub fn counts(&self) -> [usize; 5] {
        let mut n = [0; 5];
        for c in &self.curves {
            n[c.kind() as usize] += 1;
        }
        n
    }

    /// The graph as the `sfcnet-crease-graph` JSON document (schema in `docs/crease-graph.md`).
    pub fn to_json(&self) -> Value {
        let corners: Vec<Value> = self
            .corners
            .iter()
            .enumerate()
            .map(|(i, c)| json!({"id": i, "position": c.position, "curves": c.curves}))
            .collect();
        let curves: Vec<Value> = self
            .curves
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut v = curve_json(&c.curve);
                v["id"] = json!(i);
                v["type"] = json!(c.kind().name());
                v["ends"] = json!(c.ends);
                v["inliers"] = json!(c.inliers);
                v["rms"] = json!(c.rms);
                v
            })
            .collect();
        json!({
            "format": "sfcnet-crease-graph",
            "version": 1,
            "units": "input",
            "link_radius": self.link_radius,
            "corner_radius": self.corner_radius,
            "corners": corners,
            "curves": curves,
        })
    }

    /// The graph as OBJ polylines at most `spacing` between vertices: corners first (one `v`
    /// each, `#` comments name them), then each curve's interior vertices; a curve that ends
    /// at a corner uses the corner's vertex, so connected curves share it.
    pub fn to_obj(&self, spacing: f64) -> String {
        let mut s = String::from("# sfcnet crease graph: corners first, then one polyline (l) per curve\n");
        let fmt = |p: &V3| format!("v {} {} {}\n", p.x, p.y, p.z);
        for c in &self.corners {
            s.push_str(&fmt(&V3::new(c.position[0], c.position[1], c.position[2])));
        }
        let mut next = self.corners.len() + 1;
        for (i, c) in self.curves.iter().enumerate() {
            let samples = c.curve.curve().sample(spacing.max(1e-12));
            let closed = c.curve.curve().is_closed();
            let mut ids: Vec<usize> = Vec::with_capacity(samples.len() + 1);
            let last = samples.len().saturating_sub(1);
            for (k, p) in samples.iter().enumerate() {
                let corner = match (closed, k) {
                    (false, 0) => c.ends[0],
                    (false, k) if k == last => c.ends[1],
                    _ => None,
                };
                match corner {
                    Some(id) => ids.push(id + 1),
                    None => {
                        s.push_str(&fmt(p));
                        ids.push(next);
                        next += 1;
                    }
                }
            }
            if closed && let Some(&first) = ids.first() {
                ids.push(first);
            }
            s.push_str(&format!("# curve {i}: {}\nl", c.kind().name()));
            for id in ids {
                s.push_str(&format!(" {id}"));
            }
            s.push('\n');
        }
        s
    }

    /// Per point of a cloud of `n` points, its crease index, −1 for none (the PLY `crease`
    /// attribute).
    pub fn crease_index(&self) -> Vec<i32> {
        self.assignment.iter().map(|a| a.map_or(-1, |c| c as i32)).collect()
    }
}

/// A curve's parameters, as `docs/crease-graph.md` lists them.
fn curve_json(c: &SharpCurve) -> Value {
    let a = |v: &V3| [v.x, v.y, v.z];
    match c {
        SharpCurve::Segment(s) => json!({"start": a(&s.a), "end": a(&s.b)}),
        SharpCurve::Circle(k) => {
            let closed = k.sweep >= std::f64::consts::TAU;
            let (s, e) = if closed { (0.0, std::f64::consts::TAU) } else { (k.start, k.start + k.sweep) };
            json!({"center": a(&k.center), "normal": a(&k.x_axis.cross(&k.y_axis)), "x_axis": a(&k.x_axis),
                   "radius": k.radius, "start_angle": s, "end_angle": e, "closed": closed})
        }
        SharpCurve::Ellipse(k) => {
            let closed = k.sweep >= std::f64::consts::TAU;
            let (s, e) = if closed { (0.0, std::f64::consts::TAU) } else { (k.start, k.start + k.sweep) };
            json!({"center": a(&k.center), "normal": a(&k.x_axis.cross(&k.y_axis)), "x_axis": a(&k.x_axis),
                   "major_radius": k.a, "minor_radius": k.b, "start_angle": s, "end_angle": e, "closed": closed})
        }
        SharpCurve::BSpline(b) => {
            let poles: Vec<[f64; 3]> = b.poles().iter().map(a).collect();
            json!({"degree": b.degree(), "knots": b.source_knots(), "poles": poles, "closed": b.is_periodic()})
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points along the twelve edges of the box [-0.5, 0.5]³, every `step`, jittered by
    /// `amp` across the edge.
    fn box_edges(step: f64, amp: f64) -> Vec<[f32; 3]> {
        cuboid_edges([0.5; 3], step, amp, 0.0)
    }

    /// Points along the twelve edges of the box [-h, h] (per axis), every `step`, jittered by
    /// `amp` across the edge; the first edge along x has no points within `gap / 2` of its
    /// middle.
    fn cuboid_edges(h: [f64; 3], step: f64, amp: f64, gap: f64) -> Vec<[f32; 3]> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut out = Vec::new();
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let n = (2.0 * h[axis] / step).round() as usize;
            for (e, (sa, sb)) in [(-h[u], -h[v]), (-h[u], h[v]), (h[u], -h[v]), (h[u], h[v])].into_iter().enumerate() {
                for k in 0..=n {
                    let mut p = [0.0f64; 3];
                    p[axis] = -h[axis] + k as f64 * step;
                    if axis == 0 && e == 0 && p[0].abs() < gap / 2.0 {
                        continue;
                    }
                    p[u] = sa + amp * rng.random_range(-1.0..1.0);
                    p[v] = sb + amp * rng.random_range(-1.0..1.0);
                    out.push(p.map(|c| c as f32));
                }
            }
        }
        out
    }

    #[test]
    fn an_open_end_runs_on_to_where_its_points_end() {
        // An edge along x from the origin to 0.6 and a stub along y of 0.04, too short to be
        // a crease: near the origin the points are junction points (two directions) and the
        // edge's chain ends short of it, but its open end runs on over them to the origin. Every
        // 0.0025 along the edge, as consolidated points crowd onto their crease.
        let mut pts: Vec<[f32; 3]> = (0..=240).map(|i| [i as f32 * 0.0025, 0.0, 0.0]).collect();
        pts.extend((1..=16).map(|i| [0.0, i as f32 * 0.0025, 0.0]));
        let g = crease_graph(&pts, 0.01, &GraphParams::default());
        assert_eq!(g.curves.len(), 1, "{:?}", g.curves);
        let c = &g.curves[0];
        assert_eq!(c.kind(), CurveKind::Segment);
        assert_eq!(c.ends, [None, None]);
        let (a, b) = (c.curve.curve().point(0.0), c.curve.curve().point(1.0));
        let (near, far) = if a.x < b.x { (a, b) } else { (b, a) };
        assert!(near.norm() < 0.005, "the end near the stub is at {near:?}");
        assert!((far - V3::new(0.6, 0.0, 0.0)).norm() < 0.005, "{far:?}");
    }

    #[test]
    fn a_sparse_hole_rim_with_two_gaps_is_one_circle() {
        // A rim of radius 0.12 seen by a point every 0.015 of its length, but for two gaps of
        // 0.08 and about 0.07 (sparse sharp points leave such gaps): the two arcs between them lie on
        // one circle and join into it, although across the wider gap their end directions are
        // 38° from opposite.
        let r = 0.12;
        let len = std::f64::consts::TAU * r;
        let mut s = 0.0;
        let mut pts = Vec::new();
        while s < len - 0.06 {
            let a = s / r;
            pts.push([(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0]);
            s += if (0.25..0.26).contains(&s) { 0.08 } else { 0.015 };
        }
        let g = crease_graph(&pts, 0.014, &GraphParams::default());
        let kinds: Vec<CurveKind> = g.curves.iter().map(|c| c.kind()).collect();
        assert_eq!(kinds, [CurveKind::Circle], "{:?}", g.curves);
        let SharpCurve::Circle(c) = &g.curves[0].curve else { unreachable!() };
        assert!(c.center.norm() < 1e-6 && (c.radius - r).abs() < 1e-6, "{c:?}");
    }

    #[test]
    fn a_half_circle_stays_open() {
        // A half circle of radius 0.03 (a groove's end, a rounded slot's end), a point every
        // 0.0025: its ends are 0.06 apart and its missing half 0.094 long, both within the
        // merge's reach (0.1 here), yet a crease that goes only half way round is no rim.
        let r = 0.03;
        let pts: Vec<[f32; 3]> = (0..=37)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / 37.0;
                [(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0]
            })
            .collect();
        let g = crease_graph(&pts, 0.01, &GraphParams::default());
        let kinds: Vec<CurveKind> = g.curves.iter().map(|c| c.kind()).collect();
        assert_eq!(kinds, [CurveKind::Arc], "{:?}", g.curves);
        let SharpCurve::Circle(c) = &g.curves[0].curve else { unreachable!() };
        assert!((c.sweep - std::f64::consts::PI).abs() < 0.05, "{c:?}");
    }

    #[test]
    fn a_crease_with_a_gap_is_one_curve() {
        // A gap of 0.08 between the nearest points of one edge, wider than the link radius
        // (0.05 here) and narrower than the bridge (two link radii): twelve segments, the
        // gapped edge whole.
        let pts = cuboid_edges([0.5; 3], 0.01, 0.002, 0.07);
        let g = crease_graph(&pts, 0.02, &GraphParams::default());
        assert!((g.link_radius - 0.05).abs() < 1e-9, "{}", g.link_radius);
        assert_eq!(g.curves.len(), 12, "{:?}", g.curves.iter().map(|c| c.kind()).collect::<Vec<_>>());
        let whole = g.curves.iter().any(|c| {
            let (a, b) = (c.curve.curve().point(0.0), c.curve.curve().point(1.0));
            (a.y + 0.5).abs() < 0.01 && (a.z + 0.5).abs() < 0.01 && (a.x - b.x).abs() > 0.95
        });
        assert!(whole, "the edge along x at y = z = -0.5 is not one curve");
        assert_eq!(g.corners.len(), 8);
    }

    #[test]
    fn a_rounded_square_with_gaps_in_its_arcs_gives_its_lines_and_arcs() {
        // Four sides 1 long joined by quarter circles of radius 0.25, every 0.01, each arc
        // missing about 0.07 of its middle (a detector's gap, wider than the link radius): the chains
        // bridge the gaps, so each arc is fitted whole, between its two sides.
        let (r, half) = (0.25, 0.5);
        let mut pts = Vec::new();
        for side in 0..4 {
            let rot = |x: f64, y: f64| {
                let a = side as f64 * std::f64::consts::FRAC_PI_2;
                [(x * a.cos() - y * a.sin()) as f32, (x * a.sin() + y * a.cos()) as f32, 0.0]
            };
            for k in 0..=100 {
                pts.push(rot(-half + k as f64 * 0.01, -half - r));
            }
            let c = (half, -half);
            let n = (r * std::f64::consts::FRAC_PI_2 / 0.01).round() as usize;
            for k in 1..n {
                let t = -std::f64::consts::FRAC_PI_2 + k as f64 / n as f64 * std::f64::consts::FRAC_PI_2;
                if (t + std::f64::consts::FRAC_PI_4).abs() * r < 0.03 {
                    continue;
                }
                pts.push(rot(c.0 + r * t.cos(), c.1 + r * t.sin()));
            }
        }
        let g = crease_graph(&pts, 0.01, &GraphParams::default());
        assert!(g.link_radius < 0.06 - 1e-9, "{}", g.link_radius);
        let kinds: Vec<CurveKind> = g.curves.iter().map(|c| c.kind()).collect();
        assert_eq!(kinds.iter().filter(|k| **k == CurveKind::Segment).count(), 4, "{kinds:?}");
        assert_eq!(kinds.iter().filter(|k| **k == CurveKind::Arc).count(), 4, "{kinds:?}");
        for c in &g.curves {
            if let SharpCurve::Circle(a) = &c.curve {
                assert!((a.radius - r).abs() < 0.015, "radius {}", a.radius);
                assert!((a.sweep - std::f64::consts::FRAC_PI_2).abs() < 0.1, "sweep {}", a.sweep);
            }
        }
    }

    #[test]
    fn the_corners_of_a_thin_plate_stay_apart() {
        // A plate 0.1 thick: its short edges are as long as the corner radius (0.1), so the
        // ends of a top and a bottom edge at one corner are within it of each other; they
        // must still end at two corners, the top one and the bottom one.
        let pts = cuboid_edges([0.5, 0.5, 0.05], 0.01, 0.002, 0.0);
        let g = crease_graph(&pts, 0.02, &GraphParams::default());
        assert!((g.corner_radius - 0.1).abs() < 1e-9, "{}", g.corner_radius);
        assert_eq!(g.corners.len(), 8, "{:?}", g.corners.iter().map(|c| c.position).collect::<Vec<_>>());
        for c in &g.corners {
            let [x, y, z] = c.position;
            assert!((x.abs() - 0.5).abs() < 0.015 && (y.abs() - 0.5).abs() < 0.015, "{:?}", c.position);
            assert!((z.abs() - 0.05).abs() < 0.015, "a corner between the top and the bottom: {:?}", c.position);
        }
    }

    #[test]
    fn a_rounded_corner_becomes_an_arc_between_two_corners() {
        // Two edges along x and y from a virtual corner at the origin, rounded by a quarter
        // circle of radius 0.1 (centre (0.1, 0.1), touching the edges at (0.1, 0) and (0, 0.1)),
        // consolidated points every 0.004 with 0.002 of jitter, at the cloud spacing of 10 000
        // points (0.028): the round is as small as the neighbourhoods, so its points hold two
        // directions and no chain takes them.
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut j = || rng.random_range(-0.002..0.002);
        let (r, step) = (0.1f64, 0.004f64);
        let mut pts: Vec<[f32; 3]> = Vec::new();
        for k in 0..150 {
            let s = r + k as f64 * step;
            pts.push([s as f32, j() as f32, j() as f32]);
            pts.push([j() as f32, s as f32, j() as f32]);
        }
        let quarter = std::f64::consts::FRAC_PI_2;
        let n = (quarter * r / step).round() as usize;
        for k in 1..n {
            let a = -quarter + quarter * k as f64 / n as f64;
            let (x, y) = (r + r * a.sin() + j(), r - r * a.cos() + j());
            pts.push([x as f32, y as f32, j() as f32]);
        }
        let g = crease_graph(&pts, 0.028, &GraphParams::default());
        let kinds: Vec<CurveKind> = g.curves.iter().map(|c| c.kind()).collect();
        assert_eq!(kinds.iter().filter(|k| **k == CurveKind::Segment).count(), 2, "{kinds:?}");
        let arcs: Vec<&crate::geometry::curves::CircleArc> =
            g.curves.iter().filter_map(|c| if let SharpCurve::Circle(a) = &c.curve { Some(a) } else { None }).collect();
        assert_eq!(
            (kinds.len(), arcs.len()),
            (3, 1),
            "{kinds:?} {:?} {:?}",
            g.corners,
            g.curves.iter().map(|c| (&c.curve, c.inliers.len())).collect::<Vec<_>>()
        );
        let a = arcs[0];
        assert!((a.radius - r).abs() < 0.01, "{a:?}");
        assert!((a.center - V3::new(r, r, 0.0)).norm() < 0.01, "{a:?}");
        // Two corners, at the touching points, each shared by the arc and one segment.
        assert_eq!(g.corners.len(), 2);
        for c in &g.corners {
            let [x, y, z] = c.position;
            let at =
                (V3::new(x, y, z) - V3::new(r, 0.0, 0.0)).norm().min((V3::new(x, y, z) - V3::new(0.0, r, 0.0)).norm());
            assert!(at < 0.01, "{:?}", c.position);
            assert_eq!(c.curves.len(), 2);
        }
        // A sharp corner (the same edges run on to the origin, no round) stays one corner.
        let mut sharp: Vec<[f32; 3]> = Vec::new();
        for k in 0..175 {
            let s = k as f64 * step;
            sharp.push([s as f32, j() as f32, j() as f32]);
            sharp.push([j() as f32, s as f32, j() as f32]);
        }
        let g = crease_graph(&sharp, 0.028, &GraphParams::default());
        assert_eq!(g.curves.len(), 2, "{:?}", g.curves.iter().map(|c| c.kind()).collect::<Vec<_>>());
        assert_eq!(g.corners.len(), 1);
        assert!(g.corners[0].position.iter().all(|v| v.abs() < 0.01), "{:?}", g.corners[0].position);
    }

    #[test]
    fn a_short_edge_rounded_at_both_ends_gives_both_rounds() {
        // A U: two sides 0.6 high, 0.35 apart, joined by a bottom edge through two rounds of
        // radius 0.1, so the bottom keeps 0.15 between its touching points; points every 0.004
        // with 0.002 of jitter, at the spacing of 10 000 points. Each round takes a share of the
        // bottom edge's points, and the second must still find the first's lines.
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let mut j = || rng.random_range(-0.002..0.002);
        let (r, w, h, step) = (0.1f64, 0.35f64, 0.6f64, 0.004f64);
        let mut pts: Vec<[f32; 3]> = Vec::new();
        let mut push =
            |x: f64, y: f64, jx: f64, jy: f64, jz: f64| pts.push([(x + jx) as f32, (y + jy) as f32, jz as f32]);
        let line = |a: f64, b: f64| (0..=((b - a) / step).round() as usize).map(move |k| a + k as f64 * step);
        for y in line(r, h) {
            push(0.0, y, j(), j(), j());
            push(w, y, j(), j(), j());
        }
        for x in line(r, w - r) {
            push(x, 0.0, j(), j(), j());
        }
        let quarter = std::f64::consts::FRAC_PI_2;
        let n = (quarter * r / step).round() as usize;
        for k in 1..n {
            let a = quarter * k as f64 / n as f64;
            // Left round about (r, r) from (0, r) to (r, 0); right one mirrored about x = w / 2.
            let (x, y) = (r - r * a.cos(), r - r * a.sin());
            push(x, y, j(), j(), j());
            push(w - x, y, j(), j(), j());
        }
        let g = crease_graph(&pts, 0.028, &GraphParams::default());
        let kinds: Vec<CurveKind> = g.curves.iter().map(|c| c.kind()).collect();
        assert_eq!(kinds.iter().filter(|k| **k == CurveKind::Segment).count(), 3, "{kinds:?}");
        assert_eq!(kinds.iter().filter(|k| **k == CurveKind::Arc).count(), 2, "{kinds:?}");
        // Four corners at the touching points; every round ends at two of them.
        let touch = [[0.0, r], [r, 0.0], [w - r, 0.0], [w, r]];
        assert_eq!(g.corners.len(), 4);
        for c in &g.corners {
            let off = touch.iter().map(|t| ((c.position[0] - t[0]).powi(2) + (c.position[1] - t[1]).powi(2)).sqrt());
            assert!(off.fold(f64::INFINITY, f64::min) < 0.01, "{:?}", c.position);
        }
        for c in g.curves.iter().filter(|c| c.kind() == CurveKind::Arc) {
            assert!(c.ends.iter().all(|e| e.is_some()), "{:?}", c.ends);
        }
    }

    #[test]
    fn a_box_gives_twelve_segments_and_eight_three_way_corners() {
        let pts = box_edges(0.01, 0.002);
        let g = crease_graph(&pts, 0.02, &GraphParams::default());
        assert_eq!(g.curves.len(), 12, "{:?}", g.curves.iter().map(|c| c.kind()).collect::<Vec<_>>());
        assert!(g.curves.iter().all(|c| c.kind() == CurveKind::Segment));
        assert_eq!(g.corners.len(), 8);
        for c in &g.corners {
            assert_eq!(c.curves.len(), 3);
            // At a true corner of the box (every coordinate ±0.5).
            assert!(c.position.iter().all(|x| (x.abs() - 0.5).abs() < 0.01), "{:?}", c.position);
        }
        // Connected curves share their end points exactly.
        for (i, c) in g.curves.iter().enumerate() {
            let SharpCurve::Segment(seg) = &c.curve else { unreachable!() };
            for (s, e) in c.ends.iter().enumerate() {
                let k = e.unwrap_or_else(|| panic!("curve {i} end {s} is open"));
                let p = if s == 0 { seg.a } else { seg.b };
                assert_eq!([p.x, p.y, p.z], g.corners[k].position);
            }
        }
    }

    #[test]
    fn obj_polylines_share_corner_vertices() {
        let g = crease_graph(&box_edges(0.01, 0.0), 0.02, &GraphParams::default());
        let obj = g.to_obj(0.1);
        let lines: Vec<Vec<usize>> = obj
            .lines()
            .filter(|l| l.starts_with("l "))
            .map(|l| l[2..].split(' ').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(lines.len(), 12);
        let mut uses = std::collections::HashMap::new();
        for l in &lines {
            *uses.entry(l[0]).or_insert(0) += 1;
            *uses.entry(*l.last().unwrap()).or_insert(0) += 1;
        }
        // Eight corner vertices, each the end of three polylines.
        assert_eq!(uses.len(), 8);
        assert!(uses.values().all(|&u| u == 3));
    }

    #[test]
    fn the_graph_is_deterministic() {
        let pts = box_edges(0.013, 0.003);
        let a = crease_graph(&pts, 0.02, &GraphParams::default());
        let b = crease_graph(&pts, 0.02, &GraphParams::default());
        assert_eq!(a.to_json().to_string(), b.to_json().to_string());
    }

    #[test]
    fn a_mapped_graph_moves_curves_and_corners_alike() {
        let g = crease_graph(&box_edges(0.01, 0.0), 0.02, &GraphParams::default());
        let m = g.mapped(|x| x * 3.0 + V3::new(1.0, 2.0, 3.0), 3.0);
        for (a, b) in g.curves.iter().zip(&m.curves) {
            let (p, q) = (a.curve.curve().point(0.3), b.curve.curve().point(0.3));
            assert!((p * 3.0 + V3::new(1.0, 2.0, 3.0) - q).norm() < 1e-9);
        }
        assert!((m.corner_radius - 3.0 * g.corner_radius).abs() < 1e-12);
    }
}
