//! The network's input, built on the host: a canonical-density subsample of the cloud, its
//! k-nearest graphs from the foundation's k-d tree, and the query graph that ties every original
//! point to the subsample.
//!
//! Why a canonical subsample: a kNN graph on the raw cloud shrinks with sampling density, so the
//! same part scanned at 10k and at 1M points would look different to the network. The layers
//! therefore run on one point per occupied voxel of side [`super::ModelConfig::voxel`] (in the
//! normalised frame), whatever the input density; every original point is then answered by a
//! final query layer over its nearest subsample points. The representative of a voxel is the
//! point with the smallest hash of its coordinates' bits — a uniform, seed-free, order-free
//! choice (the point nearest the voxel centre would bias dense noisy clouds towards smaller
//! noise, unlike the sparse training clouds).

use std::collections::HashMap;

use super::LearnedError;
use crate::geometry::neighbors::NeighborIndex;

/// One point per occupied voxel of side `voxel`: indices into `points`, in ascending order.
///
/// # Errors
/// A non-positive voxel side.
pub fn voxel_subsample(points: &[[f32; 3]], voxel: f32) -> Result<Vec<usize>, LearnedError> {
    voxel_subsample_pass(points, voxel, 0)
}

/// The subsample of test-time pass `pass`: pass 0 is [`voxel_subsample`]; pass `p > 0` shifts
/// the grid by a fraction of a voxel (the additive recurrence of the R3 low-discrepancy sequence,
/// so any number of passes spreads its offsets evenly) and salts the representative hash, so
/// each pass sees another, equally valid subsample of the same surface.
///
/// # Errors
/// A non-positive voxel side.
pub fn voxel_subsample_pass(points: &[[f32; 3]], voxel: f32, pass: u32) -> Result<Vec<usize>, LearnedError> {
    voxel_subsample_thinned(points, voxel, pass, 1.0)
}

/// [`voxel_subsample_pass`] of the cloud thinned to a fraction `keep` of its points: a voxel
/// is kept when its representative's hash lies in the lowest `keep` of the hash range.
///
/// Why: the representative is the voxel's point of smallest hash, so this keeps exactly the
/// voxels that would be occupied had each point been kept independently with probability
/// `keep` (hashes are uniform), with the same representative. The result is distributed as the
/// subsample of a `keep · n`-point sampling of the surface, without drawing it: a dense scan's
/// subsample then has the voxel occupancy of the clouds the network was trained on (every
/// voxel of a dense cloud is filled, and that shrinks the graph neighbourhoods; see
/// [`crate::detect::learned::LearnedDetector::with_thinning`]). `keep ≥ 1` is the plain subsample.
///
/// # Errors
/// A non-positive voxel side, or `keep` not positive.
pub fn voxel_subsample_thinned(
    points: &[[f32; 3]],
    voxel: f32,
    pass: u32,
    keep: f64,
) -> Result<Vec<usize>, LearnedError> {
    let limit = keep_limit(keep)?;
    let pick = VoxelPick::new(voxel, pass)?;
    let mut best: HashMap<[i32; 3], (u64, usize)> = HashMap::with_capacity(points.len() / 2 + 1);
    for (i, p) in points.iter().enumerate() {
        let h = pick.hash(p);
        best.entry(pick.key(p))
            .and_modify(|e| {
                if (h, i) < *e {
                    *e = (h, i)
                }
            })
            .or_insert((h, i));
    }
    let mut out: Vec<usize> = best.into_values().filter(|&(h, _)| h <= limit).map(|(_, i)| i).collect();
    out.sort_unstable();
    Ok(out)
}

/// The largest representative hash that thinning to the fraction `keep` keeps (`keep · 2⁶⁴`,
/// saturating to `u64::MAX` for `keep ≥ 1`).
///
/// # Errors
/// `keep` not positive.
pub(crate) fn keep_limit(keep: f64) -> Result<u64, LearnedError> {
    if keep.is_nan() || keep <= 0.0 {
        return Err(LearnedError::Config(format!("thinning fraction {keep} must be positive")));
    }
    Ok((keep * u64::MAX as f64) as u64)
}

/// How a pass picks its voxel representatives: the voxel a point falls in (the pass's shifted
/// grid) and the hash that ranks the points of a voxel (salted per pass). The representative
/// of a voxel is its point of smallest `(hash, index)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VoxelPick {
    voxel: f32,
    offset: [f32; 3],
    pass: u32,
    salt: u64,
}

impl VoxelPick {
    /// The pick of pass `pass` on voxels of side `voxel`.
    ///
    /// # Errors
    /// A voxel side that is not finite and positive.
    pub(crate) fn new(voxel: f32, pass: u32) -> Result<VoxelPick, LearnedError> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(LearnedError::Config(format!("voxel side {voxel} must be positive")));
        }
        let salt = if pass == 0 { 0 } else { mix64(pass as u64) };
        Ok(VoxelPick { voxel, offset: grid_offset(pass), pass, salt })
    }

    /// The voxel of `p`.
    pub(crate) fn key(&self, p: &[f32; 3]) -> [i32; 3] {
        [0, 1, 2].map(|a| (p[a] / self.voxel + self.offset[a]).floor() as i32)
    }

    /// The rank of `p` within its voxel.
    pub(crate) fn hash(&self, p: &[f32; 3]) -> u64 {
        if self.pass == 0 { point_hash(p) } else { mix64(point_hash(p) ^ self.salt) }
    }
}

/// Increments of the R3 low-discrepancy sequence: 1/φ₃, 1/φ₃², 1/φ₃³ (φ₃ the plastic number).
pub(crate) const R3_ALPHA: [f64; 3] = [0.819_172_513_396_164_4, 0.671_043_606_703_789_2, 0.549_700_477_901_970_5];

/// Grid offset of pass `pass`, in voxels: `frac(pass · α)` per axis with α = 1/φ₃, 1/φ₃², 1/φ₃³
/// (φ₃ the plastic number), zero for pass 0.
fn grid_offset(pass: u32) -> [f32; 3] {
    R3_ALPHA.map(|a| (pass as f64 * a).fract() as f32)
}

/// Salt of [`point_kept`], so that the points it keeps are independent of the voxel
/// representatives the same fraction keeps.
const KEEP_SALT: u64 = 0x5fc7_e7a9_3b1d_42c1;

/// Whether point `p` survives thinning a cloud to the fraction `keep` of its points: its salted
/// coordinate hash lies in the lowest `keep` of the range (so each point is kept with
/// probability `keep`, deterministically). `keep ≥ 1` keeps every point.
pub(crate) fn point_kept(p: &[f32; 3], keep: f64) -> bool {
    keep >= 1.0 || mix64(point_hash(p) ^ KEEP_SALT) <= (keep * u64::MAX as f64) as u64
}

/// A 64-bit mix (splitmix64 finaliser) of a point's coordinate bits.
fn point_hash(p: &[f32; 3]) -> u64 {
    let mut x = (p[0].to_bits() as u64) ^ ((p[1].to_bits() as u64) << 21) ^ ((p[2].to_bits() as u64) << 42);
    x ^= (p[2].to_bits() as u64) >> 22;
    mix64(x)
}

/// The splitmix64 finaliser.
fn mix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d049bb133111eb);
    x ^ (x >> 31)
}

/// A fixed-`k` graph stored flat: row `i` holds `k` indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    /// Entries per row.
    pub k: usize,
    /// `k` indices per row.
    pub idx: Vec<u32>,
}

impl Graph {
    /// Row `i`.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.idx[i * self.k..(i + 1) * self.k]
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.idx.len().checked_div(self.k).unwrap_or(0)
    }

    /// kNN graph of `queries` into `index`; when the index holds fewer than `k` points, rows are
    /// padded with their nearest point so that every row has `k` entries (a repeated neighbour
    /// changes neither a max nor a min).
    pub fn knn(index: &NeighborIndex, queries: &[[f32; 3]], k: usize) -> Result<Graph, LearnedError> {
        let rows = index.map_knn(queries, k, |_, nb| {
            let mut r: Vec<u32> = nb.iter().map(|h| h.0).collect();
            let first = r[0];
            r.resize(k, first);
            r
        })?;
        Ok(Graph { k, idx: rows.concat() })
    }

    /// The first `k` entries of every row: the `k`-nearest graph of the same queries, since rows
    /// are nearest first with ties broken by index (and padded with the nearest point, which a
    /// `k`-row pads with too). Why: the DGCNN-style backbone needs the `k` and the `k_ctx`
    /// graphs of the same subsample, and cutting the wider one saves a second tree walk
    /// (a tenth of a pass at 10k points).
    ///
    /// # Panics
    /// `k` larger than this graph's.
    pub fn prefix(&self, k: usize) -> Graph {
        assert!(k <= self.k, "a {k}-prefix of a {}-nearest graph", self.k);
        Graph { k, idx: self.idx.chunks_exact(self.k.max(1)).flat_map(|r| &r[..k]).copied().collect() }
    }

    /// The rows of `keep` (indices into this graph's rows), with neighbour indices renumbered by
    /// `remap`; a neighbour that is not kept is replaced by the row's own point. This is exact
    /// for every row whose neighbours are all kept, which is what the halo guarantees.
    pub fn restrict(&self, keep: &[usize], remap: &HashMap<u32, u32>) -> Graph {
        let mut idx = Vec::with_capacity(keep.len() * self.k);
        for (new_i, &i) in keep.iter().enumerate() {
            for &j in self.row(i) {
                idx.push(*remap.get(&j).unwrap_or(&(new_i as u32)));
            }
        }
        Graph { k: self.k, idx }
    }
}

/// Marks the rows of `graph` reachable from `seeds` in one hop (seeds included).
pub fn expand(graph: &Graph, seeds: &[bool]) -> Vec<bool> {
    let mut out = seeds.to_vec();
    for (i, &s) in seeds.iter().enumerate() {
        if s {
            for &j in graph.row(i) {
                out[j as usize] = true;
            }
        }
    }
    out
}

/// Exact k-nearest-neighbour queries into a voxel subsample (voxel units) through uniform
/// grids of buckets, giving the same rows as [`Graph::knn`] over the k-d tree (nearest first,
/// ties by index, short rows padded with the nearest point).
///
/// Why: a voxel subsample holds at most one point per voxel, so its density is bounded by
/// construction and a grid whose cell holds the expected `k`-neighbourhood radius finds a
/// query's neighbours in one or two shells of cells. The two graphs of a pass (the 32-nearest
/// graph of the subsample and the 8-nearest subsample points of every original point) were a
/// quarter of a four-pass detection in the k-d tree (`perf`); through the grid they take about
/// 0.75× and 0.65× as long (`docs/learned-design.md`, "Backbone").
pub struct SubsampleIndex {
    points: Vec<[f32; 3]>,
    lo: [f32; 3],
    /// Grids by the `k` they were sized for.
    grids: std::sync::Mutex<Vec<(usize, std::sync::Arc<BucketGrid>)>>,
}

/// Points bucketed by cell (CSR layout).
struct BucketGrid {
    side: f32,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

/// Cells per point above which a grid is coarsened (a subsample far from the normalised frame
/// would otherwise have a mostly empty grid).
const MAX_CELLS_PER_POINT: usize = 8;

impl SubsampleIndex {
    /// Indexes `points` (voxel units).
    ///
    /// # Errors
    /// An empty subsample or a non-finite coordinate.
    pub fn new(points: &[[f32; 3]]) -> Result<SubsampleIndex, LearnedError> {
        crate::geometry::neighbors::check_points(points)?;
        let mut lo = [f32::INFINITY; 3];
        for p in points {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
            }
        }
        Ok(SubsampleIndex { points: points.to_vec(), lo, grids: std::sync::Mutex::new(Vec::new()) })
    }

    /// The indexed points.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// The grid sized for `k` neighbours, built on first use.
    fn grid(&self, k: usize) -> std::sync::Arc<BucketGrid> {
        let mut grids = self.grids.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, g)) = grids.iter().find(|(gk, _)| *gk == k) {
            return g.clone();
        }
        // A surface sampled once per voxel holds about π r² points within r, so the k-th
        // neighbour lies near sqrt(k / π); a cell of 1.25 times that closes most queries after
        // the first shell. (Measured at 10k points: sides 4 and 2 for k = 32 and 8.)
        let n = self.points.len();
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &self.points {
            for a in 0..3 {
                hi[a] = hi[a].max(p[a]);
            }
        }
        let mut side = (1.25 * (k as f32 / std::f32::consts::PI).sqrt()).max(1.0);
        let dims = loop {
            let d = [0, 1, 2].map(|a| ((hi[a] - self.lo[a]) / side) as usize + 1);
            if d.iter().product::<usize>() <= MAX_CELLS_PER_POINT * n + 64 {
                break d;
            }
            side *= 2.0;
        };
        let cell_of = |p: &[f32; 3]| {
            let c = [0, 1, 2].map(|a| (((p[a] - self.lo[a]) / side) as usize).min(dims[a] - 1));
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        let cells = dims.iter().product::<usize>();
        let mut start = vec![0u32; cells + 1];
        for p in &self.points {
            start[cell_of(p) + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; n];
        for (i, p) in self.points.iter().enumerate() {
            let c = cell_of(p);
            items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        let g = std::sync::Arc::new(BucketGrid { side, dims, start, items });
        grids.push((k, g.clone()));
        g
    }

    /// The `k`-nearest graph of `queries` (voxel units) into the subsample, as [`Graph::knn`].
    ///
    /// # Errors
    /// `k == 0`, or a non-finite query.
    pub fn graph(&self, queries: &[[f32; 3]], k: usize) -> Result<Graph, LearnedError> {
        use rayon::prelude::*;
        if k == 0 {
            return Err(LearnedError::Config("a graph needs k ≥ 1".into()));
        }
        if let Some(i) = queries.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(LearnedError::NonFinite(i));
        }
        let grid = self.grid(k);
        let mut idx = vec![0u32; queries.len() * k];
        idx.par_chunks_mut(k * QUERIES_PER_TASK).zip(queries.par_chunks(QUERIES_PER_TASK)).for_each(|(out, qs)| {
            let mut cand = Vec::new();
            for (row, q) in out.chunks_mut(k).zip(qs) {
                self.nearest(&grid, q, k, &mut cand);
                let take = cand.len().min(k);
                for (o, c) in row.iter_mut().zip(&cand[..take]) {
                    *o = *c as u32;
                }
                let first = row[0];
                row[take..].fill(first);
            }
        });
        Ok(Graph { k, idx })
    }

    /// The `k` nearest points to `q` as `(d², index)`, nearest first, ties by index, in the
    /// first `k` entries of `cand` (fewer when the subsample is smaller).
    ///
    /// A candidate is one `u64`: the bits of its squared distance (a non-negative float's bits
    /// order as the float does) above its index, so that the selection and the sort compare
    /// integers, and ties fall to the lower index by construction.
    fn nearest(&self, g: &BucketGrid, q: &[f32; 3], k: usize, cand: &mut Vec<u64>) {
        let d = g.dims.map(|v| v as isize);
        let rel = [0, 1, 2].map(|a| (q[a] - self.lo[a]) / g.side);
        let c = [0, 1, 2].map(|a| (rel[a].max(0.0) as isize).min(d[a] - 1));
        // Distance from q to the faces of its own cell (0 outside the grid): every point in a
        // cell more than s shells away is at least s · side + face away.
        let face = (0..3)
            .map(|a| {
                let f = rel[a] - c[a] as f32;
                if (0.0..=1.0).contains(&f) { f.min(1.0 - f) } else { 0.0 }
            })
            .fold(f32::INFINITY, f32::min)
            * g.side;
        cand.clear();
        let widest = d[0].max(d[1]).max(d[2]);
        let mut s = 0isize;
        loop {
            for z in (c[2] - s).max(0)..=(c[2] + s).min(d[2] - 1) {
                for y in (c[1] - s).max(0)..=(c[1] + s).min(d[1] - 1) {
                    let mut scan = |x0: isize, x1: isize| {
                        // Cells x0..=x1 of a row are contiguous in the bucket layout.
                        let row = (z * d[1] + y) * d[0];
                        let (a, b) = ((row + x0) as usize, (row + x1) as usize + 1);
                        for &i in &g.items[g.start[a] as usize..g.start[b] as usize] {
                            let p = &self.points[i as usize];
                            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                            cand.push(((d2.to_bits() as u64) << 32) | i as u64);
                        }
                    };
                    if s == 0 || (z - c[2]).abs() == s || (y - c[1]).abs() == s {
                        scan((c[0] - s).max(0), (c[0] + s).min(d[0] - 1));
                    } else {
                        // Inside the shell's z and y range only its two x faces are new.
                        if c[0] - s >= 0 {
                            scan(c[0] - s, c[0] - s);
                        }
                        if c[0] + s < d[0] {
                            scan(c[0] + s, c[0] + s);
                        }
                    }
                }
            }
            // A hair inside the exact bound, so that rounding cannot admit a nearer point unseen.
            let safe = (s as f32 * g.side + face) * (1.0 - 1e-5);
            let done = s >= widest;
            if cand.len() >= k {
                cand.select_nth_unstable(k - 1);
                if done || f32::from_bits((cand[k - 1] >> 32) as u32) <= safe * safe {
                    cand[..k].sort_unstable();
                    return;
                }
            } else if done {
                cand.sort_unstable();
                return;
            }
            s += 1;
        }
    }
}

/// Queries handed to one rayon task by [`SubsampleIndex::graph`].
const QUERIES_PER_TASK: usize = 256;

/// Splits `points` into spatial tiles of at most about `max_points` points each, by recursive
/// median cuts along the longest side (a k-d partition); returns the index lists.
pub fn tiles(points: &[[f32; 3]], max_points: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut stack = vec![(0..points.len()).collect::<Vec<usize>>()];
    let max_points = max_points.max(1);
    while let Some(mut ids) = stack.pop() {
        if ids.len() <= max_points {
            if !ids.is_empty() {
                out.push(ids);
            }
            continue;
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for &i in &ids {
            for a in 0..3 {
                lo[a] = lo[a].min(points[i][a]);
                hi[a] = hi[a].max(points[i][a]);
            }
        }
        let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
        ids.sort_by(|&a, &b| points[a][axis].total_cmp(&points[b][axis]).then(a.cmp(&b)));
        let right = ids.split_off(ids.len() / 2);
        stack.push(right);
        stack.push(ids);
    }
    out.sort_by_key(|t| t[0]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded xorshift stream of floats in [0, 1).
    fn uniform(mut state: u64) -> impl FnMut() -> f32 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    #[test]
    fn the_grid_graph_is_the_k_d_tree_graph() {
        // Seeded differential test against the k-d tree: voxel subsamples of noisy spheres and
        // planes (voxel units), queries from the subsample itself, from the dense cloud and
        // from far outside the grid; k from 1 to more than the subsample holds; exact ties.
        let mut next = uniform(0x2545_f491_4f6c_dd1du64);
        for case in 0..6 {
            let n = [3, 40, 500, 3000, 3000, 8000][case];
            let mut pts: Vec<[f32; 3]> = (0..n)
                .map(|_| {
                    let (u, v, w) = (next(), next(), next());
                    if case % 2 == 0 {
                        let (t, z) = (std::f32::consts::TAU * u, 2.0 * v - 1.0);
                        let r = (1.0 - z * z).sqrt();
                        [r * t.cos(), r * t.sin(), z].map(|c| c * (1.0 + 0.02 * w))
                    } else {
                        [2.0 * u - 1.0, 2.0 * v - 1.0, 0.01 * w]
                    }
                })
                .collect();
            if case == 4 {
                // Duplicates: equal distances, broken by index.
                let dup = pts[..100].to_vec();
                pts.extend(dup);
            }
            let voxel = 0.045;
            let sub: Vec<[f32; 3]> =
                voxel_subsample(&pts, voxel).unwrap().iter().map(|&i| pts[i].map(|c| c / voxel)).collect();
            let sub = if case == 4 { [sub.clone(), sub[..50].to_vec()].concat() } else { sub };
            let mut queries: Vec<[f32; 3]> = sub.clone();
            queries.extend(pts.iter().step_by(3).map(|p| p.map(|c| c / voxel)));
            queries.extend((0..20).map(|_| [next(), next(), next()].map(|c| 200.0 * c - 100.0)));
            let tree = NeighborIndex::new(&sub).unwrap();
            let grid = SubsampleIndex::new(&sub).unwrap();
            let d2 = |q: &[f32; 3], j: u32| {
                let p = sub[j as usize];
                (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
            };
            for k in [1, 7, 8, 16, 32, 64] {
                let tree_graph = Graph::knn(&tree, &queries, k).unwrap();
                let got = grid.graph(&queries, k).unwrap();
                assert_eq!(got.k, k);
                for (r, q) in queries.iter().enumerate() {
                    // Brute force: every point by (d², index), the first k, padded as documented.
                    let mut all: Vec<u32> = (0..sub.len() as u32).collect();
                    all.sort_by(|&a, &b| d2(q, a).total_cmp(&d2(q, b)).then(a.cmp(&b)));
                    all.truncate(k);
                    let first = all[0];
                    all.resize(k, first);
                    assert_eq!(got.row(r), &all[..], "case {case}, k {k}, query {r}");
                    // The k-d tree agrees on the distances (with exact ties at the k-th
                    // neighbour it may keep another of the tied points).
                    let dist = |row: &[u32]| row.iter().map(|&j| d2(q, j)).collect::<Vec<f32>>();
                    assert_eq!(dist(tree_graph.row(r)), dist(&all), "case {case}, k {k}, query {r}: tree");
                }
            }
        }
        assert!(SubsampleIndex::new(&[]).is_err());
        assert!(SubsampleIndex::new(&[[0.0, f32::NAN, 0.0]]).is_err());
        let one = SubsampleIndex::new(&[[0.0; 3]]).unwrap();
        assert!(one.graph(&[[1.0; 3]], 0).is_err());
        assert!(one.graph(&[[f32::INFINITY, 0.0, 0.0]], 1).is_err());
    }

    #[test]
    fn a_prefix_of_a_wider_graph_is_the_narrower_graph() {
        // Seeded random points (no ties), and a cloud smaller than both k (padded rows).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = mix64(state.wrapping_add(1));
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let pts: Vec<[f32; 3]> = (0..800).map(|_| [next(), next(), next()]).collect();
        for cloud in [&pts[..], &pts[..10]] {
            let index = NeighborIndex::new(cloud).unwrap();
            let wide = Graph::knn(&index, cloud, 32).unwrap();
            let direct = Graph::knn(&index, cloud, 16).unwrap();
            assert_eq!(wide.prefix(16), direct);
        }
    }

    #[test]
    fn one_point_per_voxel_and_order_free() {
        let pts: Vec<[f32; 3]> = (0..1000)
            .map(|i| [(i % 10) as f32 * 0.011, (i / 10 % 10) as f32 * 0.011, (i / 100) as f32 * 0.011])
            .collect();
        let sub = voxel_subsample(&pts, 0.05).unwrap();
        let mut keys: Vec<[i32; 3]> = sub.iter().map(|&i| pts[i].map(|c| (c / 0.05).floor() as i32)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), sub.len());
        // Brute force: number of distinct voxels.
        let mut all: Vec<[i32; 3]> = pts.iter().map(|p| p.map(|c| (c / 0.05).floor() as i32)).collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), sub.len());
        // The same points in reverse order select the same positions.
        let rev: Vec<[f32; 3]> = pts.iter().rev().copied().collect();
        let mut a: Vec<[u32; 3]> = sub.iter().map(|&i| pts[i].map(f32::to_bits)).collect();
        let mut b: Vec<[u32; 3]> =
            voxel_subsample(&rev, 0.05).unwrap().iter().map(|&i| rev[i].map(f32::to_bits)).collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    #[test]
    fn thinning_is_the_subsample_of_the_kept_points() {
        // A voxel survives thinning iff one of its points is "drawn" (hash in the lowest `keep`
        // of the range), and its representative (smallest hash) is then the drawn points'
        // representative too: brute force, drawing the points and subsampling them.
        let mut next = uniform(0x9e37_79b9_7f4a_7c15u64);
        let pts: Vec<[f32; 3]> = (0..20_000).map(|_| [next(), next(), next() * 0.1]).collect();
        for (pass, keep) in [(0u32, 0.05), (0, 0.3), (2, 0.05)] {
            let salt = if pass == 0 { 0 } else { mix64(pass as u64) };
            let hash = |p: &[f32; 3]| if pass == 0 { point_hash(p) } else { mix64(point_hash(p) ^ salt) };
            let limit = (keep * u64::MAX as f64) as u64;
            let drawn: Vec<[f32; 3]> = pts.iter().copied().filter(|p| hash(p) <= limit).collect();
            let want: Vec<[u32; 3]> = {
                let mut v: Vec<_> = voxel_subsample_pass(&drawn, 0.02, pass)
                    .unwrap()
                    .iter()
                    .map(|&i| drawn[i].map(f32::to_bits))
                    .collect();
                v.sort();
                v
            };
            let mut got: Vec<[u32; 3]> = voxel_subsample_thinned(&pts, 0.02, pass, keep)
                .unwrap()
                .iter()
                .map(|&i| pts[i].map(f32::to_bits))
                .collect();
            got.sort();
            assert_eq!(got, want, "pass {pass}, keep {keep}");
            let all = voxel_subsample_pass(&pts, 0.02, pass).unwrap().len();
            assert!(got.len() < all, "thinning to {keep} kept every voxel ({all})");
        }
        assert_eq!(voxel_subsample_thinned(&pts, 0.02, 0, 1.0).unwrap(), voxel_subsample(&pts, 0.02).unwrap());
        assert!(voxel_subsample_thinned(&pts, 0.02, 0, 0.0).is_err());
    }

    #[test]
    fn kept_points_are_the_fraction_asked_for_and_independent_of_the_representatives() {
        // The refinement thins its targets with `point_kept`: about `keep` of the points, the
        // same ones every time, every point for keep >= 1, and not the voxel representatives
        // thinning picks (those are the smallest hashes, a salted hash is independent of them).
        let pts: Vec<[f32; 3]> = (0..50_000u32)
            .map(|i| [(i % 97) as f32 * 0.013, (i / 97 % 89) as f32 * 0.017, (i / 8633) as f32 * 0.11])
            .collect();
        for keep in [0.02, 0.1, 0.5] {
            let kept = pts.iter().filter(|p| point_kept(p, keep)).count() as f64 / pts.len() as f64;
            // Binomial standard deviation at n = 50 000 is at most 0.0023.
            assert!((kept - keep).abs() < 0.01, "kept {kept} of the points for keep {keep}");
        }
        assert!(pts.iter().all(|p| point_kept(p, 1.0)));
        let reps = voxel_subsample_thinned(&pts, 0.05, 0, 0.1).unwrap();
        let both = reps.iter().filter(|&&i| point_kept(&pts[i], 0.1)).count() as f64 / reps.len() as f64;
        assert!((both - 0.1).abs() < 0.05, "{both} of the thinned representatives are kept targets");
    }

    #[test]
    fn a_later_pass_takes_one_point_per_shifted_voxel() {
        let mut next = uniform(0x2545_f491_4f6c_dd1du64);
        let pts: Vec<[f32; 3]> = (0..3000).map(|_| [next(), next(), next() * 0.2]).collect();
        assert_eq!(voxel_subsample_pass(&pts, 0.1, 0).unwrap(), voxel_subsample(&pts, 0.1).unwrap());
        for pass in 1..4u32 {
            let off = grid_offset(pass);
            assert!(off.iter().all(|o| (0.0..1.0).contains(o) && *o > 0.0), "{off:?}");
            let key = |p: &[f32; 3]| [0, 1, 2].map(|a| (p[a] / 0.1 + off[a]).floor() as i32);
            let sub = voxel_subsample_pass(&pts, 0.1, pass).unwrap();
            // Brute force: one representative per distinct shifted voxel.
            let mut all: Vec<[i32; 3]> = pts.iter().map(key).collect();
            all.sort();
            all.dedup();
            let mut got: Vec<[i32; 3]> = sub.iter().map(|&i| key(&pts[i])).collect();
            got.sort();
            assert_eq!(got, all, "pass {pass}");
            assert_ne!(sub, voxel_subsample(&pts, 0.1).unwrap(), "pass {pass} repeats pass 0");
        }
    }

    #[test]
    fn tiles_partition_the_cloud() {
        let pts: Vec<[f32; 3]> =
            (0..5000).map(|i| [(i as f32 * 0.37).sin(), (i as f32 * 0.11).cos(), (i % 7) as f32]).collect();
        let t = tiles(&pts, 700);
        assert!(t.iter().all(|x| x.len() <= 700));
        let mut all: Vec<usize> = t.concat();
        all.sort();
        assert_eq!(all, (0..5000).collect::<Vec<_>>());
    }
}
