//! One cloud through every Rust-side entry point with its defaults: `sfcnet detect`, the
//! library's `DetectorConfig::default()`, `sfcnet filter`, a MeshLab script, a YAML pipeline in
//! PDAL's form and the same as JSON give the same labels and the same consolidated positions.
//! (The C ABI, the C++ bridge and the PCL filters are compared with the CLI in
//! `cpp/tests/` and by the out-of-tree consumer in `scripts/test.sh`.)

use std::path::Path;
use std::process::Command;

use sfcnet::PointCloud;
use sfcnet::io::read_cloud;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

fn sfcnet(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(args).output().unwrap();
    assert!(o.status.success(), "sfcnet {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// Labels and consolidated positions (position + displacement where sharp) of a detected cloud.
fn answer(c: &PointCloud) -> (Vec<f64>, Vec<[f32; 3]>) {
    let sharp = c.attribute("sharp").expect("a sharp attribute").to_f64();
    let d: Vec<Vec<f64>> = ["dx", "dy", "dz"].iter().map(|n| c.attribute(n).unwrap().to_f64()).collect();
    let moved = (0..c.len())
        .map(|i| {
            let p = c.positions()[i];
            if sharp[i] != 0.0 { [0, 1, 2].map(|k| p[k] + d[k][i] as f32) } else { p }
        })
        .collect();
    (sharp, moved)
}

#[test]
fn every_entry_point_gives_the_clis_answer_with_its_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let read = |n: &str| read_cloud(Path::new(&p(n)), None).unwrap();

    sfcnet(&["detect", "-q", EXAMPLE, "-o", &p("cli.ply"), "--consolidated", &p("cli_moved.ply")]);
    let (labels, moved) = answer(&read("cli.ply"));
    assert_eq!(read("cli_moved.ply").positions(), &moved[..], "the CLI's two outputs disagree");
    assert!(labels.iter().filter(|&&l| l != 0.0).count() > 100);

    // The library with the one default configuration.
    let cloud = read_cloud(Path::new(EXAMPLE), None).unwrap();
    let det = sfcnet::detect::DetectorConfig::default().build().unwrap();
    let f = sfcnet::detect::detect_cloud(cloud.positions(), det.as_ref()).unwrap();
    let lib: Vec<f64> = f.detection.sharp.iter().map(|&s| f64::from(u8::from(s))).collect();
    assert_eq!(lib, labels, "library");
    assert_eq!(f.consolidated, moved, "library");

    sfcnet(&["filter", "-q", "sharp_features", EXAMPLE, "-o", &p("filter.ply")]);
    std::fs::write(
        p("detect.mlx"),
        "<!DOCTYPE FilterScript>\n<FilterScript>\n <filter name=\"Point Set: Sharp Feature Detection\"/>\n</FilterScript>\n",
    )
    .unwrap();
    sfcnet(&["mlx", "-q", &p("detect.mlx"), EXAMPLE, "-o", &p("mlx.ply")]);
    std::fs::write(
        p("pipe.yaml"),
        format!("pipeline:\n  - {EXAMPLE}\n  - type: filters.sharp_features\n  - {}\n", p("yaml.ply")),
    )
    .unwrap();
    sfcnet(&["pipeline", "run", "-q", &p("pipe.yaml")]);
    std::fs::write(
        p("pipe.json"),
        format!(r#"{{"pipeline": ["{EXAMPLE}", {{"type": "filters.sharp_features"}}, "{}"]}}"#, p("json.ply")),
    )
    .unwrap();
    sfcnet(&["pipeline", "run", "-q", &p("pipe.json")]);
    for name in ["filter.ply", "mlx.ply", "yaml.ply", "json.ply"] {
        let (l, m) = answer(&read(name));
        assert_eq!(l, labels, "{name}: labels differ from the CLI's");
        assert_eq!(m, moved, "{name}: consolidated positions differ from the CLI's");
    }
}

/// The crease graph through the CLI, the library, the registry (`sfcnet filter`), a YAML
/// pipeline and the C ABI: the same JSON text (compared as text: parsing rounds the last bit of
/// some numbers), and the same per-point crease index.
#[test]
fn every_entry_point_gives_the_clis_crease_graph() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let text = |n: &str| std::fs::read_to_string(p(n)).unwrap();
    sfcnet(&["graph", "-q", EXAMPLE, "-o", &p("cli.json"), "--ply", &p("cli.ply")]);
    let cli = text("cli.json");
    assert!(cli.contains("\"type\": \"segment\""), "{cli}");

    let cloud = read_cloud(Path::new(EXAMPLE), None).unwrap();
    let det = sfcnet::detect::DetectorConfig::default().build().unwrap();
    let f = sfcnet::detect::detect_cloud(cloud.positions(), det.as_ref()).unwrap();
    let g = sfcnet::extract::graph::graph_features(&f, &Default::default()).translated(cloud.origin());
    assert_eq!(serde_json::to_string_pretty(&g.to_json()).unwrap(), cli, "library");

    let param = format!("filename={}", p("filter.json"));
    sfcnet(&["filter", "-q", "write_crease_graph", EXAMPLE, "-o", &p("unused.ply"), "--param", &param]);
    assert_eq!(text("filter.json"), cli, "registry");
    std::fs::write(
        p("pipe.yaml"),
        format!(
            "pipeline:\n  - {EXAMPLE}\n  - type: filters.crease_graph\n  - type: writers.crease_graph\n    filename: {}\n  - {}\n",
            p("yaml.json"),
            p("yaml.ply")
        ),
    )
    .unwrap();
    sfcnet(&["pipeline", "run", "-q", &p("pipe.yaml")]);
    assert_eq!(text("yaml.json"), cli, "pipeline");
    let crease = |n: &str| read_cloud(Path::new(&p(n)), None).unwrap().attribute("crease").unwrap().to_f64();
    assert_eq!(crease("yaml.ply"), crease("cli.ply"), "pipeline crease index");

    // The C ABI on the same points, as floats: the same document, compact.
    let xyz: Vec<f32> = cloud.positions().iter().flatten().copied().collect();
    let mut params = std::mem::MaybeUninit::<sfcnet::frontends::ffi::sfcnet_params>::uninit();
    // SAFETY: a writable params struct; the points are `n` packed triples; the graph is freed.
    unsafe {
        assert_eq!(
            sfcnet::frontends::ffi::sfcnet_params_default(params.as_mut_ptr()),
            sfcnet::frontends::ffi::sfcnet_status::SFCNET_OK
        );
        let params = params.assume_init();
        let mut graph = std::ptr::null_mut();
        let st = sfcnet::frontends::ffi::sfcnet_crease_graph(&params, xyz.as_ptr(), cloud.len(), 12, &mut graph);
        assert_eq!(st, sfcnet::frontends::ffi::sfcnet_status::SFCNET_OK);
        let c =
            std::ffi::CStr::from_ptr(sfcnet::frontends::ffi::sfcnet_graph_json(graph)).to_str().unwrap().to_string();
        sfcnet::frontends::ffi::sfcnet_graph_free(graph);
        assert_eq!(c, serde_json::to_string(&g.to_json()).unwrap(), "C ABI");
    }
}
