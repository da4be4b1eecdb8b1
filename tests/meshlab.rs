//! The MeshLab script that `sfcnet consolidate --mlx` writes runs in real MeshLab
//! (`meshlabserver` under `xvfb-run`, installed by scripts/test.sh) and produces a mesh.

use std::process::Command;

use sfcnet::io::read_cloud;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

fn have(cmd: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {cmd}")]).output().is_ok_and(|o| o.status.success())
}

#[test]
fn screened_poisson_script_runs_in_meshlab() {
    if !(have("meshlabserver") && have("xvfb-run")) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have meshlabserver and xvfb-run (scripts/test.sh installs them)"
        );
        eprintln!("meshlabserver not installed: run scripts/test.sh to install it");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (cloud, mlx, mesh) = (d.path().join("c.ply"), d.path().join("p.mlx"), d.path().join("m.ply"));
    let st = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
        .args(["consolidate", "-q", EXAMPLE, "--points", "4000", "-o"])
        .arg(&cloud)
        .arg("--mlx")
        .arg(&mlx)
        .status()
        .unwrap();
    assert!(st.success());
    let out = Command::new("xvfb-run")
        .args(["-a", "meshlabserver", "-i"])
        .arg(&cloud)
        .arg("-o")
        .arg(&mesh)
        .arg("-s")
        .arg(&mlx)
        .current_dir(d.path())
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "meshlabserver failed:\n{log}");
    let text = std::fs::read(&mesh).unwrap();
    let head = String::from_utf8_lossy(&text[..text.len().min(400)]).to_string();
    let faces: usize =
        head.lines().find_map(|l| l.strip_prefix("element face ")).and_then(|n| n.trim().parse().ok()).unwrap_or(0);
    assert!(faces > 1000, "{faces} faces:\n{head}");
    // The mesh spans the part (80 × 50 × 40 mm) within a few millimetres.
    let m = read_cloud(&mesh, None).unwrap();
    let (lo, hi) = m.bounds().unwrap();
    for (a, ext) in [80.0f32, 50.0, 40.0].into_iter().enumerate() {
        assert!((hi[a] - lo[a] - ext).abs() < 6.0, "axis {a}: {} vs {ext}", hi[a] - lo[a]);
    }
}
