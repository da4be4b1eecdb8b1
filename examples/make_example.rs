//! Regenerates the bundled example cloud `examples/data/part.ply`: 5000 points on a stepped
//! block with a cylindrical boss (millimetres), uniform noise ±0.15 mm, seed 2026.
//!
//! Run: `cargo run --release --example make_example`

use std::path::Path;

use sfcnet::PointCloud;
use sfcnet::io::{WriteOptions, write_cloud};
use sfcnet::shapes::{example_part, sample_union};

fn main() {
    let points = sample_union(&example_part(), 5000, 0.15, 2026);
    let cloud = PointCloud::try_new(points).expect("finite samples");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/part.ply");
    write_cloud(&path, &cloud, None, WriteOptions::default()).expect("write example");
    println!("wrote {} points to {}", cloud.len(), path.display());
}
