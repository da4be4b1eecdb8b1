//! `sfcnet render`: a PNG picture of a cloud, its sharp points and (optionally) primitives or
//! the crease graph.

use std::path::PathBuf;

use clap::Args;

use crate::declared;
use sfcnet::io::read_cloud;
use sfcnet::output::render::{View, render, render_overlay, write_png};

#[derive(Args)]
pub struct RenderArgs {
    /// A cloud (detection runs first) or a PLY from `sfcnet detect` / `sfcnet data label`.
    input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    // Help, defaults and ranges from the registry's `render`.
    #[arg(long, help = declared::help("render", "view"), default_value = declared::default("render", "view"),
          value_parser = declared::parser::<String>("render", "view"))]
    view: String,
    #[arg(long, help = declared::help("render", "primitives"))]
    primitives: bool,
    #[arg(long, help = declared::help("render", "graph"), conflicts_with = "primitives")]
    graph: bool,
    #[arg(long, help = declared::help("render", "width"), default_value = declared::default("render", "width"),
          value_parser = declared::parser::<usize>("render", "width"))]
    width: usize,
    #[arg(long, help = declared::help("render", "height"), default_value = declared::default("render", "height"),
          value_parser = declared::parser::<usize>("render", "height"))]
    height: usize,
    #[command(flatten)]
    detection: crate::DetectionArgs,
}

pub fn run(a: RenderArgs, quiet: bool) -> Result<(), String> {
    let view =
        View::from_name(&a.view).ok_or_else(|| format!("unknown view `{}` (known: iso, top, front, side)", a.view))?;
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let f = a.detection.features(&cloud)?;
    let img = if a.graph {
        let g = sfcnet::extract::graph::graph_features(&f, &sfcnet::extract::graph::GraphParams::default());
        let step =
            sfcnet::geometry::normalize::bbox_diagonal(&f.consolidated) / a.width.max(a.height).max(1) as f64 * 0.5;
        let overlay = sfcnet::output::render::graph_overlay(&g, step);
        render_overlay(&f.consolidated, &f.detection.sharp, &overlay, view, a.width, a.height)
    } else {
        let prims = if a.primitives {
            sfcnet::extract::primitives_of_sharp(&f.consolidated, &f.detection.sharp, &f.normalization)
        } else {
            Vec::new()
        };
        render(&f.consolidated, &f.detection.sharp, &prims, view, a.width, a.height)
    }
    .map_err(|e| e.to_string())?;
    write_png(&a.output, &img, a.width, a.height).map_err(|e| e.to_string())?;
    if !quiet {
        println!("{}: {} points drawn to {}", a.input.display(), cloud.len(), a.output.display());
    }
    Ok(())
}
