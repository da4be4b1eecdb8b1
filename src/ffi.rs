//! The C ABI (`include/sfcnet/sfcnet.h`).
//!
//! Conventions, after rustls-ffi:
//! - every exported function returns a [`sfcnet_status`] (or a plain value for trivial
//!   getters) and runs inside one panic boundary, [`guard`]: no panic or unwinding crosses into C;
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

use crate::detect::{ClassicDetector, ClassicParams, Threshold, detect_cloud};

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
}

/// Detection methods.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum sfcnet_method {
    /// Covariance analysis (no model needed).
    SFCNET_METHOD_CLASSIC = 0,
}

/// Detection parameters; fill with `sfcnet_params_default` first.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct sfcnet_params {
    /// Which detector: a `sfcnet_method` value (kept as an integer so that an unknown value
    /// from C is an error, not undefined behaviour).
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

/// The one panic boundary: runs `f`, records its error message, and turns a panic into
/// `SFCNET_ERROR_PANIC`.
fn guard(f: impl FnOnce() -> Result<(), Failure>) -> sfcnet_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => {
            set_error("");
            sfcnet_status::SFCNET_OK
        }
        Ok(Err(Failure(status, msg))) => {
            set_error(&msg);
            status
        }
        Err(_) => {
            set_error("internal panic caught at the C boundary");
            sfcnet_status::SFCNET_ERROR_PANIC
        }
    }
}

/// The library version as a static NUL-terminated string, e.g. `"0.1.0"`.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The version as `major * 10000 + minor * 100 + patch`.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_version_number() -> u32 {
    let p = |s: &str| s.parse::<u32>().unwrap_or(0);
    p(env!("CARGO_PKG_VERSION_MAJOR")) * 10000
        + p(env!("CARGO_PKG_VERSION_MINOR")) * 100
        + p(env!("CARGO_PKG_VERSION_PATCH"))
}

/// The message of the last failed call on this thread ("" after a success). Valid until the
/// next sfcnet call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn sfcnet_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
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
        let d = ClassicParams::default();
        let (floor, spread) = match d.threshold {
            Threshold::Adaptive { floor, spread } => (floor, spread),
            Threshold::Fixed(_) => (crate::detect::classic::DEFAULT_FLOOR, crate::detect::classic::DEFAULT_SPREAD),
        };
        let p = sfcnet_params {
            method: sfcnet_method::SFCNET_METHOD_CLASSIC as u32,
            k: d.k as u32,
            threshold: -1.0,
            adaptive_floor: floor,
            adaptive_spread: spread,
            skip_non_finite: 1,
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

/// Detects sharp features in `n` points and returns a new result in `*out`.
///
/// Arguments: `params` (NULL for the defaults), `xyz` the first point's x, `n` the number of
/// points (≥ 1), `stride_bytes` the distance between two points' x (≥ 12 and a multiple of 4),
/// `out` receives the result (set to NULL on failure).
///
/// # Safety
/// `xyz` points to `(n - 1) * stride_bytes + 12` readable bytes; `params` is NULL or valid;
/// `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_detect(
    params: *const sfcnet_params,
    xyz: *const f32,
    n: usize,
    stride_bytes: usize,
    out: *mut *mut sfcnet_result,
) -> sfcnet_status {
    use sfcnet_status::*;
    guard(|| {
        if out.is_null() {
            return fail(SFCNET_ERROR_NULL_POINTER, "out is NULL");
        }
        // SAFETY: checked non-NULL.
        unsafe { out.write(std::ptr::null_mut()) };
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
        let p = if params.is_null() {
            let mut d = std::mem::MaybeUninit::uninit();
            // SAFETY: a valid out-pointer to local storage, initialised by the call.
            unsafe {
                sfcnet_params_default(d.as_mut_ptr());
                d.assume_init()
            }
        } else {
            // SAFETY: checked non-NULL; the caller guarantees validity.
            unsafe { params.read() }
        };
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
        let threshold = if p.threshold < 0.0 {
            Threshold::Adaptive { floor: p.adaptive_floor, spread: p.adaptive_spread }
        } else {
            Threshold::Fixed(p.threshold)
        };
        let detector = match p.method {
            m if m == sfcnet_method::SFCNET_METHOD_CLASSIC as u32 => {
                ClassicDetector::new(ClassicParams { k: p.k as usize, threshold })
            }
            m => return fail(SFCNET_ERROR_INVALID_ARGUMENT, format!("unknown method {m} (known: 0 = classic)")),
        };
        let pts: Vec<[f32; 3]> = finite.iter().map(|&i| all[i]).collect();
        let f = detect_cloud(&pts, &detector).or_else(|e| fail(SFCNET_ERROR_DETECTION, e.to_string()))?;
        let mut r = sfcnet_result {
            labels: vec![0; n],
            scores: vec![0.0; n],
            displacements: vec![[0.0; 3]; n],
            consolidated: all,
            sharp_count: f.detection.sharp_count(),
        };
        for (j, &i) in finite.iter().enumerate() {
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

/// Frees a result; NULL is ignored. The result and every pointer borrowed from it are invalid
/// afterwards.
///
/// # Safety
/// `result` is NULL or a pointer from `sfcnet_detect` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_free(result: *mut sfcnet_result) {
    if !result.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: the caller passes a live pointer from Box::into_raw.
            drop(unsafe { Box::from_raw(result) })
        }));
    }
}

/// Number of points in a result (0 for NULL).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_size(result: *const sfcnet_result) -> usize {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(0, |r| r.labels.len())
}

/// Number of sharp points in a result (0 for NULL).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_sharp_count(result: *const sfcnet_result) -> usize {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(0, |r| r.sharp_count)
}

/// Borrows the per-point labels (1 sharp, 0 smooth), `sfcnet_result_size` of them; NULL for a
/// NULL result.
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_labels(result: *const sfcnet_result) -> *const u8 {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.labels.as_ptr())
}

/// Borrows the per-point sharpness scores in [0,1].
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_scores(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.scores.as_ptr())
}

/// Borrows the displacements, 3 floats per point (input units; zero where not sharp).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_displacements(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.displacements.as_ptr().cast())
}

/// Borrows the consolidated positions, 3 floats per point (sharp points moved; skipped
/// non-finite points as they were given).
///
/// # Safety
/// `result` is NULL or live.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sfcnet_result_consolidated(result: *const sfcnet_result) -> *const f32 {
    // SAFETY: NULL or live, per the contract.
    unsafe { result.as_ref() }.map_or(std::ptr::null(), |r| r.consolidated.as_ptr().cast())
}
