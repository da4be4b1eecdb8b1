//! The network, on `burn`: the DGCNN-style and PCPNet-style backbones, the query layer that
//! answers every original point from the subsample, and the two heads.
//!
//! ## The factorised EdgeConv
//! An EdgeConv whose edge function is linear in `[f_i, f_j − f_i, x_j − x_i]` (equivalently in
//! `[f_i, f_j, x_j − x_i]`: `W_a f_i + W_b f_j + W_p (x_j − x_i) + b`) is
//! `e_ij = A_i + B_j` with `A = W_a f + b − W_p x` and `B = W_b f + W_p x` computed once per point
//! (two `N × C` matrix products, no `N·k × C` one). Because `max_j (A_i + B_j) = A_i + max_j B_j`
//! channel by channel, the layer costs one gather-max of `B` over the k-d-tree graph. The
//! normalisation and the activation come after the max (`σ(LN(A_i + max_j B_j))`): a monotone
//! activation commutes with the max, and a normalisation over channels is applied per point once
//! rather than per edge. [`EdgeConv::forward_naive`] computes the same layer edge by edge; a test
//! checks that both agree, and `sfcnet bench` times both.
//!
//! ## No cloud-wide global feature
//! DGCNN concatenates a max over the whole cloud. That makes a point's answer depend on what else
//! is in the cloud (and on how a large cloud is tiled), and it carries the part's identity rather
//! than local geometry. We replace it by a *context* feature: a max over the `k_ctx` nearest
//! subsample points of a projection of the concatenated layer outputs — wide (several voxel
//! spacings), still local, so tiling with a halo gives exactly the untiled answer.
//!
//! ## Query planes
//! The query layer answers an original point `q` from its `k_query` nearest subsample points
//! `j` as `σ(LN(max_j (W_f d_j + W_p (x_j − x_q))))`. Factorised, the argmax over `j` does not
//! depend on where `q` lies, and `q`'s offset enters only along the fixed directions of `W_p`'s
//! columns, so the heads must work out from a fixed linear embedding how far `q` is from a
//! crease whose direction the descriptors encode: a product of the two, which an MLP only
//! approximates. The label band's border lies within about a voxel of the crease (d_max 0.03,
//! the voxel 0.03–0.045), so this is where the classifier errs. With [`Widths::query_planes`]
//! `P > 0`, each subsample point also proposes `P` planes (normals `n_jk` and offsets `o_jk`)
//! and `R = 4P` plane channels `C_j`, all linear in its descriptor, and the query layer adds
//! `M max_j (C_j + U |n_j · (x_q − x_j) + o_j|)` before its normalisation: distances of `q` to
//! planes the descriptor chose (e.g. the two through its crease), and a max whose argmax now
//! depends on where `q` lies. That max is over a per-edge `n · k_query × R` tensor
//! ([`group_max`]); it is kept to `R` channels beside the factorised `query` ones because a
//! per-edge tensor of the query layer's full width (the first version) cost 2.7× the training
//! step (`sfcnet bench`, the architecture rows, on a loaded machine, against 1.25× for this one
//! there and 1.6× on a quiet one) for a gain at the
//! ablation budget hardly larger (validation F1 0.790 against 0.787, from 0.771 without
//! planes; `docs/learned-design.md`, "Resolution and width"). Training needs that tensor
//! for the gradient; inference (nothing tracked) fuses the edge term into one host loop per
//! query instead, which took the 96-channel, shape-feature network with 8 planes from 1.64×
//! (136.1 against 82.9 ms) to 1.14× (91.6 against 80.1 ms) the network without planes at 10k
//! points, and their extra memory from 22 to 1 MiB (`sfcnet bench`, the untrained architecture
//! rows, quiet runs before and after).

use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig};
use burn::tensor::activation::leaky_relu;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Slope of the leaky ReLU (DGCNN's 0.2).
pub(crate) const SLOPE: f64 = 0.2;

/// Epsilon of every layer normalisation (burn's default, stated so that the host pass uses the same).
pub(crate) const NORM_EPSILON: f64 = 1e-5;

/// Plane channels per query plane (`R = 4P`; see "Query planes").
const PLANE_CHANNELS: usize = 4;

/// A dense layer `y = x W + b` whose weights are drawn from a seeded generator (burn's own
/// initialisers use a process-wide seed, which would make two models built in parallel differ).
#[derive(Module, Debug)]
pub struct Dense {
    pub(crate) weight: Param<Tensor<2>>,
    pub(crate) bias: Param<Tensor<1>>,
}

impl Dense {
    /// `inputs → outputs`, Kaiming-uniform weights for leaky-ReLU layers, zero bias.
    pub fn new(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Dense {
        let bound = (6.0 / ((1.0 + SLOPE * SLOPE) * inputs.max(1) as f64)).sqrt() as f32;
        let w: Vec<f32> = (0..inputs * outputs).map(|_| bound * (2.0 * rng.random::<f32>() - 1.0)).collect();
        Dense {
            weight: Param::from_tensor(Tensor::from_data(TensorData::new(w, [inputs, outputs]), device)),
            bias: Param::from_tensor(Tensor::zeros([outputs], device)),
        }
    }

    /// `inputs → outputs` with zero weights and bias: a new input that leaves a trained
    /// network's answers unchanged until training moves it.
    pub fn zeros(inputs: usize, outputs: usize, device: &Device) -> Dense {
        Dense {
            weight: Param::from_tensor(Tensor::zeros([inputs, outputs], device)),
            bias: Param::from_tensor(Tensor::zeros([outputs], device)),
        }
    }

    /// `x W + b` for `x` of shape `[n, inputs]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.weight.val()) + self.bias.val().unsqueeze_dim(0)
    }

    /// `x W`, without the bias.
    pub fn forward_linear(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.weight.val())
    }
}

/// Max over each row's `k` graph neighbours of `b` (`[m, c]`), for `idx` holding `rows · k`
/// indices into `b`.
///
/// The argmax is found on the host, outside the autodiff graph, and the result is one
/// `gather` of `b` at those positions: the values are exactly the maxima and the gradient goes
/// to the (first) maximal neighbour, as the max's would. The obvious `select` +
/// `reshape([rows, k, c])` + `max_dim(1)` builds an `rows · k × c` tensor and reduces its
/// middle dimension, which burn's flex backend does element by element: that reduction was
/// more than half of inference time, and the gather is about 7× faster forward and 4.5×
/// with the backward pass (`sfcnet bench`, "max over k=16 neighbours" rows). Without autodiff
/// (inference) the host maxima are returned directly, found without the argmax.
pub fn gather_max(b: Tensor<2>, idx: Tensor<1, Int>, k: usize) -> Tensor<2> {
    // `convert` fixes the element type, so `to_vec` cannot fail.
    let idx: Vec<i64> = idx.into_data().convert::<i64>().try_to_vec::<i64>().expect("converted to i64");
    gather_max_host(b, &idx, k)
}

/// [`gather_max`] over consecutive groups of `k` rows of `b` (rows `0..k`, `k..2k`, …): the
/// max over per-edge values laid out query by query.
pub fn group_max(b: Tensor<2>, k: usize) -> Tensor<2> {
    let idx: Vec<i64> = (0..b.dims()[0] as i64).collect();
    gather_max_host(b, &idx, k)
}

/// [`gather_max`] with the indices on the host.
fn gather_max_host(b: Tensor<2>, idx: &[i64], k: usize) -> Tensor<2> {
    let [_, c] = b.dims();
    let rows = idx.len() / k.max(1);
    if rows == 0 || c == 0 {
        return b.slice([0..0, 0..c]);
    }
    let device = b.device();
    let to_host =
        |t: Tensor<2>| -> Vec<f32> { t.into_data().convert::<f32>().try_to_vec::<f32>().expect("converted to f32") };
    // `is_tracked`, not `is_require_grad`: the latter holds only for leaves that keep their
    // gradient, so every intermediate `B` of the network took the host path and no gradient
    // reached any layer before a graph max (tests/learned.rs,
    // `a_training_step_moves_every_layer`, guards it).
    if b.is_tracked() {
        let arg = argmax_rows(&to_host(b.clone().detach()), idx, c, k);
        b.gather(0, Tensor::<2, Int>::from_data(TensorData::new(arg, [rows, c]), &device))
    } else {
        // Nothing to differentiate (inference): the host maxima are the answer, and no argmax
        // is needed (finding it was more than half of a 10k-point inference; `perf`). `b` is
        // moved, not cloned, so that the backend can hand over its buffer instead of a copy.
        Tensor::from_data(TensorData::new(max_rows(&to_host(b), c, 0, c, idx, k), [rows, c]), &device)
    }
}

/// [`gather_max`] written the obvious way (`select`, reshape to `[rows, k, c]`, `max_dim(1)`):
/// the same values, kept as the benchmark's baseline.
pub fn gather_max_reduce(b: Tensor<2>, idx: Tensor<1, Int>, k: usize) -> Tensor<2> {
    let [_, c] = b.dims();
    let rows = idx.dims()[0] / k.max(1);
    b.select(0, idx).reshape([rows, k, c]).max_dim(1).reshape([rows, c])
}

/// Rows handed to one rayon task by [`argmax_rows`] and [`max_rows`] (a row is only `k · c`
/// comparisons).
const ROWS_PER_TASK: usize = 64;

/// For every row of `idx` (`k` indices into the rows of the `[_, c]` matrix `b`) and every
/// channel, the index of the first neighbour holding the largest value. Branch-free selects
/// in the inner loop, so that it vectorises.
fn argmax_rows(b: &[f32], idx: &[i64], c: usize, k: usize) -> Vec<i64> {
    use rayon::prelude::*;
    let rows = idx.len() / k;
    let mut arg = vec![0i64; rows * c];
    arg.par_chunks_mut(c).zip(idx.par_chunks(k)).with_min_len(ROWS_PER_TASK).for_each_init(
        || vec![0f32; c],
        |v, (a, nb)| {
            let first = nb[0];
            a.fill(first);
            v.copy_from_slice(&b[first as usize * c..(first as usize + 1) * c]);
            for &j in &nb[1..] {
                let src = &b[j as usize * c..(j as usize + 1) * c];
                for ((v, a), &s) in v.iter_mut().zip(a.iter_mut()).zip(src) {
                    let gt = s > *v;
                    *v = if gt { s } else { *v };
                    *a = if gt { j } else { *a };
                }
            }
        },
    );
    arg
}

/// A graph index as stored: `i64` in burn's integer tensors, `u32` in host graphs.
pub(crate) trait RowIndex: Copy + Send + Sync {
    /// The row it names.
    fn row(self) -> usize;
}

impl RowIndex for i64 {
    fn row(self) -> usize {
        self as usize
    }
}

impl RowIndex for u32 {
    fn row(self) -> usize {
        self as usize
    }
}

/// For every row of `idx` and every channel, the largest value over the row's neighbours of
/// columns `offset..offset + c` of `b` (row stride `stride`): the same comparison as
/// [`argmax_rows`], without the index.
///
/// Channels go in blocks of [`MAX_BLOCK`], each block's running maxima held in registers over
/// all the row's neighbours: a whole row of maxima (128 channels) does not fit in registers,
/// and updating it in memory neighbour by neighbour cost a load and a store per comparison.
pub(crate) fn max_rows<I: RowIndex>(
    b: &[f32],
    stride: usize,
    offset: usize,
    c: usize,
    idx: &[I],
    k: usize,
) -> Vec<f32> {
    use rayon::prelude::*;
    let rows = idx.len() / k.max(1);
    let mut val = vec![0f32; rows * c];
    if c == 0 || k == 0 {
        return val;
    }
    let blocks = c / MAX_BLOCK;
    val.par_chunks_mut(c).zip(idx.par_chunks(k)).with_min_len(ROWS_PER_TASK).for_each(|(v, nb)| {
        let row = |j: I| &b[j.row() * stride + offset..j.row() * stride + offset + c];
        for blk in 0..blocks {
            let at = blk * MAX_BLOCK;
            let mut acc: [f32; MAX_BLOCK] = row(nb[0])[at..at + MAX_BLOCK].try_into().unwrap_or([0.0; MAX_BLOCK]);
            for &j in &nb[1..] {
                let s = &row(j)[at..at + MAX_BLOCK];
                for (a, &s) in acc.iter_mut().zip(s) {
                    *a = if s > *a { s } else { *a };
                }
            }
            v[at..at + MAX_BLOCK].copy_from_slice(&acc);
        }
        let rest = blocks * MAX_BLOCK;
        if rest < c {
            v[rest..].copy_from_slice(&row(nb[0])[rest..]);
            for &j in &nb[1..] {
                for (a, &s) in v[rest..].iter_mut().zip(&row(j)[rest..]) {
                    *a = if s > *a { s } else { *a };
                }
            }
        }
    });
    val
}

/// Channels per register block of [`max_rows`] (four AVX registers).
const MAX_BLOCK: usize = 32;

/// The query planes' edge term at inference: for every query `x` (row of `queries`, `[n, 3]`)
/// and plane channel, the max over its `k` subsample neighbours `j` (`idx`) of
/// `C_j + Σ_t U_t |n_jt · x + o_jt|`, from the plane columns of [`SfcNet::query_values`]
/// (`vals`, `[m, 4P + R]`: normals, offsets, channels) and `U` (`u`, `[P, R]`). It is what
/// [`SfcNet::answer`]'s tensor form computes for training, where the `n·k`-row edge tensors
/// it builds were 40 % of a 10k-point inference.
fn plane_max_rows(vals: &[f32], queries: &[f32], idx: &[i64], k: usize, u: &[f32], [p, r]: [usize; 2]) -> Vec<f32> {
    use rayon::prelude::*;
    let w = 4 * p + r;
    let rows = idx.len() / k.max(1);
    let mut out = vec![0f32; rows * r];
    out.par_chunks_mut(r.max(1))
        .zip(idx.par_chunks(k.max(1)))
        .zip(queries.par_chunks(3))
        .with_min_len(ROWS_PER_TASK)
        .for_each_init(
            || (vec![0f32; r], vec![0f32; p]),
            |(v, d), ((o, nb), x)| {
                o.fill(f32::NEG_INFINITY);
                for &j in nb {
                    let row = &vals[j as usize * w..(j as usize + 1) * w];
                    for (t, d) in d.iter_mut().enumerate() {
                        let n = &row[3 * t..3 * t + 3];
                        *d = (n[0] * x[0] + n[1] * x[1] + n[2] * x[2] + row[3 * p + t]).abs();
                    }
                    v.copy_from_slice(&row[4 * p..]);
                    for (&dt, ut) in d.iter().zip(u.chunks_exact(r)) {
                        for (v, &uc) in v.iter_mut().zip(ut) {
                            *v += dt * uc;
                        }
                    }
                    for (o, &v) in o.iter_mut().zip(v.iter()) {
                        *o = if v > *o { v } else { *o };
                    }
                }
            },
        );
    out
}

/// One factorised EdgeConv layer (see the module documentation).
#[derive(Module, Debug)]
pub struct EdgeConv {
    pub(crate) a: Option<Dense>,
    pub(crate) b: Option<Dense>,
    pub(crate) p: Dense,
    pub(crate) norm: LayerNorm,
}

impl EdgeConv {
    /// A layer from `inputs` feature channels (0 for the first layer, which sees positions
    /// only) to `outputs`.
    pub fn new(inputs: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> EdgeConv {
        let (a, b) = if inputs > 0 {
            (Some(Dense::new(inputs, outputs, rng, device)), Some(Dense::new(inputs, outputs, rng, device)))
        } else {
            (None, None)
        };
        EdgeConv {
            a,
            b,
            p: Dense::new(3, outputs, rng, device),
            norm: LayerNormConfig::new(outputs).with_epsilon(NORM_EPSILON).init(device),
        }
    }

    /// This first layer (positions only) widened to also take `inputs` feature channels, with
    /// zero weights on them and its bias moved to the new feature term: it computes exactly
    /// what it did until training moves the new weights.
    fn with_inputs(mut self, inputs: usize, device: &Device) -> EdgeConv {
        if self.a.is_none() {
            let bias = self.p.bias.val();
            let [outputs] = bias.dims();
            // A copy on `device` (a tensor's own device is the inner one of an autodiff device,
            // where new parameters would get no gradient), not the same graph node.
            let bias = Tensor::from_data(bias.into_data(), device);
            let zero = |d: &Device| Param::from_tensor(Tensor::zeros([inputs, outputs], d));
            self.a = Some(Dense { weight: zero(device), bias: Param::from_tensor(bias) });
            self.b = Some(Dense { weight: zero(device), bias: Param::from_tensor(Tensor::zeros([outputs], device)) });
        }
        self
    }

    fn parts(&self, f: Option<Tensor<2>>, x: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let px = self.p.forward_linear(x);
        match (f, &self.a, &self.b) {
            (Some(f), Some(a), Some(b)) => (a.forward(f.clone()) - px.clone(), b.forward_linear(f) + px),
            _ => (self.p.bias.val().unsqueeze_dim(0) - px.clone(), px),
        }
    }

    /// The layer on features `f` (`None` for the first layer) and scaled positions `x` over the
    /// graph `idx` with `k` neighbours per point.
    pub fn forward(&self, f: Option<Tensor<2>>, x: Tensor<2>, idx: Tensor<1, Int>, k: usize) -> Tensor<2> {
        let (a, b) = self.parts(f, x);
        leaky_relu(self.norm.forward(a + gather_max(b, idx, k)), SLOPE)
    }

    /// The same layer computed edge by edge (`N·k × C` edge features, then the max): the
    /// reference for the factorisation, not used for inference.
    pub fn forward_naive(&self, f: Option<Tensor<2>>, x: Tensor<2>, idx: Tensor<1, Int>, k: usize) -> Tensor<2> {
        let [m, _] = x.dims();
        let xj = x.clone().select(0, idx.clone());
        let xi = x.unsqueeze_dim::<3>(1).repeat_dim(1, k).reshape([m * k, 3]);
        let rel = self.p.forward(xj - xi);
        let edges = match (f, &self.a, &self.b) {
            (Some(f), Some(a), Some(b)) => {
                let c = f.dims()[1];
                let fj = f.clone().select(0, idx);
                let fi = f.unsqueeze_dim::<3>(1).repeat_dim(1, k).reshape([m * k, c]);
                a.forward(fi) + b.forward_linear(fj) + rel - self.p.bias.val().unsqueeze_dim(0)
            }
            _ => rel,
        };
        let c = edges.dims()[1];
        let max = edges.reshape([m, k, c]).max_dim(1).reshape([m, c]);
        leaky_relu(self.norm.forward(max), SLOPE)
    }
}

/// A three-layer MLP head (`in → h → h/2 → out`).
#[derive(Module, Debug)]
pub struct Head {
    pub(crate) l1: Dense,
    pub(crate) l2: Dense,
    pub(crate) l3: Dense,
}

impl Head {
    /// A head from `inputs` channels with hidden width `hidden` to `outputs`.
    pub fn new(inputs: usize, hidden: usize, outputs: usize, rng: &mut ChaCha8Rng, device: &Device) -> Head {
        Head {
            l1: Dense::new(inputs, hidden, rng, device),
            l2: Dense::new(hidden, hidden / 2, rng, device),
            l3: Dense::new(hidden / 2, outputs, rng, device),
        }
    }

    /// Forward pass.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let h = leaky_relu(self.l1.forward(x), SLOPE);
        let h = leaky_relu(self.l2.forward(h), SLOPE);
        self.l3.forward(h)
    }
}

/// The DGCNN-style backbone: three factorised EdgeConv layers and a local context max.
#[derive(Module, Debug)]
pub struct Dgcnn {
    pub(crate) e1: EdgeConv,
    pub(crate) e2: EdgeConv,
    pub(crate) e3: EdgeConv,
    pub(crate) ctx: Dense,
}

/// The PCPNet-style backbone: a PointNet over each subsample point's local patch (offsets
/// centred on the point, divided by the patch radius, optionally PCA-aligned on the host),
/// whose max-pooled code and the patch radius make the descriptor.
#[derive(Module, Debug)]
pub struct PcpNet {
    l1: Dense,
    l2: Dense,
    l3: Dense,
    out: Dense,
}

/// Inputs of one forward pass, as tensors (see [`super::input::NetInput`]).
#[derive(Debug, Clone)]
pub struct NetTensors {
    /// Subsample positions in voxel units, `[m, 3]`.
    pub sub: Tensor<2>,
    /// Subsample kNN graph, `m · k`.
    pub graph: Tensor<1, Int>,
    /// Context graph, `m · k_ctx`.
    pub ctx_graph: Tensor<1, Int>,
    /// PCPNet patches (normalised offsets), `[m · k_patch, 3]`, and radii `[m, 1]`.
    pub patches: Option<(Tensor<2>, Tensor<2>)>,
    /// Local shape features of the subsample points, `[m, SHAPE_FEATURES]`, for a network
    /// built with [`Widths::shape_features`].
    pub features: Option<Tensor<2>>,
    /// Query positions in voxel units, `[n, 3]`.
    pub queries: Tensor<2>,
    /// Query graph into the subsample, `n · k_query`.
    pub query_graph: Tensor<1, Int>,
}

/// The whole network: one backbone, the query layer, the two heads.
#[derive(Module, Debug)]
pub struct SfcNet {
    pub(crate) dgcnn: Option<Dgcnn>,
    pub(crate) pcpnet: Option<PcpNet>,
    pub(crate) query_f: Dense,
    pub(crate) query_p: Dense,
    pub(crate) query_norm: LayerNorm,
    pub(crate) sharp_head: Head,
    pub(crate) disp_head: Head,
    /// Descriptor → `P` plane normals (`3P`, point by point), `P` offsets, `R` plane channels.
    pub(crate) query_planes: Option<Dense>,
    /// Plane distances → plane channels, per edge.
    pub(crate) query_u: Option<Dense>,
    /// Plane channels (after the max over edges) → query channels.
    pub(crate) query_mix: Option<Dense>,
}

/// Widths and neighbourhood sizes of the network (part of the model file's configuration).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Widths {
    /// Channels of each EdgeConv layer / of the PointNet's last layer.
    pub channels: usize,
    /// Channels of the context feature.
    pub context: usize,
    /// Channels of the query layer (input of the heads).
    pub query: usize,
    /// Hidden width of the heads.
    pub head: usize,
    /// The first EdgeConv also sees [`super::input::SHAPE_FEATURES`] host-computed local shape
    /// features per subsample point (see [`super::input::shape_features`]); DGCNN only. Files
    /// written before the field existed have `false`.
    #[serde(default)]
    pub shape_features: bool,
    /// Planes each subsample point proposes to the query layer (see the module documentation,
    /// "Query planes"); 0, the default of files written before the field existed, is the
    /// plain factorised query layer.
    #[serde(default)]
    pub query_planes: usize,
}

impl SfcNet {
    /// A freshly initialised network.
    pub fn new(pcpnet: bool, w: &Widths, seed: u64, device: &Device) -> SfcNet {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c = w.channels;
        let (dgcnn, pcp, desc) = if pcpnet {
            let p = PcpNet {
                l1: Dense::new(3, c / 2, &mut rng, device),
                l2: Dense::new(c / 2, c, &mut rng, device),
                l3: Dense::new(c, 2 * c, &mut rng, device),
                out: Dense::new(2 * c + 1, 3 * c + w.context, &mut rng, device),
            };
            (None, Some(p), 3 * c + w.context)
        } else {
            let d = Dgcnn {
                e1: EdgeConv::new(if w.shape_features { super::input::SHAPE_FEATURES } else { 0 }, c, &mut rng, device),
                e2: EdgeConv::new(c, c, &mut rng, device),
                e3: EdgeConv::new(c, c, &mut rng, device),
                ctx: Dense::new(3 * c, w.context, &mut rng, device),
            };
            (Some(d), None, 3 * c + w.context)
        };
        let query_f = Dense::new(desc, w.query, &mut rng, device);
        let query_p = Dense::new(3, w.query, &mut rng, device);
        let query_norm = LayerNormConfig::new(w.query).with_epsilon(NORM_EPSILON).init(device);
        let sharp_head = Head::new(w.query, w.head, 1, &mut rng, device);
        let disp_head = Head::new(w.query, w.head, 3, &mut rng, device);
        // Drawn last, so that a network without planes is initialised as before they existed.
        let p = w.query_planes;
        let (query_planes, query_u, query_mix) = if p > 0 {
            (
                Some(Dense::new(desc, 4 * p + PLANE_CHANNELS * p, &mut rng, device)),
                Some(Dense::new(p, PLANE_CHANNELS * p, &mut rng, device)),
                Some(Dense::new(PLANE_CHANNELS * p, w.query, &mut rng, device)),
            )
        } else {
            (None, None, None)
        };
        SfcNet {
            dgcnn,
            pcpnet: pcp,
            query_f,
            query_p,
            query_norm,
            sharp_head,
            disp_head,
            query_planes,
            query_u,
            query_mix,
        }
    }

    /// Per-subsample-point descriptors `[m, 3c + context]`.
    pub fn descriptors(&self, t: &NetTensors, k: usize, k_ctx: usize, k_patch: usize) -> Tensor<2> {
        if let Some(d) = &self.dgcnn {
            let f1 = d.e1.forward(t.features.clone(), t.sub.clone(), t.graph.clone(), k);
            let f2 = d.e2.forward(Some(f1.clone()), t.sub.clone(), t.graph.clone(), k);
            let f3 = d.e3.forward(Some(f2.clone()), t.sub.clone(), t.graph.clone(), k);
            let cat = Tensor::cat(vec![f1, f2, f3], 1);
            let ctx = leaky_relu(gather_max(d.ctx.forward(cat.clone()), t.ctx_graph.clone(), k_ctx), SLOPE);
            Tensor::cat(vec![cat, ctx], 1)
        } else if let (Some(p), Some((patches, radii))) = (&self.pcpnet, &t.patches) {
            let m = radii.dims()[0];
            let h = leaky_relu(p.l1.forward(patches.clone()), SLOPE);
            let h = leaky_relu(p.l2.forward(h), SLOPE);
            let h = p.l3.forward(h);
            let c = h.dims()[1];
            let pooled = leaky_relu(h.reshape([m, k_patch, c]).max_dim(1).reshape([m, c]), SLOPE);
            leaky_relu(p.out.forward(Tensor::cat(vec![pooled, radii.clone()], 1)), SLOPE)
        } else {
            unreachable!("a network has exactly one backbone and the matching inputs")
        }
    }

    /// The query layer's per-subsample-point values (the query layer is a factorised
    /// EdgeConv from each original point to its nearest subsample points): its term `B`
    /// (`query` channels), then with query planes their normals (`3P`), their offsets
    /// relative to the origin (`o − n · x_j`, `P`) and the plane channels (`R`);
    /// [`SfcNet::query_width`] columns.
    pub fn query_values(&self, desc: Tensor<2>, sub: Tensor<2>) -> Tensor<2> {
        let b = self.query_f.forward(desc.clone()) + self.query_p.forward_linear(sub.clone());
        let Some(planes) = &self.query_planes else { return b };
        let raw = planes.forward(desc);
        let [m, w] = raw.dims();
        let p = w / (4 + PLANE_CHANNELS);
        let normals = raw.clone().slice([0..m, 0..3 * p]);
        let along = (normals.clone().reshape([m, p, 3]) * sub.reshape([m, 1, 3])).sum_dim(2).reshape([m, p]);
        let offsets = raw.clone().slice([0..m, 3 * p..4 * p]) - along;
        Tensor::cat(vec![b, normals, offsets, raw.slice([0..m, 4 * p..w])], 1)
    }

    /// Heads for query points from the subsample's [`SfcNet::query_values`]: `(logits [n],
    /// displacement [n, 3] in voxel units)`.
    pub fn answer(
        &self,
        b: Tensor<2>,
        queries: Tensor<2>,
        qgraph: Tensor<1, Int>,
        k_query: usize,
    ) -> (Tensor<1>, Tensor<2>) {
        let a = self.query_p.forward_linear(queries.clone()).neg();
        let [m, w] = b.dims();
        let q = self.query_p.weight.val().dims()[1];
        // `convert` fixes the element type, so `to_vec` cannot fail.
        let idx: Vec<i64> = qgraph.clone().into_data().convert::<i64>().try_to_vec::<i64>().expect("converted to i64");
        let mut pre = a + gather_max_host(b.clone().slice([0..m, 0..q]), &idx, k_query);
        if let (Some(u), Some(mix)) = (&self.query_u, &self.query_mix) {
            let [p, r] = u.weight.val().dims();
            if !b.is_tracked() {
                // Inference: the edge term fused on the host, never materialising the
                // `n·k × (4P + R)` edge tensors (`plane_max_rows`).
                let host = |t: Tensor<2>| t.into_data().convert::<f32>().try_to_vec::<f32>().expect("converted to f32");
                let maxed = plane_max_rows(
                    &host(b.slice([0..m, q..w])),
                    &host(queries),
                    &idx,
                    k_query,
                    &host(u.weight.val()),
                    [p, r],
                );
                let rows = idx.len() / k_query.max(1);
                let maxed = Tensor::from_data(TensorData::new(maxed, [rows, r]), &mix.weight.val().device());
                pre = pre + mix.forward_linear(maxed);
                return self.heads(pre);
            }
            let edges = b.slice([0..m, q..w]).select(0, qgraph);
            let e = edges.dims()[0];
            let n = e / k_query.max(1);
            let normals = edges.clone().slice([0..e, 0..3 * p]).reshape([e, p, 3]);
            let at = queries.reshape([n, 1, 3]).repeat_dim(1, k_query).reshape([e, 1, 3]);
            let offsets = edges.clone().slice([0..e, 3 * p..4 * p]);
            let dist = ((normals * at).sum_dim(2).reshape([e, p]) + offsets).abs();
            let channels = edges.slice([0..e, 4 * p..4 * p + r]);
            pre = pre + mix.forward_linear(group_max(channels + u.forward_linear(dist), k_query));
        }
        self.heads(pre)
    }

    /// The query layer's normalisation and activation, then both heads.
    fn heads(&self, pre: Tensor<2>) -> (Tensor<1>, Tensor<2>) {
        let h = leaky_relu(self.query_norm.forward(pre), SLOPE);
        let logit = self.sharp_head.forward(h.clone());
        let n = logit.dims()[0];
        (logit.reshape([n]), self.disp_head.forward(h))
    }

    /// Columns of [`SfcNet::query_values`]: the query layer's channels, plus `4P + R` with query
    /// planes.
    pub fn query_width(&self) -> usize {
        self.query_p.weight.val().dims()[1] + self.query_planes.as_ref().map_or(0, |p| p.weight.val().dims()[1])
    }

    /// This network with `p` query planes ([`Widths::query_planes`]) added without changing
    /// its answers: the plane channels' weights into the query layer start at zero (fine-tuning a model
    /// trained without them; the planes' own weights are drawn from `seed`). A network that
    /// has planes, or `p = 0`, is returned unchanged.
    pub fn with_query_planes(mut self, p: usize, seed: u64, device: &Device) -> SfcNet {
        if p == 0 || self.query_planes.is_some() {
            return self;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [desc, q] = self.query_f.weight.val().dims();
        self.query_planes = Some(Dense::new(desc, 4 * p + PLANE_CHANNELS * p, &mut rng, device));
        self.query_u = Some(Dense::new(p, PLANE_CHANNELS * p, &mut rng, device));
        self.query_mix = Some(Dense::zeros(PLANE_CHANNELS * p, q, device));
        self
    }

    /// This DGCNN network made to take shape features ([`Widths::shape_features`]) without
    /// changing its answers: the first EdgeConv gets zero weights on them (fine-tuning a model
    /// trained without them). A PCPNet network, or one that has them, is returned unchanged.
    ///
    /// `device` is the one the network lives on (the autodiff device when it is to be trained).
    pub fn with_shape_features(mut self, device: &Device) -> SfcNet {
        if let Some(d) = self.dgcnn.take() {
            self.dgcnn = Some(Dgcnn { e1: d.e1.with_inputs(super::input::SHAPE_FEATURES, device), ..d });
        }
        self
    }

    /// Whether this network has the PCPNet backbone.
    pub fn is_pcpnet(&self) -> bool {
        self.pcpnet.is_some()
    }
}
