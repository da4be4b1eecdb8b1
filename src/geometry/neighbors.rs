//! Neighbourhoods: k-nearest and radius queries on a `kiddo` k-d tree, run in parallel with
//! `rayon`, and farthest-point sampling.
//!
//! Conventions: a point's own index is part of its kNN result (it is at distance 0), so `k`
//! neighbours mean the point and its `k - 1` closest others, as covariance analysis uses them.
//! Asking for more neighbours than the cloud has returns the whole cloud (the effective `k` is
//! reported). Within a result, equal distances are ordered by index, so results are
//! deterministic for a given cloud.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use thiserror::Error;

/// Errors of neighbourhood queries.
#[derive(Debug, Error, PartialEq)]
pub enum NeighborError {
    /// The cloud has no point.
    #[error("cannot build neighbourhoods on an empty cloud")]
    Empty,
    /// `k` is zero.
    #[error("k must be at least 1")]
    ZeroK,
    /// A coordinate is NaN or infinite.
    #[error("point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// The k-d tree could not be built.
    #[error("k-d tree construction failed: {0}")]
    Tree(String),
    /// A radius is negative or not finite.
    #[error("radius {0} must be finite and non-negative")]
    BadRadius(f32),
}

/// A k-d tree over a cloud's positions.
pub struct NeighborIndex {
    tree: ImmutableKdTree<f32, 3>,
    points: Vec<[f32; 3]>,
}

/// Fixed-`k` neighbourhoods of every query point, stored flat (`k` entries per query, nearest
/// first).
#[derive(Debug, Clone, PartialEq)]
pub struct Neighborhoods {
    /// Neighbours per query (the requested `k`, clamped to the cloud size).
    pub k: usize,
    /// Neighbour indices, `k` per query.
    pub indices: Vec<u32>,
    /// Squared distances, `k` per query.
    pub dist2: Vec<f32>,
}

impl Neighborhoods {
    /// Number of queries.
    pub fn len(&self) -> usize {
        self.indices.len().checked_div(self.k).unwrap_or(0)
    }

    /// Whether there is no query.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The neighbour indices of query `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// The squared distances of query `i`'s neighbours.
    pub fn dist2_of(&self, i: usize) -> &[f32] {
        &self.dist2[i * self.k..(i + 1) * self.k]
    }
}

fn sq(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

impl NeighborIndex {
    /// Builds the index.
    ///
    /// # Errors
    /// An empty cloud or a non-finite coordinate.
    pub fn new(points: &[[f32; 3]]) -> Result<Self, NeighborError> {
        check_points(points)?;
        let tree = ImmutableKdTree::new_from_slice(points).map_err(|e| NeighborError::Tree(e.to_string()))?;
        Ok(NeighborIndex { tree, points: points.to_vec() })
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the index is empty (never true: construction rejects empty clouds).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The indexed points.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// `(index, d²)` of `items` within `max_d2` of `q`, with distances recomputed exactly from the
    /// stored points, nearest first, ties by index.
    fn sorted_hits(&self, q: &[f32; 3], items: impl Iterator<Item = u32>, max_d2: f32) -> Vec<(u32, f32)> {
        let mut res: Vec<(u32, f32)> =
            items.map(|i| (i, sq(q, &self.points[i as usize]))).filter(|&(_, d)| d <= max_d2).collect();
        res.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        res
    }

    /// The `k` nearest indexed points to `q`, nearest first, ties by index, as `(index, d²)`.
    pub fn knn_one(&self, q: &[f32; 3], k: usize) -> Vec<(u32, f32)> {
        let k = k.min(self.points.len());
        let Some(nz) = NonZeroUsize::new(k) else {
            return Vec::new();
        };
        let hits = self.tree.query(q).nearest_n::<SquaredEuclidean<f32>>(nz).execute();
        self.sorted_hits(q, hits.into_iter().map(|r| r.item), f32::INFINITY)
    }

    /// kNN of every indexed point (each point is its own first neighbour), in parallel.
    ///
    /// # Errors
    /// `k == 0`.
    pub fn knn_all(&self, k: usize) -> Result<Neighborhoods, NeighborError> {
        self.knn(&self.points, k)
    }

    /// kNN of arbitrary query points, in parallel, stored flat.
    pub fn knn(&self, queries: &[[f32; 3]], k: usize) -> Result<Neighborhoods, NeighborError> {
        let rows = self.map_knn(queries, k, |_, nb| nb.to_vec())?;
        let k = k.min(self.points.len());
        let mut indices = Vec::with_capacity(queries.len() * k);
        let mut dist2 = Vec::with_capacity(queries.len() * k);
        for row in rows {
            indices.extend(row.iter().map(|r| r.0));
            dist2.extend(row.iter().map(|r| r.1));
        }
        Ok(Neighborhoods { k, indices, dist2 })
    }

    /// Applies `f(query index, neighbours)` to the kNN of every query, in parallel, without
    /// storing the neighbourhoods (memory stays at one result per query).
    ///
    /// Queries run in Morton (Z-curve) order so that consecutive queries touch the same tree
    /// leaves (measured 1.2–1.5× faster than file order on a shuffled 1M-point cloud); the
    /// results come back in the order of `queries`.
    ///
    /// # Errors
    /// `k == 0`.
    pub fn map_knn<T, F>(&self, queries: &[[f32; 3]], k: usize, f: F) -> Result<Vec<T>, NeighborError>
    where
        T: Send,
        F: Fn(usize, &[(u32, f32)]) -> T + Sync,
    {
        if k == 0 {
            return Err(NeighborError::ZeroK);
        }
        let order = morton_order(queries);
        let k_eff = k.min(self.points.len());
        // Within a chunk, consecutive queries are close on the Morton curve, and the previous
        // query's k neighbours bound this one's: its k-th distance is at most r_prev + |q - q_prev|
        // (triangle inequality). Querying within that radius prunes the tree walk and stays exact;
        // kiddo's unsorted mode then skips its own ordering (we sort the k hits ourselves). Both
        // together measured 1.45× faster than an unbounded sorted query at 1M points.
        let sorted: Vec<T> = order
            .par_chunks(KNN_CHUNK)
            .flat_map_iter(|chunk| {
                let mut prev: Option<([f32; 3], f32)> = None;
                chunk
                    .iter()
                    .map(|&qi| {
                        let q = &queries[qi as usize];
                        let hits = match prev {
                            Some((pq, r)) => {
                                let bound = (r + sq(q, &pq).sqrt()) * (1.0 + 1e-5) + f32::MIN_POSITIVE;
                                let h = self.knn_within(q, k_eff, bound * bound);
                                if h.len() == k_eff { h } else { self.knn_one(q, k_eff) }
                            }
                            None => self.knn_one(q, k_eff),
                        };
                        prev = hits.last().map(|&(_, d2)| (*q, d2.sqrt()));
                        f(qi as usize, &hits)
                    })
                    .collect::<Vec<T>>()
            })
            .collect();
        let mut slots: Vec<Option<T>> = std::iter::repeat_with(|| None).take(queries.len()).collect();
        for (&qi, v) in order.iter().zip(sorted) {
            slots[qi as usize] = Some(v);
        }
        Ok(slots.into_iter().flatten().collect())
    }

    /// The `k` nearest indexed points within squared distance `max_d2` of `q` (fewer when the
    /// ball holds fewer), ordered as [`NeighborIndex::knn_one`]: the `k` nearest filtered to the
    /// ball, found without walking the tree beyond it.
    pub fn knn_within(&self, q: &[f32; 3], k: usize, max_d2: f32) -> Vec<(u32, f32)> {
        // kiddo reserves room for `k` results up front.
        let Some(nz) = NonZeroUsize::new(k.min(self.points.len())) else {
            return Vec::new();
        };
        let hits = self.tree.query(q).nearest_n::<SquaredEuclidean<f32>>(nz).within(max_d2).unsorted().execute();
        self.sorted_hits(q, hits.into_iter().map(|r| r.item), max_d2)
    }

    /// All indexed points within `radius` of `q` (inclusive), nearest first, ties by index.
    pub fn radius(&self, q: &[f32; 3], radius: f32) -> Result<Vec<(u32, f32)>, NeighborError> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(NeighborError::BadRadius(radius));
        }
        let r2 = radius * radius;
        let hits = self.tree.query(q).within::<SquaredEuclidean<f32>>(r2).execute();
        Ok(self.sorted_hits(q, hits.into_iter().map(|r| r.item), r2))
    }
}

/// Queries per parallel work item in [`NeighborIndex::map_knn`]; each chunk carries its own
/// distance bound from query to query.
const KNN_CHUNK: usize = 512;

/// Spreads the low 21 bits of `v` so that two zero bits separate each.
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f00000000ffff;
    x = (x | (x << 16)) & 0x1f0000ff0000ff;
    x = (x | (x << 8)) & 0x100f00f00f00f00f;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3;
    (x | (x << 2)) & 0x1249249249249249
}

/// Checks that a cloud to be indexed is not empty and has finite coordinates only.
///
/// # Errors
/// [`NeighborError::Empty`] or [`NeighborError::NonFinite`] naming the first bad point.
pub fn check_points(points: &[[f32; 3]]) -> Result<(), NeighborError> {
    if points.is_empty() {
        return Err(NeighborError::Empty);
    }
    match points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(i) => Err(NeighborError::NonFinite(i)),
        None => Ok(()),
    }
}

/// Indices of `points` sorted along a 3D Morton curve over their bounding box (ties by index).
pub fn morton_order(points: &[[f32; 3]]) -> Vec<u32> {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f32, f32::max);
    let scale = if ext > 0.0 { ((1u64 << 21) - 1) as f32 / ext } else { 0.0 };
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let q = |a: usize| (((p[a] - lo[a]) * scale) as u64).min((1 << 21) - 1);
            (spread3(q(0)) | (spread3(q(1)) << 1) | (spread3(q(2)) << 2), i as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Farthest-point sampling: `m` indices, the first drawn by `seed`, each next one the point
/// farthest from those chosen (ties to the lowest index). `m` is clamped to the cloud size.
/// O(n·m) time, O(n) memory; the distance update runs in parallel.
///
/// # Example
/// ```
/// let pts = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [1.0, 0.0, 0.0]];
/// let s = sfcnet::geometry::neighbors::farthest_point_sampling(&pts, 2, 7);
/// assert_eq!(s.len(), 2);
/// ```
pub fn farthest_point_sampling(points: &[[f32; 3]], m: usize, seed: u64) -> Vec<usize> {
    let n = points.len();
    let m = m.min(n);
    if m == 0 {
        return Vec::new();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let first = rng.random_range(0..n);
    let mut chosen = Vec::with_capacity(m);
    chosen.push(first);
    // Chosen points hold -inf so that they are never chosen again, even among duplicates.
    let mut d = vec![f32::INFINITY; n];
    d[first] = f32::NEG_INFINITY;
    let mut last = first;
    while chosen.len() < m {
        let lp = points[last];
        let (best, _) = d
            .par_iter_mut()
            .enumerate()
            .map(|(i, di)| {
                *di = di.min(sq(&points[i], &lp));
                (i, *di)
            })
            .reduce(
                || (usize::MAX, f32::NEG_INFINITY),
                |a, b| {
                    if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a }
                },
            );
        d[best] = f32::NEG_INFINITY;
        chosen.push(best);
        last = best;
    }
    chosen
}
