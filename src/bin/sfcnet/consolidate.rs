//! `sfcnet consolidate`: a reconstruction-ready cloud (and a MeshLab script to mesh it).

use std::path::PathBuf;

use clap::Args;

use crate::declared;
use sfcnet::handoff::{PoissonParams, SharpPoints, handoff_cloud, screened_poisson_mlx};
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};

#[derive(Args)]
pub struct ConsolidateArgs {
    /// Input cloud; one that carries `sharp` and `dx dy dz` (from `sfcnet detect` or
    /// `sfcnet data label`) is used as it is, otherwise detection runs first.
    input: PathBuf,
    /// Output cloud with oriented normals and a `sharp` flag (.ply recommended).
    #[arg(short, long)]
    output: PathBuf,
    // Help, defaults and ranges from the registry (`consolidate`, `estimate_normals`).
    #[arg(long, help = declared::help("consolidate", "points"), default_value = declared::default("consolidate", "points"),
          value_parser = declared::parser::<usize>("consolidate", "points"))]
    points: usize,
    #[arg(long, help = declared::help("consolidate", "join"))]
    join: bool,
    #[arg(long, help = declared::help("estimate_normals", "k"), default_value = declared::default("estimate_normals", "k"),
          value_parser = declared::parser::<usize>("estimate_normals", "k"))]
    normal_k: usize,
    /// Also write a MeshLab script that runs Screened Poisson reconstruction on OUTPUT.
    #[arg(long)]
    mlx: Option<PathBuf>,
    #[arg(long, help = declared::help("reconstruction_handoff", "depth"),
          default_value = declared::default("reconstruction_handoff", "depth"),
          value_parser = declared::parser::<u32>("reconstruction_handoff", "depth"))]
    depth: u32,
    #[command(flatten)]
    detection: crate::DetectionArgs,
    /// Seed of the subsampling.
    #[arg(long, default_value_t = sfcnet::handoff::DEFAULT_SEED)]
    seed: u64,
}

pub fn run(a: ConsolidateArgs, quiet: bool) -> Result<(), String> {
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let f = a.detection.features(&cloud)?;
    let mode = if a.join { SharpPoints::Join } else { SharpPoints::Replace };
    let out = handoff_cloud(&cloud, &f, mode, (a.points > 0).then_some(a.points), a.normal_k, a.seed)
        .map_err(|e| format!("{}: {e}", a.input.display()))?;
    write_cloud(&a.output, &out, None, WriteOptions::default()).map_err(|e| e.to_string())?;
    if let Some(mlx) = &a.mlx {
        let p = PoissonParams { depth: a.depth, ..Default::default() };
        std::fs::write(mlx, screened_poisson_mlx(&p)).map_err(|e| format!("{}: {e}", mlx.display()))?;
    }
    if !quiet {
        println!("{}: {} points with oriented normals written to {}", a.input.display(), out.len(), a.output.display());
    }
    Ok(())
}
