//! Measures the classic detector's mean F1 over a grid of parameters on the synthetic validation
//! split (or any ABC-format folder), at noise 0, 0.01 and 0.02 with d_max 0.03, labels from the
//! oracle. `docs/classic-detector.md` quotes its output.
//!
//! Run: `cargo run --release -- data synth --count 200 --seed 2 --out data/val`, then
//!      `cargo run --release --example tune_classic data/val [points]`

use std::path::PathBuf;

use sfcnet::detect::classic::{Threshold, surface_variation_scores, threshold_for};
use sfcnet::eval::metrics::{label_metrics, mean};
use sfcnet::eval::{EvalParams, prepare};
use sfcnet::groundtruth::abc::{find_models, load};

fn main() {
    let dir: PathBuf = std::env::args().nth(1).unwrap_or_else(|| "data/val".into()).into();
    let points: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let models = find_models(&dir).expect("readable folder");
    let ks = [16usize, 24, 32];
    let fixed = [0.06f32, 0.09, 0.12, 0.15, 0.2, 0.25, 0.3];
    let adaptive = [
        (0.06f32, 3.0f32),
        (0.09, 3.0),
        (0.12, 3.0),
        (0.15, 3.0),
        (0.09, 1.5),
        (0.12, 1.5),
        (0.15, 1.5),
        (0.12, 2.0),
        (0.15, 2.0),
        (0.12, 1.0),
        (0.15, 1.0),
        (0.12, 6.0),
    ];
    for noise in [0.0f32, 0.01, 0.02] {
        let params = EvalParams { points, noise, ..Default::default() };
        let data: Vec<_> = models
            .iter()
            .enumerate()
            .map(|(i, (o, y))| prepare(o, &load(o, y).expect("model"), i, &params).expect("prepared"))
            .collect();
        println!("\nnoise {noise}, d_max 0.03: mean F1 over {} models of {}", data.len(), dir.display());
        let head: Vec<String> = fixed
            .iter()
            .map(|t| format!("fixed {t}"))
            .chain(adaptive.iter().map(|(f, s)| format!("adaptive {f}/{s}")))
            .collect();
        println!("| k | {} |", head.join(" | "));
        println!("|---|{}|", vec!["---:"; head.len()].join("|"));
        for k in ks {
            let scores: Vec<Vec<f32>> =
                data.iter().map(|p| surface_variation_scores(&p.points, k).expect("scores")).collect();
            let eval = |rule: Threshold| {
                let ms: Vec<_> = scores
                    .iter()
                    .zip(&data)
                    .map(|(s, p)| {
                        let th = threshold_for(s, rule);
                        label_metrics(&s.iter().map(|&v| v > th).collect::<Vec<_>>(), &p.truth.sharp)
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
