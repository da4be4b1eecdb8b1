//! Measures the classic detector's F1 over a grid of parameters on analytic solids with exact
//! creases (random boxes, cylinders and spheres, 10k points, normalised to [-1,1]^3, labels:
//! distance of the noisy point to the nearest crease ≤ 0.03). Prints one table per noise
//! level; `docs/classic-detector.md` quotes it.
//!
//! Run: `cargo run --release --example tune_classic [shapes-per-kind]`

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::Normalization;
use sfcnet::detect::classic::{Threshold, surface_variation_scores, threshold_for};
use sfcnet::metrics::{label_metrics, mean};
use sfcnet::shapes::{Solid, sample_union};

fn shapes(per_kind: usize, seed: u64) -> Vec<Solid> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for _ in 0..per_kind {
        let e = [rng.random_range(0.3..1.0f32), rng.random_range(0.3..1.0f32), rng.random_range(0.3..1.0f32)];
        out.push(Solid::Box { min: [0.0; 3], max: e });
        out.push(Solid::Cylinder {
            base: [0.0; 3],
            radius: rng.random_range(0.2..0.6),
            height: rng.random_range(0.3..1.0),
        });
    }
    for _ in 0..per_kind.div_ceil(2) {
        out.push(Solid::Sphere { center: [0.0; 3], radius: 1.0 });
    }
    out
}

fn main() {
    let per_kind: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(6);
    let solids = shapes(per_kind, 7);
    let ks = [8usize, 16, 24, 32, 48];
    let fixed = [0.03f32, 0.06, 0.09, 0.12, 0.15, 0.2, 0.25, 0.3];
    let adaptive = [
        (0.03f32, 3.0f32),
        (0.06, 3.0),
        (0.09, 3.0),
        (0.12, 3.0),
        (0.06, 6.0),
        (0.09, 6.0),
        (0.12, 6.0),
        (0.15, 6.0),
        (0.09, 10.0),
        (0.15, 10.0),
    ];
    for noise in [0.0f32, 0.01, 0.02] {
        // Per shape: noisy normalised points and their true labels.
        let data: Vec<(Vec<[f32; 3]>, Vec<bool>)> = solids
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let clean = sample_union(std::slice::from_ref(s), 10_000, 0.0, 100 + i as u64);
                let norm = Normalization::fit(&clean).expect("non-empty");
                let mut rng = ChaCha8Rng::seed_from_u64(500 + i as u64);
                let pts: Vec<[f32; 3]> = clean
                    .iter()
                    .map(|&p| norm.apply(p).map(|c| c + noise * (2.0 * rng.random::<f32>() - 1.0)))
                    .collect();
                let creases = s.creases();
                let truth = pts
                    .iter()
                    .map(|&p| {
                        let q = norm.invert(p);
                        creases.iter().map(|c| c.distance(q)).fold(f32::INFINITY, f32::min) / norm.scale as f32 <= 0.03
                    })
                    .collect();
                (pts, truth)
            })
            .collect();
        println!("\nnoise {noise}: mean F1 over {} shapes (boxes, cylinders, spheres)", data.len());
        println!(
            "| k | {} | {} |",
            fixed.map(|t| format!("fixed {t}")).join(" | "),
            adaptive.map(|(f, s)| format!("adaptive {f}/{s}")).join(" | ")
        );
        println!("|---|{}|", vec!["---:"; fixed.len() + adaptive.len()].join("|"));
        for k in ks {
            let scores: Vec<Vec<f32>> =
                data.iter().map(|(p, _)| surface_variation_scores(p, k).expect("scores")).collect();
            let eval = |rule: Threshold| {
                let ms: Vec<_> = scores
                    .iter()
                    .zip(&data)
                    .map(|(s, (_, t))| {
                        let th = threshold_for(s, rule);
                        let pred: Vec<bool> = s.iter().map(|&v| v > th).collect();
                        label_metrics(&pred, t)
                    })
                    .collect();
                mean(&ms).f1
            };
            let cols: Vec<String> = fixed
                .iter()
                .map(|&t| eval(Threshold::Fixed(t)))
                .chain(adaptive.iter().map(|&(floor, spread)| eval(Threshold::Adaptive { floor, spread })))
                .map(|f| format!("{f:.3}"))
                .collect();
            println!("| {k} | {} |", cols.join(" | "));
        }
    }
}
