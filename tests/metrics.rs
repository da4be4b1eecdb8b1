//! Label metrics on cases worked out by hand, and evaluation of a method that predicts nothing.

use std::path::Path;

use sfcnet::detect::{ClassicDetector, ClassicParams, Detector, Threshold};
use sfcnet::eval::metrics::{LabelMetrics, label_metrics, mean};
use sfcnet::eval::{EvalParams, evaluate};

#[test]
fn label_metrics_by_hand() {
    // TP 2, FP 1, FN 1, TN 4 → P 2/3, R 2/3, IoU 2/4, F1 2/3, Acc 6/8.
    let pred = [true, true, true, false, false, false, false, false];
    let truth = [true, true, false, true, false, false, false, false];
    let m = label_metrics(&pred, &truth);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(m.precision, 2.0 / 3.0) && close(m.recall, 2.0 / 3.0) && close(m.iou, 0.5));
    assert!(close(m.f1, 2.0 / 3.0) && close(m.accuracy, 0.75));
    // Nothing predicted, something to find: precision 0 by convention, recall 0, accuracy 1/2.
    let m = label_metrics(&[false, false], &[true, false]);
    assert_eq!((m.precision, m.recall, m.iou, m.f1, m.accuracy), (0.0, 0.0, 0.0, 0.0, 0.5));
    // Nothing to find and nothing found: every metric 1.
    let m = label_metrics(&[false; 3], &[false; 3]);
    assert_eq!(m, LabelMetrics { precision: 1.0, recall: 1.0, iou: 1.0, f1: 1.0, accuracy: 1.0 });
    // Averaging is per shape.
    let a = LabelMetrics { precision: 1.0, recall: 0.0, iou: 0.5, f1: 0.2, accuracy: 1.0 };
    let b = LabelMetrics { precision: 0.0, recall: 1.0, iou: 0.0, f1: 0.4, accuracy: 0.5 };
    let m = mean(&[a, b]);
    assert_eq!((m.precision, m.recall, m.iou, m.accuracy), (0.5, 0.5, 0.25, 0.75));
    assert!((m.f1 - 0.3).abs() < 1e-12);
}

#[test]
fn a_method_that_predicts_nothing_is_reported_not_a_crash() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let never = ClassicDetector::new(ClassicParams { threshold: Threshold::Fixed(1.0), ..Default::default() });
    let dets: [&dyn Detector; 1] = [&never];
    let r = evaluate(&dir, &dets, &EvalParams { points: 2000, ..Default::default() }, |_, _| {}).unwrap();
    assert_eq!(r.rows[0].shapes_without_prediction, 3);
    assert_eq!((r.rows[0].ptf, r.rows[0].chamfer), (None, None));
    assert_eq!(r.rows[0].labels.recall, 0.0);
    assert!(r.table().contains("| classic | 0.00 |"));
}

#[test]
fn primitive_matching_by_hand() {
    use sfcnet::eval::score_primitives;
    use sfcnet::extract::Primitive;
    use sfcnet::geometry::curves::SharpCurve;
    use sfcnet::geometry::curves::{CircleArc, Segment, V3};
    let curves = vec![
        SharpCurve::Segment(Segment { a: V3::new(0.0, 0.0, 0.0), b: V3::new(1.0, 0.0, 0.0) }),
        SharpCurve::Circle(CircleArc::full(V3::new(0.0, 0.0, 1.0), 0.5, V3::x(), V3::y())),
        SharpCurve::Segment(Segment { a: V3::new(0.0, 2.0, 0.0), b: V3::new(0.0, 3.0, 0.0) }),
    ];
    let tilt = 0.01f64; // the extracted segment ends 0.01 off at x = 1: 0.573° off the true line
    let prims = vec![
        Primitive::Segment { start: [0.0, 0.0, 0.0], end: [1.0, tilt, 0.0] },
        Primitive::Circle {
            center: [0.02, 0.0, 1.0],
            normal: [0.0, 0.0, 1.0],
            x_axis: [1.0, 0.0, 0.0],
            radius: 0.51,
            start_angle: 0.0,
            end_angle: std::f64::consts::TAU,
            closed: true,
        },
        Primitive::Segment { start: [5.0, 5.0, 5.0], end: [6.0, 5.0, 5.0] },
    ];
    let s = score_primitives(&prims, &curves, 0.1);
    assert_eq!((s.extracted, s.curves, s.matched), (3, 3, 2));
    assert!((s.precision().unwrap() - 2.0 / 3.0).abs() < 1e-12 && (s.recall().unwrap() - 2.0 / 3.0).abs() < 1e-12);
    assert!((s.direction_error_deg.unwrap() - tilt.atan().to_degrees()).abs() < 1e-9);
    assert!((s.center_error.unwrap() - 0.02).abs() < 1e-12 && (s.radius_error.unwrap() - 0.01).abs() < 1e-12);
    // A tolerance below the circle's offset leaves only the segment.
    assert_eq!(score_primitives(&prims, &curves, 0.025).matched, 1);
}

/// Distance from `p` to the nearest of the 12 edges of the cube [-1,1]³, by brute force.
fn cube_edge_distance(p: &[f32; 3]) -> f64 {
    let p = p.map(|c| c as f64);
    let mut best = f64::INFINITY;
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for sb in [-1.0, 1.0] {
            for sc in [-1.0, 1.0] {
                let along = (p[a].abs() - 1.0).max(0.0);
                best = best.min((along * along + (p[b] - sb) * (p[b] - sb) + (p[c] - sc) * (p[c] - sc)).sqrt());
            }
        }
    }
    best
}

#[test]
fn ptf_parts_and_distance_bins_by_brute_force() {
    use sfcnet::eval::{DISTANCE_BINS, prepare, score};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let (obj, yml) = (dir.join("cube.obj"), dir.join("cube_features.yml"));
    let gt = sfcnet::groundtruth::abc::load(&obj, &yml).unwrap();
    let params = EvalParams { points: 4000, noise: 0.02, ..Default::default() };
    let p = prepare(&obj, &gt, 0, &params).unwrap();
    let d: Vec<f64> = p.points.iter().map(cube_edge_distance).collect();
    let mean_where = |keep: &dyn Fn(f64) -> bool| {
        let v: Vec<f64> = d.iter().copied().filter(|x| keep(*x)).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    // A method that labels every point sharp and moves none.
    let all = vec![true; p.points.len()];
    let r = score(&p, &all, &p.points, 0.0);
    let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() < 1e-4;
    let in_band = mean_where(&|x| x <= 0.03);
    assert!(close(r.ptf_parts.true_positives_raw, in_band), "{:?} vs {in_band}", r.ptf_parts);
    assert!(close(r.ptf_parts.true_positives, in_band));
    let near = mean_where(&|x| x <= 0.12);
    assert!(close(r.ptf_parts.without_far, near), "{:?} vs {near}", r.ptf_parts);
    assert!(close(r.ptf, mean_where(&|_| true)));
    // Every point falls in its bin of distance / d_max (a point within 1e-5 of a bin edge may
    // go either way), and a method predicting everything has every share 100%.
    let mut lo = 0.0;
    for (i, e) in DISTANCE_BINS.iter().enumerate() {
        let hi = *e as f64 * 0.03;
        let sure = d.iter().filter(|x| **x > lo + 1e-5 && **x <= hi - 1e-5).count() as u64;
        let maybe = d.iter().filter(|x| **x > lo - 1e-5 && **x <= hi + 1e-5).count() as u64;
        let got = r.by_distance.points[i];
        assert!((sure..=maybe).contains(&got), "bin {i}: {got} not in {sure}..={maybe}");
        assert_eq!(r.by_distance.predicted[i], got);
        lo = hi;
    }
    // Moving every point by its true displacement puts the true positives on the edges.
    let moved: Vec<[f32; 3]> =
        p.points.iter().zip(&p.truth.displacement).map(|(q, v)| [q[0] + v[0], q[1] + v[1], q[2] + v[2]]).collect();
    let r = score(&p, &all, &moved, 0.0);
    assert!(r.ptf_parts.true_positives.unwrap() < 1e-4, "{:?}", r.ptf_parts);
}

#[test]
fn false_positives_on_a_non_sharp_seam_by_brute_force() {
    use sfcnet::eval::{prepare, score};
    // The cylinder fixture (radius 1, height 2; normalised: centred, unit scale): sharp rims at
    // z = ±1 and a non-sharp seam along x = 1, y = 0.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let (obj, yml) = (dir.join("cylinder.obj"), dir.join("cylinder_features.yml"));
    let gt = sfcnet::groundtruth::abc::load(&obj, &yml).unwrap();
    let p = prepare(&obj, &gt, 0, &EvalParams { points: 5000, ..Default::default() }).unwrap();
    let f = |q: &[f32; 3]| q.map(|c| c as f64);
    let rim = |q: [f64; 3]| {
        let r = (q[0] * q[0] + q[1] * q[1]).sqrt() - 1.0;
        (r * r + (q[2] - 1.0).powi(2)).sqrt().min((r * r + (q[2] + 1.0).powi(2)).sqrt())
    };
    let seam = |q: [f64; 3]| {
        let z = q[2].clamp(-1.0, 1.0);
        ((q[0] - 1.0).powi(2) + q[1] * q[1] + (q[2] - z).powi(2)).sqrt()
    };
    // Points within 1e-5 of either threshold may go either way.
    let count =
        |a: f64, b: f64| p.points.iter().filter(|q| rim(f(q)) > 0.03 + a && seam(f(q)) <= 0.03 - b).count() as u64;
    let (sure, maybe) = (count(1e-5, 1e-5), count(-1e-5, -1e-5));
    let all = vec![true; p.points.len()];
    let c = score(&p, &all, &p.points, 0.0).smooth;
    assert!(sure > 20 && (sure..=maybe).contains(&c.near_smooth), "{} not in {sure}..={maybe}", c.near_smooth);
    assert_eq!(c.near_smooth_predicted, c.near_smooth);
    let fp = p.points.iter().filter(|q| rim(f(q)) > 0.03).count() as u64;
    assert!(c.false_positives.abs_diff(fp) <= 2, "{} vs {fp}", c.false_positives);
    // Labelling nothing sharp leaves no false positive anywhere.
    let c = score(&p, &vec![false; p.points.len()], &p.points, 0.0).smooth;
    assert_eq!((c.near_smooth_predicted, c.false_positives), (0, 0));
}
