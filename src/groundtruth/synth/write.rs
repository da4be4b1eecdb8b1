//! Writes generated models in ABC's format: `NAME.obj` and `NAME_features.yml`.

use std::fmt::Write as _;
use std::path::Path;

use super::Model;
use crate::geometry::curves::SharpCurve;
use crate::geometry::curves::V3;

fn v(p: &V3) -> String {
    format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z)
}

/// Flow list, wrapped every 8 entries as ABC wraps its lists.
fn list<T: std::fmt::Debug>(xs: &[T]) -> String {
    let items: Vec<String> = xs.iter().map(|x| format!("{x:?}")).collect();
    let lines: Vec<String> = items.chunks(8).map(|c| c.join(", ")).collect();
    format!("[{}]", lines.join(",\n    "))
}

/// The OBJ text of a model's mesh (ABC writes `v` and `f` lines).
pub fn obj_text(m: &Model) -> String {
    let mut s = String::with_capacity(m.mesh.vertices.len() * 40 + m.mesh.triangles.len() * 24);
    s.push_str("# sfcnet synthetic CAD model\n");
    for p in &m.mesh.vertices {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
    }
    for t in &m.mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// The features YAML of a model, with every curve (sharp or not) as ABC lists them.
pub fn features_text(m: &Model) -> String {
    let mut s = String::from("curves:\n");
    for c in &m.curves {
        let common = format!(
            "  sharp: {}\n  vert_indices: {}\n  vert_parameters: {}\n",
            c.sharp,
            list(&c.vertices),
            list(&c.params)
        );
        match &c.curve {
            SharpCurve::Segment(seg) => {
                let d = seg.b - seg.a;
                let _ =
                    write!(s, "- direction: {}\n  location: {}\n  type: Line\n{common}", v(&d.normalize()), v(&seg.a));
            }
            SharpCurve::Circle(ci) => {
                let z = ci.x_axis.cross(&ci.y_axis);
                let _ = write!(
                    s,
                    "- location: {}\n  radius: {:?}\n  type: Circle\n  x_axis: {}\n  y_axis: {}\n  z_axis: {}\n{common}",
                    v(&ci.center),
                    ci.radius,
                    v(&ci.x_axis),
                    v(&ci.y_axis),
                    v(&z)
                );
            }
            SharpCurve::Ellipse(e) => {
                let f = (e.a * e.a - e.b * e.b).max(0.0).sqrt();
                let z = e.x_axis.cross(&e.y_axis);
                let _ = write!(
                    s,
                    "- focus1: {}\n  focus2: {}\n  maj_radius: {:?}\n  min_radius: {:?}\n  type: Ellipse\n  x_axis: {}\n  y_axis: {}\n  z_axis: {}\n{common}",
                    v(&(e.center - e.x_axis * f)),
                    v(&(e.center + e.x_axis * f)),
                    e.a,
                    e.b,
                    v(&e.x_axis),
                    v(&e.y_axis),
                    v(&z)
                );
            }
            SharpCurve::BSpline(b) => {
                let poles: Vec<String> = b.poles().iter().map(v).collect();
                let _ = write!(
                    s,
                    "- closed: {}\n  degree: {}\n  knots: {}\n  periodic: {}\n  poles: [{}]\n  rational: false\n  type: BSpline\n{common}",
                    b.is_periodic(),
                    b.degree(),
                    list(b.source_knots()),
                    b.is_periodic(),
                    poles.join(",\n    ")
                );
            }
        }
    }
    s.push_str("surfaces: []\n");
    s
}

/// Writes `dir/NAME.obj` and `dir/NAME_features.yml`.
pub fn write_model(m: &Model, dir: &Path, name: &str) -> std::io::Result<()> {
    std::fs::write(dir.join(format!("{name}.obj")), obj_text(m))?;
    std::fs::write(dir.join(format!("{name}_features.yml")), features_text(m))
}
