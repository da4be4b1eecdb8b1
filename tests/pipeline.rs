//! YAML pipelines: the bundled example runs and matches the same operations run through
//! `sfcnet filter`; globs, `--set` and `--dry-run`; hostile pipelines are refused with the
//! line, column and what is valid, before anything is written; a failing input does not lose
//! the others' results; the published JSON Schema is the registry's and accepts the examples
//! (checked with Python's `jsonschema`, a second implementation).

use std::path::Path;
use std::process::Command;

use sfcnet::io::read_cloud;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

fn sfcnet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sfcnet"))
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn example_pipeline_runs_and_matches_the_filters() {
    let d = tempfile::tempdir().unwrap();
    // The example writes under target/pipeline-out/ relative to the working directory.
    let o = sfcnet()
        .current_dir(d.path())
        .args(["pipeline", "run", "-q"])
        .arg(format!("{ROOT}/examples/pipelines/primitives_and_handoff.yaml"))
        .args(["--set", &format!("raw.filename={EXAMPLE}")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.path().join("target/pipeline-out");
    for f in ["part_features.ply", "part.png", "part_primitives.ply", "part_handoff.ply", "part_poisson.mlx"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // The same through `sfcnet filter`.
    let b = d.path().join("b.ply");
    assert!(sfcnet().args(["filter", "-q", "sharp_features", EXAMPLE, "-o"]).arg(&b).status().unwrap().success());
    assert!(read_cloud(&out.join("part_features.ply"), None).unwrap() == read_cloud(&b, None).unwrap());
    let h = d.path().join("h.ply");
    assert!(
        sfcnet()
            .args(["filter", "-q", "reconstruction_handoff", EXAMPLE, "--param", "points=3000", "--param"])
            .arg(format!("script={}", d.path().join("h.mlx").display()))
            .arg("-o")
            .arg(&h)
            .status()
            .unwrap()
            .success()
    );
    assert!(read_cloud(&out.join("part_handoff.ply"), None).unwrap() == read_cloud(&h, None).unwrap());
    assert_eq!(std::fs::read(out.join("part_poisson.mlx")).unwrap(), std::fs::read(d.path().join("h.mlx")).unwrap());
}

#[test]
fn globs_set_and_dry_run() {
    let d = tempfile::tempdir().unwrap();
    for name in ["a.ply", "b.ply"] {
        std::fs::copy(EXAMPLE, d.path().join(name)).unwrap();
    }
    std::fs::write(
        d.path().join("c.ply"),
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n",
    )
    .unwrap();
    let pipe = write(
        d.path(),
        "p.yaml",
        &format!(
            "pipeline:\n  - type: readers.ply\n    options: {{filename: '{0}/*.ply'}}\n  - type: filters.subsample\n    tag: sub\n    options: {{points: 500}}\n  - type: writers.xyz\n    options: {{filename: '{0}/out/{{stem}}.xyz'}}\n",
            d.path().display()
        ),
    );
    let o =
        sfcnet().args(["pipeline", "run"]).arg(&pipe).args(["--set", "sub.points=123", "--dry-run"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && text.contains("points=123") && text.contains("3 input(s)"), "{text}");
    assert!(!d.path().join("out").exists(), "a dry run writes nothing");
    let o = sfcnet().args(["pipeline", "run", "-q"]).arg(&pipe).args(["--set", "sub.points=123"]).output().unwrap();
    // c.ply is truncated: reported, while a and b are written.
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("c.ply") && err.contains("1 of 3 inputs failed"), "{err}");
    for s in ["a", "b"] {
        let c = read_cloud(&d.path().join(format!("out/{s}.xyz")), None).unwrap();
        assert_eq!(c.len(), 123);
    }
    assert!(!d.path().join("out/c.xyz").exists());
    // Bad overrides.
    let o =
        sfcnet().args(["pipeline", "run"]).arg(&pipe).args(["--set", "nope.points=1", "--dry-run"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("no stage is tagged `nope`; tags: stage1, sub, stage3"));
    let o =
        sfcnet().args(["pipeline", "run"]).arg(&pipe).args(["--set", "sub.points=0", "--dry-run"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside [1,"));
}

#[test]
fn hostile_pipelines_give_the_place_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o.ply");
    let reader = format!("  - type: readers.ply\n    options:\n      filename: {EXAMPLE}\n");
    let writer = format!("  - type: writers.ply\n    options:\n      filename: {}\n", out.display());
    let check = |body: &str, want: &[&str]| {
        let p = write(d.path(), "p.yaml", body);
        let o = sfcnet().args(["pipeline", "run", "-q"]).arg(&p).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success(), "should fail:\n{body}");
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}");
        }
        assert!(!out.exists(), "nothing is written");
    };
    check(
        &format!("pipeline:\n{reader}  - type: filters.smooth\n{writer}"),
        &["p.yaml:5:11", "unknown stage type `filters.smooth`", "filters.sharp_features"],
    );
    check(
        &format!("pipeline:\n{reader}  - type: filters.sharp_features\n    options:\n      kk: 3\n{writer}"),
        &["p.yaml:7:7", "no option `kk`", "valid: method, k, threshold"],
    );
    check(
        &format!("pipeline:\n{reader}  - type: filters.sharp_features\n    options:\n      k: many\n{writer}"),
        &["p.yaml:7:10", "not an integer"],
    );
    check(
        &format!("pipeline:\n{reader}  - type: filters.sharp_features\n    options:\n      k: 2\n{writer}"),
        &["p.yaml:7:10", "outside [3, 1024]"],
    );
    check(
        &format!("pipeline:\n{reader}  - type: filters.sharp_features\n    options:\n      method: neural\n{writer}"),
        &["not one of learned, classic"],
    );
    // A cycle: a stage naming itself or a later stage as input.
    check(
        &format!(
            "pipeline:\n{reader}  - type: filters.normalize\n    tag: a\n    inputs: [b]\n  - type: filters.normalize\n    tag: b\n    inputs: [a]\n{writer}"
        ),
        &["p.yaml:7:14", "input `b` is not an earlier stage", "cycles"],
    );
    check(&format!("pipeline:\n  - type: filters.normalize\n{reader}{writer}"), &["start with a reader"]);
    check(&format!("pipeline:\n{reader}  - type: writers.ply\n"), &["needs the option `filename`"]);
    check(
        &format!(
            "pipeline:\n{reader}  - type: writers.ply\n    options:\n      filename: {}\n",
            d.path().join("o.pcd").display()
        ),
        &["expects a .ply file name"],
    );
    check(&format!("version: 2\npipeline:\n{reader}{writer}"), &["p.yaml:1:10", "version 2 is not supported"]);
    check(
        &format!("pipeline:\n{reader}  - type: filters.normalize\n    optoins: {{}}\n{writer}"),
        &["p.yaml", "optoins"],
    );
    check("stages: []\n", &["p.yaml", "pipeline"]);
    // A missing input file fails at run time, before any output is moved into place.
    check(
        &format!("pipeline:\n  - type: readers.ply\n    options:\n      filename: /nonexistent/x.ply\n{writer}"),
        &["/nonexistent/x.ply"],
    );
}

#[test]
fn published_schema_is_the_registry_schema_and_accepts_the_examples() {
    let committed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{ROOT}/docs/pipeline.schema.json")).unwrap()).unwrap();
    assert!(
        committed == sfcnet::frontends::pipeline::json_schema(),
        "docs/pipeline.schema.json is stale: run `sfcnet pipeline schema > docs/pipeline.schema.json`"
    );
    let have =
        Command::new("python3").args(["-c", "import yaml, jsonschema"]).output().is_ok_and(|o| o.status.success());
    if !have {
        assert!(std::env::var_os("CI").is_none(), "CI must have PyYAML and jsonschema (scripts/test.sh installs them)");
        return;
    }
    let script = r#"
import json, sys, yaml, jsonschema
schema = json.load(open(sys.argv[1]))
jsonschema.Draft202012Validator.check_schema(schema)
for f in sys.argv[2:]:
    jsonschema.validate(yaml.safe_load(open(f)), schema)  # JSON is YAML too
bad = yaml.safe_load(open(sys.argv[2]))
bad["pipeline"][1]["options"] = {"k": "many"}
try:
    jsonschema.validate(bad, schema)
    sys.exit("a bad pipeline validated")
except jsonschema.ValidationError:
    print("ok")
"#;
    let o = Command::new("python3")
        .args(["-c", script])
        .arg(format!("{ROOT}/docs/pipeline.schema.json"))
        .arg(format!("{ROOT}/examples/pipelines/primitives_and_handoff.yaml"))
        .arg(format!("{ROOT}/examples/pipelines/primitives_and_handoff.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A stage as (type, tag, input, values), for comparing two spellings.
type StageSummary = (String, String, Option<usize>, Vec<(&'static str, sfcnet::frontends::ops::Value)>);

/// The stages of a pipeline, summarised.
fn stages(text: &str, origin: &str) -> Vec<StageSummary> {
    let p = sfcnet::frontends::pipeline::parse(text, origin, &[]).unwrap_or_else(|e| panic!("{origin}: {e}"));
    p.stages.into_iter().map(|s| (s.kind, s.tag, s.input, s.values)).collect()
}

#[test]
fn pdal_form_yaml_and_json_read_as_the_nested_form() {
    let nested = r#"
pipeline:
  - type: readers.ply
    tag: raw
    options: {filename: in.ply}
  - type: filters.sharp_features
    options: {method: classic, k: 16}
  - type: filters.primitives
    inputs: [raw]
  - type: writers.pcd
    options: {filename: out.pcd}
"#;
    // PDAL's own spellings: options beside `type`, one input as a string, bare file names as
    // the first (reader) and last (writer) stages, and the same as JSON, with or without the
    // enclosing object.
    let pdal = r#"
pipeline:
  - type: readers.ply
    tag: raw
    filename: in.ply
  - type: filters.sharp_features
    method: classic
    k: 16
  - type: filters.primitives
    inputs: raw
  - out.pcd
"#;
    let json = r#"{"pipeline": [{"type": "readers.ply", "tag": "raw", "filename": "in.ply"},
        {"type": "filters.sharp_features", "options": {"method": "classic"}, "k": 16},
        {"type": "filters.primitives", "inputs": ["raw"]}, "out.pcd"]}"#;
    let want = stages(nested, "nested.yaml");
    assert_eq!(stages(pdal, "pdal.yaml"), want);
    assert_eq!(stages(json, "pdal.json"), want);
    let bare = r#"["in.ply", {"type": "filters.sharp_features", "method": "classic", "k": 16}, "out.pcd"]"#;
    let got = stages(bare, "bare.json");
    assert_eq!((got[0].0.as_str(), got[2].0.as_str()), ("readers.ply", "writers.pcd"));
    assert_eq!(got[1].3, want[1].3);
    // Mistakes in the new forms are placed and explained like the others.
    let err = |t: &str| sfcnet::frontends::pipeline::parse(t, "p.yaml", &[]).unwrap_err().to_string();
    let e = err("pipeline:\n  - in.ply\n  - mid.ply\n  - out.ply\n");
    assert!(e.contains("p.yaml:3:") && e.contains("first stage or a writer as the last"), "{e}");
    let e = err("pipeline:\n  - in.ply\n  - type: filters.sharp_features\n    k: 16\n    options: {k: 8}\n");
    assert!(e.contains("option `k` is given twice"), "{e}");
    let e = err("pipeline:\n  - in.ply\n  - type: filters.sharp_features\n    kk: 16\n");
    assert!(e.contains("p.yaml:4:5") && e.contains("no option `kk`"), "{e}");
    let e = err("pipeline:\n  - in.ply\n  - tag: x\n");
    assert!(e.contains("p.yaml:3:") && e.contains("needs a `type`"), "{e}");
    let e = err("pipeline:\n  - in.dxf\n");
    assert!(e.contains("no readers stage for the extension `.dxf`"), "{e}");
}

#[test]
fn the_json_example_is_the_yaml_example() {
    let read = |f: &str| std::fs::read_to_string(format!("{ROOT}/examples/pipelines/{f}")).unwrap();
    assert_eq!(
        stages(&read("primitives_and_handoff.json"), "json"),
        stages(&read("primitives_and_handoff.yaml"), "yaml")
    );
}
