//! The committed C header must be exactly what cbindgen generates from `src/frontends/ffi.rs`.

use std::path::Path;

#[test]
fn committed_header_matches_the_rust_side() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src/frontends/ffi.rs"))
        .generate()
        .expect("cbindgen parses src/frontends/ffi.rs")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("utf-8 header");
    let path = root.join("include/sfcnet/sfcnet.h");
    if std::env::var_os("SFCNET_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write header");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/sfcnet/sfcnet.h is stale; regenerate with SFCNET_BLESS=1 cargo test --test c_header"
    );
}
