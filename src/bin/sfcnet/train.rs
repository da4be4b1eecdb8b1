//! `sfcnet train`: trains a learned model with the point-to-feature oracle (see
//! `sfcnet::detect::learned::train`), with a progress bar, a CSV log, a PNG plot and checkpoints.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use sfcnet::detect::learned::train::{TrainConfig, TrainRun, train};
use sfcnet::detect::learned::{Backbone, ModelConfig, device};

#[derive(Clone, Copy, ValueEnum)]
pub enum BackboneArg {
    /// Factorised EdgeConv layers on the subsample's kNN graph (the default model).
    Dgcnn,
    /// A PointNet over each subsample point's local patch.
    Pcpnet,
}

#[derive(Args)]
pub struct TrainArgs {
    /// Training models (ABC format: NAME.obj + NAME_features.yml).
    #[arg(long)]
    data: PathBuf,
    /// Validation models, scored after every epoch (the best epoch is kept).
    #[arg(long)]
    val: PathBuf,
    /// Backbone.
    #[arg(long, value_enum, default_value = "dgcnn")]
    backbone: BackboneArg,
    /// Output model file; OUT.ckpt/, OUT.csv and OUT.png are written next to it.
    #[arg(long, short)]
    out: PathBuf,
    /// Continue from OUT.ckpt/ (its configuration wins over the options given now).
    #[arg(long)]
    resume: bool,
    /// Epochs.
    #[arg(long, default_value_t = sfcnet::detect::learned::train::DEFAULT_EPOCHS)]
    epochs: usize,
    /// Epochs of the classification-heavy first phase.
    #[arg(long, default_value_t = sfcnet::detect::learned::loss::DEFAULT_PHASE1_EPOCHS)]
    phase1_epochs: usize,
    /// Peak learning rate (Adam; warm-up then cosine decay).
    #[arg(long, default_value_t = 2e-3)]
    lr: f64,
    /// Seed of everything random.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use only the first N training models.
    #[arg(long)]
    max_models: Option<usize>,
    /// Validation models used per epoch.
    #[arg(long, default_value_t = 40)]
    val_models: usize,
    /// Largest per-cloud noise half-width (drawn uniformly from [--noise-min, this]).
    #[arg(long, default_value_t = 0.02)]
    noise_max: f32,
    /// Smallest per-cloud noise half-width.
    #[arg(long, default_value_t = 0.0)]
    noise_min: f32,
    /// Noise half-width of the validation clouds.
    #[arg(long, default_value_t = sfcnet::groundtruth::oracle::DEFAULT_NOISE)]
    val_noise: f32,
    /// Share of the training clouds taken by the virtual scanner instead of area-uniform
    /// sampling (0 to 1; see `sfcnet::groundtruth::scan`).
    #[arg(long, default_value_t = 0.0)]
    scan_share: f32,
    /// Label threshold of the oracle (normalised units).
    #[arg(long, default_value_t = sfcnet::groundtruth::oracle::DEFAULT_DMAX)]
    dmax: f32,
    /// Ablation: label every model once instead of fresh noise and labels every epoch.
    #[arg(long)]
    no_oracle: bool,
    /// Ablation: do not train the displacement head.
    #[arg(long)]
    no_displacement: bool,
    /// The displacement loss covers points within this many d_max of a curve (1: the paper's
    /// mask, the oracle-sharp points).
    #[arg(long, default_value_t = 1.0)]
    disp_band: f32,
    /// Rotate PCPNet patches into their principal frame.
    #[arg(long)]
    pca_align: bool,
    /// Fine-tune: start from this model's weights and architecture (same backbone) instead of a
    /// fresh network; pair it with a lower --lr and --phase1-epochs 0.
    #[arg(long)]
    init: Option<PathBuf>,
    /// Stop cleanly (after a checkpoint) once this many steps are done; --resume continues.
    #[arg(long)]
    max_steps: Option<usize>,
    /// Tensor backend (flex; ndarray when built with --features ndarray).
    #[arg(long, default_value = "flex")]
    backend: String,
    /// Points sampled per training cloud, drawn uniformly between MIN and MAX (default 10000
    /// 20000); denser clouds teach the network the fully occupied subsample of dense scans.
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"])]
    points: Option<Vec<usize>>,
    /// Train each step on a randomly shifted voxel grid (the grids `--passes` uses at inference)
    /// instead of the fixed one.
    #[arg(long)]
    grid_jitter: bool,
    /// Focal loss: scale each point's BCE by (1 − p_t)^γ, moving the weight to the hard points
    /// (0: plain BCE, the default)
    #[arg(long, default_value_t = 0.0)]
    focal_gamma: f64,
    /// Train each step as the two-pass call infers: the crop also goes through the network as
    /// the second test-time pass sees it, and the loss is on the mean of both views (2; about
    /// twice the cost of a step), or on one view (1, the default).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    views: u8,
    /// Architecture: the first layer also sees local shape features (normal outer product,
    /// surface variation, planarity at two neighbourhood scales); DGCNN only, where it is the
    /// default (`--shape-features false` trains without them)
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    shape_features: Option<bool>,
    /// Architecture: planes each subsample point proposes to the query layer, whose distances
    /// to the answered point enter its edge function (0: none, the default); see
    /// docs/learned-design.md
    #[arg(long)]
    query_planes: Option<usize>,
    /// Architecture: side of the canonical-density voxel (normalised units; default 0.03).
    #[arg(long)]
    voxel: Option<f32>,
    /// Architecture: neighbours of the EdgeConv graph (default 16).
    #[arg(long)]
    k: Option<usize>,
    /// Architecture: subsample points each original point is answered from (default 8).
    #[arg(long)]
    k_query: Option<usize>,
    /// Architecture: neighbours of the DGCNN context max (default 32).
    #[arg(long)]
    k_ctx: Option<usize>,
    /// Architecture: channels per EdgeConv layer / PointNet layer (default 128 for DGCNN, 64
    /// for PCPNet).
    #[arg(long)]
    channels: Option<usize>,
    /// Architecture: channels of the query layer, the heads' input (default 128).
    #[arg(long)]
    query_width: Option<usize>,
}

pub fn run(a: TrainArgs, quiet: bool) -> Result<(), String> {
    let backbone = match a.backbone {
        BackboneArg::Dgcnn => Backbone::Dgcnn,
        BackboneArg::Pcpnet => Backbone::PcpNet,
    };
    let mut model = ModelConfig::new(backbone);
    model.pca_align = a.pca_align;
    // Architecture options override the backbone's defaults, or the --init model's own
    // neighbourhoods (its layer shapes always win).
    if let Some(p) = &a.init {
        let cpu = device("flex").map_err(|e| e.to_string())?;
        let (_, meta) = sfcnet::detect::learned::file::load(p, &cpu).map_err(|e| format!("--init: {e}"))?;
        model = meta.config;
    }
    model.voxel = a.voxel.unwrap_or(model.voxel);
    model.k = a.k.unwrap_or(model.k);
    model.k_query = a.k_query.unwrap_or(model.k_query);
    model.k_ctx = a.k_ctx.unwrap_or(model.k_ctx);
    model.widths.channels = a.channels.unwrap_or(model.widths.channels);
    model.widths.query = a.query_width.unwrap_or(model.widths.query);
    if let Some(f) = a.shape_features {
        // A trained first layer's shape-feature weights cannot be dropped.
        if !f && a.init.is_some() && model.widths.shape_features {
            return Err("--shape-features false: the --init model has shape features, which cannot be removed".into());
        }
        model.widths.shape_features = f;
    }
    model.widths.query_planes = a.query_planes.unwrap_or(model.widths.query_planes);
    model.validate().map_err(|e| e.to_string())?;
    let mut cfg = TrainConfig::new(model);
    cfg.epochs = a.epochs;
    cfg.schedule.phase1_epochs = a.phase1_epochs;
    cfg.lr = a.lr;
    cfg.lr_min = a.lr / 100.0;
    cfg.seed = a.seed;
    cfg.max_models = a.max_models;
    cfg.val_models = a.val_models;
    if !(a.noise_max.is_finite() && a.noise_max >= 0.0) {
        return Err(format!("--noise-max {}: need a finite half-width of 0 or more", a.noise_max));
    }
    if !(a.noise_min.is_finite() && 0.0 <= a.noise_min && a.noise_min <= a.noise_max) {
        return Err(format!("--noise-min {} --noise-max {}: need 0 <= min <= max", a.noise_min, a.noise_max));
    }
    if !a.val_noise.is_finite() || a.val_noise < 0.0 {
        return Err(format!("--val-noise {}: need a half-width of 0 or more", a.val_noise));
    }
    cfg.noise_max = a.noise_max;
    cfg.noise_min = a.noise_min;
    cfg.val_noise = a.val_noise;
    if !(0.0..=1.0).contains(&a.scan_share) {
        return Err(format!("--scan-share {}: need a share between 0 and 1", a.scan_share));
    }
    cfg.scan_share = a.scan_share;
    cfg.d_max = a.dmax;
    cfg.oracle = !a.no_oracle;
    cfg.displacement = !a.no_displacement;
    cfg.init = a.init.clone();
    cfg.disp_band = a.disp_band;
    cfg.grid_jitter = a.grid_jitter;
    cfg.focal_gamma = a.focal_gamma;
    cfg.views = a.views as usize;
    if let Some(p) = &a.points {
        if p[0] == 0 || p[0] > p[1] {
            return Err(format!("--points {} {}: need 0 < MIN <= MAX", p[0], p[1]));
        }
        cfg.points = (p[0], p[1]);
    }
    let dev = device(&a.backend).map_err(|e| e.to_string())?;
    let pb = sfcnet::progress::bar(0, "training", quiet);
    let started = std::time::Instant::now();
    let run = TrainRun {
        data: a.data.clone(),
        val: a.val.clone(),
        out: a.out.clone(),
        resume: a.resume,
        stop_after: a.max_steps,
    };
    let log = train(
        &run,
        &cfg,
        &dev,
        |s, total, loss| {
            pb.set_length(total as u64);
            pb.set_position(s as u64);
            pb.set_message(format!("loss {loss:.4}"));
        },
        |r| {
            if !quiet {
                pb.suspend(|| {
                    eprintln!(
                        "epoch {:>3}  loss {:.4} (bce {:.4}, mse {:.4})  val F1 {:.4} (best {:.4} at {:.1})  PtF {:.4}  Chamfer {:.4}  {:.0} s  [{:.0} s total]",
                        r.epoch,
                        r.loss,
                        r.bce,
                        r.mse,
                        r.val_f1,
                        r.val_f1_best,
                        r.threshold,
                        r.val_ptf,
                        r.val_chamfer,
                        r.seconds,
                        started.elapsed().as_secs_f64()
                    )
                })
            }
        },
    )
    .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    if !quiet {
        let best = log.iter().max_by(|a, b| a.val_f1_best.total_cmp(&b.val_f1_best));
        if let Some(b) = best {
            println!(
                "best epoch {}: validation F1 {:.4} at threshold {:.1}; model written to {}",
                b.epoch,
                b.val_f1_best,
                b.threshold,
                a.out.display()
            );
        }
    }
    Ok(())
}
