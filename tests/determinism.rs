//! Determinism: the same input and seed give byte-identical output files, run after run and
//! whatever the thread count (`--threads 1`, `2`, `8`), for detection, extraction and the
//! reconstruction hand-off, each with its default (learned) detector.

use std::path::Path;
use std::process::Command;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/part.ply");

/// Runs the three commands with `threads` workers into `dir`; returns every output's bytes.
fn outputs(dir: &Path, threads: &str) -> Vec<(String, Vec<u8>)> {
    let run = |args: &[&str]| {
        let st = Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(["-q", "--threads", threads]).args(args).output();
        let st = st.expect("the sfcnet binary runs");
        assert!(st.status.success(), "{args:?}: {}", String::from_utf8_lossy(&st.stderr));
    };
    let p = |name: &str| dir.join(name).display().to_string();
    run(&["detect", EXAMPLE, "-o", &p("labels.ply"), "--consolidated", &p("moved.ply")]);
    run(&["extract", EXAMPLE, "-o", &p("primitives.json"), "--obj", &p("primitives.obj")]);
    run(&["consolidate", EXAMPLE, "-o", &p("handoff.ply"), "--points", "3000", "--mlx", &p("poisson.mlx")]);
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("the output folder")
        .map(|e| {
            let path = e.expect("an entry").path();
            let name = path.file_name().expect("a file name").to_string_lossy().into_owned();
            (name, std::fs::read(&path).expect("an output file"))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn outputs_are_identical_across_runs_and_thread_counts() {
    let root = tempfile::tempdir().expect("a temporary folder");
    let mut runs = Vec::new();
    for (i, threads) in ["2", "1", "2", "8"].iter().enumerate() {
        let dir = root.path().join(format!("run{i}"));
        std::fs::create_dir(&dir).expect("a run folder");
        runs.push((threads, outputs(&dir, threads)));
    }
    let (_, first) = &runs[0];
    let names: Vec<&str> = first.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["handoff.ply", "labels.ply", "moved.ply", "poisson.mlx", "primitives.json", "primitives.obj"],
        "every command wrote its files"
    );
    for (threads, files) in &runs[1..] {
        for ((name, a), (_, b)) in first.iter().zip(files) {
            assert!(a == b, "{name} differs between --threads 2 and --threads {threads}");
        }
    }
}
