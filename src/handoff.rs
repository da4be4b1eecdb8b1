//! Reconstruction hand-off: a cloud that meshes with crisp edges. Sharp points are replaced by
//! (or joined with) their consolidated positions, the result is farthest-point subsampled,
//! and normals are estimated by PCA and oriented consistently over the whole cloud, as Poisson
//! reconstruction (MeshLab, Open3D, PCL) needs.
//!
//! Orientation follows Hoppe et al. (1992): a k-nearest-neighbour graph weighted by
//! `1 − |n_i · n_j|` (plus a penalty for edges that leave the tangent planes, so that the tree
//! does not jump across thin sheets), a minimum spanning tree grown from the point farthest from its
//! component's centroid (whose normal is turned away from that centroid, hence outward on a
//! closed part), and normals flipped to agree along the tree. Each connected component of the
//! graph is oriented on its own, so disjoint parts are all outward.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Matrix3;

use crate::detect::Features;
use crate::geometry::cloud::{Attribute, CloudError, PointCloud};
use crate::geometry::neighbors::{NeighborError, NeighborIndex, farthest_point_sampling};

/// Unit PCA normals (smallest-eigenvalue direction of each point's k-neighbourhood covariance),
/// unoriented.
///
/// # Errors
/// An empty cloud or `k == 0`.
pub fn estimate_normals(points: &[[f32; 3]], k: usize) -> Result<Vec<[f32; 3]>, NeighborError> {
    let index = NeighborIndex::new(points)?;
    index.map_knn(points, k, |_, nb| {
        let n = nb.len() as f64;
        let q: Vec<nalgebra::Vector3<f64>> = nb
            .iter()
            .map(|x| {
                let p = points[x.0 as usize];
                nalgebra::Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
            })
            .collect();
        let mean = q.iter().sum::<nalgebra::Vector3<f64>>() / n;
        let mut c = Matrix3::zeros();
        for p in &q {
            let d = p - mean;
            c += d * d.transpose();
        }
        let e = c.symmetric_eigen();
        let v = e.eigenvectors.column(e.eigenvalues.imin()).into_owned();
        let l = v.norm();
        if l > 0.0 { [(v.x / l) as f32, (v.y / l) as f32, (v.z / l) as f32] } else { [0.0, 0.0, 1.0] }
    })
}

#[derive(PartialEq)]
struct Edge(f32, u32, u32);

impl Eq for Edge {}

impl PartialOrd for Edge {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Edge {
    // A min-heap on the weight, ties by index for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then_with(|| other.2.cmp(&self.2)).then_with(|| other.1.cmp(&self.1))
    }
}

fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Hoppe's `1 − |n_i · n_j|`, plus how far each point lies off the other's tangent plane
/// (relative to their distance): an edge across a thin sheet joins nearly antiparallel normals,
/// which the plain weight would rate as perfectly consistent and so flip one side inwards.
fn edge_weight(pi: &[f32; 3], pj: &[f32; 3], ni: &[f32; 3], nj: &[f32; 3]) -> f32 {
    let d = [pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]];
    let l = dot(&d, &d).sqrt();
    let off = if l > 0.0 { (dot(&d, ni).abs() + dot(&d, nj).abs()) / l } else { 0.0 };
    1.0 - dot(ni, nj).abs() + off
}

/// Orients `normals` consistently (see the module docs), in place.
///
/// # Errors
/// An empty cloud or `k == 0`.
pub fn orient_normals(points: &[[f32; 3]], normals: &mut [[f32; 3]], k: usize) -> Result<(), NeighborError> {
    let n = points.len();
    let index = NeighborIndex::new(points)?;
    let nb = index.knn_all(k.max(2))?;
    // Symmetric adjacency from the kNN graph.
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for i in 0..n {
        for &j in &nb.of(i)[1..] {
            adj[i].push(j);
            adj[j as usize].push(i as u32);
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    let mut done = vec![false; n];
    // Components in index order; each grown from its extreme point.
    let mut comp = vec![u32::MAX; n];
    let mut ncomp = 0;
    for s in 0..n {
        if comp[s] != u32::MAX {
            continue;
        }
        let mut stack = vec![s];
        comp[s] = ncomp;
        let mut members = Vec::new();
        while let Some(i) = stack.pop() {
            members.push(i);
            for &j in &adj[i] {
                if comp[j as usize] == u32::MAX {
                    comp[j as usize] = ncomp;
                    stack.push(j as usize);
                }
            }
        }
        ncomp += 1;
        let c = members
            .iter()
            .fold([0f64; 3], |acc, &i| [0, 1, 2].map(|a| acc[a] + points[i][a] as f64))
            .map(|x| x / members.len() as f64);
        let d2 = |i: usize| (0..3).map(|a| (points[i][a] as f64 - c[a]).powi(2)).sum::<f64>();
        let root = members.iter().copied().max_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(b.cmp(&a))).unwrap_or(s);
        let out = [0, 1, 2].map(|a| (points[root][a] as f64 - c[a]) as f32);
        if dot(&normals[root], &out) < 0.0 {
            normals[root] = normals[root].map(|x| -x);
        }
        // Prim's algorithm from the root.
        done[root] = true;
        let mut heap = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<Edge>, i: usize, normals: &[[f32; 3]], done: &[bool]| {
            for &j in &adj[i] {
                let ju = j as usize;
                if !done[ju] {
                    heap.push(Edge(edge_weight(&points[i], &points[ju], &normals[i], &normals[ju]), i as u32, j));
                }
            }
        };
        push(&mut heap, root, normals, &done);
        while let Some(Edge(_, i, j)) = heap.pop() {
            let j = j as usize;
            if done[j] {
                continue;
            }
            done[j] = true;
            if dot(&normals[i as usize], &normals[j]) < 0.0 {
                normals[j] = normals[j].map(|x| -x);
            }
            push(&mut heap, j, normals, &done);
        }
    }
    Ok(())
}

/// How consolidated sharp points enter the hand-off cloud.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SharpPoints {
    /// Sharp points are moved to their consolidated positions.
    Replace,
    /// Consolidated positions are added next to the original points.
    Join,
}

/// Neighbours of the PCA normals of the hand-off cloud, at every entry point's default.
pub const DEFAULT_NORMAL_K: usize = 12;
/// Seed of the hand-off's farthest-point subsample, at every entry point's default.
pub const DEFAULT_SEED: u64 = 0;

/// The reconstruction-ready cloud: positions (consolidated per `mode`), farthest-point
/// subsampled to `n_points` (all when `None`), PCA normals from `k` neighbours of the input
/// surface oriented consistently (a consolidated point keeps its original point's normal), and
/// a `sharp` attribute (uchar).
///
/// # Errors
/// When the cloud is empty or inconsistent with `features`.
pub fn handoff_cloud(
    input: &PointCloud,
    features: &Features,
    mode: SharpPoints,
    n_points: Option<usize>,
    k: usize,
    seed: u64,
) -> Result<PointCloud, HandoffError> {
    // Normals come from the input surface: a consolidated point lies on a crease, where its own
    // neighbourhood is a line and has no normal, so it keeps the normal of the point it came from.
    let mut base_normals = estimate_normals(input.positions(), k)?;
    orient_normals(input.positions(), &mut base_normals, k)?;
    let sharp = &features.detection.sharp;
    let (mut pts, mut normals, mut flags): (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<bool>) = match mode {
        SharpPoints::Replace => (features.consolidated.clone(), base_normals, sharp.clone()),
        SharpPoints::Join => {
            let mut p = input.positions().to_vec();
            let mut n = base_normals.clone();
            let mut f = vec![false; p.len()];
            for (i, &s) in sharp.iter().enumerate() {
                if s {
                    p.push(features.consolidated[i]);
                    n.push(base_normals[i]);
                    f.push(true);
                }
            }
            (p, n, f)
        }
    };
    if let Some(m) = n_points.filter(|&m| m < pts.len()) {
        let keep = farthest_point_sampling(&pts, m, seed);
        pts = keep.iter().map(|&i| pts[i]).collect();
        normals = keep.iter().map(|&i| normals[i]).collect();
        flags = keep.iter().map(|&i| flags[i]).collect();
    }
    let mut out = PointCloud::try_new(pts)?;
    out.set_frame_of(input);
    out.set_normals(Some(normals))?;
    out.add_attribute(Attribute::from_u8("sharp", flags.iter().map(|&s| s as u8).collect()))?;
    Ok(out)
}

/// Errors of the hand-off.
#[derive(Debug, thiserror::Error)]
pub enum HandoffError {
    /// Neighbourhoods failed (empty cloud).
    #[error(transparent)]
    Neighbors(#[from] NeighborError),
    /// The output cloud would be inconsistent.
    #[error(transparent)]
    Cloud(#[from] CloudError),
}

/// Settings of MeshLab's "Surface Reconstruction: Screened Poisson" filter, with MeshLab's own
/// defaults. MeshLab refuses a script whose filter does not list every parameter, so
/// [`screened_poisson_mlx`] writes all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoissonParams {
    /// Reconstruction depth (octree levels).
    pub depth: u32,
    /// Depth below which the octree is complete.
    pub full_depth: u32,
    /// Depth up to which conjugate gradients are used.
    pub cg_depth: u32,
    /// Reconstruction cube diameter over the samples' bounding cube diameter.
    pub scale: f32,
    /// Minimum samples per octree node.
    pub samples_per_node: f32,
    /// Interpolation (screening) weight.
    pub point_weight: f32,
    /// Gauss–Seidel relaxations per level.
    pub iters: u32,
}

impl Default for PoissonParams {
    fn default() -> Self {
        PoissonParams {
            depth: 8,
            full_depth: 5,
            cg_depth: 0,
            scale: 1.1,
            samples_per_node: 1.5,
            point_weight: 4.0,
            iters: 8,
        }
    }
}

/// A MeshLab filter script (`.mlx`) that runs Screened Poisson reconstruction on the loaded
/// cloud (run with `meshlabserver -i CLOUD.ply -o MESH.ply -s SCRIPT.mlx`).
pub fn screened_poisson_mlx(p: &PoissonParams) -> String {
    let param = |name: &str, ty: &str, value: String, desc: &str| {
        format!(
            "  <Param name=\"{name}\" type=\"{ty}\" value=\"{value}\" description=\"{desc}\" tooltip=\"{desc}\"/>\n"
        )
    };
    let mut s = String::from(
        "<!DOCTYPE FilterScript>\n<FilterScript>\n <filter name=\"Surface Reconstruction: Screened Poisson\">\n",
    );
    s += &param("visibleLayer", "RichBool", "false".into(), "Merge all visible layers");
    s += &param("depth", "RichInt", p.depth.to_string(), "Reconstruction Depth");
    s += &param("fullDepth", "RichInt", p.full_depth.to_string(), "Adaptive Octree Depth");
    s += &param("cgDepth", "RichInt", p.cg_depth.to_string(), "Conjugate Gradients Depth");
    s += &param("scale", "RichFloat", p.scale.to_string(), "Scale Factor");
    s += &param("samplesPerNode", "RichFloat", p.samples_per_node.to_string(), "Minimum Number of Samples");
    s += &param("pointWeight", "RichFloat", p.point_weight.to_string(), "Interpolation Weight");
    s += &param("iters", "RichInt", p.iters.to_string(), "Gauss-Seidel Relaxations");
    s += &param("confidence", "RichBool", "false".into(), "Confidence Flag");
    s += &param("preClean", "RichBool", "false".into(), "Pre-Clean");
    s += " </filter>\n</FilterScript>\n";
    s
}
