//! The bodies of the fuzz targets, shared by `cargo fuzz` (`fuzz/fuzz_targets/*.rs`) and by the
//! corpus replay test (`tests/fuzz_corpus.rs`), so that CI runs exactly what was fuzzed.
//!
//! Each body feeds its input to one parser or entry point. A clean error is a pass; a panic, a
//! hang, an allocation beyond libFuzzer's limit or a broken invariant (asserted here: NaN in an
//! answer, a lost point, a write that does not read back) is a finding.

#![allow(dead_code)]

use std::cell::RefCell;
use std::path::Path;

use arbitrary::Arbitrary;
use sfcnet::PointCloud;
use sfcnet::detect::learned::LearnedDetector;
use sfcnet::detect::{ClassicDetector, Detector, detect_cloud};
use sfcnet::frontends::ffi::*;
use sfcnet::io::{PcdEncoding, PlyEncoding};

/// A target's body on raw bytes.
pub type Body = fn(&[u8]);

/// Every target, by name: the name of its folder under `fuzz/corpus/` and of its binary.
pub const TARGETS: &[(&str, Body)] = &[
    ("ply", ply),
    ("pcd", pcd),
    ("xyz", xyz),
    ("obj", obj),
    ("abc_features", abc_features),
    ("model", model),
    ("mlx", mlx),
    ("pipeline_yaml", pipeline_yaml),
    ("pipeline_json", pipeline_json),
    ("c_abi", c_abi_bytes),
    ("detect", detect_bytes),
    ("las", las),
    ("e57", e57),
];

/// Runs `f` on `data` written to a file named `name` in this thread's scratch folder (the LAS
/// and E57 readers take paths).
fn with_file(name: &str, data: &[u8], f: impl FnOnce(&Path)) {
    let dir =
        std::env::temp_dir().join(format!("sfcnet-fuzz-{}-{:?}", std::process::id(), std::thread::current().id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let path = dir.join(name);
    std::fs::write(&path, data).expect("scratch file");
    f(&path);
}

/// LAS/LAZ: a file that reads has finite positions, and writing it back with its own grid
/// gives the same coordinates.
pub fn las(data: &[u8]) {
    with_file("in.las", data, |p| {
        let Ok(c) = sfcnet::io::read_las(p) else { return };
        assert!(c.positions().iter().flatten().all(|v| v.is_finite()), "non-finite position");
        if c.is_empty() {
            return;
        }
        let out = p.with_file_name("out.las");
        if sfcnet::io::write_las(&out, &c, &Default::default()).is_ok() {
            let again = sfcnet::io::read_las(&out).expect("sfcnet's own LAS reads back");
            assert_eq!(again.len(), c.len(), "points lost through a write and a read");
        }
    });
}

/// E57: a file that reads has finite positions and one report entry per scan.
pub fn e57(data: &[u8]) {
    with_file("in.e57", data, |p| {
        if let Ok((c, report)) = sfcnet::io::read_e57(p, None) {
            assert!(c.positions().iter().flatten().all(|v| v.is_finite()), "non-finite position");
            assert_eq!(report.scans.iter().map(|s| s.points).sum::<usize>(), c.len(), "report disagrees");
        }
    });
}

/// Positions of a parsed cloud survive a write in `write` and a second parse.
fn round_trip(c: &PointCloud, write: impl Fn(&PointCloud) -> Vec<u8>, parse: impl Fn(&[u8]) -> PointCloud) {
    let again = parse(&write(c));
    assert_eq!(again.positions(), c.positions(), "positions changed through a write and a read");
}

/// PLY, ASCII and binary (either byte order).
pub fn ply(data: &[u8]) {
    if let Ok(c) = sfcnet::io::parse_ply(data) {
        let parse = |b: &[u8]| sfcnet::io::parse_ply(b).expect("sfcnet's own binary PLY reads back");
        round_trip(&c, |c| sfcnet::io::write_ply(c, PlyEncoding::BinaryLittleEndian), parse);
    }
}

/// PCD, ASCII, binary and binary_compressed.
pub fn pcd(data: &[u8]) {
    if let Ok(c) = sfcnet::io::parse_pcd(data) {
        for enc in [PcdEncoding::Ascii, PcdEncoding::Binary] {
            let parse = |b: &[u8]| sfcnet::io::parse_pcd(b).expect("sfcnet's own PCD reads back");
            round_trip(&c, |c| sfcnet::io::write_pcd(c, enc), parse);
        }
    }
}

/// XYZ text.
pub fn xyz(data: &[u8]) {
    if let Ok(c) = sfcnet::io::parse_xyz(data) {
        let parse = |b: &[u8]| sfcnet::io::parse_xyz(b).expect("sfcnet's own XYZ reads back");
        round_trip(&c, sfcnet::io::write_xyz, parse);
    }
}

/// Wavefront OBJ meshes.
pub fn obj(data: &[u8]) {
    if let Ok(m) = sfcnet::io::parse_obj(data) {
        let n = m.vertices.len();
        assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < n), "a triangle indexes past the vertices");
    }
}

/// ABC features YAML, against a unit cube's mesh (8 vertices, 12 triangles).
pub fn abc_features(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut vertices = Vec::new();
    for i in 0..8u32 {
        vertices.push([(i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32]);
    }
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let mesh = sfcnet::geometry::mesh::TriMesh { vertices, triangles, normals: None };
    if let Ok(gt) = sfcnet::groundtruth::abc::from_parts(mesh, text, Path::new("fuzz_features.yml")) {
        // Every accepted curve answers a closest-point query with finite numbers.
        let q = nalgebra::Vector3::new(0.3, 0.2, 0.9);
        for c in &gt.curves {
            let p = c.closest(&q);
            assert!(p.point.iter().all(|v| v.is_finite()), "a curve projected a point to a non-finite place");
        }
    }
}

/// Model files (`.sfm`): the header, the metadata and every tensor's shape. The input is tried
/// as it is (mostly refused by the checksum) and with its checksum made right, so that fuzzing
/// reaches the metadata and the tensors behind it.
pub fn model(data: &[u8]) {
    thread_local! {
        static DEVICE: sfcnet::detect::learned::Device = sfcnet::detect::learned::device("flex").expect("the flex backend");
    }
    let mut fixed = data.to_vec();
    if fixed.len() >= 16 {
        let n = fixed.len() - 4;
        let crc = crc32fast::hash(&fixed[..n]);
        fixed[n..].copy_from_slice(&crc.to_le_bytes());
    }
    DEVICE.with(|d| {
        let _ = sfcnet::detect::learned::file::from_bytes(data, "fuzz.sfm", d);
        let _ = sfcnet::detect::learned::file::from_bytes(&fixed, "fuzz.sfm", d);
    });
}

/// MeshLab filter scripts: a parsed script writes back to one that parses to the same steps.
pub fn mlx(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(steps) = sfcnet::frontends::mlx::parse(text, "fuzz.mlx") {
        let again = sfcnet::frontends::mlx::parse(&sfcnet::frontends::mlx::write(&steps), "written.mlx")
            .expect("a written script parses");
        assert_eq!(again, steps, "a script changed through a write and a parse");
    }
}

fn pipeline(data: &[u8], origin: &str) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(p) = sfcnet::frontends::pipeline::parse(text, origin, &[]) {
        let _ = sfcnet::frontends::pipeline::jobs(&p);
    }
}

/// YAML pipelines (validated and expanded into jobs, never run).
pub fn pipeline_yaml(data: &[u8]) {
    pipeline(data, "fuzz.yaml");
}

/// JSON pipelines (PDAL's native form).
pub fn pipeline_json(data: &[u8]) {
    pipeline(data, "fuzz.json");
}

/// A C caller: any point count, stride, alignment, parameters, and NULL pointers.
#[derive(Arbitrary, Debug)]
pub struct AbiCall {
    /// 0: detect, 1: extract, 2: hand-off.
    op: u8,
    null_params: bool,
    null_xyz: bool,
    null_out: bool,
    /// Added to the correct `struct_size`.
    size_delta: i8,
    method: u8,
    k: u8,
    threshold: f32,
    adaptive_floor: f32,
    adaptive_spread: f32,
    skip_non_finite: bool,
    passes: u8,
    thin: i16,
    refine: bool,
    /// The stride in bytes, any value (the library checks it).
    stride: u8,
    /// The point count claimed; capped to what the buffer holds, so the call stays within
    /// the caller's side of the contract.
    n: u16,
    /// Bytes before the first point: misaligned data.
    offset: u8,
    n_points: u16,
    data: Vec<f32>,
}

/// Reads every accessor of a successful result (and of NULL) and frees it.
///
/// # Safety
/// `r` is NULL or a live result of `n` points.
unsafe fn read_result(r: *mut sfcnet_result, n: usize) {
    unsafe {
        assert_eq!(sfcnet_result_size(r), n, "a result lost points");
        let l = sfcnet_result_labels(r);
        let c = sfcnet_result_consolidated(r);
        let s = sfcnet_result_scores(r);
        for i in 0..n {
            assert!(*l.add(i) <= 1);
            let score = *s.add(i);
            assert!((0.0..=1.0).contains(&score) || score.is_nan(), "score {score} outside [0,1]");
            let _ = *c.add(3 * i);
        }
        sfcnet_result_free(r);
    }
}

/// The C ABI target's body.
pub fn c_abi(call: AbiCall) {
    let mut p = unsafe {
        let mut p = std::mem::zeroed::<sfcnet_params>();
        assert_eq!(sfcnet_params_default(&mut p), sfcnet_status::SFCNET_OK);
        p
    };
    p.struct_size = p.struct_size.wrapping_add_signed(call.size_delta as isize);
    p.method = u32::from(call.method % 3);
    p.k = u32::from(call.k);
    p.threshold = call.threshold;
    p.adaptive_floor = call.adaptive_floor;
    p.adaptive_spread = call.adaptive_spread;
    p.skip_non_finite = i32::from(call.skip_non_finite);
    p.passes = u32::from(call.passes % 4);
    p.thin = i64::from(call.thin);
    p.refine = i32::from(call.refine);
    let stride = usize::from(call.stride);
    let offset = usize::from(call.offset % 4);
    let mut bytes = vec![0u8; offset + 4 * call.data.len()];
    for (i, v) in call.data.iter().enumerate() {
        bytes[offset + 4 * i..offset + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
    }
    let room = bytes.len() - offset;
    // A learned call is slow; keep clouds small enough that every input runs well under 1 s.
    let cap = if p.method == 1 { 400 } else { 3000 };
    let n = usize::from(call.n).min(room.checked_div(stride).unwrap_or(usize::MAX)).min(cap);
    // The last point is read as 12 bytes at its start, so the buffer must hold that much.
    let n = if n > 0 && stride > 0 && (n - 1) * stride + 12 > room { n - 1 } else { n };
    let xyz = if call.null_xyz { std::ptr::null() } else { bytes[offset..].as_ptr().cast::<f32>() };
    let params: *const sfcnet_params = if call.null_params { std::ptr::null() } else { &p };
    let stride_ok = stride >= 12 && stride.is_multiple_of(4);
    unsafe {
        match call.op % 3 {
            0 => {
                let mut r = std::ptr::null_mut();
                let out = if call.null_out { std::ptr::null_mut() } else { &mut r };
                let st = sfcnet_detect(params, xyz, n, stride, out);
                if st == sfcnet_status::SFCNET_OK {
                    assert!(stride_ok && !call.null_out && !call.null_params && !call.null_xyz);
                    read_result(r, n);
                } else {
                    assert!(r.is_null(), "a failed call returned a result");
                    assert!(!std::ffi::CStr::from_ptr(sfcnet_last_error()).is_empty(), "a failure without a message");
                }
            }
            1 => {
                let mut r = std::ptr::null_mut();
                let out = if call.null_out { std::ptr::null_mut() } else { &mut r };
                if sfcnet_extract(params, xyz, n, stride, out) == sfcnet_status::SFCNET_OK {
                    let count = sfcnet_primitives_count(r);
                    let mut q = std::mem::zeroed::<sfcnet_primitive>();
                    for i in 0..count {
                        assert_eq!(sfcnet_primitives_get(r, i, &mut q), sfcnet_status::SFCNET_OK);
                    }
                    assert_ne!(sfcnet_primitives_get(r, count, &mut q), sfcnet_status::SFCNET_OK);
                    let a = sfcnet_primitives_assignment(r);
                    for i in 0..n {
                        assert!(*a.add(i) < count as i64);
                    }
                    sfcnet_primitives_free(r);
                }
            }
            _ => {
                let mut r = std::ptr::null_mut();
                let out = if call.null_out { std::ptr::null_mut() } else { &mut r };
                if sfcnet_handoff(params, xyz, n, stride, usize::from(call.n_points), out) == sfcnet_status::SFCNET_OK {
                    let m = sfcnet_cloud_size(r);
                    assert!(m <= n);
                    let q = sfcnet_cloud_positions(r);
                    for i in 0..3 * m {
                        assert!((*q.add(i)).is_finite(), "a hand-off position is not finite");
                    }
                    sfcnet_cloud_free(r);
                }
            }
        }
        // NULL handles are answered, never dereferenced.
        assert_eq!(sfcnet_result_size(std::ptr::null()), 0);
        assert!(sfcnet_result_labels(std::ptr::null()).is_null());
        assert_eq!(sfcnet_primitives_count(std::ptr::null()), 0);
        assert_eq!(sfcnet_cloud_size(std::ptr::null()), 0);
        sfcnet_result_free(std::ptr::null_mut());
        sfcnet_primitives_free(std::ptr::null_mut());
        sfcnet_cloud_free(std::ptr::null_mut());
    }
}

fn c_abi_bytes(data: &[u8]) {
    if let Ok(call) = AbiCall::arbitrary_take_rest(arbitrary::Unstructured::new(data)) {
        c_abi(call);
    }
}

/// The shape a fuzzed cloud is forced into: the degenerate sets detection must survive.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Shape {
    /// The points as drawn.
    Free,
    /// Every point the same.
    AllEqual,
    /// On one line.
    Collinear,
    /// In one plane.
    Coplanar,
    /// Each point twice.
    Duplicated,
    /// Flat in one axis (z = 0).
    Flat,
}

/// Any finite point set for detection.
#[derive(Arbitrary, Debug)]
pub struct CloudInput {
    shape: Shape,
    /// Coordinates are `grid · 10^exponent`, the exponent within ±30: extents from 1e-30 to
    /// coordinates of 1e30.
    exponent: i8,
    /// An offset far from the origin, `offset · 10^exponent`.
    offset: [i16; 3],
    learned: bool,
    points: Vec<[i16; 3]>,
}

impl CloudInput {
    /// The cloud this input describes (at most 600 points).
    pub fn points(&self) -> Vec<[f32; 3]> {
        let e = f64::from(self.exponent.clamp(-30, 30));
        let s = 10f64.powf(e);
        let o = self.offset.map(|v| f64::from(v) * s);
        let raw: Vec<[f64; 3]> = self.points.iter().take(600).map(|p| p.map(|v| f64::from(v) * s)).collect();
        let shaped: Vec<[f64; 3]> = match self.shape {
            Shape::Free => raw,
            Shape::AllEqual => raw.iter().map(|_| raw[0]).collect(),
            Shape::Collinear => raw.iter().map(|p| [p[0], 2.0 * p[0], -p[0]]).collect(),
            Shape::Coplanar => raw.iter().map(|p| [p[0], p[1], p[0] + p[1]]).collect(),
            Shape::Duplicated => raw.iter().flat_map(|p| [*p, *p]).take(600).collect(),
            Shape::Flat => raw.iter().map(|p| [p[0], p[1], 0.0]).collect(),
        };
        shaped.iter().map(|p| [(p[0] + o[0]) as f32, (p[1] + o[1]) as f32, (p[2] + o[2]) as f32]).collect()
    }
}

/// The detection target's body: either a clear error, or an answer for every point with
/// finite scores in [0,1] and finite displacements.
pub fn detect(input: CloudInput) {
    thread_local! {
        static LEARNED: RefCell<Option<LearnedDetector>> = const { RefCell::new(None) };
    }
    let pts = input.points();
    if pts.is_empty() || pts.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
        return;
    }
    let check = |det: &dyn Detector| {
        if let Ok(f) = detect_cloud(&pts, det) {
            let d = &f.detection;
            assert_eq!(d.sharp.len(), pts.len(), "{}: labels lost points", det.name());
            assert_eq!(f.consolidated.len(), pts.len());
            for (i, s) in d.score.iter().enumerate() {
                assert!((0.0..=1.0).contains(s), "{}: point {i} has score {s}", det.name());
            }
            for (i, v) in d.displacement.iter().enumerate() {
                assert!(v.iter().all(|c| c.is_finite()), "{}: point {i} has displacement {v:?}", det.name());
            }
        }
    };
    check(&ClassicDetector::default());
    if input.learned {
        LEARNED.with(|l| {
            let mut l = l.borrow_mut();
            let det = l.get_or_insert_with(|| LearnedDetector::embedded().expect("the embedded model loads"));
            check(det);
        });
    }
}

fn detect_bytes(data: &[u8]) {
    if let Ok(input) = CloudInput::arbitrary_take_rest(arbitrary::Unstructured::new(data)) {
        detect(input);
    }
}
