//! `sfcnet eval`: the paper's Table-2 evaluation on an ABC-format folder.

use std::path::PathBuf;

use clap::Args;
use sfcnet::detect::Detector;
use sfcnet::eval::{EvalParams, Sampling, evaluate};
use sfcnet::groundtruth::abc::SharpFlags;
use sfcnet::groundtruth::abc::audit::AuditConfig;

/// `--sampling`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SamplingArg {
    /// Area-uniform points, uniform noise per coordinate.
    Uniform,
    /// The virtual scanner.
    Scan,
}

/// `--sharp-flags`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SharpFlagsArg {
    /// The features files' `sharp` flags, as they are.
    File,
    /// Re-derived from each mesh: sharp when the dihedral angle measured along the curve
    /// exceeds 30° (`sfcnet data check`'s measurement).
    Mesh,
}

use crate::{Method, ModelArgs};

#[derive(Args)]
pub struct EvalArgs {
    /// Folder of models (NAME.obj + NAME_features.yml, or ABC's own names).
    #[arg(long)]
    data: PathBuf,
    /// Detection methods, comma-separated (one table row each; extraction uses the first).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "learned")]
    method: Vec<Method>,
    #[command(flatten)]
    model: ModelArgs,
    /// How clouds are taken: area-uniform points with uniform noise, or the virtual scanner
    /// (1-4 views, occlusion, noise along the ray, grazing dropout, 0.5 % outliers).
    #[arg(long, value_enum, default_value = "uniform")]
    sampling: SamplingArg,
    /// Noise: the uniform half-width, or the scanner's deviation along the ray (normalised
    /// units).
    #[arg(long, default_value_t = sfcnet::groundtruth::oracle::DEFAULT_NOISE)]
    noise: f32,
    /// Label threshold d_max (normalised units).
    #[arg(long, default_value_t = sfcnet::groundtruth::oracle::DEFAULT_DMAX)]
    dmax: f32,
    /// Points sampled per model.
    #[arg(long, default_value_t = 10_000)]
    points: usize,
    /// Base seed of sampling and noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Neighbours per point for the classic detector.
    #[arg(long, default_value_t = sfcnet::detect::classic::DEFAULT_K)]
    k: usize,
    /// Fixed threshold of every method listed: the classic detector's on the sharpness score
    /// (adaptive when absent), the learned method's on the probability (the model's own when
    /// absent), so a sweep at the default call needs no other tool.
    #[arg(long)]
    threshold: Option<f32>,
    /// Also extract primitives (RANSAC) and match them to the true curves (paper's Figure 8).
    #[arg(long)]
    extract: bool,
    /// Hausdorff tolerance for matching primitives to curves (normalised units).
    #[arg(long, default_value_t = sfcnet::eval::MATCH_TOLERANCE)]
    match_tol: f64,
    /// Also build the crease graph (`sfcnet graph`) and score it beside `extract` on the same
    /// points: curve instances (Hausdorff ≤ 0.02), corners (≤ 0.03) and adjacencies.
    #[arg(long)]
    graph: bool,
    /// Evaluate only the first N models.
    #[arg(long)]
    max_models: Option<usize>,
    /// Where the curves' sharp labels come from: the features files' flags, or the dihedral
    /// angle each mesh measures along the curve (sharp above 30°; a curve the mesh cannot
    /// measure keeps its flag).
    #[arg(long, value_enum, default_value = "file")]
    sharp_flags: SharpFlagsArg,
    /// Also print the share of points predicted sharp by true distance to the curves (recall
    /// inside the band, false-positive rate outside), in units of d_max, and PtF split into
    /// true positives (raw and consolidated) and predictions without far false positives.
    #[arg(long)]
    by_distance: bool,
    /// Also write every number, per shape, as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(a: EvalArgs, quiet: bool) -> Result<(), String> {
    let dets: Vec<Box<dyn Detector>> =
        a.method.iter().map(|m| m.detector(a.k, a.threshold, &a.model)).collect::<Result<_, _>>()?;
    let params = EvalParams {
        points: a.points,
        noise: a.noise,
        d_max: a.dmax,
        seed: a.seed,
        extract_tolerance: a.extract.then_some(a.match_tol),
        graph: a.graph,
        max_models: a.max_models,
        sampling: match a.sampling {
            SamplingArg::Uniform => Sampling::Uniform,
            SamplingArg::Scan => Sampling::Scan(sfcnet::groundtruth::scan::ScanParams::default()),
        },
        sharp_flags: match a.sharp_flags {
            SharpFlagsArg::File => SharpFlags::File,
            SharpFlagsArg::Mesh => SharpFlags::MeshAngle(AuditConfig::default().sharp_deg),
        },
    };
    let n = sfcnet::groundtruth::abc::find_models(&a.data)
        .map(|m| m.len().min(a.max_models.unwrap_or(usize::MAX)))
        .unwrap_or(0);
    let pb = sfcnet::progress::bar(n as u64, "evaluating", quiet);
    let detectors: Vec<&dyn Detector> = dets.iter().map(|d| d.as_ref()).collect();
    let report = evaluate(&a.data, &detectors, &params, |i, _| pb.set_position(i as u64)).map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    println!(
        "{} models, {} {} points each, noise {}, d_max {}, seed {}{}{}",
        report.models,
        a.points,
        match a.sampling {
            SamplingArg::Uniform => "area-uniform",
            SamplingArg::Scan => "scanned",
        },
        a.noise,
        a.dmax,
        a.seed,
        match a.sharp_flags {
            SharpFlagsArg::File => "",
            SharpFlagsArg::Mesh => ", sharp labels from the meshes' dihedral angles",
        },
        if report.unsupported_curves > 0 {
            format!(", {} unsupported curves skipped", report.unsupported_curves)
        } else {
            String::new()
        }
    );
    print!("{}", report.table());
    if a.by_distance {
        println!("\npoints predicted sharp (%) by true distance / d_max:");
        print!("{}", report.distance_table());
        println!("\nwhere PtF comes from (×1e-2):");
        print!("{}", report.ptf_parts_table());
        let smooth = report.smooth_table();
        if !smooth.is_empty() {
            println!(
                "\nfalse positives on curves marked not sharp (fillet boundaries, bends under the sharpness angle):"
            );
            print!("{smooth}");
        }
    }
    if !report.extraction.is_empty() {
        println!("\nprimitives (RANSAC lines and circles) matched to the true curves, Hausdorff ≤ {}:", a.match_tol);
        print!("{}", sfcnet::eval::extraction_table(&report.extraction));
    }
    if !report.graph.is_empty() {
        println!(
            "\ncrease graph against the true curves (curves: Hausdorff ≤ {}, corners: ≤ {}; counts summed over models):",
            sfcnet::extract::graph::score::CURVE_TOLERANCE,
            sfcnet::extract::graph::score::CORNER_TOLERANCE
        );
        print!("{}", sfcnet::eval::graph_table(&report.graph));
    }
    if let Some(path) = a.json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
