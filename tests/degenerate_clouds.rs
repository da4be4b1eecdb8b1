//! Detection on degenerate point sets: every point equal, collinear, coplanar, duplicated,
//! 1 to 10 points, coordinates of 1e30, extents of 1e-30, and boxes flat in one axis. Each
//! detector either answers every point with a score in [0,1] and a finite displacement, or
//! refuses with a message; it never panics and never answers NaN. (Measured on 2026-12-17:
//! the classic detector refuses fewer than 3 points and marks some points of the volume grids,
//! the learned one marks 50 of the 500 collinear points; all else is answered all smooth.)

use sfcnet::detect::learned::LearnedDetector;
use sfcnet::detect::{ClassicDetector, Detector, detect_cloud};

fn grid(n: usize) -> Vec<[f32; 3]> {
    (0..n).map(|i| [(i % 7) as f32, (i / 7 % 5) as f32, (i / 35) as f32 * 0.5]).collect()
}

fn cases() -> Vec<(String, Vec<[f32; 3]>)> {
    let mut c: Vec<(String, Vec<[f32; 3]>)> = Vec::new();
    for n in 1..=10 {
        c.push((format!("{n} points"), grid(n)));
    }
    c.push(("all equal".into(), vec![[0.25, -3.0, 7.0]; 500]));
    c.push(("collinear".into(), (0..500).map(|i| [i as f32, 2.0 * i as f32, -(i as f32)]).collect()));
    c.push(("coplanar".into(), grid(500).iter().map(|p| [p[0], p[1], p[0] + p[1]]).collect()));
    c.push(("flat box".into(), grid(500).iter().map(|p| [p[0], p[1], 0.0]).collect()));
    c.push(("duplicated".into(), grid(250).iter().flat_map(|p| [*p, *p]).collect()));
    c.push(("two clusters".into(), (0..400).map(|i| if i % 2 == 0 { [0.0; 3] } else { [1.0, 1.0, 1.0] }).collect()));
    c.push(("coordinates of 1e30".into(), grid(500).iter().map(|p| p.map(|v| v * 1e30 + 1e30)).collect()));
    c.push(("extent of 1e-30".into(), grid(500).iter().map(|p| p.map(|v| v * 1e-30)).collect()));
    c.push(("1e-30 extent far away".into(), grid(500).iter().map(|p| p.map(|v| v * 1e-30 + 5e5)).collect()));
    c.push((
        "largest floats".into(),
        vec![[f32::MAX, -f32::MAX, f32::MAX], [-f32::MAX, f32::MAX, 0.0], [0.0; 3], [1.0; 3]],
    ));
    c
}

fn check(det: &dyn Detector) {
    for (name, pts) in cases() {
        assert!(pts.iter().flatten().all(|v| v.is_finite()), "{name}: the case itself is finite");
        match detect_cloud(&pts, det) {
            Ok(f) => {
                let d = &f.detection;
                assert_eq!(d.sharp.len(), pts.len(), "{}: {name}: a label per point", det.name());
                for (i, s) in d.score.iter().enumerate() {
                    assert!((0.0..=1.0).contains(s), "{}: {name}: point {i} scored {s}", det.name());
                }
                for (i, (v, q)) in d.displacement.iter().zip(&f.consolidated).enumerate() {
                    assert!(
                        v.iter().chain(q).all(|c| c.is_finite()),
                        "{}: {name}: point {i} moved by {v:?}",
                        det.name()
                    );
                }
            }
            Err(e) => assert!(!e.to_string().is_empty(), "{}: {name}: an error without a message", det.name()),
        }
    }
}

#[test]
fn classic_answers_or_refuses_every_degenerate_cloud() {
    check(&ClassicDetector::default());
}

#[test]
fn learned_answers_or_refuses_every_degenerate_cloud() {
    check(&LearnedDetector::embedded().expect("the embedded model"));
}
