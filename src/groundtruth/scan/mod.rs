//! A virtual scanner: scan-like point clouds of a mesh, for training and evaluation beside
//! area-uniform sampling. A user's cloud comes from a scanner, not from a uniform draw.
//!
//! Each cloud is taken from 1–4 viewpoints on a sphere around the part (normalised frame:
//! the part in [-1, 1]^3, scanners at distance 2.5–4). A scanner casts rays uniformly over
//! the solid angle the part's bounding sphere covers, so the density falls with range² and
//! with the incidence angle, and faces the scanner cannot see stay empty (occlusion). A hit
//! is kept with probability `clamp((cos θ − c₀) / (c₁ − c₀))` for the angle θ between the ray
//! and the face normal (dropout at grazing angles), and moved along its ray by Gaussian noise
//! whose deviation grows with range (`noise · range / distance`, so `noise` is the deviation
//! at the part's centre). A share of the points are outliers, uniform in the part's bounding
//! box, as stray returns are. The same seed gives the same cloud.

pub mod bvh;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::mesh::TriMesh;
use bvh::Bvh;

/// Options of [`scan_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScanParams {
    /// Fewest and most viewpoints (each cloud draws its number uniformly).
    pub views: (usize, usize),
    /// Range of the scanners' distances from the part's centre (normalised units).
    pub distance: (f64, f64),
    /// Deviation of the noise along the ray at the part's centre (normalised units).
    pub noise: f64,
    /// Incidence cosines below which every hit drops out, and above which none does.
    pub grazing: (f64, f64),
    /// Share of the returned points that are outliers.
    pub outliers: f64,
}

impl Default for ScanParams {
    fn default() -> Self {
        ScanParams { views: (1, 4), distance: (2.5, 4.0), noise: 0.01, grazing: (0.1, 0.4), outliers: 0.005 }
    }
}

/// Why a scan could not be taken.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScanError {
    /// The mesh has no triangle or no extent.
    #[error("the mesh has no triangle with area to scan")]
    EmptyMesh,
    /// An option is out of range.
    #[error("scan option {0}")]
    Params(String),
    /// The rays found too few points (a part almost entirely hidden or grazed).
    #[error("{rays} rays gave {got} of the {wanted} points asked for")]
    TooFewHits {
        /// Rays cast.
        rays: usize,
        /// Points kept.
        got: usize,
        /// Points asked for.
        wanted: usize,
    },
}

impl ScanParams {
    fn check(&self) -> Result<(), ScanError> {
        let bad = |m: &str| Err(ScanError::Params(m.to_string()));
        if self.views.0 == 0 || self.views.0 > self.views.1 || self.views.1 > 64 {
            return bad("views: need 1 <= fewest <= most <= 64");
        }
        let (near, far) = self.distance;
        if !(near.is_finite() && far.is_finite() && near > 1.8 && near <= far) {
            return bad("distance: need 1.8 < nearest <= farthest (outside the part's bounding sphere)");
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad("noise: need a finite value >= 0");
        }
        let (c0, c1) = self.grazing;
        if !((0.0..1.0).contains(&c0) && c0 < c1 && c1 <= 1.0) {
            return bad("grazing: need 0 <= c0 < c1 <= 1");
        }
        if !(0.0..0.5).contains(&self.outliers) {
            return bad("outliers: need a share in [0, 0.5)");
        }
        Ok(())
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A unit vector uniform on the sphere.
fn unit(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let z = 2.0 * rng.random::<f64>() - 1.0;
    let a = std::f64::consts::TAU * rng.random::<f64>();
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * a.cos(), r * a.sin(), z]
}

/// A unit vector uniform in the cone of half-angle `acos(cos_max)` about unit `axis`.
fn in_cone(rng: &mut ChaCha8Rng, axis: [f64; 3], cos_max: f64) -> [f64; 3] {
    let z = 1.0 - rng.random::<f64>() * (1.0 - cos_max);
    let a = std::f64::consts::TAU * rng.random::<f64>();
    let r = (1.0 - z * z).max(0.0).sqrt();
    // An orthonormal frame about the axis.
    let h = if axis[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let mut u = [axis[1] * h[2] - axis[2] * h[1], axis[2] * h[0] - axis[0] * h[2], axis[0] * h[1] - axis[1] * h[0]];
    let l = norm(u);
    u = u.map(|x| x / l);
    let w = [axis[1] * u[2] - axis[2] * u[1], axis[2] * u[0] - axis[0] * u[2], axis[0] * u[1] - axis[1] * u[0]];
    [0, 1, 2].map(|k| axis[k] * z + (u[k] * a.cos() + w[k] * a.sin()) * r)
}

/// A standard normal deviate (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u = rng.random::<f64>().max(1e-300);
    let v = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn face_normal(m: &TriMesh, t: usize) -> [f64; 3] {
    let [a, b, c] = m.triangles[t].map(|i| m.vertices[i as usize].map(f64::from));
    let (u, v) = ([0, 1, 2].map(|k| b[k] - a[k]), [0, 1, 2].map(|k| c[k] - a[k]));
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let l = norm(n).max(1e-300);
    n.map(|x| x / l)
}

/// `n` scan-like points of `mesh` (expected in the normalised frame: centred, about [-1, 1]^3),
/// deterministic for `seed`; see the module documentation for the model.
///
/// # Errors
/// [`ScanError`] for an empty mesh, options out of range, or a part that returns fewer than
/// `n` points after `64·n` rays.
///
/// # Example
/// ```
/// use sfcnet::{geometry::mesh::TriMesh, groundtruth::scan::{scan_mesh, ScanParams}};
/// let cube = TriMesh::cuboid([1.0, 1.0, 1.0]);
/// let pts = scan_mesh(&cube, 2000, &ScanParams::default(), 1).unwrap();
/// assert_eq!(pts.len(), 2000);
/// ```
pub fn scan_mesh(mesh: &TriMesh, n: usize, params: &ScanParams, seed: u64) -> Result<Vec<[f32; 3]>, ScanError> {
    params.check()?;
    let area: f64 = (0..mesh.triangles.len()).map(|t| mesh.triangle_area(t)).sum();
    if mesh.triangles.is_empty() || area.is_nan() || area <= 0.0 {
        return Err(ScanError::EmptyMesh);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for v in &mesh.vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k] as f64);
            hi[k] = hi[k].max(v[k] as f64);
        }
    }
    let center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let radius = 0.5 * norm([0, 1, 2].map(|k| hi[k] - lo[k])).max(1e-9);
    let bvh = Bvh::new(mesh);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let views = params.views.0 + (rng.random::<u64>() % (params.views.1 - params.views.0 + 1) as u64) as usize;
    let scanners: Vec<([f64; 3], f64)> = (0..views)
        .map(|_| {
            let d = params.distance.0 + (params.distance.1 - params.distance.0) * rng.random::<f64>();
            let u = unit(&mut rng);
            ([0, 1, 2].map(|k| center[k] + u[k] * d), d)
        })
        .collect();
    let outliers = (n as f64 * params.outliers).round() as usize;
    let wanted = n - outliers;
    let mut pts: Vec<[f32; 3]> = Vec::with_capacity(n);
    let max_rays = 64 * n.max(1);
    let mut rays = 0;
    while pts.len() < wanted && rays < max_rays {
        // Scanners take turns, so that every view contributes in proportion to what it sees.
        let (origin, dist) = scanners[rays % views];
        rays += 1;
        let axis = [0, 1, 2].map(|k| (center[k] - origin[k]) / dist);
        let cos_max = (1.0 - (radius / dist).powi(2)).max(0.0).sqrt();
        let dir = in_cone(&mut rng, axis, cos_max);
        let noise = gauss(&mut rng);
        let keep = rng.random::<f64>();
        let Some(hit) = bvh.first_hit(origin, dir, 1e-9) else { continue };
        let nrm = face_normal(mesh, hit.triangle);
        let cos = (nrm[0] * dir[0] + nrm[1] * dir[1] + nrm[2] * dir[2]).abs();
        let (c0, c1) = params.grazing;
        if keep >= ((cos - c0) / (c1 - c0)).clamp(0.0, 1.0) {
            continue;
        }
        let t = hit.t + noise * params.noise * hit.t / dist;
        pts.push([0, 1, 2].map(|k| (origin[k] + dir[k] * t) as f32));
    }
    if pts.len() < wanted {
        return Err(ScanError::TooFewHits { rays, got: pts.len(), wanted });
    }
    for _ in 0..outliers {
        pts.push([0, 1, 2].map(|k| (lo[k] + (hi[k] - lo[k]) * rng.random::<f64>()) as f32));
    }
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_free_scans_lie_on_the_surface_and_see_only_the_near_side() {
        let cube = TriMesh::cuboid([1.0, 1.0, 1.0]);
        let p = ScanParams { views: (1, 1), noise: 0.0, outliers: 0.0, ..Default::default() };
        let pts = scan_mesh(&cube, 3000, &p, 3).unwrap();
        // On the surface of the cube of half-side 1 (box_mesh takes half-extents).
        for q in &pts {
            let m = q.iter().fold(0.0f32, |a, c| a.max(c.abs()));
            assert!((m - 1.0).abs() < 1e-5, "{q:?}");
        }
        // One viewpoint outside a convex part sees at most three faces: some face is empty.
        let faces_seen = (0..6)
            .filter(|&f| {
                let (axis, sign) = (f / 2, if f % 2 == 0 { 1.0 } else { -1.0 });
                pts.iter().any(|q| (q[axis] - sign).abs() < 1e-5)
            })
            .count();
        assert!((1..=3).contains(&faces_seen), "{faces_seen}");
    }

    #[test]
    fn same_seed_same_cloud_and_outliers_counted() {
        let cube = TriMesh::cuboid([1.0, 0.5, 0.8]);
        let p = ScanParams { outliers: 0.01, ..Default::default() };
        let a = scan_mesh(&cube, 2000, &p, 9).unwrap();
        assert_eq!(a, scan_mesh(&cube, 2000, &p, 9).unwrap());
        assert_ne!(a, scan_mesh(&cube, 2000, &p, 10).unwrap());
        let off = a
            .iter()
            .filter(|q| {
                let d = [(q[0].abs() - 1.0).abs(), (q[1].abs() - 0.5).abs(), (q[2].abs() - 0.8).abs()];
                d.iter().all(|&x| x > 0.05)
            })
            .count();
        // 20 outliers, most of them well inside or off the box's faces; noisy surface points
        // stay within a few deviations of a face.
        assert!((10..=20).contains(&off), "{off}");
    }

    #[test]
    fn bad_options_and_empty_meshes_are_refused() {
        let cube = TriMesh::cuboid([1.0, 1.0, 1.0]);
        let bad = ScanParams { views: (0, 2), ..Default::default() };
        assert!(matches!(scan_mesh(&cube, 10, &bad, 1), Err(ScanError::Params(_))));
        let inside = ScanParams { distance: (1.0, 3.0), ..Default::default() };
        assert!(matches!(scan_mesh(&cube, 10, &inside, 1), Err(ScanError::Params(_))));
        let empty = TriMesh { vertices: vec![], triangles: vec![], normals: None };
        assert_eq!(scan_mesh(&empty, 10, &ScanParams::default(), 1), Err(ScanError::EmptyMesh));
    }
}
