//! `sfcnet graph`: the crease graph (curves, corners, adjacency) of a cloud's sharp points.

use std::path::PathBuf;

use clap::Args;

use sfcnet::extract::graph::{GraphParams, graph_features};
use sfcnet::geometry::cloud::Attribute;
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};

#[derive(Args)]
pub struct GraphArgs {
    /// A cloud (detection runs first) or a cloud written by `sfcnet detect` (its `sharp` and
    /// `dx dy dz` are used).
    input: PathBuf,
    /// Output JSON with the corners and curves (schema in docs/crease-graph.md).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the graph as OBJ polylines that share their corner vertices.
    #[arg(long)]
    obj: Option<PathBuf>,
    /// Also write the cloud (consolidated positions) with a per-point `crease` index (−1: none).
    #[arg(long)]
    ply: Option<PathBuf>,
    #[command(flatten)]
    detection: crate::DetectionArgs,
    /// Neighbourhood and link radius (input units; default 2.5 × the cloud's point spacing).
    #[arg(long)]
    link_radius: Option<f32>,
    /// Reach within which crease ends meet at one corner (input units; default 2 × the link
    /// radius).
    #[arg(long)]
    corner_radius: Option<f32>,
    /// Fewest points of a crease.
    #[arg(long, default_value_t = GraphParams::default().min_points)]
    min_points: usize,
}

pub fn run(a: GraphArgs, quiet: bool) -> Result<(), String> {
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let f = a.detection.features(&cloud)?;
    let params = GraphParams { link_radius: a.link_radius, corner_radius: a.corner_radius, min_points: a.min_points };
    for (name, v) in [("--link-radius", a.link_radius), ("--corner-radius", a.corner_radius)] {
        if v.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
            return Err(format!("{name}: must be a positive length"));
        }
    }
    let spin = sfcnet::progress::spinner("building the crease graph", quiet);
    let local = graph_features(&f, &params);
    spin.finish_and_clear();
    // Found in the cloud's local frame; the files speak the input's coordinates.
    let g = local.translated(cloud.origin());
    let text = serde_json::to_string_pretty(&g.to_json()).map_err(|e| e.to_string())?;
    std::fs::write(&a.output, text).map_err(|e| format!("{}: {e}", a.output.display()))?;
    if let Some(obj) = &a.obj {
        std::fs::write(obj, g.to_obj(g.link_radius / 2.0)).map_err(|e| format!("{}: {e}", obj.display()))?;
    }
    if let Some(path) = &a.ply {
        let mut out = sfcnet::output::annotate_consolidated(&cloud, &f).map_err(|e| e.to_string())?;
        out.remove_attribute("crease");
        out.add_attribute(Attribute::from_i32("crease", &g.crease_index())).map_err(|e| e.to_string())?;
        write_cloud(path, &out, None, WriteOptions::default()).map_err(|e| e.to_string())?;
    }
    if !quiet {
        let n = g.counts();
        println!(
            "{}: {} sharp points, {} curves ({} segments, {} arcs, {} circles, {} ellipses, {} B-splines), {} corners, written to {}",
            a.input.display(),
            f.detection.sharp_count(),
            g.curves.len(),
            n[0],
            n[1],
            n[2],
            n[3],
            n[4],
            g.corners.len(),
            a.output.display()
        );
    }
    Ok(())
}
