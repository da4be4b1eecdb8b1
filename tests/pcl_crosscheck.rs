//! sfcnet's RANSAC fits against PCL's (SACMODEL_LINE, SACMODEL_CIRCLE3D with coefficient
//! optimisation) on the same noisy points. The PCL tool is built by scripts/test.sh
//! (cpp/tests/ransac_pcl.cpp) and found through SFCNET_PCL_RANSAC.

use std::process::Command;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::extract::{ExtractParams, Primitive, extract};

fn tool() -> Option<String> {
    match std::env::var("SFCNET_PCL_RANSAC") {
        Ok(p) if std::path::Path::new(&p).is_file() => Some(p),
        _ => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI must build the PCL tool (scripts/test.sh sets SFCNET_PCL_RANSAC)"
            );
            eprintln!("SFCNET_PCL_RANSAC not set: run scripts/test.sh for the PCL cross-check");
            None
        }
    }
}

fn pcl_fit(tool: &str, pts: &[[f32; 3]], kind: &str, thr: f64) -> Vec<f64> {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("p.xyz");
    let text: String = pts.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect();
    std::fs::write(&f, text).unwrap();
    let out = Command::new(tool).arg(&f).arg(kind).arg(thr.to_string()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().split_whitespace().skip(1).map(|t| t.parse().unwrap()).collect()
}

fn norm(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / l)
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (a, b) = (norm(a), norm(b));
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).abs().min(1.0).acos().to_degrees()
}

#[test]
fn lines_agree_with_pcl() {
    let Some(tool) = tool() else { return };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let noise = 0.003;
    for _ in 0..3 {
        let a = [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)];
        let b = [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)];
        let pts: Vec<[f32; 3]> = (0..300)
            .map(|i| {
                let t = i as f64 / 299.0;
                [0, 1, 2].map(|k| (a[k] + t * (b[k] - a[k]) + rng.random_range(-noise..noise)) as f32)
            })
            .collect();
        let ours = extract(&pts, 1.0, &ExtractParams::default());
        let Primitive::Segment { start, end } = ours.primitives[0].primitive else { panic!("not a segment") };
        let c = pcl_fit(&tool, &pts, "line", 3.0 * noise);
        let (p, d) = ([c[0], c[1], c[2]], [c[3], c[4], c[5]]);
        let ours_dir = [end[0] - start[0], end[1] - start[1], end[2] - start[2]];
        assert!(angle_deg(ours_dir, d) < 0.5, "direction differs by {}°", angle_deg(ours_dir, d));
        // Our segment's midpoint lies on PCL's line within the noise.
        let m = [0, 1, 2].map(|k| (start[k] + end[k]) / 2.0 - p[k]);
        let dn = norm(d);
        let along = m[0] * dn[0] + m[1] * dn[1] + m[2] * dn[2];
        let off = ((0..3).map(|k| (m[k] - along * dn[k]).powi(2)).sum::<f64>()).sqrt();
        assert!(off < noise, "midpoint {off} off PCL's line");
    }
}

#[test]
fn circles_agree_with_pcl() {
    let Some(tool) = tool() else { return };
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let noise = 0.002;
    for (r, sweep) in [(0.4, std::f64::consts::TAU), (0.25, 4.0), (0.6, 2.5)] {
        let pts: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                let a = sweep * i as f64 / 400.0;
                // A tilted plane: x along (1,0,0), y along (0, cos 30°, sin 30°).
                let (c30, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
                let q = [0.1 + r * a.cos(), -0.2 + r * a.sin() * c30, 0.3 + r * a.sin() * s30];
                q.map(|v| (v + rng.random_range(-noise..noise)) as f32)
            })
            .collect();
        let ours = extract(&pts, 1.0, &ExtractParams::default());
        let Primitive::Circle { center, normal, radius, .. } = ours.primitives[0].primitive else {
            panic!("not a circle")
        };
        let c = pcl_fit(&tool, &pts, "circle", 3.0 * noise);
        let (pc, pr, pn) = ([c[0], c[1], c[2]], c[3], [c[4], c[5], c[6]]);
        let dc = ((0..3).map(|k| (center[k] - pc[k]).powi(2)).sum::<f64>()).sqrt();
        let truth = [0.1, -0.2, 0.3];
        let err = |c: [f64; 3]| ((0..3).map(|k| (c[k] - truth[k]).powi(2)).sum::<f64>()).sqrt();
        eprintln!(
            "r {r} sweep {sweep}: ours centre err {:.5} radius err {:.5}; PCL centre err {:.5} radius err {:.5}",
            err(center),
            (radius - r).abs(),
            err(pc),
            (pr - r).abs()
        );
        // The two agree within a few noise widths (PCL's estimate of a short arc is the looser),
        // and ours is never farther from the truth than PCL's.
        assert!(dc < 5.0 * noise, "centres differ by {dc} (r {r})");
        assert!((radius - pr).abs() < 5.0 * noise, "radii {radius} vs {pr}");
        assert!(err(center) <= err(pc) + 1e-4 && (radius - r).abs() <= (pr - r).abs() + 1e-4);
        assert!(angle_deg(normal, pn) < 1.0, "normals differ by {}°", angle_deg(normal, pn));
    }
}
