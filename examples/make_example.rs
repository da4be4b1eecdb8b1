//! Regenerates the bundled example cloud `examples/data/part.ply`: 5000 points on a stepped
//! block with a cylindrical boss (millimetres), uniform noise ±0.15 mm, seed 2026.
//!
//! Run: `cargo run --release --example make_example` (or `… make_example N OUT.ply` for N points
//! of the same part elsewhere, e.g. the 10M-point memory measurement in docs/results.md).

use std::path::Path;

use sfcnet::PointCloud;
use sfcnet::geometry::shapes::{example_part, sample_union};
use sfcnet::io::{WriteOptions, write_cloud};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().map_or(5000, |a| a.parse().expect("N must be a number"));
    let points = sample_union(&example_part(), n, 0.15, 2026);
    let cloud = PointCloud::try_new(points).expect("finite samples");
    let path =
        args.get(1).map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/part.ply"), |p| p.into());
    write_cloud(&path, &cloud, None, WriteOptions::default()).expect("write example");
    println!("wrote {} points to {}", cloud.len(), path.display());
}
