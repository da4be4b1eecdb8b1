//! MeshLab filter scripts: the bundled example runs and gives what the same operations give
//! through `sfcnet filter` and through the library; scripts in MeshLab's own layout are read;
//! hostile scripts are refused with the place and what is known, and nothing is written.

use std::process::Command;

use sfcnet::io::read_cloud;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/pipelines/primitives_and_handoff.mlx");

fn sfcnet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sfcnet"))
}

#[test]
fn example_script_equals_filters_and_library() {
    let d = tempfile::tempdir().unwrap();
    let (a, b, c) = (d.path().join("a.ply"), d.path().join("b.ply"), d.path().join("c.ply"));
    // Entry point 1: the script.
    assert!(sfcnet().args(["mlx", "-q", SCRIPT, EXAMPLE, "-o"]).arg(&c).status().unwrap().success());
    // Entry point 2: the same two operations by name (MeshLab-style and python-style names).
    assert!(
        sfcnet()
            .args(["filter", "-q", "Point Set: Extract Feature Lines and Circles", EXAMPLE, "-o"])
            .arg(&a)
            .status()
            .unwrap()
            .success()
    );
    assert!(
        sfcnet()
            .args(["filter", "-q", "apply_sharp_feature_consolidation"])
            .arg(&a)
            .args(["--param", "points=3000", "-o"])
            .arg(&b)
            .status()
            .unwrap()
            .success()
    );
    let via_script = read_cloud(&c, None).unwrap();
    assert!(via_script == read_cloud(&b, None).unwrap(), "script and filters differ");
    // Entry point 3: the library.
    let steps = sfcnet::frontends::mlx::parse(&std::fs::read_to_string(SCRIPT).unwrap(), "example").unwrap();
    assert_eq!(steps.iter().map(|s| s.op.name).collect::<Vec<_>>(), ["extract_primitives", "consolidate"]);
    let lib = sfcnet::frontends::mlx::run(&steps, &read_cloud(std::path::Path::new(EXAMPLE), None).unwrap()).unwrap();
    assert_eq!(lib.len(), 3000);
    assert!(lib.positions() == via_script.positions(), "library and CLI differ");
}

#[test]
fn meshlab_layout_is_read() {
    // As MeshLab writes it: DOCTYPE, enum by index with its choices, description and tooltip,
    // a Param order unlike ours, a missing parameter (default used).
    let text = r#"<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="Point Set: Sharp Feature Detection">
  <Param tooltip="t" description="Sharpness threshold" type="RichFloat" value="0.2" name="threshold"/>
  <Param enum_val0="learned" enum_val1="classic" enum_cardinality="2" type="RichEnum" value="1" name="method" description="m" tooltip="t"/>
 </filter>
</FilterScript>
"#;
    let steps = sfcnet::frontends::mlx::parse(text, "m.mlx").unwrap();
    use sfcnet::frontends::ops::Value;
    assert_eq!(
        steps[0].values,
        vec![
            ("method", Value::Enum("classic".into())),
            ("k", Value::Int(24)),
            ("threshold", Value::Float(0.2)),
            ("passes", Value::Int(2)),
            ("thin", Value::Int(-1)),
            ("refine", Value::Bool(true))
        ]
    );
}

#[test]
fn hostile_scripts_name_the_place_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o.ply");
    let run = |text: &str| {
        let s = d.path().join("s.mlx");
        std::fs::write(&s, text).unwrap();
        let o = sfcnet().arg("mlx").arg(&s).arg(EXAMPLE).arg("-o").arg(&out).output().unwrap();
        assert!(!o.status.success(), "should fail: {text}");
        assert!(!out.exists(), "nothing written");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let head = "<!DOCTYPE FilterScript>\n<FilterScript>\n";
    let e = run(&format!("{head} <filter name=\"Smooth: Laplacian\"/>\n</FilterScript>"));
    assert!(
        e.contains(":3:2:") && e.contains("unknown filter") && e.contains("Point Set: Sharp Feature Detection"),
        "{e}"
    );
    let e = run(&format!(
        "{head} <filter name=\"Point Set: Sharp Feature Detection\">\n  <Param type=\"RichInt\" value=\"5\" name=\"kk\"/>\n </filter>\n</FilterScript>"
    ));
    assert!(e.contains(":4:3:") && e.contains("no parameter `kk`") && e.contains("method, k, threshold"), "{e}");
    let e = run(&format!(
        "{head} <filter name=\"Point Set: Sharp Feature Detection\">\n  <Param type=\"RichFloat\" value=\"5\" name=\"k\"/>\n </filter>\n</FilterScript>"
    ));
    assert!(e.contains("RichInt") && e.contains("RichFloat"), "{e}");
    let e = run(&format!(
        "{head} <filter name=\"Point Set: Sharp Feature Detection\">\n  <Param type=\"RichInt\" value=\"2\" name=\"k\"/>\n </filter>\n</FilterScript>"
    ));
    assert!(e.contains("outside [3, 1024]"), "{e}");
    let e = run(&format!(
        "{head} <filter name=\"Point Set: Sharp Feature Detection\">\n  <Param type=\"RichEnum\" value=\"7\" name=\"method\"/>\n </filter>\n</FilterScript>"
    ));
    assert!(e.contains("enum index 7"), "{e}");
    let e = run("<FilterScript><filter name=\"x\">");
    assert!(e.contains("not a MeshLab script"), "{e}");
    let e = run("<Project/>");
    assert!(e.contains("expected <FilterScript>"), "{e}");
    // A step that fails on the data (a learned threshold of 1 is not a probability) writes nothing.
    let e = run(&format!(
        "{head} <filter name=\"Point Set: Sharp Feature Detection\">\n  <Param type=\"RichFloat\" value=\"1\" name=\"threshold\"/>\n </filter>\n</FilterScript>"
    ));
    assert!(e.contains("threshold"), "{e}");
}
