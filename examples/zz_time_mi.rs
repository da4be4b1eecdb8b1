#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use sfcnet::eval::{EvalParams, prepare};
use sfcnet::learned::LearnedDetector;
use std::path::Path;
use std::time::Instant;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let obj = Path::new("data/val/part_00003.obj");
    let gt = sfcnet::abc::load(obj, Path::new("data/val/part_00003_features.yml"))?;
    let p = prepare(obj, &gt, 3, &EvalParams::default())?;
    for passes in [std::env::var("PASSES").map(|s| s.parse().unwrap()).unwrap_or(2usize)] {
        let det = LearnedDetector::embedded()?.with_passes(passes)?;
        let mut ts = vec![];
        let mut sharp = 0;
        for _ in 0..30 {
            let t = Instant::now();
            let d = det.detect_normalized(&p.points)?;
            ts.push(t.elapsed().as_secs_f64() * 1e3);
            sharp = d.sharp.iter().filter(|&&s| s).count();
        }
        ts.sort_by(|a, b| a.total_cmp(b));
        println!("passes {passes}: median {:.1} ms (min {:.1}) sharp {sharp}", ts[15], ts[0]);
    }
    Ok(())
}
