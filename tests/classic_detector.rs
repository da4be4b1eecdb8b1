//! The classic detector on analytic shapes whose sharp sets are known by hand.

use sfcnet::detect::classic::{Threshold, surface_variation_scores, threshold_for};
use sfcnet::detect::{ClassicDetector, ClassicParams, DetectError, Detector, detect_cloud};
use sfcnet::geometry::shapes::{Solid, sample_union};

/// Distance from p to the nearest edge of the cube [-1,1]^3: on a face where |p_a| = 1, the
/// distance to that face's boundary edges is 1 - max over the other two |p_b|.
fn cube_edge_distance(p: [f32; 3]) -> f32 {
    let a: [f32; 3] = p.map(f32::abs);
    // Sort so that a[2] is the face axis (≈ 1), the edge is reached by the larger of the others.
    let mut s = a;
    s.sort_by(f32::total_cmp);
    1.0 - s[1]
}

#[test]
fn cube_edges_and_corners_found_faces_smooth() {
    let pts = sample_union(&[Solid::Box { min: [-1.0; 3], max: [1.0; 3] }], 12_000, 0.0, 3);
    let f = detect_cloud(&pts, &ClassicDetector::default()).unwrap();
    let (mut near, mut near_hit, mut far, mut far_hit) = (0, 0, 0, 0);
    for (p, &s) in pts.iter().zip(&f.detection.sharp) {
        let d = cube_edge_distance(*p);
        if d < 0.02 {
            near += 1;
            near_hit += s as usize;
        } else if d > 0.15 {
            far += 1;
            far_hit += s as usize;
        }
    }
    assert!(near > 200 && far > 5000);
    assert!(near_hit as f64 / near as f64 > 0.9, "edge recall {near_hit}/{near}");
    assert_eq!(far_hit, 0, "no face point farther than 0.15 from an edge is sharp");
    // All 8 corners have a sharp point within 0.05.
    for c in 0..8 {
        let corner = [c & 1, c & 2, c & 4].map(|b| if b == 0 { -1.0f32 } else { 1.0 });
        let hit = pts
            .iter()
            .zip(&f.detection.sharp)
            .any(|(p, &s)| s && (0..3).map(|a| (p[a] - corner[a]).powi(2)).sum::<f32>().sqrt() < 0.05);
        assert!(hit, "corner {corner:?}");
    }
    // The classic detector does not displace.
    assert!(f.detection.displacement.iter().all(|d| *d == [0.0; 3]));
    assert_eq!(f.consolidated, pts);
}

#[test]
fn sphere_has_no_sharp_point() {
    for seed in 0..3 {
        let pts = sample_union(&[Solid::Sphere { center: [0.0; 3], radius: 1.0 }], 10_000, 0.0, seed);
        let d = ClassicDetector::default().detect(&pts).unwrap();
        assert_eq!(d.sharp_count(), 0, "seed {seed}");
        let fixed = ClassicDetector::new(ClassicParams { threshold: Threshold::Fixed(0.2), ..Default::default() });
        assert_eq!(fixed.detect(&pts).unwrap().sharp_count(), 0);
    }
}

#[test]
fn plane_scores_zero_and_right_angle_fold_scores_by_hand() {
    // A flat grid: every covariance has λ0 = 0 exactly.
    let plane: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32, (i / 20) as f32, 0.0]).collect();
    assert!(surface_variation_scores(&plane, 16).unwrap().iter().all(|&s| s < 1e-6));
    // Four points: corners of a regular tetrahedron → isotropic covariance, λ0 = λ1 = λ2 → score 1.
    let tet = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
    for s in surface_variation_scores(&tet, 4).unwrap() {
        assert!((s - 1.0).abs() < 1e-5, "{s}");
    }
}

#[test]
fn result_is_invariant_to_translation_and_scale() {
    let pts = sample_union(&[Solid::Cylinder { base: [0.0; 3], radius: 0.5, height: 1.0 }], 5000, 0.01, 8);
    let moved: Vec<[f32; 3]> = pts.iter().map(|p| [p[0] * 250.0 + 1000.0, p[1] * 250.0 - 30.0, p[2] * 250.0]).collect();
    let a = detect_cloud(&pts, &ClassicDetector::default()).unwrap();
    let b = detect_cloud(&moved, &ClassicDetector::default()).unwrap();
    let differ = a.detection.sharp.iter().zip(&b.detection.sharp).filter(|(x, y)| x != y).count();
    assert!(differ <= 5, "{differ} labels changed under a similarity transform");
    assert!((b.normalization.scale / a.normalization.scale - 250.0).abs() < 1e-3);
}

#[test]
fn adaptive_threshold_by_hand() {
    // median 0.1, MAD 0.1 → 0.1 + 2·1.4826·0.1 = 0.39652; floor 0.5 wins when higher.
    let s = [0.0, 0.1, 0.2, 0.05, 0.15];
    let rule = |floor| Threshold::Adaptive { floor, spread: 2.0 };
    assert!((threshold_for(&s, rule(0.0)) - 0.1 - 2.0 * 1.4826 * 0.05).abs() < 1e-6);
    assert_eq!(threshold_for(&s, rule(0.5)), 0.5);
    assert_eq!(threshold_for(&s, Threshold::Fixed(0.3)), 0.3);
}

#[test]
fn bad_parameters_and_tiny_clouds_are_errors() {
    let d = |k, threshold| ClassicDetector::new(ClassicParams { k, threshold });
    let pts = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(matches!(d(2, Threshold::default()).detect(&pts), Err(DetectError::Parameter { name: "k", .. })));
    assert!(matches!(d(16, Threshold::Fixed(1.5)).detect(&pts), Err(DetectError::Parameter { .. })));
    assert!(matches!(d(16, Threshold::default()).detect(&pts[..2]), Err(DetectError::TooSmall { got: 2, need: 3 })));
    assert!(d(16, Threshold::default()).detect(&pts).is_ok(), "k larger than the cloud is clamped");
    assert!(detect_cloud(&[], &ClassicDetector::default()).is_err());
}
