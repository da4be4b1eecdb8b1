//! The learned detector's building blocks: the factorised EdgeConv against the edge-by-edge
//! computation, the gather-max against brute force, tiling independence, the model file's
//! integrity checks, determinism and resuming. Run on every compiled-in backend.

use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sfcnet::learned::file::{self, ModelMeta};
use sfcnet::learned::input::{index_tensor, infer, positions_tensor};
use sfcnet::learned::network::{EdgeConv, gather_max};
use sfcnet::learned::{Backbone, LearnedDetector, ModelConfig, SfcNet, device};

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
fn tiling_does_not_change_any_answer() {
    for backbone in [Backbone::Dgcnn, Backbone::PcpNet] {
        let dev = Device::flex();
        let cfg = ModelConfig::new(backbone);
        let net = SfcNet::new(backbone == Backbone::PcpNet, &cfg.widths, 5, &dev);
        let pts = box_cloud(6000, 1);
        let whole = infer(&net, &cfg, &pts, usize::MAX, &dev).unwrap();
        let tiled = infer(&net, &cfg, &pts, 150, &dev).unwrap();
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
    let dev = Device::flex();
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let net = SfcNet::new(false, &cfg.widths, 11, &dev);
    let bytes = file::to_bytes(&net, &meta(cfg)).unwrap();
    let (back, m) = file::from_bytes(&bytes, "test.sfm", &dev).unwrap();
    assert_eq!(m.config, cfg);
    let pts = box_cloud(3000, 2);
    let a = infer(&net, &cfg, &pts, usize::MAX, &dev).unwrap();
    let b = infer(&back, &cfg, &pts, usize::MAX, &dev).unwrap();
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
}

#[test]
fn same_seed_same_network() {
    let dev = Device::flex();
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let pts = box_cloud(2000, 3);
    let run = |seed| infer(&SfcNet::new(false, &cfg.widths, seed, &dev), &cfg, &pts, usize::MAX, &dev).unwrap();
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
fn short_run(dir: &std::path::Path, stop_after: Option<usize>, resume: bool) -> sfcnet::learned::input::RawOutput {
    use sfcnet::learned::train::{TrainConfig, TrainRun, train};
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/abc");
    let mut cfg = TrainConfig::new(ModelConfig::new(Backbone::Dgcnn));
    cfg.epochs = 2;
    cfg.warmup = 2;
    cfg.points = (3000, 4000);
    cfg.val_models = 1;
    cfg.checkpoint_every = 100;
    let run = TrainRun { data: data.clone(), val: data, out: dir.join("m.sfm"), resume, stop_after };
    let dev = Device::flex();
    train(&run, &cfg, &dev, |_, _, _| {}, |_| {}).unwrap();
    let (net, meta) = file::load(&dir.join("m.sfm.ckpt/net.sfm"), &dev).unwrap();
    infer(&net, &meta.config, &box_cloud(3000, 4), usize::MAX, &dev).unwrap()
}

#[test]
fn training_is_deterministic_and_resumes_exactly() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let full = short_run(a.path(), None, false);
    // Interrupted after 4 of 6 steps (inside the second epoch), then resumed.
    let _ = short_run(b.path(), Some(4), false);
    let resumed = short_run(b.path(), None, true);
    let worst = full.logits.iter().zip(&resumed.logits).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "resumed run differs by {worst}");
    // The run wrote its log, plot and best model.
    for f in ["m.sfm", "m.sfm.csv", "m.sfm.png"] {
        assert!(a.path().join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(a.path().join("m.sfm.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}
