//! The C++ API, through `cxx`: detection with every option, consolidation, extraction, the
//! crease graph and the reconstruction hand-off. Results are owned by `rust::Box` (freed by their destructors) and
//! errors are thrown as `rust::Error` carrying the library's message. The PCL filters are built
//! on it. `sfcnet::rs::default_config()` is every interface's default
//! ([`DetectorConfig::default`]: the learned method with the embedded model). C++ code includes
//! `sfcnet/sfcnet.hpp`, which includes the generated `sfcnet/src/frontends/cxx_bridge.rs.h` (both
//! installed by the CMake package).

use std::path::PathBuf;

use crate::Error;
use crate::detect::{ConfigError, DetectorConfig, Features, Method, ModelSource, Thinning, detect_cloud};
use crate::extract::{ExtractParams, Primitive as Prim, extract_features};
use crate::handoff::{DEFAULT_NORMAL_K, DEFAULT_SEED, SharpPoints, handoff_cloud};

#[cxx::bridge(namespace = "sfcnet::rs")]
mod bridge {
    /// Detection options, as the library's `DetectorConfig`.
    #[derive(Debug, Clone)]
    struct Config {
        /// 0: classic, 1: learned.
        method: u32,
        /// Learned: a model file; empty for the model embedded in the library.
        model: String,
        /// Classic: neighbours per point (≥ 3).
        k: u32,
        /// A fixed threshold (learned: probability in (0,1); classic: score in [0,1]);
        /// negative: the model's own, or the classic adaptive rule.
        threshold: f32,
        /// Classic, adaptive rule: the lowest threshold.
        adaptive_floor: f32,
        /// Classic, adaptive rule: robust standard deviations above the median.
        adaptive_spread: f32,
        /// Learned: test-time passes (1 to 16).
        passes: u32,
        /// Learned: thinning of dense clouds (-1: the model's training size, 0: none, N points).
        thin: i64,
        /// Learned: the band refinement of the labels.
        refine: bool,
        /// Points with a NaN or infinite coordinate are skipped (smooth, not moved; dropped from
        /// the hand-off), as PCL users expect of organised clouds and as the readers skip them
        /// (the default); false: such a point is an error.
        skip_non_finite: bool,
    }

    /// Extraction options; lengths in input units, negative ones derived from the points.
    #[derive(Debug, Clone, Copy)]
    struct ExtractConfig {
        /// Inlier distance (negative: derived from the point spacing and crease band).
        threshold: f32,
        /// Largest gap inside one primitive (negative: derived).
        gap: f32,
        /// Fewest points of a primitive.
        min_inliers: usize,
        /// Seed of the RANSAC sampling.
        seed: u64,
    }

    /// One extracted primitive in input coordinates (fields of the other kind are zero).
    #[derive(Debug, Clone, Copy)]
    struct Primitive {
        /// 0: a segment from `start` to `end`; 1: a circle or arc.
        kind: u32,
        /// Segment start.
        start: [f64; 3],
        /// Segment end.
        end: [f64; 3],
        /// Circle centre.
        center: [f64; 3],
        /// Circle plane normal (unit).
        normal: [f64; 3],
        /// Direction of angle 0 (unit).
        x_axis: [f64; 3],
        /// Circle radius.
        radius: f64,
        /// First angle (radians, from `x_axis` towards `normal × x_axis`).
        start_angle: f64,
        /// Last angle (radians).
        end_angle: f64,
        /// A full circle.
        closed: bool,
        /// Number of inlier points.
        inliers: usize,
        /// Root-mean-square distance of the inliers (input units).
        rms: f64,
    }

    /// One crease-graph curve in brief, in input coordinates (the full parameters are in the
    /// graph's JSON).
    #[derive(Debug, Clone, Copy)]
    struct GraphCurve {
        /// 0: segment, 1: arc, 2: circle, 3: ellipse or elliptic arc, 4: cubic B-spline.
        kind: u32,
        /// The point at its start (a corner's position when it starts at one).
        start: [f64; 3],
        /// The point at its end.
        end: [f64; 3],
        /// The corner at its start, -1 for none.
        start_corner: i64,
        /// The corner at its end, -1 for none.
        end_corner: i64,
        /// Number of inlier points.
        inliers: usize,
        /// Root-mean-square distance of the inliers (input units).
        rms: f64,
    }

    extern "Rust" {
        /// The result of one detection.
        type Detection;
        /// The crease graph of one cloud.
        type CreaseGraph;
        /// Primitives extracted from one cloud.
        type Primitives;
        /// A reconstruction hand-off cloud.
        type Handoff;

        /// Every interface's default detection options.
        fn default_config() -> Config;
        /// The default extraction options.
        fn default_extract_config() -> ExtractConfig;

        /// Detects sharp features in packed `x y z` floats (length a multiple of 3).
        fn detect(xyz: &[f32], config: &Config) -> Result<Box<Detection>>;
        /// Number of points.
        fn size(self: &Detection) -> usize;
        /// Number of sharp points.
        fn sharp_count(self: &Detection) -> usize;
        /// 1 for sharp, 0 for smooth, one per point.
        fn labels(self: &Detection) -> &[u8];
        /// Sharpness scores in [0,1].
        fn scores(self: &Detection) -> &[f32];
        /// Displacements onto the crease (input units; zero for smooth points), packed `x y z`.
        fn displacements(self: &Detection) -> &[f32];
        /// Consolidated positions, packed `x y z`.
        fn consolidated(self: &Detection) -> &[f32];

        /// Detects, consolidates and fits segments and circles/arcs to the sharp points.
        fn extract(xyz: &[f32], config: &Config, options: &ExtractConfig) -> Result<Box<Primitives>>;
        /// The primitives, in the order found.
        fn primitives(self: &Primitives) -> &[Primitive];
        /// Per input point, the index of its primitive or -1.
        fn assignment(self: &Primitives) -> &[i64];

        /// Detects, consolidates and builds the crease graph (as `sfcnet graph`).
        fn crease_graph(xyz: &[f32], config: &Config) -> Result<Box<CreaseGraph>>;
        /// The curves.
        fn curves(self: &CreaseGraph) -> &[GraphCurve];
        /// Corner positions, packed `x y z` (input coordinates).
        fn corner_positions(self: &CreaseGraph) -> &[f64];
        /// Per input point, the index of its curve or -1.
        fn assignment(self: &CreaseGraph) -> &[i64];
        /// The `sfcnet-crease-graph` JSON document (docs/crease-graph.md).
        fn json(self: &CreaseGraph) -> &str;

        /// The reconstruction hand-off: sharp points moved onto their creases, farthest-point
        /// subsampled to `n_points` (0: all), normals by PCA oriented over the whole cloud.
        fn handoff(xyz: &[f32], config: &Config, n_points: usize) -> Result<Box<Handoff>>;
        /// Number of points.
        fn size(self: &Handoff) -> usize;
        /// Positions, packed `x y z`.
        fn positions(self: &Handoff) -> &[f32];
        /// Unit normals, packed `x y z`.
        fn normals(self: &Handoff) -> &[f32];
        /// 1 for sharp, 0 for smooth, one per point.
        fn sharp(self: &Handoff) -> &[u8];

        /// Reads the cloud in `input` (PLY, PCD, XYZ, OBJ, LAS/LAZ, E57), detects and writes the
        /// annotated cloud to `output` (format by extension), as `sfcnet detect` does (a large
        /// LAS/LAZ file streamed in bounded memory included); returns the number of sharp points.
        fn detect_file(input: &str, output: &str, config: &Config) -> Result<usize>;

        /// The library version.
        fn version() -> &'static str;
    }
}

use bridge::{Config, ExtractConfig, GraphCurve, Primitive};

/// The result of one detection, owned by C++ through `rust::Box`.
pub struct Detection {
    labels: Vec<u8>,
    scores: Vec<f32>,
    displacements: Vec<f32>,
    consolidated: Vec<f32>,
}

/// Extracted primitives, owned by C++ through `rust::Box`.
pub struct Primitives {
    items: Vec<Primitive>,
    assignment: Vec<i64>,
}

/// A crease graph, owned by C++ through `rust::Box`.
pub struct CreaseGraph {
    curves: Vec<GraphCurve>,
    corners: Vec<f64>,
    assignment: Vec<i64>,
    json: String,
}

/// A hand-off cloud, owned by C++ through `rust::Box`.
pub struct Handoff {
    positions: Vec<f32>,
    normals: Vec<f32>,
    sharp: Vec<u8>,
}

fn default_config() -> Config {
    let d = DetectorConfig::default();
    Config {
        method: u32::from(d.method == Method::Learned),
        model: match &d.model {
            ModelSource::Embedded => String::new(),
            ModelSource::File(p) => p.display().to_string(),
        },
        k: d.k as u32,
        threshold: d.threshold.unwrap_or(-1.0),
        adaptive_floor: d.adaptive_floor,
        adaptive_spread: d.adaptive_spread,
        passes: d.passes as u32,
        thin: d.thinning.to_signed(),
        refine: d.refine,
        skip_non_finite: true,
    }
}

fn default_extract_config() -> ExtractConfig {
    let d = ExtractParams::default();
    ExtractConfig {
        threshold: d.threshold.unwrap_or(-1.0),
        gap: d.gap.unwrap_or(-1.0),
        min_inliers: d.min_inliers,
        seed: d.seed,
    }
}

fn config_of(c: &Config) -> Result<DetectorConfig, Error> {
    let method = match c.method {
        0 => Method::Classic,
        1 => Method::Learned,
        m => return Err(argument("config.method", format!("unknown method {m} (known: 0 = classic, 1 = learned)"))),
    };
    Ok(DetectorConfig {
        method,
        model: if c.model.is_empty() { ModelSource::Embedded } else { ModelSource::File(PathBuf::from(&c.model)) },
        k: c.k as usize,
        passes: c.passes as usize,
        thinning: Thinning::from_signed(c.thin),
        refine: c.refine,
        adaptive_floor: c.adaptive_floor,
        adaptive_spread: c.adaptive_spread,
        ..DetectorConfig::default()
    }
    .with_signed_threshold(c.threshold as f64))
}

/// Packed floats as points, and the indices of the finite ones (all of them, or an error naming
/// the first that is not, unless `skip_non_finite`).
fn points_of(xyz: &[f32], c: &Config) -> Result<(Vec<[f32; 3]>, Vec<usize>), Error> {
    if !xyz.len().is_multiple_of(3) {
        return Err(argument("xyz", format!("{} floats, not a multiple of 3", xyz.len())));
    }
    if xyz.is_empty() {
        return Err(argument("xyz", "empty: the cloud has no points"));
    }
    let all: Vec<[f32; 3]> = xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let finite: Vec<usize> = (0..all.len()).filter(|&i| all[i].iter().all(|c| c.is_finite())).collect();
    if finite.len() < all.len() && !c.skip_non_finite {
        let first = (0..all.len()).find(|i| finite.binary_search(i).is_err()).unwrap_or(0);
        return Err(argument("xyz", format!("point {first} has a NaN or infinite coordinate")));
    }
    if finite.is_empty() {
        return Err(argument("xyz", "no point has finite coordinates"));
    }
    Ok((all, finite))
}

/// The input's points, the indices of its finite ones, and the features of those.
struct Detected {
    all: Vec<[f32; 3]>,
    finite: Vec<usize>,
    features: Features,
}

/// The configured detector, with errors named as the bridge's options.
fn detector_of(c: &Config) -> Result<Box<dyn crate::detect::Detector>, Error> {
    config_of(c)?.build().map_err(|e| match e {
        ConfigError::Invalid { name, reason } => argument(&format!("config.{name}"), reason),
        e => e.into(),
    })
}

/// An input or option of the bridge that is wrong, named as C++ callers write it.
fn argument(name: &str, reason: impl Into<String>) -> Error {
    Error::Argument { name: name.into(), reason: reason.into() }
}

fn detect_file(input: &str, output: &str, config: &Config) -> Result<usize, Error> {
    let det = detector_of(config)?;
    Ok(crate::output::detect_file(input.as_ref(), output.as_ref(), det.as_ref(), Default::default())?)
}

/// Checks the input and runs the configured detector on its finite points.
fn detected(xyz: &[f32], c: &Config) -> Result<Detected, Error> {
    let (all, finite) = points_of(xyz, c)?;
    let pts: Vec<[f32; 3]> = finite.iter().map(|&i| all[i]).collect();
    let det = detector_of(c)?;
    let features = detect_cloud(&pts, det.as_ref())?;
    Ok(Detected { all, finite, features })
}

fn detect(xyz: &[f32], config: &Config) -> Result<Box<Detection>, Error> {
    let Detected { all, finite, features: f } = detected(xyz, config)?;
    let n = all.len();
    let mut d = Detection {
        labels: vec![0; n],
        scores: vec![0.0; n],
        displacements: vec![0.0; 3 * n],
        consolidated: xyz.to_vec(),
    };
    for (j, &i) in finite.iter().enumerate() {
        d.labels[i] = u8::from(f.detection.sharp[j]);
        d.scores[i] = f.detection.score[j];
        d.displacements[3 * i..3 * i + 3].copy_from_slice(&f.detection.displacement[j]);
        d.consolidated[3 * i..3 * i + 3].copy_from_slice(&f.consolidated[j]);
    }
    Ok(Box::new(d))
}

fn extract(xyz: &[f32], config: &Config, options: &ExtractConfig) -> Result<Box<Primitives>, Error> {
    let Detected { all, finite, features: f } = detected(xyz, config)?;
    let length = |v: f32| (v >= 0.0).then_some(v);
    let params = ExtractParams {
        threshold: length(options.threshold),
        gap: length(options.gap),
        min_inliers: options.min_inliers,
        seed: options.seed,
        ..ExtractParams::default()
    };
    let ex = extract_features(&f, &params);
    let mut assignment = vec![-1i64; all.len()];
    for (j, id) in ex.assignment.iter().enumerate() {
        if let Some(id) = id {
            assignment[finite[j]] = *id as i64;
        }
    }
    let items = ex
        .primitives
        .iter()
        .map(|e| {
            let mut q = Primitive {
                kind: 0,
                start: [0.0; 3],
                end: [0.0; 3],
                center: [0.0; 3],
                normal: [0.0; 3],
                x_axis: [0.0; 3],
                radius: 0.0,
                start_angle: 0.0,
                end_angle: 0.0,
                closed: false,
                inliers: e.inliers.len(),
                rms: e.rms,
            };
            match e.primitive {
                Prim::Segment { start, end } => (q.start, q.end) = (start, end),
                Prim::Circle { center, normal, x_axis, radius, start_angle, end_angle, closed } => {
                    q.kind = 1;
                    (q.center, q.normal, q.x_axis, q.radius) = (center, normal, x_axis, radius);
                    (q.start_angle, q.end_angle, q.closed) = (start_angle, end_angle, closed);
                }
            }
            q
        })
        .collect();
    Ok(Box::new(Primitives { items, assignment }))
}

fn crease_graph(xyz: &[f32], config: &Config) -> Result<Box<CreaseGraph>, Error> {
    let Detected { all, finite, features: f } = detected(xyz, config)?;
    let g = crate::extract::graph::graph_features(&f, &crate::extract::graph::GraphParams::default())
        .reindexed(&finite, all.len());
    let (brief, corners, assignment, json) = g.brief();
    let curves = brief
        .iter()
        .map(|c| GraphCurve {
            kind: c.kind as u32,
            start: c.start,
            end: c.end,
            start_corner: c.ends[0],
            end_corner: c.ends[1],
            inliers: c.inliers,
            rms: c.rms,
        })
        .collect();
    Ok(Box::new(CreaseGraph { curves, corners: corners.into_iter().flatten().collect(), assignment, json }))
}

fn handoff(xyz: &[f32], config: &Config, n_points: usize) -> Result<Box<Handoff>, Error> {
    let Detected { all, finite, features: f } = detected(xyz, config)?;
    let pts: Vec<[f32; 3]> = finite.iter().map(|&i| all[i]).collect();
    let cloud = crate::PointCloud::try_new(pts)?;
    let h = handoff_cloud(
        &cloud,
        &f,
        SharpPoints::Replace,
        (n_points > 0).then_some(n_points),
        DEFAULT_NORMAL_K,
        DEFAULT_SEED,
    )?;
    let sharp = h.attribute("sharp").map(|a| a.to_f64().iter().map(|&v| v as u8).collect()).unwrap_or_default();
    Ok(Box::new(Handoff {
        positions: h.positions().iter().flatten().copied().collect(),
        normals: h.normals().map(|n| n.iter().flatten().copied().collect()).unwrap_or_default(),
        sharp,
    }))
}

impl Detection {
    fn size(&self) -> usize {
        self.labels.len()
    }

    fn sharp_count(&self) -> usize {
        self.labels.iter().filter(|&&l| l == 1).count()
    }

    fn labels(&self) -> &[u8] {
        &self.labels
    }

    fn scores(&self) -> &[f32] {
        &self.scores
    }

    fn displacements(&self) -> &[f32] {
        &self.displacements
    }

    fn consolidated(&self) -> &[f32] {
        &self.consolidated
    }
}

impl Primitives {
    fn primitives(&self) -> &[Primitive] {
        &self.items
    }

    fn assignment(&self) -> &[i64] {
        &self.assignment
    }
}

impl CreaseGraph {
    fn curves(&self) -> &[GraphCurve] {
        &self.curves
    }

    fn corner_positions(&self) -> &[f64] {
        &self.corners
    }

    fn assignment(&self) -> &[i64] {
        &self.assignment
    }

    fn json(&self) -> &str {
        &self.json
    }
}

impl Handoff {
    fn size(&self) -> usize {
        self.positions.len() / 3
    }

    fn positions(&self) -> &[f32] {
        &self.positions
    }

    fn normals(&self) -> &[f32] {
        &self.normals
    }

    fn sharp(&self) -> &[u8] {
        &self.sharp
    }
}

fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
