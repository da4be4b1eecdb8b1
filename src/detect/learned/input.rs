//! Host-side preparation of the network's input and the tiled, chunked inference that runs the
//! network on clouds of any size with bounded memory.
//!
//! Exactness of tiling: the descriptors of a tile's subsample points depend on the graph
//! neighbourhoods they reach through the layers (three hops of the kNN graph after one hop of the
//! context graph for the DGCNN backbone; none beyond the host-built patch for PCPNet). A tile is
//! run on the closure of its points under exactly those hops (the halo), with every graph
//! restricted to it, so the descriptors of the tile's own points are those of an untiled run.
//! Original points are then answered in chunks from the descriptors of all subsample points.

use std::collections::HashMap;

use burn::tensor::{Device, Int, Tensor, TensorData};
use nalgebra::{Matrix3, Vector3};

use super::graph::{Graph, R3_ALPHA, SubsampleIndex, expand, tiles, voxel_subsample_thinned};
use super::host::HostNet;
use super::network::{NetTensors, SfcNet};
use super::{Backbone, LearnedError, ModelConfig};
use crate::geometry::neighbors::morton_order;

/// The subsample and its graphs, on the host.
#[derive(Debug, Clone)]
pub struct SubsampleInput {
    /// Indices of the subsample points in the original cloud, in Morton order of their
    /// positions (so that a graph row's neighbours lie near each other in every per-point
    /// buffer the layers gather from).
    pub picked: Vec<usize>,
    /// Subsample positions in voxel units.
    pub sub: Vec<[f32; 3]>,
    /// kNN graph of the subsample.
    pub graph: Graph,
    /// Context graph (DGCNN backbone).
    pub ctx_graph: Graph,
    /// PCPNet patches (normalised offsets, `k_patch` per point) and radii.
    pub patches: Option<(Vec<[f32; 3]>, Vec<f32>)>,
    /// Local shape features, [`SHAPE_FEATURES`] per point, when the model uses them.
    pub features: Option<Vec<f32>>,
}

/// Builds the subsample and its graphs from points in the normalised frame.
///
/// # Errors
/// An empty cloud, a non-finite coordinate, or a bad configuration.
pub fn subsample_input(
    points: &[[f32; 3]],
    cfg: &ModelConfig,
) -> Result<(SubsampleInput, SubsampleIndex), LearnedError> {
    subsample_input_pass(points, cfg, 0)
}

/// As [`subsample_input`] on the subsample of test-time pass `pass`
/// (see [`super::graph::voxel_subsample_pass`]).
///
/// # Errors
/// As [`subsample_input`].
pub fn subsample_input_pass(
    points: &[[f32; 3]],
    cfg: &ModelConfig,
    pass: u32,
) -> Result<(SubsampleInput, SubsampleIndex), LearnedError> {
    subsample_input_thinned(points, cfg, pass, 1.0)
}

/// As [`subsample_input_pass`] on the subsample thinned to a fraction `keep` of the points
/// (see [`super::graph::voxel_subsample_thinned`]; `keep ≥ 1` does not thin).
///
/// # Errors
/// As [`subsample_input`], or `keep` not positive.
pub fn subsample_input_thinned(
    points: &[[f32; 3]],
    cfg: &ModelConfig,
    pass: u32,
    keep: f64,
) -> Result<(SubsampleInput, SubsampleIndex), LearnedError> {
    if points.is_empty() {
        return Err(LearnedError::Empty);
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(LearnedError::NonFinite(i));
    }
    let ascending = voxel_subsample_thinned(points, cfg.voxel, pass, keep)?;
    let chosen: Vec<[f32; 3]> = ascending.iter().map(|&i| points[i]).collect();
    subsample_input_of(&ascending, &chosen, cfg)
}

/// The subsample input of the points `chosen` (normalised frame, as the pass sees them), whose
/// indices in the cloud are `ascending` (in ascending order): the second half of
/// [`subsample_input_thinned`], for a caller that picked the subsample itself (a streamed
/// cloud's, [`super::stream`]).
///
/// # Errors
/// An empty subsample, or as [`subsample_input`].
pub(crate) fn subsample_input_of(
    ascending: &[usize],
    chosen: &[[f32; 3]],
    cfg: &ModelConfig,
) -> Result<(SubsampleInput, SubsampleIndex), LearnedError> {
    if chosen.is_empty() {
        return Err(LearnedError::Empty);
    }
    let inv = 1.0 / cfg.voxel;
    let scaled: Vec<[f32; 3]> = chosen.iter().map(|p| p.map(|c| c * inv)).collect();
    let order = morton_order(&scaled);
    let picked: Vec<usize> = order.iter().map(|&o| ascending[o as usize]).collect();
    let sub: Vec<[f32; 3]> = order.iter().map(|&o| scaled[o as usize]).collect();
    let index = SubsampleIndex::new(&sub)?;
    // The `k` graph is cut from the wider one the backbone needs anyway (`Graph::prefix`).
    let narrow = |wide: &Graph| if cfg.k <= wide.k { Ok(wide.prefix(cfg.k)) } else { index.graph(&sub, cfg.k) };
    let (graph, ctx_graph, patches) = match cfg.backbone {
        Backbone::Dgcnn => {
            let ctx = index.graph(&sub, cfg.k_ctx)?;
            (narrow(&ctx)?, ctx, None)
        }
        Backbone::PcpNet => {
            let pg = index.graph(&sub, cfg.k_patch)?;
            let p = patches(&sub, &pg, cfg.pca_align);
            (narrow(&pg)?, Graph { k: 1, idx: (0..sub.len() as u32).collect() }, Some(p))
        }
    };
    let features = cfg.widths.shape_features.then(|| shape_features(&sub, &[&graph, &ctx_graph]));
    Ok((SubsampleInput { picked, sub, graph, ctx_graph, patches, features }, index))
}

/// Shape features per subsample point and neighbourhood scale.
const FEATURES_PER_SCALE: usize = 8;

/// Length of a point's shape features: [`FEATURES_PER_SCALE`] for each of the two scales (the
/// EdgeConv graph's `k` and the context graph's `k_ctx` neighbours).
pub const SHAPE_FEATURES: usize = 2 * FEATURES_PER_SCALE;

/// Local shape features of every subsample point, from the covariance of each of its graph
/// neighbourhoods (`graphs`, one per scale): the outer product `n nᵀ` of the normal (the
/// eigenvector of the smallest eigenvalue; six entries, off-diagonal ones ×√2, so it is blind
/// to the normal's sign and its Frobenius distance between two points is a function of the
/// angle between their normals), and the smallest and middle eigenvalues over their sum, ×3
/// (surface variation and planarity, O(1)).
///
/// Why: the network's first layer sees positions only through linear functions of offsets and
/// a max, which resolves a crease's opening angle poorly; an earlier model found 40 % of the
/// points on 40–70° creases against 96 % on right angles (`benches/recall_by_curve.py`), while
/// the covariance detector, blind to the labels, finds 69 %. A feature depends only on its own
/// graph rows, so tiles (cut after the features are computed) get exact values.
pub fn shape_features(sub: &[[f32; 3]], graphs: &[&Graph]) -> Vec<f32> {
    use rayon::prelude::*;
    let mut out = vec![0f32; sub.len() * FEATURES_PER_SCALE * graphs.len()];
    out.par_chunks_mut(FEATURES_PER_SCALE * graphs.len()).enumerate().for_each(|(i, f)| {
        for (g, graph) in graphs.iter().enumerate() {
            let row = graph.row(i);
            let n = row.len().max(1) as f32;
            let mean = row.iter().fold(Vector3::zeros(), |a, &j| a + Vector3::from(sub[j as usize])) / n;
            let mut cov = Matrix3::zeros();
            for &j in row {
                let d = Vector3::from(sub[j as usize]) - mean;
                cov += d * d.transpose();
            }
            let eig = (cov / n).symmetric_eigen();
            let mut order = [0usize, 1, 2];
            order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
            let lam = order.map(|o| eig.eigenvalues[o].max(0.0));
            let sum = lam[0] + lam[1] + lam[2];
            let nv = eig.eigenvectors.column(order[0]);
            let r2 = std::f32::consts::SQRT_2;
            let o = &mut f[g * FEATURES_PER_SCALE..(g + 1) * FEATURES_PER_SCALE];
            o[..6].copy_from_slice(&[
                nv[0] * nv[0],
                nv[1] * nv[1],
                nv[2] * nv[2],
                r2 * nv[0] * nv[1],
                r2 * nv[0] * nv[2],
                r2 * nv[1] * nv[2],
            ]);
            if sum > 0.0 {
                o[6] = 3.0 * lam[0] / sum;
                o[7] = 3.0 * lam[1] / sum;
            }
        }
    });
    out
}

/// PCPNet patches: offsets from each point to its patch, divided by the patch radius, and
/// rotated into the patch's principal frame when `pca` is set (axes by decreasing variance,
/// each signed so that the offsets' sum projects positively, the third completing a
/// right-handed frame).
fn patches(sub: &[[f32; 3]], pg: &Graph, pca: bool) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut out = Vec::with_capacity(pg.idx.len());
    let mut radii = Vec::with_capacity(sub.len());
    for (i, p) in sub.iter().enumerate() {
        let offs: Vec<Vector3<f32>> = pg
            .row(i)
            .iter()
            .map(|&j| {
                let q = sub[j as usize];
                Vector3::new(q[0] - p[0], q[1] - p[1], q[2] - p[2])
            })
            .collect();
        let r = offs.iter().map(|o| o.norm()).fold(0.0f32, f32::max);
        let r = if r > 0.0 { r } else { 1.0 };
        let frame = if pca { principal_frame(&offs) } else { Matrix3::identity() };
        for o in &offs {
            let v = frame.transpose() * (o / r);
            out.push([v.x, v.y, v.z]);
        }
        radii.push(r);
    }
    (out, radii)
}

/// Columns: principal axes of `offs` (about their mean), signed as documented in [`patches`].
fn principal_frame(offs: &[Vector3<f32>]) -> Matrix3<f32> {
    let n = offs.len().max(1) as f32;
    let mean = offs.iter().fold(Vector3::zeros(), |a, o| a + o) / n;
    let mut cov = Matrix3::zeros();
    for o in offs {
        let d = o - mean;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let sum = offs.iter().fold(Vector3::zeros(), |a, o| a + o);
    let axis = |c: usize| {
        let e: Vector3<f32> = eig.eigenvectors.column(order[c]).into();
        if e.dot(&sum) < 0.0 { -e } else { e }
    };
    let e0 = axis(0);
    let e1 = axis(1);
    Matrix3::from_columns(&[e0, e1, e0.cross(&e1)])
}

/// Positions as a `[n, 3]` tensor.
pub fn positions_tensor(p: &[[f32; 3]], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(p.concat(), [p.len(), 3]), device)
}

/// Indices as an integer tensor.
pub fn index_tensor(idx: &[u32], device: &Device) -> Tensor<1, Int> {
    let v: Vec<i64> = idx.iter().map(|&i| i as i64).collect();
    Tensor::from_data(TensorData::new(v, [idx.len()]), device)
}

/// Floats as a `[n, 1]` tensor.
fn column_tensor(v: &[f32], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v.to_vec(), [v.len(), 1]), device)
}

impl SubsampleInput {
    /// The tensors of the whole subsample with `queries` (voxel units) and their graph.
    pub fn tensors(&self, queries: &[[f32; 3]], qgraph: &Graph, device: &Device) -> NetTensors {
        NetTensors {
            sub: positions_tensor(&self.sub, device),
            graph: index_tensor(&self.graph.idx, device),
            ctx_graph: index_tensor(&self.ctx_graph.idx, device),
            patches: self.patches.as_ref().map(|(o, r)| (positions_tensor(o, device), column_tensor(r, device))),
            features: self
                .features
                .as_ref()
                .map(|f| Tensor::from_data(TensorData::new(f.clone(), [self.sub.len(), SHAPE_FEATURES]), device)),
            queries: positions_tensor(queries, device),
            query_graph: index_tensor(&qgraph.idx, device),
        }
    }

    /// This input restricted to the subsample points `keep` (ascending), graphs renumbered.
    fn restrict(&self, keep: &[usize]) -> SubsampleInput {
        let remap: HashMap<u32, u32> = keep.iter().enumerate().map(|(n, &o)| (o as u32, n as u32)).collect();
        let patches = self.patches.as_ref().map(|(o, r)| {
            let kp = o.len() / r.len().max(1);
            (
                keep.iter().flat_map(|&i| o[i * kp..(i + 1) * kp].iter().copied()).collect(),
                keep.iter().map(|&i| r[i]).collect(),
            )
        });
        SubsampleInput {
            picked: keep.iter().map(|&i| self.picked[i]).collect(),
            sub: keep.iter().map(|&i| self.sub[i]).collect(),
            graph: self.graph.restrict(keep, &remap),
            ctx_graph: self.ctx_graph.restrict(keep, &remap),
            patches,
            features: self.features.as_ref().map(|f| {
                keep.iter().flat_map(|&i| f[i * SHAPE_FEATURES..(i + 1) * SHAPE_FEATURES].iter().copied()).collect()
            }),
        }
    }

    /// The subsample points whose descriptors the points marked in `need` depend on.
    fn halo(&self, need: &[bool], backbone: Backbone) -> Vec<bool> {
        match backbone {
            Backbone::Dgcnn => {
                let mut s = expand(&self.ctx_graph, need);
                for _ in 0..3 {
                    s = expand(&self.graph, &s);
                }
                s
            }
            Backbone::PcpNet => need.to_vec(),
        }
    }
}

/// Per-point results of the network, in the normalised frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RawOutput {
    /// Sharp logits.
    pub logits: Vec<f32>,
    /// Displacements (normalised units).
    pub displacement: Vec<[f32; 3]>,
    /// Size of the subsample the layers ran on.
    pub subsample: usize,
    /// Number of tiles.
    pub tiles: usize,
}

/// Float tensor to a host vector.
pub fn to_vec(t: Tensor<2>) -> Result<Vec<f32>, LearnedError> {
    t.into_data().try_to_vec::<f32>().map_err(|e| LearnedError::Backend(format!("{e:?}")))
}

/// Runs `net` on `points` (normalised frame) `passes` times, each on another subsample (see
/// [`super::graph::voxel_subsample_pass`]), and averages the logits and displacements: a
/// test-time ensemble that trades time (`passes`×) for less dependence on which points
/// represent each voxel. One pass is the plain network.
///
/// # Errors
/// Empty or non-finite input, zero passes, or a backend failure.
pub fn infer(
    net: &SfcNet,
    cfg: &ModelConfig,
    points: &[[f32; 3]],
    tile_points: usize,
    passes: usize,
    device: &Device,
) -> Result<RawOutput, LearnedError> {
    infer_thinned(net, cfg, points, tile_points, passes, 1.0, device)
}

/// As [`infer`], each pass on the subsample thinned to a fraction `keep` of the points (see
/// [`super::graph::voxel_subsample_thinned`]); every point is still answered.
///
/// # Errors
/// As [`infer`], or `keep` not positive.
pub fn infer_thinned(
    net: &SfcNet,
    cfg: &ModelConfig,
    points: &[[f32; 3]],
    tile_points: usize,
    passes: usize,
    keep: f64,
    device: &Device,
) -> Result<RawOutput, LearnedError> {
    if passes == 0 {
        return Err(LearnedError::Config("at least one test-time pass is needed".into()));
    }
    let run = |pass: usize| infer_pass(net, cfg, points, tile_points, pass as u32, keep, device);
    // One pass keeps only about one of the two cores busy (small tensors, host-side graphs), so
    // the passes of a cloud of moderate size run side by side; a larger cloud's run one after
    // another, each added as it ends, so that peak memory stays one pass's. Either way they are
    // summed in pass order, so the answer is the same.
    let mut out = if passes > 1 && points.len() <= PARALLEL_PASSES_MAX_POINTS {
        use rayon::prelude::*;
        let all: Vec<RawOutput> = (0..passes).into_par_iter().map(run).collect::<Result<_, _>>()?;
        let mut all = all.into_iter();
        let mut out = all.next().ok_or_else(|| LearnedError::Config("no test-time pass ran".into()))?;
        all.for_each(|m| add_pass(&mut out, &m));
        out
    } else {
        let mut out = run(0)?;
        for pass in 1..passes {
            add_pass(&mut out, &run(pass)?);
        }
        out
    };
    average_passes(&mut out, passes);
    Ok(out)
}

/// Divides the sum of `passes` passes' logits and displacements by their number.
pub(crate) fn average_passes(out: &mut RawOutput, passes: usize) {
    if passes > 1 {
        let inv = 1.0 / passes as f32;
        out.logits.iter_mut().for_each(|l| *l *= inv);
        out.displacement.iter_mut().for_each(|d| *d = d.map(|c| c * inv));
    }
}

/// Adds pass `more`'s logits and displacements to `out`'s.
pub(crate) fn add_pass(out: &mut RawOutput, more: &RawOutput) {
    for (a, b) in out.logits.iter_mut().zip(&more.logits) {
        *a += b;
    }
    for (a, b) in out.displacement.iter_mut().zip(&more.displacement) {
        for c in 0..3 {
            a[c] += b[c];
        }
    }
    out.tiles += more.tiles;
}

/// One pass of [`infer_thinned`]: descriptors tile by tile (at most `tile_points` subsample
/// points per tile before the halo), on the subsample thinned to a fraction `keep` of the
/// points (1: not thinned), then the query layer and heads chunk by chunk.
///
/// # Errors
/// As [`infer_thinned`].
pub fn infer_pass(
    net: &SfcNet,
    cfg: &ModelConfig,
    points: &[[f32; 3]],
    tile_points: usize,
    pass: u32,
    keep: f64,
    device: &Device,
) -> Result<RawOutput, LearnedError> {
    // The pass's turned copy of the cloud lives only while its subsample is picked.
    let model = {
        let rotated: Vec<[f32; 3]>;
        let view = if pass == 0 {
            points
        } else {
            let rot = pass_rotation(pass);
            rotated = points.iter().map(|p| rotate(&rot, p)).collect();
            &rotated
        };
        let (input, index) = subsample_input_thinned(view, cfg, pass, keep)?;
        PassModel::new(net, cfg, &input, index, tile_points, pass, device)?
    };
    let (logits, displacement) = model.answer(points)?;
    Ok(RawOutput { logits, displacement, subsample: model.subsample, tiles: model.tiles })
}

/// One test-time pass, ready to answer points: its turned view, the subsample's index and every
/// subsample point's query-layer values. Built once per pass from the pass's subsample; any
/// number of points can then be answered, in any grouping, with the same answer per point
/// (each point's answer depends only on its own neighbours in the subsample).
pub(crate) struct PassModel<'a> {
    net: &'a SfcNet,
    cfg: &'a ModelConfig,
    device: &'a Device,
    pass: u32,
    rot: Matrix3<f32>,
    index: SubsampleIndex,
    host: Option<HostNet>,
    /// Query-layer values of the subsample points, `width` per point.
    bvals: Vec<f32>,
    /// The same as a tensor, for burn's query pass.
    b: Option<Tensor<2>>,
    /// Subsample size.
    pub(crate) subsample: usize,
    /// Tiles the descriptors were computed in.
    pub(crate) tiles: usize,
}

impl<'a> PassModel<'a> {
    /// Descriptors of `input` (pass `pass`'s subsample, indexed by `index`), tile by tile.
    ///
    /// # Errors
    /// A backend failure.
    pub(crate) fn new(
        net: &'a SfcNet,
        cfg: &'a ModelConfig,
        input: &SubsampleInput,
        index: SubsampleIndex,
        tile_points: usize,
        pass: u32,
        device: &'a Device,
    ) -> Result<PassModel<'a>, LearnedError> {
        let m = input.sub.len();
        // The host pass where it covers the network (`super::host`), burn's otherwise.
        let host = HostNet::new(net);
        let width = host.as_ref().map_or_else(|| net.query_width(), HostNet::query_width);
        let parts = tiles(&input.sub, tile_points);
        let values = |part: &SubsampleInput| -> Result<Vec<f32>, LearnedError> {
            if let Some(h) = &host {
                return Ok(h.query_values(&h.descriptors(part), &part.sub));
            }
            let empty = Graph { k: 1, idx: Vec::new() };
            let t = part.tensors(&[], &empty, device);
            let desc = net.descriptors(&t, cfg.k, cfg.k_ctx, cfg.k_patch);
            to_vec(net.query_values(desc, t.sub))
        };
        let bvals = if parts.len() == 1 {
            values(input)?
        } else {
            let mut bvals = vec![0f32; m * width];
            for tile in &parts {
                let mut need = vec![false; m];
                for &i in tile {
                    need[i] = true;
                }
                let keep: Vec<usize> =
                    input.halo(&need, cfg.backbone).iter().enumerate().filter(|(_, s)| **s).map(|(i, _)| i).collect();
                let pos: HashMap<usize, usize> = keep.iter().enumerate().map(|(n, &o)| (o, n)).collect();
                let b = values(&input.restrict(&keep))?;
                for &orig in tile {
                    let local = pos[&orig];
                    bvals[orig * width..(orig + 1) * width].copy_from_slice(&b[local * width..(local + 1) * width]);
                }
            }
            bvals
        };
        let b = host.is_none().then(|| Tensor::<2>::from_data(TensorData::new(bvals.clone(), [m, width]), device));
        Ok(PassModel {
            net,
            cfg,
            device,
            pass,
            rot: pass_rotation(pass),
            index,
            host,
            bvals,
            b,
            subsample: m,
            tiles: parts.len(),
        })
    }

    /// Logits and displacements (normalised frame, turned back from the pass's view) of
    /// `points` (normalised frame).
    ///
    /// # Errors
    /// A non-finite point, or a backend failure.
    pub(crate) fn answer(&self, points: &[[f32; 3]]) -> Result<(Vec<f32>, Vec<[f32; 3]>), LearnedError> {
        let cfg = self.cfg;
        let rotated: Vec<[f32; 3]>;
        let view = if self.pass == 0 {
            points
        } else {
            rotated = points.iter().map(|p| rotate(&self.rot, p)).collect();
            &rotated
        };
        let inv = 1.0 / cfg.voxel;
        let mut logits = vec![0f32; points.len()];
        let mut displacement = vec![[0f32; 3]; points.len()];
        // Query planes make the query layer's tensors per edge (`k_query` rows per point).
        let chunk_len = if cfg.widths.query_planes > 0 { QUERY_CHUNK / 4 } else { QUERY_CHUNK };
        // Points are answered in Morton order, so that a chunk's neighbour rows are gathered
        // from nearby memory; each result goes back to its point's place.
        for chunk in morton_order(view).chunks(chunk_len) {
            let mut q: Vec<[f32; 3]> = chunk.iter().map(|&i| view[i as usize].map(|c| c * inv)).collect();
            // A short chunk is padded with copies of its last point (their answers are dropped
            // by the zips below): gemm sums small products in another order than large ones,
            // so a point would otherwise get another answer in a short chunk than in a long
            // one, and a streamed cloud's answer would depend on how it was cut.
            if let Some(&last) = q.last() {
                q.resize(q.len().max(MIN_QUERY_ROWS), last);
            }
            let qg = self.index.graph(&q, cfg.k_query)?;
            let (l, d) = match (&self.host, &self.b) {
                (Some(h), _) => h.answer(&self.bvals, &q, &qg),
                (None, Some(b)) => {
                    let (l, d) = self.net.answer(
                        b.clone(),
                        positions_tensor(&q, self.device),
                        index_tensor(&qg.idx, self.device),
                        cfg.k_query,
                    );
                    (
                        l.into_data().try_to_vec::<f32>().map_err(|e| LearnedError::Backend(format!("{e:?}")))?,
                        to_vec(d)?,
                    )
                }
                (None, None) => return Err(LearnedError::Backend("burn's query pass has no subsample tensor".into())),
            };
            for (&i, l) in chunk.iter().zip(l) {
                logits[i as usize] = l;
            }
            if cfg.displacement {
                for (&i, v) in chunk.iter().zip(d.chunks_exact(3)) {
                    displacement[i as usize] = [v[0] * cfg.voxel, v[1] * cfg.voxel, v[2] * cfg.voxel];
                }
            }
        }
        if self.pass != 0 {
            let back = self.rot.transpose();
            displacement.iter_mut().for_each(|d| *d = rotate(&back, d));
        }
        Ok((logits, displacement))
    }
}

/// Rotation of test-time pass `pass` about the normalised frame's origin: the identity for pass
/// 0, else a quaternion from Shoemake's uniform map of a low-discrepancy point (the R3
/// sequence, started half a period from the grid offsets'), so the passes' orientations spread
/// evenly over SO(3). The network is not rotation invariant; the generator trains it on
/// randomly rotated parts, so every orientation is a valid view of the same cloud, and its
/// errors differ between orientations more than between grid shifts alone.
pub fn pass_rotation(pass: u32) -> Matrix3<f32> {
    if pass == 0 {
        return Matrix3::identity();
    }
    let u = R3_ALPHA.map(|a| (0.5 + pass as f64 * a).fract());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u[0]).sqrt(), u[0].sqrt());
    let q = nalgebra::Quaternion::new(
        b * (tau * u[2]).cos(),
        a * (tau * u[1]).sin(),
        a * (tau * u[1]).cos(),
        b * (tau * u[2]).sin(),
    );
    nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner().cast::<f32>()
}

/// `r · p`.
pub(crate) fn rotate(r: &Matrix3<f32>, p: &[f32; 3]) -> [f32; 3] {
    let v = r * Vector3::new(p[0], p[1], p[2]);
    [v.x, v.y, v.z]
}

/// Largest cloud whose test-time passes run side by side ([`infer_thinned`]); above it they run
/// one after another, so that peak memory is one pass's (a 1M-point pass peaks near 70 MiB).
pub const PARALLEL_PASSES_MAX_POINTS: usize = 2_000_000;

/// Fewest rows of a query chunk: `gemm` (gemm-common 0.19) takes a small-matrix kernel, with
/// another order of summation, for products of at most 16 × 16 outputs, and a one-row product
/// is a matrix-vector one; at 257 rows every layer of the query pass, the one-output logit
/// layer included, takes the paths where each row's sums are the same whatever the other rows.
const MIN_QUERY_ROWS: usize = 257;

/// Original points answered per pass of the query layer (bounds memory to
/// `QUERY_CHUNK · k_query · query width` floats).
const QUERY_CHUNK: usize = 32_768;
