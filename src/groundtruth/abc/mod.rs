//! The ABC dataset's ground truth: a triangle mesh (`*.obj`) with its parametric sharp curves
//! (`*_features_*.yml`), as the paper trains on. Also reads the same format written by
//! `sfcnet data synth`.
//!
//! Decisions where ABC's documentation is silent:
//! - only curves with `sharp: true` make labels; curves of unknown type are reported in
//!   [`GroundTruth::unsupported`], never dropped silently; curves with `sharp: false` are kept
//!   apart in [`GroundTruth::smooth`] for error analysis;
//! - a `Line` becomes the segment between the extreme vertices of `vert_indices` along its
//!   `direction` (first and last vertex when there is no direction);
//! - a `Circle`/`Ellipse` covers the range of its `vert_parameters` (angle, or eccentric
//!   anomaly) when they are given and each puts the curve within 1e-4 of its vertex (relative to
//!   the radius); otherwise the angular range of its vertices: angles are sorted and the largest
//!   gap between neighbours is the part not covered, unless the first and last index coincide
//!   or that gap is no larger than [`CLOSED_GAP_FACTOR`] times the mean of the others (and under
//!   45°), in which case the curve is closed;
//! - an ellipse's centre is the midpoint of its foci, `x_axis` its major direction;
//! - a `BSpline` uses `degree`, `knots`, `poles`, `weights` (when `rational`) and `periodic`
//!   (or `closed` with a `poles + 1` knot vector); degree 1 is the polyline through its poles.

pub mod audit;

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::geometry::curves::{BSpline, CircleArc, EllipseArc, Segment, V3};
use crate::geometry::mesh::TriMesh;
use crate::io::{IoError, read_mesh};

/// Errors of the ABC loader; each names the file and, for curves, the curve's index.
#[derive(Debug, Error)]
pub enum AbcError {
    /// The mesh could not be read.
    #[error(transparent)]
    Mesh(#[from] IoError),
    /// The YAML is malformed.
    #[error("{path}: {reason}")]
    Yaml {
        /// The features file.
        path: PathBuf,
        /// The parser's message (with line and column).
        reason: String,
    },
    /// A sharpness angle (for [`SharpFlags::MeshAngle`]) that is not a finite number of degrees
    /// in [0, 180).
    #[error("a sharpness angle of {0} degrees is not in [0, 180)")]
    SharpAngle(f64),
    /// A triangle names a vertex the mesh lacks (a mesh built in memory; files are checked
    /// when read).
    #[error("triangle {triangle} names a vertex outside the mesh's {vertices} vertices")]
    Triangle {
        /// Index of the triangle.
        triangle: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// A curve is malformed.
    #[error("{path}: curve {index} ({kind}): {reason}")]
    Curve {
        /// The features file.
        path: PathBuf,
        /// Index in the file's `curves` list (0-based).
        index: usize,
        /// Its `type`.
        kind: String,
        /// What is wrong.
        reason: String,
    },
}

/// How much larger than the mean of the other gaps the largest angular gap between vertices
/// may be for a circle or ellipse still to count as closed.
pub const CLOSED_GAP_FACTOR: f64 = 3.0;

pub use crate::geometry::curves::SharpCurve;

/// A sharp curve of a type sfcnet does not model, reported rather than dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct UnsupportedCurve {
    /// Index in the file's `curves` list.
    pub index: usize,
    /// Its `type`.
    pub kind: String,
}

/// A model: its mesh, its sharp curves, and what could not be modelled.
#[derive(Debug, Clone)]
pub struct GroundTruth {
    /// The surface.
    pub mesh: TriMesh,
    /// The sharp curves.
    pub curves: Vec<SharpCurve>,
    /// Sharp curves of unknown type.
    pub unsupported: Vec<UnsupportedCurve>,
    /// Curves marked `sharp: false` (fillet boundaries, seams, bends under the sharpness
    /// angle). They never make labels; evaluation uses them to tell how many false positives
    /// sit on such curves. A malformed or unsupported one is left out and counted in
    /// [`GroundTruth::smooth_skipped`] (a bad smooth curve must not stop a model loading).
    pub smooth: Vec<SharpCurve>,
    /// Curves marked not sharp that could not be modelled.
    pub smooth_skipped: usize,
}

#[derive(Deserialize)]
struct FeaturesFile {
    #[serde(default)]
    curves: Vec<RawCurve>,
}

#[derive(Deserialize)]
struct RawCurve {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    sharp: bool,
    #[serde(default)]
    vert_indices: Vec<i64>,
    #[serde(default)]
    vert_parameters: Vec<f64>,
    location: Option<[f64; 3]>,
    direction: Option<[f64; 3]>,
    radius: Option<f64>,
    x_axis: Option<[f64; 3]>,
    y_axis: Option<[f64; 3]>,
    focus1: Option<[f64; 3]>,
    focus2: Option<[f64; 3]>,
    maj_radius: Option<f64>,
    min_radius: Option<f64>,
    degree: Option<usize>,
    knots: Option<Vec<f64>>,
    poles: Option<Vec<[f64; 3]>>,
    weights: Option<Vec<f64>>,
    #[serde(default)]
    rational: bool,
    #[serde(default)]
    closed: bool,
    #[serde(default)]
    periodic: bool,
}

/// Where the `sharp` label of each curve comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub enum SharpFlags {
    /// The features file's `sharp` flags, as they are.
    #[default]
    File,
    /// Re-derived from the mesh: a curve is sharp when the dihedral angle the mesh measures
    /// along it ([`audit`]'s median over the curve's mesh edges) exceeds this many degrees; a
    /// curve whose vertices form no measurable mesh edge keeps its flag. Why: ABC's flags are
    /// not all right (creases under 30° flagged sharp, a few 45° creases flagged smooth), and a
    /// score against labels from the geometry itself says how much of an error is the flags'.
    MeshAngle(f64),
}

/// Reads a model from its OBJ and features YAML.
///
/// # Errors
/// [`AbcError`] naming the file and, for a malformed curve, its index.
pub fn load(obj: &Path, features: &Path) -> Result<GroundTruth, AbcError> {
    load_with(obj, features, SharpFlags::File)
}

/// [`load`], with the `sharp` labels taken as `flags` says.
///
/// # Errors
/// As [`load`].
pub fn load_with(obj: &Path, features: &Path, flags: SharpFlags) -> Result<GroundTruth, AbcError> {
    let mesh = read_mesh(obj)?;
    let text = std::fs::read_to_string(features)
        .map_err(|e| AbcError::Yaml { path: features.to_path_buf(), reason: e.to_string() })?;
    from_parts_with(mesh, &text, features, flags)
}

/// The ground truth of `mesh` and the text of its features YAML (`features` names the file in
/// errors): [`load`] without the file reading.
///
/// # Errors
/// As [`load`].
pub fn from_parts(mesh: TriMesh, text: &str, features: &Path) -> Result<GroundTruth, AbcError> {
    from_parts_with(mesh, text, features, SharpFlags::File)
}

/// [`from_parts`], with the `sharp` labels taken as `flags` says.
///
/// With [`SharpFlags::MeshAngle`] a curve the file flags smooth and the mesh finds sharp is
/// treated as every sharp curve is: a malformed one is an error (a smooth one is only counted
/// in [`GroundTruth::smooth_skipped`]), one of an unknown type is reported in
/// [`GroundTruth::unsupported`].
///
/// # Errors
/// As [`load`]; for [`SharpFlags::MeshAngle`], also [`AbcError::SharpAngle`], a triangle or
/// a curve naming a vertex outside the mesh (any curve, whatever its flag).
pub fn from_parts_with(mesh: TriMesh, text: &str, features: &Path, flags: SharpFlags) -> Result<GroundTruth, AbcError> {
    if let SharpFlags::MeshAngle(deg) = flags
        && !(deg.is_finite() && (0.0..180.0).contains(&deg))
    {
        return Err(AbcError::SharpAngle(deg));
    }
    let mut file: FeaturesFile = serde_saphyr::from_str(text)
        .map_err(|e| AbcError::Yaml { path: features.to_path_buf(), reason: e.to_string() })?;
    if let SharpFlags::MeshAngle(deg) = flags {
        let angles = audit::measured_angles(&mesh, &file, features)?;
        for (raw, a) in file.curves.iter_mut().zip(angles) {
            if let Some(a) = a {
                raw.sharp = a > deg;
            }
        }
    }
    let mut curves = Vec::new();
    let mut unsupported = Vec::new();
    let (mut smooth, mut smooth_skipped) = (Vec::new(), 0);
    for (index, raw) in file.curves.iter().enumerate() {
        if !raw.sharp {
            match convert(raw, &mesh) {
                Ok(Some(c)) => smooth.push(c),
                _ => smooth_skipped += 1,
            }
            continue;
        }
        let err =
            |reason: String| AbcError::Curve { path: features.to_path_buf(), index, kind: raw.kind.clone(), reason };
        match convert(raw, &mesh) {
            Ok(Some(c)) => curves.push(c),
            Ok(None) => unsupported.push(UnsupportedCurve { index, kind: raw.kind.clone() }),
            Err(reason) => return Err(err(reason)),
        }
    }
    Ok(GroundTruth { mesh, curves, unsupported, smooth, smooth_skipped })
}

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn need<T: Copy>(v: Option<T>, name: &str) -> Result<T, String> {
    v.ok_or_else(|| format!("missing `{name}`"))
}

fn unit(v: V3, name: &str) -> Result<V3, String> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(format!("`{name}` is zero or not finite"));
    }
    Ok(v / n)
}

fn vertices(raw: &RawCurve, mesh: &TriMesh) -> Result<Vec<V3>, String> {
    raw.vert_indices
        .iter()
        .map(|&i| {
            usize::try_from(i)
                .ok()
                .and_then(|i| mesh.vertices.get(i))
                .map(|p| V3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                .ok_or_else(|| format!("vert_indices entry {i} is outside the mesh's {} vertices", mesh.vertices.len()))
        })
        .collect()
}

/// The angular range `(start, sweep)` covered by `angles`, or a full turn (see the module docs).
fn angular_extent(angles: &[f64], first_equals_last: bool) -> (f64, f64) {
    use std::f64::consts::TAU;
    let mut a: Vec<f64> = angles.iter().map(|x| x.rem_euclid(TAU)).collect();
    a.sort_by(f64::total_cmp);
    a.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
    if first_equals_last || a.len() < 2 {
        return (0.0, TAU);
    }
    let gaps: Vec<f64> =
        (0..a.len()).map(|i| if i + 1 < a.len() { a[i + 1] - a[i] } else { a[0] + TAU - a[i] }).collect();
    let (imax, gmax) = gaps.iter().copied().enumerate().fold((0, 0.0), |b, (i, g)| if g > b.1 { (i, g) } else { b });
    let others = (TAU - gmax) / (gaps.len() - 1) as f64;
    if gmax <= CLOSED_GAP_FACTOR * others && gmax < TAU / 8.0 {
        return (0.0, TAU);
    }
    // The arc starts after the largest gap and runs to its beginning.
    let start = a[(imax + 1) % a.len()];
    (start, TAU - gmax)
}

/// The range `(start, sweep)` of `vert_parameters`, when they agree with the vertices.
fn parameter_extent(raw: &RawCurve, verts: &[V3], at: impl Fn(f64) -> V3, size: f64) -> Option<(f64, f64)> {
    use std::f64::consts::TAU;
    let ps = &raw.vert_parameters;
    if ps.len() != verts.len() || ps.len() < 2 || ps.iter().any(|p| !p.is_finite()) {
        return None;
    }
    if ps.iter().zip(verts).any(|(&u, v)| (at(u) - v).norm() > 1e-4 * size + 1e-9) {
        return None;
    }
    let (lo, hi) = ps.iter().fold((f64::MAX, f64::MIN), |(l, h), &u| (l.min(u), h.max(u)));
    let sweep = hi - lo;
    if sweep <= 0.0 {
        return None;
    }
    Some(if sweep >= TAU - 1e-9 { (lo, TAU) } else { (lo, sweep) })
}

fn convert(raw: &RawCurve, mesh: &TriMesh) -> Result<Option<SharpCurve>, String> {
    let verts = vertices(raw, mesh)?;
    let closed_idx = raw.vert_indices.len() > 2 && raw.vert_indices.first() == raw.vert_indices.last();
    Ok(Some(match raw.kind.as_str() {
        "Line" => {
            if verts.len() < 2 {
                return Err("a line needs at least 2 vertices".into());
            }
            let (a, b) = match raw.direction {
                Some(d) => {
                    let d = unit(v3(d), "direction")?;
                    let o = raw.location.map(v3).unwrap_or(verts[0]);
                    let t: Vec<f64> = verts.iter().map(|p| (p - o).dot(&d)).collect();
                    let (lo, hi) = t.iter().fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
                    (o + d * lo, o + d * hi)
                }
                None => (verts[0], verts[verts.len() - 1]),
            };
            SharpCurve::Segment(Segment { a, b })
        }
        "Circle" => {
            let center = v3(need(raw.location, "location")?);
            let radius = need(raw.radius, "radius")?;
            if !(radius.is_finite() && radius > 0.0) {
                return Err(format!("radius {radius} must be positive"));
            }
            let x = unit(v3(need(raw.x_axis, "x_axis")?), "x_axis")?;
            let y = unit(v3(need(raw.y_axis, "y_axis")?), "y_axis")?;
            let angles: Vec<f64> = verts.iter().map(|p| (p - center).dot(&y).atan2((p - center).dot(&x))).collect();
            let at = |u: f64| center + (x * u.cos() + y * u.sin()) * radius;
            let (start, sweep) = parameter_extent(raw, &verts, at, radius)
                .filter(|_| !closed_idx)
                .unwrap_or_else(|| angular_extent(&angles, closed_idx));
            SharpCurve::Circle(CircleArc { center, radius, x_axis: x, y_axis: y, start, sweep })
        }
        "Ellipse" => {
            let f1 = v3(need(raw.focus1, "focus1")?);
            let f2 = v3(need(raw.focus2, "focus2")?);
            let a = need(raw.maj_radius, "maj_radius")?;
            let b = need(raw.min_radius, "min_radius")?;
            if !(a.is_finite() && b.is_finite() && a >= b && b > 0.0) {
                return Err(format!("radii {a}, {b} must satisfy maj_radius ≥ min_radius > 0"));
            }
            let center = (f1 + f2) / 2.0;
            let x = unit(v3(need(raw.x_axis, "x_axis")?), "x_axis")?;
            let y = unit(v3(need(raw.y_axis, "y_axis")?), "y_axis")?;
            // Eccentric anomaly of each vertex.
            let angles: Vec<f64> =
                verts.iter().map(|p| ((p - center).dot(&y) / b).atan2((p - center).dot(&x) / a)).collect();
            let at = |u: f64| center + x * (a * u.cos()) + y * (b * u.sin());
            let (start, sweep) = parameter_extent(raw, &verts, at, a)
                .filter(|_| !closed_idx)
                .unwrap_or_else(|| angular_extent(&angles, closed_idx));
            SharpCurve::Ellipse(EllipseArc { center, a, b, x_axis: x, y_axis: y, start, sweep })
        }
        "BSpline" => {
            let degree = need(raw.degree, "degree")?;
            let knots = raw.knots.as_deref().ok_or("missing `knots`")?;
            let poles: Vec<V3> = raw.poles.as_deref().ok_or("missing `poles`")?.iter().map(|&p| v3(p)).collect();
            let weights =
                if raw.rational { Some(raw.weights.as_deref().ok_or("rational but no `weights`")?) } else { None };
            let periodic = raw.periodic || (raw.closed && knots.len() == poles.len() + 1);
            SharpCurve::BSpline(BSpline::new(degree, knots, &poles, weights, periodic).map_err(|e| e.to_string())?)
        }
        _ => return Ok(None),
    }))
}

/// The `(mesh, features)` pairs of an ABC-format folder, sorted by name: ABC's
/// `ID_trimesh_NNN.obj` with `ID_features_NNN.yml`, or `NAME.obj` with `NAME_features.yml`
/// (as `sfcnet data synth` writes). Meshes without a features file are skipped.
pub fn find_models(dir: &Path) -> std::io::Result<Vec<(PathBuf, PathBuf)>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.extension().and_then(|e| e.to_str()) != Some("obj") {
            continue;
        }
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let candidates =
            [stem.replace("_trimesh_", "_features_") + ".yml", format!("{stem}_features.yml"), format!("{stem}.yml")];
        if let Some(f) = candidates.iter().map(|c| dir.join(c)).find(|p| p.is_file() && *p != path) {
            out.push((path, f));
        }
    }
    out.sort();
    Ok(out)
}
