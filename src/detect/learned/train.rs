//! Training with the point-to-feature oracle: every epoch each training model is sampled
//! afresh, noised afresh and labelled afresh from its parametric curves; one cloud per Adam
//! step; validation on a held-out split after every epoch; the best model kept; a checkpoint
//! (network, optimiser, progress) every few hundred steps so that `--resume` continues a run
//! that was stopped (killed, or ended by `--max-steps`), with the same result as an
//! uninterrupted run.
//!
//! Every random draw is derived from `(seed, epoch, step)`, so a run is deterministic for a seed
//! (for a fixed thread count: parallel reductions may round differently otherwise).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::file::{self, ModelMeta};
use super::graph::SubsampleIndex;
use super::input::{pass_rotation, positions_tensor, rotate, subsample_input_pass};
use super::loss::{Schedule, focal_bce_with_logits, masked_mse};
use super::network::SfcNet;
use super::{LearnedDetector, LearnedError, ModelConfig, detection_of};
use crate::eval::{EvalParams, prepare, score};
use crate::geometry::neighbors::NeighborIndex;
use crate::groundtruth::abc::{find_models, load};
use crate::groundtruth::oracle::{CurveIndex, INDEX_SPACING, Labels, add_noise, label};
use crate::groundtruth::sampling::sample_mesh;

/// Epochs by default: the shipped model's recipe, about 85 minutes over the 2000 training
/// models on 2 cores (a good model should take no more than about two hours).
pub const DEFAULT_EPOCHS: usize = 5;

/// Everything a training run depends on (stored in the checkpoint and the model file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The network.
    pub model: ModelConfig,
    /// Epochs (passes over the training models).
    pub epochs: usize,
    /// Peak learning rate (Adam), reached after `warmup` steps, then cosine decay to `lr_min`.
    pub lr: f64,
    /// Final learning rate.
    pub lr_min: f64,
    /// Linear warm-up steps.
    pub warmup: usize,
    /// Loss weights per phase.
    pub schedule: Schedule,
    /// Points sampled per training cloud, drawn uniformly in this range (varied so that the
    /// query layer sees several densities over one subsample).
    pub points: (usize, usize),
    /// Noise half-width, drawn per cloud uniformly in `[noise_min, noise_max]` (normalised
    /// frame).
    pub noise_max: f32,
    /// Smallest noise half-width drawn (0 by default; a model for heavy noise starts higher).
    /// Files written before the field existed have 0.
    #[serde(default)]
    pub noise_min: f32,
    /// Noise half-width of the validation clouds (the evaluation's default, 0.01, unless the
    /// run targets another level). Files written before the field existed have 0.01.
    #[serde(default = "default_val_noise")]
    pub val_noise: f32,
    /// Label threshold of the oracle.
    pub d_max: f32,
    /// At most this many subsample points per step; larger clouds are cropped to a ball.
    pub crop: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Use at most this many training models (all when `None`).
    pub max_models: Option<usize>,
    /// Validation models (the first ones of the validation folder).
    pub val_models: usize,
    /// Fresh noise and labels every epoch (the oracle); `false` labels every model once.
    pub oracle: bool,
    /// Train the displacement head (`false`: w_d = 0, the no-displacement ablation).
    pub displacement: bool,
    /// The masked MSE covers points within `disp_band · d_max` of a curve. 1 is the paper's
    /// mask (oracle-sharp points only); a wider band also teaches the displacement of points
    /// just outside the band, where the classifier's border errors lie, so that those false
    /// positives are moved onto the crease as well. Files written before the field existed
    /// have 1.
    #[serde(default = "paper_disp_band")]
    pub disp_band: f32,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Start from this model's weights (fine-tuning) instead of a fresh initialisation; the
    /// layer shapes (widths, PCA alignment) are the model's, and its backbone must be this
    /// run's; the voxel and the neighbour counts are `model`'s (`sfcnet train` fills them from
    /// the file unless given). Shape features and query planes that `model` has and the file
    /// lacks are added at zero weight (the default `model` has shape features).
    #[serde(default)]
    pub init: Option<PathBuf>,
    /// Each step runs on the subsample of a random test-time pass (shifted voxel grid, salted
    /// representatives; see [`super::graph::voxel_subsample_pass`]) instead of the fixed grid, so
    /// the network does not learn one grid's alignment. Files written before the field existed
    /// have `false`.
    #[serde(default)]
    pub grid_jitter: bool,
    /// Focusing parameter γ of the classification loss ([`super::loss::focal_bce_with_logits`]);
    /// 0, the default and the paper's, is plain BCE. Files written before the field existed
    /// have 0.
    #[serde(default)]
    pub focal_gamma: f64,
    /// Test-time views each step is trained as (1 or 2): with 2, the crop also goes through
    /// the network as inference's second pass sees it (turned by
    /// [`super::input::pass_rotation`], on the next pass's voxel grid), and the loss is taken on
    /// the mean of the two views' logits and displacements, the quantity the default two-pass
    /// call labels with. A step costs about twice as much. Files written before the field
    /// existed have 1.
    #[serde(default = "one_view")]
    pub views: usize,
    /// Share of the training clouds taken by the virtual scanner ([`crate::groundtruth::scan`]: 1–4 views,
    /// occlusion, noise along the ray with the cloud's drawn noise as its deviation, grazing
    /// dropout, outliers) instead of area-uniform sampling. Files written before the field
    /// existed have 0.
    #[serde(default)]
    pub scan_share: f32,
}

fn one_view() -> usize {
    1
}

fn default_val_noise() -> f32 {
    crate::groundtruth::oracle::DEFAULT_NOISE
}

impl TrainConfig {
    /// Documented defaults for a model.
    pub fn new(model: ModelConfig) -> TrainConfig {
        TrainConfig {
            model,
            epochs: DEFAULT_EPOCHS,
            lr: 2e-3,
            lr_min: 2e-5,
            warmup: 200,
            schedule: Schedule::default(),
            points: (10_000, 20_000),
            noise_max: 0.02,
            noise_min: 0.0,
            val_noise: default_val_noise(),
            d_max: crate::groundtruth::oracle::DEFAULT_DMAX,
            crop: 6_000,
            seed: 1,
            max_models: None,
            val_models: 40,
            oracle: true,
            displacement: true,
            disp_band: 1.0,
            checkpoint_every: 200,
            init: None,
            grid_jitter: false,
            focal_gamma: 0.0,
            views: 1,
            scan_share: 0.0,
        }
    }

    /// The model configuration written into model files: the network's, with `displacement`
    /// telling inference whether the displacement head was trained.
    pub fn stored_model(&self) -> ModelConfig {
        ModelConfig { displacement: self.displacement, ..self.model }
    }

    /// Learning rate at global step `s` of `total`.
    pub fn lr_at(&self, s: usize, total: usize) -> f64 {
        if s < self.warmup {
            return self.lr * (s + 1) as f64 / self.warmup as f64;
        }
        let t = (s - self.warmup) as f64 / (total.saturating_sub(self.warmup).max(1)) as f64;
        self.lr_min + 0.5 * (self.lr - self.lr_min) * (1.0 + (std::f64::consts::PI * t.min(1.0)).cos())
    }
}

fn paper_disp_band() -> f32 {
    1.0
}

/// One row of the training log (one per epoch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRow {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Mean total loss over the epoch.
    #[serde(deserialize_with = "nan_or_f64")]
    pub loss: f64,
    /// Mean BCE.
    #[serde(deserialize_with = "nan_or_f64")]
    pub bce: f64,
    /// Mean masked MSE (voxel units²).
    #[serde(deserialize_with = "nan_or_f64")]
    pub mse: f64,
    /// Learning rate at the end of the epoch.
    #[serde(deserialize_with = "nan_or_f64")]
    pub lr: f64,
    /// Validation F1 at probability 0.5.
    #[serde(deserialize_with = "nan_or_f64")]
    pub val_f1: f64,
    /// Best validation F1 over thresholds.
    #[serde(deserialize_with = "nan_or_f64")]
    pub val_f1_best: f64,
    /// The threshold giving it.
    pub threshold: f32,
    /// Validation PtF at that threshold.
    #[serde(deserialize_with = "nan_or_f64")]
    pub val_ptf: f64,
    /// Validation Chamfer at that threshold.
    #[serde(deserialize_with = "nan_or_f64")]
    pub val_chamfer: f64,
    /// Wall-clock seconds of the epoch (training and validation).
    #[serde(deserialize_with = "nan_or_f64")]
    pub seconds: f64,
}

/// JSON has no NaN (serde_json writes `null`): read `null` back as NaN.
fn nan_or_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Progress saved in a checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct State {
    config: TrainConfig,
    epoch: usize,
    step: usize,
    global_step: usize,
    sums: [f64; 4],
    best_f1: f64,
    log: Vec<EpochRow>,
    epoch_started: f64,
}

/// A training model, loaded once.
struct Item {
    mesh: crate::geometry::mesh::TriMesh,
    index: CurveIndex,
    fixed: Option<(Vec<[f32; 3]>, Labels)>,
}

/// Paths of a run's outputs next to the model file `out`.
pub struct RunFiles {
    /// The best model.
    pub model: PathBuf,
    /// Checkpoint folder.
    pub checkpoint: PathBuf,
    /// CSV log.
    pub csv: PathBuf,
    /// PNG plot.
    pub png: PathBuf,
}

impl RunFiles {
    /// `OUT`, `OUT.ckpt/`, `OUT.csv`, `OUT.png`.
    pub fn new(out: &Path) -> RunFiles {
        let s = out.display().to_string();
        RunFiles {
            model: out.to_path_buf(),
            checkpoint: format!("{s}.ckpt").into(),
            csv: format!("{s}.csv").into(),
            png: format!("{s}.png").into(),
        }
    }
}

fn terr(e: impl std::fmt::Display) -> LearnedError {
    LearnedError::Train(e.to_string())
}

/// One training cloud: noisy points (normalised frame) and their labels.
fn draw(item: &Item, cfg: &TrainConfig, seed: u64) -> (Vec<[f32; 3]>, Labels) {
    if let Some((p, l)) = &item.fixed {
        return (p.clone(), l.clone());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(cfg.points.0..=cfg.points.1.max(cfg.points.0));
    let noise = cfg.noise_min + (cfg.noise_max - cfg.noise_min) * rng.random::<f32>();
    // The draw is made only when scans are on, so that runs without them keep their stream.
    let scanned = (cfg.scan_share > 0.0 && rng.random::<f32>() < cfg.scan_share)
        .then(|| {
            let params = crate::groundtruth::scan::ScanParams { noise: noise as f64, ..Default::default() };
            crate::groundtruth::scan::scan_mesh(&item.mesh, n, &params, seed ^ 0x5ca7).ok()
        })
        .flatten();
    let pts = scanned.unwrap_or_else(|| add_noise(&sample_mesh(&item.mesh, n, seed ^ 0x5eed), noise, seed ^ 0xa0a0));
    let lab = label(&pts, &item.index, cfg.d_max);
    (pts, lab)
}

/// Weight of each kept point in the masked MSE: its crop weight where its true distance is
/// within `disp_band · d_max`, else 0. At band 1 this is exactly the oracle's labels (no float
/// round trip of the distance).
fn displacement_mask(lab: &Labels, keep: &[usize], weight: &[f32], cfg: &TrainConfig) -> Vec<f32> {
    let band = cfg.disp_band * cfg.d_max;
    let in_band = |i: usize| if cfg.disp_band == 1.0 { lab.sharp[i] } else { lab.distance[i] <= band };
    keep.iter().zip(weight).map(|(&i, w)| if in_band(i) { *w } else { 0.0 }).collect()
}

/// Loss terms of one cloud on the autodiff device: `(total, bce, mse)`.
fn step_loss(
    net: &SfcNet,
    cfg: &TrainConfig,
    pts: &[[f32; 3]],
    lab: &Labels,
    epoch: usize,
    seed: u64,
    device: &Device,
) -> Result<(Tensor<1>, f64, f64), LearnedError> {
    let mc = &cfg.model;
    let pass = if cfg.grid_jitter { ChaCha8Rng::seed_from_u64(seed ^ 0x671d).random_range(0..4096u32) } else { 0 };
    let (mut input, _) = subsample_input_pass(pts, mc, pass)?;
    let mut keep_pts: Vec<usize> = (0..pts.len()).collect();
    let mut weight: Vec<f32> = vec![1.0; pts.len()];
    if input.sub.len() > cfg.crop {
        // A ball around a random subsample point holding `crop` subsample points; the loss
        // counts only the inner 85 % of its radius, where neighbourhoods are not cut.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc0);
        let centre = input.sub[rng.random_range(0..input.sub.len())];
        let index = NeighborIndex::new(&input.sub)?;
        let r = index.knn_one(&centre, cfg.crop).last().map(|h| h.1.sqrt()).unwrap_or(f32::INFINITY) * mc.voxel;
        let c = centre.map(|v| v * mc.voxel);
        let d2 = |p: &[f32; 3]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
        keep_pts = (0..pts.len()).filter(|&i| d2(&pts[i]) <= r * r).collect();
        let cropped: Vec<[f32; 3]> = keep_pts.iter().map(|&i| pts[i]).collect();
        input = subsample_input_pass(&cropped, mc, pass)?.0;
        weight = keep_pts.iter().map(|&i| if d2(&pts[i]) <= (0.85 * r).powi(2) { 1.0 } else { 0.0 }).collect();
    }
    let inv = 1.0 / mc.voxel;
    let view =
        |input: &super::input::SubsampleInput, at: &[[f32; 3]]| -> Result<(Tensor<1>, Tensor<2>), LearnedError> {
            let queries: Vec<[f32; 3]> = at.iter().map(|p| p.map(|c| c * inv)).collect();
            let qgraph = SubsampleIndex::new(&input.sub)?.graph(&queries, mc.k_query)?;
            let t = input.tensors(&queries, &qgraph, device);
            let desc = net.descriptors(&t, mc.k, mc.k_ctx, mc.k_patch);
            let b = net.query_values(desc, t.sub.clone());
            Ok(net.answer(b, t.queries, t.query_graph, mc.k_query))
        };
    let kept: Vec<[f32; 3]> = keep_pts.iter().map(|&i| pts[i]).collect();
    let (mut logit, mut disp) = view(&input, &kept)?;
    if cfg.views == 2 {
        // Inference's next pass on the same crop: turned, on the next grid; its displacement is
        // turned back (row vectors: `d R` is `Rᵀ d`) before the two views are averaged.
        let rot = pass_rotation(pass + 1);
        let turned: Vec<[f32; 3]> = kept.iter().map(|p| rotate(&rot, p)).collect();
        let (second, _) = subsample_input_pass(&turned, mc, pass + 1)?;
        let (l2, d2) = view(&second, &turned)?;
        let r = Tensor::<2>::from_data(TensorData::new(rot.transpose().as_slice().to_vec(), [3, 3]), device);
        logit = (logit + l2) * 0.5;
        disp = (disp + d2.matmul(r)) * 0.5;
    }
    let n = keep_pts.len();
    let y: Vec<f32> = keep_pts.iter().map(|&i| if lab.sharp[i] { 1.0 } else { 0.0 }).collect();
    let mask = displacement_mask(lab, &keep_pts, &weight, cfg);
    let target: Vec<[f32; 3]> = keep_pts.iter().map(|&i| lab.displacement[i].map(|c| c * inv)).collect();
    let yt = Tensor::<1>::from_data(TensorData::new(y, [n]), device);
    let wt = Tensor::<1>::from_data(TensorData::new(weight, [n]), device);
    let mt = Tensor::<1>::from_data(TensorData::new(mask, [n]), device);
    let bce = focal_bce_with_logits(logit, yt, wt, cfg.focal_gamma);
    let mse = masked_mse(disp, positions_tensor(&target, device), mt);
    let (wc, wd) = cfg.schedule.weights(epoch);
    let wd = if cfg.displacement { wd } else { 0.0 };
    let b_val: f32 = bce.clone().into_scalar();
    let m_val: f32 = mse.clone().into_scalar();
    Ok((bce * wc + mse * wd, b_val as f64, m_val as f64))
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// One Adam step on one cloud (`cloud` = points and their oracle labels, `at` = epoch and the
/// step's seed) on the autodiff device; returns the updated network and `(loss, bce, mse)`.
///
/// # Errors
/// Empty or non-finite cloud.
pub fn training_step(
    net: SfcNet,
    optim: &mut burn::optim::ModuleOptimizer,
    cfg: &TrainConfig,
    cloud: (&[[f32; 3]], &Labels),
    at: (usize, u64),
    lr: f64,
    device: &Device,
) -> Result<(SfcNet, f32, f64, f64), LearnedError> {
    let (loss, b, m) = step_loss(&net, cfg, cloud.0, cloud.1, at.0, at.1, device)?;
    let lv: f32 = loss.clone().into_scalar();
    let grads = GradientsParams::from_grads(loss.backward(), &net);
    Ok((optim.step(lr, net, grads), lv, b, m))
}

/// One training cloud of `mesh` (normalised frame) with its oracle labels, as training draws
/// it (for benchmarks).
pub fn draw_cloud(
    mesh: &crate::geometry::mesh::TriMesh,
    curves: Vec<crate::geometry::curves::SharpCurve>,
    cfg: &TrainConfig,
    seed: u64,
) -> (Vec<[f32; 3]>, Labels) {
    let item = Item { mesh: mesh.clone(), index: CurveIndex::new(curves, INDEX_SPACING), fixed: None };
    draw(&item, cfg, seed)
}

/// Validation scores at noise half-width `noise`: `(F1 at 0.5, best F1, its threshold, PtF,
/// Chamfer)` means over models.
pub fn validate(
    det: &LearnedDetector,
    val: &[(PathBuf, PathBuf)],
    d_max: f32,
    noise: f32,
) -> Result<(f64, f64, f32, f64, f64), LearnedError> {
    let params = EvalParams { d_max, noise, ..EvalParams::default() };
    let thresholds: Vec<f32> = (2..=8).map(|i| i as f32 / 10.0).collect();
    let mut f1s = vec![Vec::new(); thresholds.len()];
    let mut dist = vec![(Vec::new(), Vec::new()); thresholds.len()];
    for (i, (obj, yml)) in val.iter().enumerate() {
        let gt = load(obj, yml).map_err(terr)?;
        let p = prepare(obj, &gt, i, &params).map_err(terr)?;
        let norm = crate::Normalization::fit(&p.points).map_err(terr)?;
        let raw = det.raw(&norm.apply_all(&p.points))?;
        for (ti, &t) in thresholds.iter().enumerate() {
            let d = detection_of(&raw, t);
            let moved: Vec<[f32; 3]> = p
                .points
                .iter()
                .zip(&d.displacement)
                .map(|(q, v)| {
                    let v = norm.invert_vector(*v);
                    [q[0] + v[0], q[1] + v[1], q[2] + v[2]]
                })
                .collect();
            let s = score(&p, &d.sharp, &moved, 0.0);
            f1s[ti].push(s.labels.f1);
            if let Some(x) = s.ptf {
                dist[ti].0.push(x);
            }
            if let Some(x) = s.chamfer {
                dist[ti].1.push(x);
            }
        }
    }
    let means: Vec<f64> = f1s.iter().map(|v| mean(v)).collect();
    let best = (0..thresholds.len()).max_by(|&a, &b| means[a].total_cmp(&means[b])).unwrap_or(3);
    Ok((means[3], means[best], thresholds[best], mean(&dist[best].0), mean(&dist[best].1)))
}

/// The noise range must be finite with `0 <= noise_min <= noise_max`, and the validation noise
/// finite and non-negative.
fn check_noise(cfg: &TrainConfig) -> Result<(), LearnedError> {
    let (lo, hi, val) = (cfg.noise_min, cfg.noise_max, cfg.val_noise);
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
        return Err(LearnedError::Config(format!("noise_min {lo}, noise_max {hi}: need finite 0 <= min <= max")));
    }
    if !(val.is_finite() && val >= 0.0) {
        return Err(LearnedError::Config(format!("val_noise {val}: need a finite half-width of 0 or more")));
    }
    Ok(())
}

/// Where a run reads and writes, and how far it goes this time.
#[derive(Debug, Clone)]
pub struct TrainRun {
    /// Training models (ABC format).
    pub data: PathBuf,
    /// Validation models.
    pub val: PathBuf,
    /// The best model's path; the checkpoint, CSV log and PNG plot sit next to it.
    pub out: PathBuf,
    /// Continue from `OUT.ckpt/` when it exists (its configuration wins).
    pub resume: bool,
    /// Stop (after a checkpoint) once this many global steps are done; `--resume` continues.
    pub stop_after: Option<usize>,
}

/// Trains a model on the ABC-format models of `run.data`, validating on `run.val`.
///
/// # Arguments
/// * `cfg` — the run's configuration (ignored on resume: the checkpoint's is used).
/// * `on_step` — called with `(global step, total steps, last loss)` for progress.
/// * `on_epoch` — called with each epoch's log row.
///
/// # Returns
/// The log of every epoch done so far.
///
/// # Errors
/// Unreadable data, no model found, backend or checkpoint failure.
pub fn train(
    run: &TrainRun,
    cfg: &TrainConfig,
    device: &Device,
    mut on_step: impl FnMut(usize, usize, f64),
    mut on_epoch: impl FnMut(&EpochRow),
) -> Result<Vec<EpochRow>, LearnedError> {
    let (data, val) = (run.data.as_path(), run.val.as_path());
    let files = RunFiles::new(&run.out);
    let ad = device.clone().autodiff();
    let (mut st, mut net, mut optim) = start(run, cfg, &files, &ad)?;
    let cfg = st.config.clone();
    let mut models = find_models(data).map_err(terr)?;
    if let Some(m) = cfg.max_models {
        models.truncate(m);
    }
    if models.is_empty() {
        return Err(terr(format!("{}: no training model", data.display())));
    }
    let mut val_models = find_models(val).map_err(terr)?;
    val_models.truncate(cfg.val_models);
    let mut items: Vec<Option<Item>> = (0..models.len()).map(|_| None).collect();
    let total = cfg.epochs * models.len();
    std::fs::create_dir_all(&files.checkpoint).map_err(terr)?;
    let mut epoch_clock = Instant::now();
    let mut carried = st.epoch_started;
    while st.epoch < cfg.epochs {
        let mut order: Vec<usize> = (0..models.len()).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(cfg.seed ^ (st.epoch as u64).wrapping_mul(0x9e37)));
        while st.step < order.len() {
            let mi = order[st.step];
            if items[mi].is_none() {
                let (obj, yml) = &models[mi];
                let gt = load(obj, yml).map_err(terr)?;
                let (gt, _) = gt.normalized().map_err(terr)?;
                let index = CurveIndex::new(gt.curves.clone(), INDEX_SPACING);
                let mut item = Item { mesh: gt.mesh, index, fixed: None };
                if !cfg.oracle {
                    item.fixed = Some(draw(&item, &cfg, cfg.seed ^ (mi as u64) << 20));
                }
                items[mi] = Some(item);
            }
            let item = items[mi].as_ref().ok_or_else(|| terr("model cache"))?;
            let seed = cfg.seed ^ ((st.epoch as u64) << 40) ^ ((mi as u64) << 8);
            let (pts, lab) = draw(item, &cfg, seed);
            let lr = cfg.lr_at(st.global_step, total);
            let (next, lv, b, m) = training_step(net, &mut optim, &cfg, (&pts, &lab), (st.epoch, seed), lr, &ad)?;
            net = next;
            st.sums[0] += lv as f64;
            st.sums[1] += b;
            st.sums[2] += m;
            st.sums[3] += 1.0;
            st.step += 1;
            st.global_step += 1;
            on_step(st.global_step, total, lv as f64);
            let stop = run.stop_after.is_some_and(|s| st.global_step >= s) && st.step < order.len();
            if (st.step % cfg.checkpoint_every == 0 && st.step < order.len()) || stop {
                st.epoch_started = carried + epoch_clock.elapsed().as_secs_f64();
                checkpoint(&files, &st, &net, &optim)?;
            }
            if stop {
                return Ok(st.log);
            }
        }
        let row = epoch_row(&net, &st, device, &val_models, total, carried + epoch_clock.elapsed().as_secs_f64())?;
        on_epoch(&row);
        st.log.push(row.clone());
        if row.val_f1_best > st.best_f1 {
            st.best_f1 = row.val_f1_best;
            let meta = ModelMeta {
                config: cfg.stored_model(),
                threshold: row.threshold,
                training: training_record(&cfg, data, val, &st.log),
            };
            file::save(&files.model, &net.valid(), &meta)?;
        }
        st.epoch += 1;
        st.step = 0;
        st.sums = [0.0; 4];
        st.epoch_started = 0.0;
        carried = 0.0;
        epoch_clock = Instant::now();
        checkpoint(&files, &st, &net, &optim)?;
        write_csv(&files.csv, &st.log)?;
        super::plot::training_plot(&files.png, &st.log).map_err(terr)?;
        if run.stop_after.is_some_and(|s| st.global_step >= s) {
            break;
        }
    }
    Ok(st.log)
}

/// The log row of the epoch just done: its mean losses, and the validation of a plain
/// (non-autodiff) copy of the network.
fn epoch_row(
    net: &SfcNet,
    st: &State,
    device: &Device,
    val_models: &[(PathBuf, PathBuf)],
    total: usize,
    seconds: f64,
) -> Result<EpochRow, LearnedError> {
    let cfg = &st.config;
    let meta = ModelMeta { config: cfg.stored_model(), threshold: 0.5, training: serde_json::Value::Null };
    let det = LearnedDetector::new(net.valid(), meta, device.clone());
    let (f1, f1b, thr, ptf, ch) = validate(&det, val_models, cfg.d_max, cfg.val_noise)?;
    let n = st.sums[3].max(1.0);
    Ok(EpochRow {
        epoch: st.epoch + 1,
        loss: st.sums[0] / n,
        bce: st.sums[1] / n,
        mse: st.sums[2] / n,
        lr: cfg.lr_at(st.global_step.saturating_sub(1), total),
        val_f1: f1,
        val_f1_best: f1b,
        threshold: thr,
        val_ptf: ptf,
        val_chamfer: ch,
        seconds,
    })
}

/// The run's state, network and optimiser: from the checkpoint when resuming and one exists,
/// else fresh (from `--init` or random weights) after checking the configuration.
fn start(
    run: &TrainRun,
    cfg: &TrainConfig,
    files: &RunFiles,
    ad: &Device,
) -> Result<(State, SfcNet, burn::optim::ModuleOptimizer), LearnedError> {
    let state_path = files.checkpoint.join("state.json");
    if run.resume && state_path.exists() {
        let st: State = serde_json::from_slice(&std::fs::read(&state_path).map_err(terr)?).map_err(terr)?;
        let (net, _) = file::load(&files.checkpoint.join("net.sfm"), ad)?;
        let ob = std::fs::read(files.checkpoint.join("optim.bpk")).map_err(terr)?;
        let optim =
            AdamConfig::new().init().from_bytes(Bytes::from_bytes_vec(ob)).map_err(|e| terr(format!("{e:?}")))?;
        return Ok((st, net, optim));
    }
    let mut cfg = cfg.clone();
    let init = cfg.init.clone().map(|p| init_from(&p, &mut cfg, ad)).transpose()?;
    cfg.model.validate()?;
    if !(cfg.focal_gamma.is_finite() && (0.0..=10.0).contains(&cfg.focal_gamma)) {
        return Err(LearnedError::Config(format!("focal_gamma {} must lie in [0, 10]", cfg.focal_gamma)));
    }
    if !(1..=2).contains(&cfg.views) {
        return Err(LearnedError::Config(format!("views {} must be 1 or 2", cfg.views)));
    }
    if !(cfg.disp_band.is_finite() && cfg.disp_band > 0.0) {
        return Err(LearnedError::Config(format!("disp_band {} must be positive", cfg.disp_band)));
    }
    check_noise(&cfg)?;
    let st = State {
        config: cfg.clone(),
        epoch: 0,
        step: 0,
        global_step: 0,
        sums: [0.0; 4],
        best_f1: -1.0,
        log: Vec::new(),
        epoch_started: 0.0,
    };
    let net = init
        .unwrap_or_else(|| SfcNet::new(cfg.model.backbone == super::Backbone::PcpNet, &cfg.model.widths, cfg.seed, ad));
    Ok((st, net, AdamConfig::new().init()))
}

/// The network of `--init`: the file's weights and shapes, with the run's neighbourhoods, and
/// zero-weighted shape features or query planes added where the run asks for them and the file
/// has none; `cfg.model` becomes the resulting configuration.
fn init_from(p: &Path, cfg: &mut TrainConfig, ad: &Device) -> Result<SfcNet, LearnedError> {
    let (net, meta) = file::load(p, ad)?;
    if meta.config.backbone != cfg.model.backbone {
        return Err(terr(format!(
            "--init {}: a {:?} model cannot start a {:?} run",
            p.display(),
            meta.config.backbone,
            cfg.model.backbone
        )));
    }
    // Shapes come from the file; the neighbourhoods (which shape no parameter) are
    // the run's, so a model can be fine-tuned at a finer voxel or another k.
    let m = cfg.model;
    cfg.model = ModelConfig {
        displacement: true,
        voxel: m.voxel,
        k: m.k,
        k_ctx: m.k_ctx,
        k_patch: m.k_patch,
        k_query: m.k_query,
        ..meta.config
    };
    // Shape features may be added to a model trained without them (zero weights
    // on them at the start, so the run starts from the file's answers).
    let add = m.widths.shape_features && !meta.config.widths.shape_features;
    cfg.model.widths.shape_features |= add;
    let net = if add { net.with_shape_features(ad) } else { net };
    // Query planes likewise (zero weights into the query layer at the start).
    let planes = if meta.config.widths.query_planes == 0 { m.widths.query_planes } else { 0 };
    if planes > 0 {
        cfg.model.widths.query_planes = planes;
    }
    Ok(net.with_query_planes(planes, cfg.seed, ad))
}

/// The training record stored in a model file.
fn training_record(cfg: &TrainConfig, data: &Path, val: &Path, log: &[EpochRow]) -> serde_json::Value {
    serde_json::json!({
        "data": data.display().to_string(),
        "validation": val.display().to_string(),
        "config": cfg,
        "epochs_done": log.len(),
        "best_epoch": log.iter().max_by(|a, b| a.val_f1_best.total_cmp(&b.val_f1_best)),
        "date": chrono_free_date(),
        "burn": "0.22.1",
    })
}

/// Today's date (UTC, `YYYY-MM-DD`) from the system clock, without a date crate.
fn chrono_free_date() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let days = (secs / 86_400) as i64;
    // Civil-from-days (proleptic Gregorian), after H. Hinnant's algorithm.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!("{y:04}-{m:02}-{d:02}")
}

fn checkpoint(
    files: &RunFiles,
    st: &State,
    net: &SfcNet,
    optim: &burn::optim::ModuleOptimizer,
) -> Result<(), LearnedError> {
    let meta = ModelMeta { config: st.config.stored_model(), threshold: 0.5, training: serde_json::Value::Null };
    file::save(&files.checkpoint.join("net.sfm"), net, &meta)?;
    let ob = optim.into_bytes().map_err(|e| terr(format!("{e:?}")))?;
    let tmp = files.checkpoint.join("optim.partial");
    std::fs::write(&tmp, &*ob).and_then(|_| std::fs::rename(&tmp, files.checkpoint.join("optim.bpk"))).map_err(terr)?;
    let s = serde_json::to_vec_pretty(st).map_err(terr)?;
    let tmp = files.checkpoint.join("state.partial");
    std::fs::write(&tmp, s).and_then(|_| std::fs::rename(&tmp, files.checkpoint.join("state.json"))).map_err(terr)
}

fn write_csv(path: &Path, log: &[EpochRow]) -> Result<(), LearnedError> {
    let mut f = std::fs::File::create(path).map_err(terr)?;
    writeln!(f, "epoch,loss,bce,mse,lr,val_f1,val_f1_best,threshold,val_ptf,val_chamfer,seconds").map_err(terr)?;
    for r in log {
        writeln!(
            f,
            "{},{:.6},{:.6},{:.6},{:.3e},{:.4},{:.4},{:.2},{:.5},{:.5},{:.1}",
            r.epoch,
            r.loss,
            r.bce,
            r.mse,
            r.lr,
            r.val_f1,
            r.val_f1_best,
            r.threshold,
            r.val_ptf,
            r.val_chamfer,
            r.seconds
        )
        .map_err(terr)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_mask_follows_the_band() {
        let mut cfg = TrainConfig::new(ModelConfig::new(super::super::Backbone::Dgcnn));
        cfg.d_max = 0.03;
        let distance = vec![0.01, 0.03, 0.045, 0.059, 0.07, f32::INFINITY];
        let lab = Labels {
            sharp: distance.iter().map(|d| *d <= 0.03).collect(),
            displacement: vec![[0.0; 3]; distance.len()],
            distance,
        };
        let keep: Vec<usize> = (0..6).collect();
        let mut weight = vec![1.0; 6];
        weight[0] = 0.0; // outside the crop's inner ball
        assert_eq!(displacement_mask(&lab, &keep, &weight, &cfg), vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        cfg.disp_band = 2.0;
        assert_eq!(displacement_mask(&lab, &keep, &weight, &cfg), vec![0.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
        // Kept points are indices into the labels.
        assert_eq!(displacement_mask(&lab, &[4, 2], &[1.0, 1.0], &cfg), vec![0.0, 1.0]);
    }
}
