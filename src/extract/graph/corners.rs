//! Creases joined into a graph: broken creases merged, corners at the least-squares meeting
//! point of the crease ends that gather there, T-junctions, rounded corners turned into arcs,
//! and every end snapped onto its corner so that connected curves share their end points
//! exactly.

use nalgebra::{Matrix3, Rotation3, Unit};

use super::fit::{Fit, bspline_with_ends, fit_best, fit_with, param_count};
use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::{CircleArc, EllipseArc, Segment, V3};

/// Ends whose outward directions are within this angle of opposite continue each other.
pub const CONTINUE_DEG: f64 = 30.0;

/// A crease while the graph is built: its fit and its points (indices into the sharp points).
#[derive(Debug, Clone)]
pub(crate) struct Piece {
    pub fit: Fit,
    pub members: Vec<usize>,
}

/// Corner candidates: the meeting point and the curve ends (curve, 0 = start / 1 = end) there.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub position: V3,
    pub ends: Vec<(usize, usize)>,
    /// Curves that pass through the corner without ending there (a T on a free-form crease).
    pub through: Vec<usize>,
}

/// Whether a curve has two ends.
pub(crate) fn is_open(c: &SharpCurve) -> bool {
    !c.curve().is_closed()
}

/// A curve end and its outward unit direction.
pub(crate) fn end_of(c: &SharpCurve, side: usize) -> (V3, V3) {
    let (t, inner) = if side == 0 { (0.0, 0.01) } else { (1.0, 0.99) };
    let (p, q) = (c.curve().point(t), c.curve().point(inner));
    let d = p - q;
    let n = d.norm();
    (p, if n > 0.0 { d / n } else { V3::zeros() })
}

/// Total criterion cost of a set of pieces.
fn cost_of(pieces: &[&Piece]) -> f64 {
    pieces.iter().map(|p| p.fit.cost).sum()
}

/// The points of `a` then `b` in order along the joined crease (a piece's members are in order
/// from its start to its end), `a`'s end `sa` meeting `b`'s end `sb`, with chord-length
/// parameters.
fn joined(a: &Piece, sa: usize, b: &Piece, sb: usize, pts: &[V3]) -> (Vec<usize>, Vec<f64>) {
    let mut idx: Vec<usize> = if sa == 0 { a.members.iter().rev().copied().collect() } else { a.members.clone() };
    if sb == 0 {
        idx.extend(b.members.iter().copied());
    } else {
        idx.extend(b.members.iter().rev().copied());
    }
    let par = chord_params(&idx, pts);
    (idx, par)
}

/// Cumulative chord length of points in order (through a 5-point moving average, so noise
/// across the band does not dominate), normalised to [0, 1].
pub(crate) fn chord_params(idx: &[usize], pts: &[V3]) -> Vec<f64> {
    let n = idx.len();
    let smooth: Vec<V3> = (0..n)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(2), (k + 3).min(n));
            idx[lo..hi].iter().map(|&i| pts[i]).sum::<V3>() / (hi - lo) as f64
        })
        .collect();
    let mut par = Vec::with_capacity(n);
    let mut acc = 0.0;
    for k in 0..n {
        if k > 0 {
            acc += (smooth[k] - smooth[k - 1]).norm();
        }
        par.push(acc);
    }
    let total = acc.max(1e-300);
    par.iter_mut().for_each(|x| *x /= total);
    par
}

/// Least sweep of an arc (radians) that may close on itself along its circle: three quarters
/// of a turn.
const CLOSE_SWEEP: f64 = 1.5 * std::f64::consts::PI;

/// An arc's sweep (0 for other curves).
fn sweep_of(c: &SharpCurve) -> f64 {
    if let SharpCurve::Circle(a) = c { a.sweep } else { 0.0 }
}

/// A point's angle about an arc's circle (from `x_axis` towards `y_axis`) and its distance to
/// the whole circle.
fn on_circle(a: &CircleArc, p: &V3) -> (f64, f64) {
    let w = p - a.center;
    let (u, v) = (w.dot(&a.x_axis), w.dot(&a.y_axis));
    let off = (w - a.x_axis * u - a.y_axis * v).norm();
    (v.atan2(u), (u.hypot(v) - a.radius).hypot(off))
}

/// Whether the end `(q, dq)` of a crease continues the arc `c` beyond its end `side`: `q`
/// within [`RAY_MISS`] of `reach` of the arc's circle, at most `reach` along it past the end,
/// and `dq` (pointing out of that crease) within [`CONTINUE_DEG`] of opposite to the circle's
/// direction there. Straight rays miss a curved crease's continuation: across a gap of 0.08 on
/// a circle of radius 0.12 the two ends' directions are 38° from opposite.
fn continues_along(c: &SharpCurve, side: usize, q: V3, dq: V3, reach: f64) -> bool {
    let SharpCurve::Circle(a) = c else { return false };
    if a.sweep >= std::f64::consts::TAU {
        return false;
    }
    let (angle, off) = on_circle(a, &q);
    if off > RAY_MISS * reach {
        return false;
    }
    let end = if side == 0 { a.start } else { a.start + a.sweep };
    let turn = if side == 0 { end - angle } else { angle - end }.rem_euclid(std::f64::consts::TAU);
    if turn * a.radius > reach || turn > std::f64::consts::TAU - a.sweep {
        return false;
    }
    // The circle's direction at q, continuing away from the arc's end.
    let tangent = (a.y_axis * angle.cos() - a.x_axis * angle.sin()) * if side == 0 { -1.0 } else { 1.0 };
    dq.dot(&tangent) < -CONTINUE_DEG.to_radians().cos()
}

/// Merges creases that one gap or one mis-cut broke in two, and closes creases whose two ends
/// meet, wherever the criterion prefers one curve to two (or a closed curve to an open one).
pub(crate) fn merge_broken(mut pieces: Vec<Piece>, pts: &[V3], sigma: f64, reach: f64) -> Vec<Piece> {
    let cos_cont = CONTINUE_DEG.to_radians().cos();
    // Pairs already tried and refused, by the identity of their members (a piece's first and
    // last member and count), so that each pair is fitted once.
    type Key = (usize, usize, usize);
    let key = |p: &Piece| -> Key { (p.members[0], p.members[p.members.len() - 1], p.members.len()) };
    let mut refused: std::collections::HashSet<(Key, usize, Key, usize)> = Default::default();
    loop {
        let mut cands: Vec<(f64, usize, usize, usize, usize)> = Vec::new();
        for a in 0..pieces.len() {
            if !is_open(&pieces[a].fit.curve) {
                continue;
            }
            for sa in 0..2 {
                let (pa, da) = end_of(&pieces[a].fit.curve, sa);
                for (b, pb_piece) in pieces.iter().enumerate().skip(a) {
                    if !is_open(&pb_piece.fit.curve) {
                        continue;
                    }
                    for sb in 0..2 {
                        if a == b && sb <= sa {
                            continue;
                        }
                        let (pb, db) = end_of(&pb_piece.fit.curve, sb);
                        let d = (pa - pb).norm();
                        // Facing each other across the gap, not back to back (both ends of a
                        // short segment are near and opposite too).
                        let facing = (pb - pa).dot(&da) >= -1e-9 && (pa - pb).dot(&db) >= -1e-9;
                        let straight = facing && da.dot(&db) < -cos_cont;
                        // One arc closing on itself only when it goes most of the way round:
                        // its own far end always lies on its circle, and a fillet's quarter
                        // turn is no rim.
                        let curved = || {
                            (a != b || sweep_of(&pieces[a].fit.curve) >= CLOSE_SWEEP)
                                && (continues_along(&pieces[a].fit.curve, sa, pb, db, reach)
                                    || continues_along(&pb_piece.fit.curve, sb, pa, da, reach))
                        };
                        if d <= reach && (straight || curved()) {
                            cands.push((d, a, sa, b, sb));
                        }
                    }
                }
            }
        }
        cands.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2, x.3, x.4).cmp(&(y.1, y.2, y.3, y.4))));
        let mut done = false;
        for (_, a, sa, b, sb) in cands {
            let tried = (key(&pieces[a]), sa, key(&pieces[b]), sb);
            if !refused.insert(tried) {
                continue;
            }
            if a == b {
                // Both ends of one crease: try it closed.
                let q: Vec<V3> = pieces[a].members.iter().map(|&i| pts[i]).collect();
                let (c, x, y, _) = super::fit::principal(&q);
                let mut by: Vec<(f64, usize)> = pieces[a]
                    .members
                    .iter()
                    .map(|&i| {
                        let w = pts[i] - c;
                        (w.dot(&y).atan2(w.dot(&x)).rem_euclid(std::f64::consts::TAU), i)
                    })
                    .collect();
                by.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
                let q: Vec<V3> = by.iter().map(|x| pts[x.1]).collect();
                let par: Vec<f64> = by.iter().map(|x| x.0 / std::f64::consts::TAU).collect();
                if let Some(f) = fit_best(&q, &par, true, sigma)
                    && f.cost <= pieces[a].fit.cost
                {
                    pieces[a] = Piece { fit: f, members: by.iter().map(|x| x.1).collect() };
                    done = true;
                    break;
                }
                continue;
            }
            let (idx, par) = joined(&pieces[a], sa, &pieces[b], sb, pts);
            let q: Vec<V3> = idx.iter().map(|&i| pts[i]).collect();
            // A free-form union only where a part is free-form already.
            let free = [&pieces[a], &pieces[b]].iter().any(|p| matches!(p.fit.curve, SharpCurve::BSpline(_)));
            if let Some(f) = fit_with(&q, &par, false, sigma, free)
                && f.cost <= cost_of(&[&pieces[a], &pieces[b]])
            {
                pieces[a] = Piece { fit: f, members: idx };
                pieces.remove(b);
                done = true;
                break;
            }
        }
        if !done {
            return pieces;
        }
    }
}

/// The point minimising the squared distances to the lines through each end along its
/// direction, plus `mu` times the squared distances to the ends (which keeps nearly parallel
/// lines well posed: their meeting point is then between the ends).
pub(crate) fn meeting_point(ends: &[(V3, V3)], mu: f64) -> V3 {
    let mut a = Matrix3::zeros();
    let mut b = V3::zeros();
    for (p, d) in ends {
        let proj = Matrix3::identity() - d * d.transpose() + Matrix3::identity() * mu;
        a += proj;
        b += proj * p;
    }
    let mean = ends.iter().map(|e| e.0).sum::<V3>() / ends.len().max(1) as f64;
    a.lu().solve(&b).filter(|x| x.iter().all(|c| c.is_finite())).unwrap_or(mean)
}

/// Weight of the ends themselves in [`meeting_point`].
const MU: f64 = 0.02;

/// Whether the crease end `(e, d)` can end at the corner `x`: within [`RAY_MISS`] of `reach` of
/// it; or within `reach` with its ray passing within that of it; or pointing at it from within
/// twice `reach` (an acute corner's junction zone is long); and in each case not past it by
/// more than that (an end runs towards its corner, never away from it).
fn reaches(end: &(V3, V3), x: &V3, reach: f64) -> bool {
    let (e, d) = end;
    let w = x - e;
    let along = w.dot(d);
    let side = (w - d * along).norm();
    let aimed = w.norm() <= 2.0 * reach && along > 0.0 && side <= RAY_MISS * reach;
    let near = w.norm() <= RAY_MISS * reach || (w.norm() <= reach && side <= RAY_MISS * reach);
    along >= -RAY_MISS * reach && (near || aimed)
}

/// Corners where two or more crease ends meet, agglomerated best pair first: two ends of
/// different curves within twice `reach` pair when the meeting point of their rays is one both
/// [`reaches`], ranked
/// by how far that point is from the farther end; two groups join only when every end of both
/// reaches the meeting point of all, and no curve comes twice. Proximity alone would chain the
/// two corners of a short edge (a chamfer between two long edges) into one, since all four ends
/// are within the corner radius; the rays keep them apart, because each of the short edge's
/// ends points away from the other corner.
pub(crate) fn cluster_corners(pieces: &[Piece], reach: f64) -> Vec<Node> {
    let ends: Vec<(usize, usize)> =
        (0..pieces.len()).filter(|&c| is_open(&pieces[c].fit.curve)).flat_map(|c| [(c, 0), (c, 1)]).collect();
    let geo: Vec<(V3, V3)> = ends.iter().map(|&(c, s)| end_of(&pieces[c].fit.curve, s)).collect();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..ends.len() {
        for j in i + 1..ends.len() {
            if ends[i].0 == ends[j].0 || (geo[i].0 - geo[j].0).norm() > 2.0 * reach {
                continue;
            }
            let x = meeting_point(&[geo[i], geo[j]], MU);
            if reaches(&geo[i], &x, reach) && reaches(&geo[j], &x, reach) {
                pairs.push(((x - geo[i].0).norm().max((x - geo[j].0).norm()), i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut group: Vec<usize> = (0..ends.len()).collect();
    let mut members: Vec<Vec<usize>> = (0..ends.len()).map(|i| vec![i]).collect();
    for (_, i, j) in pairs {
        let (gi, gj) = (group[i], group[j]);
        if gi == gj {
            continue;
        }
        let merged: Vec<usize> = members[gi].iter().chain(&members[gj]).copied().collect();
        let mut curves: Vec<usize> = merged.iter().map(|&k| ends[k].0).collect();
        curves.sort_unstable();
        if curves.windows(2).any(|w| w[0] == w[1]) {
            continue;
        }
        let x = meeting_point(&merged.iter().map(|&k| geo[k]).collect::<Vec<_>>(), MU);
        if !merged.iter().all(|&k| reaches(&geo[k], &x, reach)) {
            continue;
        }
        for &k in &members[gj] {
            group[k] = gi;
        }
        members[gj].clear();
        members[gi] = merged;
    }
    let mut nodes = Vec::new();
    for mut g in members.into_iter().filter(|g| g.len() >= 2) {
        g.sort_unstable();
        let x = meeting_point(&g.iter().map(|&i| geo[i]).collect::<Vec<_>>(), MU);
        // Two creases continuing each other (a line running into an arc): the join is where
        // they touch, which the fits fix far better than the ends do.
        let x = match g[..] {
            [i, j] if geo[i].1.dot(&geo[j].1) < -CONTINUE_DEG.to_radians().cos() => {
                super::fit::tangent_point(&pieces[ends[i].0].fit.curve, &pieces[ends[j].0].fit.curve, x)
                    .filter(|t| (t - x).norm() <= reach)
                    .unwrap_or(x)
            }
            _ => x,
        };
        nodes.push(Node { position: x, ends: g.iter().map(|&i| ends[i]).collect(), through: Vec::new() });
    }
    nodes
}

/// How close (relative to the corner radius) an end's ray must pass a corner for the end to
/// reach it, and how far past it the end may stop.
pub const RAY_MISS: f64 = 0.25;

/// Drops pieces shorter than `reach` whose two ends are within `reach` of other pieces' ends
/// on both sides: the debris of a junction zone, not a crease.
pub(crate) fn drop_debris(pieces: Vec<Piece>, reach: f64) -> Vec<Piece> {
    let ends: Vec<[V3; 2]> = pieces.iter().map(|p| [end_of(&p.fit.curve, 0).0, end_of(&p.fit.curve, 1).0]).collect();
    let keep: Vec<bool> = (0..pieces.len())
        .map(|c| {
            let p = &pieces[c].fit.curve;
            if !is_open(p) || p.curve().length() >= reach {
                return true;
            }
            let near = |x: &V3| {
                (0..pieces.len())
                    .any(|o| o != c && is_open(&pieces[o].fit.curve) && ends[o].iter().any(|e| (e - x).norm() <= reach))
            };
            !(near(&ends[c][0]) && near(&ends[c][1]))
        })
        .collect();
    pieces.into_iter().zip(keep).filter(|(_, k)| *k).map(|(p, _)| p).collect()
}

/// How far ahead (in corner radii) an open end may reach a corner it points at.
pub const AIM_REACH: f64 = 4.0;

/// Open ends that point at a corner that other creases made (the corner within [`AIM_REACH`]
/// corner radii ahead, missed by at most [`RAY_MISS`] of the radius sideways) join it: where a
/// detector leaves part of a crease near a corner unlabelled, the crease still ends there.
pub(crate) fn attach_aimed(pieces: &[Piece], nodes: &mut [Node], reach: f64) {
    let taken: std::collections::HashSet<(usize, usize)> = nodes.iter().flat_map(|n| n.ends.clone()).collect();
    for (c, p) in pieces.iter().enumerate() {
        if !is_open(&p.fit.curve) {
            continue;
        }
        for side in 0..2 {
            if taken.contains(&(c, side)) {
                continue;
            }
            let (e, d) = end_of(&p.fit.curve, side);
            let mut best: Option<(f64, usize)> = None;
            for (k, n) in nodes.iter().enumerate() {
                if n.ends.iter().any(|x| x.0 == c) || n.through.contains(&c) {
                    continue;
                }
                let w = n.position - e;
                let along = w.dot(&d);
                let side_miss = (w - d * along).norm();
                if along > 0.0
                    && along <= AIM_REACH * reach
                    && side_miss <= RAY_MISS * reach
                    && best.is_none_or(|b| along < b.0)
                {
                    best = Some((along, k));
                }
            }
            if let Some((_, k)) = best {
                nodes[k].ends.push((c, side));
            }
        }
    }
}

/// T-junctions: an end that no corner took, within `reach` of another crease's interior (at
/// least `reach` from its ends). The corner is the point of that crease nearest the end's own
/// line; segments and arcs are split there (a B-rep edge ends where another meets it), a
/// free-form crease passes through.
pub(crate) fn t_junctions(pieces: &mut Vec<Piece>, nodes: &mut Vec<Node>, pts: &[V3], reach: f64, sigma: f64) {
    let mut taken: std::collections::HashSet<(usize, usize)> = nodes.iter().flat_map(|n| n.ends.clone()).collect();
    let mut c = 0;
    while c < pieces.len() {
        for side in 0..2 {
            if !is_open(&pieces[c].fit.curve) || taken.contains(&(c, side)) {
                continue;
            }
            let (e, d) = end_of(&pieces[c].fit.curve, side);
            let mut best: Option<(f64, usize, V3, f64)> = None;
            for (o, other) in pieces.iter().enumerate() {
                if o == c {
                    continue;
                }
                // The point of `other` nearest the end's line, by alternating projections.
                let mut x = other.fit.curve.closest(&e);
                for _ in 0..4 {
                    let s = (x.point - e).dot(&d).max(0.0);
                    x = other.fit.curve.closest(&(e + d * s));
                }
                let dist = (x.point - e).norm();
                let near_end = is_open(&other.fit.curve)
                    && (0..2).any(|s| (end_of(&other.fit.curve, s).0 - x.point).norm() < reach);
                if dist <= reach && !near_end && best.as_ref().is_none_or(|b| dist < b.0) {
                    best = Some((dist, o, x.point, x.t));
                }
            }
            let Some((_, o, x, t)) = best else { continue };
            taken.insert((c, side));
            match split(&pieces[o], t, x, pts, sigma) {
                Some((first, second)) => {
                    // `o` keeps its first part (its end 1 now at x); the second part is new.
                    let new_id = pieces.len();
                    pieces[o] = first;
                    pieces.push(second);
                    for n in nodes.iter_mut() {
                        for end in n.ends.iter_mut() {
                            if *end == (o, 1) {
                                *end = (new_id, 1);
                            }
                        }
                    }
                    if taken.remove(&(o, 1)) {
                        taken.insert((new_id, 1));
                    }
                    taken.insert((o, 1));
                    taken.insert((new_id, 0));
                    nodes.push(Node { position: x, ends: vec![(c, side), (o, 1), (new_id, 0)], through: Vec::new() });
                }
                None => nodes.push(Node { position: x, ends: vec![(c, side)], through: vec![o] }),
            }
        }
        c += 1;
    }
}

/// Fewest points on a round between two segments for it to replace their corner.
pub const ROUND_MIN_POINTS: usize = 4;
/// Tangent lengths tried for a round (evenly up to the longest allowed).
const ROUND_STEPS: usize = 48;
/// Parameters a round counts in the criterion against its corner's none: its radius, and the
/// arc and the second corner it adds (with one, noise on learned points buys rounds that match
/// nothing: on the first 50 models of each test split the learned curve precision fell 0.7 and
/// 1.6 points, where three raise it 0.2 and 0.2; on all 200, three lower it 0.5 on the
/// extruded split and raise it 0.2 on the B-rep split).
const ROUND_PARAMS: usize = 3;

/// Fits of a round, each after refitting the segments without its points.
pub const ROUND_PASSES: usize = 3;

/// A corner round: two rays from `corner` along `u1` and `u2` joined by the arc of radius
/// `t · tan(φ/2)` that touches each `t` from the corner (`t = 0`: the sharp corner itself).
struct Round {
    corner: V3,
    u1: V3,
    u2: V3,
    normal: V3,
    bisector: V3,
    half: f64,
}

impl Round {
    /// The round of the corner at `corner` between the rays along unit `u1` and `u2`; `None`
    /// unless they open by 30–150° (straighter joins and hairpins are no fillet's).
    fn new(corner: V3, u1: V3, u2: V3) -> Option<Round> {
        let phi = u1.dot(&u2).clamp(-1.0, 1.0).acos();
        let normal = u1.cross(&u2).try_normalize(1e-9)?;
        let bisector = (u1 + u2).try_normalize(1e-9)?;
        (30f64.to_radians()..=150f64.to_radians()).contains(&phi).then_some(Round {
            corner,
            u1,
            u2,
            normal,
            bisector,
            half: 0.5 * phi,
        })
    }

    /// The arc of tangent length `t`, from its touching point on the first ray to the one on
    /// the second.
    fn arc(&self, t: f64) -> Option<CircleArc> {
        let r = t * self.half.tan();
        let center = self.corner + self.bisector * (t / self.half.cos());
        let (t1, t2) = (self.corner + self.u1 * t, self.corner + self.u2 * t);
        let x_axis = (t1 - center).try_normalize(1e-12)?;
        let y_axis = ((t2 - center) - x_axis * (t2 - center).dot(&x_axis)).try_normalize(1e-12)?;
        let sweep = std::f64::consts::PI - 2.0 * self.half;
        (r > 0.0).then_some(CircleArc { center, radius: r, x_axis, y_axis, start: 0.0, sweep })
    }

    /// Distance of `p` to the round with tangent length `t`, and whether the arc is nearest.
    fn distance(&self, p: &V3, t: f64) -> (f64, bool) {
        let w = p - self.corner;
        let ray = |u: &V3| (w - u * w.dot(u).max(t)).norm();
        let rays = ray(&self.u1).min(ray(&self.u2));
        if t <= 0.0 {
            return (rays, false);
        }
        let r = t * self.half.tan();
        let c = self.corner + self.bisector * (t / self.half.cos());
        let v = p - c;
        let h = v.dot(&self.normal);
        let inplane = v - self.normal * h;
        let rho = inplane.norm();
        // The arc: the directions from its centre within (π − φ)/2 of the one back to the corner.
        let spread = std::f64::consts::FRAC_PI_2 - self.half;
        if rho > 0.0 && inplane.dot(&-self.bisector) >= rho * spread.cos() {
            let d = (h * h + (rho - r) * (rho - r)).sqrt();
            if d < rays {
                return (d, true);
            }
        }
        (rays, false)
    }
}

/// Two segments meeting at a corner whose leftover points lie on a round between them (a
/// fillet, or a profile's rounded corner): the corner becomes an arc touching both segments,
/// with a corner at each touching point. A round whose radius is comparable with the
/// neighbourhoods holds two directions in each of them, so its points are junction points
/// that no chain takes, and the segments, run on to their virtual corner, miss both it and
/// their own true ends. The round's tangent length is the best of [`ROUND_STEPS`] by least
/// squares over the points near the corner (leftover and the segments' own), over
/// [`ROUND_PASSES`] passes, each after the first on segments refitted without the round's
/// points (points of the round that a segment took pull its line, and so the corner, towards
/// the round); the arc is rebuilt on the last refit. It replaces the corner only where, on the
/// last pass, it explains those points better than the corner by the fit criterion, point by
/// point ([`ROUND_PARAMS`] parameters more), with at least [`ROUND_MIN_POINTS`] points on it
/// in three of its four quarters.
pub(crate) fn round_corners(pieces: &mut Vec<Piece>, nodes: &mut Vec<Node>, pts: &[V3], sigma: f64, reach: f64) {
    let mut taken = vec![false; pts.len()];
    for p in pieces.iter() {
        for &i in &p.members {
            taken[i] = true;
        }
    }
    let leftover: Vec<usize> = (0..pts.len()).filter(|&i| !taken[i]).collect();
    let cap = 3.0 * sigma;
    for k in 0..nodes.len() {
        let (c1, s1, c2, s2) = match (&nodes[k].ends[..], nodes[k].through.is_empty()) {
            (&[(c1, s1), (c2, s2)], true) if c1 != c2 => (c1, s1, c2, s2),
            _ => continue,
        };
        let (SharpCurve::Segment(a), SharpCurve::Segment(b)) = (&pieces[c1].fit.curve, &pieces[c2].fit.curve) else {
            continue;
        };
        let far = |s: &Segment, side: usize| if side == 0 { s.b } else { s.a };
        let (f1, f2) = (far(a, s1), far(b, s2));
        let mut corner = nodes[k].position;
        let (Some(mut u1), Some(mut u2)) = ((f1 - corner).try_normalize(1e-12), (f2 - corner).try_normalize(1e-12))
        else {
            continue;
        };
        let free: Vec<usize> =
            leftover.iter().copied().filter(|&i| !taken[i] && (pts[i] - corner).norm() <= 2.0 * reach).collect();
        let mut choice: Option<(f64, [Segment; 2])> = None;
        for pass in 0..ROUND_PASSES {
            let Some(round) = Round::new(corner, u1, u2) else { break };
            let t_max = (2.0 * reach).min(0.7 * (f1 - corner).norm()).min(0.7 * (f2 - corner).norm());
            let within = |i: &usize| (pts[*i] - corner).norm() <= t_max;
            let own = pieces[c1].members.iter().chain(&pieces[c2].members);
            let near: Vec<usize> = free.iter().chain(own).copied().filter(within).collect();
            if near.len() < ROUND_MIN_POINTS || t_max <= 0.0 {
                break;
            }
            let n = near.len();
            let energy = |t: f64| near.iter().map(|&i| round.distance(&pts[i], t).0.min(cap).powi(2)).sum::<f64>();
            // The criterion point by point, each distance floored at the noise: the many points
            // along the two segments, which both explain, weigh nothing either way, where in
            // one root-mean-square they would hide the few that only the round explains.
            let score = |t: f64, params: usize| {
                let e: f64 = near.iter().map(|&i| round.distance(&pts[i], t).0.clamp(sigma, cap).powi(2).ln()).sum();
                e + params as f64 * (n as f64).ln()
            };
            // The least squares place the round; the criterion judges it.
            let (t, _) = (1..=ROUND_STEPS)
                .map(|j| t_max * j as f64 / ROUND_STEPS as f64)
                .map(|t| (t, energy(t)))
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            let (sharp, best) = (score(0.0, 0), score(t, ROUND_PARAMS));
            // Judged on the last pass only: the first lines, fitted with the round's points,
            // place the corner wrong, and the round with them.
            if pass + 1 == ROUND_PASSES && best >= sharp {
                break;
            }
            // Each segment refitted on its points beyond its touching point.
            let refit = |c: usize, u: &V3| -> Option<Segment> {
                let q: Vec<V3> =
                    pieces[c].members.iter().map(|&i| pts[i]).filter(|p| (p - corner).dot(u) >= t).collect();
                if q.len() < 3 {
                    return None;
                }
                let s = super::fit::fit_segment(&q)?;
                // From the corner outwards.
                Some(if (s.b - s.a).dot(u) < 0.0 { Segment { a: s.b, b: s.a } } else { s })
            };
            let (Some(l1), Some(l2)) = (refit(c1, &u1), refit(c2, &u2)) else { break };
            let lines = [
                if s1 == 0 { l1 } else { Segment { a: l1.b, b: l1.a } },
                if s2 == 0 { l2 } else { Segment { a: l2.b, b: l2.a } },
            ];
            if pass + 1 == ROUND_PASSES {
                choice = Some((t, lines));
            } else {
                (corner, u1, u2) = corner_of(&lines, [s1, s2], [f1, f2]);
            }
        }
        // The round again from the last lines, so that it touches them exactly.
        let Some((t, lines)) = choice else { continue };
        let (corner, v1, v2) = corner_of(&lines, [s1, s2], [f1, f2]);
        let Some(round) = Round::new(corner, v1, v2) else {
            continue;
        };
        let Some(arc) = round.arc(t) else { continue };
        let angle = |p: &V3| (p - arc.center).dot(&arc.y_axis).atan2((p - arc.center).dot(&arc.x_axis));
        // The arc's points: the leftover points nearest its arc within the cap, and the
        // segments' own points between their touching point and the corner that are; the
        // segments' others there are left to the leftover step.
        let near_arc = |i: &usize| matches!(round.distance(&pts[*i], t), (d, true) if d <= cap);
        let on_arc: Vec<usize> = free.iter().copied().filter(near_arc).collect();
        let (mut m1, mut m2, mut arc_members) = (Vec::new(), Vec::new(), on_arc.clone());
        for (c, u, m) in [(c1, round.u1, &mut m1), (c2, round.u2, &mut m2)] {
            for &i in &pieces[c].members {
                if (pts[i] - round.corner).dot(&u) >= t {
                    m.push(i);
                } else if near_arc(&i) {
                    arc_members.push(i);
                }
            }
        }
        // Spread along it: points in at least three of its four quarters.
        let mut quarters = [false; 4];
        for &i in &arc_members {
            quarters[((angle(&pts[i]) / arc.sweep * 4.0).floor().clamp(0.0, 3.0)) as usize] = true;
        }
        let spread = quarters.iter().filter(|q| **q).count();
        if arc_members.len() < ROUND_MIN_POINTS || spread < 3 || m1.len() < 3 || m2.len() < 3 {
            continue;
        }
        arc_members.sort_by(|&i, &j| angle(&pts[i]).total_cmp(&angle(&pts[j])));
        for &i in &on_arc {
            taken[i] = true;
        }
        for (c, m, l) in [(c1, m1, lines[0]), (c2, m2, lines[1])] {
            pieces[c] = piece(SharpCurve::Segment(l), m, pts, sigma);
        }
        let curve = SharpCurve::Circle(arc);
        let (t1, t2) = (curve.curve().point(0.0), curve.curve().point(1.0));
        let id = pieces.len();
        pieces.push(piece(curve, arc_members, pts, sigma));
        nodes[k] = Node { position: t1, ends: vec![(c1, s1), (id, 0)], through: Vec::new() };
        nodes.push(Node { position: t2, ends: vec![(id, 1), (c2, s2)], through: Vec::new() });
    }
}

/// The meeting point of two segments' lines, ending there at `sides`, and each line's unit
/// direction from it towards its segment's far end in `far`.
fn corner_of(lines: &[Segment; 2], sides: [usize; 2], far: [V3; 2]) -> (V3, V3, V3) {
    let end = |k: usize| end_of(&SharpCurve::Segment(lines[k]), sides[k]);
    let corner = meeting_point(&[end(0), end(1)], MU);
    (corner, outward(&lines[0], far[0] - corner), outward(&lines[1], far[1] - corner))
}

/// The unit direction of segment `l`, pointing the way of `towards` (zero when degenerate, which
/// [`Round::new`] rejects).
fn outward(l: &Segment, towards: V3) -> V3 {
    let d = (l.b - l.a).try_normalize(1e-12).unwrap_or_else(V3::zeros);
    if d.dot(&towards) < 0.0 { -d } else { d }
}

/// A piece of `curve` and its points, with their fit measures.
fn piece(curve: SharpCurve, members: Vec<usize>, pts: &[V3], sigma: f64) -> Piece {
    let q: Vec<V3> = members.iter().map(|&i| pts[i]).collect();
    let rms = super::fit::rms_of(&curve, &q);
    let cost = super::fit::cost(q.len(), rms, sigma, param_count(&curve));
    Piece { fit: Fit { curve, rms, cost }, members }
}

/// A segment, arc or elliptic arc cut at parameter `t` (point `x`) into two, each keeping the
/// points on its side; `None` for other curves or when a side would keep fewer than 3 points.
fn split(p: &Piece, t: f64, x: V3, pts: &[V3], sigma: f64) -> Option<(Piece, Piece)> {
    let (c1, c2) = match &p.fit.curve {
        SharpCurve::Segment(s) => {
            (SharpCurve::Segment(Segment { a: s.a, b: x }), SharpCurve::Segment(Segment { a: x, b: s.b }))
        }
        SharpCurve::Circle(c) if c.sweep < std::f64::consts::TAU => {
            let cut = c.sweep * t;
            (
                SharpCurve::Circle(CircleArc { sweep: cut, ..*c }),
                SharpCurve::Circle(CircleArc { start: c.start + cut, sweep: c.sweep - cut, ..*c }),
            )
        }
        SharpCurve::Ellipse(e) if e.sweep < std::f64::consts::TAU => {
            // The split angle of the point itself (eccentric anomaly), not the arc-length share.
            let w = x - e.center;
            let th = (w.dot(&e.y_axis) / e.b).atan2(w.dot(&e.x_axis) / e.a);
            let mut cut = th - e.start;
            cut = cut.rem_euclid(std::f64::consts::TAU);
            if cut <= 0.0 || cut >= e.sweep {
                return None;
            }
            (
                SharpCurve::Ellipse(EllipseArc { sweep: cut, ..*e }),
                SharpCurve::Ellipse(EllipseArc { start: e.start + cut, sweep: e.sweep - cut, ..*e }),
            )
        }
        _ => return None,
    };
    let (mut m1, mut m2) = (Vec::new(), Vec::new());
    for &i in &p.members {
        if p.fit.curve.closest(&pts[i]).t <= t { m1.push(i) } else { m2.push(i) }
    }
    if m1.len() < 3 || m2.len() < 3 {
        return None;
    }
    Some((piece(c1, m1, pts, sigma), piece(c2, m2, pts, sigma)))
}

/// The similarity (rotation, uniform scale, translation) taking `p0 → q0` and `p1 → q1` with
/// the least rotation; a translation when `p0` and `p1` (nearly) coincide.
fn similarity(p0: V3, p1: V3, q0: V3, q1: V3) -> impl Fn(V3) -> V3 + Copy {
    let (u, w) = (p1 - p0, q1 - q0);
    let (lu, lw) = (u.norm(), w.norm());
    let (s, rot) = if lu > 1e-9 && lw > 1e-9 {
        let r = Rotation3::rotation_between(&u, &w).unwrap_or_else(|| {
            // Opposite vectors: half a turn about any perpendicular.
            let axis = if u.x.abs() < 0.9 { u.cross(&V3::x()) } else { u.cross(&V3::y()) };
            Rotation3::from_axis_angle(&Unit::new_normalize(axis), std::f64::consts::PI)
        });
        (lw / lu, r)
    } else {
        (1.0, Rotation3::identity())
    };
    move |x: V3| q0 + rot * (x - p0) * s
}

/// How far (along the curve) an open end runs on over the points that no crease took: along
/// the end's own line or circle, within `tol` of it, with no gap along it over `gap`, by at
/// most `cap`; 0 for other curve types. A chain ends where a corner's junction zone starts, and
/// where the other creases of that corner were not found, nothing else takes the end to where
/// its points end.
fn run_on(c: &SharpCurve, side: usize, free: &[V3], tol: f64, gap: f64, cap: f64) -> f64 {
    // Distances along the end's continuation of the free points near it, ascending.
    let mut along: Vec<f64> = match c {
        SharpCurve::Segment(s) => {
            let (e, o) = if side == 0 { (s.a, s.b) } else { (s.b, s.a) };
            let Some(u) = (e - o).try_normalize(0.0) else { return 0.0 };
            free.iter()
                .filter_map(|p| {
                    let t = (p - e).dot(&u);
                    (t > 0.0 && t <= cap && (p - e - u * t).norm() <= tol).then_some(t)
                })
                .collect()
        }
        SharpCurve::Circle(a) if a.sweep < std::f64::consts::TAU => {
            let end = if side == 0 { a.start } else { a.start + a.sweep };
            // Half the angle the arc leaves open, so that its two ends never run into each other.
            let room = 0.5 * (std::f64::consts::TAU - a.sweep) * a.radius;
            free.iter()
                .filter_map(|p| {
                    let (angle, off) = on_circle(a, p);
                    let turn = if side == 0 { end - angle } else { angle - end };
                    let t = turn.rem_euclid(std::f64::consts::TAU) * a.radius;
                    (t > 0.0 && t <= cap.min(room) && off <= tol).then_some(t)
                })
                .collect()
        }
        _ => return 0.0,
    };
    along.sort_by(f64::total_cmp);
    let mut last = 0.0;
    for t in along {
        if t - last > gap {
            break;
        }
        last = t;
    }
    last
}

/// A segment or arc lengthened by `by[0]` before its start and `by[1]` past its end (along
/// the curve); other types unchanged.
fn lengthened(c: &SharpCurve, by: [f64; 2]) -> SharpCurve {
    match c {
        SharpCurve::Segment(s) => match (s.b - s.a).try_normalize(0.0) {
            Some(u) => SharpCurve::Segment(Segment { a: s.a - u * by[0], b: s.b + u * by[1] }),
            None => c.clone(),
        },
        SharpCurve::Circle(a) if a.radius > 0.0 => SharpCurve::Circle(CircleArc {
            start: a.start - by[0] / a.radius,
            sweep: a.sweep + (by[0] + by[1]) / a.radius,
            ..*a
        }),
        _ => c.clone(),
    }
}

/// Every open end of a segment or arc run on over the free points ahead of it ([`run_on`]),
/// both ends measured on the curve as it was.
pub(crate) fn run_on_open_ends(pieces: &mut [Piece], open: &[[bool; 2]], free: &[V3], tol: f64, gap: f64, cap: f64) {
    for (p, o) in pieces.iter_mut().zip(open) {
        let by = [0, 1].map(|side| if o[side] { run_on(&p.fit.curve, side, free, tol, gap, cap) } else { 0.0 });
        if by != [0.0, 0.0] {
            p.fit.curve = lengthened(&p.fit.curve, by);
        }
    }
}

/// The curve with its ends moved exactly onto `targets` (`None`: the end stays): segments take
/// the targets as ends; a clamped B-spline, as end poles; arcs and elliptic arcs move by the
/// similarity that takes their ends to the targets (a free end stays where it is), which keeps
/// them arcs and ellipses.
pub(crate) fn snapped(c: &SharpCurve, targets: [Option<V3>; 2]) -> SharpCurve {
    if targets == [None, None] {
        return c.clone();
    }
    let (e0, e1) = (c.curve().point(0.0), c.curve().point(1.0));
    let (q0, q1) = (targets[0].unwrap_or(e0), targets[1].unwrap_or(e1));
    match c {
        SharpCurve::Segment(_) => SharpCurve::Segment(Segment { a: q0, b: q1 }),
        SharpCurve::BSpline(b) => bspline_with_ends(b, targets[0], targets[1]).map_or(c.clone(), SharpCurve::BSpline),
        SharpCurve::Circle(a) => {
            let f = similarity(e0, e1, q0, q1);
            let (p0, s) = (f(a.center), (f(a.center + a.x_axis) - f(a.center)).norm());
            let x = (f(a.center + a.x_axis) - p0) / s;
            let y = (f(a.center + a.y_axis) - p0) / s;
            SharpCurve::Circle(CircleArc { center: p0, radius: a.radius * s, x_axis: x, y_axis: y, ..*a })
        }
        SharpCurve::Ellipse(e) => {
            let f = similarity(e0, e1, q0, q1);
            let (p0, s) = (f(e.center), (f(e.center + e.x_axis) - f(e.center)).norm());
            let x = (f(e.center + e.x_axis) - p0) / s;
            let y = (f(e.center + e.y_axis) - p0) / s;
            SharpCurve::Ellipse(EllipseArc { center: p0, a: e.a * s, b: e.b * s, x_axis: x, y_axis: y, ..*e })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_runs_on_over_the_points_ahead_of_its_ends_only() {
        // An arc of radius 0.5 over angles [0, 1]; free points on its circle over [1, 1.1]
        // every 0.005 rad (0.0025 apart), then a gap of 0.1 rad (0.05, over the 0.025 allowed),
        // then more points; points off the circle by 0.01 before its start. The end runs on by
        // 0.1 rad (0.05 along the arc) to 1.1, the start stays.
        let arc =
            CircleArc { center: V3::zeros(), radius: 0.5, x_axis: V3::x(), y_axis: V3::y(), start: 0.0, sweep: 1.0 };
        let at = |a: f64, r: f64| V3::new(r * a.cos(), r * a.sin(), 0.0);
        let mut free: Vec<V3> = (1..=20).map(|k| at(1.0 + 0.005 * k as f64, 0.5)).collect();
        free.extend((0..10).map(|k| at(1.2 + 0.005 * k as f64, 0.5)));
        free.extend((1..=10).map(|k| at(-0.005 * k as f64, 0.51)));
        let c = SharpCurve::Circle(arc);
        assert!((run_on(&c, 1, &free, 0.002, 0.025, 0.2) - 0.05).abs() < 1e-9);
        assert_eq!(run_on(&c, 0, &free, 0.002, 0.025, 0.2), 0.0);
        // Within a looser tolerance the start runs on too, by 0.05 rad (0.025 along the arc).
        let back = run_on(&c, 0, &free, 0.02, 0.025, 0.2);
        assert!((back - 0.025).abs() < 1e-9, "{back}");
        let SharpCurve::Circle(both) = lengthened(&c, [back, 0.05]) else { panic!() };
        assert!((both.start + 0.05).abs() < 1e-9 && (both.sweep - 1.15).abs() < 1e-9, "{both:?}");
    }

    #[test]
    fn three_edges_of_a_box_corner_meet_at_the_corner() {
        // Lines along x, y and z from the origin, each seen from 0.05 onwards (the junction
        // zone is not part of any crease): their directions point back at the origin.
        let ends = [
            (V3::new(0.05, 0.0, 0.0), -V3::x()),
            (V3::new(0.0, 0.06, 0.0), -V3::y()),
            (V3::new(0.0, 0.0, 0.04), -V3::z()),
        ];
        let x = meeting_point(&ends, MU);
        assert!(x.norm() < 0.002, "{x:?}");
    }

    #[test]
    fn a_snapped_arc_ends_exactly_on_its_targets_and_stays_round() {
        let a = CircleArc {
            center: V3::new(0.0, 0.0, 0.0),
            radius: 0.5,
            x_axis: V3::x(),
            y_axis: V3::y(),
            start: 0.0,
            sweep: std::f64::consts::FRAC_PI_2,
        };
        let (t0, t1) = (V3::new(0.51, 0.01, 0.0), V3::new(-0.01, 0.49, 0.005));
        let s = snapped(&SharpCurve::Circle(a), [Some(t0), Some(t1)]);
        assert!((s.curve().point(0.0) - t0).norm() < 1e-12);
        assert!((s.curve().point(1.0) - t1).norm() < 1e-12);
        let SharpCurve::Circle(c) = s else { panic!() };
        // Every point stays on a circle: its distance to the centre is the radius.
        for i in 0..10 {
            let p = SharpCurve::Circle(c).curve().point(i as f64 / 9.0);
            assert!(((p - c.center).norm() - c.radius).abs() < 1e-12);
        }
        assert!((c.radius - 0.5).abs() < 0.02);
    }
}
