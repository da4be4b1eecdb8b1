//! A bounding-volume hierarchy over a triangle mesh for first-hit ray queries (the virtual
//! scanner's only query). Median splits on the longest axis of the centroids' box; leaves of
//! at most [`LEAF`] triangles; Möller–Trumbore intersection in f64.
//!
//! Written here rather than taken from a geometry crate: one query on one mesh type does not
//! justify a second linear-algebra stack in the build.

use crate::geometry::mesh::TriMesh;

/// Largest number of triangles in a leaf.
pub const LEAF: usize = 4;

struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Leaf: `start..start + count` in `order`; inner: children `start` and `start + 1`.
    start: u32,
    count: u32,
}

/// The first triangle a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f64,
    /// The triangle's index in the mesh.
    pub triangle: usize,
}

/// A BVH over the triangles of a mesh (which it copies as f64 corners).
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    tris: Vec<[[f64; 3]; 3]>,
}

fn corners(m: &TriMesh, t: usize) -> [[f64; 3]; 3] {
    m.triangles[t].map(|i| m.vertices[i as usize].map(f64::from))
}

impl Bvh {
    /// Builds the hierarchy; triangles naming missing vertices must not occur (the mesh
    /// readers refuse them).
    pub fn new(mesh: &TriMesh) -> Bvh {
        let tris: Vec<[[f64; 3]; 3]> = (0..mesh.triangles.len()).map(|t| corners(mesh, t)).collect();
        let centroids: Vec<[f64; 3]> =
            tris.iter().map(|c| [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k]) / 3.0)).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF + 1);
        nodes.push(Node { lo: [0.0; 3], hi: [0.0; 3], start: 0, count: 0 });
        // Explicit stack of (node, start, end): no recursion depth limit on big meshes.
        let mut stack = vec![(0usize, 0usize, tris.len())];
        while let Some((n, s, e)) = stack.pop() {
            let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            let (mut clo, mut chi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            for &t in &order[s..e] {
                for p in &tris[t as usize] {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                let c = centroids[t as usize];
                for k in 0..3 {
                    clo[k] = clo[k].min(c[k]);
                    chi[k] = chi[k].max(c[k]);
                }
            }
            nodes[n].lo = lo;
            nodes[n].hi = hi;
            let axis = (0..3).max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b]))).unwrap_or(0);
            if e - s <= LEAF || chi[axis] - clo[axis] <= 0.0 {
                nodes[n].start = s as u32;
                nodes[n].count = (e - s) as u32;
                continue;
            }
            let mid = s + (e - s) / 2;
            order[s..e].select_nth_unstable_by(mid - s, |&a, &b| {
                centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
            });
            let left = nodes.len();
            nodes.push(Node { lo: [0.0; 3], hi: [0.0; 3], start: 0, count: 0 });
            nodes.push(Node { lo: [0.0; 3], hi: [0.0; 3], start: 0, count: 0 });
            nodes[n].start = left as u32;
            nodes[n].count = 0;
            stack.push((left, s, mid));
            stack.push((left + 1, mid, e));
        }
        Bvh { nodes, order, tris }
    }

    /// The nearest hit of the ray `origin + t·dir`, `t > t_min` (`dir` need not be unit; `t` is
    /// in units of its length). `None` when the ray misses or the mesh is empty.
    pub fn first_hit(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let inv = dir.map(|d| 1.0 / d);
        let mut best: Option<Hit> = None;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let far = best.map_or(f64::INFINITY, |h| h.t);
            if !slab(node, origin, inv, t_min, far) {
                continue;
            }
            // Inner nodes have count 0; every leaf holds at least one triangle.
            if node.count > 0 {
                let s = node.start as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    if let Some(d) = intersect(&self.tris[t as usize], origin, dir)
                        && d > t_min
                        && best.is_none_or(|h| d < h.t)
                    {
                        best = Some(Hit { t: d, triangle: t as usize });
                    }
                }
            } else {
                stack.push(node.start as usize);
                stack.push(node.start as usize + 1);
            }
        }
        best
    }
}

/// Whether the ray's interval `(t0, t1)` meets the node's box.
fn slab(node: &Node, o: [f64; 3], inv: [f64; 3], t0: f64, t1: f64) -> bool {
    let (mut lo, mut hi) = (t0, t1);
    for k in 0..3 {
        let (mut a, mut b) = ((node.lo[k] - o[k]) * inv[k], (node.hi[k] - o[k]) * inv[k]);
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        // NaN (0 · ∞, a ray in the box's plane) leaves the interval unchanged.
        if a > lo {
            lo = a;
        }
        if b < hi {
            hi = b;
        }
        if lo > hi {
            return false;
        }
    }
    true
}

/// Möller–Trumbore: the ray parameter of the hit, or `None` (parallel or outside).
pub fn intersect(tri: &[[f64; 3]; 3], o: [f64; 3], d: [f64; 3]) -> Option<f64> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (e1, e2) = (sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = sub(o, tri[0]);
    let u = dot(s, p) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(d, q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(dot(e2, q) / det)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random triangles in a cube; random rays; the BVH's first hit equals brute force's.
    #[test]
    fn first_hit_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new(), normals: None };
        for t in 0..500u32 {
            let c: [f32; 3] = [0, 1, 2].map(|_| rng.random::<f32>() * 2.0 - 1.0);
            for _ in 0..3 {
                mesh.vertices.push([0, 1, 2].map(|k| c[k] + 0.2 * (rng.random::<f32>() - 0.5)));
            }
            mesh.triangles.push([3 * t, 3 * t + 1, 3 * t + 2]);
        }
        let bvh = Bvh::new(&mesh);
        let mut hits = 0;
        for _ in 0..2000 {
            let o: [f64; 3] = [0, 1, 2].map(|_| rng.random::<f64>() * 6.0 - 3.0);
            // Aimed at a point of the cloud's cube, so that many rays hit.
            let aim: [f64; 3] = [0, 1, 2].map(|_| rng.random::<f64>() * 2.0 - 1.0);
            let d = [0, 1, 2].map(|k| aim[k] - o[k]);
            let brute = (0..mesh.triangles.len())
                .filter_map(|t| intersect(&corners(&mesh, t), o, d).filter(|&x| x > 0.0).map(|x| (x, t)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = bvh.first_hit(o, d, 0.0).map(|h| (h.t, h.triangle));
            assert_eq!(got, brute);
            hits += usize::from(got.is_some());
        }
        assert!(hits > 200, "too few hits to test anything: {hits}");
    }

    #[test]
    fn axis_parallel_rays_and_empty_meshes() {
        let mesh = TriMesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2]],
            normals: None,
        };
        let bvh = Bvh::new(&mesh);
        let h = bvh.first_hit([0.25, 0.25, 5.0], [0.0, 0.0, -1.0], 0.0).unwrap();
        assert!((h.t - 5.0).abs() < 1e-12);
        assert!(bvh.first_hit([0.25, 0.25, 5.0], [0.0, 0.0, 1.0], 0.0).is_none());
        assert!(bvh.first_hit([2.0, 0.25, 5.0], [0.0, 0.0, -1.0], 0.0).is_none());
        let empty = Bvh::new(&TriMesh { vertices: vec![], triangles: vec![], normals: None });
        assert!(empty.first_hit([0.0; 3], [1.0, 0.0, 0.0], 0.0).is_none());
    }
}
