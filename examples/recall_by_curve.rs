//! Diagnostic: for each model of an ABC-format folder, the points within `d_max` of a sharp
//! curve, with the index of that curve (in the order `sfcnet::groundtruth::abc::load` keeps the sharp
//! curves), their distance, whether the embedded model labels them sharp, and its score. CSV on stdout;
//! `benches/recall_by_curve.py` joins it with each curve's dihedral angle from the mesh.
//!
//! Run: `cargo run --release --example recall_by_curve DIR N [PASSES [MODEL.sfm | classic]] > points.csv`

use std::path::Path;

use nalgebra::Vector3;
use sfcnet::detect::Detector;
use sfcnet::detect::classic::ClassicDetector;
use sfcnet::detect::learned::LearnedDetector;
use sfcnet::eval::{EvalParams, prepare};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = Path::new(args.first().ok_or("usage: recall_by_curve DIR N [PASSES [MODEL]]")?);
    let n: usize = args.get(1).map_or(Ok(20), |a| a.parse())?;
    let passes: usize = args.get(2).map_or(Ok(1), |a| a.parse())?;
    let det: Box<dyn Detector> = match args.get(3).map(String::as_str) {
        Some("classic") => Box::new(ClassicDetector::default()),
        Some(m) => Box::new(
            LearnedDetector::from_file(Path::new(m), sfcnet::detect::learned::device("flex")?)?.with_passes(passes)?,
        ),
        None => Box::new(LearnedDetector::embedded()?.with_passes(passes)?),
    };
    let params = EvalParams::default();
    let mut objs: Vec<_> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "obj"))
        .collect();
    objs.sort();
    println!("model,curve,distance,predicted,score");
    for (i, obj) in objs.iter().take(n).enumerate() {
        let stem = obj.file_stem().and_then(|s| s.to_str()).ok_or("bad file name")?;
        let yml = obj.with_file_name(format!("{stem}_features.yml"));
        let gt = sfcnet::groundtruth::abc::load(obj, &yml)?;
        let p = prepare(obj, &gt, i, &params)?;
        let f = sfcnet::detect::detect_cloud(&p.points, det.as_ref())?;
        for (j, q) in p.points.iter().enumerate() {
            if p.truth.distance[j] > params.d_max {
                continue;
            }
            let v = Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64);
            if let Some((c, _)) = p.index.nearest(&v) {
                println!(
                    "{stem},{c},{:.5},{},{:.3}",
                    p.truth.distance[j],
                    u8::from(f.detection.sharp[j]),
                    f.detection.score[j]
                );
            }
        }
    }
    Ok(())
}
