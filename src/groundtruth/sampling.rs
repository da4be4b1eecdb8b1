//! Area-uniform sampling of points on triangle meshes, seeded, and the normalisation of a
//! ground-truth model (mesh and curves together) into the [-1,1]^3 frame.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::curves::V3;
use crate::geometry::mesh::TriMesh;
use crate::geometry::normalize::{Normalization, NormalizeError};
use crate::groundtruth::abc::GroundTruth;

/// `n` points drawn area-uniformly on `mesh` (triangle by area, then uniform barycentric
/// coordinates), deterministic for `seed`. Degenerate (zero-area) triangles are never drawn; a
/// mesh with no area gives its vertices cyclically.
///
/// # Example
/// ```
/// use sfcnet::geometry::mesh::TriMesh;
/// let m = TriMesh { vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
///                   triangles: vec![[0, 1, 2]], normals: None };
/// let p = sfcnet::groundtruth::sampling::sample_mesh(&m, 100, 1);
/// assert!(p.iter().all(|q| q[2] == 0.0 && q[0] + q[1] <= 1.0 + 1e-6));
/// ```
pub fn sample_mesh(mesh: &TriMesh, n: usize, seed: u64) -> Vec<[f32; 3]> {
    sample_mesh_with_normals(mesh, n, seed).0
}

/// [`sample_mesh`] with each point's face normal (unit, following the triangle's winding:
/// outward for a consistently oriented closed mesh). The points are the same as
/// [`sample_mesh`]'s for the same seed.
pub fn sample_mesh_with_normals(mesh: &TriMesh, n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let mut cdf = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0f64;
    for t in 0..mesh.triangles.len() {
        total += mesh.triangle_area(t);
        cdf.push(total);
    }
    if total.is_nan() || total <= 0.0 || mesh.vertices.is_empty() {
        let pts: Vec<[f32; 3]> =
            (0..n).filter_map(|i| mesh.vertices.get(i % mesh.vertices.len().max(1)).copied()).collect();
        let normals = vec![[0.0; 3]; pts.len()];
        return (pts, normals);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let r = rng.random::<f64>() * total;
            let t = cdf.partition_point(|&c| c <= r).min(cdf.len() - 1);
            let [a, b, c] = mesh.triangles[t].map(|i| mesh.vertices[i as usize].map(f64::from));
            let (u, v) = (rng.random::<f64>(), rng.random::<f64>());
            let su = u.sqrt();
            let (wa, wb, wc) = (1.0 - su, su * (1.0 - v), su * v);
            let p = [0, 1, 2].map(|k| (wa * a[k] + wb * b[k] + wc * c[k]) as f32);
            let (e1, e2) = ([0, 1, 2].map(|k| b[k] - a[k]), [0, 1, 2].map(|k| c[k] - a[k]));
            let nv = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
            let l = (nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]).sqrt().max(1e-300);
            (p, nv.map(|x| (x / l) as f32))
        })
        .unzip()
}

impl GroundTruth {
    /// The model in its normalised frame: the mesh's bounding box centred at the origin and
    /// scaled by half its longest side, curves transformed alike. Returns the transform too.
    pub fn normalized(&self) -> Result<(GroundTruth, Normalization), NormalizeError> {
        let norm = Normalization::fit(&self.mesh.vertices)?;
        let center = V3::new(norm.center[0], norm.center[1], norm.center[2]);
        let mesh = TriMesh {
            vertices: norm.apply_all(&self.mesh.vertices),
            triangles: self.mesh.triangles.clone(),
            normals: self.mesh.normals.clone(),
        };
        let curves = self.curves.iter().map(|c| c.normalized(&center, norm.scale)).collect();
        let smooth = self.smooth.iter().map(|c| c.normalized(&center, norm.scale)).collect();
        let gt = GroundTruth {
            mesh,
            curves,
            unsupported: self.unsupported.clone(),
            smooth,
            smooth_skipped: self.smooth_skipped,
        };
        Ok((gt, norm))
    }
}
