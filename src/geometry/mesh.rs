//! Triangle meshes, as read from OBJ: the ground-truth surfaces of CAD models.

use crate::geometry::cloud::PointCloud;

/// An indexed triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles as vertex indices (counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex normals, when the file gives exactly one per vertex (`vn` count = `v` count
    /// and faces use the same index for both).
    pub normals: Option<Vec<[f32; 3]>>,
}

impl TriMesh {
    /// The axis-aligned box `[-h, h]` (half-extents `h`) centred at the origin, as 12
    /// outward-facing triangles.
    ///
    /// # Example
    /// ```
    /// let cube = sfcnet::geometry::mesh::TriMesh::cuboid([1.0, 1.0, 1.0]);
    /// let area: f64 = (0..12).map(|t| cube.triangle_area(t)).sum();
    /// assert!((area - 24.0).abs() < 1e-9);
    /// ```
    pub fn cuboid(h: [f32; 3]) -> TriMesh {
        let vertices = (0..8).map(|i| [0, 1, 2].map(|k| if (i >> k) & 1 == 1 { h[k] } else { -h[k] })).collect();
        // Each face's corners counter-clockwise seen from outside.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        TriMesh { vertices, triangles, normals: None }
    }

    /// The vertices as a cloud (with the per-vertex normals when known).
    pub fn vertex_cloud(&self) -> PointCloud {
        let mut c = PointCloud::try_new(self.vertices.clone()).unwrap_or_default();
        if let Some(n) = &self.normals {
            // Lengths match by construction; a mismatch would leave the cloud without normals.
            let _ = c.set_normals(Some(n.clone()));
        }
        c
    }

    /// Area of triangle `t`.
    pub fn triangle_area(&self, t: usize) -> f64 {
        let [a, b, c] = self.triangles[t].map(|i| self.vertices[i as usize].map(f64::from));
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let cr = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt()
    }
}
