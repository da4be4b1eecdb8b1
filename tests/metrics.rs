//! Label metrics on cases worked out by hand, and evaluation of a method that predicts nothing.

use std::path::Path;

use sfcnet::detect::{ClassicDetector, ClassicParams, Detector, Threshold};
use sfcnet::eval::{EvalParams, evaluate};
use sfcnet::metrics::{LabelMetrics, label_metrics, mean};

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
    use sfcnet::abc::SharpCurve;
    use sfcnet::curves::{CircleArc, Segment, V3};
    use sfcnet::eval::score_primitives;
    use sfcnet::extract::Primitive;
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
