//! The `sfcnet` binary end to end.

use std::path::Path;
use std::process::Command;

use sfcnet::io::read_cloud;

fn sfcnet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sfcnet"))
}

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

#[test]
fn detect_writes_the_documented_ply() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("f.ply");
    let cons = d.path().join("c.ply");
    let st = sfcnet().args(["detect", EXAMPLE, "-o"]).arg(&out).arg("--consolidated").arg(&cons).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    // The header lists exactly the documented properties, in order.
    let bytes = std::fs::read(&out).unwrap();
    let head_end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap();
    let head = std::str::from_utf8(&bytes[..head_end]).unwrap();
    let props: Vec<&str> = head.lines().filter(|l| l.starts_with("property")).collect();
    assert_eq!(
        props,
        [
            "property float x",
            "property float y",
            "property float z",
            "property uchar sharp",
            "property float sharpness",
            "property float dx",
            "property float dy",
            "property float dz",
            "property uchar red",
            "property uchar green",
            "property uchar blue"
        ]
    );
    let input = read_cloud(Path::new(EXAMPLE), None).unwrap();
    let got = read_cloud(&out, None).unwrap();
    assert_eq!(got.positions(), input.positions(), "input order and coordinates");
    let sharp = got.attribute("sharp").unwrap().to_f64();
    let red = got.attribute("red").unwrap().to_f64();
    let score = got.attribute("sharpness").unwrap().to_f64();
    let n_sharp = sharp.iter().filter(|&&s| s == 1.0).count();
    assert!(n_sharp > 100 && n_sharp < input.len() / 2, "{n_sharp}");
    for i in 0..got.len() {
        assert!(sharp[i] == 0.0 || sharp[i] == 1.0);
        assert_eq!(red[i] == 220.0, sharp[i] == 1.0);
        assert!((0.0..=1.0).contains(&score[i]));
    }
    assert_eq!(read_cloud(&cons, None).unwrap().len(), input.len());
    // A fixed threshold of 1 marks nothing sharp (the score never exceeds 1).
    let st = sfcnet()
        .args(["detect", EXAMPLE, "--method", "classic", "--threshold", "1", "-q", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(read_cloud(&out, None).unwrap().attribute("sharp").unwrap().to_f64().iter().all(|&s| s == 0.0));
}

#[test]
fn detect_on_an_organised_pcd_keeps_the_grid() {
    let d = tempfile::tempdir().unwrap();
    // A 20×20 depth image of a folded sheet with a hole of NaN pixels.
    let mut body = String::new();
    for r in 0..20 {
        for c in 0..20 {
            if (5..8).contains(&r) && (5..8).contains(&c) {
                body.push_str("nan nan nan\n");
            } else {
                let x = c as f32 / 19.0;
                body.push_str(&format!("{x} {} {}\n", r as f32 / 19.0, (x - 0.5).abs()));
            }
        }
    }
    let inp = d.path().join("in.pcd");
    std::fs::write(&inp, format!("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 20\nHEIGHT 20\nDATA ascii\n{body}"))
        .unwrap();
    let out = d.path().join("out.pcd");
    let st = sfcnet().args(["detect", "-q", "--ascii"]).arg(&inp).arg("-o").arg(&out).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("WIDTH 20\nHEIGHT 20\n") && text.contains("POINTS 400\n"));
    let rows: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("DATA")).skip(1).collect();
    assert_eq!(rows.len(), 400);
    // A skipped pixel stays NaN and is labelled smooth (field 4 is `sharp`).
    let hole: Vec<&str> = rows[5 * 20 + 6].split(' ').collect();
    assert_eq!(&hole[..4], &["nan", "nan", "nan", "0"]);
}

#[test]
fn info_and_errors() {
    let o = sfcnet().args(["info", EXAMPLE]).output().unwrap();
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("points:     5000") && s.contains("format:     ply"), "{s}");
    let o = sfcnet().args(["detect", "/nonexistent.ply", "-o", "/tmp/x.ply"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("error: /nonexistent.ply"));
    let o = sfcnet().args(["detect", EXAMPLE, "--method", "classic", "--k", "1", "-o", "/tmp/x.ply"]).output().unwrap();
    assert!(!o.status.success());
    // Range-checked by the registry's declaration of `sharp_features.k`, before any work.
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--k") && e.contains("1 is outside [3, 1024]"), "{e}");
}

#[test]
fn data_synth_names_files_by_prefix_and_refuses_paths() {
    let dir = std::env::temp_dir().join(format!("sfcnet-synth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = sfcnet()
        .args(["data", "synth", "-q", "--count", "2", "--seed", "4", "--crowded", "--prefix", "crowded", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["crowded_00000.obj", "crowded_00001_features.yml"] {
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    // The crowded set is another set than the default one of the same seed.
    let plain = dir.join("plain");
    let o =
        sfcnet().args(["data", "synth", "-q", "--count", "1", "--seed", "4", "--out"]).arg(&plain).output().unwrap();
    assert!(o.status.success());
    assert_ne!(
        std::fs::read(plain.join("part_00000.obj")).unwrap(),
        std::fs::read(dir.join("crowded_00000.obj")).unwrap()
    );
    let o = sfcnet().args(["data", "synth", "--count", "1", "--prefix", "../x", "--out"]).arg(&dir).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--prefix \"../x\""), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

const ABC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/abc");

/// Runs `sfcnet data label` on the cube fixture.
fn label_cube(points: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    sfcnet()
        .args([
            "data",
            "label",
            "-q",
            "--mesh",
            &format!("{ABC}/cube.obj"),
            "--features",
            &format!("{ABC}/cube_features.yml"),
        ])
        .args(extra)
        .arg("--points")
        .arg(points)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn data_label_in_both_frames() {
    let d = tempfile::tempdir().unwrap();
    // Three points on the cube [0,1]^3, in mesh coordinates: on an edge, near one, on a face centre.
    let pts = d.path().join("p.xyz");
    std::fs::write(&pts, "0.5 0 0\n0.5 0.01 0\n0.5 0.5 0\n").unwrap();
    let out = d.path().join("l.ply");
    let st = label_cube(&pts, &out, &["--frame", "mesh"]);
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let c = read_cloud(&out, None).unwrap();
    // d_max 0.03 normalised = 0.015 in mesh units (the cube's half side is 0.5).
    assert_eq!(c.attribute("sharp").unwrap().to_f64(), vec![1.0, 1.0, 0.0]);
    let dist = c.attribute("distance").unwrap().to_f64();
    assert!(dist[0].abs() < 1e-6 && (dist[1] - 0.01).abs() < 1e-6 && (dist[2] - 0.5).abs() < 1e-6, "{dist:?}");
    assert!((c.attribute("dy").unwrap().get(1) + 0.01).abs() < 1e-6);
    // The same points in the normalised frame: (0.5, 0.01, 0) ↦ (0, −0.98, −1), 0.02 from the edge.
    std::fs::write(&pts, "0 -0.98 -1\n").unwrap();
    let st = label_cube(&pts, &out, &[]).status;
    assert!(st.success());
    let c = read_cloud(&out, None).unwrap();
    assert!((c.attribute("distance").unwrap().get(0) - 0.02).abs() < 1e-6);
}

#[test]
fn eval_prints_the_table_with_reference_rows_and_json() {
    let d = tempfile::tempdir().unwrap();
    let json = d.path().join("r.json");
    let o = sfcnet()
        .args(["eval", "-q", "--data", ABC, "--points", "3000", "--method", "learned,classic", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("3 models") && text.contains("| learned |") && text.contains("| classic |"), "{text}");
    assert!(text.contains("| true labels, no displacement | 100.00 | 100.00 | 100.00 | 100.00 | 100.00 |"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    // True displacement puts every true sharp point on its curve: PtF is zero up to f32 rounding.
    assert!(rows[3]["ptf"].as_f64().unwrap() < 1e-5);
    assert!(rows[2]["ptf"].as_f64().unwrap() > 0.005, "without displacement the points stay off the curves");
    assert_eq!(rows[0]["shapes"].as_array().unwrap().len(), 3);
    // Per-bin counts in the JSON add up to the points evaluated, and the printed shares of the
    // classic row are its predicted counts over the bin counts.
    let counts = |key: &str| -> Vec<u64> {
        rows[1]["by_distance"][key].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect()
    };
    let (points, predicted) = (counts("points"), counts("predicted"));
    assert_eq!(points.iter().sum::<u64>(), 3 * 3000);
    let o = sfcnet()
        .args(["eval", "-q", "--data", ABC, "--points", "3000", "--method", "classic", "--by-distance"])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let row = text.lines().filter(|l| l.starts_with("| classic |")).nth(1).unwrap_or_else(|| panic!("{text}"));
    let shares: Vec<f64> = row.split('|').skip(2).filter_map(|c| c.trim().parse().ok()).collect();
    for (i, share) in shares.iter().enumerate() {
        let want = 100.0 * predicted[i] as f64 / points[i] as f64;
        assert!((share - want).abs() < 0.051, "bin {i}: {share} vs {want}");
    }
    assert!(text.contains("where PtF comes from") && text.contains("true positives, consolidated"), "{text}");
}

#[test]
fn eval_sharp_flags_from_the_mesh_restore_a_wrong_flag() {
    // The fixture cube with one of its 90° edges flagged smooth: with the file's flags the
    // points near that edge are farther from every sharp curve, and with the flags re-derived
    // from the mesh every count is the intact cube's again (same seed, same clouds).
    let d = tempfile::tempdir().unwrap();
    let (intact, broken) = (d.path().join("intact"), d.path().join("broken"));
    for dir in [&intact, &broken] {
        std::fs::create_dir(dir).unwrap();
        std::fs::copy(format!("{ABC}/cube.obj"), dir.join("cube.obj")).unwrap();
    }
    let yml = std::fs::read_to_string(format!("{ABC}/cube_features.yml")).unwrap();
    std::fs::write(intact.join("cube_features.yml"), &yml).unwrap();
    let flipped = yml.replacen("sharp: true", "sharp: false", 1);
    assert_ne!(flipped, yml);
    std::fs::write(broken.join("cube_features.yml"), flipped).unwrap();
    let counts = |dir: &std::path::Path, flags: &str| -> serde_json::Value {
        let json = d.path().join(format!("{flags}.json"));
        let o = sfcnet()
            .args(["eval", "-q", "--points", "3000", "--method", "classic", "--sharp-flags", flags, "--data"])
            .arg(dir)
            .arg("--json")
            .arg(&json)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let header = String::from_utf8_lossy(&o.stdout).lines().next().unwrap_or_default().to_string();
        assert_eq!(header.contains("sharp labels from the meshes"), flags == "mesh", "{header}");
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        v["rows"][0]["by_distance"]["points"].clone()
    };
    let want = counts(&intact, "file");
    assert_ne!(counts(&broken, "file"), want);
    assert_eq!(counts(&broken, "mesh"), want);
}

#[test]
fn eval_threshold_applies_to_the_learned_method() {
    // With the refinement off a point is sharp exactly when its probability exceeds the
    // threshold, so a lower threshold can only add detections: recall cannot fall and the
    // predicted set must grow; a threshold outside (0, 1) is refused by name.
    let d = tempfile::tempdir().unwrap();
    let labels = |t: &str| -> serde_json::Value {
        let json = d.path().join(format!("t{t}.json"));
        let o = sfcnet()
            .args(["eval", "-q", "--data", ABC, "--points", "3000", "--refine", "false", "--threshold", t, "--json"])
            .arg(&json)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        v["rows"][0].clone()
    };
    let predicted = |row: &serde_json::Value| -> u64 {
        row["by_distance"]["predicted"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).sum()
    };
    let (low, high) = (labels("0.2"), labels("0.8"));
    assert!(predicted(&low) > predicted(&high), "{} vs {}", predicted(&low), predicted(&high));
    assert!(low["labels"]["recall"].as_f64().unwrap() >= high["labels"]["recall"].as_f64().unwrap());
    let o = sfcnet().args(["eval", "-q", "--data", ABC, "--points", "3000", "--threshold", "1.5"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("threshold 1.5"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn extract_writes_json_obj_and_resampled_cloud() {
    let d = tempfile::tempdir().unwrap();
    let (json, obj, res) = (d.path().join("p.json"), d.path().join("l.obj"), d.path().join("r.ply"));
    let o = sfcnet()
        .args(["extract", "-q", EXAMPLE, "-o"])
        .arg(&json)
        .arg("--obj")
        .arg(&obj)
        .args(["--resample", "1.0", "--resampled"])
        .arg(&res)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["format"], "sfcnet-primitives");
    let prims = v["primitives"].as_array().unwrap();
    assert!(!prims.is_empty());
    assert_eq!(v["assignment"].as_array().unwrap().len(), 5000);
    // Every inlier's assignment points back at its primitive; samples are at most 1 mm apart.
    for (i, p) in prims.iter().enumerate() {
        for j in p["inliers"].as_array().unwrap() {
            assert_eq!(v["assignment"][j.as_u64().unwrap() as usize].as_u64(), Some(i as u64));
        }
        let s = p["samples"].as_array().unwrap();
        for w in s.windows(2) {
            let d: f64 =
                (0..3).map(|k| (w[1][k].as_f64().unwrap() - w[0][k].as_f64().unwrap()).powi(2)).sum::<f64>().sqrt();
            assert!(d <= 1.0 + 1e-9, "{d}");
        }
    }
    let objt = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(objt.lines().filter(|l| l.starts_with("l ")).count(), prims.len());
    assert!(!read_cloud(&res, None).unwrap().is_empty());
}

#[test]
fn graph_writes_json_obj_and_crease_indices_that_agree() {
    let d = tempfile::tempdir().unwrap();
    let (json, obj, ply) = (d.path().join("g.json"), d.path().join("w.obj"), d.path().join("c.ply"));
    let o = sfcnet()
        .args(["graph", "-q", EXAMPLE, "-o"])
        .arg(&json)
        .arg("--obj")
        .arg(&obj)
        .arg("--ply")
        .arg(&ply)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["format"], "sfcnet-crease-graph");
    assert_eq!(v["version"], 1);
    let curves = v["curves"].as_array().unwrap();
    let corners = v["corners"].as_array().unwrap();
    assert!(!curves.is_empty());
    // A segment's end at a corner is the corner's position, bit for bit; corners list their curves.
    for c in curves {
        let id = c["id"].as_u64().unwrap();
        for (side, key) in [(0, "start"), (1, "end")] {
            let Some(k) = c["ends"][side].as_u64() else { continue };
            let corner = &corners[k as usize];
            assert!(corner["curves"].as_array().unwrap().iter().any(|x| x.as_u64() == Some(id)));
            if c["type"] == "segment" {
                assert_eq!(c[key], corner["position"], "curve {id} {key}");
            }
        }
    }
    // The PLY's per-point index names the curve whose inliers hold the point.
    let cloud = read_cloud(&ply, None).unwrap();
    let crease = cloud.attribute("crease").expect("a crease attribute");
    assert_eq!(cloud.len(), 5000);
    for (i, c) in curves.iter().enumerate() {
        for j in c["inliers"].as_array().unwrap() {
            assert_eq!(crease.get(j.as_u64().unwrap() as usize), i as f64);
        }
    }
    let inliers: usize = curves.iter().map(|c| c["inliers"].as_array().unwrap().len()).sum();
    assert_eq!((0..cloud.len()).filter(|&i| crease.get(i) >= 0.0).count(), inliers);
    // One polyline per curve; the OBJ's vertices start with the corners.
    let objt = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(objt.lines().filter(|l| l.starts_with("l ")).count(), curves.len());
    let first_v: Vec<f64> = objt
        .lines()
        .find(|l| l.starts_with("v "))
        .map_or(Vec::new(), |l| l[2..].split(' ').map(|x| x.parse().unwrap()).collect());
    if let Some(c0) = corners.first() {
        let p: Vec<f64> = c0["position"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(first_v, p);
    }
}

#[test]
fn consolidate_writes_oriented_normals_and_sharp_flags() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("c.ply");
    let st = sfcnet().args(["consolidate", "-q", EXAMPLE, "--points", "3000", "-o"]).arg(&out).status().unwrap();
    assert!(st.success());
    let c = read_cloud(&out, None).unwrap();
    assert_eq!(c.len(), 3000);
    let n = c.normals().unwrap();
    assert!(n.iter().all(|v| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-4));
    // Points on the bottom face (z ≈ 0) of the part have outward normals pointing down.
    let bottom: Vec<usize> = (0..c.len())
        .filter(|&i| {
            c.positions()[i][2] < 0.2
                && c.positions()[i][0] > 5.0
                && c.positions()[i][0] < 75.0
                && c.positions()[i][1] > 5.0
                && c.positions()[i][1] < 45.0
        })
        .collect();
    assert!(bottom.len() > 50);
    assert!(bottom.iter().all(|&i| n[i][2] < -0.9), "bottom normals must point down (outward)");
    assert!(c.attribute("sharp").is_some());
    // --join keeps the original points and adds the consolidated sharp ones.
    let st = sfcnet().args(["consolidate", "-q", EXAMPLE, "--join", "-o"]).arg(&out).status().unwrap();
    assert!(st.success());
    let j = read_cloud(&out, None).unwrap();
    let sharp = j.attribute("sharp").unwrap().to_f64().iter().filter(|&&s| s == 1.0).count();
    assert_eq!(j.len(), 5000 + sharp);
}

#[test]
fn render_draws_sharp_points_red() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("v.png");
    let st = sfcnet()
        .args(["render", "-q", EXAMPLE, "--view", "top", "--width", "320", "--height", "200", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (320, 200));
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
    let red = px.iter().filter(|p| p[0] == 220 && p[1] == 30 && p[2] == 30).count();
    let grey = px.iter().filter(|p| p[0] == p[1] && p[1] == p[2] && p[0] < 255).count();
    assert!(red > 100 && grey > 1000, "red {red}, grey {grey}");
    let bad = sfcnet().args(["render", "-q", EXAMPLE, "--view", "under", "-o"]).arg(&out).output().unwrap();
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && e.contains("`under` is not one of iso, top, front, side"), "{e}");
}

#[test]
fn test_time_passes_refine_the_same_answer() {
    let d = tempfile::tempdir().unwrap();
    let labels = |passes: &str| {
        let out = d.path().join(format!("p{passes}.ply"));
        let st = sfcnet().args(["detect", EXAMPLE, "-q", "--passes", passes, "-o"]).arg(&out).output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        read_cloud(&out, None).unwrap().attribute("sharp").unwrap().to_f64()
    };
    let (one, two) = (labels("1"), labels("2"));
    // The default is two passes (`learned::DEFAULT_PASSES`), not the plain network.
    let default = d.path().join("default.ply");
    let st = sfcnet().args(["detect", EXAMPLE, "-q", "-o"]).arg(&default).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let default = read_cloud(&default, None).unwrap().attribute("sharp").unwrap().to_f64();
    assert_eq!(default, two, "the default is --passes 2");
    assert_ne!(default, one, "the default is not --passes 1");
    let sharp = |v: &[f64]| v.iter().filter(|&&s| s == 1.0).count();
    assert!(sharp(&two) > 100 && sharp(&two) < two.len() / 2, "{}", sharp(&two));
    assert_ne!(default, labels("3"), "the default is not --passes 3");
    // An average over shifted grids changes only uncertain points, near the label boundary.
    let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert!(differ > 0 && differ * 20 < one.len(), "{differ} of {} labels changed", one.len());
}

/// The number after `label` and before `suffix` on the line of `out` that starts with `line`.
fn number_in(out: &str, line: &str, label: &str, suffix: &str) -> f64 {
    let l = out.lines().find(|l| l.starts_with(line)).unwrap_or_else(|| panic!("no line {line:?} in:\n{out}"));
    let at = l.find(label).unwrap_or_else(|| panic!("no {label:?} in {l:?}")) + label.len();
    let rest = &l[at..];
    let end = if suffix.is_empty() { rest.len() } else { rest.find(suffix).unwrap_or(rest.len()) };
    rest[..end].trim().parse().unwrap_or_else(|e| panic!("{:?} in {l:?}: {e}", &rest[..end]))
}

#[test]
fn bench_compares_a_model_file_with_the_embedded_model() {
    // The whole bench at 10k points, one repeat: some tens of seconds.
    // A missing model fails before any timing, naming the option and the path.
    let out = sfcnet().args(["-q", "bench", "--max-points", "10000", "--compare", "no/such.sfm"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--compare") && err.contains("no/such.sfm"), "{err}");
    // The shipped file against the embedded copy of itself: its rows are in the table, and the
    // printed ratio is the quotient of the two printed times.
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/models/sfcnet-dgcnn.sfm");
    let out = sfcnet()
        .args(["-q", "--threads", "2", "bench", "--max-points", "10000", "--repeat", "1", "--compare", model])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}{text}", String::from_utf8_lossy(&out.stderr));
    assert!(text.lines().any(|l| l.starts_with("| ") && l.contains(model)), "no row names the compared model:\n{text}");
    let line = "compared model / embedded model at 10k points:";
    let c = number_in(&text, line, ":", "ms /");
    let l = number_in(&text, line, "ms /", "ms =");
    let ratio = number_in(&text, line, "ms =", "");
    assert!(c > 0.0 && l > 0.0);
    // The same model timed twice: the two times are of one order.
    assert!((0.2..5.0).contains(&ratio), "{c} / {l}");
    // Printed times have one decimal and the ratio three.
    assert!((ratio - c / l).abs() <= 0.0005 + (0.05 / l) * (1.0 + c / l), "{c} / {l} printed as {ratio}");
}

#[test]
fn learned_model_errors_name_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o.ply");
    let run = |extra: &[&str]| {
        let o = sfcnet().args(["detect", EXAMPLE, "-q", "-o"]).arg(&out).args(extra).output().unwrap();
        assert!(!o.status.success(), "{extra:?} should fail");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = run(&["--model", "/nonexistent/model.sfm"]);
    assert!(e.contains("/nonexistent/model.sfm"), "{e}");
    let junk = d.path().join("junk.sfm");
    std::fs::write(&junk, b"not a model at all").unwrap();
    let e = run(&["--model", junk.to_str().unwrap()]);
    assert!(e.contains("not an sfcnet model"), "{e}");
    let e = run(&["--threshold", "1.5"]);
    assert!(e.contains("threshold"), "{e}");
    let e = run(&["--backend", "cuda"]);
    assert!(e.contains("unknown backend"), "{e}");
    for bad in ["0", "17"] {
        let e = run(&["--passes", bad]);
        assert!(e.contains(&format!("passes {bad}")), "{e}");
    }
    assert!(!out.exists(), "nothing is written on error");
}

#[test]
fn a_rethresholded_model_detects_as_the_threshold_option() {
    let d = tempfile::tempdir().unwrap();
    let model = d.path().join("t07.sfm");
    let o = sfcnet().args(["model", "--threshold", "0.7", "--out"]).arg(&model).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shown = sfcnet().arg("model").arg(&model).output().unwrap();
    let meta: serde_json::Value = serde_json::from_slice(&shown.stdout).unwrap();
    let embedded: serde_json::Value = serde_json::from_slice(&sfcnet().arg("model").output().unwrap().stdout).unwrap();
    assert_eq!(meta["threshold"].as_f64(), Some(0.7));
    let history = &meta["training"]["threshold_history"];
    assert_eq!(history[history.as_array().unwrap().len() - 1]["replaced"], embedded["threshold"]);
    assert_eq!(meta["config"], embedded["config"], "only the threshold changes");
    let labels = |extra: &[&str], name: &str| {
        let out = d.path().join(name);
        let st = sfcnet().args(["detect", EXAMPLE, "-q", "-o"]).arg(&out).args(extra).output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        read_cloud(&out, None).unwrap().attribute("sharp").unwrap().to_f64()
    };
    let by_file = labels(&["--model", model.to_str().unwrap()], "file.ply");
    assert_eq!(by_file, labels(&["--threshold", "0.7"], "option.ply"));
    assert_ne!(by_file, labels(&[], "default.ply"), "0.7 is not the shipped threshold");
    let bad = d.path().join("bad.sfm");
    let o = sfcnet().args(["model", "--threshold", "1.5", "--out"]).arg(&bad).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("threshold 1.5"), "{e}");
    assert!(!bad.exists(), "a refused threshold wrote a model");
}

#[test]
fn cgal_vcm_peer_runs_through_eval() {
    let Some(bin) = std::env::var_os("SFCNET_VCM_BIN") else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must build benches/cgal_vcm (scripts/test.sh exports SFCNET_VCM_BIN)"
        );
        eprintln!("SFCNET_VCM_BIN not set: build benches/cgal_vcm to run this test");
        return;
    };
    let o = sfcnet()
        .args(["eval", "-q", "--data", ABC, "--points", "3000", "--method", "vcm", "--vcm-bin"])
        .arg(&bin)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let row = text.lines().find(|l| l.starts_with("| CGAL VCM |")).unwrap_or_else(|| panic!("{text}"));
    let recall: f64 = row.split('|').nth(2).unwrap().trim().parse().unwrap();
    // The cube's, cylinder's and part's creases are found (VCM over-marks at 3000 points, so
    // only recall is checked), and a missing harness is a clear error.
    assert!(recall > 80.0, "{row}");
    let o = sfcnet()
        .args(["eval", "-q", "--data", ABC, "--method", "vcm", "--vcm-bin", "/nonexistent/vcm"])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("/nonexistent/vcm"));
}

#[test]
fn train_takes_the_architecture_options_and_refuses_bad_ones() {
    let abc = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/abc");
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("m.sfm");
    let arch = ["--voxel", "0.05", "--k", "12", "--k-query", "6", "--k-ctx", "20", "--channels", "16"];
    let st = sfcnet()
        .args(["train", "-q", "--data", abc, "--val", abc, "--epochs", "1", "--max-models", "1", "--val-models", "1"])
        .args(arch)
        .args(["--query-width", "24", "--points", "3000", "4000", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let dev = sfcnet::detect::learned::device("flex").unwrap();
    let (_, meta) = sfcnet::detect::learned::file::load(&out, &dev).unwrap();
    let c = meta.config;
    assert_eq!((c.voxel, c.k, c.k_query, c.k_ctx), (0.05, 12, 6, 20));
    assert_eq!((c.widths.channels, c.widths.query), (16, 24));
    assert!(c.widths.shape_features, "DGCNN trains with shape features unless told otherwise");
    let points = &meta.training["config"]["points"];
    assert_eq!(points, &serde_json::json!([3000, 4000]), "--points is recorded with the run");
    // Fine-tuning keeps the file's layer shapes and neighbourhoods unless told otherwise.
    let tuned = d.path().join("t.sfm");
    let st = sfcnet()
        .args(["train", "-q", "--data", abc, "--val", abc, "--epochs", "1", "--max-models", "1", "--val-models", "1"])
        .args(["--phase1-epochs", "0", "--k-query", "10", "--init"])
        .arg(&out)
        .arg("--out")
        .arg(&tuned)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let (_, meta) = sfcnet::detect::learned::file::load(&tuned, &dev).unwrap();
    assert_eq!((meta.config.voxel, meta.config.k_query, meta.config.widths), (0.05, 10, c.widths));
    // Out-of-range values are refused before any work, naming the option's field.
    let init = out.to_str().unwrap();
    let bad: [(&[&str], &str); 11] = [
        (&["--voxel", "0"], "voxel"),
        (&["--noise-min", "0.05", "--noise-max", "0.02"], "--noise-min 0.05 --noise-max 0.02"),
        (&["--noise-min=-0.01"], "--noise-min -0.01"),
        (&["--val-noise=-1"], "--val-noise -1"),
        (&["--noise-max", "inf"], "--noise-max inf"),
        (&["--backbone", "pcpnet", "--shape-features"], "shape features"),
        (&["--shape-features", "false", "--init", init], "cannot be removed"),
        (&["--k", "0"], "k = 0"),
        (&["--channels", "1"], "channels"),
        (&["--points", "5000", "3000"], "--points 5000 3000"),
        (&["--points", "0", "10"], "--points 0 10"),
    ];
    for (opt, name) in bad {
        let st = sfcnet()
            .args(["train", "-q", "--data", abc, "--val", abc])
            .args(opt)
            .arg("--out")
            .arg(d.path().join("bad.sfm"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(!st.status.success() && err.contains(name), "{opt:?}: {err}");
    }
    assert!(!d.path().join("bad.sfm").exists(), "a refused run wrote a model");
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    // `sfcnet pipeline schema | head -1` with a reader gone before the first line: Rust
    // ignores SIGPIPE, so without the binary restoring it `println!` panics on the write.
    use std::process::Stdio;
    let mut child =
        sfcnet().args(["pipeline", "schema"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "stderr after a closed pipe: {err}");
}
