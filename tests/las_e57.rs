//! LAS/LAZ and E57: exact coordinates far from the origin in every format, a LAS file built
//! byte by byte here (not by the `las` crate) read field by field, round trips, the detection
//! unchanged by a translation to UTM-like coordinates, hostile files refused by name and place,
//! and the exchange with laspy/lazrs and pye57 (scripts/crosscheck_formats.py).

use std::path::Path;
use std::process::Command;

use sfcnet::geometry::cloud::{Attribute, PointCloud, Scalar};
use sfcnet::io::{Format, LasWriteOptions, WriteOptions, read_cloud, read_e57, read_las, write_cloud, write_las};

/// A box surface of `n` points, side `size`, centred at `centre`, in f64 file coordinates.
fn box_points(n: usize, centre: [f64; 3], size: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|i| {
            let mut p = [next(), next(), next()];
            p[i % 3] = if next() > 0.0 { 1.0 } else { -1.0 };
            std::array::from_fn(|a| centre[a] + 0.5 * size * p[a])
        })
        .collect()
}

fn world(c: &PointCloud) -> Vec<[f64; 3]> {
    (0..c.len()).map(|i| c.world(i)).collect()
}

fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs())).fold(0.0, f64::max)
}

#[test]
fn far_and_tiny_clouds_keep_their_coordinates_in_every_format() {
    let d = tempfile::tempdir().unwrap();
    // (centre, extent): UTM-like eastings and northings, and a millimetre-wide cloud far away.
    for (centre, size) in [([5e5; 3], 20.0), ([5e6; 3], 20.0), ([5e5, 4e6, 300.0], 1e-3), ([0.0; 3], 2.0)] {
        let pts = box_points(2000, centre, size, 7);
        let cloud = PointCloud::from_world(&pts, None).unwrap();
        // f32 local positions hold a point to 2^-24 of the extent (one half-ulp at the box's edge).
        let f32_bound = size * 2f64.powi(-24) + 1e-9 * size;
        assert!(max_diff(&world(&cloud), &pts) <= f32_bound, "in memory at {centre:?}");
        if centre[0] != 0.0 {
            assert!(cloud.has_origin());
        }
        for (name, ascii) in [("a.ply", true), ("b.ply", false), ("a.pcd", true), ("b.pcd", false), ("c.xyz", true)] {
            let path = d.path().join(name);
            write_cloud(&path, &cloud, None, WriteOptions { ascii, ..Default::default() }).unwrap();
            let back = read_cloud(&path, None).unwrap();
            let err = max_diff(&world(&back), &pts);
            // Binary files hold origin + position exactly in f64; text holds the f32 position's
            // decimals, read back into a frame of its own: two roundings of the local f32.
            assert!(err <= 2.0 * f32_bound, "{name} at {centre:?} size {size}: {err}");
        }
        for name in ["d.las", "e.laz"] {
            let path = d.path().join(name);
            write_cloud(&path, &cloud, None, WriteOptions::default()).unwrap();
            let back = read_cloud(&path, None).unwrap();
            let step = back.quantization().unwrap().scale[0];
            // The automatic grid is 10^-7 of the extent, rounded down to a power of ten.
            assert!(step <= size * 1e-7 && step > size * 1e-8, "{name}: grid step {step} for extent {size}");
            let err = max_diff(&world(&back), &pts);
            assert!(err <= 0.5 * step + 2.0 * f32_bound, "{name} at {centre:?}: {err} (step {step})");
        }
    }
}

#[test]
fn detection_does_not_change_when_the_cloud_moves_to_utm_coordinates() {
    let d = tempfile::tempdir().unwrap();
    let near = box_points(10_000, [0.0; 3], 20.0, 11);
    let labels = |tag: &str, shift: [f64; 3]| -> Vec<f64> {
        let pts: Vec<[f64; 3]> = near.iter().map(|p| std::array::from_fn(|a| p[a] + shift[a])).collect();
        let input = d.path().join(format!("{tag}.ply"));
        write_cloud(&input, &PointCloud::from_world(&pts, None).unwrap(), None, WriteOptions::default()).unwrap();
        let out = d.path().join(format!("{tag}_out.las"));
        let st =
            Command::new(env!("CARGO_BIN_EXE_sfcnet")).args(["-q", "detect"]).arg(&input).arg("-o").arg(&out).status();
        assert!(st.unwrap().success());
        read_cloud(&out, None).unwrap().attribute("sharp").unwrap().to_f64()
    };
    let base = labels("near", [0.0; 3]);
    let sharp = base.iter().filter(|&&v| v != 0.0).count();
    assert!(sharp > 200, "{sharp} sharp points on a box");
    // A shift onto the origin's grid (tens of metres here) leaves the local frame as it was:
    // the very same labels.
    assert_eq!(labels("aligned", [512_340.0, 5_123_450.0, 250.0]), base);
    // Any other shift moves the local positions by f32 roundings (10⁻⁶ of the extent), so a
    // label on the threshold may flip.
    let moved = labels("far", [512_345.678, 5_123_456.789, 250.5]);
    let differ = base.iter().zip(&moved).filter(|(a, b)| a != b).count();
    assert!(differ * 200 <= base.len(), "{differ} of {} labels changed by the translation", base.len());
}

/// A LAS 1.2 point format 1 file written here by the specification (227-byte header, 28-byte
/// records), so the reader is checked against bytes that no LAS library produced.
fn hand_written_las(points: &[([i32; 3], u16, u8, u8, f64)], scale: f64, offset: [f64; 3]) -> Vec<u8> {
    let mut h = Vec::new();
    h.extend_from_slice(b"LASF");
    h.extend_from_slice(&[0; 4]); // file source id, global encoding
    h.extend_from_slice(&[0; 16]); // GUID
    h.extend_from_slice(&[1, 2]); // version 1.2
    let mut name = [0u8; 32];
    name[..4].copy_from_slice(b"test");
    h.extend_from_slice(&name);
    h.extend_from_slice(&name);
    h.extend_from_slice(&[1, 0, 0xea, 0x07]); // day 1, year 2026
    h.extend_from_slice(&227u16.to_le_bytes());
    h.extend_from_slice(&227u32.to_le_bytes()); // offset to point data
    h.extend_from_slice(&0u32.to_le_bytes()); // VLRs
    h.push(1); // point format 1 (GPS time)
    h.extend_from_slice(&28u16.to_le_bytes());
    h.extend_from_slice(&(points.len() as u32).to_le_bytes());
    h.extend_from_slice(&(points.len() as u32).to_le_bytes());
    h.extend_from_slice(&[0; 16]);
    for _ in 0..3 {
        h.extend_from_slice(&scale.to_le_bytes());
    }
    for o in offset {
        h.extend_from_slice(&o.to_le_bytes());
    }
    for (a, o) in offset.iter().enumerate() {
        let v: Vec<f64> = points.iter().map(|p| o + scale * p.0[a] as f64).collect();
        h.extend_from_slice(&v.iter().copied().fold(f64::MIN, f64::max).to_le_bytes());
        h.extend_from_slice(&v.iter().copied().fold(f64::MAX, f64::min).to_le_bytes());
    }
    assert_eq!(h.len(), 227);
    for (xyz, intensity, class, ret, gps) in points {
        for v in xyz {
            h.extend_from_slice(&v.to_le_bytes());
        }
        h.extend_from_slice(&intensity.to_le_bytes());
        h.push(ret | (3 << 3)); // return number, 3 returns
        h.push(*class);
        h.push(-12i8 as u8); // scan angle rank
        h.push(9); // user data
        h.extend_from_slice(&77u16.to_le_bytes()); // point source id
        h.extend_from_slice(&gps.to_le_bytes());
    }
    h
}

#[test]
fn a_las_file_built_by_the_specification_reads_field_by_field() {
    let d = tempfile::tempdir().unwrap();
    let pts = [
        ([1_000, -2_000, 30], 100u16, 2u8, 1u8, 12.5f64),
        ([123_456, 654_321, -7], 65535, 6, 2, 1e6),
        ([-5, 0, 999_999], 0, 31, 3, -0.25),
    ];
    let offset = [512_000.0, 5_123_000.0, 100.0];
    let path = d.path().join("hand.las");
    std::fs::write(&path, hand_written_las(&pts, 0.01, offset)).unwrap();
    let c = read_las(&path).unwrap();
    assert_eq!(c.len(), 3);
    let q = c.quantization().unwrap();
    assert_eq!((q.scale, q.offset), ([0.01; 3], offset));
    for (i, (xyz, intensity, class, ret, gps)) in pts.iter().enumerate() {
        let w = c.world(i);
        for a in 0..3 {
            // The file's integers come back from the f64 coordinates.
            assert_eq!(((w[a] - offset[a]) / 0.01).round() as i32, xyz[a], "point {i} axis {a}");
        }
        assert_eq!(c.attribute("intensity").unwrap().get(i), *intensity as f64);
        assert_eq!(c.attribute("classification").unwrap().get(i), *class as f64);
        assert_eq!(c.attribute("return_number").unwrap().get(i), *ret as f64);
        assert_eq!(c.attribute("number_of_returns").unwrap().get(i), 3.0);
        assert_eq!(c.attribute("scan_angle").unwrap().get(i), -12.0);
        assert_eq!(c.attribute("user_data").unwrap().get(i), 9.0);
        assert_eq!(c.attribute("point_source_id").unwrap().get(i), 77.0);
        assert_eq!(c.attribute("gps_time").unwrap().get(i), *gps);
    }
    // Written back as LAS 1.2 with the same grid: the same records byte for byte.
    let out = d.path().join("back.las");
    write_las(&out, &c, &LasWriteOptions { minor_version: Some(2), ..Default::default() }).unwrap();
    let a = std::fs::read(&path).unwrap();
    let b = std::fs::read(&out).unwrap();
    let start = u32::from_le_bytes(b[96..100].try_into().unwrap()) as usize;
    assert_eq!(&b[start..], &a[227..], "point records differ");
    assert_eq!(b[104], 1, "point format");
}

#[test]
fn las_round_trip_keeps_attributes_normals_and_extra_bytes() {
    let d = tempfile::tempdir().unwrap();
    let pts = box_points(500, [3e5, 6e6, 50.0], 10.0, 3);
    let mut c = PointCloud::from_world(&pts, None).unwrap();
    let n = c.len();
    c.set_normals(Some((0..n).map(|i| [0.0, (i % 2) as f32, 1.0 - (i % 2) as f32]).collect())).unwrap();
    let u16s = |f: &dyn Fn(usize) -> u16| (0..n).flat_map(|i| f(i).to_le_bytes()).collect::<Vec<u8>>();
    c.add_attribute(Attribute::from_le_bytes("intensity", Scalar::U16, u16s(&|i| (i * 37 % 65536) as u16)).unwrap())
        .unwrap();
    c.add_attribute(Attribute::from_u8("classification", (0..n).map(|i| (i % 200) as u8).collect())).unwrap();
    for (k, name) in ["red", "green", "blue"].into_iter().enumerate() {
        c.add_attribute(Attribute::from_le_bytes(name, Scalar::U16, u16s(&|i| (i * 100 + k) as u16)).unwrap()).unwrap();
    }
    c.add_attribute(Attribute::from_f32("sharpness", &(0..n).map(|i| i as f32 / n as f32).collect::<Vec<_>>()))
        .unwrap();
    let i32s: Vec<u8> = (0..n).flat_map(|i| (i as i32 - 250).to_le_bytes()).collect();
    c.add_attribute(Attribute::from_le_bytes("segment", Scalar::I32, i32s).unwrap()).unwrap();
    for name in ["r.las", "r.laz"] {
        let path = d.path().join(name);
        write_cloud(&path, &c, None, WriteOptions::default()).unwrap();
        let back = read_cloud(&path, None).unwrap();
        assert_eq!(back.len(), n);
        assert_eq!(back.normals().unwrap(), c.normals().unwrap(), "{name}");
        for a in c.attributes() {
            let b = back.attribute(a.name()).unwrap_or_else(|| panic!("{name}: `{}` lost", a.name()));
            assert_eq!(b.to_f64(), a.to_f64(), "{name}: `{}`", a.name());
        }
        // Same grid, same integers: a second write gives identical coordinates.
        let again = d.path().join(format!("again_{name}"));
        write_cloud(&again, &back, None, WriteOptions::default()).unwrap();
        assert_eq!(world(&read_cloud(&again, None).unwrap()), world(&back), "{name}");
    }
    assert_eq!(Format::from_path(Path::new("x.LAZ")), Some(Format::Las));
}

#[test]
fn las_writer_refuses_values_it_cannot_hold() {
    let d = tempfile::tempdir().unwrap();
    let mut c = PointCloud::from_world(&box_points(10, [0.0; 3], 1.0, 1), None).unwrap();
    c.add_attribute(
        Attribute::from_le_bytes("intensity", Scalar::I32, (0..10).flat_map(|i: i32| (i - 5).to_le_bytes()).collect())
            .unwrap(),
    )
    .unwrap();
    let e = write_cloud(&d.path().join("x.las"), &c, None, WriteOptions::default()).unwrap_err().to_string();
    assert!(e.contains("x.las") && e.contains("point 0") && e.contains("intensity"), "{e}");
    let mut c = PointCloud::from_world(&box_points(10, [0.0; 3], 1.0, 1), None).unwrap();
    c.add_attribute(Attribute::from_f32("n".repeat(40), &[0.0; 10])).unwrap();
    let e = write_cloud(&d.path().join("y.las"), &c, None, WriteOptions::default()).unwrap_err().to_string();
    assert!(e.contains("32 bytes"), "{e}");
    let c = PointCloud::from_world(&box_points(10, [0.0; 3], 1.0, 1), None).unwrap();
    let e = write_las(&d.path().join("z.las"), &c, &LasWriteOptions { minor_version: Some(7), ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("minor_version"), "{e}");
    let far = LasWriteOptions { scale: Some([1e-10; 3]), ..Default::default() };
    let e = write_las(&d.path().join("w.las"), &c, &far).unwrap_err().to_string();
    assert!(e.contains("off the i32 grid"), "{e}");
}

#[test]
fn hostile_las_and_e57_files_are_refused_by_name_and_place() {
    let d = tempfile::tempdir().unwrap();
    let good = hand_written_las(&[([1, 2, 3], 1, 1, 1, 0.0); 20], 0.01, [0.0; 3]);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.las", vec![], "not a LAS file"),
        ("sig.las", [b"LASX".as_slice(), &good[4..]].concat(), "not a LAS file"),
        ("short.las", good[..300].to_vec(), "declares 20 points"),
        (
            "count.las",
            {
                let mut g = good.clone();
                g[107..111].copy_from_slice(&4_000_000_000u32.to_le_bytes());
                g
            },
            "declares 4000000000 points",
        ),
        (
            "offset.las",
            {
                let mut g = good.clone();
                g[96..100].copy_from_slice(&1_000_000u32.to_le_bytes());
                g
            },
            "point data start at byte 1000000",
        ),
        (
            "vlrs.las",
            {
                let mut g = good.clone();
                g[100..104].copy_from_slice(&3u32.to_le_bytes());
                g
            },
            "header",
        ),
        (
            "vlr_length.las",
            {
                // One VLR whose header claims 60 000 bytes of data that the file does not have.
                let mut g = good[..227].to_vec();
                g[100..104].copy_from_slice(&1u32.to_le_bytes());
                g[96..100].copy_from_slice(&(227u32 + 54).to_le_bytes());
                let mut vlr = vec![0u8; 54];
                vlr[2..11].copy_from_slice(b"LASF_Spec");
                vlr[18..20].copy_from_slice(&4u16.to_le_bytes());
                vlr[20..22].copy_from_slice(&60_000u16.to_le_bytes());
                g.extend_from_slice(&vlr);
                g.extend_from_slice(&good[227..]);
                g
            },
            "header",
        ),
    ];
    for (name, bytes, want) in cases {
        let p = d.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = read_cloud(&p, None).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
    // A LAZ file cut in the middle of its compressed points.
    let mut c = PointCloud::from_world(&box_points(5000, [0.0; 3], 1.0, 2), None).unwrap();
    c.add_attribute(Attribute::from_f32("v", &vec![1.5; 5000])).unwrap();
    let laz = d.path().join("whole.laz");
    write_cloud(&laz, &c, None, WriteOptions::default()).unwrap();
    let bytes = std::fs::read(&laz).unwrap();
    let cut = d.path().join("cut.laz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = read_cloud(&cut, None).unwrap_err().to_string();
    assert!(e.contains("cut.laz"), "{e}");
    for (name, bytes) in [("junk.e57", b"ASTM-E57 but not really".repeat(100)), ("nothing.e57", Vec::new())] {
        let p = d.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = read_cloud(&p, None).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
    assert!(read_e57(&d.path().join("missing.e57"), None).unwrap_err().to_string().contains("missing.e57"));
}

#[test]
fn e57_round_trip_keeps_coordinates_fields_normals_and_the_detection() {
    let d = tempfile::tempdir().unwrap();
    let pts = box_points(800, [5e5, 4e6, 80.0], 12.0, 9);
    let mut c = PointCloud::from_world(&pts, None).unwrap();
    let n = c.len();
    c.set_normals(Some((0..n).map(|i| [0.25, (i % 2) as f32, -0.5]).collect())).unwrap();
    let u16s: Vec<u8> = (0..n).map(|i| (i * 31 % 65536) as u16).flat_map(u16::to_le_bytes).collect();
    c.add_attribute(Attribute::from_le_bytes("intensity", Scalar::U16, u16s).unwrap()).unwrap();
    for (k, name) in ["red", "green", "blue"].into_iter().enumerate() {
        c.add_attribute(Attribute::from_u8(name, (0..n).map(|i| ((i + k) % 256) as u8).collect())).unwrap();
    }
    c.add_attribute(Attribute::from_u8("sharp", (0..n).map(|i| u8::from(i % 3 == 0)).collect())).unwrap();
    c.add_attribute(Attribute::from_f32("sharpness", &(0..n).map(|i| i as f32 / n as f32).collect::<Vec<_>>()))
        .unwrap();
    let i32s: Vec<u8> = (0..n).flat_map(|i| (i as i32 - 400).to_le_bytes()).collect();
    c.add_attribute(Attribute::from_le_bytes("segment", Scalar::I32, i32s).unwrap()).unwrap();
    let path = d.path().join("r.e57");
    write_cloud(&path, &c, None, WriteOptions::default()).unwrap();
    let (back, report) = read_e57(&path, None).unwrap();
    assert_eq!(report.scans.len(), 1);
    assert_eq!(back.len(), n);
    // Coordinates are written as f64 world coordinates: exact up to the f32 local positions.
    let err = max_diff(&world(&back), &world(&c));
    assert!(err <= 12.0 * 2f64.powi(-23), "coordinates moved by {err}");
    assert_eq!(back.normals().unwrap(), c.normals().unwrap());
    for a in c.attributes() {
        let b = back.attribute(a.name()).unwrap_or_else(|| panic!("`{}` lost", a.name()));
        assert_eq!(b.to_f64(), a.to_f64(), "`{}`", a.name());
        assert_eq!(b.scalar(), a.scalar(), "`{}`", a.name());
    }
    // The same cloud gives the same bytes.
    let again = d.path().join("again.e57");
    write_cloud(&again, &c, None, WriteOptions::default()).unwrap();
    assert!(std::fs::read(&again).unwrap() == std::fs::read(&path).unwrap(), "E57 output is not deterministic");
}

#[test]
fn laspy_lazrs_and_pye57_exchange_files_with_sfcnet() {
    let have =
        Command::new("python3").args(["-c", "import laspy, lazrs, pye57"]).output().is_ok_and(|o| o.status.success());
    if !have {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have laspy, lazrs and pye57 (scripts/setup.sh installs them)"
        );
        eprintln!("laspy/lazrs/pye57 not installed: run scripts/setup.sh");
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/crosscheck_formats.py");
    let out = Command::new("python3").arg(script).arg(env!("CARGO_BIN_EXE_sfcnet")).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(text.lines().filter(|l| l.starts_with("ok ")).count(), 15, "{text}");
}

#[test]
fn an_e57_spherical_scan_is_posed_and_its_invalid_returns_counted() {
    use e57::{E57Writer, Quaternion, Record, RecordValue, Transform, Translation};
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("sph.e57");
    // (range, azimuth, elevation, invalid state); state 1 (direction only) and 2 are skipped.
    let recs = [
        (2.0, 0.0, 0.0, 0),
        (3.0, std::f64::consts::FRAC_PI_2, 0.0, 0),
        (1.0, 0.0, std::f64::consts::FRAC_PI_2, 0),
        (5.0, 1.0, 0.5, 2),
        (4.0, -1.0, 0.2, 1),
    ];
    {
        let mut w = E57Writer::from_file(&path, "file-guid").unwrap();
        let proto = vec![
            Record::SPHERICAL_RANGE_F64,
            Record::SPHERICAL_AZIMUTH_F64,
            Record::SPHERICAL_ELEVATION_F64,
            Record::SPHERICAL_INVALID_STATE,
        ];
        let mut pc = w.add_pointcloud("scan-guid", proto).unwrap();
        // A quarter turn about z, then far away: (x, y, z) ↦ (−y, x, z) + t.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        pc.set_transform(Some(Transform {
            rotation: Quaternion { w: h, x: 0.0, y: 0.0, z: h },
            translation: Translation { x: 500_000.0, y: 4_000_000.0, z: 10.0 },
        }));
        for (r, az, el, s) in recs {
            pc.add_point(vec![
                RecordValue::Double(r),
                RecordValue::Double(az),
                RecordValue::Double(el),
                RecordValue::Integer(s),
            ])
            .unwrap();
        }
        pc.finalize().unwrap();
        w.finalize().unwrap();
    }
    let (c, report) = read_e57(&path, None).unwrap();
    assert_eq!(report.scans.len(), 1);
    assert_eq!((report.scans[0].points, report.scans[0].invalid, report.scans[0].records), (3, 2, 5));
    // By hand: (2,0,0) ↦ (0,2,0); (0,3,0) ↦ (−3,0,0); (0,0,1) ↦ (0,0,1); plus the translation.
    let want = [[500_000.0, 4_000_002.0, 10.0], [499_997.0, 4_000_000.0, 10.0], [500_000.0, 4_000_000.0, 11.0]];
    let got = world(&c);
    assert!(max_diff(&got, &want) < 1e-6, "{got:?}");
    assert!(c.attribute("scan").is_none(), "one scan: no scan index");
    assert!(read_e57(&path, Some(1)).unwrap_err().to_string().contains("holds 1 scans"));
}

/// A LAZ file of a box at UTM-like coordinates with normals, intensity, a flag that only the
/// last points set, and an extra dimension, as `write_las` writes it.
fn attributed_laz(path: &Path, n: usize) -> PointCloud {
    let pts = box_points(n, [4.1e5, 5.2e6, 120.0], 8.0, 5);
    let mut c = PointCloud::from_world(&pts, None).unwrap();
    c.set_normals(Some((0..n).map(|i| [(i % 3) as f32, 0.5, -1.0]).collect())).unwrap();
    let u16s: Vec<u8> = (0..n).map(|i| ((i * 7919) % 65536) as u16).flat_map(u16::to_le_bytes).collect();
    c.add_attribute(Attribute::from_le_bytes("intensity", Scalar::U16, u16s).unwrap()).unwrap();
    c.add_attribute(Attribute::from_u8("withheld", (0..n).map(|i| u8::from(i + 3 >= n)).collect())).unwrap();
    c.add_attribute(Attribute::from_f32("range", &(0..n).map(|i| i as f32 * 0.25).collect::<Vec<_>>())).unwrap();
    write_las(path, &c, &LasWriteOptions { compress: true, scale: Some([1e-4; 3]), ..Default::default() }).unwrap();
    c
}

#[test]
fn las_chunks_together_are_the_whole_file() {
    // The chunks of a streamed read share the whole file's origin, grid and attributes (a
    // flag that only the last points set exists in the first chunk too), and their points
    // are the whole read's, byte for byte.
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("a.laz");
    attributed_laz(&path, 5000);
    let whole = read_las(&path).unwrap();
    let mut chunks = sfcnet::io::LasChunks::open(&path, true).unwrap();
    assert_eq!(chunks.len(), 5000);
    assert_eq!(chunks.origin(), whole.origin());
    assert_eq!(chunks.bounds(), whole.bounds());
    for round in 0..2 {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut columns: Vec<(String, Scalar, Vec<f64>)> = Vec::new();
        let mut count = 0;
        while let Some(c) = chunks.next_chunk(777).unwrap() {
            count += 1;
            assert_eq!(c.origin(), whole.origin());
            assert_eq!(c.quantization(), whole.quantization());
            let names: Vec<&str> = c.attributes().iter().map(|a| a.name()).collect();
            let want: Vec<&str> = whole.attributes().iter().map(|a| a.name()).collect();
            assert_eq!(names, want, "chunk {count}");
            positions.extend_from_slice(c.positions());
            normals.extend_from_slice(c.normals().expect("every chunk has the normals"));
            if columns.is_empty() {
                columns = c.attributes().iter().map(|a| (a.name().to_string(), a.scalar(), Vec::new())).collect();
            }
            for (col, a) in columns.iter_mut().zip(c.attributes()) {
                assert_eq!(a.scalar(), col.1);
                col.2.extend(a.to_f64());
            }
        }
        assert_eq!(count, 5000usize.div_ceil(777), "round {round}");
        assert_eq!(positions, whole.positions());
        assert_eq!(normals, whole.normals().unwrap());
        for (name, _, values) in &columns {
            assert_eq!(values, &whole.attribute(name).unwrap().to_f64(), "`{name}`");
        }
        chunks.rewind().unwrap();
    }
}

#[test]
fn a_streamed_detection_writes_the_file_the_in_memory_one_writes() {
    // The same LAZ detected in memory and streamed in chunks of 3000 points gives the same
    // output file byte for byte: labels, scores, displacements, every input field. Thinning
    // to 10 000 points makes the 24 000-point cloud take the thinned subsample and target
    // paths that a large scan takes.
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join("in.laz");
    attributed_laz(&input, 24_000);
    let run = |out: &str, extra: &[&str]| -> Vec<u8> {
        let path = d.path().join(out);
        let st = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
            .args(["-q", "detect"])
            .arg(&input)
            .arg("-o")
            .arg(&path)
            .args(["--thin", "10000"])
            .args(extra)
            .output()
            .unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        std::fs::read(&path).unwrap()
    };
    let memory = run("memory.laz", &["--stream", "off"]);
    let streamed = run("streamed.laz", &["--stream", "on", "--chunk-points", "3000"]);
    let back = read_cloud(&d.path().join("streamed.laz"), None).unwrap();
    let sharp = back.attribute("sharp").unwrap().to_f64().iter().filter(|&&v| v != 0.0).count();
    assert!(sharp > 500 && sharp < 12_000, "{sharp} of 24000 points sharp on a box");
    assert!(memory == streamed, "the streamed output differs from the in-memory one");
    // Streamed onto its own input: the input is read to the end before it is replaced.
    let same = d.path().join("same.laz");
    std::fs::copy(&input, &same).unwrap();
    let st = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
        .args(["-q", "detect"])
        .arg(&same)
        .arg("-o")
        .arg(&same)
        .args(["--thin", "10000", "--stream", "on", "--chunk-points", "3000"])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(std::fs::read(&same).unwrap() == memory, "detecting a file onto itself changed the answer");
    // Streaming needs LAS in and out.
    let st = Command::new(env!("CARGO_BIN_EXE_sfcnet"))
        .args(["-q", "detect"])
        .arg(&input)
        .arg("-o")
        .arg(d.path().join("x.ply"))
        .args(["--stream", "on"])
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("--stream on needs LAS/LAZ"));
}

#[test]
fn info_on_a_las_file_reads_it_in_chunks_and_says_what_the_whole_read_says() {
    // `sfcnet info` reads LAS/LAZ in chunks; its count, bounds, origin, normals and attributes
    // are those of the whole cloud as `read_las` reads it.
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("a.laz");
    attributed_laz(&path, 3000);
    let whole = read_las(&path).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sfcnet")).arg("info").arg(&path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let (lo, hi) = whole.bounds().unwrap();
    let o = whole.origin();
    let show = |p: [f32; 3]| -> String {
        (0..3).map(|a| sfcnet::geometry::cloud::format_coordinate(o[a], p[a])).collect::<Vec<_>>().join(" ")
    };
    let attrs: Vec<String> = whole.attributes().iter().map(|a| format!("{} ({:?})", a.name(), a.scalar())).collect();
    for line in [
        "points:     3000".to_string(),
        format!("bounds:     min [{}]  max [{}]", show(lo), show(hi)),
        format!("origin:     [{} {} {}]", o[0], o[1], o[2]),
        "normals:    yes".to_string(),
        format!("attributes: {}", attrs.join(", ")),
    ] {
        assert!(text.contains(&line), "`{line}` missing from:\n{text}");
    }
}

#[test]
fn only_large_las_to_las_detections_stream_by_default() {
    use sfcnet::output::stream::streams_by_default;
    let d = tempfile::tempdir().unwrap();
    let small = d.path().join("small.laz");
    attributed_laz(&small, 100);
    let out = d.path().join("out.laz");
    assert!(!streams_by_default(&small, None, &out, None).unwrap(), "100 points");
    assert!(!streams_by_default(&small, None, &d.path().join("out.ply"), None).unwrap(), "PLY output");
    // A LAS header that declares 20 million points (the count is all the decision reads).
    let mut bytes = std::fs::read(&small).unwrap();
    bytes[247..255].copy_from_slice(&20_000_000u64.to_le_bytes());
    let big = d.path().join("big.laz");
    std::fs::write(&big, &bytes).unwrap();
    assert!(streams_by_default(&big, None, &out, None).unwrap(), "20M points, LAZ to LAZ");
    assert!(!streams_by_default(&big, None, &out, Some(Format::Ply)).unwrap(), "20M points, PLY output");
    let fake = d.path().join("fake.las");
    std::fs::write(&fake, b"not a LAS file at all").unwrap();
    let e = streams_by_default(&fake, None, &out, None).unwrap_err().to_string();
    assert!(e.contains("fake.las"), "{e}");
}

#[test]
fn a_streamed_pipeline_writes_the_file_the_in_memory_one_writes() {
    // readers.las → filters.sharp_features → writers.las, streamed and not: the same file.
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join("in.laz");
    attributed_laz(&input, 12_000);
    let run = |stream: &str, out: &str, stages: &str| {
        let yaml = d.path().join(format!("{out}.yaml"));
        let text = format!(
            "pipeline:\n  - type: readers.las\n    filename: \"{}\"\n{stages}  - type: writers.las\n    filename: \"{}\"\n    classify_sharp: 20\n",
            input.display(),
            d.path().join(out).display()
        );
        std::fs::write(&yaml, text).unwrap();
        Command::new(env!("CARGO_BIN_EXE_sfcnet"))
            .args(["-q", "pipeline", "run"])
            .arg(&yaml)
            .args(["--stream", stream])
            .output()
            .unwrap()
    };
    let detect = "  - type: filters.sharp_features\n    thin: 6000\n";
    for (stream, out) in [("off", "memory.laz"), ("on", "streamed.laz")] {
        let o = run(stream, out, detect);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let memory = std::fs::read(d.path().join("memory.laz")).unwrap();
    assert!(memory == std::fs::read(d.path().join("streamed.laz")).unwrap(), "the streamed pipeline's file differs");
    let classes = read_cloud(&d.path().join("memory.laz"), None).unwrap().attribute("classification").unwrap().to_f64();
    assert!(classes.contains(&20.0), "no point classified sharp");
    // Another chain cannot stream.
    let o = run("on", "other.laz", "  - type: filters.normalize\n");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("streaming needs"), "{}", String::from_utf8_lossy(&o.stderr));
}
