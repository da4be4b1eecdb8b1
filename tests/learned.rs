//! The learned detector's building blocks: the factorised EdgeConv against the edge-by-edge
//! computation, the gather-max against brute force, tiling independence, the model file's
//! integrity checks, determinism and resuming. Run on every compiled-in backend.

use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::detect::learned::file::{self, ModelMeta};
use sfcnet::detect::learned::input::{index_tensor, infer, infer_pass, positions_tensor};
use sfcnet::detect::learned::network::{EdgeConv, gather_max};
use sfcnet::detect::learned::{Backbone, LearnedDetector, ModelConfig, SfcNet, device};

fn backends() -> Vec<Device> {
    let mut v = vec![device("flex").unwrap()];
    if cfg!(feature = "ndarray") {
        v.push(device("ndarray").unwrap());
    }
    v
}

fn host(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

fn random_points(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| [rng.random::<f32>() * 4.0, rng.random::<f32>() * 4.0, rng.random::<f32>() * 4.0]).collect()
}

#[test]
fn gather_max_matches_brute_force() {
    for dev in backends() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (m, c, k) = (50, 7, 5);
        let b: Vec<f32> = (0..m * c).map(|_| rng.random::<f32>() - 0.5).collect();
        let idx: Vec<u32> = (0..m * k).map(|_| rng.random_range(0..m as u32)).collect();
        let bt = Tensor::<2>::from_data(TensorData::new(b.clone(), [m, c]), &dev);
        let got = host(gather_max(bt, index_tensor(&idx, &dev), k));
        for i in 0..m {
            for ch in 0..c {
                let want = (0..k).map(|j| b[idx[i * k + j] as usize * c + ch]).fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(got[i * c + ch], want);
            }
        }
    }
}

#[test]
fn factorised_edgeconv_equals_edge_by_edge() {
    for dev in backends() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (m, c, k) = (200, 16, 8);
        let x = random_points(m, 4);
        let idx: Vec<u32> = (0..m * k).map(|_| rng.random_range(0..m as u32)).collect();
        let f: Vec<f32> = (0..m * c).map(|_| rng.random::<f32>() - 0.5).collect();
        for inputs in [0, c] {
            let layer = EdgeConv::new(inputs, 24, &mut rng, &dev);
            let feat = (inputs > 0).then(|| Tensor::<2>::from_data(TensorData::new(f.clone(), [m, c]), &dev));
            let fast = host(layer.forward(feat.clone(), positions_tensor(&x, &dev), index_tensor(&idx, &dev), k));
            let slow = host(layer.forward_naive(feat, positions_tensor(&x, &dev), index_tensor(&idx, &dev), k));
            let worst = fast.iter().zip(&slow).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(worst < 1e-4, "inputs {inputs}: largest difference {worst}");
        }
    }
}

/// A cloud with creases: the surface of a box.
fn box_cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let face = rng.random_range(0..6);
            let (u, v) = (rng.random::<f32>() * 2.0 - 1.0, rng.random::<f32>() * 2.0 - 1.0);
            let s = if face % 2 == 0 { 1.0 } else { -1.0 };
            match face / 2 {
                0 => [s, u, 0.6 * v],
                1 => [u, s * 0.8, 0.6 * v],
                _ => [u, 0.8 * v, s * 0.6],
            }
        })
        .collect()
}

fn meta(cfg: ModelConfig) -> ModelMeta {
    ModelMeta { config: cfg, threshold: 0.5, training: serde_json::Value::Null }
}

#[test]
fn several_passes_average_the_single_passes() {
    let dev = backends().remove(0);
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let net = SfcNet::new(false, &cfg.widths, 9, &dev);
    let pts = box_cloud(4000, 2);
    let single: Vec<_> = (0..3).map(|p| infer_pass(&net, &cfg, &pts, usize::MAX, p, 1.0, &dev).unwrap()).collect();
    let mean = infer(&net, &cfg, &pts, usize::MAX, 3, &dev).unwrap();
    assert_eq!(infer(&net, &cfg, &pts, usize::MAX, 1, &dev).unwrap(), single[0], "one pass is pass 0");
    assert_ne!(single[0].logits, single[1].logits, "pass 1 saw the same subsample");
    for i in 0..pts.len() {
        let l = single.iter().map(|s| s.logits[i]).sum::<f32>() / 3.0;
        assert!((mean.logits[i] - l).abs() < 1e-5, "point {i}: {} vs {l}", mean.logits[i]);
        for c in 0..3 {
            let d = single.iter().map(|s| s.displacement[i][c]).sum::<f32>() / 3.0;
            assert!((mean.displacement[i][c] - d).abs() < 1e-6, "point {i}");
        }
    }
    assert!(infer(&net, &cfg, &pts, usize::MAX, 0, &dev).is_err(), "zero passes");
}

#[test]
fn shape_features_match_hand_computed_planes_and_creases() {
    use sfcnet::detect::learned::graph::Graph;
    use sfcnet::detect::learned::input::{SHAPE_FEATURES, shape_features};
    // A tilted plane through the origin, normal n: every neighbourhood's normal outer product
    // is n nᵀ (off-diagonals ×√2) and both eigenvalue ratios of a flat patch are 0 and > 0.
    let n = nalgebra::Vector3::new(1.0f32, 2.0, 2.0) / 3.0;
    let (u, v) =
        (nalgebra::Vector3::new(2.0f32, -1.0, 0.0).normalize(), nalgebra::Vector3::new(2.0f32, 4.0, -5.0).normalize());
    assert!(u.dot(&n).abs() < 1e-6 && v.dot(&n).abs() < 1e-6);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let plane: Vec<[f32; 3]> = (0..40)
        .map(|_| {
            let p = u * (rng.random::<f32>() * 4.0 - 2.0) + v * (rng.random::<f32>() * 4.0 - 2.0);
            [p.x, p.y, p.z]
        })
        .collect();
    let all = Graph { k: 40, idx: (0..40u32).cycle().take(40 * 40).collect() };
    let f = shape_features(&plane, &[&all, &all]);
    assert_eq!(f.len(), 40 * SHAPE_FEATURES);
    let r2 = std::f32::consts::SQRT_2;
    let want = [n.x * n.x, n.y * n.y, n.z * n.z, r2 * n.x * n.y, r2 * n.x * n.z, r2 * n.y * n.z];
    for p in 0..40 {
        let row = &f[p * SHAPE_FEATURES..(p + 1) * SHAPE_FEATURES];
        for scale in 0..2 {
            let s = &row[scale * 8..scale * 8 + 8];
            for c in 0..6 {
                assert!((s[c] - want[c]).abs() < 1e-4, "point {p}: {s:?} vs {want:?}");
            }
            assert!(s[6].abs() < 1e-5 && s[7] > 0.3, "flat patch: {s:?}");
        }
    }
    // Two half-planes meeting at a right angle along the z axis, (t, 0, s) and (0, t, s) on a
    // grid. By hand: z is independent (variance var_s); in xy, with m = E[t] and q = E[t²] per
    // half, cov = [[a, b], [b, a]], a = q/2 − m²/4, b = −m²/4, so the smallest eigenvalue is
    // a + b = q/2 − m²/2 along the bisector (1, 1, 0)/√2, the others a − b and var_s.
    let ts: Vec<f64> = (0..10).map(|i| i as f64 / 9.0).collect();
    let crease: Vec<[f32; 3]> = ts
        .iter()
        .flat_map(|&t| ts.iter().flat_map(move |&z| [[t as f32, 0.0, z as f32], [0.0, t as f32, z as f32]]))
        .collect();
    let m = ts.iter().sum::<f64>() / 10.0;
    let q = ts.iter().map(|t| t * t).sum::<f64>() / 10.0;
    let var_s = q - m * m;
    let mut lam = [q / 2.0 - m * m / 2.0, q / 2.0 - m * m / 4.0 + m * m / 4.0, var_s];
    lam.sort_by(f64::total_cmp);
    let sum: f64 = lam.iter().sum();
    let n = crease.len() as u32;
    let g = Graph { k: n as usize, idx: (0..n).cycle().take((n * n) as usize).collect() };
    let f = shape_features(&crease, &[&g, &g]);
    let want = [0.5, 0.5, 0.0, 0.5 * 2f64.sqrt(), 0.0, 0.0, 3.0 * lam[0] / sum, 3.0 * lam[1] / sum];
    for c in 0..8 {
        assert!((f[c] as f64 - want[c]).abs() < 1e-4, "crease feature {c}: {} vs {}", f[c], want[c]);
    }
}

#[test]
fn adding_shape_features_keeps_every_answer() {
    let dev = backends().remove(0);
    let mut plain = ModelConfig::new(Backbone::Dgcnn);
    plain.widths.shape_features = false;
    let net = SfcNet::new(false, &plain.widths, 21, &dev);
    let pts = box_cloud(3000, 6);
    let before = infer(&net, &plain, &pts, usize::MAX, 1, &dev).unwrap();
    let mut featured = plain;
    featured.widths.shape_features = true;
    let after = infer(&net.with_shape_features(&dev), &featured, &pts, usize::MAX, 1, &dev).unwrap();
    let worst = before.logits.iter().zip(&after.logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "logits moved by {worst}");
}

#[test]
fn adding_query_planes_keeps_every_answer() {
    let dev = backends().remove(0);
    let plain = ModelConfig::new(Backbone::Dgcnn);
    let net = SfcNet::new(false, &plain.widths, 21, &dev);
    let pts = box_cloud(3000, 6);
    let before = infer(&net, &plain, &pts, usize::MAX, 1, &dev).unwrap();
    let mut planed = plain;
    planed.widths.query_planes = 6;
    let net = net.with_query_planes(6, 3, &dev);
    assert_eq!(net.query_width(), plain.widths.query + 6 * 4 + 6 * 4);
    let after = infer(&net, &planed, &pts, usize::MAX, 1, &dev).unwrap();
    let worst = before.logits.iter().zip(&after.logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "logits moved by {worst}");
}

#[test]
fn query_planes_see_offsets_not_positions() {
    // Each plane's offset is kept relative to the origin (`o − n · x_j`) so that an edge's
    // distance `|n · x_q + c|` is `|n · (x_q − x_j) + o|`: moving the subsample and the queries
    // together must change no answer (it does when the fold is wrong), while moving the
    // queries alone must.
    let dev = backends().remove(0);
    let mut w = ModelConfig::new(Backbone::Dgcnn).widths;
    w.query_planes = 4;
    let net = SfcNet::new(false, &w, 8, &dev);
    let (m, n, k, d) = (60, 40, 8, 3 * w.channels + w.context);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let desc: Vec<f32> = (0..m * d).map(|_| rng.random::<f32>() - 0.5).collect();
    let sub = random_points(m, 1);
    let queries = random_points(n, 2);
    let idx: Vec<u32> = (0..n * k).map(|_| rng.random_range(0..m as u32)).collect();
    let run = |ds: f32, dq: f32| {
        let s: Vec<[f32; 3]> = sub.iter().map(|p| p.map(|c| c + ds)).collect();
        let q: Vec<[f32; 3]> = queries.iter().map(|p| p.map(|c| c + dq)).collect();
        let dt = Tensor::<2>::from_data(TensorData::new(desc.clone(), [m, d]), &dev);
        let b = net.query_values(dt, positions_tensor(&s, &dev));
        let (l, disp) = net.answer(b, positions_tensor(&q, &dev), index_tensor(&idx, &dev), k);
        let mut out = l.into_data().try_to_vec::<f32>().unwrap();
        out.extend(host(disp));
        out
    };
    let base = run(0.0, 0.0);
    let worst = |o: &[f32]| base.iter().zip(o).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    let moved_both = worst(&run(12.5, 12.5));
    assert!(moved_both < 2e-3, "translating everything moved the answers by {moved_both}");
    let moved_queries = worst(&run(0.0, 0.5));
    assert!(moved_queries > 1e-2, "the answers ignore where the query lies ({moved_queries})");
}

#[test]
fn inference_plane_term_matches_the_trained_tensor_form() {
    // Inference fuses the query planes' edge term on the host; training builds it from
    // tensors (autodiff needs them). The same weights must give the same answers both ways.
    let dev = device("flex").unwrap();
    let ad = dev.clone().autodiff();
    let mut w = ModelConfig::new(Backbone::Dgcnn).widths;
    w.query_planes = 3;
    let (m, n, k, d) = (50, 70, 8, 3 * w.channels + w.context);
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let desc: Vec<f32> = (0..m * d).map(|_| rng.random::<f32>() - 0.5).collect();
    let (sub, queries) = (random_points(m, 3), random_points(n, 4));
    let idx: Vec<u32> = (0..n * k).map(|_| rng.random_range(0..m as u32)).collect();
    let run = |dev: &Device| {
        // A fresh network's mixing weights are drawn (not zero), so the term shows.
        let net = SfcNet::new(false, &w, 8, dev);
        let dt = Tensor::<2>::from_data(TensorData::new(desc.clone(), [m, d]), dev);
        let b = net.query_values(dt, positions_tensor(&sub, dev));
        let (l, disp) = net.answer(b, positions_tensor(&queries, dev), index_tensor(&idx, dev), k);
        let mut out = l.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        out.extend(host(disp));
        out
    };
    let (fused, tensors) = (run(&dev), run(&ad));
    let worst = fused.iter().zip(&tensors).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "the fused plane term differs by {worst}");
    let without = {
        let mut plain = w;
        plain.query_planes = 0;
        let net = SfcNet::new(false, &plain, 8, &dev);
        let dt = Tensor::<2>::from_data(TensorData::new(desc.clone(), [m, d]), &dev);
        let b = net.query_values(dt, positions_tensor(&sub, &dev));
        net.answer(b, positions_tensor(&queries, &dev), index_tensor(&idx, &dev), k)
            .0
            .into_data()
            .convert::<f32>()
            .try_to_vec::<f32>()
            .unwrap()
    };
    let moved = fused.iter().zip(&without).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(moved > 1e-3, "the plane term changed nothing ({moved})");
}

#[test]
fn a_training_step_moves_every_layer() {
    // Regression: the graph max once cut the gradient of every intermediate tensor (it asked
    // `is_require_grad`, true only for leaves), so a step trained the query layer and heads and
    // left the backbone as initialised. One step must change the backbone's descriptors too.
    use burn::module::Module;
    use sfcnet::detect::learned::graph::Graph;
    use sfcnet::detect::learned::train::{TrainConfig, training_step};
    let dev = device("flex").unwrap();
    let ad = dev.clone().autodiff();
    let (pts, dist) = noisy_box(3000, 12);
    let lab = sfcnet::groundtruth::oracle::Labels {
        sharp: dist.iter().map(|&d| d <= 0.03).collect(),
        displacement: vec![[0.0; 3]; pts.len()],
        distance: dist.clone(),
    };
    let cfg = TrainConfig::new(ModelConfig::new(Backbone::Dgcnn));
    let net = SfcNet::new(false, &cfg.model.widths, 4, &ad);
    let descriptors = |net: &SfcNet| {
        let (input, _) = sfcnet::detect::learned::input::subsample_input(&pts, &cfg.model).unwrap();
        let t = input.tensors(&[], &Graph { k: 1, idx: Vec::new() }, &dev);
        host(net.descriptors(&t, cfg.model.k, cfg.model.k_ctx, cfg.model.k_patch))
    };
    let before = descriptors(&net.valid());
    let mut optim = burn::optim::AdamConfig::new().init();
    let (net, _, _, _) = training_step(net, &mut optim, &cfg, (&pts, &lab), (0, 1), 1e-3, &ad).unwrap();
    let after = descriptors(&net.valid());
    let moved = before.iter().zip(&after).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(moved > 1e-4, "the backbone's descriptors moved by {moved} in a training step");
}

#[test]
fn tiling_does_not_change_any_answer() {
    // (backbone, shape features): the features are computed before the cut, so they too must
    // not change anything.
    // Query planes are computed per subsample point inside the tile, with the descriptors.
    let kinds = [
        (Backbone::Dgcnn, false, 0),
        (Backbone::Dgcnn, true, 0),
        (Backbone::Dgcnn, false, 4),
        (Backbone::PcpNet, false, 0),
    ];
    for ((backbone, features, planes), dev) in
        kinds.into_iter().flat_map(|b| backends().into_iter().map(move |d| (b, d)))
    {
        let mut cfg = ModelConfig::new(backbone);
        cfg.widths.shape_features = features;
        cfg.widths.query_planes = planes;
        let net = SfcNet::new(backbone == Backbone::PcpNet, &cfg.widths, 5, &dev);
        let pts = box_cloud(6000, 1);
        let whole = infer(&net, &cfg, &pts, usize::MAX, 1, &dev).unwrap();
        let tiled = infer(&net, &cfg, &pts, 150, 1, &dev).unwrap();
        assert_eq!(whole.tiles, 1);
        assert!(tiled.tiles > 8, "{} tiles", tiled.tiles);
        let worst = whole.logits.iter().zip(&tiled.logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{backbone:?}: logits differ by {worst}");
        let worst_d = whole
            .displacement
            .iter()
            .zip(&tiled.displacement)
            .flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()))
            .fold(0.0f32, f32::max);
        assert!(worst_d < 1e-5, "{backbone:?}: displacements differ by {worst_d}");
    }
}

#[test]
fn model_file_round_trips_and_refuses_damage() {
    for dev in backends() {
        model_file_on(dev);
    }
}

fn model_file_on(dev: Device) {
    let mut with_features = ModelConfig::new(Backbone::Dgcnn);
    with_features.widths.shape_features = true;
    let net = SfcNet::new(false, &with_features.widths, 3, &dev);
    let (back, m) = file::from_bytes(&file::to_bytes(&net, &meta(with_features)).unwrap(), "f.sfm", &dev).unwrap();
    assert_eq!(m.config, with_features);
    let pts = box_cloud(2000, 2);
    assert_eq!(
        infer(&net, &with_features, &pts, usize::MAX, 1, &dev).unwrap(),
        infer(&back, &with_features, &pts, usize::MAX, 1, &dev).unwrap()
    );

    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let net = SfcNet::new(false, &cfg.widths, 11, &dev);
    let bytes = file::to_bytes(&net, &meta(cfg)).unwrap();
    let (back, m) = file::from_bytes(&bytes, "test.sfm", &dev).unwrap();
    assert_eq!(m.config, cfg);
    let pts = box_cloud(3000, 2);
    let a = infer(&net, &cfg, &pts, usize::MAX, 1, &dev).unwrap();
    let b = infer(&back, &cfg, &pts, usize::MAX, 1, &dev).unwrap();
    assert_eq!(a, b);

    let err = |b: &[u8]| file::from_bytes(b, "test.sfm", &dev).expect_err("must fail").to_string();
    let e = err(&bytes[..bytes.len() / 2]);
    assert!(e.contains("test.sfm") && e.contains("truncated"), "{e}");
    let mut flipped = bytes.clone();
    let at = bytes.len() - 100;
    flipped[at] ^= 0x10;
    let e = err(&flipped);
    assert!(e.contains("checksum"), "{e}");
    let e = err(b"PK\x03\x04 this is a zip file");
    assert!(e.contains("not an sfcnet model"), "{e}");
    let e = err(&[]);
    assert!(e.contains("not an sfcnet model"), "{e}");
    // A consistent file (good checksum) whose configuration does not fit its parameters.
    let mut wide = cfg;
    wide.widths.channels = 32;
    let small = SfcNet::new(false, &wide.widths, 11, &dev);
    let mut lying = file::to_bytes(&small, &meta(cfg)).unwrap();
    let e = err(&lying);
    assert!(e.contains("do not fit"), "{e}");
    // Extra bytes after the checksum.
    lying = bytes.clone();
    lying.push(0);
    let e = err(&lying);
    assert!(e.contains("unexpected bytes"), "{e}");
    // Found by fuzzing (fuzz/corpus/model/float-parameter-stored-as-u32.sfm): a float parameter stored with an
    // integer dtype made burn panic while loading; now it is refused with a message.
    let e = err(&with_first_tensor(&bytes, |_, shape| (burn_pack::DType::U32, shape)));
    assert!(e.contains("parameters") && e.contains("U32"), "{e}");
}

/// The model file `bytes` with its first parameter tensor's dtype and shape replaced by
/// `change`, its bytes kept, and a right checksum: damage past every integrity check (burn's
/// container itself refuses a shape that does not match the bytes).
fn with_first_tensor(
    bytes: &[u8],
    change: impl Fn(burn_pack::DType, Vec<usize>) -> (burn_pack::DType, Vec<usize>),
) -> Vec<u8> {
    let hlen = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    let at = 20 + hlen;
    let plen = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let payload = burn::tensor::Bytes::from_bytes_vec(bytes[at + 8..at + 8 + plen].to_vec());
    let mut tensors = burn_pack::Reader::from_bytes(payload).unwrap().into_tensors().unwrap();
    let first = tensors.remove(0);
    let (name, dtype, shape, id, data) = first.into_parts().unwrap();
    let (dtype, shape) = change(dtype, shape.as_slice().to_vec());
    tensors.insert(0, burn_pack::Tensor::new(name, dtype, shape, id, data));
    let payload = burn_pack::Writer::new(tensors).into_bytes().unwrap();
    let mut out = bytes[..at].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

#[test]
fn same_seed_same_network() {
    let dev = Device::flex();
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let pts = box_cloud(2000, 3);
    let run = |seed| infer(&SfcNet::new(false, &cfg.widths, seed, &dev), &cfg, &pts, usize::MAX, 1, &dev).unwrap();
    let (a, b, c) = (run(7), run(7), run(8));
    assert!(a == b, "same seed, different networks");
    assert!(a != c, "different seeds, same network");
}

#[test]
fn bad_clouds_give_errors() {
    let dev = Device::flex();
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let net = SfcNet::new(false, &cfg.widths, 1, &dev);
    let det = LearnedDetector::new(net, meta(cfg), dev);
    assert!(sfcnet::detect::Detector::detect(&det, &[]).is_err());
    let e = sfcnet::detect::Detector::detect(&det, &[[0.0, f32::NAN, 0.0]]).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
    // One and two points work (every graph row padded).
    let one = sfcnet::detect::Detector::detect(&det, &[[0.1, 0.2, 0.3]]).unwrap();
    assert_eq!(one.len(), 1);
    let two = sfcnet::detect::Detector::detect(&det, &[[0.1, 0.2, 0.3], [0.5, 0.5, 0.5]]).unwrap();
    assert_eq!(two.len(), 2);
}

#[allow(dead_code)]
fn _int_tensor_type_check(d: &Device) -> Tensor<1, Int> {
    index_tensor(&[0], d)
}

/// Trains on the three hand-made fixtures; returns the final network's answer on a box.
fn short_run(
    dir: &std::path::Path,
    stop_after: Option<usize>,
    resume: bool,
    dev: &Device,
) -> sfcnet::detect::learned::input::RawOutput {
    short_run_with(dir, stop_after, resume, dev, |_| {}).unwrap();
    let (net, meta) = file::load(&dir.join("m.sfm.ckpt/net.sfm"), dev).unwrap();
    infer(&net, &meta.config, &box_cloud(3000, 4), usize::MAX, 1, dev).unwrap()
}

/// The short run on the fixtures with `tweak` applied to its configuration.
fn short_run_with(
    dir: &std::path::Path,
    stop_after: Option<usize>,
    resume: bool,
    dev: &Device,
    tweak: impl Fn(&mut sfcnet::detect::learned::train::TrainConfig),
) -> Result<(), sfcnet::detect::learned::LearnedError> {
    use sfcnet::detect::learned::train::{TrainConfig, TrainRun, train};
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let mut cfg = TrainConfig::new(ModelConfig::new(Backbone::Dgcnn));
    cfg.epochs = 2;
    cfg.warmup = 2;
    cfg.points = (3000, 4000);
    cfg.val_models = 1;
    cfg.checkpoint_every = 100;
    tweak(&mut cfg);
    let run = TrainRun { data: data.clone(), val: data, out: dir.join("m.sfm"), resume, stop_after };
    train(&run, &cfg, dev, |_, _, _| {}, |_| {}).map(|_| ())
}

#[test]
fn a_model_trained_without_displacement_moves_no_point() {
    // The no-displacement ablation: its head is never trained, so the model file must say so
    // and inference must predict zero vectors (not the untrained head's output).
    let dev = device("flex").unwrap();
    let dir = tempfile::tempdir().unwrap();
    short_run_with(dir.path(), None, false, &dev, |c| {
        c.epochs = 1;
        c.displacement = false;
    })
    .unwrap();
    let det = LearnedDetector::from_file(&dir.path().join("m.sfm"), dev.clone()).unwrap();
    assert!(!det.meta().config.displacement);
    let pts = box_cloud(3000, 4);
    let raw = det.raw(&pts).unwrap();
    assert!(raw.displacement.iter().all(|d| *d == [0.0; 3]));
    // The same weights with the flag set do move points: the zeros come from the flag.
    let cfg = ModelConfig { displacement: true, ..det.meta().config };
    let moved = infer(det.net(), &cfg, &pts, usize::MAX, 1, &dev).unwrap();
    assert!(moved.displacement.iter().any(|d| d.iter().any(|c| c.abs() > 1e-6)));
}

#[test]
fn fine_tuning_starts_from_the_given_model() {
    let dev = device("flex").unwrap();
    let base = tempfile::tempdir().unwrap();
    // A plain model (no shape features), and fine-tunes that keep it plain unless they add
    // the features on purpose.
    short_run_with(base.path(), None, false, &dev, |c| {
        c.epochs = 1;
        c.model.widths.shape_features = false;
    })
    .unwrap();
    let init = base.path().join("m.sfm");
    let (net0, meta0) = file::load(&init, &dev).unwrap();
    let pts = box_cloud(3000, 4);
    let before = infer(&net0, &meta0.config, &pts, usize::MAX, 1, &dev).unwrap();
    // A negligible learning rate: the fine-tuned network answers like the one it started from
    // (a fresh network from another seed would not).
    let tuned = tempfile::tempdir().unwrap();
    short_run_with(tuned.path(), None, false, &dev, |c| {
        c.epochs = 1;
        c.lr = 1e-12;
        c.lr_min = 1e-12;
        c.seed = 99;
        c.model.widths.shape_features = false;
        c.init = Some(init.clone());
    })
    .unwrap();
    let (net1, meta1) = file::load(&tuned.path().join("m.sfm"), &dev).unwrap();
    let after = infer(&net1, &meta1.config, &pts, usize::MAX, 1, &dev).unwrap();
    let worst = before.logits.iter().zip(&after.logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "fine-tuned network moved by {worst}");
    // Shape features added to a model trained without them: recorded, and (zero weights on
    // them at the start) the same answers at a negligible learning rate.
    let featured = tempfile::tempdir().unwrap();
    short_run_with(featured.path(), None, false, &dev, |c| {
        c.epochs = 1;
        c.lr = 1e-12;
        c.lr_min = 1e-12;
        c.model.widths.shape_features = true;
        c.init = Some(init.clone());
    })
    .unwrap();
    let (net3, meta3) = file::load(&featured.path().join("m.sfm"), &dev).unwrap();
    assert!(meta3.config.widths.shape_features);
    let with = infer(&net3, &meta3.config, &pts, usize::MAX, 1, &dev).unwrap();
    let worst = before.logits.iter().zip(&with.logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "adding shape features moved the network by {worst}");
    // At a real learning rate the new weights train: the same fine-tune with and without the
    // features (identical until their weights move) ends elsewhere.
    let tune = |features: bool| {
        let d = tempfile::tempdir().unwrap();
        short_run_with(d.path(), Some(3), false, &dev, |c| {
            c.model.widths.shape_features = features;
            c.init = Some(init.clone());
        })
        .unwrap();
        let (net, meta) = file::load(&d.path().join("m.sfm.ckpt/net.sfm"), &dev).unwrap();
        infer(&net, &meta.config, &pts, usize::MAX, 1, &dev).unwrap().logits
    };
    assert_ne!(tune(true), tune(false), "the shape-feature weights received no gradient");
    // Query planes likewise: recorded, the same answers at first, then their weights train.
    let planed = |lr: Option<f64>, planes: usize| {
        let d = tempfile::tempdir().unwrap();
        short_run_with(d.path(), lr.map_or(Some(3), |_| None), false, &dev, |c| {
            if let Some(lr) = lr {
                (c.epochs, c.lr, c.lr_min) = (1, lr, lr);
            }
            c.model.widths.query_planes = planes;
            c.model.widths.shape_features = false;
            c.init = Some(init.clone());
        })
        .unwrap();
        let file = if lr.is_some() { "m.sfm" } else { "m.sfm.ckpt/net.sfm" };
        let (net, meta) = file::load(&d.path().join(file), &dev).unwrap();
        assert_eq!(meta.config.widths.query_planes, planes);
        infer(&net, &meta.config, &pts, usize::MAX, 1, &dev).unwrap().logits
    };
    let still = planed(Some(1e-12), 5);
    let worst = before.logits.iter().zip(&still).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "adding query planes moved the network by {worst}");
    assert_ne!(planed(None, 5), planed(None, 0), "the query planes' weights received no gradient");
    // The neighbourhoods are the run's (no parameter depends on them), the layer shapes the
    // file's: a finer voxel is taken, a different width is not.
    let finer = tempfile::tempdir().unwrap();
    short_run_with(finer.path(), Some(1), false, &dev, |c| {
        c.model.voxel = 0.025;
        c.model.k_query = 12;
        c.model.widths.channels = 8;
        c.model.widths.shape_features = false;
        c.init = Some(init.clone());
    })
    .unwrap();
    let (_, meta2) = file::load(&finer.path().join("m.sfm.ckpt/net.sfm"), &dev).unwrap();
    assert_eq!((meta2.config.voxel, meta2.config.k_query), (0.025, 12));
    assert_eq!(meta2.config.widths, meta0.config.widths);
    // A model of the other backbone cannot start the run.
    let other = tempfile::tempdir().unwrap();
    let err = short_run_with(other.path(), None, false, &dev, |c| {
        c.model = ModelConfig::new(Backbone::PcpNet);
        c.init = Some(init.clone());
    })
    .unwrap_err();
    assert!(err.to_string().contains("--init") && err.to_string().contains("m.sfm"), "{err}");
}

#[test]
fn training_is_deterministic_and_resumes_exactly() {
    for dev in backends() {
        resume_on(&dev);
    }
}

fn resume_on(dev: &Device) {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let full = short_run(a.path(), None, false, dev);
    // Interrupted after 4 of 6 steps (inside the second epoch), then resumed.
    let _ = short_run(b.path(), Some(4), false, dev);
    let resumed = short_run(b.path(), None, true, dev);
    let worst = full.logits.iter().zip(&resumed.logits).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "resumed run differs by {worst}");
    // The run wrote its log, plot and best model.
    for f in ["m.sfm", "m.sfm.csv", "m.sfm.png"] {
        assert!(a.path().join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(a.path().join("m.sfm.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}

/// The short run with `tweak`, whose best model must record `value` under `field` of its
/// training configuration; returns the final network's logits on a box.
fn short_run_recording(
    dev: &Device,
    field: &str,
    value: serde_json::Value,
    tweak: impl Fn(&mut sfcnet::detect::learned::train::TrainConfig),
) -> Vec<f32> {
    let d = tempfile::tempdir().unwrap();
    short_run_with(d.path(), None, false, dev, tweak).unwrap();
    let (_, best) = file::load(&d.path().join("m.sfm"), dev).unwrap();
    assert_eq!(best.training["config"][field], value, "{field} not recorded");
    let (net, meta) = file::load(&d.path().join("m.sfm.ckpt/net.sfm"), dev).unwrap();
    infer(&net, &meta.config, &box_cloud(3000, 4), usize::MAX, 1, dev).unwrap().logits
}

#[test]
fn grid_jitter_is_seeded_and_changes_the_training() {
    let dev = backends().remove(0);
    let run = |jitter: bool| short_run_recording(&dev, "grid_jitter", jitter.into(), |c| c.grid_jitter = jitter);
    let (a, b, plain) = (run(true), run(true), run(false));
    assert_eq!(a, b, "the same seed gives the same jittered run");
    assert_ne!(a, plain, "jitter did not change the subsamples trained on");
}

#[test]
fn focal_loss_is_recorded_and_changes_the_training() {
    let dev = backends().remove(0);
    let run = |gamma: f64| short_run_recording(&dev, "focal_gamma", gamma.into(), |c| c.focal_gamma = gamma);
    assert_ne!(run(2.0), run(0.0), "the focal term did not change the gradient");
    for bad in [-1.0, f64::NAN, 11.0] {
        let d = tempfile::tempdir().unwrap();
        let err = short_run_with(d.path(), None, false, &dev, |c| c.focal_gamma = bad).unwrap_err().to_string();
        assert!(err.contains("focal_gamma"), "{err}");
    }
}

#[test]
fn a_noise_range_out_of_order_or_not_finite_is_refused() {
    let dev = backends().remove(0);
    type Set = fn(&mut sfcnet::detect::learned::train::TrainConfig);
    let bad: [(Set, &str); 4] = [
        (|c| (c.noise_min, c.noise_max) = (0.03, 0.02), "noise_min 0.03"),
        (|c| c.noise_max = f32::INFINITY, "noise_max inf"),
        (|c| c.noise_min = -0.01, "noise_min -0.01"),
        (|c| c.val_noise = f32::NAN, "val_noise NaN"),
    ];
    for (set, name) in bad {
        let d = tempfile::tempdir().unwrap();
        let err = short_run_with(d.path(), None, false, &dev, set).unwrap_err().to_string();
        assert!(err.contains(name), "{name}: {err}");
    }
}

#[test]
fn files_without_the_noise_range_read_as_before() {
    // A configuration written before `noise_min` and `val_noise` existed.
    use sfcnet::detect::learned::train::TrainConfig;
    let cfg = TrainConfig::new(ModelConfig::new(Backbone::Dgcnn));
    let mut v = serde_json::to_value(&cfg).unwrap();
    let m = v.as_object_mut().unwrap();
    assert!(m.remove("noise_min").is_some() && m.remove("val_noise").is_some());
    let old: TrainConfig = serde_json::from_value(v).unwrap();
    assert_eq!((old.noise_min, old.val_noise), (0.0, 0.01));
}

/// A noisy box `[-1,1]×[-0.8,0.8]×[-0.6,0.6]` (noise U(±0.01)) and each point's distance to the
/// nearest box edge, by hand.
fn noisy_box(n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let half = [1.0f32, 0.8, 0.6];
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|_| {
            let face = rng.random_range(0..6usize);
            let mut p = [0.0f32; 3];
            for a in 0..3 {
                p[a] = (2.0 * rng.random::<f32>() - 1.0) * half[a];
            }
            p[face / 2] = if face % 2 == 0 { half[face / 2] } else { -half[face / 2] };
            p.map(|c| c + 0.01 * (2.0 * rng.random::<f32>() - 1.0))
        })
        .collect();
    (pts.clone(), pts.iter().map(|p| box_edge_distance(p, &half)).collect())
}

fn box_edge_distance(p: &[f32; 3], half: &[f32; 3]) -> f32 {
    let mut e: Vec<f32> = (0..3).map(|a| (half[a] - p[a].abs()).abs()).collect();
    e.sort_by(f32::total_cmp);
    (e[0] * e[0] + e[1] * e[1]).sqrt()
}

#[test]
fn training_defaults_are_the_shipped_models_architecture() {
    // A user's `sfcnet train` must build the network the shipped model is, so docs/results.md's
    // recipe and its timings describe what the defaults give.
    let det = LearnedDetector::embedded().unwrap();
    assert_eq!(det.meta().config, ModelConfig::new(Backbone::Dgcnn));
    let pcp = ModelConfig::new(Backbone::PcpNet);
    assert!(!pcp.widths.shape_features && pcp.validate().is_ok(), "PCPNet takes no shape features");
}

#[test]
fn embedded_model_finds_and_consolidates_box_edges() {
    let Some(_) = sfcnet::detect::learned::EMBEDDED_MODEL else {
        panic!("this build has no embedded model (models/sfcnet-dgcnn.sfm)");
    };
    let (pts, dist) = noisy_box(20_000, 8);
    for dev in backends() {
        let det = LearnedDetector::embedded_on(dev).unwrap();
        let f = sfcnet::detect::detect_cloud(&pts, &det).unwrap();
        let near: Vec<usize> = (0..pts.len()).filter(|&i| dist[i] < 0.02).collect();
        let far: Vec<usize> = (0..pts.len()).filter(|&i| dist[i] > 0.3).collect();
        let found = near.iter().filter(|&&i| f.detection.sharp[i]).count();
        let false_pos = far.iter().filter(|&&i| f.detection.sharp[i]).count();
        assert!(found * 10 >= near.len() * 8, "{found} of {} edge points found", near.len());
        assert!(false_pos * 100 <= far.len(), "{false_pos} of {} face points marked", far.len());
        let sharp: Vec<usize> = (0..pts.len()).filter(|&i| f.detection.sharp[i]).collect();
        let before: f32 = sharp.iter().map(|&i| dist[i]).sum::<f32>() / sharp.len() as f32;
        let after: f32 = sharp.iter().map(|&i| box_edge_distance(&f.consolidated[i], &[1.0, 0.8, 0.6])).sum::<f32>()
            / sharp.len() as f32;
        assert!(after < 0.8 * before, "consolidation moved sharp points from {before} to {after} from the edges");
    }
}

#[test]
fn pass_rotations_are_proper_and_spread() {
    use sfcnet::detect::learned::input::pass_rotation;
    assert_eq!(pass_rotation(0), nalgebra::Matrix3::identity());
    let rots: Vec<_> = (1..=8).map(pass_rotation).collect();
    for (p, r) in rots.iter().enumerate() {
        let err = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
        assert!(err < 1e-5 && (r.determinant() - 1.0).abs() < 1e-5, "pass {}: not a rotation", p + 1);
        // Angle from the identity, and between passes: none is a near copy of another.
        for q in rots.iter().skip(p + 1) {
            let cos = ((r.transpose() * q).trace() - 1.0) / 2.0;
            assert!(cos < 0.95, "two passes within {:.1}°", cos.acos().to_degrees());
        }
    }
}

#[test]
fn a_rotated_pass_answers_in_the_clouds_own_frame() {
    // Pass 3 runs the embedded model on the box turned by pass_rotation(3); its displacements
    // must come back turned back: consolidation then brings sharp points nearer the box's
    // analytic edges, as pass 0 does (a vector left in the turned frame points elsewhere).
    let (pts, dist) = noisy_box(20_000, 5);
    let det = LearnedDetector::embedded().unwrap();
    let cfg = det.meta().config;
    let dev = device("flex").unwrap();
    for pass in [0, 3] {
        let raw = infer_pass(det.net(), &cfg, &pts, usize::MAX, pass, 1.0, &dev).unwrap();
        let sharp: Vec<usize> = (0..pts.len()).filter(|&i| raw.logits[i] > 0.0 && dist[i] < 0.03).collect();
        assert!(sharp.len() > 1000, "pass {pass}: {} sharp points", sharp.len());
        let before = sharp.iter().map(|&i| dist[i]).sum::<f32>() / sharp.len() as f32;
        let after = sharp
            .iter()
            .map(|&i| {
                let q = [0, 1, 2].map(|c| pts[i][c] + raw.displacement[i][c]);
                box_edge_distance(&q, &[1.0, 0.8, 0.6])
            })
            .sum::<f32>()
            / sharp.len() as f32;
        assert!(after < 0.7 * before, "pass {pass}: consolidation moved points from {before} to {after}");
    }
}

#[test]
fn dense_clouds_are_subsampled_at_the_training_density() {
    // The shipped model was trained on clouds of 10k to 20k points (models/README.md), so a
    // denser cloud's subsample is thinned to that of a 15k-point one: the voxel count of the
    // first 15k points of the same random sampling, not the dense cloud's full occupancy.
    let det = LearnedDetector::embedded().unwrap();
    assert_eq!(det.thinning(), Some(15_000));
    let (dense, _) = noisy_box(150_000, 6);
    let thinned = det.raw(&dense).unwrap();
    let sparse = det.raw(&dense[..15_000]).unwrap().subsample;
    let rel = thinned.subsample as f64 / sparse as f64;
    assert!((rel - 1.0).abs() < 0.03, "thinned subsample {} against {sparse} for 15k points", thinned.subsample);
    let full = LearnedDetector::embedded().unwrap().with_thinning(None).unwrap();
    let unthinned = full.raw(&dense).unwrap();
    assert!(
        unthinned.subsample as f64 > 1.1 * thinned.subsample as f64,
        "{} vs {}",
        unthinned.subsample,
        thinned.subsample
    );
    assert_eq!(thinned.logits.len(), dense.len(), "every point is answered");
    // A cloud no larger than the target is not thinned: the same answers as without.
    let small = &dense[..12_000];
    assert_eq!(det.raw(small).unwrap(), full.raw(small).unwrap());
    assert!(LearnedDetector::embedded().unwrap().with_thinning(Some(0)).is_err());
}

#[test]
fn same_part_at_two_densities_gets_the_same_creases() {
    // Three synthetic test-split parts sampled at 10k and at 200k points (noise 0.01): the mean
    // F1 against the oracle's labels stays within 0.03 between the densities (docs/results.md
    // measures 10k against 1M on 20 parts, per part and in the mean).
    let det = LearnedDetector::embedded().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut gaps = Vec::new();
    for i in 0..3 {
        let model =
            sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(3, i), &Default::default());
        sfcnet::groundtruth::synth::write::write_model(&model, dir.path(), "m").unwrap();
        let (obj, yml) = (dir.path().join("m.obj"), dir.path().join("m_features.yml"));
        let gt = sfcnet::groundtruth::abc::load(&obj, &yml).unwrap();
        let f1 = |n: usize| {
            let params = sfcnet::eval::EvalParams { points: n, ..Default::default() };
            let p = sfcnet::eval::prepare(&obj, &gt, i, &params).unwrap();
            let f = sfcnet::detect::detect_cloud(&p.points, &det).unwrap();
            sfcnet::eval::score(&p, &f.detection.sharp, &f.consolidated, 0.0).labels.f1
        };
        gaps.push((f1(10_000), f1(200_000)));
    }
    let mean_gap = gaps.iter().map(|(a, b)| b - a).sum::<f64>() / gaps.len() as f64;
    assert!(mean_gap.abs() < 0.03, "F1 at 10k and 200k points: {gaps:?}");
}

#[test]
fn refinement_labels_the_band_better_than_the_probability_alone() {
    // The refinement re-decides labels by distance to the consolidated creases; on synthetic
    // test-split parts its labels must agree better with the oracle's (mean F1 over four
    // parts; docs/results.md measures 200), and its consolidated points must not lie farther from
    // the true curves (PtF).
    let on = LearnedDetector::embedded().unwrap();
    assert_eq!(on.refinement(), Some(sfcnet::detect::learned::refine::Refinement::default()));
    let off = LearnedDetector::embedded().unwrap().with_refinement(None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (mut f1, mut ptf) = ([0.0f64; 2], [0.0f64; 2]);
    for i in 0..4 {
        let model =
            sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(3, i), &Default::default());
        sfcnet::groundtruth::synth::write::write_model(&model, dir.path(), "m").unwrap();
        let (obj, yml) = (dir.path().join("m.obj"), dir.path().join("m_features.yml"));
        let gt = sfcnet::groundtruth::abc::load(&obj, &yml).unwrap();
        let p = sfcnet::eval::prepare(&obj, &gt, i, &Default::default()).unwrap();
        for (k, det) in [&off, &on].into_iter().enumerate() {
            let f = sfcnet::detect::detect_cloud(&p.points, det).unwrap();
            let r = sfcnet::eval::score(&p, &f.detection.sharp, &f.consolidated, 0.0);
            f1[k] += r.labels.f1 / 4.0;
            ptf[k] += r.ptf.unwrap() / 4.0;
        }
    }
    assert!(f1[1] > f1[0] + 0.003, "F1 without / with the refinement: {f1:?}");
    assert!(ptf[1] < ptf[0] * 1.02, "PtF without / with the refinement: {ptf:?}");
}

#[test]
fn backends_agree_on_the_embedded_model() {
    let devs = backends();
    if devs.len() < 2 {
        return;
    }
    let (pts, _) = noisy_box(5000, 3);
    let raw: Vec<_> = devs.into_iter().map(|d| LearnedDetector::embedded_on(d).unwrap().raw(&pts).unwrap()).collect();
    let worst = raw[0].logits.iter().zip(&raw[1].logits).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "flex and ndarray logits differ by {worst}");
}

#[test]
fn gather_max_gradient_goes_to_the_first_maximal_neighbour() {
    // d/db of Σ w ⊙ gather_max(b): each row's weight lands on the neighbour holding the
    // channel's maximum (the first one among equal values), summed over rows.
    for dev in backends() {
        let ad = dev.clone().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (m, c, k) = (40, 6, 4);
        // Values on a coarse grid, so that ties occur.
        let b: Vec<f32> = (0..m * c).map(|_| rng.random_range(0..6) as f32).collect();
        let idx: Vec<u32> = (0..m * k).map(|_| rng.random_range(0..m as u32)).collect();
        let w: Vec<f32> = (0..m * c).map(|_| rng.random::<f32>()).collect();
        let bt = Tensor::<2>::from_data(TensorData::new(b.clone(), [m, c]), &ad).require_grad();
        let wt = Tensor::<2>::from_data(TensorData::new(w.clone(), [m, c]), &ad);
        let out = gather_max(bt.clone(), index_tensor(&idx, &ad), k);
        let grads = (out * wt).sum().backward();
        let got = bt.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap();
        let mut want = vec![0f32; m * c];
        for i in 0..m {
            for ch in 0..c {
                let row = &idx[i * k..(i + 1) * k];
                let best = row.iter().map(|&j| b[j as usize * c + ch]).fold(f32::NEG_INFINITY, f32::max);
                let first = row.iter().find(|&&j| b[j as usize * c + ch] == best).unwrap();
                want[*first as usize * c + ch] += w[i * c + ch];
            }
        }
        for (g, e) in got.iter().zip(&want) {
            assert!((g - e).abs() < 1e-5, "gradient {g} vs {e}");
        }
    }
}

#[test]
fn two_view_training_is_the_loss_of_the_two_pass_mean() {
    // The loss a `views = 2` step reports, against the same loss computed by hand from the two
    // inference passes (`infer_pass` 0 and 1, the default call's views) of the same weights.
    use sfcnet::detect::learned::train::{TrainConfig, draw_cloud, training_step};
    let model = sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(1, 0), &Default::default());
    let dir = tempfile::tempdir().unwrap();
    sfcnet::groundtruth::synth::write::write_model(&model, dir.path(), "m").unwrap();
    let gt = sfcnet::groundtruth::abc::load(&dir.path().join("m.obj"), &dir.path().join("m_features.yml")).unwrap();
    let (gt, _) = gt.normalized().unwrap();
    let mc = ModelConfig::new(Backbone::Dgcnn);
    let mut c = TrainConfig::new(mc);
    c.points = (6_000, 6_000);
    c.crop = usize::MAX; // no crop: every point is in the loss with weight 1
    c.schedule.phase1_epochs = 0;
    let (pts, lab) = draw_cloud(&gt.mesh, gt.curves.clone(), &c, 5);
    let dev = device("flex").unwrap();
    let ad = dev.clone().autodiff();
    let net = SfcNet::new(false, &mc.widths, 3, &ad);
    let plain = {
        use burn::module::Module;
        net.valid()
    };
    let passes: Vec<_> = (0..2).map(|p| infer_pass(&plain, &mc, &pts, usize::MAX, p, 1.0, &dev).unwrap()).collect();
    let (mut bce, mut mse, mut sharp) = (0.0f64, 0.0f64, 0usize);
    for i in 0..pts.len() {
        let l = ((passes[0].logits[i] + passes[1].logits[i]) / 2.0) as f64;
        let y = if lab.sharp[i] { 1.0 } else { 0.0 };
        bce += l.max(0.0) - l * y + (-l.abs()).exp().ln_1p();
        if lab.sharp[i] {
            sharp += 1;
            for a in 0..3 {
                let d = (passes[0].displacement[i][a] + passes[1].displacement[i][a]) as f64 / 2.0;
                mse += ((d - lab.displacement[i][a] as f64) / mc.voxel as f64).powi(2);
            }
        }
    }
    let (bce, mse) = (bce / pts.len() as f64, mse / sharp.max(1) as f64);
    assert!(sharp > 100, "{sharp} sharp points");
    c.views = 2;
    let mut optim = burn::optim::AdamConfig::new().init();
    let (_, _, got_bce, got_mse) = training_step(net, &mut optim, &c, (&pts, &lab), (1, 9), 0.0, &ad).unwrap();
    assert!((got_bce - bce).abs() < 1e-4 * bce.max(1.0), "BCE {got_bce} against {bce} by hand");
    assert!((got_mse - mse).abs() < 1e-3 * mse.max(1.0), "MSE {got_mse} against {mse} by hand");
    // One view is not the mean of two.
    c.views = 1;
    let net = SfcNet::new(false, &mc.widths, 3, &ad);
    let (_, _, one_bce, _) = training_step(net, &mut optim, &c, (&pts, &lab), (1, 9), 0.0, &ad).unwrap();
    assert!((one_bce - bce).abs() > 1e-4, "one view gave the two-view loss");
    let d = tempfile::tempdir().unwrap();
    let err = short_run_with(d.path(), None, false, &dev, |c| c.views = 3).unwrap_err().to_string();
    assert!(err.contains("views"), "{err}");
}

#[test]
fn the_host_pass_is_the_burn_pass() {
    use sfcnet::detect::learned::graph::SubsampleIndex;
    use sfcnet::detect::learned::host::HostNet;
    use sfcnet::detect::learned::input::subsample_input;
    // The shipped model (trained weights, so activations of realistic size), a fresh network
    // of its shape, and one without shape features (the first layer sees positions only).
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sfcnet-dgcnn.sfm")).unwrap();
    for dev in backends() {
        let (trained, meta) = file::from_bytes(&bytes, "shipped", &dev).unwrap();
        let cfg = meta.config;
        let plain =
            ModelConfig { widths: sfcnet::detect::learned::Widths { shape_features: false, ..cfg.widths }, ..cfg };
        let cases = [
            (trained, cfg),
            (SfcNet::new(false, &cfg.widths, 0, &dev), cfg),
            (SfcNet::new(false, &plain.widths, 3, &dev), plain),
        ];
        for (net, cfg) in cases {
            let pts: Vec<[f32; 3]> = random_points(3000, 21).iter().map(|p| p.map(|c| c / 2.0 - 1.0)).collect();
            let (input, index): (_, SubsampleIndex) = subsample_input(&pts, &cfg).unwrap();
            let inv = 1.0 / cfg.voxel;
            let q: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|c| c * inv)).collect();
            let qg = index.graph(&q, cfg.k_query).unwrap();
            let t = input.tensors(&q, &qg, &dev);
            let desc = net.descriptors(&t, cfg.k, cfg.k_ctx, cfg.k_patch);
            let b = net.query_values(desc.clone(), t.sub.clone());
            let (l, d) = net.answer(b.clone(), t.queries.clone(), t.query_graph.clone(), cfg.k_query);
            let h = HostNet::new(&net).expect("a DGCNN network without query planes");
            let hd = h.descriptors(&input);
            let hb = h.query_values(&hd, &input.sub);
            let (hl, hdisp) = h.answer(&hb, &q, &qg);
            let close = |what: &str, want: &[f32], got: &[f32]| {
                assert_eq!(want.len(), got.len(), "{what}: lengths");
                let scale = want.iter().fold(0f32, |a, v| a.max(v.abs()));
                let worst = want.iter().zip(got).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
                assert!(worst <= 1e-4 * scale.max(1.0), "{what}: differs by {worst} (scale {scale})");
            };
            close("descriptors", &host(desc), &hd);
            close("query values", &host(b), &hb);
            close("logits", &l.into_data().try_to_vec::<f32>().unwrap(), &hl);
            close("displacements", &host(d), &hdisp);
        }
    }
    // What it does not cover keeps burn's path.
    let mut w = ModelConfig::new(Backbone::Dgcnn).widths;
    w.query_planes = 2;
    assert!(HostNet::new(&SfcNet::new(false, &w, 1, &device("flex").unwrap())).is_none());
    assert!(HostNet::new(&SfcNet::new(true, &w, 1, &device("flex").unwrap())).is_none());
}

#[test]
fn a_cloud_streamed_in_chunks_gets_the_whole_clouds_answer() {
    // The embedded model on a 20 000-point box thinned to 10 000 points (so the subsample and
    // the refinement's targets are the thinned ones a large scan gets), with three passes and
    // the refinement, and with one pass without it: a streamed detection, in chunks of any
    // size, gives every point the label, score and displacement of the whole-cloud detection.
    let pts = box_cloud(20_000, 4);
    for (passes, refine) in [(3, true), (1, false)] {
        let det = LearnedDetector::embedded()
            .unwrap()
            .with_passes(passes)
            .unwrap()
            .with_thinning(Some(10_000))
            .unwrap()
            .with_refinement(refine.then(Default::default))
            .unwrap();
        let whole = det.detect_normalized(&pts).unwrap();
        let sharp = whole.sharp_count();
        assert!(sharp > 500 && sharp < 10_000, "{sharp} sharp points on a box");
        // 4 999 leaves a last chunk of four points (padded to the rows gemm sums alike).
        for chunk in [333, 4999, 20_000] {
            let mut sampler = det.stream_sampler(pts.len()).unwrap();
            for c in pts.chunks(chunk) {
                sampler.push(c).unwrap();
            }
            let streamed = sampler.finish().unwrap();
            let mut got = sfcnet::detect::Detection::default();
            for c in pts.chunks(chunk) {
                let d = streamed.detect_chunk(c).unwrap();
                got.sharp.extend(d.sharp);
                got.score.extend(d.score);
                got.displacement.extend(d.displacement);
            }
            let diff = |a: &[f32], b: &[f32]| a.iter().zip(b).filter(|(x, y)| x != y).count();
            let ds: Vec<f32> = got.displacement.iter().flatten().copied().collect();
            let dw: Vec<f32> = whole.displacement.iter().flatten().copied().collect();
            let worst = got.score.iter().zip(&whole.score).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(
                got == whole,
                "{passes} passes, refinement {refine}, chunks of {chunk}: {} labels, {} scores (by up to {worst}), {} displacement components differ",
                got.sharp.iter().zip(&whole.sharp).filter(|(a, b)| a != b).count(),
                diff(&got.score, &whole.score),
                diff(&ds, &dw)
            );
        }
    }
    // A stream that does not hold the points it announced, and one without thinning.
    let det = LearnedDetector::embedded().unwrap();
    let mut sampler = det.stream_sampler(10).unwrap();
    assert!(sampler.push(&pts[..11]).is_err(), "more points than announced");
    let mut sampler = det.stream_sampler(10).unwrap();
    sampler.push(&pts[..9]).unwrap();
    assert!(sampler.finish().is_err(), "fewer points than announced");
    let mut sampler = det.stream_sampler(10).unwrap();
    assert!(matches!(sampler.push(&[[f32::NAN, 0.0, 0.0]]), Err(sfcnet::detect::learned::LearnedError::NonFinite(0))));
    assert!(det.with_thinning(None).unwrap().stream_sampler(10).is_err(), "no thinning");
    assert!(LearnedDetector::embedded().unwrap().stream_sampler(0).is_err(), "no point");
}
