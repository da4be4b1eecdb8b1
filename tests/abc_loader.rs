//! The ABC loader on hand-made fixtures (tests/data/abc): every vertex a curve lists must lie on
//! the loaded curve, and the curve types and extents are as written by hand.

use std::f64::consts::{FRAC_PI_2, TAU};
use std::path::{Path, PathBuf};

use sfcnet::geometry::curves::V3;
use sfcnet::groundtruth::abc::{AbcError, SharpCurve, find_models, load};

fn fixture(name: &str) -> (PathBuf, PathBuf) {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    (d.join(format!("{name}.obj")), d.join(format!("{name}_features.yml")))
}

fn vertex(m: &sfcnet::geometry::mesh::TriMesh, i: usize) -> V3 {
    let p = m.vertices[i];
    V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

#[test]
fn cube_has_twelve_unit_edges_through_its_vertices() {
    let (o, f) = fixture("cube");
    let gt = load(&o, &f).unwrap();
    assert_eq!(gt.curves.len(), 12);
    assert!(gt.unsupported.is_empty());
    for c in &gt.curves {
        assert_eq!(c.kind(), "Line");
        assert!((c.curve().length() - 1.0).abs() < 1e-12);
    }
    // Every cube vertex is an end of exactly three edges.
    for i in 0..8 {
        let v = vertex(&gt.mesh, i);
        let ends = gt
            .curves
            .iter()
            .filter(|c| (c.curve().point(0.0) - v).norm() < 1e-9 || (c.curve().point(1.0) - v).norm() < 1e-9)
            .count();
        assert_eq!(ends, 3, "vertex {i}");
    }
}

#[test]
fn cylinder_circles_closed_arc_and_non_sharp_seam() {
    let (o, f) = fixture("cylinder");
    let gt = load(&o, &f).unwrap();
    assert_eq!(gt.curves.len(), 3, "two rims and the quarter arc; the non-sharp seam makes no label");
    // The seam is kept apart, for error analysis: the segment from vertex 0 to vertex 16.
    assert_eq!((gt.smooth.len(), gt.smooth_skipped), (1, 0));
    let SharpCurve::Segment(seam) = &gt.smooth[0] else { panic!("the seam is not a segment") };
    assert!((seam.a - vertex(&gt.mesh, 0)).norm() < 1e-9 && (seam.b - vertex(&gt.mesh, 16)).norm() < 1e-9);
    let SharpCurve::Circle(bottom) = &gt.curves[0] else { panic!("not a circle") };
    assert!(bottom.sweep >= TAU && gt.curves[0].curve().is_closed());
    assert!((gt.curves[1].curve().length() - TAU).abs() < 1e-12);
    for i in 0..32 {
        let d = gt.curves[if i < 16 { 0 } else { 1 }].closest(&vertex(&gt.mesh, i)).distance;
        assert!(d < 1e-6, "vertex {i} is {d} from its rim");
    }
    // The quarter arc runs from 0 to 90 degrees: its ends are the vertices 0 and 4.
    let SharpCurve::Circle(arc) = &gt.curves[2] else { panic!("not a circle") };
    assert!((arc.sweep - FRAC_PI_2).abs() < 1e-6 && arc.start.abs() < 1e-6, "{} {}", arc.start, arc.sweep);
    assert!(!gt.curves[2].curve().is_closed());
    assert!((gt.curves[2].curve().point(1.0) - vertex(&gt.mesh, 4)).norm() < 1e-6);
    // A point beyond the arc's end projects onto an end point.
    assert!((gt.curves[2].closest(&V3::new(-1.0, 0.1, 0.0)).point - vertex(&gt.mesh, 4)).norm() < 1e-6);
}

#[test]
fn part_ellipse_nurbs_and_unknown_type_reported() {
    let (o, f) = fixture("part");
    let gt = load(&o, &f).unwrap();
    assert_eq!(gt.curves.iter().map(|c| c.kind()).collect::<Vec<_>>(), ["Ellipse", "BSpline"]);
    assert_eq!(gt.unsupported.len(), 1);
    assert_eq!((gt.unsupported[0].index, gt.unsupported[0].kind.as_str()), (2, "Other"));
    // Top ring vertices on the ellipse, bottom ring on the rational B-spline (an exact ellipse).
    for i in 0..48 {
        let c = &gt.curves[if i < 24 { 1 } else { 0 }];
        let d = c.closest(&vertex(&gt.mesh, i)).distance;
        assert!(d < 1e-6, "vertex {i} is {d} from its {}", c.kind());
    }
    assert!(gt.curves[0].curve().is_closed() && gt.curves[1].curve().is_closed());
    // Both rims are the same 2:1 ellipse, so their lengths agree.
    let (l0, l1) = (gt.curves[0].curve().length(), gt.curves[1].curve().length());
    assert!((l0 - l1).abs() < 1e-6, "{l0} vs {l1}");
}

#[test]
fn folder_discovery_pairs_meshes_with_features() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let names: Vec<String> =
        find_models(&d).unwrap().iter().map(|(o, _)| o.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["cube.obj", "cylinder.obj", "part.obj"]);
    // ABC's own naming.
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("00000050_trimesh_003.obj"), "v 0 0 0\n").unwrap();
    std::fs::write(t.path().join("00000050_features_003.yml"), "curves: []\n").unwrap();
    std::fs::write(t.path().join("lonely.obj"), "v 0 0 0\n").unwrap();
    let found = find_models(t.path()).unwrap();
    assert_eq!(found.len(), 1);
    assert!(found[0].1.ends_with("00000050_features_003.yml"));
}

fn load_with(yml: &str) -> AbcError {
    let (o, _) = fixture("cube");
    let t = tempfile::tempdir().unwrap();
    let f = t.path().join("bad.yml");
    std::fs::write(&f, yml).unwrap();
    load(&o, &f).unwrap_err()
}

#[test]
fn malformed_files_name_the_file_and_curve() {
    let e = load_with("curves:\n- type: Line\n  sharp: true\n  vert_indices: [0, 99]\n").to_string();
    assert!(e.contains("bad.yml: curve 0 (Line)") && e.contains("99 is outside the mesh's 8 vertices"), "{e}");
    let e = load_with(
        "curves:\n- type: Line\n  sharp: false\n- type: Circle\n  sharp: true\n  vert_indices: [0]\n  radius: 1.0\n",
    )
    .to_string();
    assert!(e.contains("curve 1 (Circle)") && e.contains("missing `location`"), "{e}");
    let e = load_with(
        "curves:\n- type: BSpline\n  sharp: true\n  degree: 3\n  knots: [0, 1]\n  poles: [[0,0,0],[1,0,0]]\n",
    )
    .to_string();
    assert!(e.contains("curve 0 (BSpline)") && e.contains("too few for degree 3"), "{e}");
    let e = load_with("curves: [\n  - type: Line\n    sharp: [oops\n").to_string();
    assert!(e.contains("bad.yml") && e.to_lowercase().contains("line"), "{e}");
    let e =
        load_with("curves:\n- type: Line\n  sharp: true\n  vert_indices: [0, 1]\n  direction: [0, 0, 0]\n").to_string();
    assert!(e.contains("`direction` is zero"), "{e}");
}

#[test]
fn a_malformed_non_sharp_curve_is_counted_not_fatal() {
    let (o, _) = fixture("cube");
    let t = tempfile::tempdir().unwrap();
    let f = t.path().join("f.yml");
    let yml = "curves:\n- type: Line\n  sharp: false\n  vert_indices: [0, 99]\n- type: Line\n  sharp: false\n  vert_indices: [0, 1]\n- type: Line\n  sharp: true\n  vert_indices: [0, 1]\n";
    std::fs::write(&f, yml).unwrap();
    let gt = load(&o, &f).unwrap();
    assert_eq!((gt.curves.len(), gt.smooth.len(), gt.smooth_skipped), (1, 1, 1));
}

#[test]
fn vert_parameters_give_the_exact_extent_of_a_nearly_closed_arc() {
    // 16 vertices of the cylinder's bottom ring, 0° to 337.5°: the gap heuristic alone would call
    // it closed; the parameters say it stops 22.5° short.
    let (o, _) = fixture("cylinder");
    let t = tempfile::tempdir().unwrap();
    let params: Vec<String> = (0..16).map(|i| format!("{}", std::f64::consts::TAU * i as f64 / 16.0)).collect();
    let yml = format!(
        "curves:\n- type: Circle\n  sharp: true\n  location: [0, 0, 0]\n  radius: 1.0\n  x_axis: [1, 0, 0]\n  y_axis: [0, 1, 0]\n  vert_indices: [{}]\n  vert_parameters: [{}]\n",
        (0..16).map(|i| i.to_string()).collect::<Vec<_>>().join(", "),
        params.join(", ")
    );
    let f = t.path().join("arc.yml");
    std::fs::write(&f, &yml).unwrap();
    let SharpCurve::Circle(c) = &load(&o, &f).unwrap().curves[0] else { panic!("not a circle") };
    assert!((c.sweep - std::f64::consts::TAU * 15.0 / 16.0).abs() < 1e-9, "{}", c.sweep);
    // Parameters that contradict the vertices are ignored (the heuristic decides: closed).
    std::fs::write(&f, yml.replace("vert_parameters: [0,", "vert_parameters: [3,")).unwrap();
    let SharpCurve::Circle(c) = &load(&o, &f).unwrap().curves[0] else { panic!("not a circle") };
    assert!(c.sweep >= std::f64::consts::TAU);
}
