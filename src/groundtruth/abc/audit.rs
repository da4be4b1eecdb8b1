//! Checks a model's ground truth against its own mesh: is the mesh a closed, consistently
//! oriented surface, do the `sharp` flags agree with the dihedral angles the mesh shows along
//! each curve, and does every mesh edge sharper than the threshold lie on a sharp curve?
//!
//! A generator's output must pass every check (`sfcnet data check`); on ABC's own models the
//! report measures how far its flags can be trusted.
//!
//! The measured angle of a curve is the median, over the mesh edges joining consecutive
//! vertices of its `vert_indices`, of the angle between the two triangles' normals (0 for a
//! flat continuation). Tessellation bends a smooth surface by up to its angular deflection, so
//! the flag checks allow a slack: a curve flagged sharp disagrees when it measures under
//! `sharp_deg − slack_deg`, one flagged smooth when it measures over `sharp_deg + slack_deg`.
//! Slivers (triangles whose height is under [`SLIVER`] of their longest side) have no reliable
//! normal: edges beside one are counted apart and never measured.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::{AbcError, FeaturesFile, RawCurve};
use crate::geometry::mesh::TriMesh;
use crate::io::read_mesh;

/// Triangles with `2·area / longest side² <` this are slivers (an equilateral triangle has
/// 0.87).
pub const SLIVER: f64 = 1e-3;

/// Thresholds of the audit.
#[derive(Clone, Copy, Debug)]
pub struct AuditConfig {
    /// Dihedral angle (degrees between face normals) above which a crease is sharp.
    pub sharp_deg: f64,
    /// Allowance for tessellation (degrees; see the module docs).
    pub slack_deg: f64,
}

impl Default for AuditConfig {
    fn default() -> Self {
        AuditConfig { sharp_deg: 30.0, slack_deg: 10.0 }
    }
}

/// A curve whose flag disagrees with the angle the mesh measures along it.
#[derive(Clone, Debug, PartialEq)]
pub struct FlagDisagreement {
    /// Index in the features file's `curves` (0-based).
    pub index: usize,
    /// Its `type`.
    pub kind: String,
    /// Its `sharp` flag.
    pub flagged_sharp: bool,
    /// The measured angle (degrees).
    pub measured_deg: f64,
}

/// What the audit found in one model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelAudit {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Undirected mesh edges.
    pub edges: usize,
    /// Edges with one triangle (holes in the surface).
    pub boundary_edges: usize,
    /// Edges with three or more triangles.
    pub nonmanifold_edges: usize,
    /// Two-triangle edges that both triangles traverse in the same direction (flipped faces).
    pub misoriented_edges: usize,
    /// Curves in the features file, and how many of them are flagged sharp.
    pub curves: usize,
    /// Curves flagged sharp.
    pub sharp_curves: usize,
    /// Curves whose vertices form no mesh edge, so no angle could be measured.
    pub unmeasured_curves: usize,
    /// Flags that disagree with the mesh.
    pub disagreements: Vec<FlagDisagreement>,
    /// Two-triangle edges beside a sliver, whose angle is not measured.
    pub sliver_edges: usize,
    /// Mesh edges sharper than `sharp_deg + slack_deg`.
    pub sharp_mesh_edges: usize,
    /// Of those, the edges on no sharp curve.
    pub sharp_mesh_edges_off_curve: usize,
}

impl ModelAudit {
    /// Whether every check passed: a closed, oriented 2-manifold, every flag agreeing with the
    /// mesh, and every sharp mesh edge on a sharp curve.
    pub fn passed(&self) -> bool {
        self.boundary_edges == 0
            && self.nonmanifold_edges == 0
            && self.misoriented_edges == 0
            && self.disagreements.is_empty()
            && self.sharp_mesh_edges_off_curve == 0
    }
}

/// The unit normal of triangle `t`, `None` for a sliver.
fn normal(m: &TriMesh, t: usize) -> Option<[f64; 3]> {
    let p = |i: u32| {
        let v = m.vertices[i as usize];
        [v[0] as f64, v[1] as f64, v[2] as f64]
    };
    let [a, b, c] = m.triangles[t];
    let (a, b, c) = (p(a), p(b), p(c));
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let w = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
    let longest = [u, v, w].iter().map(|e| e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).fold(0.0, f64::max);
    (l > 0.0 && l >= SLIVER * longest).then(|| [n[0] / l, n[1] / l, n[2] / l])
}

fn key(a: u32, b: u32) -> (u32, u32) {
    if a < b { (a, b) } else { (b, a) }
}

/// Per undirected edge: the triangles on it, and the direction each traverses it in.
fn edge_map(m: &TriMesh) -> HashMap<(u32, u32), Vec<(usize, bool)>> {
    let mut map: HashMap<(u32, u32), Vec<(usize, bool)>> = HashMap::with_capacity(m.triangles.len() * 3 / 2);
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            map.entry(key(a, b)).or_default().push((t, a < b));
        }
    }
    map
}

/// A curve's mesh edges and the median dihedral angle along them.
type CurveMeasure = (Vec<(u32, u32)>, Option<f64>);

/// The mesh's edges with the triangles on each, and every triangle's normal: what the angle
/// measurements read.
struct Dihedrals {
    edges: HashMap<(u32, u32), Vec<(usize, bool)>>,
    normals: Vec<Option<[f64; 3]>>,
}

impl Dihedrals {
    /// # Errors
    /// [`AbcError::Triangle`] for a triangle naming a vertex outside the mesh.
    fn new(mesh: &TriMesh) -> Result<Dihedrals, AbcError> {
        let vertices = mesh.vertices.len();
        if let Some(triangle) = mesh.triangles.iter().position(|t| t.iter().any(|&i| i as usize >= vertices)) {
            return Err(AbcError::Triangle { triangle, vertices });
        }
        Ok(Dihedrals { edges: edge_map(mesh), normals: (0..mesh.triangles.len()).map(|t| normal(mesh, t)).collect() })
    }

    /// The angle between the two triangles' normals on an edge (degrees), `None` unless the
    /// edge has exactly two triangles, neither a sliver.
    fn angle(&self, ts: &[(usize, bool)]) -> Option<f64> {
        match ts {
            [(a, _), (b, _)] => {
                let (n, m) = (self.normals[*a]?, self.normals[*b]?);
                let d = (n[0] * m[0] + n[1] * m[1] + n[2] * m[2]).clamp(-1.0, 1.0);
                Some(d.acos().to_degrees())
            }
            _ => None,
        }
    }

    /// The mesh edges joining consecutive vertices of curve `index`, and the median of their
    /// measured angles (`None` when none could be measured).
    fn curve(&self, raw: &RawCurve, index: usize, features: &Path, n: usize) -> Result<CurveMeasure, AbcError> {
        let mut ids = Vec::with_capacity(raw.vert_indices.len());
        for &i in &raw.vert_indices {
            match usize::try_from(i).ok().filter(|&i| i < n) {
                Some(i) => ids.push(i as u32),
                None => {
                    return Err(AbcError::Curve {
                        path: features.to_path_buf(),
                        index,
                        kind: raw.kind.clone(),
                        reason: format!("vert_indices entry {i} is outside the mesh's {n} vertices"),
                    });
                }
            }
        }
        let (mut keys, mut angles) = (Vec::new(), Vec::new());
        for w in ids.windows(2) {
            let k = key(w[0], w[1]);
            if let Some(ts) = self.edges.get(&k) {
                keys.push(k);
                angles.extend(self.angle(ts));
            }
        }
        angles.sort_by(f64::total_cmp);
        Ok((keys, angles.get(angles.len() / 2).copied()))
    }
}

/// The dihedral angle the mesh measures along each curve of `file` (degrees, in the file's
/// order; see the module docs), `None` for a curve whose vertices form no measurable mesh edge.
///
/// # Errors
/// [`AbcError::Triangle`] or [`AbcError::Curve`] for a vertex index outside the mesh.
pub(super) fn measured_angles(
    mesh: &TriMesh,
    file: &FeaturesFile,
    features: &Path,
) -> Result<Vec<Option<f64>>, AbcError> {
    let d = Dihedrals::new(mesh)?;
    file.curves.iter().enumerate().map(|(i, raw)| Ok(d.curve(raw, i, features, mesh.vertices.len())?.1)).collect()
}

/// Audits one model given its mesh and features text.
///
/// # Errors
/// [`AbcError`] when the YAML cannot be parsed or a curve names a vertex the mesh lacks.
pub fn audit(mesh: &TriMesh, features_text: &str, features: &Path, cfg: &AuditConfig) -> Result<ModelAudit, AbcError> {
    let file: FeaturesFile = serde_saphyr::from_str(features_text)
        .map_err(|e| AbcError::Yaml { path: features.to_path_buf(), reason: e.to_string() })?;
    let d = Dihedrals::new(mesh)?;
    let mut out = ModelAudit { triangles: mesh.triangles.len(), edges: d.edges.len(), ..Default::default() };
    for ts in d.edges.values() {
        match ts.len() {
            1 => out.boundary_edges += 1,
            2 if ts[0].1 == ts[1].1 => out.misoriented_edges += 1,
            2 => out.sliver_edges += usize::from(d.angle(ts).is_none()),
            _ => out.nonmanifold_edges += 1,
        }
    }
    let n = mesh.vertices.len();
    let mut on_sharp: HashSet<(u32, u32)> = HashSet::new();
    out.curves = file.curves.len();
    for (index, raw) in file.curves.iter().enumerate() {
        let (keys, median) = d.curve(raw, index, features, n)?;
        if raw.sharp {
            out.sharp_curves += 1;
            on_sharp.extend(keys);
        }
        let Some(median) = median else {
            out.unmeasured_curves += 1;
            continue;
        };
        let wrong =
            if raw.sharp { median < cfg.sharp_deg - cfg.slack_deg } else { median > cfg.sharp_deg + cfg.slack_deg };
        if wrong {
            out.disagreements.push(FlagDisagreement {
                index,
                kind: raw.kind.clone(),
                flagged_sharp: raw.sharp,
                measured_deg: median,
            });
        }
    }
    for (k, ts) in &d.edges {
        if d.angle(ts).is_some_and(|a| a > cfg.sharp_deg + cfg.slack_deg) {
            out.sharp_mesh_edges += 1;
            if !on_sharp.contains(k) {
                out.sharp_mesh_edges_off_curve += 1;
            }
        }
    }
    Ok(out)
}

/// Reads and audits the model `(obj, features)`.
///
/// # Errors
/// [`AbcError`] naming the file that could not be read or parsed.
pub fn audit_files(obj: &Path, features: &Path, cfg: &AuditConfig) -> Result<ModelAudit, AbcError> {
    let mesh = read_mesh(obj)?;
    let text = std::fs::read_to_string(features)
        .map_err(|e| AbcError::Yaml { path: features.to_path_buf(), reason: e.to_string() })?;
    audit(&mesh, &text, features, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube as 12 outward triangles (vertex i at the corner whose bit k says +/- on axis k).
    fn cube() -> TriMesh {
        TriMesh::cuboid([0.5, 0.5, 0.5])
    }

    fn features(edges: &[(u32, u32, bool)]) -> String {
        let mut s = String::from("curves:\n");
        for (a, b, sharp) in edges {
            s += &format!("- type: Line\n  sharp: {sharp}\n  vert_indices: [{a}, {b}]\n");
        }
        s
    }

    const CUBE_EDGES: [(u32, u32); 12] =
        [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];

    #[test]
    fn a_cube_with_its_twelve_edges_sharp_passes() {
        let f = features(&CUBE_EDGES.map(|(a, b)| (a, b, true)));
        let a = audit(&cube(), &f, Path::new("cube.yml"), &AuditConfig::default()).unwrap();
        assert!(a.passed(), "{a:?}");
        assert_eq!((a.edges, a.sharp_mesh_edges, a.sharp_curves), (18, 12, 12));
    }

    #[test]
    fn a_missing_sharp_curve_and_a_wrong_flag_are_reported() {
        // Edge (0,1) left out, edge (2,3) flagged smooth, and a face diagonal flagged sharp.
        let mut e: Vec<(u32, u32, bool)> = CUBE_EDGES[2..].iter().map(|&(a, b)| (a, b, true)).collect();
        e.push((2, 3, false));
        e.push((0, 3, true));
        let a = audit(&cube(), &features(&e), Path::new("cube.yml"), &AuditConfig::default()).unwrap();
        assert!(!a.passed());
        assert_eq!(a.sharp_mesh_edges_off_curve, 2);
        let wrong: Vec<(usize, bool)> = a.disagreements.iter().map(|d| (d.index, d.flagged_sharp)).collect();
        assert_eq!(wrong, vec![(10, false), (11, true)]);
        assert!((a.disagreements[0].measured_deg - 90.0).abs() < 1e-9);
        assert!(a.disagreements[1].measured_deg.abs() < 1e-9);
    }

    #[test]
    fn labels_re_derived_from_the_mesh_follow_its_dihedral_angles() {
        use super::super::{SharpFlags, from_parts_with};
        // A cube's edges are 90° creases and its face diagonals 0°: edge (2,3) flagged smooth
        // and the diagonal (0,3) flagged sharp are relabelled; the other 11 curves keep their
        // flags. A threshold above 90° leaves nothing sharp.
        let mut e: Vec<(u32, u32, bool)> = CUBE_EDGES[2..].iter().map(|&(a, b)| (a, b, true)).collect();
        e.push((0, 1, true));
        e.push((2, 3, false));
        e.push((0, 3, true));
        // A body diagonal is no mesh edge: unmeasurable, it keeps its flag.
        e.push((0, 7, true));
        let f = features(&e);
        let path = Path::new("cube.yml");
        let ends = |c: &crate::geometry::curves::SharpCurve| {
            let (a, b) = (c.curve().point(0.0), c.curve().point(1.0));
            let v = |i: usize| {
                let p = cube().vertices[i];
                crate::geometry::curves::V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
            };
            let at = |q: crate::geometry::curves::V3| (0..8).find(|&i| (v(i) - q).norm() < 1e-9);
            let (i, j) = (at(a).unwrap(), at(b).unwrap());
            (i.min(j), i.max(j))
        };
        let file = from_parts_with(cube(), &f, path, SharpFlags::File).unwrap();
        assert_eq!((file.curves.len(), file.smooth.len()), (13, 1));
        assert!(file.curves.iter().any(|c| ends(c) == (0, 3)));
        assert_eq!(ends(&file.smooth[0]), (2, 3));
        let mesh = from_parts_with(cube(), &f, path, SharpFlags::MeshAngle(30.0)).unwrap();
        assert_eq!((mesh.curves.len(), mesh.smooth.len()), (13, 1));
        let mut sharp: Vec<(usize, usize)> = mesh.curves.iter().map(ends).collect();
        sharp.sort_unstable();
        let mut cube_edges: Vec<(usize, usize)> = CUBE_EDGES.iter().map(|&(a, b)| (a as usize, b as usize)).collect();
        cube_edges.push((0, 7));
        cube_edges.sort_unstable();
        assert_eq!(sharp, cube_edges);
        assert_eq!(ends(&mesh.smooth[0]), (0, 3));
        let none = from_parts_with(cube(), &f, path, SharpFlags::MeshAngle(95.0)).unwrap();
        assert_eq!((none.curves.len(), none.smooth.len()), (1, 13));
        assert_eq!(ends(&none.curves[0]), (0, 7));
        for bad in [f64::NAN, -1.0, 180.0] {
            let e = from_parts_with(cube(), &f, path, SharpFlags::MeshAngle(bad)).unwrap_err();
            assert!(matches!(e, AbcError::SharpAngle(_)) && e.to_string().contains("degrees"), "{e}");
        }
        // A mesh built in memory whose triangle names a missing vertex: an error, not a panic.
        let mut broken = cube();
        broken.triangles[3][1] = 99;
        let e = from_parts_with(broken, &f, path, SharpFlags::MeshAngle(30.0)).unwrap_err();
        assert!(e.to_string().contains("triangle 3") && e.to_string().contains("8 vertices"), "{e}");
    }

    #[test]
    fn holes_and_flipped_faces_are_counted() {
        let mut m = cube();
        m.triangles.pop();
        let a = audit(&m, "curves: []\n", Path::new("x.yml"), &AuditConfig::default()).unwrap();
        assert_eq!(a.boundary_edges, 3);
        let mut m = cube();
        let t = m.triangles[0];
        m.triangles[0] = [t[0], t[2], t[1]];
        let a = audit(&m, "curves: []\n", Path::new("x.yml"), &AuditConfig::default()).unwrap();
        assert_eq!(a.misoriented_edges, 3);
        assert!(!a.passed());
    }

    #[test]
    fn a_vertex_index_outside_the_mesh_is_an_error_naming_the_curve() {
        let e = audit(&cube(), &features(&[(0, 99, true)]), Path::new("c.yml"), &AuditConfig::default()).unwrap_err();
        assert!(e.to_string().contains("curve 0") && e.to_string().contains("99"), "{e}");
    }
}
