//! Evaluation as in the paper's Table 2: for each model of an ABC-format folder, sample points on
//! the normalised mesh, add noise, label them with the oracle, run each detector, and compare.
//! Metrics are computed per shape, then averaged over shapes. Two reference rows show the floor
//! of a labels-only method: "true labels, no displacement" (the oracle's labels, points left
//! where they are) and "true labels and true displacement" (every true sharp point moved onto
//! its curve).
//!
//! Seeds: model `i` (in sorted file order) is sampled with `seed + 2i` and noised with
//! `seed + 2i + 1`, so a run is reproducible and adding a model does not change the others.

pub mod metrics;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::detect::{DetectError, Detector, detect_cloud};
use crate::eval::metrics::{CHAMFER_SPACING, LabelMetrics, chamfer, curve_samples, label_metrics, mean, ptf};
use crate::extract::graph::score::GraphScore;
use crate::groundtruth::abc::{AbcError, GroundTruth, SharpFlags, load_with};
use crate::groundtruth::oracle::{CurveIndex, DEFAULT_DMAX, DEFAULT_NOISE, INDEX_SPACING, Labels, add_noise, label};
use crate::groundtruth::sampling::sample_mesh;
use crate::groundtruth::scan::{ScanError, ScanParams, scan_mesh};

/// Errors of an evaluation run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A model could not be loaded.
    #[error(transparent)]
    Abc(#[from] AbcError),
    /// A detector failed on a model.
    #[error("{model}: {source}")]
    Detect {
        /// The model's mesh file.
        model: PathBuf,
        /// Why.
        source: DetectError,
    },
    /// The virtual scanner could not scan a model.
    #[error("{model}: scan: {source}")]
    Scan {
        /// The model's mesh file.
        model: PathBuf,
        /// Why.
        source: ScanError,
    },
    /// The model could not be normalised (no vertex).
    #[error("{0}: the mesh has no vertex")]
    EmptyMesh(PathBuf),
    /// The folder holds no model.
    #[error("{0}: no model (NAME.obj with NAME_features.yml, or ABC's _trimesh_/_features_ pairs)")]
    NoModels(PathBuf),
    /// The folder could not be listed.
    #[error("{path}: {source}")]
    Dir {
        /// The folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Settings of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvalParams {
    /// Points sampled per model.
    pub points: usize,
    /// Noise half-width (normalised frame).
    pub noise: f32,
    /// Label threshold (normalised frame).
    pub d_max: f32,
    /// Base seed.
    pub seed: u64,
    /// When set, also extract primitives and match them to the true curves under this
    /// Hausdorff tolerance (normalised frame), for the first detector.
    pub extract_tolerance: Option<f64>,
    /// Also build the crease graph of the first detector's consolidated sharp points and score
    /// it, beside `extract`'s primitives of the same points ([`graph_table`]).
    pub graph: bool,
    /// Evaluate only the first this many models (in file-name order).
    pub max_models: Option<usize>,
    /// How the clouds are taken from the meshes.
    pub sampling: Sampling,
    /// Where the curves' `sharp` labels come from (the features files' flags by default).
    pub sharp_flags: SharpFlags,
}

/// How evaluation clouds are taken from the meshes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub enum Sampling {
    /// Area-uniform points with uniform noise `U(±noise)` per coordinate (the paper's).
    #[default]
    Uniform,
    /// The virtual scanner ([`crate::groundtruth::scan`]), its noise along the ray with deviation `noise`
    /// (the scan parameters' own `noise` is replaced by [`EvalParams::noise`]).
    Scan(ScanParams),
}

impl Default for EvalParams {
    fn default() -> Self {
        EvalParams {
            points: 10_000,
            noise: DEFAULT_NOISE,
            d_max: DEFAULT_DMAX,
            seed: 0,
            extract_tolerance: None,
            graph: false,
            max_models: None,
            sampling: Sampling::Uniform,
            sharp_flags: SharpFlags::File,
        }
    }
}

/// One model, sampled, noised and labelled.
pub struct Prepared {
    /// The model's mesh file.
    pub name: PathBuf,
    /// Noisy points in the normalised frame.
    pub points: Vec<[f32; 3]>,
    /// The oracle's answer for them.
    pub truth: Labels,
    /// The curves, indexed.
    pub index: CurveIndex,
    /// The dense curve sampling for Chamfer.
    pub samples: Vec<[f32; 3]>,
    /// The label threshold `truth` was computed with.
    pub truth_d_max: f32,
    /// Each point's distance to the nearest curve marked not sharp (infinite without one).
    pub smooth_distance: Vec<f32>,
}

impl Prepared {
    /// The true sharp points moved by their true displacement: points on the true curves, the
    /// ideal input of the crease graph.
    pub fn true_consolidated_sharp(&self) -> Vec<[f32; 3]> {
        self.points
            .iter()
            .zip(&self.truth.displacement)
            .zip(&self.truth.sharp)
            .filter(|(_, s)| **s)
            .map(|((q, d), _)| [q[0] + d[0], q[1] + d[1], q[2] + d[2]])
            .collect()
    }
}

/// Samples, noises and labels model number `i`.
pub fn prepare(name: &Path, gt: &GroundTruth, i: usize, params: &EvalParams) -> Result<Prepared, EvalError> {
    let (gt, _) = gt.normalized().map_err(|_| EvalError::EmptyMesh(name.to_path_buf()))?;
    let seed = params.seed.wrapping_add(2 * i as u64);
    let points = match params.sampling {
        Sampling::Uniform => add_noise(&sample_mesh(&gt.mesh, params.points, seed), params.noise, seed.wrapping_add(1)),
        Sampling::Scan(scan) => {
            let scan = ScanParams { noise: params.noise as f64, ..scan };
            scan_mesh(&gt.mesh, params.points, &scan, seed)
                .map_err(|source| EvalError::Scan { model: name.to_path_buf(), source })?
        }
    };
    let samples = curve_samples(&gt.curves, CHAMFER_SPACING);
    let index = CurveIndex::new(gt.curves, INDEX_SPACING);
    let truth = label(&points, &index, params.d_max);
    let smooth_distance = if gt.smooth.is_empty() {
        vec![f32::INFINITY; points.len()]
    } else {
        label(&points, &CurveIndex::new(gt.smooth, INDEX_SPACING), params.d_max).distance
    };
    Ok(Prepared { name: name.to_path_buf(), points, truth, index, samples, truth_d_max: params.d_max, smooth_distance })
}

/// One method's result on one shape.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeResult {
    /// The model's mesh file.
    pub model: String,
    /// Label metrics.
    pub labels: LabelMetrics,
    /// PtF, `None` without a predicted sharp point or without curves.
    pub ptf: Option<f64>,
    /// Chamfer, `None` likewise.
    pub chamfer: Option<f64>,
    /// Predicted sharp points.
    pub predicted_sharp: usize,
    /// Seconds the method took.
    pub seconds: f64,
    /// Points and predicted-sharp points per bin of true distance (see [`DISTANCE_BINS`]).
    pub by_distance: DistanceCounts,
    /// Where PtF comes from (see [`PtfParts`]).
    pub ptf_parts: PtfParts,
    /// False positives on curves marked not sharp (see [`SmoothCounts`]).
    pub smooth: SmoothCounts,
}

/// How many of a method's false positives lie on curves the ground truth marks *not* sharp
/// (fillet boundaries, bends under the sharpness angle): a detector that flags those is
/// disagreeing with the labelling convention rather than missing the geometry, and the cure is
/// different (hard negatives, not localisation).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SmoothCounts {
    /// Points outside the band (true distance > d_max) within d_max of a curve marked not sharp.
    pub near_smooth: u64,
    /// Of those, the points predicted sharp.
    pub near_smooth_predicted: u64,
    /// All false positives.
    pub false_positives: u64,
}

impl SmoothCounts {
    /// Counts `sharp` against each point's true distance to the sharp curves and to the curves
    /// marked not sharp, `d_max` being the band.
    ///
    /// # Example
    /// ```
    /// let c = sfcnet::eval::SmoothCounts::new(&[true, true, false], &[0.5, 0.5, 0.5], &[0.01, 0.5, 0.0], 0.03);
    /// assert_eq!((c.near_smooth, c.near_smooth_predicted, c.false_positives), (2, 1, 2));
    /// ```
    pub fn new(sharp: &[bool], distance: &[f32], smooth_distance: &[f32], d_max: f32) -> Self {
        let mut c = SmoothCounts::default();
        for ((s, d), ds) in sharp.iter().zip(distance).zip(smooth_distance) {
            if *d <= d_max {
                continue;
            }
            c.false_positives += u64::from(*s);
            if *ds <= d_max {
                c.near_smooth += 1;
                c.near_smooth_predicted += u64::from(*s);
            }
        }
        c
    }

    fn add(&mut self, o: &SmoothCounts) {
        self.near_smooth += o.near_smooth;
        self.near_smooth_predicted += o.near_smooth_predicted;
        self.false_positives += o.false_positives;
    }
}

/// PtF split by where the predicted sharp points lie, to tell the displacement's effect from
/// the classifier's errors: each is a PtF over a subset of the predicted sharp points (`None`
/// when the subset is empty or the shape has no curve).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PtfParts {
    /// True positives at their input positions.
    pub true_positives_raw: Option<f64>,
    /// True positives at their consolidated positions.
    pub true_positives: Option<f64>,
    /// All predictions but the far false positives (true distance > 4 d_max), consolidated.
    pub without_far: Option<f64>,
}

/// Upper edges of the true-distance bins, in units of d_max (the last bin is open, and holds
/// the points of shapes without curves): inside the band (≤ 1) a bin's predicted share is its
/// recall, outside it is its false-positive rate, so the table says whether errors sit at the
/// band's border (localisation) or far from any curve (confusion with other geometry).
pub const DISTANCE_BINS: [f32; 6] = [0.5, 1.0, 1.5, 2.0, 4.0, f32::INFINITY];

/// A predicted sharp point farther than this many d_max from every curve is a far false
/// positive in [`PtfParts`].
pub const FAR_FALSE_POSITIVE: f32 = 4.0;

/// Counts per bin of [`DISTANCE_BINS`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DistanceCounts {
    /// Points whose true distance falls in the bin.
    pub points: [u64; 6],
    /// Of those, the points predicted sharp.
    pub predicted: [u64; 6],
}

impl DistanceCounts {
    /// Counts `sharp` against the true `distance` of each point, `d_max` being the band.
    ///
    /// # Example
    /// ```
    /// let c = sfcnet::eval::DistanceCounts::new(&[true, false, true], &[0.01, 0.02, 0.5], 0.03);
    /// assert_eq!((c.points[0], c.points[1], c.points[5]), (1, 1, 1));
    /// assert_eq!((c.predicted[0], c.predicted[1], c.predicted[5]), (1, 0, 1));
    /// ```
    pub fn new(sharp: &[bool], distance: &[f32], d_max: f32) -> Self {
        let mut c = DistanceCounts::default();
        for (s, d) in sharp.iter().zip(distance) {
            let r = d / d_max;
            let bin = DISTANCE_BINS.iter().position(|e| r <= *e).unwrap_or(DISTANCE_BINS.len() - 1);
            c.points[bin] += 1;
            c.predicted[bin] += u64::from(*s);
        }
        c
    }

    fn add(&mut self, o: &DistanceCounts) {
        for i in 0..DISTANCE_BINS.len() {
            self.points[i] += o.points[i];
            self.predicted[i] += o.predicted[i];
        }
    }
}

/// Scores `sharp` labels with `consolidated` sharp positions against a prepared model.
pub fn score(p: &Prepared, sharp: &[bool], consolidated: &[[f32; 3]], seconds: f64) -> ShapeResult {
    let pts: Vec<[f32; 3]> = consolidated.iter().zip(sharp).filter(|(_, s)| **s).map(|(q, _)| *q).collect();
    ShapeResult {
        model: p.name.display().to_string(),
        labels: label_metrics(sharp, &p.truth.sharp),
        ptf: ptf(&pts, &p.index),
        chamfer: chamfer(&pts, &p.samples),
        predicted_sharp: pts.len(),
        seconds,
        by_distance: DistanceCounts::new(sharp, &p.truth.distance, p.truth_d_max),
        ptf_parts: ptf_parts(p, sharp, consolidated),
        smooth: SmoothCounts::new(sharp, &p.truth.distance, &p.smooth_distance, p.truth_d_max),
    }
}

fn ptf_parts(p: &Prepared, sharp: &[bool], consolidated: &[[f32; 3]]) -> PtfParts {
    let far = FAR_FALSE_POSITIVE * p.truth_d_max;
    let subset = |keep: &dyn Fn(usize) -> bool, at: &[[f32; 3]]| {
        let pts: Vec<[f32; 3]> = (0..sharp.len()).filter(|&i| sharp[i] && keep(i)).map(|i| at[i]).collect();
        ptf(&pts, &p.index)
    };
    PtfParts {
        true_positives_raw: subset(&|i| p.truth.sharp[i], &p.points),
        true_positives: subset(&|i| p.truth.sharp[i], consolidated),
        without_far: subset(&|i| p.truth.distance[i] <= far, consolidated),
    }
}

/// A method's results over all shapes and their means.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodRow {
    /// The method.
    pub method: String,
    /// Mean label metrics over shapes.
    pub labels: LabelMetrics,
    /// Mean PtF over shapes that have one.
    pub ptf: Option<f64>,
    /// Mean Chamfer over shapes that have one.
    pub chamfer: Option<f64>,
    /// Shapes without any predicted sharp point (no PtF/Chamfer for them).
    pub shapes_without_prediction: usize,
    /// Mean seconds per cloud.
    pub seconds_per_cloud: f64,
    /// Points and predicted-sharp points per true-distance bin, summed over shapes.
    pub by_distance: DistanceCounts,
    /// Mean [`PtfParts`] over the shapes that have each.
    pub ptf_parts: PtfParts,
    /// [`SmoothCounts`] summed over shapes.
    pub smooth: SmoothCounts,
    /// Per-shape results.
    pub shapes: Vec<ShapeResult>,
}

impl MethodRow {
    fn from_shapes(method: &str, shapes: Vec<ShapeResult>) -> Self {
        let avg = |f: fn(&ShapeResult) -> Option<f64>| {
            let v: Vec<f64> = shapes.iter().filter_map(f).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        MethodRow {
            method: method.into(),
            labels: mean(&shapes.iter().map(|s| s.labels).collect::<Vec<_>>()),
            ptf: avg(|s| s.ptf),
            chamfer: avg(|s| s.chamfer),
            shapes_without_prediction: shapes.iter().filter(|s| s.predicted_sharp == 0).count(),
            seconds_per_cloud: shapes.iter().map(|s| s.seconds).sum::<f64>() / shapes.len().max(1) as f64,
            ptf_parts: PtfParts {
                true_positives_raw: avg(|s| s.ptf_parts.true_positives_raw),
                true_positives: avg(|s| s.ptf_parts.true_positives),
                without_far: avg(|s| s.ptf_parts.without_far),
            },
            by_distance: shapes.iter().fold(DistanceCounts::default(), |mut c, s| {
                c.add(&s.by_distance);
                c
            }),
            smooth: shapes.iter().fold(SmoothCounts::default(), |mut c, s| {
                c.add(&s.smooth);
                c
            }),
            shapes,
        }
    }
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Settings.
    pub params: EvalParams,
    /// Models evaluated.
    pub models: usize,
    /// Sharp curves of unsupported types skipped over all models.
    pub unsupported_curves: usize,
    /// One row per method, then the two reference rows.
    pub rows: Vec<MethodRow>,
    /// With `extract_tolerance`: the primitive table (see [`extraction_table`]).
    pub extraction: Vec<ExtractionRow>,
    /// With `graph`: the crease-graph table (see [`graph_table`]).
    pub graph: Vec<GraphRow>,
}

/// Name of the reference row that keeps true labels without displacement.
pub const REF_NO_DISPLACEMENT: &str = "true labels, no displacement";
/// Name of the reference row with true labels and true displacements.
pub const REF_TRUE_DISPLACEMENT: &str = "true labels and true displacement";

/// Evaluates `detectors` on every model of `dir`; `on_model` is called after each model (for
/// progress).
pub fn evaluate(
    dir: &Path,
    detectors: &[&dyn Detector],
    params: &EvalParams,
    mut on_model: impl FnMut(usize, usize),
) -> Result<Report, EvalError> {
    let mut models = crate::groundtruth::abc::find_models(dir)
        .map_err(|source| EvalError::Dir { path: dir.to_path_buf(), source })?;
    if let Some(m) = params.max_models {
        models.truncate(m);
    }
    if models.is_empty() {
        return Err(EvalError::NoModels(dir.to_path_buf()));
    }
    let mut per_method: Vec<Vec<ShapeResult>> = vec![Vec::new(); detectors.len() + 2];
    let mut per_source: [Vec<PrimitiveScore>; 4] = Default::default();
    let mut graph_rows: [(GraphScore, f64); 4] = Default::default();
    let mut unsupported = 0;
    for (i, (obj, yml)) in models.iter().enumerate() {
        let gt = load_with(obj, yml, params.sharp_flags)?;
        unsupported += gt.unsupported.len();
        let p = prepare(obj, &gt, i, params)?;
        for (m, det) in detectors.iter().enumerate() {
            let t = Instant::now();
            let f = detect_cloud(&p.points, *det).map_err(|source| EvalError::Detect { model: obj.clone(), source })?;
            let secs = t.elapsed().as_secs_f64();
            per_method[m].push(score(&p, &f.detection.sharp, &f.consolidated, secs));
            if let (0, Some(tol)) = (m, params.extract_tolerance) {
                let sc = extraction_scores(&p, &f.detection.sharp, &f.consolidated, tol, params.seed);
                for (dst, s) in per_source.iter_mut().zip(sc) {
                    dst.push(s);
                }
            }
            if m == 0 && params.graph {
                for (dst, (s, secs)) in
                    graph_rows.iter_mut().zip(graph_scores(&p, &f.detection.sharp, &f.consolidated, params.seed))
                {
                    dst.0.add(&s);
                    dst.1 += secs;
                }
            }
        }
        let n = detectors.len();
        per_method[n].push(score(&p, &p.truth.sharp, &p.points, 0.0));
        let moved: Vec<[f32; 3]> =
            p.points.iter().zip(&p.truth.displacement).map(|(q, d)| [q[0] + d[0], q[1] + d[1], q[2] + d[2]]).collect();
        per_method[n + 1].push(score(&p, &p.truth.sharp, &moved, 0.0));
        on_model(i + 1, models.len());
    }
    let mut names: Vec<String> = detectors.iter().map(|d| d.name().to_string()).collect();
    names.push(REF_NO_DISPLACEMENT.into());
    names.push(REF_TRUE_DISPLACEMENT.into());
    let rows = names.iter().zip(per_method).map(|(n, s)| MethodRow::from_shapes(n, s)).collect();
    let extraction = match (params.extract_tolerance, detectors.first()) {
        (Some(_), Some(d)) => {
            let labels = [
                "true labels, points not moved".to_string(),
                format!("{}: raw sharp points", d.name()),
                format!("{}: consolidated sharp points", d.name()),
                "true labels and true displacement".to_string(),
            ];
            labels.iter().zip(per_source).map(|(l, s)| ExtractionRow::from_shapes(l, s)).collect()
        }
        _ => Vec::new(),
    };
    let graph = match (params.graph, detectors.first()) {
        (true, Some(d)) => {
            let sources =
                [format!("{}: consolidated sharp points", d.name()), "true labels and true displacement".to_string()];
            let methods = ["sfcnet graph", "sfcnet extract"];
            graph_rows
                .iter()
                .enumerate()
                .map(|(k, (score, secs))| GraphRow {
                    source: sources[k / 2].clone(),
                    method: methods[k % 2].into(),
                    score: *score,
                    ms_per_cloud: 1e3 * secs / models.len().max(1) as f64,
                })
                .collect()
        }
        _ => Vec::new(),
    };
    Ok(Report { params: *params, models: models.len(), unsupported_curves: unsupported, rows, extraction, graph })
}

/// One row of the crease-graph table: counts summed over shapes (micro-averages).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraphRow {
    /// Where the points came from.
    pub source: String,
    /// `sfcnet graph` or `sfcnet extract`.
    pub method: String,
    /// Summed counts.
    pub score: GraphScore,
    /// Mean milliseconds per cloud for the curves (beyond detection).
    pub ms_per_cloud: f64,
}

/// Graph and primitive scores of one prepared model, for the detection's consolidated sharp
/// points and for the true labels moved by the true displacement: `[graph, extract]` for each,
/// with the seconds each took.
pub fn graph_scores(p: &Prepared, sharp: &[bool], consolidated: &[[f32; 3]], seed: u64) -> [(GraphScore, f64); 4] {
    use crate::extract::graph::score::{CORNER_TOLERANCE, CURVE_TOLERANCE, graph_parts, primitive_curve, score_graph};
    let pick = |pos: &[[f32; 3]], lab: &[bool]| -> Vec<[f32; 3]> {
        pos.iter().zip(lab).filter(|(_, s)| **s).map(|(q, _)| *q).collect()
    };
    let spacing = crate::extract::graph::point_spacing(&p.points);
    let truth = p.index.curves();
    let one = |pts: Vec<[f32; 3]>| -> [(GraphScore, f64); 2] {
        let t = Instant::now();
        let g = crate::extract::graph::crease_graph(&pts, spacing, &crate::extract::graph::GraphParams::default());
        let gs = t.elapsed().as_secs_f64();
        let (curves, corners) = graph_parts(&g);
        let t = Instant::now();
        let params = crate::extract::ExtractParams { seed, ..Default::default() };
        let ex = crate::extract::extract(&pts, 1.0, &params);
        let es = t.elapsed().as_secs_f64();
        let prims: Vec<_> = ex.primitives.iter().map(|e| primitive_curve(&e.primitive)).collect();
        [
            (score_graph(&curves, &corners, truth, CURVE_TOLERANCE, CORNER_TOLERANCE), gs),
            (score_graph(&prims, &[], truth, CURVE_TOLERANCE, CORNER_TOLERANCE), es),
        ]
    };
    let [a, b] = one(pick(consolidated, sharp));
    let [c, d] = one(p.true_consolidated_sharp());
    [a, b, c, d]
}

/// The crease-graph table: curve-instance precision and recall, fitted curves per true curve,
/// corner precision and recall, adjacencies recovered, and milliseconds per cloud.
pub fn graph_table(rows: &[GraphRow]) -> String {
    let mut s = String::from(
        "| points | method | curve precision | curve recall | curves per true curve | corner precision | corner recall | adjacencies | ms |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let pct = |v: Option<f64>| v.map_or("–".into(), |x| format!("{:.1}", 100.0 * x));
    for r in rows {
        let g = &r.score;
        let corners = |v: Option<f64>| if r.method.ends_with("extract") { "–".to_string() } else { pct(v) };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |\n",
            r.source,
            r.method,
            pct(g.curve_precision()),
            pct(g.curve_recall()),
            g.pieces_per_curve().map_or("–".into(), |x| format!("{x:.2}")),
            corners(g.corner_precision()),
            corners(g.corner_recall()),
            corners(g.adjacency_recall()),
            r.ms_per_cloud
        ));
    }
    s
}

impl Report {
    /// The Table-2-style markdown table (classification in %, distances ×10⁻²).
    pub fn table(&self) -> String {
        let mut s = String::from(
            "| method | Rec | Pre | IoU | F1 | Acc | Chamfer ×1e-2 | PtF ×1e-2 | s/cloud | shapes w/o prediction |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        let opt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{:.2}", 100.0 * x));
        for r in &self.rows {
            let l = r.labels;
            s.push_str(&format!(
                "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {} | {:.3} | {} |\n",
                r.method,
                100.0 * l.recall,
                100.0 * l.precision,
                100.0 * l.iou,
                100.0 * l.f1,
                100.0 * l.accuracy,
                opt(r.chamfer),
                opt(r.ptf),
                r.seconds_per_cloud,
                r.shapes_without_prediction
            ));
        }
        s
    }

    /// The share of points predicted sharp per bin of true distance (in units of d_max), one
    /// row per method: recall inside the band, false-positive rate outside.
    pub fn distance_table(&self) -> String {
        let mut s = String::from("| method |");
        let mut lo = 0.0;
        for e in DISTANCE_BINS {
            s.push_str(&if e.is_finite() { format!(" ({lo}, {e}] |") } else { format!(" > {lo} |") });
            lo = e;
        }
        s.push_str(&format!("\n|---|{}\n", "---:|".repeat(DISTANCE_BINS.len())));
        // The two reference rows use the true labels: their shares are 100 and 0 by definition.
        let rows = &self.rows[..self.rows.len().saturating_sub(2)];
        if let Some(first) = self.rows.first() {
            s.push_str(&format!(
                "| points (all methods) |{}\n",
                first.by_distance.points.map(|n| format!(" {n} |")).concat()
            ));
        }
        for r in rows {
            let c = r.by_distance;
            let cells: String = (0..DISTANCE_BINS.len())
                .map(|i| match c.points[i] {
                    0 => " – |".to_string(),
                    n => format!(" {:.1} |", 100.0 * c.predicted[i] as f64 / n as f64),
                })
                .collect();
            s.push_str(&format!("| {} |{cells}\n", r.method));
        }
        s
    }

    /// False positives on curves marked not sharp, one row per method (empty when no model has
    /// such a curve).
    pub fn smooth_table(&self) -> String {
        let rows = &self.rows[..self.rows.len().saturating_sub(2)];
        let Some(first) = rows.first() else { return String::new() };
        if first.smooth.near_smooth == 0 {
            return String::new();
        }
        let pct =
            |a: u64, b: u64| if b == 0 { "–".to_string() } else { format!("{:.1}", 100.0 * a as f64 / b as f64) };
        let mut s = format!(
            "| method | points outside the band within d_max of a non-sharp curve ({}): predicted sharp (%) | share of all false positives (%) |\n|---|---:|---:|\n",
            first.smooth.near_smooth
        );
        for r in rows {
            let c = r.smooth;
            s.push_str(&format!(
                "| {} | {} | {} |\n",
                r.method,
                pct(c.near_smooth_predicted, c.near_smooth),
                pct(c.near_smooth_predicted, c.false_positives)
            ));
        }
        s
    }

    /// Where each method's PtF comes from (×10⁻², means over shapes): its true positives before
    /// and after consolidation, and all its predictions but the far false positives.
    pub fn ptf_parts_table(&self) -> String {
        let opt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{:.2}", 100.0 * x));
        let mut s = format!(
            "| method | PtF | true positives, raw | true positives, consolidated | without predictions > {FAR_FALSE_POSITIVE} d_max |\n|---|---:|---:|---:|---:|\n"
        );
        for r in &self.rows[..self.rows.len().saturating_sub(2)] {
            let p = r.ptf_parts;
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                r.method,
                opt(r.ptf),
                opt(p.true_positives_raw),
                opt(p.true_positives),
                opt(p.without_far)
            ));
        }
        s
    }
}

/// Default Hausdorff tolerance for matching an extracted primitive to a true curve (normalised
/// frame).
pub const MATCH_TOLERANCE: f64 = 0.1;

/// How well extracted primitives reproduce a shape's true curves.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PrimitiveScore {
    /// Extracted primitives.
    pub extracted: usize,
    /// True curves.
    pub curves: usize,
    /// One-to-one matches under the tolerance.
    pub matched: usize,
    /// Mean angle (degrees) between matched segments and their true lines.
    pub direction_error_deg: Option<f64>,
    /// Mean centre distance of matched circles to their true circles.
    pub center_error: Option<f64>,
    /// Mean absolute radius error of matched circles.
    pub radius_error: Option<f64>,
}

impl PrimitiveScore {
    /// matched / extracted (`None` without primitives).
    pub fn precision(&self) -> Option<f64> {
        (self.extracted > 0).then(|| self.matched as f64 / self.extracted as f64)
    }

    /// matched / curves (`None` without curves).
    pub fn recall(&self) -> Option<f64> {
        (self.curves > 0).then(|| self.matched as f64 / self.curves as f64)
    }
}

/// Symmetric Hausdorff distance between a primitive and a true curve, from samples at `step`
/// (exact projection onto the curve in one direction).
fn hausdorff(prim: &crate::extract::Primitive, curve: &crate::geometry::curves::SharpCurve, step: f64) -> f64 {
    use crate::geometry::curves::V3;
    let ps: Vec<V3> = prim.sample(step).into_iter().map(|p| V3::new(p[0], p[1], p[2])).collect();
    let cs = curve.curve().sample(step);
    let a = ps.iter().map(|p| curve.closest(p).distance).fold(0.0, f64::max);
    let b = cs.iter().map(|c| ps.iter().map(|p| (p - c).norm()).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max);
    a.max(b)
}

/// Matches `prims` to `curves` one to one, greedily by Hausdorff distance under `tol`, and
/// measures the matched pairs' parameter errors.
pub fn score_primitives(
    prims: &[crate::extract::Primitive],
    curves: &[crate::geometry::curves::SharpCurve],
    tol: f64,
) -> PrimitiveScore {
    use crate::extract::Primitive;
    use crate::geometry::curves::SharpCurve;
    let step = tol / 5.0;
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in prims.iter().enumerate() {
        for (j, c) in curves.iter().enumerate() {
            // Cheap rejection: the primitive's first sample must be within tol of the curve.
            let first = p.sample(f64::INFINITY)[0];
            if c.closest(&crate::geometry::curves::V3::new(first[0], first[1], first[2])).distance > tol {
                continue;
            }
            let h = hausdorff(p, c, step);
            if h <= tol {
                pairs.push((h, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let (mut used_p, mut used_c) = (vec![false; prims.len()], vec![false; curves.len()]);
    let (mut dirs, mut centers, mut radii) = (Vec::new(), Vec::new(), Vec::new());
    let mut matched = 0;
    for (_, i, j) in pairs {
        if used_p[i] || used_c[j] {
            continue;
        }
        used_p[i] = true;
        used_c[j] = true;
        matched += 1;
        match (&prims[i], &curves[j]) {
            (Primitive::Segment { start, end }, SharpCurve::Segment(s)) => {
                let d = crate::geometry::curves::V3::new(end[0] - start[0], end[1] - start[1], end[2] - start[2])
                    .normalize();
                let t = (s.b - s.a).normalize();
                dirs.push(d.dot(&t).abs().min(1.0).acos().to_degrees());
            }
            (Primitive::Circle { center, radius, .. }, SharpCurve::Circle(c)) => {
                centers.push((crate::geometry::curves::V3::new(center[0], center[1], center[2]) - c.center).norm());
                radii.push((radius - c.radius).abs());
            }
            _ => {}
        }
    }
    let avg = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    PrimitiveScore {
        extracted: prims.len(),
        curves: curves.len(),
        matched,
        direction_error_deg: avg(&dirs),
        center_error: avg(&centers),
        radius_error: avg(&radii),
    }
}

/// One row of the extraction table: mean primitive precision and recall over shapes, and the
/// mean parameter errors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtractionRow {
    /// Where the points came from.
    pub source: String,
    /// Mean precision over shapes with primitives.
    pub precision: Option<f64>,
    /// Mean recall over shapes.
    pub recall: Option<f64>,
    /// Mean direction error over shapes that have one.
    pub direction_error_deg: Option<f64>,
    /// Mean centre error.
    pub center_error: Option<f64>,
    /// Mean radius error.
    pub radius_error: Option<f64>,
    /// Per-shape scores.
    pub shapes: Vec<PrimitiveScore>,
}

impl ExtractionRow {
    /// Aggregates per-shape scores.
    pub fn from_shapes(source: &str, shapes: Vec<PrimitiveScore>) -> Self {
        let avg = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        ExtractionRow {
            source: source.into(),
            precision: avg(shapes.iter().filter_map(|s| s.precision()).collect()),
            recall: avg(shapes.iter().filter_map(|s| s.recall()).collect()),
            direction_error_deg: avg(shapes.iter().filter_map(|s| s.direction_error_deg).collect()),
            center_error: avg(shapes.iter().filter_map(|s| s.center_error).collect()),
            radius_error: avg(shapes.iter().filter_map(|s| s.radius_error).collect()),
            shapes,
        }
    }
}

/// The paper's Figure 8 comparison as a table: primitives extracted from the true labels (points
/// not moved), from a detector's raw sharp points, from its consolidated ones, and from the true
/// labels with the true displacement.
pub fn extraction_table(rows: &[ExtractionRow]) -> String {
    let mut s = String::from(
        "| points | primitive precision | primitive recall | direction error (°) | centre error ×1e-2 | radius error ×1e-2 |\n|---|---:|---:|---:|---:|---:|\n",
    );
    let pct = |v: Option<f64>| v.map_or("–".into(), |x| format!("{:.1}", 100.0 * x));
    let deg = |v: Option<f64>| v.map_or("–".into(), |x| format!("{x:.2}"));
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.source,
            pct(r.precision),
            pct(r.recall),
            deg(r.direction_error_deg),
            pct(r.center_error),
            pct(r.radius_error)
        ));
    }
    s
}

/// Extraction scores of one prepared model for the four point sources of [`extraction_table`],
/// given a detection (labels and consolidated positions) of `p.points`.
pub fn extraction_scores(
    p: &Prepared,
    sharp: &[bool],
    consolidated: &[[f32; 3]],
    tol: f64,
    seed: u64,
) -> [PrimitiveScore; 4] {
    use crate::extract::{ExtractParams, extract};
    let pick = |pos: &[[f32; 3]], lab: &[bool]| -> Vec<[f32; 3]> {
        pos.iter().zip(lab).filter(|(_, s)| **s).map(|(q, _)| *q).collect()
    };
    let sources = [
        pick(&p.points, &p.truth.sharp),
        pick(&p.points, sharp),
        pick(consolidated, sharp),
        p.true_consolidated_sharp(),
    ];
    let params = ExtractParams { seed, ..Default::default() };
    sources.map(|pts| {
        let prims: Vec<_> = extract(&pts, 1.0, &params).primitives.into_iter().map(|e| e.primitive).collect();
        score_primitives(&prims, p.index.curves(), tol)
    })
}
