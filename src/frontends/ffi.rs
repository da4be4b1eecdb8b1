//! The C ABI (`include/sfcnet/sfcnet.h`).
//!
//! Conventions, after rustls-ffi:
//! - every exported function returns a [`sfcnet_status`] (or a plain value for trivial
//!   getters) and runs inside one panic boundary, [`shield`] (through [`guard`] for those that
//!   return a status): no panic or unwinding crosses into C;
//! - the ABI can grow: `sfcnet_params` starts with its own size, which `sfcnet_params_default`
//!   fills and every call checks, so a program built against another layout is refused with
//!   `SFCNET_ERROR_INVALID_ARGUMENT`, never read past; `sfcnet_abi_version()` says which layout
//!   and which functions this library has (the CMake package's version follows the same rule:
//!   same minor version, same ABI);
//! - on failure, a message naming what went wrong is kept per thread and read with
//!   `sfcnet_last_error()`;
//! - ownership is explicit: a `sfcnet_result` is created by `sfcnet_detect` and owned by the
//!   caller until `sfcnet_result_free`; pointers returned by accessors borrow from the result and
//!   are valid until it is freed. Input arrays are only read during the call.
//!
//! Thread safety: functions may be called from any thread; a `sfcnet_result` may be read from
//! several threads at once but must not be freed while another thread reads it.
#![allow(non_camel_case_types)]

use std::cell::RefCell;
use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::detect::{ConfigError, DetectorConfig, Features, Method, Thinning, detect_cloud};

/// Status codes of every C function.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum sfcnet_status {
    /// Success.
    SFCNET_OK = 0,
    /// A required pointer was NULL.
    SFCNET_ERROR_NULL_POINTER = 1,
    /// An argument is out of range (n = 0, stride too small, bad parameter).
    SFCNET_ERROR_INVALID_ARGUMENT = 2,
    /// A coordinate is NaN or infinite and `skip_non_finite` is 0.
    SFCNET_ERROR_NON_FINITE = 3,
    /// Detection failed (see the last error message).
    SFCNET_ERROR_DETECTION = 4,
    /// A panic was caught at the boundary (a bug; please report it).
    SFCNET_ERROR_PANIC = 5,
    /// The learned model could not be loaded.
    SFCNET_ERROR_MODEL = 6,
    /// The reconstruction hand-off failed.
    SFCNET_ERROR_HANDOFF = 7,
    /// A file could not be read or written (the message names the file and the place).
    SFCNET_ERROR_IO = 8,
}

/// The version of the C ABI: the layout of `sfcnet_params` and the signatures of its functions
/// (functions are only added within one version, never changed or removed). A
/// program checks `sfcnet_abi_version() == SFCNET_ABI_VERSION` to know that the library it
/// loaded is the one its header describes.
pub const SFCNET_ABI_VERSION: u32 = 2;

/// Detection methods.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum sfcnet_method {
    /// Covariance analysis (no model needed).
    SFCNET_METHOD_CLASSIC = 0,
    /// The learned detector with the model embedded in the library; `threshold` is then a
    /// probability in (0, 1), or negative for the model's own; `k` and the adaptive fields are
    /// ignored.
    SFCNET_METHOD_LEARNED = 1,
}

/// Detection parameters; fill with `sfcnet_params_default` first.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sfcnet_params {
    /// `sizeof(sfcnet_params)`, set by `sfcnet_params_default`; a call with any other value is
    /// refused, so that a program built against another version of this header is never read
    /// past its struct.
    pub struct_size: usize,
    /// Which detector: a `sfcnet_method` value (kept as an integer so that an unknown value
    /// from C is an error, not undefined behaviour); the default is the learned method.
    pub method: u32,
    /// Neighbours per point (≥ 3).
    pub k: u32,
    /// Fixed threshold on the sharpness score in [0,1]; negative selects the adaptive one.
    pub threshold: f32,
    /// Adaptive threshold floor in [0,1].
    pub adaptive_floor: f32,
    /// Adaptive threshold spread (robust standard deviations above the median).
    pub adaptive_spread: f32,
    /// Non-zero: points with a NaN/Inf coordinate are skipped (labelled smooth, not moved), as PCL
    /// users expect of organised clouds. Zero: such a point is an error.
    pub skip_non_finite: i32,
    /// Test-time passes of the learned detector, averaged over turned views on shifted voxel grids (1 to 16;
    /// the default is 2; 1 is the plain network; N passes take up to N times as long). The classic
    /// detector ignores it.
    pub passes: u32,
    /// Learned detector: a cloud of more points is subsampled for the network as if only this
    /// many had been drawn, its training density (every point is still answered); -1, the
    /// default, is the model's mean training cloud size, 0 uses every occupied voxel.
    pub thin: i64,
    /// Learned detector: non-zero (the default) re-decides each label as the distance test it
    /// is defined by, against the crease lines of the consolidated points; zero keeps the
    /// network's probability alone.
    pub refine: i32,
}

/// The result of one detection, owned by the caller (free with `sfcnet_result_free`).
pub struct sfcnet_result {
    labels: Vec<u8>,
    scores: Vec<f32>,
    displacements: Vec<[f32; 3]>,
    consolidated: Vec<[f32; 3]>,
    sharp_count: usize,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(msg: &str) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// An error inside an exported function: a status and a message.
struct Failure(sfcnet_status, String);

fn fail<T>(status: sfcnet_status, msg: impl Into<String>) -> Result<T, Failure> {
    Err(Failure(status, msg.into()))
}

/// The one panic boundary: runs `f`; a panic records a message and gives `fallback`.
fn shield<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        set_error("internal panic caught at the C boundary");
        fallback
    })
}

/// [`shield`] for the functions that return a status: records the error message (empty on
/// success) and turns a panic into `SFCNET_ERROR_PANIC`.
fn guard(f: impl FnOnce() -> Result<(), Failure>) -> sfcnet_status {
    shield(sfcnet_status::SFCNET_ERROR_PANIC, || match f() {
        Ok(()) => {
            set_error("");
            sfcnet_status::SFCNET_OK
        }
        Err(Failure(status, msg)) => {
            set_error(&msg);
            status
        }
    })
}

/// The library version as a static NUL-terminated string, e.g. `"0.2.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_version() -> *const c_char {
    shield(std::ptr::null(), || concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast())
}

/// The version as `major * 10000 + minor * 100 + patch`.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_version_number() -> u32 {
    shield(0, || {
        let p = |s: &str| s.parse::<u32>().unwrap_or(0);
        p(env!("CARGO_PKG_VERSION_MAJOR")) * 10000
            + p(env!("CARGO_PKG_VERSION_MINOR")) * 100
            + p(env!("CARGO_PKG_VERSION_PATCH"))
    })
}

/// The C ABI version this library implements (`SFCNET_ABI_VERSION` of its own header).
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_abi_version() -> u32 {
    shield(0, || SFCNET_ABI_VERSION)
}

/// The message of the last failed call on this thread ("" after a success). Valid until the
/// next sfcnet call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_last_error() -> *const c_char {
    shield(std::ptr::null(), || LAST_ERROR.with(|e| e.borrow().as_ptr()))
}

/// Fills `params` with the defaults.
///
/// # Safety
/// `params` is NULL or points to writable memory for one `sfcnet_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_params_default(params: *mut sfcnet_params) -> sfcnet_status {
    guard(|| {
        if params.is_null() {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "params is NULL");
        }
        // Every interface's defaults: DetectorConfig's (the learned method, embedded model).
        let d = DetectorConfig::default();
        let p = sfcnet_params {
            struct_size: std::mem::size_of::<sfcnet_params>(),
            method: match d.method {
                Method::Classic => sfcnet_method::SFCNET_METHOD_CLASSIC,
                Method::Learned => sfcnet_method::SFCNET_METHOD_LEARNED,
            } as u32,
            k: d.k as u32,
            threshold: d.threshold.unwrap_or(-1.0),
            adaptive_floor: d.adaptive_floor,
            adaptive_spread: d.adaptive_spread,
            skip_non_finite: 1,
            passes: d.passes as u32,
            thin: d.thinning.to_signed(),
            refine: i32::from(d.refine),
        };
        // SAFETY: checked non-NULL; the caller guarantees it is writable.
        unsafe { params.write(p) };
        Ok(())
    })
}

/// Reads `n` points of 3 floats each, `stride_bytes` apart (12 for packed xyz, 16 for
/// `pcl::PointXYZ`, 32 for `pcl::PointNormal`).
///
/// # Safety
/// `xyz` points to at least `(n - 1) * stride_bytes + 12` readable bytes.
unsafe fn read_points(xyz: *const f32, n: usize, stride_bytes: usize) -> Vec<[f32; 3]> {
    let base = xyz.cast::<u8>();
    (0..n)
        .map(|i| {
            // SAFETY: within the range the caller vouched for; unaligned reads allow any stride.
            unsafe {
                let p = base.add(i * stride_bytes).cast::<f32>();
                [p.read_unaligned(), p.add(1).read_unaligned(), p.add(2).read_unaligned()]
            }
        })
        .collect()
}

/// Validated input of a detection call: every point as given, the finite ones, and parameters.
struct Input {
    all: Vec<[f32; 3]>,
    finite: Vec<usize>,
    params: sfcnet_params,
}

/// Checks the arguments shared by every detection entry point and reads the points.
///
/// # Safety
/// As for [`sfcnet_detect`].
unsafe fn read_input(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
) -> Result<Input, Failure> {
    use sfcnet_status::*;
    if xyz.is_null() {
        return fail(SFCNET_ERROR_NULL_POINTER, "xyz is NULL");
    }
    if n == 0 {
        return fail(SFCNET_ERROR_INVALID_ARGUMENT, "n is 0: the cloud is empty");
    }
    if stride_bytes < 12 || !stride_bytes.is_multiple_of(4) {
        return fail(
            SFCNET_ERROR_INVALID_ARGUMENT,
            format!("stride_bytes {stride_bytes} must be ≥ 12 and a multiple of 4"),
        );
    }
    if n.checked_mul(stride_bytes).is_none() {
        return fail(SFCNET_ERROR_INVALID_ARGUMENT, "n × stride_bytes overflows");
    }
    // SAFETY: per this function's contract.
    let p = unsafe { read_params(params)? };
    // SAFETY: the caller guarantees the byte range.
    let all = unsafe { read_points(xyz, n, stride_bytes) };
    let is_finite = |i: &usize| all[*i].iter().all(|c| c.is_finite());
    if p.skip_non_finite == 0
        && let Some(first) = (0..n).find(|i| !is_finite(i))
    {
        return fail(SFCNET_ERROR_NON_FINITE, format!("point {first} has a NaN or infinite coordinate"));
    }
    let finite: Vec<usize> = (0..n).filter(is_finite).collect();
    if finite.is_empty() {
        return fail(SFCNET_ERROR_INVALID_ARGUMENT, "no point has finite coordinates");
    }
    Ok(Input { all, finite, params: p })
}

/// Reads a caller's parameters after checking their size.
///
/// # Safety
/// `params` is NULL or points to a `sfcnet_params` of any version's layout.
unsafe fn read_params(params: *const sfcnet_params) -> Result<sfcnet_params, Failure> {
    use sfcnet_status::*;
    if params.is_null() {
        return fail(SFCNET_ERROR_NULL_POINTER, "params is NULL: fill a sfcnet_params with sfcnet_params_default");
    }
    // The size comes first in every layout, so reading it is within any caller's struct.
    // SAFETY: checked non-NULL; the caller guarantees at least the leading size field.
    let size = unsafe { params.cast::<usize>().read_unaligned() };
    let want = std::mem::size_of::<sfcnet_params>();
    if size != want {
        return fail(
            SFCNET_ERROR_INVALID_ARGUMENT,
            format!(
                "params.struct_size is {size}, but this library's sfcnet_params has {want} bytes (ABI version {SFCNET_ABI_VERSION}): fill params with sfcnet_params_default from the header of this version"
            ),
        );
    }
    // SAFETY: checked non-NULL and of this layout; the caller guarantees validity.
    Ok(unsafe { params.read_unaligned() })
}

/// Builds the detector of the parameters, with the status of each way that can fail.
fn detector_of(p: &sfcnet_params) -> Result<Box<dyn crate::detect::Detector>, Failure> {
    use sfcnet_status::*;
    config_of(p)?.build().or_else(|e| match e {
        ConfigError::Invalid { name, reason } => {
            fail(SFCNET_ERROR_INVALID_ARGUMENT, format!("params.{name}: {reason}"))
        }
        ConfigError::Model(_) => fail(SFCNET_ERROR_MODEL, e.to_string()),
    })
}

impl Input {
    /// The finite points.
    fn points(&self) -> Vec<[f32; 3]> {
        self.finite.iter().map(|&i| self.all[i]).collect()
    }

    /// Runs the chosen detector on the finite points.
    fn detect(&self) -> Result<Features, Failure> {
        let detector = detector_of(&self.params)?;
        detect_cloud(&self.points(), detector.as_ref())
            .or_else(|e| fail(sfcnet_status::SFCNET_ERROR_DETECTION, e.to_string()))
    }
}

/// The library configuration of C parameters.
fn config_of(p: &sfcnet_params) -> Result<DetectorConfig, Failure> {
    let method = match p.method {
        m if m == sfcnet_method::SFCNET_METHOD_CLASSIC as u32 => Method::Classic,
        m if m == sfcnet_method::SFCNET_METHOD_LEARNED as u32 => Method::Learned,
        m => {
            return fail(
                sfcnet_status::SFCNET_ERROR_INVALID_ARGUMENT,
                format!("unknown method {m} (known: 0 = classic, 1 = learned)"),
            );
        }
    };
    Ok(DetectorConfig {
        method,
        k: p.k as usize,
        passes: p.passes as usize,
        thinning: Thinning::from_signed(p.thin),
        refine: p.refine != 0,
        adaptive_floor: p.adaptive_floor,
        adaptive_spread: p.adaptive_spread,
        ..DetectorConfig::default()
    }
    .with_signed_threshold(p.threshold as f64))
}

/// Writes NULL to a required out-pointer, or fails when it is NULL itself.
///
/// # Safety
/// `out` is NULL or writable.
unsafe fn clear_out<T>(out: *mut *mut T) -> Result<(), Failure> {
    if out.is_null() {
        return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "out is NULL");
    }
    // SAFETY: checked non-NULL; the caller guarantees it is writable.
    unsafe { out.write(std::ptr::null_mut()) };
    Ok(())
}

/// Detects sharp features in `n` points and returns a new result in `*out`.
///
/// Arguments: `params` (filled by `sfcnet_params_default`, then changed), `xyz` the first point's x, `n` the number of
/// points (≥ 1), `stride_bytes` the distance between two points' x (≥ 12 and a multiple of 4),
/// `out` receives the result (set to NULL on failure).
///
/// # Safety
/// `xyz` points to `(n - 1) * stride_bytes + 12` readable bytes; `params` is NULL or a `sfcnet_params` of any version's layout (its leading `struct_size` is read first);
/// `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_detect(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
    out: *mut *mut sfcnet_result,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: per this function's contract.
        unsafe { clear_out(out)? };
        // SAFETY: per this function's contract.
        let input = unsafe { read_input(params, xyz, n, stride_bytes)? };
        let f = input.detect()?;
        let mut r = sfcnet_result {
            labels: vec![0; n],
            scores: vec![0.0; n],
            displacements: vec![[0.0; 3]; n],
            consolidated: input.all.clone(),
            sharp_count: f.detection.sharp_count(),
        };
        for (j, &i) in input.finite.iter().enumerate() {
            r.labels[i] = f.detection.sharp[j] as u8;
            r.scores[i] = f.detection.score[j];
            r.displacements[i] = f.detection.displacement[j];
            r.consolidated[i] = f.consolidated[j];
        }
        // SAFETY: checked non-NULL; ownership passes to the caller.
        unsafe { out.write(Box::into_raw(Box::new(r))) };
        Ok(())
    })
}

/// Reads the cloud in the file `input` (PLY, PCD, XYZ, OBJ, LAS/LAZ or E57, by extension),
/// detects with `params` and writes the annotated cloud to `output` (format by extension): the
/// input's attributes, then `sharp`, `sharpness`, `dx`, `dy`, `dz`. Far coordinates stay exact
/// and a LAS output keeps a LAS input's grid and fields, as `sfcnet detect` does; a LAS/LAZ
/// input of more than 10 million points is read in chunks, in bounded memory, with the same
/// output (learned method, LAS/LAZ output), as `sfcnet detect --stream auto` does.
/// `sharp_count` (may be NULL) receives the number of sharp points.
///
/// # Safety
/// `params` as for [`sfcnet_detect`]; `input` and `output` are NUL-terminated UTF-8 paths;
/// `sharp_count` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_detect_file(
    params: *const sfcnet_params,
    input: *const c_char,
    output: *const c_char,
    sharp_count: *mut usize,
) -> sfcnet_status {
    guard(|| {
        use sfcnet_status::*;
        // SAFETY: per this function's contract.
        let p = unsafe { read_params(params)? };
        // SAFETY: per this function's contract.
        let (input, output) = unsafe { (path_arg(input, "input")?, path_arg(output, "output")?) };
        let detector = detector_of(&p)?;
        let count = crate::output::detect_file(&input, &output, detector.as_ref(), Default::default()).or_else(
            |e| match e {
                crate::output::DetectFileError::Io(_) => fail(SFCNET_ERROR_IO, e.to_string()),
                _ => fail(SFCNET_ERROR_DETECTION, e.to_string()),
            },
        )?;
        if !sharp_count.is_null() {
            // SAFETY: checked non-NULL; the caller guarantees it is writable.
            unsafe { sharp_count.write(count) };
        }
        Ok(())
    })
}

/// A path argument: non-NULL, UTF-8.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn path_arg(s: *const c_char, what: &str) -> Result<std::path::PathBuf, Failure> {
    use sfcnet_status::*;
    if s.is_null() {
        return fail(SFCNET_ERROR_NULL_POINTER, format!("{what} is NULL"));
    }
    // SAFETY: checked non-NULL; the caller guarantees NUL termination.
    let c = unsafe { std::ffi::CStr::from_ptr(s) };
    match c.to_str() {
        Ok(t) if !t.is_empty() => Ok(std::path::PathBuf::from(t)),
        Ok(_) => fail(SFCNET_ERROR_INVALID_ARGUMENT, format!("{what} is an empty path")),
        Err(_) => fail(SFCNET_ERROR_INVALID_ARGUMENT, format!("{what} is not UTF-8")),
    }
}

/// Kinds of extracted primitives.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum sfcnet_primitive_kind {
    /// A segment from `start` to `end`.
    SFCNET_PRIMITIVE_SEGMENT = 0,
    /// A circle or arc: `center`, `normal`, `x_axis`, `radius`, angles from `x_axis` towards
    /// `normal × x_axis`.
    SFCNET_PRIMITIVE_CIRCLE = 1,
}

/// One extracted primitive, in the input's coordinates (fields of the other kind are zero).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct sfcnet_primitive {
    /// A `sfcnet_primitive_kind` value.
    pub kind: u32,
    /// Segment start.
    pub start: [f64; 3],
    /// Segment end.
    pub end: [f64; 3],
    /// Circle centre.
    pub center: [f64; 3],
    /// Circle plane normal (unit).
    pub normal: [f64; 3],
    /// Direction of angle 0 (unit).
    pub x_axis: [f64; 3],
    /// Circle radius.
    pub radius: f64,
    /// First angle (radians).
    pub start_angle: f64,
    /// Last angle (radians).
    pub end_angle: f64,
    /// 1 for a full circle.
    pub closed: i32,
    /// Number of inlier points.
    pub inliers: usize,
    /// RMS distance of the inliers.
    pub rms: f64,
}

/// Extracted primitives, owned by the caller (free with `sfcnet_primitives_free`).
pub struct sfcnet_primitives {
    items: Vec<sfcnet_primitive>,
    assignment: Vec<i64>,
}

/// Detects, consolidates and extracts line segments and circles/arcs (RANSAC, default
/// settings) from `n` points; `*out` receives the primitives. Arguments as [`sfcnet_detect`].
///
/// # Safety
/// As for [`sfcnet_detect`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_extract(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
    out: *mut *mut sfcnet_primitives,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: per this function's contract.
        unsafe { clear_out(out)? };
        // SAFETY: per this function's contract.
        let input = unsafe { read_input(params, xyz, n, stride_bytes)? };
        let f = input.detect()?;
        let ex = crate::extract::extract_features(&f, &crate::extract::ExtractParams::default());
        let mut assignment = vec![-1i64; n];
        for (j, id) in ex.assignment.iter().enumerate() {
            if let Some(id) = id {
                assignment[input.finite[j]] = *id as i64;
            }
        }
        let items = ex
            .primitives
            .iter()
            .map(|e| {
                let mut q = sfcnet_primitive { inliers: e.inliers.len(), rms: e.rms, ..Default::default() };
                match e.primitive {
                    crate::extract::Primitive::Segment { start, end } => {
                        q.kind = sfcnet_primitive_kind::SFCNET_PRIMITIVE_SEGMENT as u32;
                        (q.start, q.end) = (start, end);
                    }
                    crate::extract::Primitive::Circle {
                        center,
                        normal,
                        x_axis,
                        radius,
                        start_angle,
                        end_angle,
                        closed,
                    } => {
                        q.kind = sfcnet_primitive_kind::SFCNET_PRIMITIVE_CIRCLE as u32;
                        (q.center, q.normal, q.x_axis, q.radius) = (center, normal, x_axis, radius);
                        (q.start_angle, q.end_angle, q.closed) = (start_angle, end_angle, closed as i32);
                    }
                }
                q
            })
            .collect();
        // SAFETY: checked non-NULL; ownership passes to the caller.
        unsafe { out.write(Box::into_raw(Box::new(sfcnet_primitives { items, assignment }))) };
        Ok(())
    })
}

/// Number of primitives (0 for NULL).
///
/// # Safety
/// `p` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_primitives_count(p: *const sfcnet_primitives) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { p.as_ref() }.map_or(0, |p| p.items.len()))
}

/// Copies primitive `i` into `*out`.
///
/// # Safety
/// `p` is NULL or live; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_primitives_get(
    p: *const sfcnet_primitives,
    i: usize,
    out: *mut sfcnet_primitive,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: NULL or live, per the contract.
        let Some(p) = (unsafe { p.as_ref() }) else {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "primitives is NULL");
        };
        if out.is_null() {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "out is NULL");
        }
        let Some(item) = p.items.get(i) else {
            return fail(sfcnet_status::SFCNET_ERROR_INVALID_ARGUMENT, format!("index {i} ≥ count {}", p.items.len()));
        };
        // SAFETY: checked non-NULL; the caller guarantees it is writable.
        unsafe { out.write(*item) };
        Ok(())
    })
}

/// Borrows the per-point primitive index (−1 for none), one per input point.
///
/// # Safety
/// `p` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_primitives_assignment(p: *const sfcnet_primitives) -> *const i64 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { p.as_ref() }.map_or(std::ptr::null(), |p| p.assignment.as_ptr()))
}

/// Frees primitives; NULL is ignored.
///
/// # Safety
/// `p` is NULL or a pointer from `sfcnet_extract` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_primitives_free(p: *mut sfcnet_primitives) {
    if !p.is_null() {
        // SAFETY: the caller passes a live pointer from Box::into_raw.
        shield((), || drop(unsafe { Box::from_raw(p) }));
    }
}

/// Kinds of crease-graph curves.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum sfcnet_curve_kind {
    /// A line segment.
    SFCNET_CURVE_SEGMENT = 0,
    /// A circular arc.
    SFCNET_CURVE_ARC = 1,
    /// A full circle.
    SFCNET_CURVE_CIRCLE = 2,
    /// An ellipse or elliptic arc.
    SFCNET_CURVE_ELLIPSE = 3,
    /// A cubic B-spline.
    SFCNET_CURVE_BSPLINE = 4,
}

/// One crease-graph curve in brief, in the input's coordinates; its full parameters are in the
/// graph's JSON (`sfcnet_graph_json`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct sfcnet_graph_curve {
    /// A `sfcnet_curve_kind` value.
    pub kind: u32,
    /// The point at its start (a corner's position when it starts at one).
    pub start: [f64; 3],
    /// The point at its end.
    pub end: [f64; 3],
    /// The corner at its start, −1 for an open end or a closed curve.
    pub start_corner: i64,
    /// The corner at its end, −1 for none.
    pub end_corner: i64,
    /// Number of inlier points.
    pub inliers: usize,
    /// Root-mean-square distance of the inliers (input units).
    pub rms: f64,
}

/// A crease graph, owned by the caller (free with `sfcnet_graph_free`).
pub struct sfcnet_graph {
    curves: Vec<sfcnet_graph_curve>,
    corners: Vec<[f64; 3]>,
    assignment: Vec<i64>,
    json: std::ffi::CString,
}

/// Detects, consolidates and builds the crease graph (default settings, as `sfcnet graph`) of
/// `n` points; `*out` receives the graph. Arguments as [`sfcnet_detect`].
///
/// # Safety
/// As for [`sfcnet_detect`]; `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_crease_graph(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
    out: *mut *mut sfcnet_graph,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: per this function's contract.
        unsafe { clear_out(out)? };
        // SAFETY: per this function's contract.
        let input = unsafe { read_input(params, xyz, n, stride_bytes)? };
        let f = input.detect()?;
        let g = crate::extract::graph::graph_features(&f, &crate::extract::graph::GraphParams::default())
            .reindexed(&input.finite, n);
        let (brief, corners, assignment, text) = g.brief();
        let curves = brief
            .iter()
            .map(|c| sfcnet_graph_curve {
                kind: c.kind as u32,
                start: c.start,
                end: c.end,
                start_corner: c.ends[0],
                end_corner: c.ends[1],
                inliers: c.inliers,
                rms: c.rms,
            })
            .collect();
        let json = std::ffi::CString::new(text)
            .or_else(|e| fail(sfcnet_status::SFCNET_ERROR_DETECTION, format!("the graph as JSON: {e}")))?;
        let graph = sfcnet_graph { curves, corners, assignment, json };
        // SAFETY: checked non-NULL; ownership passes to the caller.
        unsafe { out.write(Box::into_raw(Box::new(graph))) };
        Ok(())
    })
}

/// Number of curves (0 for NULL).
///
/// # Safety
/// `g` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_curve_count(g: *const sfcnet_graph) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { g.as_ref() }.map_or(0, |g| g.curves.len()))
}

/// Number of corners (0 for NULL).
///
/// # Safety
/// `g` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_corner_count(g: *const sfcnet_graph) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { g.as_ref() }.map_or(0, |g| g.corners.len()))
}

/// Copies curve `i` into `*out`.
///
/// # Safety
/// `g` is NULL or live; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_curve_get(
    g: *const sfcnet_graph,
    i: usize,
    out: *mut sfcnet_graph_curve,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: NULL or live, per the contract.
        let Some(g) = (unsafe { g.as_ref() }) else {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "graph is NULL");
        };
        if out.is_null() {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "out is NULL");
        }
        let Some(c) = g.curves.get(i) else {
            return fail(sfcnet_status::SFCNET_ERROR_INVALID_ARGUMENT, format!("curve {i} ≥ count {}", g.curves.len()));
        };
        // SAFETY: checked non-NULL; the caller guarantees it is writable.
        unsafe { out.write(*c) };
        Ok(())
    })
}

/// Copies the position of corner `i` into `position[0..3]`.
///
/// # Safety
/// `g` is NULL or live; `position` is NULL or points to 3 writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_corner_position(
    g: *const sfcnet_graph,
    i: usize,
    position: *mut f64,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: NULL or live, per the contract.
        let Some(g) = (unsafe { g.as_ref() }) else {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "graph is NULL");
        };
        if position.is_null() {
            return fail(sfcnet_status::SFCNET_ERROR_NULL_POINTER, "position is NULL");
        }
        let Some(p) = g.corners.get(i) else {
            return fail(
                sfcnet_status::SFCNET_ERROR_INVALID_ARGUMENT,
                format!("corner {i} ≥ count {}", g.corners.len()),
            );
        };
        // SAFETY: checked non-NULL; the caller guarantees three writable doubles.
        unsafe { std::ptr::copy_nonoverlapping(p.as_ptr(), position, 3) };
        Ok(())
    })
}

/// Borrows the per-point curve index (−1 for none), one per input point.
///
/// # Safety
/// `g` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_assignment(g: *const sfcnet_graph) -> *const i64 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { g.as_ref() }.map_or(std::ptr::null(), |g| g.assignment.as_ptr()))
}

/// Borrows the graph as the NUL-terminated `sfcnet-crease-graph` JSON document that
/// `sfcnet graph` writes (docs/crease-graph.md); valid until `sfcnet_graph_free`.
///
/// # Safety
/// `g` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_json(g: *const sfcnet_graph) -> *const c_char {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { g.as_ref() }.map_or(std::ptr::null(), |g| g.json.as_ptr()))
}

/// Frees a graph; NULL is ignored.
///
/// # Safety
/// `g` is NULL or a pointer from `sfcnet_crease_graph` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_graph_free(g: *mut sfcnet_graph) {
    if !g.is_null() {
        // SAFETY: the caller passes a live pointer from Box::into_raw.
        shield((), || drop(unsafe { Box::from_raw(g) }));
    }
}

/// A cloud with oriented normals, owned by the caller (free with `sfcnet_cloud_free`).
pub struct sfcnet_cloud {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    sharp: Vec<u8>,
}

/// The reconstruction hand-off: sharp points replaced by their consolidated positions (NaN
/// points dropped), farthest-point subsampled to `n_points` (0: all), normals estimated by PCA
/// and oriented consistently over the whole cloud. Arguments as [`sfcnet_detect`].
///
/// # Safety
/// As for [`sfcnet_detect`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_handoff(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
    n_points: usize,
    out: *mut *mut sfcnet_cloud,
) -> sfcnet_status {
    guard(|| {
        // SAFETY: per this function's contract.
        unsafe { clear_out(out)? };
        // SAFETY: per this function's contract.
        let input = unsafe { read_input(params, xyz, n, stride_bytes)? };
        let f = input.detect()?;
        let cloud = crate::PointCloud::try_new(input.points())
            .or_else(|e| fail(sfcnet_status::SFCNET_ERROR_HANDOFF, e.to_string()))?;
        let h = crate::handoff::handoff_cloud(
            &cloud,
            &f,
            crate::handoff::SharpPoints::Replace,
            (n_points > 0).then_some(n_points),
            crate::handoff::DEFAULT_NORMAL_K,
            crate::handoff::DEFAULT_SEED,
        )
        .or_else(|e| fail(sfcnet_status::SFCNET_ERROR_HANDOFF, e.to_string()))?;
        let sharp = h.attribute("sharp").map(|a| a.to_f64().iter().map(|&v| v as u8).collect()).unwrap_or_default();
        let c = sfcnet_cloud {
            positions: h.positions().to_vec(),
            normals: h.normals().map(<[_]>::to_vec).unwrap_or_default(),
            sharp,
        };
        // SAFETY: checked non-NULL; ownership passes to the caller.
        unsafe { out.write(Box::into_raw(Box::new(c))) };
        Ok(())
    })
}

/// Number of points of a hand-off cloud (0 for NULL).
///
/// # Safety
/// `c` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_cloud_size(c: *const sfcnet_cloud) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { c.as_ref() }.map_or(0, |c| c.positions.len()))
}

/// Borrows the positions, 3 floats per point.
///
/// # Safety
/// `c` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_cloud_positions(c: *const sfcnet_cloud) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { c.as_ref() }.map_or(std::ptr::null(), |c| c.positions.as_ptr().cast()))
}

/// Borrows the unit normals, 3 floats per point.
///
/// # Safety
/// `c` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_cloud_normals(c: *const sfcnet_cloud) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { c.as_ref() }.map_or(std::ptr::null(), |c| c.normals.as_ptr().cast()))
}

/// Borrows the sharp flags (1 sharp, 0 smooth), one per point.
///
/// # Safety
/// `c` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_cloud_sharp(c: *const sfcnet_cloud) -> *const u8 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { c.as_ref() }.map_or(std::ptr::null(), |c| c.sharp.as_ptr()))
}

/// Frees a hand-off cloud; NULL is ignored.
///
/// # Safety
/// `c` is NULL or a pointer from `sfcnet_handoff` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_cloud_free(c: *mut sfcnet_cloud) {
    if !c.is_null() {
        // SAFETY: the caller passes a live pointer from Box::into_raw.
        shield((), || drop(unsafe { Box::from_raw(c) }));
    }
}

/// Frees a result; NULL is ignored. The result and every pointer borrowed from it are invalid
/// afterwards.
///
/// # Safety
/// `result` is NULL or a pointer from `sfcnet_detect` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_free(result: *mut sfcnet_result) {
    if !result.is_null() {
        // SAFETY: the caller passes a live pointer from Box::into_raw.
        shield((), || drop(unsafe { Box::from_raw(result) }));
    }
}

/// Number of points in a result (0 for NULL).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_size(result: *const sfcnet_result) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { result.as_ref() }.map_or(0, |r| r.labels.len()))
}

/// Number of sharp points in a result (0 for NULL).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_sharp_count(result: *const sfcnet_result) -> usize {
    // SAFETY: NULL or live, per the contract.
    shield(0, || unsafe { result.as_ref() }.map_or(0, |r| r.sharp_count))
}

/// Borrows the per-point labels (1 sharp, 0 smooth), `sfcnet_result_size` of them; NULL for a
/// NULL result.
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_labels(result: *const sfcnet_result) -> *const u8 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.labels.as_ptr()))
}

/// Borrows the per-point sharpness scores in [0,1].
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_scores(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.scores.as_ptr()))
}

/// Borrows the displacements, 3 floats per point (input units; zero where not sharp).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_displacements(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || {
        unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.displacements.as_ptr().cast())
    })
}

/// Borrows the consolidated positions, 3 floats per point (sharp points moved; skipped
/// non-finite points as they were given).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_consolidated(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    shield(std::ptr::null(), || unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.consolidated.as_ptr().cast()))
}
