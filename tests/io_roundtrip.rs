//! Round-trips of every format and encoding, and readers checked on files written by hand.

use std::path::{Path, PathBuf};

use sfcnet::PointCloud;
use sfcnet::geometry::cloud::{Attribute, Grid, Scalar};
use sfcnet::io::{Format, WriteOptions, read_cloud, read_mesh, write_cloud};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn sample_cloud(with_normals: bool) -> PointCloud {
    let pos: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.1, -(i as f32) * 1e-3, 1.0e4 + i as f32 / 7.0]).collect();
    let mut c = PointCloud::try_new(pos).unwrap();
    if with_normals {
        let n: Vec<[f32; 3]> = (0..50).map(|i| [0.0, (i as f32).sin(), (i as f32).cos()]).collect();
        c.set_normals(Some(n)).unwrap();
    }
    // One attribute of every scalar type, with values at the edges of each type's range.
    let types = [
        (Scalar::I8, vec![-128.0, 127.0]),
        (Scalar::U8, vec![0.0, 255.0]),
        (Scalar::I16, vec![-32768.0, 32767.0]),
        (Scalar::U16, vec![0.0, 65535.0]),
        (Scalar::I32, vec![-2147483648.0, 2147483647.0]),
        (Scalar::U32, vec![0.0, 4294967295.0]),
        (Scalar::F32, vec![-1.5e-7, 3.25e9]),
        (Scalar::F64, vec![1.0 / 3.0, -2.0e300]),
    ];
    for (k, (ty, vals)) in types.into_iter().enumerate() {
        let mut data = Vec::new();
        for i in 0..50 {
            ty.encode_le(vals[i % 2], &mut data);
        }
        c.add_attribute(Attribute::from_le_bytes(format!("a{k}"), ty, data).unwrap()).unwrap();
    }
    c
}

fn roundtrip(path: &Path, cloud: &PointCloud, opts: WriteOptions) -> PointCloud {
    write_cloud(path, cloud, None, opts).unwrap();
    read_cloud(path, None).unwrap()
}

#[test]
fn ply_all_encodings_keep_every_bit() {
    let d = tmp();
    let c = sample_cloud(true);
    for (name, opts) in [
        ("a.ply", WriteOptions { ascii: true, big_endian: false, ..Default::default() }),
        ("le.ply", WriteOptions { ascii: false, big_endian: false, ..Default::default() }),
        ("be.ply", WriteOptions { ascii: false, big_endian: true, ..Default::default() }),
    ] {
        let back = roundtrip(&d.path().join(name), &c, opts);
        assert_eq!(back, c, "{name}");
    }
}

#[test]
fn pcd_ascii_and_binary_round_trip() {
    let d = tmp();
    let c = sample_cloud(true);
    for (name, ascii) in [("a.pcd", true), ("b.pcd", false)] {
        let back = roundtrip(&d.path().join(name), &c, WriteOptions { ascii, big_endian: false, ..Default::default() });
        assert_eq!(back, c, "{name}");
    }
}

#[test]
fn xyz_round_trip_with_and_without_normals() {
    let d = tmp();
    for normals in [false, true] {
        let c = sample_cloud(normals);
        let back = roundtrip(&d.path().join("c.xyz"), &c, WriteOptions::default());
        // Text has no type: the shortest decimals of the f32 values are read back as the
        // decimals they are, in a local frame (z is near 10⁴): within half an f32 step of the
        // values written plus one of the local positions (the cloud is 7 wide).
        for i in 0..c.len() {
            let (w, b) = (c.world(i), back.world(i));
            for a in 0..3 {
                let half_step = ((w[a].abs() + 8.0) as f32 * f32::EPSILON) as f64;
                assert!((w[a] - b[a]).abs() <= half_step + 1e-12, "point {i} axis {a}: {} vs {}", w[a], b[a]);
            }
        }
        assert_eq!(back.normals(), c.normals());
        assert!(back.attributes().is_empty());
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn ply_hand_written_double_coordinates_and_face_element_first() {
    let d = tmp();
    // A face element before the vertex element must be skipped; doubles are read; extra
    // properties kept with their type; the list property inside vertex is skipped.
    let mut f = b"ply\nformat binary_big_endian 1.0\ncomment hand made\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty ushort label\nend_header\n".to_vec();
    f.push(3);
    for i in [0i32, 1, 1] {
        f.extend_from_slice(&i.to_be_bytes());
    }
    for (p, l) in [([1.5f64, -2.0, 3.25], 7u16), ([0.0, 1e-3, -4.0], 65535)] {
        for v in p {
            f.extend_from_slice(&v.to_be_bytes());
        }
        f.extend_from_slice(&l.to_be_bytes());
    }
    let c = read_cloud(&write(d.path(), "d.ply", &f), None).unwrap();
    assert_eq!(c.positions(), &[[1.5, -2.0, 3.25], [0.0, 1e-3, -4.0]]);
    let label = c.attribute("label").unwrap();
    assert_eq!(label.scalar(), Scalar::U16);
    assert_eq!(label.to_f64(), vec![7.0, 65535.0]);
}

#[test]
fn ply_ascii_as_meshlab_writes_it() {
    let d = tmp();
    let text = "ply\r\nformat ascii 1.0\r\ncomment VCGLIB generated\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\nproperty uchar alpha\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n0 0 0 0 0 1 255 0 0 255 \r\n1 0 0 0 0 1 0 255 0 255 \r\n0 1 0 0 0 1 0 0 255 255 \r\n3 0 1 2 \r\n";
    let c = read_cloud(&write(d.path(), "m.ply", text.as_bytes()), None).unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(c.normals().unwrap()[2], [0.0, 0.0, 1.0]);
    assert_eq!(c.attribute("green").unwrap().to_f64(), vec![0.0, 255.0, 0.0]);
    assert_eq!(c.attributes().len(), 4);
}

fn lzf_pcd(fields: &str, sizes: &str, types: &str, w: usize, h: usize, soa: &[u8]) -> Vec<u8> {
    let comp = lzf::compress(soa).unwrap_or_else(|_| soa.to_vec());
    let mut f = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT 1 1 1 1\nWIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA binary_compressed\n",
        w * h
    )
    .into_bytes();
    f.extend_from_slice(&(comp.len() as u32).to_le_bytes());
    f.extend_from_slice(&(soa.len() as u32).to_le_bytes());
    f.extend_from_slice(&comp);
    f
}

#[test]
fn pcd_binary_compressed_is_field_major() {
    let d = tmp();
    // 40 points; compressed payload holds all x, then all y, all z, all intensity.
    let n = 40;
    let mut soa = Vec::new();
    for a in 0..3 {
        for i in 0..n {
            soa.extend_from_slice(&((i * 10 + a) as f32).to_le_bytes());
        }
    }
    for i in 0..n {
        soa.extend_from_slice(&(i as u32 * 3).to_le_bytes());
    }
    let f = lzf_pcd("x y z intensity", "4 4 4 4", "F F F U", n, 1, &soa);
    let c = read_cloud(&write(d.path(), "c.pcd", &f), None).unwrap();
    assert_eq!(c.len(), n);
    assert_eq!(c.positions()[5], [50.0, 51.0, 52.0]);
    assert_eq!(c.attribute("intensity").unwrap().get(7), 21.0);
    assert!(c.grid().is_none());
}

#[test]
fn organised_pcd_skips_nan_and_keeps_the_grid() {
    let d = tmp();
    // A 3×2 depth image with two missing pixels (cells 1 and 4).
    let text = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 2\nPOINTS 6\nDATA ascii\n0 0 1\nnan nan nan\n2 0 1\n0 1 1\n1 nan 1\n2 1 1\n";
    let p = write(d.path(), "o.pcd", text.as_bytes());
    let c = read_cloud(&p, None).unwrap();
    assert_eq!(c.positions(), &[[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0, 1.0], [2.0, 1.0, 1.0]]);
    assert_eq!(c.grid(), Some(&Grid { width: 3, height: 2, cells: vec![0, 2, 3, 5] }));
    assert_eq!(c.grid().unwrap().skipped(), 2);
    // Writing it back restores the organisation with NaN in the skipped cells.
    let out = d.path().join("back.pcd");
    write_cloud(&out, &c, None, WriteOptions { ascii: true, big_endian: false, ..Default::default() }).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("WIDTH 3\nHEIGHT 2\n"));
    let body: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("DATA")).skip(1).collect();
    assert_eq!(body, vec!["0 0 1", "nan nan nan", "2 0 1", "0 1 1", "nan nan nan", "2 1 1"]);
    assert_eq!(read_cloud(&out, None).unwrap(), c);
}

#[test]
fn pcd_nan_normals_become_zero() {
    let d = tmp();
    let text = "FIELDS x y z normal_x normal_y normal_z curvature\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n0 0 0 0 0 1 0.5\n1 0 0 nan nan nan 0\n";
    let c = read_cloud(&write(d.path(), "n.pcd", text.as_bytes()), None).unwrap();
    assert_eq!(c.normals().unwrap(), &[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]);
    assert_eq!(c.attribute("curvature").unwrap().get(0), 0.5);
}

#[test]
fn xyz_accepts_comments_commas_and_tabs() {
    let d = tmp();
    let text = "# exported\n1,2,3\n\n4\t5\t6\n  7 8 9  \n";
    let c = read_cloud(&write(d.path(), "p.txt", text.as_bytes()), None).unwrap();
    assert_eq!(c.positions(), &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
}

#[test]
fn obj_every_face_form_negative_indices_and_polygons() {
    let d = tmp();
    let text = "# cube-ish\nmtllib x.mtl\no part\nv 0 0 0 0.1 0.2 0.3 1 1\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nf 1 2 3\nf 1/1 3/3 4/2\nf 1//1 2//1 3//1\nf 1/1/1 2/2/1 3/3/1\nf -4 -3 -2 -1\ng other\nl 1 2\n";
    let m = read_mesh(&write(d.path(), "m.obj", text.as_bytes())).unwrap();
    assert_eq!(m.vertices.len(), 4);
    assert_eq!(m.vertices[0], [0.0, 0.0, 0.0]);
    assert_eq!(
        m.triangles,
        vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 1, 2], [0, 1, 2], [0, 2, 3]],
        "quad fan-triangulated as (0,1,2), (0,2,3)"
    );
    assert!((m.triangle_area(0) - 0.5).abs() < 1e-12);
    // As a cloud, an OBJ gives its vertices.
    let c = read_cloud(&d.path().join("m.obj"), Some(Format::Obj)).unwrap();
    assert_eq!(c.len(), 4);
}

#[test]
fn format_override_reads_a_file_with_another_extension() {
    let d = tmp();
    let p = write(d.path(), "scan.dat", b"1 2 3\n");
    assert!(read_cloud(&p, None).is_err());
    assert_eq!(read_cloud(&p, Some(Format::Xyz)).unwrap().len(), 1);
}

#[test]
fn minimal_ascii_files_without_a_final_newline() {
    let d = tmp();
    let ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 2 3";
    assert_eq!(read_cloud(&write(d.path(), "m.ply", ply.as_bytes()), None).unwrap().positions()[1], [1.0, 2.0, 3.0]);
    let pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n0 0 0\n1 2 3";
    assert_eq!(read_cloud(&write(d.path(), "m.pcd", pcd.as_bytes()), None).unwrap().positions()[1], [1.0, 2.0, 3.0]);
}
