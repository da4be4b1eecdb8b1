//! `sfcnet extract`: lines and circles from a cloud's sharp points.

use std::path::PathBuf;

use clap::Args;

use crate::declared;
use sfcnet::PointCloud;
use sfcnet::extract::{ExtractParams, extract_features, to_obj};
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};

#[derive(Args)]
pub struct ExtractArgs {
    /// A cloud (detection runs first) or a PLY written by `sfcnet detect` (its `sharp` and
    /// `dx dy dz` are used).
    input: PathBuf,
    /// Output JSON with the primitives (schema in docs/primitives.md).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the primitives as OBJ polylines.
    #[arg(long)]
    obj: Option<PathBuf>,
    // Help and range from the registry's `resample_creases` spacing (absolute or N%).
    #[arg(long, help = declared::help("resample_creases", "spacing"),
          value_parser = declared::length_parser("resample_creases", "spacing"))]
    resample: Option<sfcnet::frontends::ops::Value>,
    /// With --resample: write the cloud with each primitive's points replaced by its samples.
    #[arg(long, requires = "resample")]
    resampled: Option<PathBuf>,
    #[command(flatten)]
    detection: crate::DetectionArgs,
    /// Inlier distance of the fits (input units; default derived from the points).
    #[arg(long)]
    inlier_threshold: Option<f32>,
    /// Largest gap inside a primitive (input units; default derived from the points).
    #[arg(long)]
    gap: Option<f32>,
    /// Fewest points of a primitive.
    #[arg(long, default_value_t = 8)]
    min_inliers: usize,
    #[arg(long, help = declared::help("extract_primitives", "seed"),
          default_value = declared::default("extract_primitives", "seed"),
          value_parser = declared::parser::<u64>("extract_primitives", "seed"))]
    seed: u64,
}

pub fn run(a: ExtractArgs, quiet: bool) -> Result<(), String> {
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let f = a.detection.features(&cloud)?;
    let resample = a.resample.as_ref().map(|v| v.length(sfcnet::geometry::normalize::bbox_diagonal(cloud.positions())));
    let params = ExtractParams {
        threshold: a.inlier_threshold,
        gap: a.gap,
        min_inliers: a.min_inliers,
        seed: a.seed,
        ..Default::default()
    };
    let spin = sfcnet::progress::spinner("extracting", quiet);
    let ex = extract_features(&f, &params);
    spin.finish_and_clear();
    let prims: Vec<sfcnet::extract::Primitive> = ex.primitives.iter().map(|p| p.primitive.clone()).collect();
    let world_prims: Vec<sfcnet::extract::Primitive> = prims.iter().map(|p| p.translated(cloud.origin())).collect();
    let assignment = &ex.assignment;
    let items: Vec<serde_json::Value> = ex
        .primitives
        .iter()
        .map(|e| {
            // Primitives are found in the cloud's local frame; the file speaks the input's coordinates.
            let origin = cloud.origin();
            let moved = sfcnet::extract::Extracted { primitive: e.primitive.translated(origin), ..e.clone() };
            let mut v = serde_json::to_value(&moved).unwrap_or_default();
            if let Some(s) = resample {
                v["samples"] = serde_json::json!(moved.primitive.sample(s));
            }
            v
        })
        .collect();
    let doc = serde_json::json!({
        "format": "sfcnet-primitives",
        "version": 1,
        "units": "input",
        "inlier_threshold": ex.threshold,
        "gap": ex.gap,
        "primitives": items,
        "assignment": assignment,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
    std::fs::write(&a.output, text).map_err(|e| format!("{}: {e}", a.output.display()))?;
    if let Some(obj) = &a.obj {
        std::fs::write(obj, to_obj(&world_prims)).map_err(|e| format!("{}: {e}", obj.display()))?;
    }
    if let (Some(path), Some(s)) = (&a.resampled, resample) {
        let mut out: Vec<[f32; 3]> =
            (0..cloud.len()).filter(|&i| assignment[i].is_none()).map(|i| cloud.positions()[i]).collect();
        for p in &prims {
            out.extend(p.sample(s).into_iter().map(|q| q.map(|c| c as f32)));
        }
        let mut c = PointCloud::try_new(out).map_err(|e| e.to_string())?;
        c.set_frame_of(&cloud);
        write_cloud(path, &c, None, WriteOptions::default()).map_err(|e| e.to_string())?;
    }
    if !quiet {
        let lines = prims.iter().filter(|p| matches!(p, sfcnet::extract::Primitive::Segment { .. })).count();
        println!(
            "{}: {} sharp points, {lines} segments, {} circles/arcs, written to {}",
            a.input.display(),
            f.detection.sharp.iter().filter(|&&s| s).count(),
            prims.len() - lines,
            a.output.display()
        );
    }
    Ok(())
}
