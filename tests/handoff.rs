//! Normal estimation and whole-cloud orientation on closed parts whose true normals are known.

use sfcnet::geometry::shapes::{Solid, sample_union};
use sfcnet::groundtruth::sampling::sample_mesh_with_normals;
use sfcnet::groundtruth::synth::{SynthParams, generate, model_seed};
use sfcnet::handoff::{estimate_normals, orient_normals};

fn agreement(est: &[[f32; 3]], truth: &[[f32; 3]]) -> f64 {
    let ok = est.iter().zip(truth).filter(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2] > 0.0).count();
    ok as f64 / est.len() as f64
}

#[test]
fn normals_point_outward_on_closed_synthetic_parts() {
    let mut worst: f64 = 1.0;
    for i in 0..12 {
        let m = generate(model_seed(11, i), &SynthParams::default());
        let (pts, truth) = sample_mesh_with_normals(&m.mesh, 20_000, i as u64);
        let mut n = estimate_normals(&pts, 12).unwrap();
        orient_normals(&pts, &mut n, 12).unwrap();
        let a = agreement(&n, &truth);
        worst = worst.min(a);
        assert!(a > 0.99, "model {i}: only {a:.3} of the normals agree with the outward face normals");
    }
    eprintln!("worst agreement {worst:.4}");
}

#[test]
fn a_sphere_and_two_disjoint_boxes_are_all_outward() {
    let sphere = sample_union(&[Solid::Sphere { center: [0.0; 3], radius: 1.0 }], 4000, 0.0, 1);
    let mut n = estimate_normals(&sphere, 12).unwrap();
    orient_normals(&sphere, &mut n, 12).unwrap();
    // On a unit sphere at the origin the outward normal is the position itself.
    let truth: Vec<[f32; 3]> = sphere.clone();
    assert_eq!(agreement(&n, &truth), 1.0);
    // Two separate components: each is oriented from its own extreme point.
    let mut pts = sample_union(&[Solid::Box { min: [0.0; 3], max: [1.0; 3] }], 3000, 0.0, 2);
    pts.extend(sample_union(&[Solid::Box { min: [3.0, 0.0, 0.0], max: [4.0, 1.0, 1.0] }], 3000, 0.0, 3));
    let mut n = estimate_normals(&pts, 12).unwrap();
    orient_normals(&pts, &mut n, 12).unwrap();
    let outward: Vec<[f32; 3]> = pts
        .iter()
        .map(|p| {
            let c = if p[0] < 2.0 { [0.5, 0.5, 0.5] } else { [3.5, 0.5, 0.5] };
            [p[0] - c[0], p[1] - c[1], p[2] - c[2]]
        })
        .collect();
    assert!(agreement(&n, &outward) > 0.99);
}
