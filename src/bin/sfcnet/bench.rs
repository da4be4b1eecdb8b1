//! `sfcnet bench`: medians of file I/O, kNN and the classic detector, with peak memory.

use std::time::Instant;

use sfcnet::PointCloud;
use sfcnet::detect::{ClassicDetector, Detector};
use sfcnet::io::{Format, WriteOptions, read_cloud, write_cloud};
use sfcnet::neighbors::NeighborIndex;
use sfcnet::shapes::{example_part, sample_union};

struct Row {
    what: String,
    n: usize,
    median_ms: f64,
    extra_mib: f64,
}

/// Median wall time in ms, and the peak heap bytes allocated above the starting level (MiB).
fn time<F: FnMut()>(repeat: usize, mut f: F) -> (f64, f64) {
    let base = crate::alloc::reset_peak();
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

pub fn run(max_points: usize, repeat: usize, quiet: bool) -> Result<(), String> {
    let sizes: Vec<usize> = [10_000, 100_000, 1_000_000].into_iter().filter(|&n| n <= max_points).collect();
    let largest = *sizes.last().ok_or("--max-points must be at least 10000")?;
    let pb = sfcnet::progress::bar((sizes.len() * 2 + 5) as u64, "bench", quiet);
    let mut rows = Vec::new();
    let part = example_part();
    let clouds: Vec<Vec<[f32; 3]>> = sizes.iter().map(|&n| sample_union(&part, n, 0.2, 1)).collect();

    // File I/O at the largest size.
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let big = PointCloud::try_new(clouds.last().cloned().unwrap_or_default()).map_err(|e| e.to_string())?;
    let cases: [(&str, &str, bool); 5] = [
        ("ply binary", "c.ply", false),
        ("ply ascii", "a.ply", true),
        ("pcd binary", "c.pcd", false),
        ("pcd ascii", "a.pcd", true),
        ("xyz", "c.xyz", true),
    ];
    for (name, file, ascii) in cases {
        let path = dir.path().join(file);
        let opts = WriteOptions { ascii, big_endian: false };
        let (w, wm) = time(repeat, || write_cloud(&path, &big, None, opts).expect("bench write"));
        rows.push(Row { what: format!("write {name}"), n: largest, median_ms: w, extra_mib: wm });
        let fmt = Format::from_path(&path);
        let (r, rm) = time(repeat, || {
            read_cloud(&path, fmt).expect("bench read");
        });
        rows.push(Row { what: format!("read {name}"), n: largest, median_ms: r, extra_mib: rm });
        pb.inc(1);
    }
    for (cloud, &n) in clouds.iter().zip(&sizes) {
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
    pb.finish_and_clear();
    println!("threads: {}, repeats: {repeat}", rayon::current_num_threads());
    println!("| operation | points | median (ms) | peak heap above start (MiB) |");
    println!("|---|---:|---:|---:|");
    for r in rows {
        println!("| {} | {} | {:.1} | {:.0} |", r.what, r.n, r.median_ms, r.extra_mib);
    }
    Ok(())
}
