//! Crease instances: the consolidated sharp points grouped into chains, one per crease.
//!
//! 1. Each point's neighbourhood (its [`NEIGHBOURS`] nearest within the link radius) gives a
//!    crease direction (the principal axis) and a shape ratio λ₂/λ₁. Where creases meet, a
//!    neighbourhood holds two or more directions and the ratio rises: points above
//!    [`JUNCTION_RATIO`] are junction points and link nothing, so creases separate at corners,
//!    unless one circle of radius at least [`MIN_ARC_RADIUS`] link radii explains them within
//!    half the band tolerance (a small hole's rim bends as much within a neighbourhood).
//! 2. Two crease points link when they are within the link radius (at most
//!    [`LINK_NEIGHBOURS`] nearest), each one's crease (its line, or its arc) predicts the other's
//!    direction within [`LINK_ANGLE_DEG`], and each lies within the band tolerance of the
//!    other's crease (so parallel creases a band apart do not link). Connected components are
//!    chains.
//! 3. A chain is ordered by geodesic distance along its links from one end (the farther of a
//!    double sweep); it is closed when neither sweep end is an end (both have links on both
//!    sides) and its points go all the way round their centroid, and a closed chain is ordered by
//!    angle about its centroid.
//! 4. An open chain is cut where it turns by more than [`TURN_DEG`] both over a window of two
//!    link radii and over one: a corner turns as much over either window, a smooth bend half
//!    as much over the shorter.
//! 5. Open chains whose ends face each other across a gap of at most [`BRIDGE_RADII`] link radii
//!    are joined ([`bridge_gaps`]), and a chain whose own ends face each other so is a loop.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::geometry::curves::V3;
use crate::geometry::neighbors::NeighborIndex;

/// Neighbours of a point's direction estimate (within the link radius).
pub const NEIGHBOURS: usize = 20;
/// Most neighbours a point links to (within the link radius): consolidated points crowd onto
/// their crease, so a fixed few nearest can all lie on one side and leave the chain broken.
pub const LINK_NEIGHBOURS: usize = 64;
/// λ₂/λ₁ above which a point's neighbourhood is not one crease (a 90° corner's reaches ~0.3
/// and more; a circle of radius equal to the link radius, ~0.07).
pub const JUNCTION_RATIO: f64 = 0.12;
/// Smallest radius, as a multiple of the link radius, of an arc that keeps a neighbourhood
/// above the junction ratio a crease (smaller circles are corners at this sampling).
pub const MIN_ARC_RADIUS: f64 = 0.5;
/// Largest angle between the directions of two linked points.
pub const LINK_ANGLE_DEG: f64 = 25.0;
/// Turning angle that cuts a chain (see the module docs).
pub const TURN_DEG: f64 = 35.0;

/// One crease's points in order.
#[derive(Debug, Clone)]
pub(crate) struct Chain {
    /// Point indices, in order along the crease.
    pub idx: Vec<usize>,
    /// Their parameters, ascending in [0, 1] (for a closed chain, the fraction of a turn).
    pub param: Vec<f64>,
    /// Whether the crease closes on itself.
    pub closed: bool,
}

/// Lengths every step uses, in the points' frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lengths {
    /// Neighbourhood and link radius.
    pub radius: f64,
    /// Band tolerance of a link (distance of a point from its neighbour's crease line).
    pub tau: f64,
    /// Fewest points of a chain.
    pub min_points: usize,
}

struct Local {
    dir: V3,
    junction: bool,
    /// The neighbourhood's circle (centre, unit normal, radius) where it is one tight arc.
    arc: Option<(V3, V3, f64)>,
}

impl Local {
    /// The crease direction this neighbourhood predicts at `q`: its tangent there on an arc,
    /// else its principal direction.
    fn dir_at(&self, q: &V3) -> V3 {
        match self.arc {
            Some((c, n, _)) => n.cross(&(q - c)).try_normalize(1e-12).unwrap_or(self.dir),
            None => self.dir,
        }
    }

    /// Distance of `q` from the crease this neighbourhood predicts through `p`.
    fn off(&self, q: &V3, p: &V3) -> f64 {
        match self.arc {
            Some((c, n, r)) => {
                let w = q - c;
                let h = w.dot(&n);
                ((w - n * h).norm() - r).hypot(h)
            }
            None => off_line(q, p, &self.dir),
        }
    }
}

fn v3(p: &[f32; 3]) -> V3 {
    V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Distance of `q` from the line through `p` along unit `d`.
fn off_line(q: &V3, p: &V3, d: &V3) -> f64 {
    let w = q - p;
    (w - d * w.dot(d)).norm()
}

/// Groups `points` (consolidated sharp points) into ordered chains; the second value marks the
/// points that belong to none (junction points, isolated points, chains under `min_points`).
pub(crate) fn chains(points: &[[f32; 3]], index: &NeighborIndex, len: &Lengths) -> Vec<Chain> {
    let n = points.len();
    let r2 = (len.radius * len.radius) as f32;
    let nbs: Vec<Vec<u32>> = index
        .map_knn(points, LINK_NEIGHBOURS + 1, |_, nb| nb.iter().filter(|x| x.1 <= r2).map(|x| x.0).collect())
        .unwrap_or_default();
    if nbs.len() != n {
        return Vec::new();
    }
    let pts: Vec<V3> = points.iter().map(v3).collect();
    let local: Vec<Option<Local>> = nbs
        .iter()
        .map(|nb| {
            if nb.len() < 4 {
                return None;
            }
            let q: Vec<V3> = nb.iter().take(NEIGHBOURS + 1).map(|&j| pts[j as usize]).collect();
            let (_, cov) = scatter(&q);
            let e = cov.symmetric_eigen();
            let mut order = [0usize, 1, 2];
            order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
            let (l1, l2) = (e.eigenvalues[order[0]].max(0.0), e.eigenvalues[order[1]].max(0.0));
            let dir: V3 = e.eigenvectors.column(order[0]).normalize();
            if l1 > 0.0 && l2 / l1 <= JUNCTION_RATIO {
                return Some(Local { dir, junction: false, arc: None });
            }
            // A tight arc (a small hole's rim) spreads its neighbourhood as a corner does; it
            // stays a crease point when one circle explains the neighbourhood within the band.
            let arc = crate::extract::fit_circle_parts(&q, 10.0 * len.radius).filter(|&(c, n, r)| {
                let rms = (q
                    .iter()
                    .map(|p| {
                        let w = p - c;
                        let h = w.dot(&n);
                        ((w - n * h).norm() - r).powi(2) + h * h
                    })
                    .sum::<f64>()
                    / q.len() as f64)
                    .sqrt();
                r >= MIN_ARC_RADIUS * len.radius && rms <= 0.5 * len.tau
            });
            Some(Local { dir, junction: arc.is_none(), arc })
        })
        .collect();
    let is_crease = |i: usize| local[i].as_ref().is_some_and(|l| !l.junction);
    let cos_link = LINK_ANGLE_DEG.to_radians().cos();
    let mut uf = UnionFind::new(n);
    let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for i in 0..n {
        if !is_crease(i) {
            continue;
        }
        let Some(li) = local[i].as_ref() else { continue };
        for &j in &nbs[i] {
            let j = j as usize;
            if j <= i || !is_crease(j) {
                continue;
            }
            let Some(lj) = local[j].as_ref() else { continue };
            // Each neighbourhood's crease (line or arc) predicts the other point and its direction.
            if li.dir_at(&pts[j]).dot(&lj.dir).abs() < cos_link
                || lj.dir_at(&pts[i]).dot(&li.dir).abs() < cos_link
                || li.off(&pts[j], &pts[i]) > len.tau
                || lj.off(&pts[i], &pts[j]) > len.tau
            {
                continue;
            }
            let d = (pts[i] - pts[j]).norm();
            adj[i].push((j, d));
            adj[j].push((i, d));
            uf.union(i, j);
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in (0..n).filter(|&i| is_crease(i)) {
        groups.entry(uf.find(i)).or_default().push(i);
    }
    let mut out = Vec::new();
    let mut open = Vec::new();
    for (_, members) in groups {
        if members.len() < BRIDGE_MIN_POINTS {
            continue;
        }
        let dirs = |i: usize| local[i].as_ref().map(|l| l.dir).unwrap_or_default();
        let Some(chain) = order_chain(&members, &pts, &adj, &dirs) else { continue };
        if chain.closed {
            if chain.idx.len() >= len.min_points {
                out.push(chain);
            }
        } else {
            open.extend(cut_at_turns(chain, &pts, len).into_iter().filter(|c| c.idx.len() >= BRIDGE_MIN_POINTS));
        }
    }
    out.extend(bridge_gaps(open, &pts, len).into_iter().filter(|c| c.idx.len() >= len.min_points));
    out
}

/// Largest gap, in link radii, between the facing ends of two chains that [`bridge_gaps`]
/// joins into one chain.
pub const BRIDGE_RADII: f64 = 2.0;
/// Largest angle between a chain end's outward direction and the gap to the other end.
pub const BRIDGE_DEG: f64 = 25.0;
/// Fewest points of a chain piece that may be bridged (shorter pieces are noise).
pub const BRIDGE_MIN_POINTS: usize = 3;

/// A chain end: its last point and its outward direction (principal axis of the chain's points
/// within one link radius of it along the chain, pointing away from their centroid; along the
/// chain, so that the other end of a chain that nearly closes does not count).
fn end_ray(c: &Chain, pts: &[V3], side: usize, radius: f64) -> Option<(V3, V3)> {
    let e = pts[if side == 0 { c.idx[0] } else { c.idx[c.idx.len() - 1] }];
    let q: Vec<V3> = c.idx.iter().map(|&i| pts[i]).collect();
    let l = chain_length(&q).max(1e-300);
    let near: Vec<V3> = q
        .iter()
        .zip(&c.param)
        .filter(|(p, t)| (if side == 0 { **t } else { 1.0 - **t }) * l <= radius && (*p - e).norm() <= radius)
        .map(|(p, _)| *p)
        .collect();
    if near.len() < 2 {
        return None;
    }
    let (mean, cov) = scatter(&near);
    let ev = cov.symmetric_eigen();
    let k = ev.eigenvalues.imax();
    let d: V3 = ev.eigenvectors.column(k).into_owned();
    let out = e - mean;
    let d = if d.dot(&out) < 0.0 { -d } else { d };
    Some((e, d.try_normalize(1e-12)?))
}

/// The two chains joined at their ends `sa` of `a` and `sb` of `b` (0 start, 1 end), ordered
/// from `a`'s free end to `b`'s, the parameters in proportion to length along both and the gap.
fn joined_chain(a: &Chain, sa: usize, b: &Chain, sb: usize, pts: &[V3]) -> Chain {
    let oriented = |c: &Chain, flip: bool| -> (Vec<usize>, Vec<f64>) {
        let q: Vec<V3> = c.idx.iter().map(|&i| pts[i]).collect();
        let l = chain_length(&q);
        if flip {
            (c.idx.iter().rev().copied().collect(), c.param.iter().rev().map(|t| (1.0 - t) * l).collect())
        } else {
            (c.idx.clone(), c.param.iter().map(|t| t * l).collect())
        }
    };
    let (ia, ga) = oriented(a, sa == 0);
    let (ib, gb) = oriented(b, sb == 1);
    let gap = (pts[ib[0]] - pts[ia[ia.len() - 1]]).norm();
    let off = ga.last().copied().unwrap_or(0.0) + gap;
    let mut idx = ia;
    idx.extend(ib);
    let mut g = ga;
    g.extend(gb.iter().map(|t| t + off));
    let total = g.last().copied().unwrap_or(0.0).max(1e-300);
    Chain { idx, param: g.iter().map(|t| t / total).collect(), closed: false }
}

/// Joins open chains whose ends face each other across a gap of at most [`BRIDGE_RADII`] link
/// radii, each end's direction within [`BRIDGE_DEG`] of the gap: a detector leaves gaps along
/// a crease (points it missed, consolidated points that clump), and a crease fitted in pieces
/// is cut at the gaps instead of at its own joins. Closest pair first; ends within the band
/// tolerance of each other join when their directions are within [`BRIDGE_DEG`] of opposite.
/// Then a chain of at least [`MIN_LOOP_POINTS`] whose own two ends face each other that way is
/// a loop. A corner hidden in a gap is cut again by the fitting, which sees both sides of it.
fn bridge_gaps(mut chains: Vec<Chain>, pts: &[V3], len: &Lengths) -> Vec<Chain> {
    let reach = BRIDGE_RADII * len.radius;
    let cos = BRIDGE_DEG.to_radians().cos();
    let ray = |c: &Chain| [end_ray(c, pts, 0, len.radius), end_ray(c, pts, 1, len.radius)];
    let mut rays: Vec<[Option<(V3, V3)>; 2]> = chains.iter().map(ray).collect();
    loop {
        let mut best: Option<(f64, usize, usize, usize, usize)> = None;
        for a in 0..chains.len() {
            for b in a + 1..chains.len() {
                for sa in 0..2 {
                    for sb in 0..2 {
                        let (Some((pa, da)), Some((pb, db))) = (rays[a][sa], rays[b][sb]) else { continue };
                        let w = pb - pa;
                        let g = w.norm();
                        if g > reach {
                            continue;
                        }
                        let ok = if g <= len.tau {
                            -da.dot(&db) >= cos
                        } else {
                            w.dot(&da) >= cos * g && -w.dot(&db) >= cos * g
                        };
                        if ok && best.is_none_or(|x| g < x.0) {
                            best = Some((g, a, sa, b, sb));
                        }
                    }
                }
            }
        }
        let Some((_, a, sa, b, sb)) = best else { break };
        let j = joined_chain(&chains[a], sa, &chains[b], sb, pts);
        chains.swap_remove(b);
        rays.swap_remove(b);
        rays[a] = ray(&j);
        chains[a] = j;
    }
    // A chain whose own ends face each other across such a gap is a loop.
    for c in chains.iter_mut().filter(|c| c.idx.len() >= MIN_LOOP_POINTS) {
        let (Some((pa, da)), Some((pb, db))) = (end_ray(c, pts, 0, len.radius), end_ray(c, pts, 1, len.radius)) else {
            continue;
        };
        let w = pa - pb;
        let g = w.norm();
        if g <= reach && w.dot(&db) >= cos * g && -w.dot(&da) >= cos * g {
            let q: Vec<V3> = c.idx.iter().map(|&i| pts[i]).collect();
            let l = chain_length(&q);
            let total = (l + g).max(1e-300);
            c.param.iter_mut().for_each(|t| *t = *t * l / total);
            c.closed = true;
        }
    }
    chains
}

/// Fewest points of a loop.
const MIN_LOOP_POINTS: usize = 12;

fn scatter(q: &[V3]) -> (V3, nalgebra::Matrix3<f64>) {
    let mean = q.iter().sum::<V3>() / q.len().max(1) as f64;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in q {
        let d = p - mean;
        cov += d * d.transpose();
    }
    (mean, cov)
}

/// Geodesic distances along the links from `src` (infinite where unreachable).
fn dijkstra(src: usize, adj: &[Vec<(usize, f64)>], dist: &mut std::collections::HashMap<usize, f64>) {
    #[derive(PartialEq)]
    struct Item(f64, usize);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> Ordering {
            o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
        }
    }
    dist.clear();
    let mut heap = BinaryHeap::new();
    dist.insert(src, 0.0);
    heap.push(Item(0.0, src));
    while let Some(Item(d, u)) = heap.pop() {
        if dist.get(&u).is_some_and(|&x| d > x) {
            continue;
        }
        for &(v, w) in &adj[u] {
            let nd = d + w;
            if dist.get(&v).is_none_or(|&x| nd < x) {
                dist.insert(v, nd);
                heap.push(Item(nd, v));
            }
        }
    }
}

/// The member farthest from the source of `dist` (ties by index).
fn farthest(members: &[usize], dist: &std::collections::HashMap<usize, f64>) -> usize {
    let mut best = (members[0], -1.0);
    for &m in members {
        let d = dist.get(&m).copied().unwrap_or(0.0);
        if d > best.1 {
            best = (m, d);
        }
    }
    best.0
}

/// Whether `i` has linked points on both sides along its direction, the shorter side reaching
/// at least a quarter as far as the longer (relative, because dense consolidated points fill a
/// neighbourhood of 16 long before the link radius).
fn two_sided(i: usize, pts: &[V3], adj: &[Vec<(usize, f64)>], dir: &V3) -> bool {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for &(j, _) in &adj[i] {
        let t = (pts[j] - pts[i]).dot(dir);
        lo = lo.min(t);
        hi = hi.max(t);
    }
    (-lo).min(hi) > 0.25 * (-lo).max(hi) && hi > 0.0
}

fn order_chain(members: &[usize], pts: &[V3], adj: &[Vec<(usize, f64)>], dirs: &dyn Fn(usize) -> V3) -> Option<Chain> {
    let mut dist = std::collections::HashMap::new();
    dijkstra(members[0], adj, &mut dist);
    let a = farthest(members, &dist);
    dijkstra(a, adj, &mut dist);
    let b = farthest(members, &dist);
    let closed =
        two_sided(a, pts, adj, &dirs(a)) && two_sided(b, pts, adj, &dirs(b)) && members.len() >= MIN_LOOP_POINTS;
    if closed {
        let q: Vec<V3> = members.iter().map(|&i| pts[i]).collect();
        let (c, x, y, _) = crate::extract::graph::fit::principal(&q);
        let mut by: Vec<(f64, usize)> = members
            .iter()
            .map(|&i| {
                let w = pts[i] - c;
                (w.dot(&y).atan2(w.dot(&x)).rem_euclid(std::f64::consts::TAU), i)
            })
            .collect();
        by.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
        // A loop goes all the way round its centroid; a chain seen from its middle does not.
        let gap =
            by.windows(2).map(|w| w[1].0 - w[0].0).fold(by[0].0 + std::f64::consts::TAU - by[by.len() - 1].0, f64::max);
        if gap > MAX_LOOP_GAP_DEG.to_radians() {
            return order_open(members, &dist);
        }
        return Some(Chain {
            idx: by.iter().map(|x| x.1).collect(),
            param: by.iter().map(|x| x.0 / std::f64::consts::TAU).collect(),
            closed: true,
        });
    }
    order_open(members, &dist)
}

/// An open chain ordered by geodesic distance from its first end.
fn order_open(members: &[usize], dist: &std::collections::HashMap<usize, f64>) -> Option<Chain> {
    let mut by: Vec<(f64, usize)> = members.iter().map(|&i| (dist.get(&i).copied().unwrap_or(0.0), i)).collect();
    by.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
    let total = by.last().map_or(0.0, |x| x.0);
    (total > 0.0).then(|| Chain {
        idx: by.iter().map(|x| x.1).collect(),
        param: by.iter().map(|x| x.0 / total).collect(),
        closed: false,
    })
}

/// Largest angular gap (about the centroid) between consecutive points of a closed chain.
pub const MAX_LOOP_GAP_DEG: f64 = 60.0;

/// Angle (degrees) at point `k` between the mean directions towards the points before and
/// after it within `w` along the chain (`None` with fewer than 3 points on a side).
fn turn_at(k: usize, g: &[f64], p: &[V3], w: f64) -> Option<f64> {
    let mean_of = |lo: f64, hi: f64| {
        let (a, b) = (g.partition_point(|&x| x < lo), g.partition_point(|&x| x <= hi));
        (b >= a + 3).then(|| p[a..b].iter().sum::<V3>() / (b - a) as f64)
    };
    let here = mean_of(g[k] - 0.2 * w, g[k] + 0.2 * w)?;
    let before = mean_of(g[k] - w, g[k] - 0.2 * w)?;
    let after = mean_of(g[k] + 0.2 * w, g[k] + w)?;
    let (u, v) = (here - before, after - here);
    let c = u.dot(&v) / (u.norm() * v.norm()).max(1e-300);
    Some(c.clamp(-1.0, 1.0).acos().to_degrees())
}

/// Cuts an open chain at its corners (see the module docs).
fn cut_at_turns(chain: Chain, pts: &[V3], len: &Lengths) -> Vec<Chain> {
    let total_len = chain.param.last().copied().unwrap_or(0.0);
    if total_len <= 0.0 {
        return vec![chain];
    }
    // Parameters back to lengths along the chain.
    let mut geo: Vec<f64> = chain.param.clone();
    let p: Vec<V3> = chain.idx.iter().map(|&i| pts[i]).collect();
    let span = chain_length(&p);
    for x in geo.iter_mut() {
        *x *= span;
    }
    let w = 2.0 * len.radius;
    let sharp: Vec<Option<f64>> = (0..p.len())
        .map(|k| {
            let long = turn_at(k, &geo, &p, w)?;
            let short = turn_at(k, &geo, &p, w / 2.0)?;
            (long > TURN_DEG && short > TURN_DEG && short > 0.75 * long).then_some(long)
        })
        .collect();
    let mut cuts = Vec::new();
    let mut k = 0;
    while k < p.len() {
        if sharp[k].is_none() {
            k += 1;
            continue;
        }
        let start = k;
        while k < p.len() && sharp[k].is_some() {
            k += 1;
        }
        let best = (start..k).max_by(|&a, &b| sharp[a].unwrap_or(0.0).total_cmp(&sharp[b].unwrap_or(0.0)));
        cuts.extend(best);
    }
    if cuts.is_empty() {
        return vec![chain];
    }
    let mut out = Vec::new();
    let mut from = 0;
    for &c in cuts.iter().chain(std::iter::once(&p.len())) {
        if c > from + 1 {
            let g0 = geo[from];
            let g1 = geo[c - 1];
            let l = (g1 - g0).max(1e-300);
            out.push(Chain {
                idx: chain.idx[from..c].to_vec(),
                param: geo[from..c].iter().map(|g| (g - g0) / l).collect(),
                closed: false,
            });
        }
        from = c;
    }
    out
}

/// Length of a chain's polyline after light smoothing (so noise across the band does not
/// lengthen it); used to turn normalised parameters back into lengths.
fn chain_length(p: &[V3]) -> f64 {
    if p.len() < 2 {
        return 0.0;
    }
    let h = (p.len() / 10).max(1);
    let sm: Vec<V3> = (0..p.len())
        .step_by(h)
        .map(|k| {
            let (a, b) = (k.saturating_sub(h), (k + h + 1).min(p.len()));
            p[a..b].iter().sum::<V3>() / (b - a) as f64
        })
        .collect();
    let mut l = (sm[0] - p[0]).norm() + (p[p.len() - 1] - sm[sm.len() - 1]).norm();
    for w in sm.windows(2) {
        l += (w[1] - w[0]).norm();
    }
    l
}

/// Disjoint sets with path halving.
pub(crate) struct UnionFind(Vec<usize>);

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    pub(crate) fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi] = lo;
        }
    }
}
