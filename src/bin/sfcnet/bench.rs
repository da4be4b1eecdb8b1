//! `sfcnet bench`: medians of file I/O, kNN and the classic detector, with peak memory.

use std::time::Instant;

use sfcnet::PointCloud;
use sfcnet::detect::{ClassicDetector, Detector};
use sfcnet::geometry::neighbors::NeighborIndex;
use sfcnet::geometry::shapes::{example_part, sample_union};
use sfcnet::io::{Format, WriteOptions, read_cloud, write_cloud};

struct Row {
    what: String,
    n: usize,
    median_ms: f64,
    extra_mib: f64,
}

/// Median wall time in ms over `repeat` calls after one untimed call, and the peak heap bytes
/// allocated above the starting level (MiB). The untimed call is there because a
/// configuration's first calls pay for cold caches, thread pools and fresh pages: without it
/// the first learned row timed (the default call) took 127.8 ms where the same computation
/// timed later in the same run (`--thin 0` at 10k points) took 86.0.
fn time<F: FnMut()>(repeat: usize, mut f: F) -> (f64, f64) {
    let base = crate::alloc::reset_peak();
    f();
    let mut t = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let s = Instant::now();
        f();
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    let peak = crate::alloc::peak().saturating_sub(base);
    (t[t.len() / 2], peak as f64 / (1024.0 * 1024.0))
}

pub fn run(
    max_points: usize,
    repeat: usize,
    vcm_bin: Option<std::path::PathBuf>,
    compare: Option<std::path::PathBuf>,
    quiet: bool,
) -> Result<(), String> {
    let sizes: Vec<usize> = [10_000, 100_000, 1_000_000].into_iter().filter(|&n| n <= max_points).collect();
    let largest = *sizes.last().ok_or("--max-points must be at least 10000")?;
    // The compared model is read before any timing, so that a bad path fails at once.
    let compare = match compare {
        Some(path) => {
            let dev = sfcnet::detect::learned::device("flex").map_err(|e| e.to_string())?;
            let det = sfcnet::detect::learned::LearnedDetector::from_file(&path, dev)
                .map_err(|e| format!("--compare: {e}"))?;
            Some((det, path))
        }
        None => None,
    };
    let pb = sfcnet::progress::bar((sizes.len() * (2 + usize::from(compare.is_some())) + 12) as u64, "bench", quiet);
    let part = example_part();
    let clouds: Vec<Vec<[f32; 3]>> = sizes.iter().map(|&n| sample_union(&part, n, 0.2, 1)).collect();
    let mut rows = io_rows(clouds.last().cloned().unwrap_or_default(), largest, repeat, &pb)?;
    rows.extend(classic_rows(&clouds, &sizes, repeat, &pb));
    let (learned, learned_10k) = learned_rows(&clouds, &sizes, repeat, &pb)?;
    rows.extend(learned);
    let compared = match compare {
        Some((det, path)) => {
            let (r, at_10k) = default_call_rows(&det, &path.display().to_string(), &clouds, &sizes, repeat, &pb);
            rows.extend(r);
            at_10k
        }
        None => None,
    };
    rows.extend(edgeconv_rows(repeat));
    rows.extend(architecture_rows(&clouds[0], repeat)?);
    let vcm = vcm_bin.map(|bin| vcm_row(bin, &clouds[0], repeat)).transpose()?;
    let vcm_10k = vcm.as_ref().map(|r| r.median_ms);
    rows.extend(vcm);
    rows.push(oracle_row(repeat));
    rows.push(eval_row(repeat)?);
    for n in [1_000usize, 10_000, 100_000] {
        rows.push(extract_row(n, if n > 10_000 { repeat.min(3) } else { repeat }));
        pb.inc(1);
    }
    pb.inc(1);
    pb.finish_and_clear();
    println!("threads: {}, repeats: {repeat}", rayon::current_num_threads());
    println!("| operation | points | median (ms) | peak heap above start (MiB) |");
    println!("|---|---:|---:|---:|");
    for r in rows {
        println!("| {} | {} | {:.1} | {:.0} |", r.what, r.n, r.median_ms, r.extra_mib);
    }
    if let (Some(l), Some(v)) = (learned_10k, vcm_10k) {
        println!("\nlearned / CGAL VCM at 10k points: {:.1} ms / {:.1} ms = {:.3}", l, v, l / v);
    }
    if let (Some(c), Some(l)) = (compared, learned_10k) {
        println!("compared model / embedded model at 10k points: {c:.1} ms / {l:.1} ms = {:.3}", c / l);
        if let Some(v) = vcm_10k {
            println!("compared model / CGAL VCM at 10k points: {c:.1} ms / {v:.1} ms = {:.3}", c / v);
        }
    }
    Ok(())
}

/// Writing and reading every format at the largest size.
fn io_rows(
    points: Vec<[f32; 3]>,
    largest: usize,
    repeat: usize,
    pb: &indicatif::ProgressBar,
) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let big = PointCloud::try_new(points).map_err(|e| e.to_string())?;
    let cases: [(&str, &str, bool); 7] = [
        ("ply binary", "c.ply", false),
        ("ply ascii", "a.ply", true),
        ("pcd binary", "c.pcd", false),
        ("pcd ascii", "a.pcd", true),
        ("xyz", "c.xyz", true),
        ("las 1.4", "c.las", false),
        ("laz 1.4", "c.laz", false),
    ];
    for (name, file, ascii) in cases {
        let path = dir.path().join(file);
        let opts = WriteOptions { ascii, big_endian: false, ..Default::default() };
        let (w, wm) = time(repeat, || write_cloud(&path, &big, None, opts).expect("bench write"));
        rows.push(Row { what: format!("write {name}"), n: largest, median_ms: w, extra_mib: wm });
        let fmt = Format::from_path(&path);
        let (r, rm) = time(repeat, || {
            read_cloud(&path, fmt).expect("bench read");
        });
        rows.push(Row { what: format!("read {name}"), n: largest, median_ms: r, extra_mib: rm });
        pb.inc(1);
    }
    Ok(rows)
}

/// kNN and the classic detector at every size.
fn classic_rows(clouds: &[Vec<[f32; 3]>], sizes: &[usize], repeat: usize, pb: &indicatif::ProgressBar) -> Vec<Row> {
    let mut rows = Vec::new();
    for (cloud, &n) in clouds.iter().zip(sizes) {
        let (t, m) = time(repeat, || {
            let idx = NeighborIndex::new(cloud).expect("bench index");
            idx.knn_all(16).expect("bench knn");
        });
        rows.push(Row { what: "kNN k=16 (build + query all)".into(), n, median_ms: t, extra_mib: m });
        pb.inc(1);
        let det = ClassicDetector::default();
        let k = det.params.k;
        let (t, m) = time(repeat, || {
            det.detect(cloud).expect("bench detect");
        });
        rows.push(Row {
            what: format!("classic detector k={k} (kNN + covariance + threshold)"),
            n,
            median_ms: t,
            extra_mib: m,
        });
        pb.inc(1);
    }
    rows
}

/// The learned detector at every size, with thinning off, its variants and the accuracy
/// setting; and its median at 10k points (the ratio to CGAL VCM's).
fn learned_rows(
    clouds: &[Vec<[f32; 3]>],
    sizes: &[usize],
    repeat: usize,
    pb: &indicatif::ProgressBar,
) -> Result<(Vec<Row>, Option<f64>), String> {
    let (mut rows, learned_10k) = default_call_rows(&learned_detector()?, "embedded model", clouds, sizes, repeat, pb);
    // Thinning (the default) against every voxel on the largest cloud, which it subsamples.
    if let (Some(cloud), Some(&n)) = (clouds.last(), sizes.last()) {
        let full = learned_detector()?.with_thinning(None).map_err(|e| e.to_string())?;
        let (t, m) = time(if n >= 1_000_000 { repeat.min(3) } else { repeat }, || {
            sfcnet::detect::detect_cloud(cloud, &full).expect("bench learned, --thin 0");
        });
        rows.push(Row {
            what: "learned detector, embedded model, --thin 0 (every voxel)".into(),
            n,
            median_ms: t,
            extra_mib: m,
        });
    }
    // Variants on the smallest and the largest cloud: the network alone (the band refinement's
    // cost), and one pass (the plain network) against the default's two.
    let variants = [
        (learned_detector()?.with_refinement(None).map_err(|e| e.to_string())?, "--refine false (the network alone)"),
        (learned_detector()?.with_passes(1).map_err(|e| e.to_string())?, "--passes 1 (the plain network)"),
    ];
    let ends: Vec<usize> = if sizes.len() > 1 { vec![0, sizes.len() - 1] } else { vec![0] };
    for (det, label) in &variants {
        for &i in &ends {
            let n = sizes[i];
            let (t, m) = time(if n >= 1_000_000 { repeat.min(3) } else { repeat }, || {
                sfcnet::detect::detect_cloud(&clouds[i], det).expect("bench learned variant");
            });
            rows.push(Row {
                what: format!("learned detector, embedded model, {label}"),
                n,
                median_ms: t,
                extra_mib: m,
            });
        }
    }
    // The accuracy setting (docs/results.md, Table 2): four test-time passes at 10k points.
    let four = learned_detector()?.with_passes(4).map_err(|e| e.to_string())?;
    let (t, m) = time(repeat, || {
        sfcnet::detect::detect_cloud(&clouds[0], &four).expect("bench learned, 4 passes");
    });
    rows.push(Row {
        what: "learned detector, embedded model, --passes 4".into(),
        n: sizes[0],
        median_ms: t,
        extra_mib: m,
    });
    Ok((rows, learned_10k))
}

/// A learned detector at the default call (detect + consolidate) at every size, and its median
/// at 10k points.
fn default_call_rows(
    det: &sfcnet::detect::learned::LearnedDetector,
    name: &str,
    clouds: &[Vec<[f32; 3]>],
    sizes: &[usize],
    repeat: usize,
    pb: &indicatif::ProgressBar,
) -> (Vec<Row>, Option<f64>) {
    let mut rows = Vec::new();
    let mut at_10k = None;
    for (cloud, &n) in clouds.iter().zip(sizes) {
        let (t, m) = time(if n >= 1_000_000 { repeat.min(3) } else { repeat }, || {
            sfcnet::detect::detect_cloud(cloud, det).expect("bench learned");
        });
        if n == 10_000 {
            at_10k = Some(t);
        }
        rows.push(Row {
            what: format!("learned detector, {name} (detect + consolidate)"),
            n,
            median_ms: t,
            extra_mib: m,
        });
        pb.inc(1);
    }
    (rows, at_10k)
}

/// CGAL VCM at 10k points (a separate process with text I/O).
fn vcm_row(bin: std::path::PathBuf, cloud: &[[f32; 3]], repeat: usize) -> Result<Row, String> {
    let vcm = crate::vcm::VcmDetector { bin, offset: 0.1, convolution: 0.05, threshold: 0.16 };
    // One untimed run first, so that a missing or failing harness is an error, not a panic.
    sfcnet::detect::detect_cloud(cloud, &vcm).map_err(|e| format!("--vcm-bin: {e}"))?;
    let (t, m) = time(repeat.min(3), || {
        sfcnet::detect::detect_cloud(cloud, &vcm).expect("bench vcm");
    });
    Ok(Row {
        what: "CGAL VCM (R 0.1, r 0.05; separate process, text I/O)".into(),
        n: 10_000,
        median_ms: t,
        extra_mib: m,
    })
}

/// The embedded model, or (in a build without one) an untrained network of the default
/// configuration, which costs the same.
fn learned_detector() -> Result<sfcnet::detect::learned::LearnedDetector, String> {
    use sfcnet::detect::learned::{Backbone, LearnedDetector, ModelConfig, ModelMeta, SfcNet};
    if let Ok(d) = LearnedDetector::embedded() {
        return Ok(d);
    }
    let cfg = ModelConfig::new(Backbone::Dgcnn);
    let dev = burn::tensor::Device::flex();
    let net = SfcNet::new(false, &cfg.widths, 1, &dev);
    Ok(LearnedDetector::new(net, ModelMeta { config: cfg, threshold: 0.5, training: serde_json::Value::Null }, dev))
}

/// One EdgeConv layer (64 → 64 channels, k = 16) on 8000 points: factorised against edge by
/// edge, the design choice of `sfcnet::detect::learned::network`.
fn edgeconv_rows(repeat: usize) -> Vec<Row> {
    use rand::{RngExt, SeedableRng};
    use sfcnet::detect::learned::input::{index_tensor, positions_tensor};
    use sfcnet::detect::learned::network::EdgeConv;
    let dev = burn::tensor::Device::flex();
    let (m, c, k) = (8000usize, 64usize, 16usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<[f32; 3]> = (0..m).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
    let idx = NeighborIndex::new(&pts).expect("bench index").knn_all(k).expect("bench knn").indices;
    let f: Vec<f32> = (0..m * c).map(|_| rng.random::<f32>() - 0.5).collect();
    let layer = EdgeConv::new(c, c, &mut rng, &dev);
    let feat = burn::tensor::Tensor::<2>::from_data(burn::tensor::TensorData::new(f.clone(), [m, c]), &dev);
    let mut rows = Vec::new();
    for (name, naive) in [
        ("EdgeConv 64→64, k=16: factorised (A_i + max_j B_j)", false),
        ("EdgeConv 64→64, k=16: edge by edge (baseline)", true),
    ] {
        let (t, mem) = time(repeat, || {
            let x = positions_tensor(&pts, &dev);
            let g = index_tensor(&idx, &dev);
            let y = if naive {
                layer.forward_naive(Some(feat.clone()), x, g, k)
            } else {
                layer.forward(Some(feat.clone()), x, g, k)
            };
            let _ = sfcnet::detect::learned::input::to_vec(y).expect("bench readback");
        });
        rows.push(Row { what: name.into(), n: m, median_ms: t, extra_mib: mem });
    }
    // The max over graph neighbours alone, forward and with its backward pass.
    use sfcnet::detect::learned::network::{gather_max, gather_max_reduce};
    let ad = dev.clone().autodiff();
    type Gm = fn(burn::tensor::Tensor<2>, burn::tensor::Tensor<1, burn::tensor::Int>, usize) -> burn::tensor::Tensor<2>;
    let ways: [(&str, Gm); 2] =
        [("host max, gather for the gradient", gather_max), ("select + max_dim (baseline)", gather_max_reduce)];
    for (backward, d) in [(false, &dev), (true, &ad)] {
        for (name, gm) in ways {
            let (t, mem) = time(repeat, || {
                let b = burn::tensor::Tensor::<2>::from_data(burn::tensor::TensorData::new(f.clone(), [m, c]), d);
                let b = if backward { b.require_grad() } else { b };
                let y = gm(b.clone(), index_tensor(&idx, d), k);
                if backward {
                    let g = y.sum().backward();
                    let _ = b.grad(&g).map(|g| g.into_data());
                } else {
                    let _ = y.into_data();
                }
            });
            let what =
                format!("max over k=16 neighbours, 64 channels{}: {name}", if backward { ", + backward" } else { "" });
            rows.push(Row { what, n: m, median_ms: t, extra_mib: mem });
        }
    }
    rows
}

/// The architectures `sfcnet train` offers, untrained (the cost does not depend on the
/// weights): one pass at 10k points, and one training step (forward, backward, Adam) on a
/// cloud drawn as training draws it; the default widths first, as the baseline.
fn architecture_rows(cloud: &[[f32; 3]], repeat: usize) -> Result<Vec<Row>, String> {
    use sfcnet::detect::learned::train::{TrainConfig, draw_cloud, training_step};
    use sfcnet::detect::learned::{Backbone, LearnedDetector, ModelConfig, ModelMeta, SfcNet};
    let model = sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(1, 0), &Default::default());
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    sfcnet::groundtruth::synth::write::write_model(&model, dir.path(), "m").map_err(|e| e.to_string())?;
    let gt = sfcnet::groundtruth::abc::load(&dir.path().join("m.obj"), &dir.path().join("m_features.yml"))
        .map_err(|e| e.to_string())?;
    let (gt, _) = gt.normalized().map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for (name, channels, features, planes) in [
        ("128 channels, shape features (default)", 128, true, 0),
        ("96 channels, shape features", 96, true, 0),
        ("64 channels", 64, false, 0),
        ("128 channels, shape features, query planes 8", 128, true, 8),
    ] {
        let mut model = ModelConfig::new(Backbone::Dgcnn);
        (model.widths.channels, model.widths.shape_features, model.widths.query_planes) = (channels, features, planes);
        let dev = burn::tensor::Device::flex();
        let meta = ModelMeta { config: model, threshold: 0.5, training: serde_json::Value::Null };
        // One pass, so that the rows compare one run of each architecture.
        let det = LearnedDetector::new(SfcNet::new(false, &model.widths, 1, &dev), meta, dev)
            .with_passes(1)
            .map_err(|e| e.to_string())?;
        let (t, m) = time(repeat, || {
            sfcnet::detect::detect_cloud(cloud, &det).expect("bench architecture");
        });
        rows.push(Row {
            what: format!("learned detector, untrained, {name}, one pass"),
            n: cloud.len(),
            median_ms: t,
            extra_mib: m,
        });
        let mut c = TrainConfig::new(model);
        c.points = (10_000, 10_000);
        let (pts, lab) = draw_cloud(&gt.mesh, gt.curves.clone(), &c, 3);
        let ad = burn::tensor::Device::flex().autodiff();
        let mut net = Some(SfcNet::new(false, &model.widths, 1, &ad));
        let mut optim = burn::optim::AdamConfig::new().init();
        let (t, m) = time(repeat, || {
            let n = net.take().expect("bench net");
            let (n, _, _, _) = training_step(n, &mut optim, &c, (&pts, &lab), (0, 1), 1e-3, &ad).expect("bench step");
            net = Some(n);
        });
        rows.push(Row {
            what: format!("training step (forward + backward + Adam), one cloud, {name}"),
            n: pts.len(),
            median_ms: t,
            extra_mib: m,
        });
    }
    Ok(rows)
}

/// The oracle on 10k points and 100 curves of all four types (the sizing of a typical ABC part).
fn oracle_row(repeat: usize) -> Row {
    use rand::{RngExt, SeedableRng};
    use sfcnet::geometry::curves::SharpCurve;
    use sfcnet::geometry::curves::{BSpline, CircleArc, EllipseArc, Segment, V3};
    use sfcnet::groundtruth::oracle::{CurveIndex, INDEX_SPACING, label};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut v = |s: f64| V3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s));
    let mut curves = Vec::new();
    for i in 0..100 {
        let (c, x0, y0) = (v(0.8), v(1.0).normalize(), v(1.0));
        let y = x0.cross(&y0).normalize();
        curves.push(match i % 4 {
            0 => SharpCurve::Segment(Segment { a: c, b: c + v(0.4) }),
            1 => SharpCurve::Circle(CircleArc::full(c, 0.1, x0, y)),
            2 => SharpCurve::Ellipse(EllipseArc {
                center: c,
                a: 0.15,
                b: 0.05,
                x_axis: x0,
                y_axis: y,
                start: 0.0,
                sweep: 4.0,
            }),
            _ => {
                let poles: Vec<V3> = (0..5).map(|_| c + v(0.2)).collect();
                let knots = [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0];
                SharpCurve::BSpline(BSpline::new(3, &knots, &poles, None, false).expect("valid spline"))
            }
        });
    }
    let pts: Vec<[f32; 3]> = (0..10_000).map(|_| v(1.0)).map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
    let index = CurveIndex::new(curves, INDEX_SPACING);
    let (t, m) = time(repeat, || {
        label(&pts, &index, 0.03);
    });
    Row { what: "oracle: label 10k points against 100 curves".into(), n: 10_000, median_ms: t, extra_mib: m }
}

/// One evaluation step on a synthetic model: sample 10k points, add noise, label with the
/// oracle, run the classic detector and score it (what `sfcnet eval` does per cloud).
fn eval_row(repeat: usize) -> Result<Row, String> {
    use sfcnet::eval::{EvalParams, prepare, score};
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let model = sfcnet::groundtruth::synth::generate(sfcnet::groundtruth::synth::model_seed(3, 0), &Default::default());
    sfcnet::groundtruth::synth::write::write_model(&model, dir.path(), "m").map_err(|e| e.to_string())?;
    let (obj, yml) = (dir.path().join("m.obj"), dir.path().join("m_features.yml"));
    let gt = sfcnet::groundtruth::abc::load(&obj, &yml).map_err(|e| e.to_string())?;
    let params = EvalParams::default();
    let det = ClassicDetector::default();
    let (t, m) = time(repeat, || {
        let p = prepare(&obj, &gt, 0, &params).expect("bench prepare");
        let f = sfcnet::detect::detect_cloud(&p.points, &det).expect("bench detect");
        score(&p, &f.detection.sharp, &f.consolidated, 0.0);
    });
    Ok(Row {
        what: "eval: sample + noise + oracle + classic + metrics, one synthetic model".into(),
        n: params.points,
        median_ms: t,
        extra_mib: m,
    })
}

/// Extraction on `n` crease points: the 12 edges of a box and 4 circles, noise ±0.002.
fn extract_row(n: usize, repeat: usize) -> Row {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
    let mut pts = Vec::with_capacity(n);
    let corners = |i: usize| [i & 1, i & 2, i & 4].map(|b| if b == 0 { -0.8f32 } else { 0.8 });
    while pts.len() < n {
        let j = pts.len() % 16;
        let t: f32 = rng.random();
        let p = if j < 12 {
            const EDGES: [(usize, usize); 12] =
                [(0, 1), (0, 2), (0, 4), (1, 3), (1, 5), (2, 3), (2, 6), (3, 7), (4, 5), (4, 6), (5, 7), (6, 7)];
            let (a, b) = (corners(EDGES[j].0), corners(EDGES[j].1));
            [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]))
        } else {
            let a = t * std::f32::consts::TAU;
            let r = 0.1 + 0.1 * (j - 12) as f32;
            [r * a.cos(), r * a.sin(), 0.8]
        };
        pts.push(p.map(|c| c + rng.random_range(-0.002..0.002)));
    }
    let (t, m) = time(repeat, || {
        sfcnet::extract::extract(&pts, 1.0, &sfcnet::extract::ExtractParams::default());
    });
    Row { what: "extract: RANSAC segments and circles".into(), n, median_ms: t, extra_mib: m }
}
