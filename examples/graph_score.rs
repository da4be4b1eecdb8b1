//! The crease graph's scores alone, quickly: the first models of an ABC-format folder,
//! prepared as `sfcnet eval` prepares them (10 000 points, noise 0.01), for the true labels moved
//! by the true displacement and for the embedded model's consolidated sharp points. The model's
//! points are cached under `target/graph-cache/` (keyed by folder and model), so that a change
//! to the graph is scored in seconds; delete the folder after changing the model. The figures
//! are those of `sfcnet eval --graph` on the same models.
//!
//! ```sh
//! cargo run --release --example graph_score -- data/test 50
//! cargo run --release --example graph_score -- data/brep-test 50
//! ```
use std::path::PathBuf;
use std::time::Instant;

use sfcnet::eval::{EvalParams, prepare};
use sfcnet::extract::graph::score::{CORNER_TOLERANCE, CURVE_TOLERANCE, GraphScore, graph_parts, score_graph};
use sfcnet::extract::graph::{GraphParams, crease_graph, point_spacing};
use sfcnet::groundtruth::abc::{find_models, load};

/// The points cached at `path`, or `make`'s, written there for the next run.
fn cached(
    path: &PathBuf,
    make: impl FnOnce() -> Result<Vec<[f32; 3]>, Box<dyn std::error::Error>>,
) -> Result<Vec<[f32; 3]>, Box<dyn std::error::Error>> {
    if let Ok(bytes) = std::fs::read(path) {
        return Ok(bytes
            .chunks_exact(12)
            .map(|c| std::array::from_fn(|k| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap())))
            .collect());
    }
    let pts = make()?;
    std::fs::create_dir_all(path.parent().unwrap())?;
    std::fs::write(path, pts.iter().flatten().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>())?;
    Ok(pts)
}

/// One table row of `s`'s measures.
fn row(name: &str, s: &GraphScore, ms: f64) {
    let f = |v: Option<f64>| v.map_or("–".into(), |x| format!("{:.1}", 100.0 * x));
    println!(
        "| {name} | {} | {} | {} | {} | {} | {} | {ms:.1} |",
        f(s.curve_precision()),
        f(s.curve_recall()),
        s.pieces_per_curve().map_or("–".into(), |x| format!("{x:.2}")),
        f(s.corner_precision()),
        f(s.corner_recall()),
        f(s.adjacency_recall())
    );
}

/// Scores the graph on both point sources of the first COUNT models of DIR.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, count, ..] = args.as_slice() else {
        return Err("usage: graph_score DIR COUNT".into());
    };
    let count: usize = count.parse()?;
    let models = find_models(dir.as_ref())?;
    let params = EvalParams::default();
    let mut detector = None;
    let key = dir.trim_end_matches('/').replace('/', "_");
    let (mut truth_score, mut learned_score) = (GraphScore::default(), GraphScore::default());
    let (mut truth_s, mut learned_s) = (0.0, 0.0);
    let mut n = 0;
    for (i, (obj, yml)) in models.iter().enumerate().take(count) {
        let p = prepare(obj, &load(obj, yml)?, i, &params)?;
        let path = PathBuf::from(format!("target/graph-cache/{key}/{i}.bin"));
        let learned = cached(&path, || {
            let d = match &detector {
                Some(d) => d,
                None => detector.insert(sfcnet::detect::DetectorConfig::default().build()?),
            };
            let f = sfcnet::detect::detect_cloud(&p.points, d.as_ref())?;
            Ok(f.consolidated.iter().zip(&f.detection.sharp).filter(|(_, s)| **s).map(|(q, _)| *q).collect())
        })?;
        let moved = p.true_consolidated_sharp();
        let spacing = point_spacing(&p.points);
        let truth = p.index.curves();
        for (pts, score, secs) in
            [(&moved, &mut truth_score, &mut truth_s), (&learned, &mut learned_score, &mut learned_s)]
        {
            let t = Instant::now();
            let g = crease_graph(pts, spacing, &GraphParams::default());
            *secs += t.elapsed().as_secs_f64();
            let (curves, corners) = graph_parts(&g);
            score.add(&score_graph(&curves, &corners, truth, CURVE_TOLERANCE, CORNER_TOLERANCE));
        }
        n += 1;
    }
    println!("{n} models of {dir}");
    println!(
        "| points | curve precision | curve recall | curves per true curve | corner precision | corner recall | adjacencies | ms |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    row("learned", &learned_score, 1e3 * learned_s / n as f64);
    row("true labels", &truth_score, 1e3 * truth_s / n as f64);
    Ok(())
}
