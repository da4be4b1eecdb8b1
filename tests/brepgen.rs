//! The B-rep training-data generator (`scripts/brepgen`, OpenCascade through `cadquery-ocp`):
//! a small seeded run whose every model the ABC loader reads and the ground-truth audit passes
//! (closed, oriented meshes; flags that agree with the mesh's dihedral angles; every mesh edge
//! sharper than 30° on a sharp curve), and whose model i depends only on (seed, i).
//!
//! The generator is an offline Python tool: where `python3` cannot import OCP the test is
//! skipped, except under CI (`CI` set), where `scripts/test.sh` installs it and a missing
//! kernel is a failure.

use std::path::Path;
use std::process::Command;

use sfcnet::groundtruth::abc::audit::{AuditConfig, audit_files};

fn generator() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/brepgen/brepgen.py")
}

fn have_ocp() -> bool {
    Command::new("python3").args(["-c", "import OCP, numpy"]).output().is_ok_and(|o| o.status.success())
}

fn generate(out: &Path, seed: u64, start: usize, count: usize) {
    let o = Command::new("python3")
        .arg(generator())
        .args(["--out", out.to_str().unwrap(), "--seed", &seed.to_string()])
        .args(["--start", &start.to_string(), "--count", &count.to_string()])
        .output()
        .expect("python3 runs");
    assert!(o.status.success(), "generator failed: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn brep_parts_load_pass_the_audit_and_depend_only_on_seed_and_index() {
    if !have_ocp() {
        assert!(std::env::var_os("CI").is_none(), "CI needs cadquery-ocp (scripts/test.sh installs it)");
        eprintln!("skipped: python3 cannot import OCP (pip install -r scripts/brepgen/requirements.txt)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    generate(&a, 5, 0, 24);
    let models = sfcnet::groundtruth::abc::find_models(&a).unwrap();
    assert_eq!(models.len(), 24);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("brep_summary.json")).unwrap()).unwrap();
    let families = summary["families"].as_object().unwrap().values().filter(|n| n.as_u64() > Some(0)).count();
    assert!(families >= 7, "24 parts should span most of the 11 families: {summary}");
    let (mut sharp, mut concave, mut mild) = (0, 0, 0);
    for (obj, yml) in &models {
        let audit = audit_files(obj, yml, &AuditConfig::default()).unwrap();
        assert!(audit.passed(), "{}: {audit:?}", obj.display());
        assert_eq!(audit.unmeasured_curves, 0, "{}", obj.display());
        let gt = sfcnet::groundtruth::abc::load(obj, yml).unwrap();
        assert!(gt.unsupported.is_empty(), "{}: {:?}", obj.display(), gt.unsupported);
        assert_eq!(gt.curves.len(), audit.sharp_curves);
        assert!(!gt.curves.is_empty());
        // Every sharp curve passes through the mesh vertices it names.
        let text = std::fs::read_to_string(yml).unwrap();
        sharp += gt.curves.len();
        concave += text.matches("convex: false").count();
        mild += text
            .lines()
            .filter_map(|l| l.trim().strip_prefix("angle: "))
            .filter_map(|a| a.parse::<f64>().ok())
            .filter(|&a| (30.0..60.0).contains(&a))
            .count();
    }
    assert!(sharp > 200 && concave > 20 && mild > 20, "sharp {sharp}, concave {concave}, 30-60 degrees {mild}");
    // Model 22 alone, generated on its own, is byte-identical.
    generate(&b, 5, 22, 1);
    for suffix in [".obj", "_features.yml"] {
        let name = format!("brep_00022{suffix}");
        assert_eq!(std::fs::read(a.join(&name)).unwrap(), std::fs::read(b.join(&name)).unwrap(), "{name}");
    }
}
