//! Replays every fuzz target over its committed corpus (`fuzz/corpus/<target>/`), with the very
//! bodies that `cargo fuzz` runs (`fuzz/targets.rs`): the findings of past fuzzing stay fixed,
//! and CI covers the targets without nightly or libFuzzer. `bash scripts/fuzz.sh` fuzzes.

#[path = "../fuzz/targets.rs"]
mod targets;

use std::path::Path;

#[test]
fn every_target_survives_its_corpus() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let mut total = 0;
    for (name, body) in targets::TARGETS {
        let dir = root.join(name);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e} (each target keeps a corpus)", dir.display()))
            .map(|e| e.expect("a directory entry").path())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "{}: the corpus is empty", dir.display());
        for f in &files {
            let data = std::fs::read(f).expect("a corpus file");
            // A panic names the input, so that `cargo fuzz run NAME FILE` reproduces it.
            let outcome = std::panic::catch_unwind(|| body(&data));
            assert!(outcome.is_ok(), "{name}: {} fails", f.display());
        }
        total += files.len();
    }
    assert!(total >= targets::TARGETS.len());
}
