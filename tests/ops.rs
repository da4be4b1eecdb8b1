//! The operation registry: lookup by every name, typed parameter validation with helpful
//! errors, and the same result through `sfcnet filter` as through the dedicated subcommand.

use std::process::Command;

use sfcnet::PointCloud;
use sfcnet::frontends::ops::{OpError, Value, find, registry, resolve, run};
use sfcnet::io::read_cloud;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

#[test]
fn every_operation_is_found_by_each_of_its_names() {
    for op in registry() {
        assert_eq!(find(op.name).unwrap().name, op.name);
        assert_eq!(find(op.human).unwrap().name, op.name);
        assert_eq!(find(op.python).unwrap().name, op.name);
        for p in &op.params {
            // Every default is a valid value of its own type and range.
            assert_eq!(p.parse(op.name, &p.default.to_string()).unwrap(), p.default, "{}.{}", op.name, p.name);
        }
    }
    assert!(matches!(find("Point Set: Sharp Feature Consolidation"), Ok(o) if o.name == "consolidate"));
}

#[test]
fn bad_names_types_and_ranges_are_explained() {
    let e = find("smooth").unwrap_err().to_string();
    assert!(e.contains("unknown operation `smooth`") && e.contains("sharp_features"), "{e}");
    let op = find("sharp_features").unwrap();
    let e = resolve(&op, &[("kk".into(), "3".into())]).unwrap_err().to_string();
    assert!(e.contains("no parameter `kk`") && e.contains("method, k, threshold, passes, thin"), "{e}");
    assert!(matches!(resolve(&op, &[("k".into(), "two".into())]), Err(OpError::BadValue { .. })));
    let e = resolve(&op, &[("k".into(), "2".into())]).unwrap_err().to_string();
    assert!(e.contains("2 is outside [3, 1024]"), "{e}");
    let e = resolve(&op, &[("threshold".into(), "NaN".into())]).unwrap_err().to_string();
    assert!(e.contains("outside"), "{e}");
    let values = resolve(&op, &[("k".into(), "16".into())]).unwrap();
    assert_eq!(
        values,
        vec![
            ("method", Value::Enum("learned".into())),
            ("k", Value::Int(16)),
            ("threshold", Value::Float(-1.0)),
            ("passes", Value::Int(2)),
            ("thin", Value::Int(-1)),
            ("refine", Value::Bool(true))
        ]
    );
    let e = resolve(&op, &[("passes".into(), "0".into())]).unwrap_err().to_string();
    assert!(e.contains("0 is outside [1, 16]"), "{e}");
    // A refused call writes nothing.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o.ply");
    let o = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
        .args(["filter", "sharp_features", EXAMPLE, "--param", "k=1", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success() && !out.exists());
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside [3, 1024]"));
}

#[test]
fn filter_gives_the_same_cloud_as_detect() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a.ply"), d.path().join("b.ply"));
    let sf = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(args).status().unwrap().success();
    assert!(sf(&["detect", "-q", EXAMPLE, "--method", "classic", "--k", "16", "-o", a.to_str().unwrap()]));
    assert!(sf(&[
        "filter",
        "-q",
        "sharp_features",
        EXAMPLE,
        "--param",
        "method=classic",
        "--param",
        "k=16",
        "-o",
        b.to_str().unwrap()
    ]));
    assert!(read_cloud(&a, None).unwrap() == read_cloud(&b, None).unwrap(), "classic: detect and filter differ");
    // The default (learned) method too.
    assert!(sf(&["detect", "-q", EXAMPLE, "-o", a.to_str().unwrap()]));
    assert!(sf(&["filter", "-q", "sharp_features", EXAMPLE, "-o", b.to_str().unwrap()]));
    assert!(read_cloud(&a, None).unwrap() == read_cloud(&b, None).unwrap(), "learned: detect and filter differ");
    // And consolidate through the registry equals the library's hand-off.
    let c = d.path().join("c.ply");
    let e = d.path().join("e.ply");
    assert!(sf(&["consolidate", "-q", EXAMPLE, "--points", "2000", "-o", c.to_str().unwrap()]));
    assert!(sf(&["filter", "-q", "consolidate", EXAMPLE, "--param", "points=2000", "-o", e.to_str().unwrap()]));
    assert!(read_cloud(&c, None).unwrap() == read_cloud(&e, None).unwrap(), "consolidate and filter differ");
}

#[test]
fn voxel_subsampling_by_hand() {
    // Unit-cube corners fall into 8 different voxels of half the side; two points 0.01 apart
    // share one, which becomes their mean.
    let mut pts: Vec<[f32; 3]> =
        (0..8).map(|i| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32]).collect();
    pts.push([0.01, 0.0, 0.0]);
    let cloud = PointCloud::try_new(pts).unwrap();
    let op = find("subsample").unwrap();
    let values = resolve(&op, &[("method".into(), "voxel".into()), ("voxel".into(), "0.5".into())]).unwrap();
    let out = run(&op, &values, &cloud).unwrap();
    assert_eq!(out.len(), 8);
    assert!(out.positions().iter().any(|p| (p[0] - 0.005).abs() < 1e-6 && p[1] == 0.0 && p[2] == 0.0));
    let values = resolve(&op, &[("points".into(), "3".into())]).unwrap();
    assert_eq!(run(&op, &values, &cloud).unwrap().len(), 3);
}

#[test]
fn extract_and_resample_through_the_registry_match_sfcnet_extract() {
    let d = tempfile::tempdir().unwrap();
    let (cloud, json) = (d.path().join("p.ply"), d.path().join("p.json"));
    let sf = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(args).status().unwrap().success();
    assert!(sf(&["filter", "-q", "extract_primitives", EXAMPLE, "-o", cloud.to_str().unwrap()]));
    // The registry's default spacing is 0.3 % of the bounding-box diagonal.
    let (lo, hi) = read_cloud(std::path::Path::new(EXAMPLE), None).unwrap().bounds().unwrap();
    let diagonal = (0..3).map(|a| ((hi[a] - lo[a]) as f64).powi(2)).sum::<f64>().sqrt();
    let spacing = (0.003 * diagonal).to_string();
    assert!(sf(&["extract", "-q", EXAMPLE, "--resample", &spacing, "-o", json.to_str().unwrap()]));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let ids = read_cloud(&cloud, None).unwrap().attribute("primitive").unwrap().to_f64();
    let expect: Vec<f64> = v["assignment"].as_array().unwrap().iter().map(|a| a.as_f64().unwrap_or(-1.0)).collect();
    assert_eq!(ids, expect);
    let res = d.path().join("r.ply");
    assert!(sf(&["filter", "-q", "resample_creases", EXAMPLE, "-o", res.to_str().unwrap()]));
    let unassigned = expect.iter().filter(|&&a| a < 0.0).count();
    let samples: usize =
        v["primitives"].as_array().unwrap().iter().map(|p| p["samples"].as_array().unwrap().len()).sum();
    assert_eq!(read_cloud(&res, None).unwrap().len(), unassigned + samples);
}

#[test]
fn lengths_positions_and_crop_by_hand() {
    use sfcnet::frontends::ops::Value;
    let op = find("subsample").unwrap();
    let spec = op.params.iter().find(|p| p.name == "voxel").unwrap();
    assert_eq!(spec.parse("subsample", "2.5%").unwrap(), Value::Length { value: 2.5, percent: true });
    assert_eq!(spec.parse("subsample", "0.2").unwrap(), Value::Length { value: 0.2, percent: false });
    assert_eq!(Value::Length { value: 2.5, percent: true }.length(4.0), 0.1);
    for bad in ["0%", "-1", "101%", "abc", "%"] {
        assert!(spec.parse("subsample", bad).is_err(), "{bad}");
    }
    let crop = find("Selection: Crop to Box").unwrap();
    let spec = &crop.params[0];
    assert_eq!(spec.parse("crop", "[1, -2.5, 3]").unwrap(), Value::Position([1.0, -2.5, 3.0]));
    for bad in ["1,2", "1,2,3,4", "1,x,3", "1,inf,3"] {
        assert!(spec.parse("crop", bad).is_err(), "{bad}");
    }
    // Crop keeps exactly the points inside the box, with their attributes.
    let pts: Vec<[f32; 3]> = (0..10).map(|i| [i as f32, 0.0, 0.0]).collect();
    let mut cloud = PointCloud::try_new(pts).unwrap();
    cloud
        .add_attribute(sfcnet::Attribute::from_f32("w", &(0..10).map(|i| i as f32 * 10.0).collect::<Vec<_>>()))
        .unwrap();
    let values = resolve(&crop, &[("min".into(), "2,-1,-1".into()), ("max".into(), "4.5,1,1".into())]).unwrap();
    let out = run(&crop, &values, &cloud).unwrap();
    assert_eq!(out.positions(), &[[2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [4.0, 0.0, 0.0]]);
    assert_eq!(out.attribute("w").unwrap().to_f64(), vec![20.0, 30.0, 40.0]);
    let values = resolve(&crop, &[("min".into(), "20,0,0".into())]).unwrap();
    assert!(run(&crop, &values, &cloud).unwrap_err().to_string().contains("no point"));
}

#[test]
fn crop_through_the_three_entry_points() {
    let d = tempfile::tempdir().unwrap();
    let (a, b, c, m) = (d.path().join("a.ply"), d.path().join("b.ply"), d.path().join("c.ply"), d.path().join("s.mlx"));
    let sf = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(args).status().unwrap().success();
    let p = |x: &std::path::Path| x.to_str().unwrap().to_string();
    assert!(sf(&[
        "filter",
        "-q",
        "crop",
        EXAMPLE,
        "--param",
        "min=0,0,0",
        "--param",
        "max=40,25,100",
        "-o",
        &p(&a),
        "--save-mlx",
        &p(&m)
    ]));
    assert!(sf(&["mlx", "-q", &p(&m), EXAMPLE, "-o", &p(&b)]));
    let yaml = d.path().join("p.yaml");
    std::fs::write(
        &yaml,
        format!(
            "pipeline:\n  - type: readers.ply\n    options: {{filename: '{EXAMPLE}'}}\n  - type: filters.crop\n    options: {{min: [0, 0, 0], max: [40, 25, 100]}}\n  - type: writers.ply\n    options: {{filename: '{}'}}\n",
            p(&c)
        ),
    )
    .unwrap();
    assert!(sf(&["pipeline", "run", "-q", &p(&yaml)]));
    let ra = read_cloud(&a, None).unwrap();
    assert!(ra.len() > 100 && ra.len() < 5000);
    assert!(ra == read_cloud(&b, None).unwrap() && ra == read_cloud(&c, None).unwrap(), "entry points differ");
}

#[test]
fn consolidate_reuses_the_features_a_detected_cloud_carries() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).to_str().unwrap().to_string();
    let sf = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(args).status().unwrap().success();
    // Classic labels, then the registry's consolidate with its default (learned) method: the
    // cloud's own labels are kept, as `sfcnet consolidate` keeps them, not detected again.
    assert!(sf(&["detect", "-q", EXAMPLE, "--method", "classic", "-o", &p("classic.ply")]));
    assert!(sf(&["filter", "-q", "consolidate", &p("classic.ply"), "-o", &p("a.ply")]));
    assert!(sf(&["consolidate", "-q", &p("classic.ply"), "-o", &p("b.ply")]));
    let (a, b) = (
        read_cloud(d.path().join("a.ply").as_path(), None).unwrap(),
        read_cloud(d.path().join("b.ply").as_path(), None).unwrap(),
    );
    assert!(a == b, "filter consolidate and consolidate differ on a detected cloud");
    let classic = read_cloud(d.path().join("classic.ply").as_path(), None).unwrap();
    let sharp = |c: &PointCloud| c.attribute("sharp").unwrap().to_f64();
    assert_eq!(sharp(&a), sharp(&classic), "the cloud's labels were not kept");
    // The classic detector does not displace: the positions are the input's.
    assert_eq!(a.positions(), classic.positions());
}

#[test]
fn arguments_of_the_wrong_type_fail_loudly() {
    let values = vec![("k", Value::Float(2.0)), ("points", Value::Int(-3))];
    let a = sfcnet::frontends::ops::Args::new("sharp_features", &values);
    let e = a.int("k").unwrap_err();
    assert!(e.contains("`k`") && e.contains("not an integer"), "{e}");
    assert!(a.int("kk").unwrap_err().contains("not declared by `sharp_features`"));
    assert!(a.count("points").unwrap_err().contains("not a count"));
    assert_eq!(a.float("k"), Ok(2.0));
    // Every declared operation runs through its own entry: none is left without one.
    let cloud = PointCloud::try_new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
    let op = find("normalize").unwrap();
    let out = run(&op, &resolve(&op, &[]).unwrap(), &cloud).unwrap();
    assert_eq!(out.positions()[1], [1.0, -1.0, 0.0]);
}
