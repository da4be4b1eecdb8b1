//! Hostile files: each gives an error that names the file, the place and the problem; none
//! panics.

use std::path::PathBuf;

use sfcnet::io::{IoError, read_cloud, read_mesh};

fn file(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    (d, p)
}

/// Reads `bytes` as `name` and returns the error text, which must start with the path.
fn err(name: &str, bytes: &[u8]) -> String {
    let (_d, p) = file(name, bytes);
    let e = read_cloud(&p, None).expect_err("hostile file must be rejected");
    let s = e.to_string();
    assert!(s.starts_with(&p.display().to_string()), "error does not name the file: {s}");
    s
}

fn assert_has(s: &str, parts: &[&str]) {
    for p in parts {
        assert!(s.contains(p), "`{s}` lacks `{p}`");
    }
}

const PLY_HEAD: &str = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

#[test]
fn truncated_binary_ply() {
    let mut f = PLY_HEAD.as_bytes().to_vec();
    f.extend(std::iter::repeat_n(0u8, 12 * 2 + 5));
    assert_has(&err("t.ply", &f), &["vertex element", "3 vertices", "truncated"]);
}

#[test]
fn huge_vertex_count_in_a_tiny_file_is_rejected_before_allocating() {
    let f = PLY_HEAD.replace("vertex 3", "vertex 4000000000000");
    assert_has(&err("h.ply", f.as_bytes()), &["4000000000000 vertices", "truncated or wrong count"]);
    let pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 999999999999\nHEIGHT 1\nDATA binary\nabc";
    assert_has(&err("h.pcd", pcd.as_bytes()), &["truncated"]);
    let pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 99999999\nHEIGHT 1\nDATA ascii\n1 2 3\n";
    assert_has(&err("h2.pcd", pcd.as_bytes()), &["99999999 points", "truncated or wrong count"]);
}

#[test]
fn ascii_ply_non_numeric_token_and_wrong_count() {
    let head =
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    assert_has(
        &err("a.ply", format!("{head}0 0 0\n1 zwei 3\n").as_bytes()),
        &["vertex 1 (line 9)", "`zwei` is not a valid float"],
    );
    assert_has(
        &err("b.ply", format!("{head}0.000 0.000 0.000\n1.0 2.0\n").as_bytes()),
        &["vertex 1", "expected more values"],
    );
    assert_has(
        &err("c.ply", format!("{head}0 0 0 0\n1 2 3\n").as_bytes()),
        &["vertex 0", "expected 3 values, found 4"],
    );
    assert_has(
        &err("d.ply", format!("{head}0.00000 0.00000 0.00000\n").as_bytes()),
        &["vertex 1", "after 1 of 2 vertices", "truncated"],
    );
}

#[test]
fn nan_and_inf_coordinates() {
    let head =
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    assert_has(&err("n.ply", format!("{head}0 0 0\n1 nan 3\n").as_bytes()), &["vertex 1", "position is not finite"]);
    assert_has(&err("n.xyz", b"1 2 3\n4 inf 6\n"), &["line 2", "not finite"]);
    let (_d, p) = file("n.obj", b"v 0 0 0\nv 1 NaN 0\n");
    assert_has(&read_mesh(&p).unwrap_err().to_string(), &["line 2", "not finite"]);
}

#[test]
fn unknown_property_type_and_header_errors() {
    let f = PLY_HEAD.replace("property float y", "property quaternion y");
    assert_has(&err("u.ply", f.as_bytes()), &["header line 5", "unknown property type `quaternion`"]);
    let f = PLY_HEAD.replace("binary_little_endian", "binary_middle_endian");
    assert_has(&err("f.ply", f.as_bytes()), &["header line 2", "binary_middle_endian"]);
    assert_has(&err("m.ply", b"plx\nformat ascii 1.0\n"), &["line 1", "not a PLY file"]);
    assert_has(&err("e.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n"), &["before `end_header`"]);
    let f = PLY_HEAD.replace("property float z\n", "");
    assert_has(&err("z.ply", f.as_bytes()), &["lacks x, y or z"]);
    let pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nDATA ascii\n1 2 3\n";
    assert_has(&err("q.pcd", pcd.as_bytes()), &["field `z`", "unsupported TYPE Q"]);
    let pcd = "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n";
    assert_has(&err("s.pcd", pcd.as_bytes()), &["FIELDS has 3 entries but SIZE has 2"]);
}

#[test]
fn empty_clouds() {
    let f = PLY_HEAD.replace("vertex 3", "vertex 0");
    let (_d, p) = file("e.ply", f.as_bytes());
    assert!(matches!(read_cloud(&p, None), Err(IoError::Empty { .. })));
    assert_has(&err("e.xyz", b"# nothing here\n\n"), &["no valid point"]);
    // An organised PCD whose every pixel is missing is empty too.
    let pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\nnan nan nan\nnan nan nan\n";
    assert_has(&err("e.pcd", pcd.as_bytes()), &["no valid point"]);
}

#[test]
fn garbage_and_binary_noise_in_text_formats() {
    let noise: Vec<u8> = (0..2000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    for name in ["g.ply", "g.pcd", "g.xyz", "g.obj"] {
        let (_d, p) = file(name, &noise);
        assert!(read_cloud(&p, None).is_err(), "{name}");
    }
    assert_has(&err("w.xyz", b"1 2 3\n1 2 3 4 5 6\n"), &["line 2", "6 values but earlier lines have 3"]);
    assert_has(&err("w2.xyz", b"1 2\n"), &["line 1", "expected 3 or 6 values"]);
}

#[test]
fn corrupt_compressed_pcd() {
    let head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA binary_compressed\n";
    let mut f = head.as_bytes().to_vec();
    f.extend_from_slice(&10u32.to_le_bytes());
    f.extend_from_slice(&24u32.to_le_bytes());
    f.extend_from_slice(&[0xff; 10]);
    assert_has(&err("c.pcd", &f), &["corrupt"]);
    let mut f = head.as_bytes().to_vec();
    f.extend_from_slice(&10u32.to_le_bytes());
    f.extend_from_slice(&999u32.to_le_bytes());
    assert_has(&err("d.pcd", &f), &["uncompressed size 999 does not match 2 points × 12 bytes"]);
    let mut f = head.as_bytes().to_vec();
    f.extend_from_slice(&500u32.to_le_bytes());
    f.extend_from_slice(&24u32.to_le_bytes());
    f.extend_from_slice(&[0; 3]);
    assert_has(&err("e.pcd", &f), &["truncated"]);
}

#[test]
fn obj_bad_faces() {
    let bad = |text: &str, parts: &[&str]| {
        let (_d, p) = file("f.obj", text.as_bytes());
        assert_has(&read_mesh(&p).unwrap_err().to_string(), parts);
    };
    bad("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", &["line 4", "vertex index 4 is out of range"]);
    bad("v 0 0 0\nf 1 2\n", &["line 2"]);
    bad("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", &["index 0 is out of range"]);
    bad("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n", &["index -9 is out of range"]);
    bad("v 0 0\n", &["line 1", "at least 3 numbers"]);
    bad("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n", &["`x` is not a texture index"]);
}

#[test]
fn missing_file_and_unknown_extension() {
    let e = read_cloud(std::path::Path::new("/nonexistent/dir/cloud.ply"), None).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/dir/cloud.ply"));
    let (_d, p) = file("cloud.dxf", b"x");
    assert_has(&read_cloud(&p, None).unwrap_err().to_string(), &["cannot tell the format"]);
}
