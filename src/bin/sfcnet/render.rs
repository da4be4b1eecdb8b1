//! `sfcnet render`: a PNG picture of a cloud, its sharp points and (optionally) primitives.

use std::path::PathBuf;

use clap::Args;
use sfcnet::io::read_cloud;
use sfcnet::render::{View, render, write_png};

#[derive(Args)]
pub struct RenderArgs {
    /// A cloud (detection runs first) or a PLY from `sfcnet detect` / `sfcnet data label`.
    input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    /// View: iso, top, front or side.
    #[arg(long, default_value = "iso")]
    view: String,
    /// Also draw the primitives that `sfcnet extract` finds (blue).
    #[arg(long)]
    primitives: bool,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1024)]
    width: usize,
    /// Image height in pixels.
    #[arg(long, default_value_t = 768)]
    height: usize,
    #[command(flatten)]
    detection: crate::DetectionArgs,
}

pub fn run(a: RenderArgs, quiet: bool) -> Result<(), String> {
    let view =
        View::from_name(&a.view).ok_or_else(|| format!("unknown view `{}` (known: iso, top, front, side)", a.view))?;
    if a.width == 0 || a.height == 0 || a.width > 16384 || a.height > 16384 {
        return Err("width and height must be between 1 and 16384".into());
    }
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let f = a.detection.features(&cloud)?;
    let prims = if a.primitives {
        sfcnet::extract::primitives_of_sharp(&f.consolidated, &f.detection.sharp, &f.normalization)
    } else {
        Vec::new()
    };
    let img =
        render(&f.consolidated, &f.detection.sharp, &prims, view, a.width, a.height).map_err(|e| e.to_string())?;
    write_png(&a.output, &img, a.width, a.height).map_err(|e| e.to_string())?;
    if !quiet {
        println!("{}: {} points drawn to {}", a.input.display(), cloud.len(), a.output.display());
    }
    Ok(())
}
