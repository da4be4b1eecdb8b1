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
