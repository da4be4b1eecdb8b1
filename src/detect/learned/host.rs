//! The trained network's inference pass on the host: the DGCNN backbone, the query layer and
//! the heads as `gemm` calls and fused loops over plain buffers, for the network that
//! [`super::network`] defines and trains on `burn`.
//!
//! Why: at inference nothing is differentiated, and burn's CPU backend spends on every operation
//! work that the answer does not need. Each matrix product's output is allocated zero-filled and
//! then copied once more to realign it (`burn-flex` 0.22.1, `FlexTensor::empty`), every sum,
//! normalisation and activation makes a new tensor, and the descriptor is assembled by two
//! concatenations. That was about a quarter of a detection (`perf`: matmul 41 % of the samples
//! with the kernel itself 31 %, concatenation 4 %, element-wise operations 9 %). Here each layer
//! writes its columns of one descriptor buffer in place, the bias is the product's initial
//! value, and sum, normalisation and leaky ReLU are one loop per row. The arithmetic is the
//! network's own, in another order of summation, so outputs agree to float rounding
//! (`tests/learned.rs`, `the_host_pass_is_the_burn_pass`); [`HostNet::new`] declines the
//! configurations it does not cover (the PCPNet backbone, query planes), which keep burn's path.

use rayon::prelude::*;

use super::graph::Graph;
use super::input::SubsampleInput;
use super::network::{Dense, EdgeConv, NORM_EPSILON, SLOPE, SfcNet, max_rows};

/// Rows per rayon task in the row loops.
const ROWS_PER_TASK: usize = 64;

/// A dense layer's weights, `inputs × outputs` row by row, and its bias.
struct HostDense {
    w: Vec<f32>,
    b: Vec<f32>,
    inputs: usize,
    outputs: usize,
}

/// A layer normalisation's scale and shift.
struct HostNorm {
    gamma: Vec<f32>,
    beta: Vec<f32>,
}

/// A factorised EdgeConv (see [`super::network`]): `[W_a | W_b]` side by side, `W_p`, and the
/// bias of `A`.
struct HostEdge {
    ab: Option<HostDense>,
    p: HostDense,
    bias: Vec<f32>,
    norm: HostNorm,
}

/// The host copy of a DGCNN network without query planes.
pub struct HostNet {
    edges: [HostEdge; 3],
    ctx: HostDense,
    query_f: HostDense,
    query_p: HostDense,
    query_norm: HostNorm,
    /// Both heads' first layers side by side.
    head1: HostDense,
    sharp: [HostDense; 2],
    disp: [HostDense; 2],
}

fn floats<const D: usize>(t: burn::tensor::Tensor<D>) -> Vec<f32> {
    // `convert` fixes the element type, so `to_vec` cannot fail.
    t.into_data().convert::<f32>().try_to_vec::<f32>().expect("converted to f32")
}

fn dense(d: &Dense) -> HostDense {
    let [inputs, outputs] = d.weight.val().dims();
    HostDense { w: floats(d.weight.val()), b: floats(d.bias.val()), inputs, outputs }
}

/// Two layers of the same input reading it once: `[W_1 | W_2]`, `[b_1 | b_2]`.
fn side_by_side(one: &HostDense, two: &HostDense) -> HostDense {
    let (n1, n2) = (one.outputs, two.outputs);
    let mut w = Vec::with_capacity(one.w.len() + two.w.len());
    for r in 0..one.inputs {
        w.extend_from_slice(&one.w[r * n1..(r + 1) * n1]);
        w.extend_from_slice(&two.w[r * n2..(r + 1) * n2]);
    }
    HostDense { w, b: [one.b.as_slice(), &two.b].concat(), inputs: one.inputs, outputs: n1 + n2 }
}

fn norm(n: &burn::nn::LayerNorm) -> HostNorm {
    let gamma = floats(n.gamma.val());
    let beta = n.beta.as_ref().map_or_else(|| vec![0.0; gamma.len()], |b| floats(b.val()));
    HostNorm { gamma, beta }
}

fn edge(e: &EdgeConv) -> HostEdge {
    let p = dense(&e.p);
    match (&e.a, &e.b) {
        (Some(a), Some(b)) => {
            let (a, b) = (dense(a), dense(b));
            HostEdge { bias: a.b.clone(), ab: Some(side_by_side(&a, &b)), p, norm: norm(&e.norm) }
        }
        _ => HostEdge { bias: p.b.clone(), ab: None, p, norm: norm(&e.norm) },
    }
}

/// `dst = x · W` (+ `dst` when `accumulate`) for `rows` rows of `x` (row stride `xs`) into
/// `dst` (row stride `ds`); both slices start at their first used column.
fn product(x: &[f32], xs: usize, rows: usize, d: &HostDense, dst: &mut [f32], ds: usize, accumulate: bool) {
    if rows == 0 || d.outputs == 0 {
        return;
    }
    assert!(x.len() >= (rows - 1) * xs + d.inputs && dst.len() >= (rows - 1) * ds + d.outputs, "product bounds");
    // Same rule as burn's CPU backend: threads only when the product is large enough to pay.
    let parallelism = if rows * d.inputs * d.outputs >= 192 * 192 * 192 {
        gemm::Parallelism::Rayon(0)
    } else {
        gemm::Parallelism::None
    };
    // SAFETY: the assertion above keeps every row `r < rows`, column `c < inputs` of `x`
    // (`x[r·xs + c]`) and `c < outputs` of `dst` (`dst[r·ds + c]`) inside the slices, `W` is
    // `inputs × outputs` by construction, and `dst` is borrowed mutably, so nothing aliases it.
    unsafe {
        gemm::gemm(
            rows,
            d.outputs,
            d.inputs,
            dst.as_mut_ptr(),
            1,
            ds as isize,
            accumulate,
            x.as_ptr(),
            1,
            xs as isize,
            d.w.as_ptr(),
            1,
            d.outputs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

/// `dst` rows set to the bias, then `x · W` added: a dense layer.
fn affine(x: &[f32], xs: usize, rows: usize, d: &HostDense, dst: &mut [f32], ds: usize) {
    for r in 0..rows {
        dst[r * ds..r * ds + d.outputs].copy_from_slice(&d.b);
    }
    product(x, xs, rows, d, dst, ds, true);
}

/// Layer normalisation of `v`, then the leaky ReLU, written to `out`.
fn norm_leaky(v: &[f32], n: &HostNorm, out: &mut [f32]) {
    let len = v.len() as f32;
    let mean = lane_sum(v, |x| x) / len;
    let var = lane_sum(v, |x| (x - mean) * (x - mean)) / len;
    let inv = 1.0 / (var + NORM_EPSILON as f32).sqrt();
    for (((o, &x), &g), &b) in out.iter_mut().zip(v).zip(&n.gamma).zip(&n.beta) {
        *o = leaky((x - mean) * (inv * g) + b);
    }
}

/// `Σ f(v_i)` in eight interleaved partial sums: a float sum in one accumulator is a chain
/// the compiler may not reorder, so it would not vectorise.
fn lane_sum(v: &[f32], f: impl Fn(f32) -> f32) -> f32 {
    let mut lanes = [0f32; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder().iter().map(|&x| f(x)).sum::<f32>();
    for c in chunks {
        for (l, &x) in lanes.iter_mut().zip(c) {
            *l += f(x);
        }
    }
    lanes.iter().sum::<f32>() + rest
}

fn leaky(x: f32) -> f32 {
    if x > 0.0 { x } else { SLOPE as f32 * x }
}

/// `x · W_p` for one position, added to `out` with sign `s`.
fn add_position(out: &mut [f32], p: &HostDense, x: &[f32; 3], s: f32) {
    let n = p.outputs;
    for (c, o) in out.iter_mut().enumerate() {
        *o += s * (x[0] * p.w[c] + x[1] * p.w[n + c] + x[2] * p.w[2 * n + c]);
    }
}

impl HostNet {
    /// The host copy of `net`, or `None` for what it does not cover (the PCPNet backbone,
    /// query planes).
    pub fn new(net: &SfcNet) -> Option<HostNet> {
        let d = net.dgcnn.as_ref()?;
        if net.query_planes.is_some() {
            return None;
        }
        let (s, t) = (&net.sharp_head, &net.disp_head);
        Some(HostNet {
            edges: [edge(&d.e1), edge(&d.e2), edge(&d.e3)],
            ctx: dense(&d.ctx),
            query_f: dense(&net.query_f),
            query_p: dense(&net.query_p),
            query_norm: norm(&net.query_norm),
            head1: side_by_side(&dense(&s.l1), &dense(&t.l1)),
            sharp: [dense(&s.l2), dense(&s.l3)],
            disp: [dense(&t.l2), dense(&t.l3)],
        })
    }

    /// Columns of a descriptor: three EdgeConv layers and the context feature.
    pub fn descriptor_width(&self) -> usize {
        self.edges.iter().map(|e| e.p.outputs).sum::<usize>() + self.ctx.outputs
    }

    /// An EdgeConv's `A` and `B` per point (row `i`: `A_i`, then `B_i`) from features `f`
    /// (`rows × fs`; none for positions only).
    fn edge_parts(e: &HostEdge, f: Option<(&[f32], usize)>, sub: &[[f32; 3]]) -> Vec<f32> {
        let c = e.p.outputs;
        let mut ab = vec![0f32; sub.len() * 2 * c];
        if let (Some((f, fs)), Some(w)) = (f, &e.ab) {
            product(f, fs, sub.len(), w, &mut ab, 2 * c, false);
        }
        ab.par_chunks_mut(2 * c).zip(sub.par_iter()).with_min_len(ROWS_PER_TASK).for_each(|(r, x)| {
            let (a, b) = r.split_at_mut(c);
            for (a, &bias) in a.iter_mut().zip(&e.bias) {
                *a += bias;
            }
            add_position(a, &e.p, x, -1.0);
            add_position(b, &e.p, x, 1.0);
        });
        ab
    }

    /// The EdgeConv from its parts `ab` over `graph`: `σ(LN(A_i + max_j B_j))`, written to
    /// columns `at..` of `desc` (row stride `ds`).
    fn edge_finish(e: &HostEdge, ab: &[f32], graph: &Graph, desc: &mut [f32], ds: usize, at: usize) {
        let c = e.p.outputs;
        let mut maxed = max_rows(ab, 2 * c, c, c, &graph.idx, graph.k);
        desc.par_chunks_mut(ds)
            .zip(ab.par_chunks(2 * c))
            .zip(maxed.par_chunks_mut(c))
            .with_min_len(ROWS_PER_TASK)
            .for_each(|((out, r), m)| {
                for (m, &a) in m.iter_mut().zip(&r[..c]) {
                    *m += a;
                }
                norm_leaky(m, &e.norm, &mut out[at..at + c]);
            });
    }

    /// Descriptors of the subsample points of `input` (`rows × descriptor_width`), as
    /// [`SfcNet::descriptors`].
    pub fn descriptors(&self, input: &SubsampleInput) -> Vec<f32> {
        let rows = input.sub.len();
        let w = self.descriptor_width();
        let mut desc = vec![0f32; rows * w];
        let feats = input.features.as_deref().map(|f| (f, super::input::SHAPE_FEATURES));
        let mut at = 0;
        for (l, e) in self.edges.iter().enumerate() {
            // Each layer reads the previous layer's columns and writes the next ones.
            let ab = if l == 0 {
                Self::edge_parts(e, feats, &input.sub)
            } else {
                let prev = self.edges[l - 1].p.outputs;
                Self::edge_parts(e, Some((&desc[at - prev..], w)), &input.sub)
            };
            Self::edge_finish(e, &ab, &input.graph, &mut desc, w, at);
            at += e.p.outputs;
        }
        // The context feature: a max over the context graph of a projection of all three.
        let cw = self.ctx.outputs;
        let mut pre = vec![0f32; rows * cw];
        affine(&desc, w, rows, &self.ctx, &mut pre, cw);
        let maxed = max_rows(&pre, cw, 0, cw, &input.ctx_graph.idx, input.ctx_graph.k);
        desc.par_chunks_mut(w).zip(maxed.par_chunks(cw)).with_min_len(ROWS_PER_TASK).for_each(|(out, m)| {
            for (o, &v) in out[at..at + cw].iter_mut().zip(m) {
                *o = leaky(v);
            }
        });
        desc
    }

    /// Columns of [`HostNet::query_values`].
    pub fn query_width(&self) -> usize {
        self.query_f.outputs
    }

    /// The query layer's term `B` per subsample point from descriptors `desc` and positions
    /// `sub`, as [`SfcNet::query_values`] (`rows × query_width`).
    pub fn query_values(&self, desc: &[f32], sub: &[[f32; 3]]) -> Vec<f32> {
        let q = self.query_f.outputs;
        let mut b = vec![0f32; sub.len() * q];
        affine(desc, self.descriptor_width(), sub.len(), &self.query_f, &mut b, q);
        b.par_chunks_mut(q).zip(sub.par_iter()).with_min_len(ROWS_PER_TASK).for_each(|(r, x)| {
            add_position(r, &self.query_p, x, 1.0);
        });
        b
    }

    /// Sharp logits and displacements (voxel units) of `queries` from the subsample's
    /// [`HostNet::query_values`] `b` over their graph `qgraph`, as [`SfcNet::answer`].
    pub fn answer(&self, b: &[f32], queries: &[[f32; 3]], qgraph: &Graph) -> (Vec<f32>, Vec<f32>) {
        let n = queries.len();
        let q = self.query_f.outputs;
        let mut h = max_rows(b, q, 0, q, &qgraph.idx, qgraph.k);
        h.par_chunks_mut(q).zip(queries.par_iter()).with_min_len(ROWS_PER_TASK).for_each_init(
            || vec![0f32; q],
            |v, (r, x)| {
                v.copy_from_slice(r);
                add_position(v, &self.query_p, x, -1.0);
                norm_leaky(v, &self.query_norm, r);
            },
        );
        let h1w = self.head1.outputs;
        let mut h1 = vec![0f32; n * h1w];
        affine(&h, q, n, &self.head1, &mut h1, h1w);
        h1.par_iter_mut().with_min_len(ROWS_PER_TASK * h1w).for_each(|v| *v = leaky(*v));
        let half = h1w / 2;
        let head = |l: &[HostDense; 2], from: usize| {
            let mid = l[0].outputs;
            let mut h2 = vec![0f32; n * mid];
            affine(&h1[from..], h1w, n, &l[0], &mut h2, mid);
            h2.par_iter_mut().with_min_len(ROWS_PER_TASK * mid).for_each(|v| *v = leaky(*v));
            let out = l[1].outputs;
            let mut o = vec![0f32; n * out];
            affine(&h2, mid, n, &l[1], &mut o, out);
            o
        };
        (head(&self.sharp, 0), head(&self.disp, half))
    }
}
