//! The Figure-9 pipeline (benches/fig9_poisson.py) runs end to end with Open3D from PyPI
//! (installed by scripts/test.sh) on two synthetic models, and reports five finite distances.

use std::process::Command;

#[test]
fn figure9_pipeline_runs_with_open3d() {
    let have = Command::new("python3").args(["-c", "import open3d"]).output().is_ok_and(|o| o.status.success());
    if !have {
        assert!(std::env::var_os("CI").is_none(), "CI must have Open3D (scripts/test.sh installs open3d-cpu)");
        eprintln!("open3d not installed: run scripts/test.sh to install it");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let st = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
        .args(["data", "synth", "-q", "--count", "2", "--seed", "3", "--out"])
        .arg(d.path())
        .status()
        .unwrap();
    assert!(st.success());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/fig9_poisson.py");
    let out =
        Command::new("python3").arg(script).arg(env!("CARGO_BIN_EXE_sfcnet")).arg(d.path()).arg("2").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    // A status without a code is a signal (a crash inside Open3D): say so.
    assert!(out.status.success(), "{:?}\n{text}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    let values: Vec<f64> = text.lines().skip(2).filter_map(|l| l.rsplit('|').nth(1)?.trim().parse().ok()).collect();
    assert_eq!(values.len(), 5, "{text}");
    // Poisson meshes of 10k-point clouds of unit-scale parts stay within a few 1e-2 of the truth.
    assert!(values.iter().all(|v| v.is_finite() && *v > 0.0 && *v < 5.0), "{text}");
}
