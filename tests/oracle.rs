//! The point-to-feature oracle against brute force and hand-derived labels, and the distance
//! metrics on cases worked out by hand.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::eval::metrics::{CHAMFER_SPACING, chamfer, curve_samples, ptf};
use sfcnet::geometry::curves::{BSpline, CircleArc, EllipseArc, Segment, V3};
use sfcnet::groundtruth::abc::{SharpCurve, load};
use sfcnet::groundtruth::oracle::{CurveIndex, INDEX_SPACING, add_noise, label};
use sfcnet::groundtruth::sampling::sample_mesh;

fn rv(rng: &mut ChaCha8Rng, s: f64) -> V3 {
    V3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s))
}

fn random_curves(rng: &mut ChaCha8Rng) -> Vec<SharpCurve> {
    let mut out = Vec::new();
    for i in 0..24 {
        let x = rv(rng, 1.0).normalize();
        let y = x.cross(&rv(rng, 1.0)).normalize();
        let c = rv(rng, 0.8);
        out.push(match i % 4 {
            0 => SharpCurve::Segment(Segment { a: c, b: c + rv(rng, 0.5) }),
            1 => SharpCurve::Circle(CircleArc {
                center: c,
                radius: rng.random_range(0.05..0.4),
                x_axis: x,
                y_axis: y,
                start: 0.0,
                sweep: rng.random_range(1.0..TAU),
            }),
            2 => SharpCurve::Ellipse(EllipseArc {
                center: c,
                a: 0.3,
                b: rng.random_range(0.05..0.3),
                x_axis: x,
                y_axis: y,
                start: -PI,
                sweep: TAU,
            }),
            _ => {
                let poles: Vec<V3> = (0..6).map(|_| c + rv(rng, 0.3)).collect();
                SharpCurve::BSpline(
                    BSpline::new(3, &[0.0, 0.0, 0.0, 0.0, 0.4, 0.7, 1.0, 1.0, 1.0, 1.0], &poles, None, false).unwrap(),
                )
            }
        });
    }
    out
}

#[test]
fn nearest_curve_matches_brute_force_over_all_curves() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let curves = random_curves(&mut rng);
    let index = CurveIndex::new(curves.clone(), INDEX_SPACING);
    for _ in 0..2000 {
        let q = rv(&mut rng, 1.2);
        let brute = curves.iter().map(|c| c.closest(&q).distance).fold(f64::INFINITY, f64::min);
        let (_, p) = index.nearest(&q).unwrap();
        assert!((p.distance - brute).abs() < 1e-9, "index {} brute {brute}", p.distance);
    }
}

#[test]
fn labels_and_displacements_on_the_cube_by_hand() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let gt = load(&d.join("cube.obj"), &d.join("cube_features.yml")).unwrap();
    let (gt, norm) = gt.normalized().unwrap();
    assert_eq!((norm.center, norm.scale), ([0.5; 3], 0.5));
    let clean = sample_mesh(&gt.mesh, 5000, 3);
    let noisy = add_noise(&clean, 0.01, 4);
    assert!(clean.iter().zip(&noisy).all(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() <= 0.01)));
    assert_eq!(noisy, add_noise(&clean, 0.01, 4), "same seed, same noise");
    let index = CurveIndex::new(gt.curves.clone(), INDEX_SPACING);
    let l = label(&noisy, &index, 0.03);
    for (i, p) in noisy.iter().enumerate() {
        // Distance to the nearest edge of [-1,1]^3 from any point: the edge along axis k is at
        // distance sqrt(Σ_{j≠k} (|p_j| − 1)²) when |p_k| ≤ 1 — the minimum over the 3 axes.
        let a = p.map(|c| c.abs() as f64);
        let hand = (0..3)
            .map(|k| {
                let (j, m) = ((k + 1) % 3, (k + 2) % 3);
                let along = (a[k] - 1.0).max(0.0);
                ((a[j] - 1.0).powi(2) + (a[m] - 1.0).powi(2) + along * along).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!((l.distance[i] as f64 - hand).abs() < 1e-5, "point {i}: {} vs {hand}", l.distance[i]);
        assert_eq!(l.sharp[i], l.distance[i] <= 0.03);
        // Moving by the displacement lands on an edge.
        let moved = V3::new(
            (p[0] + l.displacement[i][0]) as f64,
            (p[1] + l.displacement[i][1]) as f64,
            (p[2] + l.displacement[i][2]) as f64,
        );
        assert!(index.nearest(&moved).unwrap().1.distance < 1e-5);
    }
    let frac = l.sharp.iter().filter(|&&s| s).count() as f64 / noisy.len() as f64;
    // A band of half-width 0.03 on both faces of each of 12 edges of length 2, over area 24:
    // 12 · 2 · 2 · 0.03 / 24 = 0.06 (up to noise and corners).
    assert!((frac - 0.06).abs() < 0.015, "{frac}");
}

#[test]
fn no_curves_means_all_smooth() {
    let index = CurveIndex::new(Vec::new(), INDEX_SPACING);
    let l = label(&[[0.0, 0.0, 0.0]], &index, 0.03);
    assert_eq!((l.sharp[0], l.displacement[0], l.distance[0]), (false, [0.0; 3], f32::INFINITY));
    assert_eq!(ptf(&[[0.0; 3]], &index), None);
}

#[test]
fn ptf_and_chamfer_by_hand() {
    let seg = vec![SharpCurve::Segment(Segment { a: V3::zeros(), b: V3::new(1.0, 0.0, 0.0) })];
    let index = CurveIndex::new(seg.clone(), INDEX_SPACING);
    // PtF: the points are 0.1 and 0.3 from the segment, so the mean is 0.2.
    let p = ptf(&[[0.5, 0.1, 0.0], [0.2, 0.0, 0.3]], &index).unwrap();
    assert!((p - 0.2).abs() < 1e-6, "{p}");
    let samples = curve_samples(&seg, CHAMFER_SPACING);
    assert_eq!(samples.len(), 501);
    // One predicted point at the middle: first term 0 (it is a sample); second term the mean of
    // |i/500 − 1/2| over i = 0..500, which is 2·(250·251/2)/500/501 = 125.5/501.
    let c = chamfer(&[[0.5, 0.0, 0.0]], &samples).unwrap();
    assert!((c - 125.5 / 501.0).abs() < 1e-6, "{c}");
    assert_eq!(chamfer(&[], &samples), None);
}
